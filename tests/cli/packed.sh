#!/bin/bash
# tests/cli/packed.sh — attachments.rsm = packed (docs/PERF.md §12): the rsm
# pass also writes rsm.packed (light depth, octahedral normal, albedo as
# exact floats) and the gather reads that one texel per sample instead of
# rsm.position/normal/flux. Runs on gl, vk (validated) and gl-spirv, agrees
# across them, passes rsmc ref --full (which unpacks rsm.packed as the shader
# does and checks it against the saved position/normal/flux), and stays close
# to the separate layout's images; the default stays separate.
. "$(dirname "$0")/../lib.sh"

SCENE=$ROOT/scenes/cornell-box/cornell.ini
W=97 H=80
SMALL=(--set rsm.size=128 --set rsm.samples=64)

check_err "attachments.rsm=interleaved rejected" "attachments.rsm=interleaved: unknown value, want separate.packed" \
    "$RSMC" gen --no-cache --set attachments.rsm=interleaved -o "$T/bad"
check_exit "gen separate (the default)" 0 "$RSMC" gen --no-cache "${SMALL[@]}" -o "$T/sep"
check_exit "gen packed" 0 "$RSMC" gen --no-cache "${SMALL[@]}" --set attachments.rsm=packed -o "$T/pk"
check_exit "gen packed at rsm.scale 0.5" 0 "$RSMC" gen --no-cache "${SMALL[@]}" --set attachments.rsm=packed \
    --set rsm.scale=0.5 -o "$T/pkh"
check "the manifests: packed adds rsm.packed and binds it instead of the three RSM inputs" \
    python3 - "$T/sep/manifest.json" "$T/pk/manifest.json" <<'PY'
import json, sys
sep, pk = (json.load(open(p)) for p in sys.argv[1:])
def outs(m, p): return [o["name"] for o in m["passes"][p]["outputs"]]
def ins(m, name):
    p = [q for q in m["passes"] if q["name"] == name][0]
    return [i["sampler"] for i in p["inputs"]]
assert outs(sep, 0) == ["position", "normal", "flux", "depth"], outs(sep, 0)
assert outs(pk, 0) == ["position", "normal", "flux", "packed", "depth"], outs(pk, 0)
assert pk["passes"][0]["outputs"][3]["format"] == "rgba32f"
for name in ("indirect", "lighting"):
    s, k = ins(sep, name), ins(pk, name)
    assert "rsm_position" in s and "rsm_packed" not in s, s
    assert "rsm_packed" in k and not {"rsm_position", "rsm_normal", "rsm_flux"} & set(k), k
assert sep["parameters"]["attachments.rsm"] == "separate" and pk["parameters"]["attachments.rsm"] == "packed"
PY
check "RSM_PACKED is baked: 0 by default, 1 in packed" bash -c "
    grep -q '#define RSM_PACKED 0' '$T/sep/glsl/lighting.frag' &&
    grep -q '#define RSM_PACKED 1' '$T/pk/glsl/lighting.frag' &&
    grep -q '#define RSM_PACKED 1' '$T/pk/glsl/rsm.frag'"

for be in gl vk gl-spirv; do
    extra=(); [ "$be" = vk ] && extra=(--validate)
    "$RSMC" run --shaders "$T/pk" --backend "$be" "${extra[@]}" "$SCENE" -W $W -H $H -o "$T/pk-$be" \
        >"$T/run.out" 2>"$T/run.err"
    rc=$?
    if [ $rc = 0 ] && [ ! -s "$T/run.err" ]; then ok "run packed on $be ${extra[*]}: clean"
    else notok "run packed on $be (exit $rc: $(head -c 300 "$T/run.err"))"; fi
done
"$RSMC" run --shaders "$T/pkh" --backend vk --validate "$SCENE" -W $W -H $H -o "$T/pkh-vk" >/dev/null 2>&1
check_exit "run separate on gl" 0 "$RSMC" run --shaders "$T/sep" --backend gl "$SCENE" -W $W -H $H -o "$T/sep-gl"
check_exit "diff packed gl vs vk" 0 "$RSMC" diff "$T/pk-gl" "$T/pk-vk"
check_exit "diff packed gl vs gl-spirv" 0 "$RSMC" diff "$T/pk-gl" "$T/pk-gl-spirv"
check "the saved RSM stays readable: rsm.exr has position, normal, flux, packed and depth" python3 - \
    "$T/pk-gl/run.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
rsm = [p for p in r["passes"] if p["name"] == "rsm"][0]
assert [a["name"] for a in rsm["attachments"]] == ["position", "normal", "flux", "packed", "depth"], rsm
PY

for run in pk-gl pk-vk pkh-vk; do
    "$RSMC" ref --full "$T/$run" >"$T/ref.out" 2>&1
    rc=$?
    if [ $rc = 0 ] && grep -q "lighting.indirect PASS" "$T/ref.out" &&
        grep -q "rsm.packed unpacked against rsm.position/normal/flux: .*: PASS" "$T/ref.out"; then
        ok "ref --full passes on $run, the unpacking checked ($(grep -o 'position [0-9.e+-]*' "$T/ref.out"))"
    else notok "ref --full passes on $run (exit $rc: $(tail -2 "$T/ref.out" | head -c 400))"; fi
done

# packed vs separate: diff's PSNR of lighting.indirect and lighting.color.
# Measured 2026 at this size: 90.5 dB and 95.3 dB (docs/PERF.md §12); the
# floors leave a wide margin. diff fails the run on the attachment only one
# side has (rsm.packed), so the PSNRs are read from the table.
"$RSMC" diff "$T/sep-gl" "$T/pk-gl" >"$T/sp.out" 2>&1
pi=$(awk '$1 == "lighting" && $2 == "indirect" {print $5}' "$T/sp.out")
pc=$(awk '$1 == "lighting" && $2 == "color" {print $5}' "$T/sp.out")
echo "# packed vs separate at ${W}x${H}: lighting.indirect $pi dB, lighting.color $pc dB"
check "packed's indirect term within 70 dB of separate's (got $pi)" awk -v p="$pi" 'BEGIN{exit !(p != "" && p >= 70)}'
check "packed's lit image within 75 dB of separate's (got $pc)" awk -v p="$pc" 'BEGIN{exit !(p != "" && p >= 75)}'
check "every other attachment the two share is identical" bash -c "
    awk '\$NF == \"PASS\" && \$1 != \"lighting\" && \$5 != \"inf\" {bad = 1} END {exit bad}' '$T/sp.out' &&
    grep -q 'attachment rsm.packed missing in run A' '$T/sp.out'"
"$RSMC" run --shaders "$T/pk" --backend gl "$SCENE" -W $W -H $H -o "$T/pk-gl2" >/dev/null 2>&1
check_exit "packed is deterministic (diff --same)" 0 "$RSMC" diff --same "$T/pk-gl" "$T/pk-gl2"

# --inputs-from takes the scene passes' outputs, rsm.packed among them, from
# a run's EXRs: on the same backend every pass comes out bit-identical
check_exit "packed: --inputs-from a gl run" 0 "$RSMC" run --shaders "$T/pk" --backend gl "$SCENE" -W $W -H $H \
    --inputs-from "$T/pk-gl" -o "$T/pk-if"
check "packed: --inputs-from reproduces every pass (--same)" "$RSMC" diff --same "$T/pk-gl" "$T/pk-if"
check_exit "packed: vk with gl's scene passes agrees with gl" 0 "$RSMC" run --shaders "$T/pk" --backend vk "$SCENE" \
    -W $W -H $H --inputs-from "$T/pk-gl" -o "$T/pk-if-vk"
check "packed: that run passes the diff against gl" "$RSMC" diff "$T/pk-gl" "$T/pk-if-vk"
