#!/usr/bin/env bash
# make install into a temporary prefix, then the demo loop from another
# folder with only the installed rsmc (gen, run gl and vk of the bundled
# `cornell`, diff, ref), the completion, then make uninstall: nothing of
# ours is left and nothing else is touched. Also DESTDIR staging.
source "$(dirname "$0")/../lib.sh"
cd "$ROOT"
P=$T/prefix
# the repository's folders must play no part: no RSMC_TEMPLATES, another cwd
unset RSMC_TEMPLATES

make -s --no-print-directory -C "$ROOT" install BUILD="$BUILD" PREFIX="$P" >"$T/mk" 2>&1
rc=$?
check "make install PREFIX=... exits 0 ($(tail -c 300 "$T/mk"))" test $rc -eq 0
want="bin/rsmc share/rsmc/templates/common.glsl share/rsmc/templates/passes.ini
share/rsmc/scenes/cornell-box/cornell.ini share/rsmc/scenes/cornell-box/CornellBox-Original.obj
share/rsmc/scenes/cornell-box/copyright.txt share/rsmc/scenes/bunny.ini share/rsmc/scenes/sponza.ini
share/man/man1/rsmc.1 share/bash-completion/completions/rsmc"
missing=""
for f in $want; do [ -f "$P/$f" ] || missing="$missing $f"; done
check "installed: binary, templates, scenes, man page, completion${missing:+ (missing:$missing)}" test -z "$missing"
check "every template is installed" bash -c 'for f in "$1"/templates/*; do cmp -s "$f" "$2/share/rsmc/templates/${f##*/}" || exit 1; done' _ "$ROOT" "$P"
check "bin/rsmc is executable" test -x "$P/bin/rsmc"

W=$T/elsewhere
mkdir -p "$W"
cd "$W" || exit 1
export PATH="$P/bin:$PATH"
check "rsmc on PATH is the installed one" test "$(command -v rsmc)" = "$P/bin/rsmc"
check_exit "installed gen from another folder" 0 rsmc gen --preset seed --no-cache -o sh
check "its output is byte-identical to the build tree's" bash -c \
    '"$1" gen --preset seed --no-cache -o "$2/ref-sh" >/dev/null 2>&1 && diff -r "$2/ref-sh" sh >/dev/null' _ "$RSMC" "$T"
for be in gl vk; do
    check_exit "installed run --backend $be of the bundled 'cornell'" 0 \
        rsmc run --shaders sh --backend "$be" cornell -W 64 -H 64 -o "run-$be"
done
check "run.json names the installed scene" python3 -c '
import json, sys
s = json.load(open("run-gl/run.json"))["scene"]
assert s == sys.argv[1] + "/share/rsmc/scenes/cornell-box/cornell.ini", s' "$(cd "$P" && pwd -P)"
check_exit "installed diff gl vk: within tolerance" 0 rsmc diff run-gl run-vk -o d
check "the diff wrote its report" test -s d/report.html
check_exit "installed ref of the gl run" 0 rsmc ref run-gl
check "help scenes lists the installed scenes" grep -qE "^  cornell +$P/share/rsmc/scenes/cornell-box/cornell\.ini$" \
    <(rsmc help scenes)
# the shared models are not installed: without RSMC_SCENES only cornell
# loads, so only cornell is listed, and one line says how to add the others
env -u RSMC_SCENES rsmc help scenes >"$T/hs"
check "without RSMC_SCENES, help scenes lists cornell only" \
    test "$(sed -n 's/^  \([^ ]*\) .*/\1/p' "$T/hs" | tr '\n' ' ')" = "cornell "
check "... and one line naming the others and RSMC_SCENES" \
    bash -c '[ $(grep -c "" "$1") -eq 3 ] && grep -q "^not listed.*: bunny, bunny-144k, conference, nefertiti, sponza (set RSMC_SCENES=DIR" "$1"' _ "$T/hs"
check_err "without RSMC_SCENES, run bunny is one line naming the INI line and the model" \
    "share/rsmc/scenes/bunny\.ini:[0-9]+: model\.path=\\\$RSMC_SCENES/stanford-bunny/bun_zipper\.ply: .*bun_zipper\.ply: cannot load: no such file \(set RSMC_SCENES" \
    env -u RSMC_SCENES rsmc run --shaders sh --backend null bunny -W 16 -H 16 -o run-bunny
if [ -f "$RSMC_SCENES/stanford-bunny/bun_zipper.ply" ]; then
    check "with RSMC_SCENES, help scenes lists bunny" grep -qE "^  bunny +$P/share/rsmc/scenes/bunny\.ini$" <(rsmc help scenes)
    check_exit "with RSMC_SCENES, the installed run of bunny" 0 \
        rsmc run --shaders sh --backend null bunny -W 16 -H 16 -o run-bunny2
else
    skip "with RSMC_SCENES, the installed bunny" "no $RSMC_SCENES/stanford-bunny/bun_zipper.ply"
fi
models=$(cd "$P/share/rsmc" && find . -type f ! -name '*.ini' ! -name '*.md' ! -name '*.txt' ! -path './templates/*' | sort | tr '\n' ' ')
check "the only model installed is the Cornell box ($models)" \
    test "$models" = "./scenes/cornell-box/CornellBox-Original.mtl ./scenes/cornell-box/CornellBox-Original.obj "
check "share/rsmc is small ($(du -sk "$P/share/rsmc" | cut -f1) KB)" test "$(du -sk "$P/share/rsmc" | cut -f1)" -lt 1024
check_err "RSMC_TEMPLATES still wins (a bad one is one line)" "RSMC_TEMPLATES=$T/none: not a folder" \
    env RSMC_TEMPLATES="$T/none" rsmc gen --preset seed -o sh2
check "nothing was written into the repository's scenes or templates" \
    bash -c 'cd "$1" && git status --porcelain --untracked-files=all -- scenes templates | grep -q . && exit 1 || exit 0' _ "$ROOT"

# ---- the completion, as bash loads it ------------------------------------------
# complete WORDS... : the candidates for the last word
complete_words() {
    bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _rsmc; printf "%s\n" "${COMPREPLY[@]}"' \
        _ "$P/share/bash-completion/completions/rsmc" "$@"
}
check "completion: commands" bash -c '[ "$(echo $1)" = "diff" ]' _ "$(complete_words rsmc di)"
check "completion: --backend values" bash -c '[ "$(echo $1)" = "gl gl-spirv" ]' _ "$(complete_words rsmc run --backend g)"
check "completion: gen options from rsmc help gen" \
    bash -c '[ "$(echo $1 | tr " " "\n" | sort | tr "\n" " ")" = "--seed --set --sweep " ]' _ "$(complete_words rsmc gen --s)"
check "completion: bundled scene names" bash -c 'echo "$1" | grep -qx cornell' _ "$(complete_words rsmc run co)"
check "completion without RSMC_SCENES: cornell, not bunny" bash -c 'echo "$1" | grep -qx cornell && ! echo "$1" | grep -qx bunny' \
    _ "$(unset RSMC_SCENES; complete_words rsmc run '')"

# ---- uninstall -----------------------------------------------------------------
cd "$ROOT" || exit 1
echo keep >"$P/bin/other-tool"
mkdir -p "$P/share/man/man1" && echo keep >"$P/share/man/man1/other.1"
make -s --no-print-directory -C "$ROOT" uninstall BUILD="$BUILD" PREFIX="$P" >"$T/mk" 2>&1
rc=$?
check "make uninstall exits 0 ($(tail -c 300 "$T/mk"))" test $rc -eq 0
left=$(cd "$P" && find . \( -type f -o -type l \) ! -name other-tool ! -name other.1 | sort | tr '\n' ' ')
check "uninstall leaves none of our files${left:+ (left: $left)}" test -z "$left"
check "uninstall removes share/rsmc" test ! -e "$P/share/rsmc"
check "uninstall keeps what is not ours" test -f "$P/bin/other-tool" -a -f "$P/share/man/man1/other.1"

# ---- DESTDIR staging: files land under DESTDIR/PREFIX ------------------------------
D=$T/dest
make -s --no-print-directory -C "$ROOT" install BUILD="$BUILD" PREFIX=/opt/rsmc DESTDIR="$D" >"$T/mk" 2>&1
check "make install DESTDIR=... PREFIX=/opt/rsmc stages under DESTDIR" \
    test -x "$D/opt/rsmc/bin/rsmc" -a -f "$D/opt/rsmc/share/rsmc/templates/common.glsl"
check_exit "the staged binary finds its staged templates" 0 "$D/opt/rsmc/bin/rsmc" gen --preset seed --no-cache -o "$T/dsh"
make -s --no-print-directory -C "$ROOT" uninstall BUILD="$BUILD" PREFIX=/opt/rsmc DESTDIR="$D" >"$T/mk" 2>&1
left=$(cd "$D" && find . \( -type f -o -type l \) | tr '\n' ' ')
check "make uninstall DESTDIR=... removes them all${left:+ (left: $left)}" test -z "$left"
