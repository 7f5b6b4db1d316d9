#!/usr/bin/env bash
# make demo: generate the seed variant, render the bundled Cornell box on
# OpenGL and Vulkan, diff them, and print where to look: the overview
# sheets, the report and the diff verdict. The commands' own output goes to
# DEMO_OUT/demo.log (shown only when a step fails), so those lines stand out.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
RSMC="$BUILD/rsmc"
OUT=${DEMO_OUT:-$BUILD/demo}
SIZE=${DEMO_SIZE:-512}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
LOG="$OUT/demo.log"
: >"$LOG"
t0=$(date +%s)

# step LABEL CMD... : runs CMD into the log; a failure shows the log's tail
step() {
    local label=$1 rc
    shift
    printf '  %-34s' "$label"
    echo "\$ $*" >>"$LOG"
    "$@" >>"$LOG" 2>&1
    rc=$?
    if [ $rc -ne 0 ] && [ "$label" != "diff gl vk" ]; then
        echo "FAILED (exit $rc)"
        tail -5 "$LOG" | sed 's/^/    | /' >&2
        echo "demo: failed; the whole log is $LOG" >&2
        exit $rc
    fi
    [ $rc -eq 0 ] && echo "done" || echo "exit $rc"
    return $rc
}

echo "rsmc demo (${SIZE}x${SIZE}, log: $LOG)"
step "gen: seed variant" "$RSMC" gen --preset seed -o "$OUT/shaders"
for be in gl vk; do
    step "run: Cornell box on $be" "$RSMC" run --shaders "$OUT/shaders" --backend "$be" \
        scenes/cornell-box/cornell.ini -W "$SIZE" -H "$SIZE" -o "$OUT/run-$be"
done
step "diff gl vk" "$RSMC" diff "$OUT/run-gl" "$OUT/run-vk" -o "$OUT/diff-gl-vk"
rc=$?
summary=$(grep '^diff: ' "$LOG" | tail -1)
case $rc in
    0) verdict="gl and vk agree within tolerance (${summary:-diff exit 0})" ;;
    1) verdict="gl and vk DIFFER beyond tolerance (${summary:-diff exit 1}; see the report)" ;;
    *) verdict="diff failed (exit $rc), see $LOG" ;;
esac
echo
echo "overview (gl):  $OUT/run-gl/overview.png"
echo "overview (vk):  $OUT/run-vk/overview.png"
echo "report:         $OUT/diff-gl-vk/report.html"
echo "diff verdict:   $verdict"
echo "($(($(date +%s) - t0)) s)"
exit $rc
