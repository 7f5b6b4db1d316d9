#!/bin/bash
# tests/cli/fast.sh — rsm.scale < 1 and --preset fast (docs/PERF.md,
# "Indirect light at reduced resolution"): the coarse indirect pass and
# lighting's upsampling run on gl, vk (validated) and gl-spirv and agree
# across them; rsmc ref recomputes the coarse pass, the upsampled E_ind and
# the re-gather mask on the CPU; the indirect term stays close to the seed
# preset's; the re-gather share is reported.
. "$(dirname "$0")/../lib.sh"

SCENE=$ROOT/scenes/cornell-box/cornell.ini
W=97 H=80 # odd width: the last coarse column covers one pixel only
SMALL=(--set rsm.size=128 --set rsm.samples=64)

check_err "rsm.scale=0.3 rejected" "rsm.scale=0.3: out of range, want 0.25\|0.5\|1" \
    "$RSMC" gen --no-cache --set rsm.scale=0.3 -o "$T/bad"
check_exit "gen --preset seed" 0 "$RSMC" gen --no-cache --preset seed "${SMALL[@]}" -o "$T/seed"
check_exit "gen --preset fast" 0 "$RSMC" gen --no-cache --preset fast "${SMALL[@]}" -o "$T/fast"
check "fast bakes RSM_DIV 4 into indirect and lighting" bash -c "
    grep -q 'const int RSM_DIV = 4;' '$T/fast/glsl/indirect.frag' &&
    grep -q 'const int RSM_DIV = 4;' '$T/fast/glsl/lighting.frag' &&
    grep -q 'const int RSM_DIV = 1;' '$T/seed/glsl/lighting.frag'"
check "fast gathers from the packed RSM, seed from the separate one (docs/PERF.md §12)" bash -c "
    grep -q '#define RSM_PACKED 1' '$T/fast/glsl/indirect.frag' &&
    grep -q '#define RSM_PACKED 1' '$T/fast/glsl/lighting.frag' &&
    grep -q '#define RSM_PACKED 0' '$T/seed/glsl/lighting.frag'"
check "fast's PCSS blocker search takes 16 points, seed's 33 (docs/PERF.md §16)" bash -c "
    grep -q 'const int BLOCKER_SAMPLES = 16;' '$T/fast/glsl/lighting.frag' &&
    grep -q 'const int BLOCKER_SAMPLES = 33;' '$T/seed/glsl/lighting.frag'"

for be in gl vk gl-spirv; do
    extra=(); [ "$be" = vk ] && extra=(--validate)
    check_exit "run fast on $be" 0 "$RSMC" run --shaders "$T/fast" --backend "$be" "${extra[@]}" "$SCENE" \
        -W $W -H $H -o "$T/fast-$be"
done
check_exit "run seed on gl" 0 "$RSMC" run --shaders "$T/seed" --backend gl "$SCENE" -W $W -H $H -o "$T/seed-gl"
check "fast: indirect at ceil(W/4) x ceil(H/4), ssao and blur at ceil(W/2) x ceil(H/2); seed's blur at W x H" python3 - \
    "$T/fast-gl/run.json" "$T/seed-gl/run.json" $W $H <<'PY'
import json, sys
def ext(path, name):
    p = [p for p in json.load(open(path))["passes"] if p["name"] == name][0]
    return [(a["width"], a["height"]) for a in p["attachments"]]
w, h = int(sys.argv[3]), int(sys.argv[4])
assert ext(sys.argv[1], "blur") == ext(sys.argv[1], "ssao") == [((w + 1) // 2, (h + 1) // 2)], ext(sys.argv[1], "blur")
assert ext(sys.argv[2], "blur") == [(w, h)], ext(sys.argv[2], "blur")
assert ext(sys.argv[1], "indirect") == [((w + 3) // 4, (h + 3) // 4)], ext(sys.argv[1], "indirect")
PY
check_exit "diff fast gl vs vk" 0 "$RSMC" diff "$T/fast-gl" "$T/fast-vk"
check_exit "diff fast gl vs gl-spirv" 0 "$RSMC" diff "$T/fast-gl" "$T/fast-gl-spirv"

for be in gl vk; do
    "$RSMC" ref --full "$T/fast-$be" -o "$T/ref-$be" >"$T/ref.out" 2>&1
    rc=$?
    if [ $rc = 0 ] && grep -q "indirect PASS" "$T/ref.out" && grep -q "lighting.regather PASS" "$T/ref.out"; then
        ok "ref --full passes on fast $be (indirect, lighting, regather)"
    else notok "ref --full passes on fast $be (exit $rc: $(tail -1 "$T/ref.out"))"; fi
done

# seed vs fast: diff's PSNR of lighting.indirect (over every pixel and
# channel, peak = the seed's max). Measured at this size with fast's
# rsm.scale 0.25 (docs/PERF.md s.16): 40.7 dB; the floor is SPEC s.4's.
"$RSMC" diff "$T/seed-gl" "$T/fast-gl" >"$T/sf.out" 2>&1
psnr=$(awk '$1 == "lighting" && $2 == "indirect" {print $5}' "$T/sf.out")
rmse=$(awk '$1 == "lighting" && $2 == "regather" {print $4}' "$T/sf.out")
echo "# fast vs seed at ${W}x${H}: lighting.indirect psnr $psnr dB; re-gathered share $(awk -v r="$rmse" 'BEGIN{printf "%.4f", r*r}') of pixels"
check "fast's indirect term within 38 dB of seed's (got $psnr)" awk -v p="$psnr" 'BEGIN{exit !(p != "" && p >= 38)}'
# regather is 0/1 and the seed's is all 0: rmse^2 is the share of pixels
check "some but not most pixels gathered again (rmse $rmse)" awk -v r="$rmse" 'BEGIN{exit !(r != "" && r*r > 0 && r*r < 0.25)}'

# fast takes rsm.scale 0.25; the half-resolution path, dynamic, on vk
check_exit "gen rsm.scale=0.5 (dynamic)" 0 "$RSMC" gen --no-cache --mode dynamic --set rsm.scale=0.5 \
    "${SMALL[@]}" -o "$T/q"
check_exit "run rsm.scale=0.5 on vk" 0 "$RSMC" run --shaders "$T/q" --backend vk --validate "$SCENE" \
    -W $W -H $H -o "$T/q-vk"
check_exit "ref --full passes at rsm.scale=0.5" 0 "$RSMC" ref --full "$T/q-vk" -o "$T/ref-q"
"$RSMC" run --shaders "$T/fast" --backend gl "$SCENE" -W $W -H $H -o "$T/fast-gl2" >/dev/null 2>&1
check_exit "fast is deterministic (diff --same)" 0 "$RSMC" diff --same "$T/fast-gl" "$T/fast-gl2"
