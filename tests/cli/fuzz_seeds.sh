#!/usr/bin/env bash
# The generated fuzz seeds (tests/fuzz/corpus/*/gen-*, tests/fuzz/data/manifest/)
# are what scripts/fuzz_seeds.sh writes with the current build: a new
# generator version or a changed template, pass table or scene fails here
# until `make fuzz-seeds` regenerates them.
source "$(dirname "$0")/../lib.sh"
cd "$ROOT" || exit 2
# gen_files ROOT : the generated seed files under ROOT, relative, sorted (the
# targets are those the generator writes into $T/seeds)
gen_files() {
    (
        cd "$1" || exit
        for d in "$T"/seeds/tests/fuzz/corpus/*/; do
            for f in tests/fuzz/corpus/"$(basename "$d")"/gen-*; do [ -f "$f" ] && echo "$f"; done
        done
        [ -d tests/fuzz/data/manifest ] && find tests/fuzz/data/manifest -type f
    ) | LC_ALL=C sort
}
# stale A B : the generated seeds that differ between roots A and B, or are in one only
stale() {
    diff <(gen_files "$1") <(gen_files "$2") | sed -n 's/^[<>] //p'
    comm -12 <(gen_files "$1") <(gen_files "$2") | while read -r f; do
        cmp -s "$1/$f" "$2/$f" || echo "$f"
    done
}
if ! RSMC=$RSMC bash scripts/fuzz_seeds.sh "$T/seeds" >"$T/gen.out" 2>"$T/gen.err"; then
    notok "scripts/fuzz_seeds.sh failed: $(tail -3 "$T/gen.err")"
    exit 0
fi
n=$(gen_files "$T/seeds" | grep -c '')
d=$(stale "$ROOT" "$T/seeds")
if [ -z "$d" ]; then
    ok "the $n committed generated fuzz seeds are what the generator writes"
else
    notok "fuzz seeds out of date (run make fuzz-seeds): $(echo "$d" | head -5 | tr '\n' ' ')"
fi

# the comparison sees a changed seed and a missing one
cp -r "$T/seeds" "$T/old"
sed -i 's/"generator_version":[[:space:]]*"[^"]*"/"generator_version": "0.2.0"/' \
    "$T/old/tests/fuzz/corpus/fuzz_manifest/gen-baked.json"
rm "$T/old/tests/fuzz/data/manifest/spec/params.bin"
d=$(stale "$T/seeds" "$T/old" | LC_ALL=C sort | tr '\n' ' ')
want="tests/fuzz/corpus/fuzz_manifest/gen-baked.json tests/fuzz/data/manifest/spec/params.bin "
if [ "$d" = "$want" ]; then
    ok "the seed check finds a seed of an old generator version and a missing one"
else
    notok "the seed check found '$d', want '$want'"
fi
