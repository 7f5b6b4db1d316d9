#!/usr/bin/env bash
# Replays every seed-corpus input and every saved crash through the fuzz
# targets (built with a plain main), as regression tests.
source "$(dirname "$0")/../lib.sh"
cd "$ROOT"
for bin in "$BUILD"/replay/fuzz_*; do
    t=$(basename "$bin")
    files=()
    for f in tests/fuzz/corpus/"$t"/* tests/fuzz/crashes/"$t"-*; do
        [ -f "$f" ] && files+=("$f")
    done
    [ ${#files[@]} -eq 0 ] && { notok "$t: no corpus"; continue; }
    if "$bin" "${files[@]}" >"$T/replay.out" 2>"$T/replay.err"; then
        ok "$t replays ${#files[@]} inputs"
    else
        notok "$t replay crashed: $(tail -3 "$T/replay.err")"
    fi
done
