#!/usr/bin/env bash
# One fuzzing campaign of a target: libFuzzer in fork mode (one worker; a crash, timeout or OOM
# is saved under artifacts/<target>/ and the run goes on), the corpus growing in
# corpus-work/<target>/ from corpus/<target>/ and seeds/<target>/. Wall and CPU time go to
# logs/<target>.time, libFuzzer's output to logs/<target>.log.
# Usage (from fuzz/, after `cargo fuzz build -s none --release`): ./campaign.sh TARGET SECONDS
set -euo pipefail
t=$1
secs=$2
bin=target/x86_64-unknown-linux-gnu/release/$t
mkdir -p "corpus-work/$t" "artifacts/$t" logs
cp -n "corpus/$t"/* "corpus-work/$t"/ 2>/dev/null || true
exec nice -n 19 /usr/bin/time -v -o "logs/$t.time" "$bin" "corpus-work/$t" "seeds/$t" \
    -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -rss_limit_mb=2048 -timeout=10 -max_total_time="$secs" \
    -artifact_prefix="artifacts/$t/" -print_final_stats=1 >"logs/$t.log" 2>&1
