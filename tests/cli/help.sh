#!/usr/bin/env bash
# Help, --version, the man page, the bundled-scene lookup and the progress
# line (issue 15 A): `rsmc help CMD`, `rsmc CMD --help|-h` exit 0 with every
# option and its default on stdout; every option listed is accepted by its
# parser, is in the parser's source and in docs/rsmc.1, which groff passes
# without a warning; progress only on a terminal (script(1) gives a pty).
source "$(dirname "$0")/../lib.sh"
cd "$ROOT"
CMDS="gen run diff ref bench truth tune matrix"

# ---- help pages -------------------------------------------------------------
for c in $CMDS; do
    "$RSMC" help "$c" >"$T/help-$c" 2>"$T/help-$c.err"
    rc=$?
    check "help $c: exit 0, stdout only" test "$rc" -eq 0 -a -s "$T/help-$c" -a ! -s "$T/help-$c.err"
    for h in --help -h; do
        "$RSMC" "$c" "$h" >"$T/h" 2>"$T/h.err"
        rc=$?
        check "$c $h: exit 0, the same page as help $c" \
            test "$rc" -eq 0 -a ! -s "$T/h.err" -a "$(cat "$T/h")" = "$(cat "$T/help-$c")"
    done
    # after other options too: help wins over whatever else is on the line
    check_exit "$c -o X --help exits 0" 0 "$RSMC" "$c" -o "$T/never" --help
    check "$c --help wrote nothing" test ! -e "$T/never"
    check "help $c: every option has its default or [required]" python3 - "$T/help-$c" <<'PY'
import re, sys
lines = [l for l in open(sys.argv[1]).read().split("\n") if l.startswith("  ") and not l.startswith("   ")]
assert len(lines) >= 3, lines
for l in lines:
    if l.lstrip().startswith("-h, --help"):
        continue
    assert re.search(r"\[(default: .+|required)\]$", l), l
PY
done
for top in help --help -h; do
    "$RSMC" $top >"$T/top" 2>"$T/top.err"
    rc=$?
    check "rsmc $top: exit 0, lists every command" \
        bash -c '[ '$rc' -eq 0 ] && [ ! -s "$1.err" ] && for c in '"$CMDS"'; do grep -qE "^  $c " "$1" || exit 1; done' _ "$T/top"
done
check "top help names the environment variables" \
    bash -c 'for v in RSMC_TEMPLATES RSMC_SCENES XDG_CACHE_HOME RSMC_NULL_DELAY_MS; do grep -q "$v" "$1" || exit 1; done' _ "$T/top"
check_err "help of an unknown command: one line" "help: unknown command 'nope'" "$RSMC" help nope
check_err "an unknown command: one line" "unknown command 'nope'" "$RSMC" nope
check_err "no command: one line" "no command \(want gen, run" "$RSMC"

# ---- the option tables against the parsers, their sources and the man page ---
# opt_flags CMD : "FLAG VALUE" per option of the help page (VALUE "" for none)
opt_flags() {
    sed -n 's/^  \(-[^ ]*\)\( \([^ ]*\)\)\{0,1\}  .*/\1 \3/p' "$T/help-$1" | grep -v '^-h,'
}
# sample VALUE-NAME : a value its parser takes
sample() {
    case $1 in
        N | S | W | H) echo 64 ;;
        R) echo 2 ;;
        T | Q) echo 1.5 ;;
        K/N) echo 1/2 ;;
        KEY=VALUE) echo rsm.samples=8 ;;
        KEY=V1,V2,...) echo rsm.samples=8,16 ;;
        *'|'*) echo "${1%%|*}" ;;
        *) echo "$1" ;;
    esac
}
for c in $CMDS; do
    bad=""
    while read -r flag val; do
        args=("$flag")
        [ -n "$val" ] && args+=("$(sample "$val")")
        # the parser takes FLAG and goes on to the next argument
        "$RSMC" "$c" "${args[@]}" --zzz-bogus >/dev/null 2>"$T/e"
        rc=$?
        if [ $rc -ne 2 ] || ! grep -q -- "--zzz-bogus" "$T/e"; then bad="$bad $flag(exit $rc: $(head -c 120 "$T/e"))"; fi
    done < <(opt_flags "$c")
    check "$c: its parser accepts every option of its help${bad:+:$bad}" test -z "$bad"
done
check "the parsers know no option their help leaves out" python3 - "$T" <<'PY'
import re, sys
files = {"gen": "gen/gen.c", "run": "runtime/run.c", "diff": "src/diff.c", "ref": "src/ref.c", "bench": "src/bench.c",
         "matrix": "src/matrix.c"}
bad = []
for cmd, path in files.items():
    page = open("%s/help-%s" % (sys.argv[1], cmd)).read()
    # the options, and the mode switches of the usage lines (matrix --merge)
    helped = set(re.findall(r"^  (-[^ ,]+)", page, re.M)) | set(re.findall(r"rsmc \w+ (--[-a-z]+)", page))
    helped |= set(re.findall(r"\| (--[-a-z]+)", page))
    src = set(re.findall(r'strcmp\([^,()]+, "(-[-A-Za-z0-9]+)"\)', open(path).read()))
    bad += ["%s %s" % (cmd, f) for f in sorted(src - helped)]
assert not bad, bad
PY
check "docs/rsmc.1 has every option of every help page, in its command's section" python3 - "$T" <<'PY'
import re, sys
man = open("docs/rsmc.1").read().replace("\\-", "-").replace("\\e", "\\")
sections = dict(re.findall(r"^\.SS rsmc (\w+)\n(.*?)(?=^\.S[SH] )", man, re.M | re.S))
bad = []
for cmd in ["gen", "run", "diff", "ref", "bench", "truth", "tune", "matrix"]:
    text = sections.get(cmd, "")
    for f in re.findall(r"^  (-[^ ,]+)", open("%s/help-%s" % (sys.argv[1], cmd)).read(), re.M):
        if f in ("-h",):
            continue
        if not re.search(r"^\.(TP\n)?\.?[A-Z]*\s*" + re.escape(f) + r"\b", text, re.M) and ("\n.B " + f) not in text \
                and ("\n.BI " + f) not in text and ("\n.BR " + f) not in text:
            bad.append("%s %s" % (cmd, f))
assert not bad, bad
for v in ["RSMC_TEMPLATES", "RSMC_SCENES", "RSMC_NULL_DELAY_MS", "XDG_CACHE_HOME"]:
    assert v in sections.get("ENVIRONMENT", man), v
for s in ["EXIT STATUS", "ENVIRONMENT", "FILES", "EXAMPLES"]:
    assert ".SH " + s in man, s
PY
if command -v groff >/dev/null; then
    groff -man -ww -z docs/rsmc.1 >"$T/groff" 2>&1
    rc=$?
    check "groff -man -ww -z docs/rsmc.1: no warning ($(head -c 200 "$T/groff"))" test $rc -eq 0 -a ! -s "$T/groff"
    check "docs/rsmc.1 is plain ASCII (no preconv needed)" bash -c '! LC_ALL=C grep -q "[^ -~	]" docs/rsmc.1'
else
    skip "groff checks the man page" "groff is not installed (scripts/deps.sh installs groff-base)"
fi

# ---- --version ------------------------------------------------------------------
"$RSMC" --version >"$T/v" 2>"$T/v.err"
rc=$?
check "--version: exit 0, ends with a newline" test $rc -eq 0 -a ! -s "$T/v.err" -a "$(tail -c 1 "$T/v" | od -An -c | tr -d ' ')" = '\n'
check "--version: rsmc, glslang, SPIRV-Tools, assimp, OpenEXR one per line" python3 - "$T/v" <<'PY'
import re, sys
lines = open(sys.argv[1]).read().split("\n")
assert re.fullmatch(r"rsmc \d+\.\d+\.\d+", lines[0]), lines
for lib in ["glslang", "SPIRV-Tools", "assimp", "OpenEXR"]:
    assert any(re.match(lib + r" v?\d+\.\d+", l) for l in lines[1:]), (lib, lines)
PY
check "--version: glslang's is the headers' (build_info.h)" \
    grep -q "^glslang $(sed -n 's/^#define GLSLANG_VERSION_MAJOR //p' /usr/include/glslang/build_info.h)\.$(sed -n 's/^#define GLSLANG_VERSION_MINOR //p' /usr/include/glslang/build_info.h)\." "$T/v"

# ---- bundled scenes ------------------------------------------------------------
"$RSMC" gen --preset seed --no-cache -o "$T/sh" 2>"$T/e" || echo "# gen: $(cat "$T/e")"
mkdir -p "$T/w/cornell-box"
(
    cd "$T/w" || exit 1
    check_exit "run null of the bundled name 'cornell' from another folder" 0 \
        "$RSMC" run --shaders "$T/sh" --backend null cornell -W 16 -H 16 -o "$T/w/n1"
    check "run.json records the bundled file" python3 -c '
import json, os, sys
s = json.load(open(sys.argv[1]))["scene"]
assert os.path.samefile(s, sys.argv[2]), s' "$T/w/n1/run.json" "$ROOT/scenes/cornell-box/cornell.ini"
    check_exit "run null of cornell-box/cornell.ini (inside the bundled folder)" 0 \
        "$RSMC" run --shaders "$T/sh" --backend null cornell-box/cornell.ini -W 16 -H 16 -o "$T/w/n2"
    # a path that exists wins over the bundled one: a local copy 24 wide
    sed -e "s#^path = .*#path = $ROOT/scenes/cornell-box/CornellBox-Original.obj#" -e "s/^width = .*/width = 24/" \
        "$ROOT/scenes/cornell-box/cornell.ini" >cornell-box/cornell.ini
    check_exit "run null of an existing local cornell-box/cornell.ini" 0 \
        "$RSMC" run --shaders "$T/sh" --backend null cornell-box/cornell.ini -H 16 -o "$T/w/n3"
    check "the local file won (width 24)" python3 -c '
import json, sys
j = json.load(open(sys.argv[1])); assert j["width"] == 24 and j["scene"] == "cornell-box/cornell.ini", j' "$T/w/n3/run.json"
    check_err "an unknown bare name: one line listing the bundled names" \
        "scene nosuch: not a file and not a bundled scene \(bundled in .*: bunny, bunny-144k, conference, cornell, nefertiti, sponza\)" \
        "$RSMC" run --shaders "$T/sh" --backend null nosuch -o "$T/w/n4"
    check "... and wrote nothing" test ! -e "$T/w/n4"
    check_err "a missing path still names the file" "missing\.ini: cannot read" \
        "$RSMC" run --shaders "$T/sh" --backend null missing.ini -o "$T/w/n5"
)
"$RSMC" help scenes >"$T/sc"
check "help scenes lists cornell with its file" grep -qE "^  cornell +/.*/cornell-box/cornell\.ini$" "$T/sc"

# ---- progress line: on a terminal only, --quiet silences it ----------------------
if command -v script >/dev/null; then
    # on_tty OUT CMD... : runs CMD with a pty as stdin/stdout/stderr, output into OUT
    on_tty() {
        local out=$1
        shift
        script -qec "$(printf '%q ' "$@")" /dev/null </dev/null >"$out" 2>&1
    }
    on_tty "$T/tty1" "$RSMC" gen --preset seed --no-cache --sweep rsm.samples=8,16 -o "$T/sw1"
    check "gen --sweep on a terminal: '\\r'-drawn 'gen --sweep: 2/2 variants', then erased" python3 - "$T/tty1" <<'PY'
import re, sys
t = open(sys.argv[1], "rb").read().decode()
assert re.search(r"\rgen --sweep: 0/2 variants, 0:00 elapsed *\r", t), repr(t)
assert re.search(r"\rgen --sweep: 2/2 variants, \d+:\d\d elapsed *\r", t), repr(t)
assert re.search(r"\r +\r$", t), repr(t)
PY
    "$RSMC" gen --preset seed --no-cache --sweep rsm.samples=8,16 -o "$T/sw2" >"$T/p.out" 2>"$T/p.err"
    check "gen --sweep in a pipe: nothing on stderr" test ! -s "$T/p.err" -a ! -s "$T/p.out"
    on_tty "$T/tty2" "$RSMC" gen --preset seed --no-cache --quiet --sweep rsm.samples=8,16 -o "$T/sw3"
    check "gen --sweep --quiet on a terminal: no progress line" bash -c '! grep -q "gen --sweep:" "$1" && [ -d "$2" ]' _ "$T/tty2" "$T/sw3"
    on_tty "$T/tty3" env RSMC_NULL_DELAY_MS=30 "$RSMC" run --shaders "$T/sh" --backend null cornell -W 16 -H 16 --frames 12 -o "$T/f1"
    check "run --frames 12 on a terminal: 'run: 12/12 frames' with time left on the way" python3 - "$T/tty3" <<'PY'
import re, sys
t = open(sys.argv[1], "rb").read().decode()
assert re.search(r"\rrun: 12/12 frames, \d+:\d\d elapsed *\r", t), repr(t)
assert re.search(r"\rrun: \d+/12 frames, \d+:\d\d elapsed, ~\d+:\d\d left *\r", t), repr(t)
PY
    RSMC_NULL_DELAY_MS=30 "$RSMC" run --shaders "$T/sh" --backend null cornell -W 16 -H 16 --frames 12 -o "$T/f2" 2>"$T/p.err" >/dev/null
    check "run --frames in a pipe: nothing on stderr" test ! -s "$T/p.err"
    on_tty "$T/tty4" "$RSMC" run --shaders "$T/sh" --backend null cornell -W 16 -H 16 --frames 3 --quiet -o "$T/f3"
    check "run --frames --quiet on a terminal: no progress line" bash -c '! grep -qE "run: [0-9]+/" "$1" && [ -d "$2" ]' _ "$T/tty4" "$T/f3"
    on_tty "$T/tty5" "$RSMC" bench --quick --gen-only -o "$T/b1"
    check "bench on a terminal: 'bench: 3/3 runs' (its children are counted)" \
        bash -c 'tr "\r" "\n" <"$1" | grep -qE "^bench: 3/3 runs, [0-9]+:[0-9]{2} elapsed" && [ -s "$2/bench.json" ]' _ "$T/tty5" "$T/b1"
    # (bench in a pipe: the same module as gen and run above, and tests/cli/bench.sh)
else
    skip "progress line on a terminal" "script(1) is not installed (scripts/deps.sh installs bsdutils)"
fi

# ---- quiet build lines, make V=1, the demo's summary ---------------------------------
make --no-print-directory BUILD="$T/b" "$T/b/obj/src/mathx.o" >"$T/mk" 2>&1
check "make: one 'CC file' line per object by default" bash -c '[ "$(cat "$1")" = "  CC     src/mathx.c" ]' _ "$T/mk"
rm -f "$T/b/obj/src/mathx.o"
make --no-print-directory V=1 BUILD="$T/b" "$T/b/obj/src/mathx.o" >"$T/mk" 2>&1
check "make V=1: the compiler command line" grep -qE -- "-c src/mathx.c -o $T/b/obj/src/mathx.o$" "$T/mk"
DEMO_OUT="$T/demo" DEMO_SIZE=32 bash scripts/demo.sh "$BUILD" >"$T/demo.out" 2>&1
rc=$?
check "demo: exit 0, at most 12 lines ($(grep -c '' "$T/demo.out"))" test $rc -eq 0 -a "$(grep -c '' "$T/demo.out")" -le 12
check "demo: the overviews, the report and the verdict, each path real" python3 - "$T/demo.out" <<'PY'
import os, re, sys
t = open(sys.argv[1]).read()
for key in ["overview (gl)", "overview (vk)", "report"]:
    m = re.search("^" + re.escape(key) + r": +(\S+)$", t, re.M)
    assert m and os.path.isfile(m.group(1)), (key, t)
assert re.search(r"^diff verdict: +gl and vk agree within tolerance \(diff: \d+ attachments", t, re.M), t
assert "rsmc: " not in t and " -o " not in t, t
PY
