#!/usr/bin/env bash
# tests/cli/diff.sh — rsmc diff and rsmc ref on tiny OpenGL runs of the
# bundled Cornell box: exit codes, first diverging pass, missing passes and
# attachments, bad input, the determinism gate, the report's local-only links.
. "$(dirname "$0")/../lib.sh"
SCENE="$ROOT/scenes/cornell-box/cornell.ini"
SZ=(-W 64 -H 48)

"$RSMC" gen --set rsm.size=256 -o "$T/sh" >/dev/null 2>"$T/gen.err" || { notok "gen (setup): $(head -c 300 "$T/gen.err")"; exit 1; }
"$RSMC" gen --set rsm.size=256 --set rsm.enabled=false -o "$T/sh-norsm" >/dev/null 2>"$T/gen.err" ||
    { notok "gen norsm (setup): $(head -c 300 "$T/gen.err")"; exit 1; }
for r in a a2; do
    "$RSMC" run --shaders "$T/sh" --backend gl "$SCENE" "${SZ[@]}" -o "$T/run-$r" >/dev/null 2>"$T/run.err" ||
        { notok "run $r (setup): $(head -c 300 "$T/run.err")"; exit 1; }
done
"$RSMC" run --shaders "$T/sh-norsm" --backend gl "$SCENE" "${SZ[@]}" -o "$T/run-norsm" >/dev/null 2>"$T/run.err" ||
    { notok "run norsm (setup): $(head -c 300 "$T/run.err")"; exit 1; }

# two runs of the same variant agree, and bit for bit (llvmpipe is deterministic)
check_exit "diff same variant exits 0" 0 "$RSMC" diff "$T/run-a" "$T/run-a2"
check "diff prints the summary line last" grep -qE '^diff: ([0-9]+) attachments, \1 within tolerance, 0 over$' <(tail -1 "$T/out")
check_exit "diff --same on two identical runs exits 0" 0 "$RSMC" diff --same "$T/run-a" "$T/run-a2"

# another variant: lighting is the first pass that differs
check_exit "diff rsm.enabled=false vs default exits 1" 1 "$RSMC" diff "$T/run-a" "$T/run-norsm" -o "$T/d-norsm"
check "diff names the first diverging pass" grep -q '^first diverging pass: lighting$' "$T/out"
check "diff table marks lighting.color FAIL" grep -qE '^lighting +color .* FAIL$' "$T/out"
check "diff table marks gbuffer rows PASS" grep -qE '^gbuffer +position .* PASS$' "$T/out"
check_exit "diff --same reports nondeterminism" 1 "$RSMC" diff --same "$T/run-a" "$T/run-norsm"
check "diff --same says nondeterminism" grep -q 'nondeterminism' "$T/out"

# the report: self-contained, local images that exist
check "report.html exists" test -s "$T/d-norsm/report.html"
check "report.html has no network reference" bash -c "! grep -qi 'http' '$T/d-norsm/report.html'"
check "report names the first diverging pass" grep -q 'First diverging pass: <b>lighting</b>' "$T/d-norsm/report.html"
imgs_ok() {
    local n=0 src
    for src in $(grep -o 'src="[^"]*"' "$1/report.html" | sed 's/^src="//; s/"$//'); do
        case $src in /* | *:*) return 1 ;; esac
        [ -f "$1/$src" ] || return 1
        n=$((n + 1))
    done
    [ "$n" -ge 42 ] # 14 attachments x (A, B, heat)
}
check "report images are relative and exist" imgs_ok "$T/d-norsm"
check "diff.json names the first diverging pass" grep -q '"first_diverging_pass":.*"lighting"' "$T/d-norsm/diff.json"
check "heatmap written" test -s "$T/d-norsm/heat/lighting.color.png"

# a missing pass, a missing attachment
cp -r "$T/run-a2" "$T/run-miss"
rm "$T/run-miss/ssao.exr"
check_exit "missing pass exits 1" 1 "$RSMC" diff "$T/run-a" "$T/run-miss"
check "missing pass is named" grep -q 'pass ssao missing in run B' "$T/out"
cp -r "$T/run-a2" "$T/run-att"
cp "$T/run-a2/rsm.exr" "$T/run-att/gbuffer.exr"
check_exit "missing attachment exits 1" 1 "$RSMC" diff "$T/run-a" "$T/run-att"
check "missing attachment is named" grep -q 'attachment gbuffer.albedo missing in run B' "$T/out"
check "first diverging pass gbuffer" grep -q '^first diverging pass: gbuffer$' "$T/out"

# tolerance files
printf '[lighting.color]\nabs = 1000\n[lighting.indirect]\nabs = 1000\n' >"$T/loose.ini"
check_exit "a loose tolerance file lets the variants pass" 0 "$RSMC" diff "$T/run-a" "$T/run-norsm" --tolerances "$T/loose.ini"
check_exit "the example tolerance file parses" 0 "$RSMC" diff "$T/run-a" "$T/run-a2" --tolerances "$ROOT/tests/data/tolerances.ini"
printf '[normal]\nabs = 1\n' >"$T/bad.ini"
check_err "bad tolerance key: one line naming file:line" 'bad\.ini:2: .*abs=1' "$RSMC" diff "$T/run-a" "$T/run-a2" --tolerances "$T/bad.ini"

# bad input
check_err "diff of a missing run folder" 'nonexistent: run folder not found' "$RSMC" diff "$T/run-a" "$T/nonexistent"
check_err "diff with one folder" 'want two run folders' "$RSMC" diff "$T/run-a"
mkdir -p "$T/run-broken"
echo "not an exr" >"$T/run-broken/lighting.exr"
check_err "diff of an unreadable EXR" 'lighting\.exr' "$RSMC" diff "$T/run-a" "$T/run-broken"
check_err "diff -o in a bad place leaves nothing" '.' "$RSMC" diff "$T/run-a" "$T/nonexistent" -o "$T/d-none"
check "no output folder after an error" test ! -e "$T/d-none"

# ref: the CPU reference agrees with the GPU run
check_exit "ref on a gl run exits 0" 0 "$RSMC" ref "$T/run-a" -o "$T/ref-a"
check "ref summary line" grep -qE '^ref: ssao PASS .* blur PASS .* lighting PASS' <(tail -1 "$T/out")
check "ref writes ref.json and report" test -s "$T/ref-a/ref.json" -a -s "$T/ref-a/report.html" -a -s "$T/ref-a/lighting.exr"
check "ref report has no network reference" bash -c "! grep -qi 'http' '$T/ref-a/report.html'"
check_exit "ref sampled (--samples 500 --seed 7) exits 0" 0 "$RSMC" ref "$T/run-a" --samples 500 --seed 7
# ref output EXRs have the run's layout: diff them against the run itself
mkdir -p "$T/ref-as-run"
cp "$T/ref-a/ssao.exr" "$T/ref-a/blur.exr" "$T/ref-a/lighting.exr" "$T/ref-as-run/"
mkdir -p "$T/run-a-screen"
cp "$T/run-a/ssao.exr" "$T/run-a/blur.exr" "$T/run-a/lighting.exr" "$T/run-a-screen/"
check_exit "diff of run vs its CPU reference exits 0" 0 "$RSMC" diff "$T/run-a-screen" "$T/ref-as-run"
# a run whose shaders differ from what run.json claims fails ref
cp -r "$T/run-norsm" "$T/run-lie"
sed -i "s#\"shaders\":[^,]*#\"shaders\":\t\"$T/sh\"#" "$T/run-lie/run.json"
check_exit "ref with the wrong shaders exits 1" 1 "$RSMC" ref "$T/run-lie"
check "ref names lighting FAIL" grep -qE '^ref: ssao PASS .* lighting FAIL' <(tail -1 "$T/out")
check_err "ref of a missing run" 'nonexistent: run folder not found' "$RSMC" ref "$T/nonexistent"
check_err "ref with a bad option" 'unknown option --bogus' "$RSMC" ref "$T/run-a" --bogus
check_err "ref --samples 0" 'samples 0' "$RSMC" ref "$T/run-a" --samples 0
