#!/usr/bin/env bash
# tests/cli/layers.sh — the include layers (docs/DESIGN.md, "Layers"):
# scripts/check_layers.sh passes on the tree, and fails, naming the line, on
# copies with one planted upward include, one include between the peers
# gen/ and runtime/, and one include cycle.
. "$(dirname "$0")/../lib.sh"
CHECK="$ROOT/scripts/check_layers.sh"

if bash "$CHECK" "$ROOT" >"$T/out" 2>&1; then ok "layers"; else notok "layers: $(head -5 "$T/out" | tr '\n' ' ')"; fi

# plant LINE at the end of FILE in a fresh copy of the tree at $T/tree
plant() {
    rm -rf "$T/tree" && mkdir -p "$T/tree"
    cp -r "$ROOT/gen" "$ROOT/runtime" "$ROOT/src" "$ROOT/tests" "$T/tree/"
    echo "$2" >>"$T/tree/$1"
}
plant src/util.h '#include "diffcore.h"'
n=$(grep -c '' "$T/tree/src/util.h")
check_exit "an upward include fails the check" 1 bash "$CHECK" "$T/tree"
check "it names file, line and layers" \
    grep -q "^src/util.h:$n: includes diffcore.h (layer 3 tools) from layer 0 base$" "$T/out"
plant gen/compile.c '#include "backend.h"'
check_exit "an include between gen/ and runtime/ fails the check" 1 bash "$CHECK" "$T/tree"
check "it names the peers" grep -q '^gen/compile.c:[0-9]*: includes backend.h (layer 2 runtime) from layer 2 gen' "$T/out"
plant src/diffcore.h '#include "report.h"'
check_exit "an include cycle fails the check" 1 bash "$CHECK" "$T/tree"
check "it names the cycle" grep -q 'include cycle src/diffcore -> src/report -> src/diffcore' "$T/out"
