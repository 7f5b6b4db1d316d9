#!/bin/bash
# tests/cli/perf.sh — the optimizations of docs/PERF.md keep the images right:
# ssao.scale = 0.5 / 0.25 (half/quarter-resolution ssao pass, full-resolution
# blur) on gl and vk, checked by rsmc ref and rsmc diff; and the GL SPIR-V
# modules of a baked variant keep the arrays as globals (not the const
# copies that made gl-spirv 10x slower).
. "$(dirname "$0")/../lib.sh"

SCENE=$ROOT/scenes/cornell-box/cornell.ini
W=70 H=45 # odd sizes: ceil(70/2) x ceil(45/2) = 35 x 23, ceil(/4) = 18 x 12

# PNG width and height ("W H") from the IHDR chunk
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{print $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'; }

check_err "ssao.scale=0.3 rejected" "ssao.scale=0.3: out of range, want 0.25\|0.5\|1" \
    "$RSMC" gen --no-cache --set ssao.scale=0.3 -o "$T/bad"
check "bad ssao.scale leaves no DIR" test ! -e "$T/bad"

for sc in 0.5 0.25; do
    case $sc in 0.5) kind=screen_half sw=35 sh=23 ;; *) kind=screen_quarter sw=18 sh=12 ;; esac
    SH=$T/sh$sc
    check_exit "gen ssao.scale=$sc" 0 "$RSMC" gen --no-cache --set ssao.scale=$sc --set rsm.size=128 -o "$SH"
    if grep -q "\"size\":	\"$kind\"" "$SH/manifest.json" && grep -q '"ssao.scale":	'"$sc" "$SH/manifest.json"; then
        ok "manifest: ssao pass size $kind, ssao.scale $sc"
    else notok "manifest: ssao pass size $kind, ssao.scale $sc"; fi
    for be in gl vk; do
        out=$T/run-$be-$sc
        check_exit "run $be ssao.scale=$sc" 0 "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W $W -H $H -o "$out"
        got=$(png_size "$out/png/ssao.ao.png")
        if [ "$got" = "$sw $sh" ]; then ok "$be $sc: ssao.ao is ${sw}x$sh"; else notok "$be $sc: ssao.ao is ${sw}x$sh (got $got)"; fi
        got=$(png_size "$out/png/blur.ao.png")
        if [ "$got" = "$W $H" ]; then ok "$be $sc: blur.ao is full size"; else notok "$be $sc: blur.ao is full size (got $got)"; fi
        got=$(png_size "$out/png/lighting.color.png")
        if [ "$got" = "$W $H" ]; then ok "$be $sc: lighting.color is full size"; else notok "$be $sc: lighting.color is full size (got $got)"; fi
        "$RSMC" ref "$out" >"$T/ref.out" 2>&1
        rc=$?
        if [ $rc -eq 0 ] && grep -q "ref: ssao PASS .* blur PASS .* lighting PASS" "$T/ref.out"; then
            ok "ref passes on $be ssao.scale=$sc"
        else notok "ref passes on $be ssao.scale=$sc (exit $rc: $(tail -1 "$T/ref.out"))"; fi
    done
    check_exit "diff gl vk ssao.scale=$sc" 0 "$RSMC" diff "$T/run-gl-$sc" "$T/run-vk-$sc"
    # the half-resolution ao is not the full-resolution one: diff against a
    # full-resolution run names the size mismatch
    if [ $sc = 0.5 ]; then
        check_exit "gen ssao.scale=1" 0 "$RSMC" gen --no-cache --set rsm.size=128 -o "$T/sh1"
        check_exit "run gl ssao.scale=1" 0 "$RSMC" run --shaders "$T/sh1" --backend gl "$SCENE" -W $W -H $H -o "$T/run-gl-1"
        "$RSMC" diff "$T/run-gl-1" "$T/run-gl-0.5" >"$T/diff.out" 2>&1
        if grep -q "ssao.ao: size ${W}x$H vs ${sw}x$sh" "$T/diff.out"; then ok "diff full vs half names the ssao size mismatch"
        else notok "diff full vs half names the ssao size mismatch ($(grep ssao "$T/diff.out" | head -1))"; fi
        # at scale 1 the ssao pass reads the same texels as before the key existed
        if grep -q "const int SSAO_DIV = 1;" "$T/sh1/glsl/ssao.frag" && grep -q "const int SSAO_DIV = 2;" "$SH/glsl/blur.frag"; then
            ok "SSAO_DIV baked into ssao and blur"; else notok "SSAO_DIV baked into ssao and blur"; fi
        # GL SPIR-V of a baked variant: arrays are globals (no per-lookup
        # "indexable" copy of a const array)
        if command -v spirv-dis >/dev/null; then
            if spirv-dis "$T/sh1/spv/gl/lighting.frag.spv" | grep -q 'OpName %RSM_POINTS "RSM_POINTS"' &&
               ! spirv-dis "$T/sh1/spv/gl/lighting.frag.spv" | grep -q '"indexable"'; then
                ok "gl SPIR-V: baked arrays are globals"
            else notok "gl SPIR-V: baked arrays are globals"; fi
        fi
    fi
done
