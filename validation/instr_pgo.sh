#!/usr/bin/env bash
# Render instructions of a luz binary whose render loop has no symbol of its own (the PGO and
# `dist` builds: fat LTO inlines `luz_render::renderer::render`), one thread (callgrind):
#   validation/instr_pgo.sh BINARY SPP SCENE...
# prints per scene the program's total instructions at 2·SPP minus those at SPP: the cost of
# SPP samples, with the load and the output cancelled. For release builds `instr.sh` is exact.
set -euo pipefail
bin=$1 spp=$2; shift 2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for scene in "$@"; do
  t=()
  for s in "$spp" $((2 * spp)); do
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" "$bin" render "$scene" --spp "$s" \
      --threads 1 -q -o "$tmp/x.exr" >/dev/null 2>&1
    t+=("$(callgrind_annotate "$tmp/cg" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}')")
  done
  printf '%-45s %14d\n' "$scene" $((t[1] - t[0]))
done
