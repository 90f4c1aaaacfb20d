#!/usr/bin/env bash
# Renders a scene (or a sequence of frames) on a Slurm cluster as one job array of
# frames × parts, then merges each frame in a job that depends on the whole array (-d afterok).
#
#   farm/slurm/submit.sh --scene S.xml --out DIR --parts N [--frames A-B [--frame-define NAME]]
#       [--cpus C] [--wait] [--sbatch OPTION]... [-- LUZ RENDER OPTIONS]
#
#   --parts N          parts per frame (array tasks per frame)
#   --frames A-B       frames A to B: each passes -D NAME=frame (NAME: --frame-define, default
#                      "frame", a <default> of the scene); without it, one frame (frame-0)
#   --cpus C           CPUs per part (--cpus-per-task; luz runs --threads $SLURM_CPUS_PER_TASK)
#   --wait             wait for the merge and fail unless every task completed
#   --sbatch OPTION    passed to both sbatch calls (e.g. --partition=render, --time=02:00:00)
#   after --            luz render options: --spp 4096 (split by sample ranges) or --time 50m
#                      (each part renders whole sample sets until its budget)
#
# Output: DIR/frame-F/part-K.exr, DIR/frame-F.exr (+ .png), logs in DIR/logs. The paths must be
# on a filesystem every node mounts at the same place. LUZ names the luz binary (default: luz
# on PATH, resolved here so that every node runs the same one).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
scene= out= parts= frames= define=frame cpus=1 wait= sbatch_extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --parts) parts=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --frame-define) define=$2; shift 2 ;;
    --cpus) cpus=$2; shift 2 ;;
    --wait) wait=1; shift ;;
    --sbatch) sbatch_extra+=("$2"); shift 2 ;;
    --) shift; break ;;
    *) echo "submit.sh: unknown option '$1' (see the comment at the top of $0)" >&2; exit 2 ;;
  esac
done
if [ -z "$scene" ] || [ -z "$out" ] || [ -z "$parts" ]; then
  echo "usage: $0 --scene S.xml --out DIR --parts N [--frames A-B] [--cpus C] [--wait] [-- luz render options]" >&2
  exit 2
fi
[ -f "$scene" ] || { echo "submit.sh: no scene file '$scene'" >&2; exit 2; }
LUZ=$(command -v "${LUZ:-luz}") || { echo "submit.sh: no luz binary (set LUZ)" >&2; exit 2; }
if [ -n "$frames" ]; then
  first=${frames%-*} last=${frames#*-}
  FRAME_DEFINE=$define
else
  first=0 last=0
  FRAME_DEFINE=
fi
nframes=$((last - first + 1))
tasks=$((nframes * parts))
SCENE=$(realpath "$scene")
OUT=$(realpath -m "$out")
mkdir -p "$OUT/logs"
export LUZ SCENE OUT PARTS=$parts FIRST_FRAME=$first FRAME_DEFINE

render=$(sbatch --parsable --array="0-$((tasks - 1))" --cpus-per-task="$cpus" \
  --output="$OUT/logs/render-%A_%a.out" "${sbatch_extra[@]}" "$here/render.sbatch" "$@")
render=${render%%;*}
merge=$(sbatch --parsable --array="0-$((nframes - 1))" --dependency="afterok:$render" \
  --kill-on-invalid-dep=yes --output="$OUT/logs/merge-%A_%a.out" "${sbatch_extra[@]}" \
  "$here/merge.sbatch")
merge=${merge%%;*}
echo "render job $render: $tasks tasks (frames $first-$last × $parts parts, $cpus CPUs each)"
echo "merge job $merge: $nframes tasks, after job $render succeeds (afterok)"
[ -z "$wait" ] && exit 0

while [ -n "$(squeue -h -j "$render,$merge" -o %i 2>/dev/null)" ]; do sleep 0.5; done
# sbatch --wait and squeue do not tell a cancelled job from a finished one: ask for each task.
bad=$(for j in "$render" "$merge"; do scontrol show job "$j" -o; done 2>/dev/null | grep -v 'JobState=COMPLETED' \
  | sed -E 's/.*JobId=([0-9]+).*ArrayTaskId=([0-9]+).*JobState=([A-Z_]+).*Reason=([^ ]*).*/job \1 task \2: \3 (\4)/' || true)
if [ -n "$bad" ]; then
  echo "submit.sh: not every task completed:" >&2
  echo "$bad" >&2
  exit 1
fi
echo "all $tasks render tasks and $nframes merge tasks completed"
