#!/usr/bin/env bash
# Runs every unit test binary (cmocka, TAP output) and every CLI test script
# (tests/cli/*.sh, TAP-like "ok - NAME" / "not ok - NAME" lines), then prints
# one summary line "N passed, N failed".
# Usage: BUILD=build bash tests/run_tests.sh [FILTER]
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD RSMC="$PWD/$BUILD/rsmc" ROOT="$PWD"
export CMOCKA_MESSAGE_OUTPUT=TAP
FILTER=${1:-}
LOGDIR="$BUILD/test-logs"
mkdir -p "$LOGDIR"
passed=0 failed=0
failures=()
run_one() { # NAME CMD...
    local name=$1; shift
    local log="$LOGDIR/$name.log" t0 t1 rc p f
    t0=$(date +%s)
    timeout 1200 "$@" >"$log" 2>&1
    rc=$?
    t1=$(date +%s)
    p=$(grep -cE '^ok( |$)' "$log")
    f=$(grep -cE '^not ok( |$)' "$log")
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        f=1
        echo "not ok - $name exited with status $rc" >>"$log"
    fi
    passed=$((passed + p)); failed=$((failed + f))
    printf '%-28s %4d passed %3d failed  %4ds\n' "$name" "$p" "$f" $((t1 - t0))
    if [ "$f" -gt 0 ]; then
        failures+=("$name")
        grep -E '^not ok' "$log" | head -20 | sed 's/^/    /'
        tail -5 "$log" | sed 's/^/    | /'
    fi
}
for t in "$BUILD"/tests/test_*; do
    [ -x "$t" ] || continue
    n=$(basename "$t")
    [ -n "$FILTER" ] && [[ "$n" != *"$FILTER"* ]] && continue
    run_one "$n" "$t"
done
for s in tests/cli/*.sh; do
    [ -f "$s" ] || continue
    n=$(basename "$s" .sh)
    [ -n "$FILTER" ] && [[ "$n" != *"$FILTER"* ]] && continue
    run_one "cli_$n" bash "$s"
done
[ ${#failures[@]} -gt 0 ] && echo "failing: ${failures[*]} (logs in $LOGDIR)"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
