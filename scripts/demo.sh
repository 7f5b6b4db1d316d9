#!/usr/bin/env bash
# make demo: generate the seed variant, render the bundled Cornell box on
# OpenGL and Vulkan, diff them, and print the report's path.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
RSMC="$BUILD/rsmc"
OUT=${DEMO_OUT:-$BUILD/demo}
SIZE=${DEMO_SIZE:-512}
mkdir -p "$OUT"
echo "== gen: seed variant -> $OUT/shaders"
"$RSMC" gen --preset seed -o "$OUT/shaders"
for be in gl vk; do
    echo "== run: Cornell box on $be (${SIZE}x${SIZE})"
    "$RSMC" run --shaders "$OUT/shaders" --backend "$be" scenes/cornell-box/cornell.ini \
        -W "$SIZE" -H "$SIZE" -o "$OUT/run-$be"
done
echo "== diff: gl vs vk"
set +e
"$RSMC" diff "$OUT/run-gl" "$OUT/run-vk" -o "$OUT/diff-gl-vk"
rc=$?
set -e
echo "overview: $OUT/run-gl/overview.png"
echo "report: $(cd "$OUT/diff-gl-vk" && pwd)/report.html"
exit $rc
