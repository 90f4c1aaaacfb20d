#!/usr/bin/env bash
# One part of one frame of a luz farm render, as a task of a Slurm job array (submit.sh submits
# it): array task i renders part i mod PARTS of frame FIRST_FRAME + i div PARTS into
# OUT/frame-F/part-K.exr. The arguments are `luz render` options (--spp 4096, --time 50m, …).
#
# From the environment (submit.sh exports them): LUZ (the binary; default luz on PATH), SCENE,
# OUT, PARTS, FIRST_FRAME, FRAME_DEFINE (the scene's <default> that selects the frame; empty for
# a single frame).
#SBATCH --job-name=luz-render
# SIGINT to luz 120 s before the time limit: it stops and writes the samples it holds (the part
# then exits 130, a failed task, and `luz merge` names the samples still to render).
#SBATCH --signal=B:INT@120
set -euo pipefail
i=${SLURM_ARRAY_TASK_ID:?run this as a Slurm job array (see submit.sh)}
part=$((i % PARTS))
frame=$((FIRST_FRAME + i / PARTS))
dir="$OUT/frame-$frame"
mkdir -p "$dir"
define=()
if [ -n "${FRAME_DEFINE:-}" ]; then define=(-D "$FRAME_DEFINE=$frame"); fi
echo "task $i on $(hostname -s): frame $frame, part $part/$PARTS, ${SLURM_CPUS_PER_TASK:-1} threads"
# exec: the batch shell becomes luz, so --signal=B:INT reaches it.
exec "${LUZ:-luz}" render "$SCENE" --part "$part/$PARTS" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  -q "${define[@]}" "$@" -o "$dir/part-$part.exr"
