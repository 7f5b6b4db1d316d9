#!/usr/bin/env bash
# Runs every libFuzzer target, one after another (each is one process: the
# machine is shared), from its seeds in tests/fuzz/corpus/TARGET and the
# minimized campaign corpus tests/fuzz/campaign/TARGET.tar.xz. Crashing
# inputs are saved to tests/fuzz/crashes/ to become regression tests
# (tests/cli/fuzz_replay.sh replays them in `make test`).
#   FUZZ_SECONDS=N   each target runs N seconds (`make fuzz`, CI: 10);
#                    new inputs go to build-fuzz/corpus/TARGET
#   FUZZ_RUNS=N      campaign (`make fuzz-campaign`): each target runs N
#                    executions from a fresh work folder, then the inputs
#                    that add coverage over the seeds are merged (-merge=1)
#                    into tests/fuzz/campaign/TARGET.tar.xz (replacing it:
#                    mutated 20 KB manifests differ in a few bytes, so xz
#                    keeps the corpus small), and one row per target goes
#                    to build-fuzz/campaign.md (executions, seconds, cov,
#                    ft, corpus) for docs/BAD_INPUT.md
#   FUZZ_TARGETS="fuzz_model fuzz_specialize"  only those targets
# Exit status 1 when a target crashed (its row says so).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
BUILD=${BUILD:-build-fuzz}
SECS=${FUZZ_SECONDS:-30}
RUNS=${FUZZ_RUNS:-}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp
export RSMC_SCENES=${RSMC_SCENES:-$PWD/../shared/scenes}
OPTS=(-max_len=65536 -timeout=20 -rss_limit_mb=4096)
mkdir -p tests/fuzz/crashes
table=$BUILD/campaign.md
if [ -n "$RUNS" ]; then
    {
        echo "Campaign of $(date -u +%Y-%m-%d), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'):" \
            "\`${FUZZ_TARGETS:+FUZZ_TARGETS=\"$FUZZ_TARGETS\" }make fuzz-campaign FUZZ_CAMPAIGN_RUNS=$RUNS\`" \
            "($(nproc) cores, one target at a time)"
        echo
        echo "| target | executions | seconds | exec/s | cov | ft | corpus after the run | kept in tests/fuzz/campaign | crashes |"
        echo "|---|---|---|---|---|---|---|---|---|"
    } >"$table"
fi
# dir_size DIR : "N files, B bytes"
dir_size() {
    local n b
    n=$(find "$1" -type f | wc -l)
    b=$(find "$1" -type f -printf '%s\n' | awk '{s += $1} END {print s + 0}')
    echo "$n files, $b bytes"
}
fail=0
for bin in "$BUILD"/fuzz/fuzz_*; do
    t=$(basename "$bin")
    if [ -n "${FUZZ_TARGETS:-}" ] && [[ " $FUZZ_TARGETS " != *" $t "* ]]; then
        continue
    fi
    dirs=(tests/fuzz/corpus/"$t")
    camp=()
    if [ -f tests/fuzz/campaign/"$t".tar.xz ]; then
        rm -rf "$BUILD/campaign-prev/$t"
        mkdir -p "$BUILD/campaign-prev"
        tar -xJf tests/fuzz/campaign/"$t".tar.xz -C "$BUILD/campaign-prev"
        camp=("$BUILD/campaign-prev/$t")
    fi
    log=$BUILD/$t.log
    if [ -z "$RUNS" ]; then
        work=$BUILD/corpus/$t
        limit=(-max_total_time="$SECS")
        echo "== $t ($SECS s)"
    else
        work=$BUILD/campaign-work/$t
        rm -rf "$work"
        limit=(-runs="$RUNS")
        echo "== $t ($RUNS runs, log $log)"
    fi
    mkdir -p "$work"
    "$bin" "${limit[@]}" "${OPTS[@]}" -artifact_prefix=tests/fuzz/crashes/"$t"- \
        "$work" "${dirs[@]}" "${camp[@]}" >"$log" 2>&1
    rc=$?
    last=$(grep -E "^#[0-9]+.*(DONE|pulse|NEW|REDUCE|INITED)" "$log" | tail -1)
    if [ "$rc" -ne 0 ]; then
        echo "   FAILED: see $log and tests/fuzz/crashes/"
        fail=1
    else
        echo "$last"
    fi
    [ -z "$RUNS" ] && continue
    # the campaign row: executions and seconds from "Done N runs in S second(s)"
    runs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\1/p' "$log")
    secs=$(sed -n 's/^Done \([0-9]*\) runs in \([0-9]*\) second.*/\2/p' "$log")
    [ -z "$runs" ] && runs=$(echo "$last" | sed -n 's/^#\([0-9]*\).*/\1/p')
    cov=$(echo "$last" | sed -n 's/.* cov: \([0-9]*\).*/\1/p')
    ft=$(echo "$last" | sed -n 's/.* ft: \([0-9]*\).*/\1/p')
    rate="?"
    [ -n "$secs" ] && [ "$secs" -gt 0 ] && rate=$((runs / secs))
    # merge: start from copies of the seeds, add what adds coverage, keep only the additions
    new=$BUILD/campaign-merge/$t
    rm -rf "$new"
    mkdir -p "$new"
    cp tests/fuzz/corpus/"$t"/* "$new"/
    if "$bin" -merge=1 "${OPTS[@]}" "$new" "$work" "${camp[@]}" >"$BUILD/$t.merge.log" 2>&1; then
        for s in tests/fuzz/corpus/"$t"/*; do rm -f "$new/$(basename "$s")"; done
        mkdir -p tests/fuzz/campaign
        tar --sort=name --mtime=@0 --owner=0 --group=0 --numeric-owner -C "$BUILD/campaign-merge" \
            -cf - "$t" | xz -9 >tests/fuzz/campaign/"$t".tar.xz.tmp &&
            mv tests/fuzz/campaign/"$t".tar.xz.tmp tests/fuzz/campaign/"$t".tar.xz
        kept="$(dir_size "$new"), $(stat -c %s tests/fuzz/campaign/"$t".tar.xz) bytes as .tar.xz"
    else
        kept="merge failed: $BUILD/$t.merge.log"
        fail=1
    fi
    crashes=0
    [ "$rc" -ne 0 ] && crashes="1 (exit $rc, tests/fuzz/crashes/$t-*)"
    echo "| $t | $runs | ${secs:-?} | $rate | $cov | $ft | $(dir_size "$work") | $kept | $crashes |" >>"$table"
done
[ -n "$RUNS" ] && echo "campaign table: $table"
exit $fail
