#!/usr/bin/env bash
# Merges the parts of one frame (array task f: frame FIRST_FRAME + f) into OUT/frame-F.exr and
# its PNG preview; submit.sh runs it after the render array succeeded (-d afterok). The
# arguments are `luz merge` options (e.g. --partial).
#SBATCH --job-name=luz-merge
set -euo pipefail
frame=$((FIRST_FRAME + ${SLURM_ARRAY_TASK_ID:-0}))
exec "${LUZ:-luz}" merge "$OUT/frame-$frame"/part-*.exr -o "$OUT/frame-$frame.exr" "$@"
