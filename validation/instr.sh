#!/usr/bin/env bash
# Render instructions of a luz binary on scenes, one thread (valgrind's callgrind):
#   validation/instr.sh BINARY SPP SCENE...
# prints per scene the instructions of `luz_render::renderer::render` (inclusive: the render
# loop, not the load). The count is deterministic for a given binary, scene and
# spp, so two binaries compare exactly where the noisy machine's timings cannot.
set -euo pipefail
bin=$1 spp=$2; shift 2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for scene in "$@"; do
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" "$bin" render "$scene" --spp "$spp" \
    --threads 1 -q -o "$tmp/x.exr" >/dev/null 2>&1
  ir=$(callgrind_annotate --inclusive=yes "$tmp/cg" 2>/dev/null \
    | awk '/luz_render::renderer::render \[/ && !n++ {gsub(",","",$1); print $1}')
  printf '%-45s %14s\n' "$scene" "$ir"
done
