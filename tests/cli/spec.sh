#!/usr/bin/env bash
# tests/cli/spec.sh — `gen --mode spec` (issue 14): the triple check
# baked = spec = dynamic, and what spec mode promises on its own.
#
# For the seed preset and two variants far from the defaults (the spec
# module's defaults are the default variant's, so only those show that the
# runtime applies the constants), on the Cornell box at 64x64, rsm.size 128:
# gen in baked, spec and dynamic mode; run each on vk (--validate: the
# Khronos layer must stay silent) and gl-spirv; `rsmc diff` baked-spec and
# dynamic-spec must pass on each backend, and baked-spec must be
# bit-identical (`diff --same`): the driver folds the constants before it
# optimizes, so it sees what the baked text says (measured on lavapipe and
# llvmpipe; dynamic-spec is not always, e.g. variant b's pow). Where
# dynamic and spec are bit-identical a "# ..." line says so.
# Negative checks: a spec manifest with one constant's value off, or with
# one id off (a constant the module does not declare, so it keeps its
# default), must FAIL the diff against baked; one RSM sample fewer stays
# within the typed lighting tolerance at 64x64 (max abs 0.0044), so that
# one must fail `diff --same`. The GLSL backend refuses a spec manifest
# (one line, exit 2).
. "$(dirname "$0")/../lib.sh"

CORNELL="$ROOT/scenes/cornell-box/cornell.ini"
declare -A VSET=(
    [seed]=""
    [a]="rsm.samples=64 ssao.kernel=16 pcss.mode=pcf rsm.radius=0.12 lighting.ambient=0.5"
    [b]="rsm.enabled=false pcss.mode=hard pcss.samples=17 ssao.power=2 blur.size=3"
)
VARIANTS=(seed a b)
MODES=(baked spec dynamic)
BACKENDS=(vk gl-spirv)

gen() { # VARIANT MODE OUT
    local sets=(--preset seed --set rsm.size=128) s
    for s in ${VSET[$1]}; do sets+=(--set "$s"); done
    "$RSMC" gen "${sets[@]}" --mode "$2" --no-cache -o "$3" >"$3.out" 2>&1
}
run() { # SHADERS BACKEND OUT
    local extra=()
    [ "$2" = vk ] && extra=(--validate)
    "$RSMC" run --shaders "$1" --backend "$2" "${extra[@]}" "$CORNELL" -W 64 -H 64 -o "$3" >"$3.out" 2>&1 &&
        ! grep -q 'VUID\|Validation' "$3.out"
}
diff_ok() { "$RSMC" diff "$@" >"$T/diff.out" 2>&1; } # [--same] RUN_A RUN_B

for v in "${VARIANTS[@]}"; do
    for m in "${MODES[@]}"; do
        check "$v/$m gen" gen "$v" "$m" "$T/$v.$m"
        for b in "${BACKENDS[@]}"; do
            check "$v/$m run $b" run "$T/$v.$m" "$b" "$T/$v.$m.$b"
        done
    done
    for b in "${BACKENDS[@]}"; do
        for ref in baked dynamic; do
            if diff_ok "$T/$v.$ref.$b" "$T/$v.spec.$b"; then
                ok "$v $b: $ref = spec"
            else
                notok "$v $b: $ref = spec: $(grep -E 'FAIL|^diff:' "$T/diff.out" | head -3 | tr '\n' ';')"
            fi
        done
        check "$v $b: baked and spec bit-identical" diff_ok --same "$T/$v.baked.$b" "$T/$v.spec.$b"
        same_exrs "$T/$v.dynamic.$b" "$T/$v.spec.$b" "$T/$v.spec" >/dev/null &&
            echo "# $v $b: dynamic and spec bit-identical"
    done
done

# one module, many variants: the SPIR-V does not depend on the constants
for f in spv/vk/lighting.frag.spv spv/gl/ssao.frag.spv; do
    check "spec $f same bytes for seed and a" cmp -s "$T/seed.spec/$f" "$T/a.spec/$f"
done
check "spec manifest lists RSM_SAMPLES = 64 (id 1)" python3 -c '
import json, sys
c = {e["name"]: e for e in json.load(open(sys.argv[1]))["constants"]}
e = c["RSM_SAMPLES"]
sys.exit(0 if (e["id"], e["type"], e["value"]) == (1, "int", 64) else 1)' "$T/a.spec/manifest.json"

# a spec sweep: one module for every variant, each manifest with its own values
if "$RSMC" gen --preset seed --mode spec --no-cache --sweep rsm.samples=8,9 --sweep ssao.kernel=4,5 \
    -o "$T/sweep" >"$T/sweep.out" 2>&1; then
    same=1
    for v in v001 v002 v003; do
        cmp -s "$T/sweep/v000/spv/vk/lighting.frag.spv" "$T/sweep/$v/spv/vk/lighting.frag.spv" || same=0
        cmp -s "$T/sweep/v000/spv/gl/ssao.frag.spv" "$T/sweep/$v/spv/gl/ssao.frag.spv" || same=0
    done
    check "spec sweep: one module for the 4 variants" test "$same" = 1
    check "spec sweep: v003 has rsm.samples 9, ssao.kernel 5" python3 -c '
import json, sys
c = {e["name"]: e["value"] for e in json.load(open(sys.argv[1]))["constants"]}
sys.exit(0 if (c["RSM_SAMPLES"], c["SSAO_KERNEL_SIZE"]) == (9, 5) else 1)' "$T/sweep/v003/manifest.json"
else
    notok "spec sweep: $(head -c 300 "$T/sweep.out")"
fi

# the module cache: spec modules outlive the run. A sweep of other values
# with a warm cache compiles nothing (no module file is added) and writes the
# bytes a --no-cache run writes; a module file whose words are damaged is
# compiled again, and the output stays the same.
MC="$T/mcache"
mgen() { XDG_CACHE_HOME="$MC" "$RSMC" gen --preset seed --mode spec "$@" >"$T/mgen.out" 2>&1; }
if mgen --sweep rsm.samples=8,9 --sweep ssao.kernel=4,5 -o "$T/mc1" &&
    mgen --sweep rsm.samples=10,11 --sweep ssao.kernel=6,7 -o "$T/mc2"; then
    n1=$(ls "$MC/rsmc/modules" | wc -l)
    check "module cache: the first spec sweep stored its modules ($n1)" test "$n1" -ge 10
    inodes() { ls -i "$MC/rsmc/modules" | sort -k2; }
    before=$(inodes)
    mgen --sweep rsm.samples=12,13 -o "$T/mc3"
    check "module cache: a sweep of other values adds none" test "$(ls "$MC/rsmc/modules" | wc -l)" = "$n1"
    # a module compiled again would be stored again (a rename: a new inode)
    check "module cache: ... and reads every module instead of compiling it" test "$(inodes)" = "$before"
    check_exit "module cache: gen --no-cache of the second sweep" 0 "$RSMC" gen --preset seed --mode spec \
        --no-cache --sweep rsm.samples=10,11 --sweep ssao.kernel=6,7 -o "$T/mc2n"
    check "module cache: warm output = --no-cache output, byte for byte" diff -r "$T/mc2" "$T/mc2n"
    for f in "$MC"/rsmc/modules/*.mod; do
        python3 -c 'import sys; p = sys.argv[1]; d = bytearray(open(p, "rb").read()); d[-8:] = b"\xff" * 8; open(p, "wb").write(d)' "$f"
    done
    rm -rf "$MC"/rsmc/[0-9a-f]*-* # the variant entries, so gen reaches the modules
    if mgen --sweep rsm.samples=10,11 --sweep ssao.kernel=6,7 -o "$T/mc4"; then
        check "module cache: damaged modules are compiled again (same bytes)" diff -r "$T/mc4" "$T/mc2n"
        # one damaged module (one this sweep reads: just rewritten): one
        # warning line, the same bytes, and the file replaced
        f1=$(ls -t "$MC"/rsmc/modules/*.mod | head -1)
        python3 -c 'import sys; p = sys.argv[1]; d = bytearray(open(p, "rb").read()); d[-20] ^= 4; open(p, "wb").write(d)' "$f1"
        cp "$f1" "$T/damaged.mod"
        rm -rf "$MC"/rsmc/[0-9a-f]*-*
        mgen --sweep rsm.samples=10,11 --sweep ssao.kernel=6,7 -o "$T/mc5"
        nw=$(grep -c 'warning: gen: module cache file .* is damaged' "$T/mgen.out")
        check "module cache: one damaged module, one warning ($nw) naming it" \
            bash -c "[ $nw -eq 1 ] && grep -qF '$f1' '$T/mgen.out' && [ \$(grep -c '' '$T/mgen.out') -eq 1 ]"
        check "module cache: ... same bytes as --no-cache" diff -r "$T/mc5" "$T/mc2n"
        rm -rf "$MC"/rsmc/[0-9a-f]*-*
        mgen --sweep rsm.samples=10,11 --sweep ssao.kernel=6,7 -o "$T/mc6"
        check "module cache: ... and the file repaired (no warning next time)" \
            bash -c "! grep -q warning '$T/mgen.out' && ! cmp -s '$f1' '$T/damaged.mod'"
    else
        notok "module cache: gen with damaged modules failed: $(head -c 300 "$T/mgen.out")"
    fi
else
    notok "module cache: spec sweeps failed: $(head -c 300 "$T/mgen.out")"
fi

# tamper NAME FIELD DELTA : a copy of a.spec with constant NAME's FIELD moved by DELTA
tamper() {
    local out="$T/a.spec.$1.$2"
    cp -r "$T/a.spec" "$out"
    python3 - "$out/manifest.json" "$1" "$2" "$3" <<'PY'
import json, sys
path, name, field, delta = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
m = json.load(open(path))
for e in m["constants"]:
    if e["name"] == name:
        e[field] += delta
json.dump(m, open(path, "w"), indent=2)
PY
    echo "$out"
}
for t in "SSAO_KERNEL_SIZE value -1" "LIGHTING_AMBIENT id 1" "RSM_SAMPLES value -1 --same"; do
    set -- $t
    sh=$(tamper "$1" "$2" "$3")
    for b in "${BACKENDS[@]}"; do
        if run "$sh" "$b" "$sh.$b"; then
            check_exit "a $b: $1 $2 off by $3 fails the diff ${4:-}" 1 "$RSMC" diff ${4:-} "$T/a.baked.$b" "$sh.$b"
        else
            notok "a $b: $1 $2 off by $3: run failed: $(head -c 200 "$sh.$b.out")"
        fi
    done
done

check_err "gl backend refuses a spec manifest" 'mode=spec.*want --backend vk or gl-spirv' \
    "$RSMC" run --shaders "$T/seed.spec" --backend gl "$CORNELL" -W 64 -H 64 -o "$T/gl"
check_err "gen --mode spec --glsl 410 refused" 'glsl 410 with --mode spec' \
    "$RSMC" gen --preset seed --mode spec --glsl 410 --no-cache -o "$T/g410"
check_err "gen --mode nonsense refused" 'want baked, dynamic or spec' \
    "$RSMC" gen --preset seed --mode nonsense --no-cache -o "$T/gbad"
