#!/usr/bin/env bash
# Replays the fuzz inputs through the targets (built with a plain main,
# tests/fuzz/driver.c) as regression tests:
#  - the seeds, tests/fuzz/corpus/TARGET/*, in seed mode: each must load
#    (the target calls fuzz_accept()), since a seed its parser rejects
#    explores nothing past the first check;
#  - the saved crashes, tests/fuzz/crashes/TARGET-*, and the minimized
#    campaign corpus, tests/fuzz/campaign/TARGET.tar.xz (make
#    fuzz-campaign): each must not crash;
# and proves that the seed check fails on a seed that no longer loads.
source "$(dirname "$0")/../lib.sh"
cd "$ROOT" || exit 2
for bin in "$BUILD"/replay/fuzz_*; do
    t=$(basename "$bin")
    seeds=() others=()
    for f in tests/fuzz/corpus/"$t"/*; do [ -f "$f" ] && seeds+=("$f"); done
    if [ -f tests/fuzz/campaign/"$t".tar.xz ]; then
        mkdir -p "$T/campaign"
        tar -xJf tests/fuzz/campaign/"$t".tar.xz -C "$T/campaign" || notok "$t: cannot unpack tests/fuzz/campaign/$t.tar.xz"
    fi
    for f in tests/fuzz/crashes/"$t"-* "$T/campaign/$t"/*; do [ -f "$f" ] && others+=("$f"); done
    if [ ${#seeds[@]} -eq 0 ]; then
        notok "$t: no seeds in tests/fuzz/corpus/$t"
    else
        "$bin" --seeds "${seeds[@]}" >"$T/seeds.out" 2>"$T/seeds.err"
        rc=$?
        if [ "$rc" -eq 0 ]; then
            ok "$t: its ${#seeds[@]} seeds load"
        elif [ "$rc" -eq 1 ]; then
            notok "$t: $(grep -c '^not ok' "$T/seeds.out") of ${#seeds[@]} seeds do not load:" \
                "$(grep '^not ok' "$T/seeds.out" | head -3 | sed 's/^not ok - //' | tr '\n' ' ')"
        else
            notok "$t: seed replay crashed (exit $rc): $(tail -3 "$T/seeds.err")"
        fi
    fi
    [ ${#others[@]} -eq 0 ] && continue
    if "$bin" "${others[@]}" >"$T/replay.out" 2>"$T/replay.err"; then
        ok "$t replays ${#others[@]} crash and campaign inputs"
    else
        notok "$t replay crashed: $(tail -3 "$T/replay.err")"
    fi
done

# The seed check fails on a seed that no longer loads (the manifest seed of
# the previous generator version: what fuzz_manifest had for months), and
# only on that one: the driver clears the flag before each input.
m=tests/fuzz/corpus/fuzz_manifest/gen-baked.json
if [ -x "$BUILD/replay/fuzz_manifest" ] && [ -f "$m" ]; then
    sed 's/"generator_version":[[:space:]]*"[^"]*"/"generator_version": "0.2.0"/' "$m" >"$T/old.json"
    "$BUILD/replay/fuzz_manifest" --seeds "$m" "$T/old.json" "$m" >"$T/bad.out" 2>"$T/bad.err"
    rc=$?
    if [ "$rc" -eq 1 ] && [ "$(grep -c '^not ok' "$T/bad.out")" -eq 1 ] &&
        grep -qF "not ok - $T/old.json: the target rejected this seed (it tests nothing)" "$T/bad.out" &&
        grep -q 'generator_version=0.2.0, want' "$T/bad.err"; then
        ok "seed mode fails on a seed that does not load (generator_version 0.2.0)"
    else
        notok "seed mode on a seed that does not load: exit $rc, $(head -c 300 "$T/bad.out")"
    fi
else
    notok "no $BUILD/replay/fuzz_manifest or $m"
fi
