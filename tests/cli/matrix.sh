#!/usr/bin/env bash
# tests/cli/matrix.sh — `rsmc matrix`: bad matrix files (one line, exit 2,
# nothing written); a small matrix through ninja (summary.json, junit.xml,
# summary.html, a second ninja with no work, an edited variant reruns only
# its own jobs); the same matrix in 3 shards, merged, equals the unsharded
# summary; goldens (--update-golden, then a changed golden fails); an
# interrupted ninja leaves no staged folder and the next one finishes; and
# summary.html in headless Chromium (not blank; a blank page fails).
. "$(dirname "$0")/../lib.sh"
CORNELL="$ROOT/scenes/cornell-box/cornell.ini"
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}

# ---- bad input: one line naming file, line, key and value; nothing written
bad() { # NAME REGEX INI_TEXT [ARGS...]
    local n=$1 re=$2 text=$3
    shift 3
    printf '%s\n' "$text" >"$T/bad.ini"
    check_err "$n" "$re" "$RSMC" matrix "$T/bad.ini" -o "$T/bad-out" "$@"
    check "$n: nothing written" test ! -e "$T/bad-out"
}
GOOD="[matrix]
backends = gl
[variant seed]
[scene c]
path = $CORNELL"
bad "unknown key" 'bad.ini:2: \[matrix\] colour = red: unknown key' "[matrix]
colour = red"
bad "unknown backend" 'bad.ini:2: \[matrix\] backends = gl dx12: want' "[matrix]
backends = gl dx12"
bad "bad size" 'bad.ini:2: \[matrix\] sizes = 128x0: want' "[matrix]
sizes = 128x0"
bad "missing scene file" 'bad.ini:4: \[scene c\] path = nowhere.ini: file not found' "[matrix]
[variant seed]
[scene c]
path = nowhere.ini"
bad "unknown variant in a scene" "bad.ini:6: \[scene c\] variants = seed nope: 'nope' is no \[variant\]" "$GOOD
variants = seed nope"
bad "bad compare end" 'bad.ini:8: \[compare x\] b = c/seed/baked: want SCENE/VARIANT' "$GOOD
[compare x]
a = c/seed/baked/gl
b = c/seed/baked"
bad "bad section" 'bad.ini:1: \[thing x\]: want \[matrix\]' "[thing x]"
# what gen and run would refuse is refused when the graph is planned
bad "unknown key in a variant's set" "bad.ini:4: \[variant v\] set = rsm.samples=8 rsm.bogus=1: unknown key 'rsm.bogus'" "[matrix]
backends = gl
[variant v]
set = rsm.samples=8 rsm.bogus=1"
bad "bad value in a variant's set" 'bad.ini:4: \[variant v\] set = rsm.samples=-4: rsm.samples=-4: out of range, want 1\.\.1024' "[matrix]
backends = gl
[variant v]
set = rsm.samples=-4"
bad "bad value in [matrix] set" 'bad.ini:2: \[matrix\] set = pcss.mode=soft: pcss.mode=soft: unknown value' "[matrix]
set = pcss.mode=soft"
bad "a set word without =" "bad.ini:2: \[matrix\] set = rsm.samples: 'rsm.samples': want blank-separated KEY=VALUE words" "[matrix]
set = rsm.samples"
bad "unknown preset" 'bad.ini:2: \[matrix\] preset = slow: unknown preset' "[matrix]
preset = slow"
bad "bad size of a scene" 'bad.ini:6: \[scene c\] sizes = 64x64 99999x8: want 1\.\.8 sizes' "$GOOD
sizes = 64x64 99999x8"
sed 's/^fov = 40/fov = 40\nzoom = 2/' "$CORNELL" >"$T/s_key.ini"
bad "a scene file with an unknown key" 's_key\.ini:[0-9]+: camera\.zoom=2: unknown key' "[matrix]
[variant seed]
[scene c]
path = $T/s_key.ini"
sed 's#^path = .*#path = $RSMC_SCENES/no-such/model.obj#' "$CORNELL" >"$T/s_model.ini"
bad "a scene whose model is not there" 's_model\.ini:[0-9]+: model\.path=\$RSMC_SCENES/no-such/model\.obj: .*/no-such/model\.obj: cannot load: no such file \(set RSMC_SCENES' "[matrix]
[variant seed]
[scene c]
path = $T/s_model.ini"
bad "bad --shard" '--shard wants K/N.*4/3' "$GOOD" --shard 4/3
TEST_TOTAL_SHARDS=3 TEST_SHARD_INDEX=3 bad "bad TEST_SHARD_INDEX" 'TEST_TOTAL_SHARDS=3 TEST_SHARD_INDEX=3' "$GOOD"

# ---- a small matrix: 3 variants x 2 scenes x gl, vk at 48x48 (the
# determinism gate, repeat = 2, is in tests/cli/equivalence.sh)
printf '%s\n' "[matrix]
preset = seed
set = rsm.size=128
backends = gl vk
sizes = 48x48
golden = golden
[variant seed]
[variant no-ssao]
set = ssao.enabled=false
[variant pcf]
set = pcss.mode=pcf
[variant bright]
set = rsm.intensity=1.5
product = no
[scene cornell]
path = $CORNELL
[scene shift]
path = $ROOT/tests/data/cornell-shift.ini
variants = seed pcf
[compare bright]
row = negative
a = cornell/seed/baked/gl
b = cornell/bright/baked/vk
expect = fail
attachment = lighting.color
[compare same-must-fail]
row = negative
a = cornell/seed/baked/gl
b = cornell/seed/baked/vk
expect = fail" >"$T/small.ini"
# summary.json's results without the links (which name the folder they are in)
printf '%s\n' "import json, sys" "s = json.load(open(sys.argv[1]))" "for k in ('jobs', 'comparisons'):" \
    "    for e in s[k]: e.pop('report', None); e.pop('log', None)" "print(json.dumps(s, indent=1, sort_keys=True))" >"$T/proj.py"
check "rsmc matrix writes build.ninja" "$RSMC" matrix "$T/small.ini" -o "$T/all"
ninja -C "$T/all" -j2 >"$T/all.log" 2>&1
check "ninja runs the graph" grep -q "^matrix: 17 comparisons: 16 pass, 1 fail, 0 error; 15 jobs, 0 failed" "$T/all.log"
check "no staged folder left" bash -c "! find '$T/all' -name '*.tmp*' | grep -q ."
check "a second ninja has no work to do" bash -c "ninja -C '$T/all' -n | grep -q 'no work to do'"
check "the negative compare passes (bright FAILS in lighting.color)" python3 -c "
import json; s = json.load(open('$T/all/summary.json'))
e = {c['id']: c for c in s['comparisons']}
assert e['negative bright']['status'] == 'pass', e['negative bright']
assert e['negative same-must-fail']['status'] == 'fail'
assert e['cornell/seed/baked diff gl-vk']['status'] == 'pass'
assert e['cornell/seed/baked ref vk']['kind'] == 'ref'
assert sorted(d.split(':')[0] for d in s['drivers']) == ['gl', 'vk'], s['drivers']"
check "junit.xml: one test case per comparison, the failure named" python3 -c "
import xml.etree.ElementTree as ET; r = ET.parse('$T/all/junit.xml').getroot()
cases = r.findall('.//testcase'); f = [c for c in cases if c.find('failure') is not None]
assert len(cases) == 17 and r.get('failures') == '1', (len(cases), r.attrib)
assert f[0].get('classname') == 'negative' and f[0].get('name') == 'same-must-fail'"
links_ok() { # DIR N: every href of summary.html is a relative path to a file that exists, N of them
    local n=0 ref
    for ref in $(grep -oE 'href="[^"]*"' "$1/summary.html" | sed -E 's/^href="//; s/"$//'); do
        case $ref in /* | *:*) echo "non-local link $ref" >&2; return 1 ;; esac
        [ -f "$1/$ref" ] || { echo "missing $ref" >&2; return 1; }
        n=$((n + 1))
    done
    [ "$n" -eq "$2" ]
}
check "summary.html links every comparison's report.html" links_ok "$T/all" 17

# edit one variant: only its gen, runs and comparisons run again
sed -i 's/^set = pcss.mode=pcf$/set = pcss.mode=pcf pcss.samples=8/' "$T/small.ini"
ninja -C "$T/all" -j2 >"$T/edit.log" 2>&1
others=$(grep -E '^\[[0-9]+/[0-9]+\] ' "$T/edit.log" | grep -vE '\] (gen pcf/|(cornell|shift)/pcf[/ ]|rsmc matrix|summary.json)' | wc -l)
check "an edited variant reruns only its jobs ($others others)" test "$others" -eq 0
check "... and they did run" grep -q '\] cornell/pcf/baked diff gl-vk' "$T/edit.log"
sed -i 's/ pcss.samples=8$//' "$T/small.ini"
ninja -C "$T/all" -j2 >/dev/null 2>&1

# ---- 3 shards, each its own folder (machine), merged
for k in 1 2 3; do
    "$RSMC" matrix "$T/small.ini" -o "$T/s$k" --shard $k/3 && ninja -C "$T/s$k" -j2 >"$T/s$k.log" 2>&1
done
TEST_TOTAL_SHARDS=3 TEST_SHARD_INDEX=1 "$RSMC" matrix "$T/small.ini" -o "$T/bazel"
check "TEST_SHARD_INDEX=1 of 3 is --shard 2/3" cmp "$T/bazel/plan.json" "$T/s2/plan.json"
check "the shards own disjoint comparisons, at least 3 each" python3 -c "
import json; s = [json.load(open('$T/s%d/summary.json' % k)) for k in (1, 2, 3)]
ids = [c['id'] for x in s for c in x['comparisons']]
assert len(ids) == len(set(ids)) == 17, len(ids)
assert min(x['counts']['comparisons'] for x in s) >= 3, [x['counts'] for x in s]"
check_exit "merge exits 1 (one comparison fails)" 1 "$RSMC" matrix --merge "$T/s1" "$T/s2" "$T/s3" -o "$T/merged"
python3 "$T/proj.py" "$T/all/summary.json" >"$T/all.proj"
python3 "$T/proj.py" "$T/merged/summary.json" >"$T/merged.proj"
check "the merged shards give the unsharded summary" cmp "$T/all.proj" "$T/merged.proj"
check "the merged summary.html links into the shard folders" links_ok "$T/merged" 17

# ---- goldens: gl's runs stored (only the store edges run), then diffed; a changed golden fails
"$RSMC" matrix "$T/small.ini" -o "$T/all" --update-golden gl && ninja -C "$T/all" -j2 >"$T/g1.log" 2>&1
check "--update-golden gl runs only the 5 store edges" test "$(grep -cE '^\[[0-9]+/[0-9]+\] .* store-golden gl$' "$T/g1.log")" -eq 5 -a \
    "$(grep -cE '^\[[0-9]+/[0-9]+\] .* (run|diff|ref) ' "$T/g1.log")" -eq 0
G="$T/golden/cornell/seed/baked/gl"
check "the golden holds the run, driver strings and variant key" python3 -c "
import json, os; g = json.load(open('$G/golden.json'))
assert g['renderer'] and g['version'] and len(g['variant_key']) == 16 and g['backend'] == 'gl', g
assert os.path.isfile('$G/lighting.exr') and os.path.isfile('$G/run.json')"
"$RSMC" matrix "$T/small.ini" -o "$T/all" && ninja -C "$T/all" -j2 >"$T/g2.log" 2>&1
check "later runs are diffed against the goldens (5 pass)" python3 -c "
import json; c = [e for e in json.load(open('$T/all/summary.json'))['comparisons'] if e['kind'] == 'golden']
assert len(c) == 5 and all(e['status'] == 'pass' for e in c), [(e['id'], e['status']) for e in c]"
# a "driver update": the golden's lighting comes from another variant
cp "$T/all/run/cornell/pcf/baked/gl.1/lighting.exr" "$G/lighting.exr"
ninja -C "$T/all" -j2 >"$T/g3.log" 2>&1
check "a changed golden shows as a golden failure (and only that edge reran)" python3 -c "
import json; c = {e['id']: e for e in json.load(open('$T/all/summary.json'))['comparisons']}
e = c['cornell/seed/baked golden gl']
assert e['status'] == 'fail' and e['first_diverging_pass'] == 'lighting', e
assert open('$T/g3.log').read().count('] cornell/') == 1"

# ---- an interrupt stops ninja cleanly; the next ninja finishes the work
"$RSMC" matrix "$T/small.ini" -o "$T/int" >/dev/null
setsid ninja -C "$T/int" -j2 >"$T/int.log" 2>&1 &
pid=$!
for _ in $(seq 50); do grep -q 'run gl' "$T/int.log" && break; sleep 0.2; done
sleep 1
kill -INT -- -"$pid" 2>/dev/null
wait "$pid"
rc=$?
check "interrupted ninja exits non-zero ($rc)" test "$rc" -ne 0
check "no staged folder left after the interrupt" bash -c "! find '$T/int' -name '*.tmp*' | grep -q ."
check "the next ninja finishes every job" bash -c "ninja -C '$T/int' -j2 >/dev/null 2>&1 && grep -q '\"job_errors\":\s*0' '$T/int/summary.json' && grep -q '\"comparisons\":\s*22' '$T/int/summary.json'"

# ---- summary.html in headless Chromium
if [ ! -x "$CHROMIUM" ]; then
    notok "chromium not found at $CHROMIUM (scripts/deps.sh installs it)"
    exit 0
fi
# the PNG decoder of report_browser.sh (prints WIDTH HEIGHT DISTINCT_COLOURS)
sed -n "/^cat >\"\$T\/pngcheck.py\" <<'PY'\$/,/^PY\$/p" "$ROOT/tests/cli/report_browser.sh" | sed '1d;$d' >"$T/pngcheck.py"
shoot() { # HTML PNG
    timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-background-networking \
        --disable-component-update --disable-sync --no-first-run --user-data-dir="$(mktemp -d "$T/chrome.XXXXXX")" \
        --screenshot="$2" --window-size=1200,700 "file://$1" >"$T/chrome.log" 2>&1
}
# a grid of green, red and yellow cells with text has many colours; a blank page a handful
grid_shown() { # PNG
    local out w h n
    out=$(python3 "$T/pngcheck.py" "$1") || return 1
    echo "# $1: $out"
    read -r w h n <<<"$out"
    [ "$w" -eq 1200 ] && [ "$h" -eq 700 ] && [ "$n" -ge 100 ]
}
shoot "$T/merged/summary.html" "$T/grid.png"
check "summary.html screenshot is 1200x700 and not blank (>= 100 colours)" grid_shown "$T/grid.png"
echo '<!DOCTYPE html><html><body></body></html>' >"$T/blank.html"
shoot "$T/blank.html" "$T/blank.png"
check "a blank page fails the same check" bash -c "test -s '$T/blank.png' && ! python3 '$T/pngcheck.py' '$T/blank.png' | awk '{exit !(\$3 >= 100)}'"
[ -n "${RSMC_KEEP_SHOT:-}" ] && cp "$T/grid.png" "$RSMC_KEEP_SHOT"
exit 0
