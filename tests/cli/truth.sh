#!/usr/bin/env bash
# tests/cli/truth.sh — rsmc truth on tiny OpenGL runs of the bundled Cornell
# box: the no-visibility truth against the whole-map RSM gather (uniform
# weights, no distance clamp), two seeds, outputs, determinism, bad input.
. "$(dirname "$0")/../lib.sh"
SCENE="$ROOT/scenes/cornell-box/cornell.ini"
SZ=(-W 32 -H 32)
"$RSMC" gen --set rsm.size=256 -o "$T/sh" >/dev/null 2>"$T/gen.err" || { notok "gen (setup): $(head -c 300 "$T/gen.err")"; exit 1; }
"$RSMC" run --shaders "$T/sh" --backend gl "$SCENE" "${SZ[@]}" -o "$T/run" >/dev/null 2>"$T/run.err" ||
    { notok "run (setup): $(head -c 300 "$T/run.err")"; exit 1; }
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# the truth without visibility is the integral the whole-map RSM sums: at
# rsm.size 256 they agree to 3.7 % (rel L2, of which ~2.4 % is the truth's
# noise at 8192 spp) and 0.1 % in the mean; 6 % allows 2048 spp
check_exit "truth --no-visibility exits 0" 0 "$RSMC" truth "$T/run" --no-visibility --spp 2048 -o "$T/nv"
check "whole-map RSM within 6 % of the no-visibility truth" \
    python3 -c "import json; s=json.load(open('$T/nv/truth.json'))['vs_rsm_whole']; print('#', s); assert s['rel_l2'] < 0.06 and abs(s['bias'] - 1) < 0.02"

# the truth with visibility: outputs, determinism, two seeds
check_exit "truth exits 0" 0 "$RSMC" truth "$T/run" --spp 256 -o "$T/t1"
check "truth.exr has indirect.R/G/B and spp.Y" python3 - "$T/t1/truth.exr" <<'PY'
import sys; b = open(sys.argv[1], 'rb').read()
assert all(n in b for n in (b'indirect.R', b'indirect.G', b'indirect.B', b'spp.Y'))
PY
check "truth.json scores the run" test "$(json "$T/t1/truth.json" "d['vs_run']['pixels'] > 500 and 0 < d['vs_run']['bias'] < 1")" = True
check "error.png written" test -s "$T/t1/error.png"
"$RSMC" truth "$T/run" --spp 256 -o "$T/t1b" >/dev/null 2>&1
check "truth is deterministic for a seed" cmp -s "$T/t1/truth.exr" "$T/t1b/truth.exr"
"$RSMC" truth "$T/run" --spp 256 --seed 2 -o "$T/t2" >/dev/null 2>&1
check "two seeds differ but agree (mean within 2 %)" python3 -c "
import json; a=json.load(open('$T/t1/truth.json')); b=json.load(open('$T/t2/truth.json'))
print('#', a['mean_truth'], b['mean_truth']); assert a['mean_truth'] != b['mean_truth'] and abs(a['mean_truth']/b['mean_truth']-1) < 0.02"

# bad input: one line, exit 2, nothing written
check_err "truth --spp 0" 'truth: --spp 0: want an integer in 1\.\.' "$RSMC" truth "$T/run" --spp 0 -o "$T/bad"
cp -r "$T/run" "$T/nogb" && rm "$T/nogb/gbuffer.exr"
check_err "truth of a run without a G-buffer" 'nogb/gbuffer.exr: missing' "$RSMC" truth "$T/nogb" -o "$T/bad"
cp -r "$ROOT/scenes/cornell-box" "$T/scene-moved"
sed -i 's/^scale = 1/scale = 1.2/' "$T/scene-moved/cornell.ini"
cp -r "$T/run" "$T/moved"
sed -i "s#\"scene\":[^,]*#\"scene\":\t\"$T/scene-moved/cornell.ini\"#" "$T/moved/run.json"
check_err "truth of a scene that moved" 'the scene moved since the run' "$RSMC" truth "$T/moved" -o "$T/bad"
check_err "truth of a missing run" 'nothere: run folder not found' "$RSMC" truth "$T/nothere"
check "no output left by failures" test ! -e "$T/bad"

# Embree is opened on first use (src/dynlib.h), not linked: gen never maps
# it, and a libembree3.so.3 without its functions (an empty one found first
# on LD_LIBRARY_PATH) is one line naming it and its package, exit 2
check "rsmc does not link libembree3 or libtbb" bash -c "! readelf -d '$RSMC' | grep -E 'NEEDED.*(embree|tbb)'"
mkdir -p "$T/fake-embree"
if ${CC:-cc} -shared -fPIC -x c /dev/null -o "$T/fake-embree/libembree3.so.3" 2>"$T/cc.err"; then
    check_err "truth with an Embree lacking rtcNewDevice" \
        '^rsmc: libembree3\.so\.3: no function rtcNewDevice \(needed by rsmc truth and tune; install the Debian package libembree3-3' \
        env LD_LIBRARY_PATH="$T/fake-embree" "$RSMC" truth "$T/run" -o "$T/bad"
    check_err "tune with that Embree fails before sweeping" 'libembree3\.so\.3: no function rtcNewDevice' \
        env LD_LIBRARY_PATH="$T/fake-embree" "$RSMC" tune "$SCENE" --quick --size 32 --rounds 1 -o "$T/bad"
    check "no output left by a missing Embree" test ! -e "$T/bad"
else
    skip "truth with an Embree lacking rtcNewDevice" "cannot build a shared library: $(head -c 200 "$T/cc.err")"
fi

# tune: a 4-variant sweep at 32 x 32, one round; its best.ini generates and runs
check_exit "tune --quick exits 0" 0 "$RSMC" tune "$SCENE" --quick --size 32 --rounds 1 --spp 16 -o "$T/tune"
check "tune writes tune.json, tune.md, pareto.svg, best.ini" test -s "$T/tune/tune.json" -a -s "$T/tune/tune.md" -a -s "$T/tune/pareto.svg" -a -s "$T/tune/best.ini"
check "tune.json: 4 variants, each timed and scored" python3 -c "
import json; d=json.load(open('$T/tune/tune.json')); v=d['variants']
assert len(v) == 4 and all(x['frame_ms'] > 0 and 0 < x['rel_l2'] < 10 for x in v) and any(x['pareto'] for x in v)"
check "tune's best.ini generates and runs" bash -c "'$RSMC' gen '$T/tune/best.ini' -o '$T/best-sh' >/dev/null && '$RSMC' run --shaders '$T/best-sh' --backend gl '$SCENE' -W 32 -H 32 -o '$T/best-run' >/dev/null"
check_err "tune with a budget no variant meets names the fastest" 'budget-ms 0.001: no variant meets it; the fastest, n[0-9]+-r[0-9.]+-(paper|uniform), takes' "$RSMC" tune "$SCENE" --quick --size 32 --rounds 1 --spp 4 --budget-ms 0.001 -o "$T/bad"
check_err "tune --size 3" 'tune: --size 3: want an integer in 16\.\.4096' "$RSMC" tune "$SCENE" --size 3 -o "$T/bad"
check "no output left by tune failures" test ! -e "$T/bad"
