#!/usr/bin/env bash
# Renders a scene as N parts with GNU parallel, on this machine or on the machines of an
# sshlogin file, then merges them into OUT_DIR/NAME.exr (+ .png).
#
#   farm/parallel/render.sh SCENE.xml OUT_DIR N [-- luz render options, e.g. --spp 4096]
#
#   JOBS=2            parts at a time (on each machine); default 1, each part using all cores
#   THREADS=4         luz --threads per part (default: all cores of the machine it runs on)
#   SSHLOGINFILE=f    run the parts on the machines listed in f (GNU parallel's
#                     --sshloginfile: one `[ncpus/]user@host` a line, ':' is this machine);
#                     every machine needs luz and the scene at the same paths, and OUT_DIR on a
#                     filesystem they share (NFS), since parts are written in place
#   LUZ=path          the luz binary (default: luz on PATH)
#   FRAMES=A-B        frames A to B, each passing -D frame=F (FRAME_DEFINE names another
#                     <default>): parts of every frame in one run, merged into OUT_DIR/frame-F.exr
#
# Part K is `luz render --part K/N`; `--halt now,fail=1` stops the others when one fails, and
# the merge refuses an incomplete set.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 SCENE.xml OUT_DIR N [-- luz render options]" >&2
  exit 2
fi
scene=$(realpath "$1")
out=$(realpath -m "$2")
parts=$3
shift 3
if [ "${1:-}" = "--" ]; then shift; fi
luz=$(command -v "${LUZ:-luz}") || { echo "render.sh: no luz binary (set LUZ)" >&2; exit 2; }
name=$(basename "${scene%.*}")
mkdir -p "$out"
opts=(--halt now,fail=1)
if [ -n "${SSHLOGINFILE:-}" ]; then
  opts+=(--sshloginfile "$SSHLOGINFILE")
  if [ -n "${JOBS:-}" ]; then opts+=(-j "$JOBS"); fi
else
  opts+=(-j "${JOBS:-1}")
fi
threads=()
if [ -n "${THREADS:-}" ]; then threads=(--threads "$THREADS"); fi
# -q quotes each argument, so paths with spaces survive the shell parallel (or ssh) runs.
if [ -z "${FRAMES:-}" ]; then
  mkdir -p "$out/parts"
  seq 0 $((parts - 1)) | parallel "${opts[@]}" -q \
    "$luz" render "$scene" --part "{}/$parts" "${threads[@]}" -q "$@" -o "$out/parts/part-{}.exr"
  "$luz" merge "$out"/parts/part-*.exr -o "$out/$name.exr"
else
  frames=$(seq "${FRAMES%-*}" "${FRAMES#*-}")
  define=${FRAME_DEFINE:-frame}
  for f in $frames; do mkdir -p "$out/frame-$f"; done
  # {1} is the frame, {2} the part: frames × parts jobs in one run.
  parallel "${opts[@]}" -q "$luz" render "$scene" --part "{2}/$parts" -D "$define={1}" \
    "${threads[@]}" -q "$@" -o "$out/frame-{1}/part-{2}.exr" ::: $frames ::: $(seq 0 $((parts - 1)))
  for f in $frames; do
    "$luz" merge "$out/frame-$f"/part-*.exr -o "$out/frame-$f.exr"
  done
fi
