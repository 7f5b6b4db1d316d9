#!/usr/bin/env bash
# tests/cli/passgraph.sh — the pass graph is data (templates/passes.ini).
# 1. A seventh pass with no C change: a copy of templates/ gets one template
#    (tests/data/tonemap/tonemap.frag) and one table entry, RSMC_TEMPLATES
#    points at it, and the whole loop runs: gen, run on gl, vk (validation
#    on) and gl-spirv, diff gl against vk (the new attachment compared too),
#    the report, ref (which lists the pass as having no CPU implementation)
#    and bench --quick listing it.
# 2. A broken table (a pass the others need removed, a cycle, an unknown
#    format, ...) gets one line naming the table file, line, key and value.
source "$(dirname "$0")/../lib.sh"
cd "$ROOT"
SCENE="$ROOT/scenes/cornell-box/cornell.ini"
export XDG_CACHE_HOME="$T/xdg"
TPL="$T/tpl"
cp -r "$ROOT/templates" "$TPL"
cp tests/data/tonemap/tonemap.frag "$TPL/"
cat tests/data/tonemap/passes.ini.add >>"$TPL/passes.ini"
export RSMC_TEMPLATES="$TPL"

check_exit "gen with a tonemap pass added to the table" 0 "$RSMC" gen --preset seed --set rsm.size=128 \
    --set rsm.samples=32 -o "$T/sh"
check "manifest lists tonemap last, reading lighting.color" python3 - "$T/sh/manifest.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
names = [p["name"] for p in m["passes"]]
assert names == ["rsm", "gbuffer", "ssao", "blur", "indirect", "lighting", "tonemap"], names
t = m["passes"][-1]
assert t["outputs"] == [{"name": "display", "format": "rgba8", "clear": [0, 0, 0, 0]}], t["outputs"]
assert [(i["pass"], i["attachment"], i["sampler"]) for i in t["inputs"]] == [("lighting", "color", "l_color")]
assert m["overview"][-1] == {"pass": "tonemap", "attachment": "display", "label": "DISPLAY"}, m["overview"]
PY
for be in gl vk gl-spirv; do
    extra=(); [ "$be" = vk ] && extra=(--validate)
    "$RSMC" run --shaders "$T/sh" --backend "$be" "${extra[@]}" "$SCENE" -W 64 -H 48 -o "$T/run-$be" \
        >"$T/run.out" 2>"$T/run.err"
    rc=$?
    if [ $rc -eq 0 ] && [ ! -s "$T/run.err" ] && [ -s "$T/run-$be/tonemap.exr" ]; then
        ok "run $be ${extra[*]}: clean, writes tonemap.exr"
    else
        notok "run $be ${extra[*]}: exit $rc: $(head -c 300 "$T/run.err")"
    fi
done
# the operator: Reinhard then sRGB of lighting.color, as the colour preview
# computes it on the CPU, within one 8-bit step (PNG previews, both RGB8)
check "gl: display = sRGB(Reinhard(lighting.color)) within 1/255" python3 - "$T/run-gl/png" <<'PY'
import struct, sys, zlib
def png(path):
    d = open(path, "rb").read()
    assert d[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", 0
    while pos < len(d):
        n, kind = struct.unpack(">I4s", d[pos:pos + 8])
        body = d[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2, (depth, ctype)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), 3 * w, [], bytearray(3 * w)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b, c = prev[i], prev[i - 3] if i >= 3 else 0
            p = a + b - c
            pr = a if abs(p - a) <= abs(p - b) and abs(p - a) <= abs(p - c) else b if abs(p - b) <= abs(p - c) else c
            line[i] = (line[i] + [0, a, b, (a + b) // 2, pr][f]) & 255
        rows.append(line)
        prev = line
    return w, h, b"".join(rows)
w1, h1, a = png(sys.argv[1] + "/lighting.color.png")
w2, h2, b = png(sys.argv[1] + "/tonemap.display.png")
assert (w1, h1) == (w2, h2) == (64, 48), (w1, h1, w2, h2)
worst = max(abs(x - y) for x, y in zip(a, b))
lit = sum(1 for x in a if x > 8)
print("# tonemap vs preview: worst |diff| %d of 255, %d lit channels" % (worst, lit))
assert worst <= 1 and lit > 1000, (worst, lit)
PY
check_exit "diff gl vs vk exits 0 (within tolerances)" 0 "$RSMC" diff "$T/run-gl" "$T/run-vk" -o "$T/diff"
check "diff compared tonemap.display (text, diff.json, report)" bash -c "
    grep -q 'tonemap' '$T/out' && grep -q '\"tonemap\"' '$T/diff/diff.json' &&
    grep -q 'display' '$T/diff/diff.json' && grep -q 'tonemap' '$T/diff/report.html'"
check "diff summary counts the 17 attachments" grep -qE '^diff: 17 attachments, 17 within tolerance, 0 over$' <(tail -1 "$T/out")
check_exit "diff gl vs gl-spirv exits 0" 0 "$RSMC" diff "$T/run-gl" "$T/run-gl-spirv"
check "overview has six panels" python3 -c "
import struct; d=open('$T/run-gl/overview.png','rb').read(); w=struct.unpack('>I', d[16:20])[0]
assert w == 6 * 256 + 7 * 4, w"
check_exit "ref on the gl run exits 0" 0 "$RSMC" ref "$T/run-gl" -o "$T/ref"
check "ref lists tonemap as having no CPU implementation" bash -c "
    grep -q 'tonemap' '$T/out' && grep -q 'no CPU implementation' '$T/out' &&
    python3 -c \"import json; j=json.load(open('$T/ref/ref.json')); assert 'tonemap' in [e['pass'] for e in j['no_cpu_implementation']], j['no_cpu_implementation']\""
check_exit "inputs-from on the tonemap graph exits 0" 0 "$RSMC" run --shaders "$T/sh" --backend gl "$SCENE" \
    -W 64 -H 48 --inputs-from "$T/run-gl" -o "$T/run-if"
check "inputs-from reproduces every pass (--same)" "$RSMC" diff --same "$T/run-gl" "$T/run-if"
check_exit "bench --quick with the tonemap templates exits 0" 0 "$RSMC" bench --quick -o "$T/bench"
check "bench lists tonemap in its per-pass tables" python3 - "$T/bench/bench.json" "$T/bench/bench.md" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for r in j["runs"]:
    assert "tonemap" in r["pass_ms_median"], r
md = open(sys.argv[2]).read()
assert "tonemap" in md
PY

# ---- a broken table: one line naming file, line, key and value; exit 2 ----
bad_table() { # NAME REGEX (the table in $T/badtpl/passes.ini)
    check_err "$1" "$2" env RSMC_TEMPLATES="$T/badtpl" "$RSMC" gen --no-cache -o "$T/bad-out"
    [ -e "$T/bad-out" ] && notok "$1: left $T/bad-out" || true
}
fresh() { rm -rf "$T/badtpl"; cp -r "$ROOT/templates" "$T/badtpl"; }
edit() { python3 - "$T/badtpl/passes.ini" "$@" <<'PY'
import re, sys
path, old, new = sys.argv[1], sys.argv[2], sys.argv[3]
s = open(path).read()
assert old in s, old
open(path, "w").write(s.replace(old, new, 1))
PY
}
line_of() { grep -n -- "$1" "$T/badtpl/passes.ini" | head -1 | cut -d: -f1; }

# removing the blur pass, which lighting reads: lighting's input names an unknown pass
fresh
python3 - "$T/badtpl/passes.ini" <<'PY'
import re, sys
s = open(sys.argv[1]).read()
s = re.sub(r"\[blur\]\n(?:[^\[]*\n)", "", s)
open(sys.argv[1], "w").write(s)
PY
n=$(line_of 'input = blur_ao')
bad_table "a pass the others need removed" "badtpl/passes.ini:$n: input = blur_ao blur.ao: unknown pass: no pass 'blur'"
fresh; edit "input = ssao_ao ssao.ao" "input = ssao_ao lighting.color"; n=$(line_of 'input = ssao_ao')
bad_table "an input read before it is written" "passes.ini:$n: input = ssao_ao lighting.color: read before it is written"
fresh; edit "input = g_depth gbuffer.depth
output = ao r16f 1" "input = g_depth gbuffer.depth
input = me ssao.ao
output = ao r16f 1"; n=$(line_of 'input = me ssao.ao')
bad_table "a pass reading its own output (a cycle)" "passes.ini:$n: input = me ssao.ao: reads its own output"
fresh; edit "[blur]" "[ssao]"; n=$(grep -n '^\[ssao\]' "$T/badtpl/passes.ini" | sed -n 2p | cut -d: -f1)
bad_table "a duplicate pass name" "passes.ini:$n: \[ssao\]: duplicate pass name"
fresh; edit "output = ao r16f 1" "output = ao r15f 1"; n=$(line_of 'r15f')
bad_table "an unknown format" "passes.ini:$n: output = ao r15f 1: unknown format 'r15f'"
fresh; edit "size = screen * ssao.scale" "size = screen * 3"; n=$(line_of 'screen \* 3')
bad_table "a bad size scale" "passes.ini:$n: size = screen \* 3: scale 3"
fresh; edit "size = screen * ssao.scale" "size = window"; n=$(line_of 'size = window')
bad_table "an unknown size rule" "passes.ini:$n: size = window: unknown size 'window'"
fresh; edit "size = screen * ssao.scale" "size = screen * rsm.weighting"; n=$(line_of 'rsm.weighting')
bad_table "a size scale key that is not a number" "passes.ini:$n: size = screen \* rsm.weighting: variant key rsm.weighting is not a number"
fresh; edit "input = g_position gbuffer.position" "input = g_position gbuffer.positon"; n=$(line_of 'gbuffer.positon')
bad_table "an unknown attachment" "passes.ini:$n: input = g_position gbuffer.positon: unknown attachment"
fresh; edit "draw = fullscreen" "draw = compute"; n=$(line_of 'draw = compute')
bad_table "an unknown draw kind" "passes.ini:$n: draw = compute: unknown draw kind"
fresh; edit "frag = blur.frag" "frag = blurr.frag"; n=$(line_of 'blurr.frag')
bad_table "a missing template" "passes.ini:$n: frag = blurr.frag: no such template"
fresh; edit "frag = blur.frag" "fragment = blur.frag"; n=$(line_of 'fragment = ')
bad_table "an unknown key" "passes.ini:$n: fragment = blur.frag: unknown key"
# row conditions (if KEY = VALUE): an unknown key or value, a malformed
# condition, and a row its variant keeps reading an output the variant drops
fresh; edit "output = packed rgba32f 0 if attachments.rsm = packed" "output = packed rgba32f 0 if attachments.rms = packed"
n=$(line_of 'attachments.rms')
bad_table "a condition on an unknown variant key" \
    "passes.ini:$n: output = packed rgba32f 0 if attachments.rms = packed: condition attachments.rms = packed: unknown variant key"
fresh; edit "input = rsm_packed rsm.packed if attachments.rsm = packed" "input = rsm_packed rsm.packed if attachments.rsm = pakced"
n=$(line_of 'pakced')
bad_table "a condition value the key does not take" \
    "passes.ini:$n: input = rsm_packed rsm.packed if attachments.rsm = pakced: condition attachments.rsm = pakced: .*unknown value, want separate.packed"
fresh; edit "output = packed rgba32f 0 if attachments.rsm = packed" "output = packed rgba32f 0 if attachments.rsm packed"
n=$(line_of 'if attachments.rsm packed')
bad_table "a condition without '='" "passes.ini:$n: output = packed rgba32f 0 if attachments.rsm packed: condition 'if attachments.rsm packed': want 'if KEY = VALUE'"
fresh; edit "output = packed rgba32f 0 if attachments.rsm = packed" "output = packed rgba32f 0 if attachments.rsm = separate"
n=$(line_of 'input = rsm_packed')
check_err "a packed variant reading the output its table keeps for separate" \
    "passes.ini:$n: input = rsm_packed rsm.packed: unknown attachment: pass 'rsm' writes no 'packed'" \
    env RSMC_TEMPLATES="$T/badtpl" "$RSMC" gen --no-cache --set attachments.rsm=packed -o "$T/bad-out"
check_exit "the same table generates the separate variant" 0 env RSMC_TEMPLATES="$T/badtpl" "$RSMC" gen \
    --no-cache --set rsm.size=64 --set rsm.samples=8 -o "$T/cond-sep"
fresh; rm "$T/badtpl/passes.ini"
bad_table "no pass table" "badtpl/passes.ini: cannot read: no pass table"
