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
        # the blur runs at ssao's extent (docs/PERF.md s.16); lighting upsamples it
        if [ "$got" = "$sw $sh" ]; then ok "$be $sc: blur.ao is ssao's ${sw}x$sh"; else notok "$be $sc: blur.ao is ssao's ${sw}x$sh (got $got)"; fi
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
        else skip "gl SPIR-V: baked arrays are globals" "spirv-dis not installed"
        fi
    fi
done

# attachments.position / attachments.lightpos = rgba16f (docs/PERF.md §6):
# the manifest carries the format, both backends render with it, the CPU
# reference still agrees, and against the rgba32f default the rounding shows
# in the position attachments while the lit image stays within tolerance.
check_err "attachments.position=rgba8 rejected" \
    "attachments.position=rgba8: unknown value, want rgba32f|rgba16f" \
    "$RSMC" gen --no-cache --set attachments.position=rgba8 -o "$T/badfmt"
check "bad attachments.position leaves no DIR" test ! -e "$T/badfmt"
printf '[attachments]\nposition = rgba16f\nlightpos = rgba16f\n' >"$T/half.ini"
check_exit "gen attachments from an INI" 0 "$RSMC" gen --no-cache "$T/half.ini" --set rsm.size=128 -o "$T/fmt-all"
check_exit "gen attachments.position=rgba16f" 0 \
    "$RSMC" gen --no-cache --set attachments.position=rgba16f --set rsm.size=128 -o "$T/fmt-pos"
[ -d "$T/sh1" ] || "$RSMC" gen --no-cache --set rsm.size=128 -o "$T/sh1" >/dev/null
# the format that follows an output's "name" line in manifest.json
fmt_of() { grep -A1 "\"name\":	\"$2\"" "$1/manifest.json" | sed -n 's/.*"format":	"\(.*\)",*/\1/p' | tr '\n' ' '; }
got=$(fmt_of "$T/fmt-pos" position)
if [ "$got" = "rgba16f rgba16f " ]; then ok "manifest: rsm and gbuffer position rgba16f"
else notok "manifest: rsm and gbuffer position rgba16f (got '$got')"; fi
got=$(fmt_of "$T/fmt-pos" lightpos)
if [ "$got" = "rgba32f " ]; then ok "manifest: lightpos stays rgba32f"; else notok "manifest: lightpos stays rgba32f (got '$got')"; fi
got=$(fmt_of "$T/fmt-all" lightpos)
if [ "$got" = "rgba16f " ]; then ok "manifest: lightpos rgba16f from [attachments]"
else notok "manifest: lightpos rgba16f from [attachments] (got '$got')"; fi
got=$(fmt_of "$T/sh1" position)
if [ "$got" = "rgba32f rgba32f " ]; then ok "manifest: position rgba32f by default"
else notok "manifest: position rgba32f by default (got '$got')"; fi
# the attachment_bytes figure of run.json
att_bytes() { sed -n 's/.*"attachment_bytes":[[:space:]]*\([0-9]*\).*/\1/p' "$1/run.json"; }
for be in gl vk; do
    check_exit "run $be position=rgba16f" 0 "$RSMC" run --shaders "$T/fmt-pos" --backend $be "$SCENE" -W $W -H $H -o "$T/fp-$be"
    [ -d "$T/f32-$be" ] || "$RSMC" run --shaders "$T/sh1" --backend $be "$SCENE" -W $W -H $H -o "$T/f32-$be" >/dev/null 2>&1
    "$RSMC" ref "$T/fp-$be" >"$T/ref.out" 2>&1
    rc=$?
    if [ $rc -eq 0 ] && grep -q "ref: ssao PASS .* blur PASS .* lighting PASS" "$T/ref.out"; then
        ok "ref passes on $be position=rgba16f"
    else notok "ref passes on $be position=rgba16f (exit $rc: $(tail -1 "$T/ref.out"))"; fi
    a=$(att_bytes "$T/f32-$be") b=$(att_bytes "$T/fp-$be")
    # two rgba32f attachments become rgba16f: 8 bytes a texel less on the
    # screen (70 x 45) and on the 128 x 128 RSM
    if [ -n "$a" ] && [ -n "$b" ] && [ $((a - b)) -eq $((8 * W * H + 8 * 128 * 128)) ]; then
        ok "$be: attachment_bytes drop by the two positions' halves"
    else notok "$be: attachment_bytes drop by the two positions' halves ($a -> $b)"; fi
    "$RSMC" diff "$T/f32-$be" "$T/fp-$be" >"$T/fdiff.out" 2>&1
    # columns: pass attachment max_abs ...; the rounding is visible in the
    # positions (0 < max abs < 2^-9, the half spacing at |x| < 2) and the
    # lit image is within its tolerance
    if awk '$1 == "gbuffer" && $2 == "position" { ok = $3 > 0 && $3 < 0.002 } END { exit !ok }' "$T/fdiff.out"; then
        ok "$be: gbuffer.position rounded to half (0 < max abs < 0.002)"
    else notok "$be: gbuffer.position rounded to half ($(grep '^gbuffer *position' "$T/fdiff.out"))"; fi
    if grep -qE '^lighting +color .* PASS$' "$T/fdiff.out"; then ok "$be: lighting within tolerance of rgba32f"
    else notok "$be: lighting within tolerance of rgba32f ($(grep '^lighting' "$T/fdiff.out"))"; fi
done
check_exit "diff gl vk position=rgba16f" 0 "$RSMC" diff "$T/fp-gl" "$T/fp-vk"
