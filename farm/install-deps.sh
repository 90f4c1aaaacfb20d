#!/usr/bin/env bash
# Installs what the farm tests need and the machine lacks: GNU parallel (Debian's `parallel`).
# Slurm is installed by farm/slurm/local-cluster.sh when it starts. Idempotent.
set -euo pipefail
if ! command -v parallel >/dev/null; then
  if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    echo "install-deps.sh: GNU parallel is missing: install it (Debian: apt-get install parallel)" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends parallel >/dev/null
fi
echo "install-deps.sh: $(parallel --version | head -n 1)"
