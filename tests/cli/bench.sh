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
check "bench leaves no work folder" test ! -e "$T/b/work" -a ! -e "$T/b.work"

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
