#!/usr/bin/env bash
# Runs every libFuzzer target for FUZZ_SECONDS each, from its seed corpus in
# tests/fuzz/corpus/TARGET (new inputs go to build-fuzz/corpus/TARGET).
# Crashing inputs are saved to tests/fuzz/crashes/ to become regression tests
# (tests/cli/fuzz_replay.sh replays them in `make test`).
# FUZZ_TARGETS="fuzz_model fuzz_specialize" runs only those targets. Targets
# run one after another (each is single-process: the machine is shared).
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build-fuzz}
SECS=${FUZZ_SECONDS:-30}
export ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp
export RSMC_SCENES=${RSMC_SCENES:-$PWD/../shared/scenes}
mkdir -p tests/fuzz/crashes
fail=0
for bin in "$BUILD"/fuzz/fuzz_*; do
    t=$(basename "$bin")
    if [ -n "${FUZZ_TARGETS:-}" ] && [[ " $FUZZ_TARGETS " != *" $t "* ]]; then
        continue
    fi
    work="$BUILD/corpus/$t"
    mkdir -p "$work"
    seed="tests/fuzz/corpus/$t"
    echo "== $t ($SECS s)"
    if ! "$bin" -max_total_time="$SECS" -max_len=65536 -timeout=20 -rss_limit_mb=4096 \
        -artifact_prefix=tests/fuzz/crashes/"$t"- "$work" $( [ -d "$seed" ] && echo "$seed" ) \
        >"$BUILD/$t.log" 2>&1; then
        echo "   FAILED: see $BUILD/$t.log and tests/fuzz/crashes/"
        fail=1
    else
        grep -E "^#[0-9]+.*(DONE|pulse)" "$BUILD/$t.log" | tail -1
    fi
done
exit $fail
