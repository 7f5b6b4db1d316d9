#!/usr/bin/env bash
# Writes the generated fuzz seeds from the current build and sources:
#   tests/fuzz/corpus/fuzz_manifest/gen-MODE.json  `rsmc gen --preset seed
#       --set rsm.size=128` in baked (with --glsl 410), dynamic and spec (-O)
#       mode, with their shader files in tests/fuzz/data/manifest/MODE/
#   tests/fuzz/corpus/fuzz_specialize/gen-{450,410}-T  every template T of
#       templates/ in fuzz_specialize's layout (version byte, template, NUL,
#       common.glsl, NUL, rsm_gather.glsl, then NUL NAME=VALUE for each
#       placeholder the template and its includes use)
#   tests/fuzz/corpus/fuzz_pass_table/gen-passes.ini, gen-tonemap.ini
#       templates/passes.ini, and with tests/data/tonemap/passes.ini.add
#   tests/fuzz/corpus/fuzz_scene_ini/gen-S.ini  scenes/ with path = m.off
#   tests/fuzz/corpus/fuzz_tolerances/gen-tolerances.ini  tests/data/tolerances.ini
#   tests/fuzz/corpus/fuzz_variant_ini/gen-dotted.ini, gen-sections.ini
#       every variant key, from the baked manifest's parameters
# Hand-written seeds (no gen- prefix) are left alone; every seed must load
# (tests/cli/fuzz_replay.sh). The output is deterministic, so
# tests/cli/fuzz_seeds.sh fails when a committed seed is not what the
# current generator writes (a new generator version, a changed template).
# Usage: scripts/fuzz_seeds.sh [OUT]  OUT: a folder to write the same tree
# into (default: replace the seeds in this repository: `make fuzz-seeds`).
# RSMC: the binary (default build/rsmc).
set -euo pipefail
cd "$(dirname "$0")/.."
RSMC=${RSMC:-$PWD/build/rsmc}
out=${1:-}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/rsmc-seeds.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
w=$tmp/tree
C=$w/tests/fuzz/corpus
mkdir -p "$C"/fuzz_manifest "$C"/fuzz_specialize "$C"/fuzz_pass_table "$C"/fuzz_scene_ini \
    "$C"/fuzz_tolerances "$C"/fuzz_variant_ini "$w"/tests/fuzz/data/manifest

# manifest: one generated folder per mode
gen_manifest() { # MODE GEN-OPTIONS...
    local mode=$1 d=$tmp/gen-$1
    shift
    "$RSMC" gen --preset seed --set rsm.size=128 --no-cache --mode "$mode" "$@" -o "$d" >/dev/null
    mv "$d/manifest.json" "$C/fuzz_manifest/gen-$mode.json"
    mv "$d" "$w/tests/fuzz/data/manifest/$mode"
}
gen_manifest baked --glsl 410
gen_manifest dynamic
gen_manifest spec -O

# specialize: each template with its includes and one value per placeholder
for t in templates/*.frag templates/*.vert; do
    name=$(basename "$t")
    incs=$(sed -n 's/^#include "\(.*\)"$/templates\/\1/p' "$t")
    # shellcheck disable=SC2086
    names=$(cat "$t" $incs | grep -o '@[A-Z0-9_]*@' | tr -d @ | LC_ALL=C sort -u)
    for v in 450 410; do
        {
            if [ "$v" = 450 ]; then printf '\0'; else printf '\1'; fi
            cat "$t"
            printf '\0'
            cat templates/common.glsl
            printf '\0'
            cat templates/rsm_gather.glsl
            for n in $names; do printf '\0%s=/* %s */ 1' "$n" "$n"; done
        } >"$C/fuzz_specialize/gen-$v-$name"
    done
done

# pass table: the bundled one, and with the tonemap pass the tests add
cp templates/passes.ini "$C/fuzz_pass_table/gen-passes.ini"
cat templates/passes.ini tests/data/tonemap/passes.ini.add >"$C/fuzz_pass_table/gen-tonemap.ini"

# scenes: the bundled scenes on fuzz_scene_ini's model
for s in scenes/*.ini scenes/*/*.ini; do
    sed 's/^path = .*/path = m.off/' "$s" >"$C/fuzz_scene_ini/gen-$(basename "$s")"
done

cp tests/data/tolerances.ini "$C/fuzz_tolerances/gen-tolerances.ini"

# variant: every key the generator writes, as dotted keys and in sections
python3 - "$C/fuzz_manifest/gen-baked.json" "$C/fuzz_variant_ini" <<'PY'
import json, sys
params = json.load(open(sys.argv[1]))["parameters"]
def text(v):
    return ("true" if v else "false") if isinstance(v, bool) else str(v)
with open(sys.argv[2] + "/gen-dotted.ini", "w") as f:
    for k, v in params.items():
        f.write(f"{k} = {text(v)}\n")
with open(sys.argv[2] + "/gen-sections.ini", "w") as f:
    section = None
    for k, v in sorted(params.items()):
        s, key = k.split(".", 1)
        if s != section:
            f.write(f"[{s}]\n")
            section = s
        f.write(f"{key} = {text(v)}\n")
PY

if [ -n "$out" ]; then
    mkdir -p "$out"
    cp -r "$w/." "$out/"
    exit 0
fi
rm -rf tests/fuzz/data/manifest
for d in "$C"/*/; do
    t=$(basename "$d")
    mkdir -p tests/fuzz/corpus/"$t"
    rm -f tests/fuzz/corpus/"$t"/gen-*
    cp "$d"/gen-* tests/fuzz/corpus/"$t"/
done
mkdir -p tests/fuzz/data
mv "$w/tests/fuzz/data/manifest" tests/fuzz/data/manifest
echo "fuzz seeds written: tests/fuzz/corpus/*/gen-*, tests/fuzz/data/manifest/"
