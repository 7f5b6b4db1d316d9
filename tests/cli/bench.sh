#!/usr/bin/env bash
# `rsmc bench --quick` runs and writes valid JSON (no speed is asserted).
source "$(dirname "$0")/../lib.sh"
cd "$ROOT"
check_exit "bench --quick exits 0" 0 "$RSMC" bench --quick -o "$T/b"
check "bench.json is valid JSON with generator and runs" python3 - "$T/b/bench.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert j["quick"] is True and j["cores"] >= 1
g = j["generator"]
assert g["cold_s"] > 0 and g["cached_s"] > 0
runs = j["runs"]
assert {r["backend"] for r in runs} == {"gl", "vk", "gl-spirv"}, runs
for r in runs:
    assert r["frame_ms"] > 0, r
    assert all(v > 0 for v in r["pass_ms_median"].values()), r
assert len(j["baked_vs_dynamic"]) == 3
af = j["attachment_formats"]
assert [(r["backend"], r["variant"][-7:]) for r in af] == \
    [("gl", "rgba32f"), ("gl", "rgba16f"), ("vk", "rgba32f"), ("vk", "rgba16f")], af
for r in af:
    assert r["frame_ms"] > 0 and r["attachment_bytes"] > 0, r
# two rgba32f attachments at half the bytes: 8 bytes a texel less on the
# 64 x 64 screen and on the 1024 x 1024 RSM of the seed variant
assert af[0]["attachment_bytes"] - af[1]["attachment_bytes"] == 8 * (64 * 64 + 1024 * 1024), af
PY
# the per-pass columns are the generated manifest's passes, in its order
check_exit "gen of the seed variant for its pass list" 0 "$RSMC" gen --preset seed -o "$T/sh"
check "per-pass tables list every pass of the manifest" python3 - "$T/sh/manifest.json" "$T/b/bench.json" "$T/b/bench.md" <<'PY'
import json, sys
passes = [p["name"] for p in json.load(open(sys.argv[1]))["passes"]]
j = json.load(open(sys.argv[2]))
for r in j["runs"] + j["attachment_formats"]:
    assert list(r["pass_ms_median"]) == passes, (r, passes)
for e in j["baked_vs_dynamic"]:
    assert list(e["speedup_dynamic_over_baked"]) == passes, (e, passes)
md = open(sys.argv[3]).read()
head = "| backend, size | " + " | ".join(passes) + " | frame |"
assert head in md, head
assert "seed variant: %d passes x 2 stages" % len(passes) in md
PY
check "bench.md has the tables" grep -q "Baked vs --mode dynamic" "$T/b/bench.md"
# the fetch probes: the gather pass on gl and vk, every probe timed, and the
# RSM bytes per pixel that the manifest's formats and rsm.samples give
check "fetch_probes: times > 0, bytes per pixel from the manifest" python3 - "$T/sh/manifest.json" "$T/b/bench.json" "$T/b/bench.md" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
fp = json.load(open(sys.argv[2]))["fetch_probes"]
gather = [p for p in m["passes"] if "RSM_POINTS" in p["placeholders"]]
assert gather and fp["pass"] == "+".join(p["name"] for p in gather), (fp, gather)
assert fp["size"] == 64 and fp["rounds"] == 1, fp
fmt = {(p["name"], o["name"]): o["format"] for p in m["passes"] for o in p["outputs"]}
size = {"rgba32f": 16, "rgba16f": 8, "r32f": 4, "r16f": 2, "d32f": 4, "rgba8": 4}
texel = {i["sampler"]: size[fmt[(i["pass"], i["attachment"])]] for i in gather[0]["inputs"]}
n = m["parameters"]["rsm.samples"]
three = n * (texel["rsm_position"] + texel["rsm_normal"] + texel["rsm_flux"])
want = {"real": three, "fetch_only": three, "flux_only": n * texel["rsm_flux"], "no_fetch": 0}
assert three == 151 * (16 + 8 + 8), three  # the seed variant's formats
assert sorted(fp["backends"]) == ["gl", "vk"], fp
for be, e in fp["backends"].items():
    got = {r["probe"]: r["rsm_bytes_per_pixel"] for r in e["probes"]}
    assert got == want, (be, got, want)
    assert all(r["ms"] > 0 for r in e["probes"]), (be, e)
    ms = {r["probe"]: r["ms"] for r in e["probes"]}
    assert abs(e["maths_ms"] - (ms["real"] - ms["fetch_only"])) < 1e-6, e
    assert abs(e["fetch_ms"] - (ms["fetch_only"] - ms["no_fetch"])) < 1e-6, e
    assert e["rest_ms"] == ms["no_fetch"], e
md = open(sys.argv[3]).read()
assert "## Fetch and maths in the %s pass" % fp["pass"] in md
for be in ("gl", "vk"):
    assert ("| %s split | maths " % be) in md, be
PY
# The hand-written baseline (tests/data/hand, src/bench_hand.c): baked,
# hand and fast per scene and backend, the ratios to hand, the lit image of
# hand within rsmc diff's tolerance of baked's (the same work)
check "bench.json: baked / hand and fast / hand, the lit images agree" python3 - "$T/sh/manifest.json" "$T/b/bench.json" "$T/b/bench.md" <<'PY'
import json, sys
passes = [p["name"] for p in json.load(open(sys.argv[1]))["passes"]]
h = json.load(open(sys.argv[2]))["hand"]
md = open(sys.argv[3]).read()
assert (h["size"], h["rsm_size"], h["frames"], h["rounds"]) == (64, 128, 3, 1), h
assert "blur.size=5" in h["command"] and h["templates"].endswith("tests/data/hand"), h
assert [(r["scene"], r["backend"]) for r in h["rows"]] == [("cornell", "gl"), ("cornell", "vk")], h["rows"]
for r in h["rows"]:
    hp = r["hand"]["pass_ms_median"]
    assert "indirect" not in hp and set(hp) < set(passes), hp
    for v in ("baked", "hand", "fast"):
        e = r[v]
        assert all(t > 0 for t in e["pass_ms_median"].values()) and e["frame_wall_ms"] > 0, e
        assert abs(e["frame_ms"] - sum(e["pass_ms_median"].values())) < 1e-6, e
    for p, q in r["baked_over_hand"].items():
        assert abs(q - r["baked"]["pass_ms_median"][p] / hp[p]) < 1e-9, (p, q)
    assert abs(r["baked_over_hand_frame"] - r["baked"]["frame_ms"] / r["hand"]["frame_ms"]) < 1e-9, r
    assert abs(r["fast_over_hand_wall"] - r["fast"]["frame_wall_ms"] / r["hand"]["frame_wall_ms"]) < 1e-9, r
    assert r["lit_image_baked_vs_hand"]["within"] is True, r["lit_image_baked_vs_hand"]
    assert r["goals_met"]["baked_over_hand_frame"] == (r["baked_over_hand_frame"] <= 0.8), r
    assert r["goals_met"]["fast_over_hand_frame"] == (r["fast_over_hand_frame"] <= 0.33), r
assert "## Generated vs hand-written at the same taps (issue 20)" in md
for row in ("| cornell, gl, hand |", "| cornell, vk, baked / hand |", "| cornell, gl, fast / hand |"):
    assert row in md, row
PY
check "bench leaves no work folder" test ! -e "$T/b/work" -a ! -e "$T/b.work"

# The tables of issues 12 and 14 (src/bench_tab.c), in their --quick form:
# Cornell box only, 64x64, rsm.size 128, one round, a 2x2 gen sweep.
check "bench.md: the presets, modes and sweep tables, each with its command" python3 - "$T/b/bench.md" <<'PY'
import sys
md = open(sys.argv[1]).read()
for head, cmd in [
    ("## --preset seed vs --preset fast (issue 12 item 6)",
     "`rsmc gen --preset seed|fast --set rsm.size=128 -o X; rsmc run --shaders X --backend gl|vk SCENE -W 64 -H 64 --frames 3`"),
    ("## --mode baked vs spec vs dynamic, per pass (issue 14 item 5)",
     "`rsmc gen --preset seed --set rsm.size=128 --mode baked|spec|dynamic -o X; rsmc run --shaders X --backend vk|gl-spirv SCENE -W 64 -H 64 --frames 3`"),
    ("## gen --sweep, 4 variants, --mode baked vs spec (issue 14 item 3)",
     "`rsmc gen --preset seed --no-cache --sweep rsm.samples=64,100 --sweep ssao.kernel=16,32 --mode baked|spec -o X`"),
]:
    assert head in md, head
    assert cmd in md.split(head, 1)[1].split("\n## ", 1)[0], cmd
for row in ["| cornell, gl, fast |", "| cornell, vk, seed |", "| cornell, gl-spirv, spec |", "| cornell, vk, dynamic |",
            "| baked/spec (goal >= 5x) |", "| cornell, gl-spirv | lighting |"]:
    assert row in md, row
assert "met)" in md
assert "Wall time per section: gen " in md
PY
check "bench.json: seed vs fast times, ratios, PSNR and shares" python3 - "$T/sh/manifest.json" "$T/b/bench.json" <<'PY'
import json, math, sys
passes = [p["name"] for p in json.load(open(sys.argv[1]))["passes"]]
j = json.load(open(sys.argv[2]))
sf = j["seed_vs_fast"]
assert (sf["size"], sf["rsm_size"], sf["frames"], sf["rounds"]) == (64, 128, 3, 1), sf
g = sf["goals"]
assert [(r["scene"], r["backend"]) for r in sf["rows"]] == [("cornell", "gl"), ("cornell", "vk")], sf["rows"]
for r in sf["rows"]:
    for v in ("seed", "fast"):
        assert list(r[v]["pass_ms_median"]) == passes, r[v]
        assert all(t > 0 for t in r[v]["pass_ms_median"].values()) and r[v]["frame_ms"] > 0, r[v]
        assert abs(r[v]["frame_ms"] - sum(r[v]["pass_ms_median"].values())) < 1e-6, r[v]
    ratio = r["fast"]["frame_ms"] / r["seed"]["frame_ms"]
    assert abs(r["fast_over_seed"] - ratio) < 1e-9 * ratio, (r["fast_over_seed"], ratio)
    for k in ("psnr_indirect_db", "psnr_color_db"):
        assert isinstance(r[k], float) and math.isfinite(r[k]), (k, r[k])
    assert 0 <= r["share_8bit_over"] <= 1 and 0 <= r["regathered"] <= 1, r
    assert 0 < r["covered_pixels"] <= 64 * 64, r
    m = r["goals_met"]
    assert m == {"fast_over_seed": ratio <= g["fast_over_seed_max"],
                 "psnr_indirect": r["psnr_indirect_db"] >= g["psnr_indirect_min_db"],
                 "psnr_color": r["psnr_color_db"] >= g["psnr_color_min_db"],
                 "share_8bit": r["share_8bit_over"] <= g["share_8bit_max"]}, (m, r)
assert g == {"fast_over_seed_max": 0.45, "psnr_indirect_min_db": 38, "psnr_color_min_db": 45,
             "share_8bit_max": 0.001, "share_8bit_threshold": 8}, g
PY
check "bench.json: baked vs spec vs dynamic rows and ratios on the final pass" python3 - "$T/sh/manifest.json" "$T/b/bench.json" <<'PY'
import json, sys
passes = [p["name"] for p in json.load(open(sys.argv[1]))["passes"]]
md = json.load(open(sys.argv[2]))["modes"]
assert (md["size"], md["rsm_size"], md["frames"], md["rounds"]) == (64, 128, 3, 1), md
rows = {(r["scene"], r["backend"], r["variant"]): r for r in md["rows"]}
assert sorted(rows) == sorted(("cornell", b, m) for b in ("vk", "gl-spirv") for m in ("baked", "spec", "dynamic")), rows
for r in md["rows"]:
    assert list(r["pass_ms_median"]) == passes and all(t > 0 for t in r["pass_ms_median"].values()), r
    assert r["frame_ms"] > 0, r
assert [(e["scene"], e["backend"]) for e in md["ratios"]] == [("cornell", "vk"), ("cornell", "gl-spirv")], md["ratios"]
for e in md["ratios"]:
    assert e["pass"] == passes[-1], e
    for m in ("baked", "spec", "dynamic"):
        assert e[m + "_ms"] == rows[(e["scene"], e["backend"], m)]["pass_ms_median"][e["pass"]], (m, e)
        assert e[m + "_ms"] > 0, e
    assert abs(e["dynamic_over_baked"] - e["dynamic_ms"] / e["baked_ms"]) < 1e-9, e
    assert abs(e["spec_over_baked"] - e["spec_ms"] / e["baked_ms"]) < 1e-9, e
    assert e["goal_dynamic_met"] == (e["dynamic_over_baked"] >= md["goal_dynamic_over_baked_min"] == 1.3), e
    assert e["goal_spec_met"] == (e["spec_over_baked"] <= md["goal_spec_over_baked_max"] == 1.05), e
PY
check "bench.json: the gen sweep, baked vs spec, wall and CPU" python3 - "$T/b/bench.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
s = j["gen_sweep"]
assert s["variants"] == 4 and s["rounds"] == 1, s
for m in ("baked", "spec", "spec_warm_modules"):
    assert s[m]["wall_s"] > 0 and s[m]["cpu_s"] > 0, s
for k in ("wall", "cpu"):
    q = s["baked"][k + "_s"] / s["spec"][k + "_s"]
    assert abs(s["baked_over_spec_" + k] - q) < 1e-9 * q, (k, s)
    assert s["goal_met_" + k] == (q >= s["goal_min"] == 5), s
    q = s["baked"][k + "_s"] / s["spec_warm_modules"][k + "_s"]
    assert abs(s["baked_over_spec_warm_modules_" + k] - q) < 1e-9 * q, (k, s)
assert s["baseline_s"] > 0, s  # the generator section ran and timed the baseline
assert set(j["section_seconds"]) == {"gen", "sweep", "sizes", "baked", "formats", "probes", "presets", "modes", "hand"}, j
assert all(v > 0 for v in j["section_seconds"].values()), j["section_seconds"]
PY
# --only runs just the sections named (the seed variant is generated either
# way); on a terminal its progress line counts what runs: the seed variant,
# the warming gen and 3 sweeps, 2 preset variants and gl + vk x seed + fast
# = 11 children
if command -v script >/dev/null; then
    script -qec "$(printf '%q ' "$RSMC" bench --quick --only presets,sweep -o "$T/bo")" /dev/null </dev/null >"$T/tty" 2>&1
    check "bench --quick --only presets,sweep: exit 0, 'bench: 11/11 runs'" \
        bash -c 'tr "\r" "\n" <"$1" | grep -qE "^bench: 11/11 runs, [0-9]+:[0-9]{2} elapsed" && [ -s "$2/bench.json" ]' _ "$T/tty" "$T/bo"
else
    check_exit "bench --quick --only presets,sweep exits 0" 0 "$RSMC" bench --quick --only presets,sweep -o "$T/bo"
fi
check "--only presets,sweep: just those two tables" python3 - "$T/bo/bench.json" "$T/bo/bench.md" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
md = open(sys.argv[2]).read()
assert set(j["section_seconds"]) == {"sweep", "presets"}, j["section_seconds"]
assert "seed_vs_fast" in j and "gen_sweep" in j and j["runs"] == [], j.keys()
for k in ("generator", "modes", "baked_vs_dynamic", "attachment_formats", "fetch_probes", "fit_pixels"):
    assert k not in j, k
assert j["gen_sweep"]["baseline_s"] == -1, j["gen_sweep"]
assert md.count("\n## ") == 2 and "## --preset seed vs --preset fast" in md and "## gen --sweep" in md, md
PY
check_err "bench --only with an unknown name: one line naming it and the known ones" \
    "bench: --only: unknown section 'bogus' \(known: gen, sweep, sizes, baked, formats, probes, samples, triangles, presets, modes, hand\)" \
    "$RSMC" bench --quick --only presets,bogus -o "$T/bb"
check "bench --only bogus: no output folder" test ! -e "$T/bb" -a ! -e "$T/bb.work"
check_err "bench --only with an empty name: one line" "bench: --only: unknown section '' \(known: gen," \
    "$RSMC" bench --only modes, -o "$T/bb"

# A failed child ends the bench (a table of nan would be a lie): exit 2, one
# line naming the command and its first error line, the log it names exists,
# and no output folder at all. Vulkan without a driver fails the vk runs
# after the gl ones succeeded; an empty template folder fails gen.
# bench_fails NAME REGEX OUT ENV... : run bench --quick -o OUT under ENV
bench_fails() {
    local n=$1 re=$2 out=$3; shift 3
    check_err "$n: exit 2, one line" "$re" env "$@" "$RSMC" bench --quick -o "$out"
    local log; log=$(sed -n 's/.*; log: //p' "$T/err")
    check "$n: the log it names exists" test -s "$log"
    check "$n: no output folder" test ! -e "$out"
    check "$n: only the log is kept" test "$(ls "$(dirname "$log")")" = bench.log
}
bench_fails "bench with vk failing" \
    "bench: '.*/rsmc run --shaders .* --backend vk .*' failed \(exit [1-9][0-9]*\): vk: .*; log: .*/bf\.work/bench\.log\$" \
    "$T/bf" VK_ICD_FILENAMES=/nonexistent/icd.json
mkdir -p "$T/empty-templates"
bench_fails "bench with gen failing" \
    "bench: '.*/rsmc gen --preset seed .*' failed \(exit 2\): .*empty-templates.*; log: " \
    "$T/bg" RSMC_TEMPLATES="$T/empty-templates"
# A gather loop that is not the one the probes rewrite fails the bench (a
# probe that changed nothing would time the real pass under a probe's name).
mkdir -p "$T/edited-templates" && cp templates/* "$T/edited-templates/"
sed -i 's/max(dot(r, r), dmin2)/max(dot(r, r), dmin2 * 1.0)/' "$T/edited-templates/"*.frag "$T/edited-templates/"*.glsl
check_err "bench with a changed gather loop: exit 2, one line" \
    "bench: fetch probe real: no pass of .*/gen-seed has the RSM gather loop body the probes rewrite .*: the templates changed" \
    env RSMC_TEMPLATES="$T/edited-templates" "$RSMC" bench --quick -o "$T/be"
check "bench with a changed gather loop: no output folder" test ! -e "$T/be"
check_exit "bench rejects unknown flags" 2 "$RSMC" bench --bogus
