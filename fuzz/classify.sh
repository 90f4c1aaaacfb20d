#!/usr/bin/env bash
# Replays each artifact of a target once and prints: file, size, the panic or abort message,
# and the first frames outside std/core/alloc (the stack top that matters).
# Usage (from fuzz/): ./classify.sh TARGET [FILES…]
t=$1; shift
files=("$@"); [ ${#files[@]} -eq 0 ] && files=(artifacts/$t/*)
for f in "${files[@]}"; do
    out=$(RUST_BACKTRACE=1 timeout 60 target/x86_64-unknown-linux-gnu/release/$t -rss_limit_mb=2048 "$f" 2>&1)
    msg=$(echo "$out" | grep -m1 -A1 "panicked at\|memory allocation of\|out-of-memory\|ERROR: libFuzzer: timeout" | tr '\n' ' ' | cut -c1-220)
    top=$(echo "$out" | grep -E "^ +[0-9]+: " | grep -v " std::\| core::\|panicking\|rust_begin\|__rustc\|alloc::\|rust_oom\|from_elem\|with_capacity" | head -3 | awk '{print $2}' | tr '\n' ' ')
    echo "$(basename $f) $(stat -c %s $f)B | $msg | $top"
done
