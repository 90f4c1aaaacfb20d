#!/usr/bin/env bash
# The farm scripts on a real single-node Slurm: starts local-cluster.sh (installing Slurm and
# munge when missing), renders frames 0-1 of example/turntable.xml as 4 parts each with
# submit.sh --wait (one job array of 8 tasks, then the merge array, -d afterok), and stops the
# daemons by their pid files, also on failure. Prints each command and its output.
#
#   LUZ=target/release/luz farm/slurm/selftest.sh OUT_DIR [luz render options, e.g. --spp 64]
#
# One self-test at a time on a machine (a lock); its daemons use their own folder and ports.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:?usage: selftest.sh OUT_DIR [luz render options]}
shift
export LUZ_SLURM_DIR=${LUZ_SLURM_DIR:-/tmp/luz-slurm-selftest}
export LUZ_SLURM_PORT=${LUZ_SLURM_PORT:-16917}
exec 9>/tmp/luz-slurm-selftest.lock
flock -w 900 9
trap '"$here/local-cluster.sh" stop' EXIT
run() {
  echo "+ $*"
  "$@"
}
run "$here/local-cluster.sh" start
eval "$("$here/local-cluster.sh" env)"
run sinfo
rm -rf "$out"
run "$here/submit.sh" --scene "$here/../example/turntable.xml" --out "$out" --parts 4 \
  --frames 0-1 --cpus 1 --wait -- "$@"
for f in "$out"/logs/*.out; do
  echo "--- $f"
  cat "$f"
done
