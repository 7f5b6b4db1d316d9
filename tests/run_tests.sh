#!/usr/bin/env bash
# Runs every unit test binary (cmocka, TAP output) and every CLI test script
# (tests/cli/*.sh, TAP-like "ok - NAME" / "not ok - NAME" lines), then prints
# "N skipped" and, last, the summary line "N passed, N failed" (CI reads it).
# A TAP skip ("ok ... # SKIP reason", cmocka's skip() included) is counted as
# skipped, not passed: a test that did not run proves nothing.
# Usage: BUILD=build bash tests/run_tests.sh [FILTER]...
# (runs the tests whose name, e.g. test_scene or cli_gen, contains a FILTER)
set -u
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
export BUILD RSMC="$PWD/$BUILD/rsmc" ROOT="$PWD"
export CMOCKA_MESSAGE_OUTPUT=TAP
FILTERS=("$@")
# wanted NAME : no FILTER given, or NAME contains one of them
wanted() {
    [ ${#FILTERS[@]} -eq 0 ] && return 0
    local f
    for f in "${FILTERS[@]}"; do [[ "$1" == *"$f"* ]] && return 0; done
    return 1
}
LOGDIR="$BUILD/test-logs"
mkdir -p "$LOGDIR"
passed=0 failed=0 skipped=0
failures=()
# TAP's directive "# SKIP" (any case, the word may go on: "# skipped"). The
# CLI tests write "ok - NAME # SKIP REASON"; cmocka's skip() writes
# "not ok N # SKIP NAME" and exits 0: a skip either way, neither pass nor fail.
SKIP_DIR='#[[:space:]]*[Ss][Kk][Ii][Pp]'
# count_log LOG : prints "PASSED FAILED SKIPPED" for one TAP log
count_log() {
    local ok nok s_ok s_nok
    ok=$(grep -cE '^ok( |$)' "$1")
    nok=$(grep -cE '^not ok( |$)' "$1")
    s_ok=$(grep -cE "^ok( |$).*$SKIP_DIR" "$1")
    s_nok=$(grep -cE "^not ok( |$).*$SKIP_DIR" "$1")
    echo "$((ok - s_ok)) $((nok - s_nok)) $((s_ok + s_nok))"
}
run_one() { # NAME CMD...
    local name=$1; shift
    local log="$LOGDIR/$name.log" t0 t1 rc p f s
    t0=$(date +%s)
    timeout 1200 "$@" >"$log" 2>&1
    rc=$?
    t1=$(date +%s)
    read -r p f s < <(count_log "$log")
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        f=1
        echo "not ok - $name exited with status $rc" >>"$log"
    fi
    passed=$((passed + p)); failed=$((failed + f)); skipped=$((skipped + s))
    printf '%-28s %4d passed %3d failed %3d skipped  %4ds\n' "$name" "$p" "$f" "$s" $((t1 - t0))
    if [ "$f" -gt 0 ]; then
        failures+=("$name")
        grep -E '^not ok' "$log" | grep -vE "$SKIP_DIR" | head -20 | sed 's/^/    /'
        tail -5 "$log" | sed 's/^/    | /'
    fi
    grep -E "^(not )?ok( |$).*$SKIP_DIR" "$log" | head -20 | sed 's/^/    /'
}
for t in "$BUILD"/tests/test_*; do
    [ -x "$t" ] || continue
    n=$(basename "$t")
    wanted "$n" || continue
    run_one "$n" "$t"
done
for s in tests/cli/*.sh; do
    [ -f "$s" ] || continue
    n=cli_$(basename "$s" .sh) # the name printed, so FILTER=cli_gen works
    wanted "$n" || continue
    run_one "$n" bash "$s"
done
[ ${#failures[@]} -gt 0 ] && echo "failing: ${failures[*]} (logs in $LOGDIR)"
echo "$skipped skipped"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
