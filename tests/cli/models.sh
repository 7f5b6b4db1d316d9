#!/usr/bin/env bash
# Models that crash assimp or are damaged (issue 23; docs/BAD_INPUT.md,
# "models"): `rsmc run` either loads the model (exit 0) or exits 2 with ONE
# stderr line naming the file. No signal reaches the user: assimp runs in
# a child process (src/scene_import.c) whose crash, hang or runaway
# allocation is that one line. The many damaged copies are
# tests/test_model_damage.c; here the command end to end, on the crash
# inputs and a few cut copies of each format.
source "$(dirname "$0")/../lib.sh"
M=$ROOT/tests/data/models
cd "$T" || exit 2
if ! "$RSMC" gen --preset seed --set rsm.size=16 -o sh >"$T/gen.out" 2>&1; then
    notok "models: cannot generate shaders: $(head -c 300 "$T/gen.out")"
    exit 1
fi
run() { "$RSMC" run --shaders sh --backend null -W 8 -H 8 "$@"; }

# the PLY of the issue: its header is refused before assimp sees it
check_err model_assimp_crash_ply "assimp-crash\\.ply:1: cannot load: PLY header: first line 'plY', want 'ply'$" \
    run "$M/assimp-crash.ply" -o r
# the same bytes without the words that make assimp try its OBJ reader, as
# .dat: no pre-check knows the extension, assimp's PLY reader takes it by
# its signature and crashes, in the child
check_err model_importer_crash 'assimp-crash\.dat: cannot load: the importer crashed \(signal 11\)$' \
    run "$M/assimp-crash.dat" -o r
CORNELL_OBJ=$ROOT/scenes/cornell-box/CornellBox-Original.obj
check_err model_importer_timeout \
    'CornellBox-Original\.obj: cannot load: the importer timed out after 1e-06 s \(RSMC_IMPORT_TIMEOUT_S\)$' \
    env RSMC_IMPORT_TIMEOUT_S=0.000001 "$RSMC" run --shaders sh --backend null -W 8 -H 8 "$CORNELL_OBJ" -o r
check_err model_importer_memory \
    'CornellBox-Original\.obj: cannot load: the importer ran out of memory \(limit 1 MiB, RSMC_IMPORT_MEMORY_MB\)$' \
    env RSMC_IMPORT_MEMORY_MB=1 "$RSMC" run --shaders sh --backend null -W 8 -H 8 "$CORNELL_OBJ" -o r
check_err model_import_bad_timeout 'RSMC_IMPORT_TIMEOUT_S=soon: want seconds in \(0, 1000000\]$' \
    env RSMC_IMPORT_TIMEOUT_S=soon "$RSMC" run --shaders sh --backend null -W 8 -H 8 "$CORNELL_OBJ" -o r
check_exit model_import_in_process 0 \
    env RSMC_IMPORT_INPROCESS=1 "$RSMC" run --shaders sh --backend null -W 8 -H 8 "$CORNELL_OBJ" -o r_here
if [ -e r ]; then notok "model_import_nothing_left: a failed load left r behind"; else ok model_import_nothing_left; fi

# verdict NAME FILE : exit 0, or exit 2 with one line naming FILE; a signal
# (exit > 128) or anything else fails. Prints nothing when fine.
bad_verdicts=0
verdict() {
    local name=$1 f=$2 out=$T/v_out
    rm -rf "$out"
    run "$f" -o "$out" >/dev/null 2>"$T/v.err"
    local rc=$? lines
    lines=$(grep -c '' "$T/v.err")
    if [ "$rc" -eq 0 ] || { [ "$rc" -eq 2 ] && [ "$lines" -eq 1 ] && grep -qF "$(basename "$f")" "$T/v.err"; }; then
        return 0
    fi
    bad_verdicts=$((bad_verdicts + 1))
    notok "$name: exit $rc, $lines lines: $(head -c 300 "$T/v.err")"
}

# every input fuzz_model crashed on, and its other regression inputs, as
# the file the fuzz target writes (first byte mod 4: obj ply gltf glb)
exts=(obj ply gltf glb)
n=0
for c in "$ROOT"/tests/fuzz/crashes/fuzz_model-*; do
    [ -f "$c" ] || continue
    e=${exts[$(($(head -c 1 "$c" | od -An -tu1) % 4))]}
    tail -c +2 "$c" >"crash_$n.$e"
    verdict "model_fuzz_regression $(basename "$c")" "crash_$n.$e"
    n=$((n + 1))
done
[ "$n" -gt 0 ] && [ "$bad_verdicts" -eq 0 ] && ok "model_fuzz_regressions ($n inputs: loaded, or one line)"
[ "$n" -gt 0 ] || notok "model_fuzz_regressions: no tests/fuzz/crashes/fuzz_model-* found"

# each small model cut at a quarter, half and three quarters
bad_verdicts=0
n=0
for f in "$ROOT"/scenes/cornell-box/CornellBox-Original.obj "$M"/tetra_le.ply "$M"/tetra_be.ply \
    "$M"/tetra_ascii.ply "$M"/quad.gltf "$M"/quad_ext.gltf "$M"/quad.glb; do
    size=$(stat -c %s "$f")
    for q in 1 2 3; do
        d=cut_$n
        mkdir -p "$d"
        cp "$(dirname "$f")"/* "$d"/ 2>/dev/null
        head -c $((size * q / 4)) "$f" >"$d/$(basename "$f")"
        verdict "model_cut $(basename "$f") at $q/4" "$d/$(basename "$f")"
        n=$((n + 1))
    done
done
[ "$bad_verdicts" -eq 0 ] && ok "model_cuts ($n cut models: loaded, or one line)"
