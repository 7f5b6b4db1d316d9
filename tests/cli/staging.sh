#!/usr/bin/env bash
# tests/cli/staging.sh — no staging folder outlives its process. A command
# that stages OUT removes the OUT.tmp-* / OUT.old-* folders that carry
# rsmc's marker (.rsmc-staging) of a process of this host that is gone, and
# nothing else (no marker, a live process, another host, another OUT); gen
# does the same for the cache entries it was writing. A SIGKILLed run
# leaves its folder (nothing can remove it then); the next command into
# the same OUT does.
source "$(dirname "$0")/../lib.sh"
CORNELL=$ROOT/scenes/cornell-box/cornell.ini
HOST=$(uname -n)
D=$(sh -c 'echo $$') # a process that is gone
mk() {               # DIR [PID HOST]: a folder with a file, marked when PID is given
    mkdir -p "$1/sub" && echo data >"$1/sub/f"
    if [ $# -ge 3 ]; then printf 'rsmc-staging %s %s\n' "$2" "$3" >"$1/.rsmc-staging"; fi
}
mk "$T/o.tmp-$D" "$D" "$HOST"
mk "$T/o.old-$D" "$D" "$HOST"
mk "$T/o.tmp-1$D"
mk "$T/o.tmp-$$" "$$" "$HOST"
mk "$T/o.tmp-2$D" "$D" "not-$HOST"
mk "$T/oer.tmp-$D" "$D" "$HOST"
mk "$T/cache/0123456789abcdef-0123456789abcdef.tmp-$D-0" "$D" "$HOST"
mk "$T/cache/0123456789abcdef-0123456789abcdef.tmp-$D-1"
check_exit "gen into OUT beside stale staging folders" 0 "$RSMC" gen --preset seed --cache "$T/cache" -o "$T/o"
check "a marked OUT.tmp- of a dead process is removed" test ! -e "$T/o.tmp-$D"
check "a marked OUT.old- of a dead process is removed" test ! -e "$T/o.old-$D"
check "an OUT.tmp- without the marker is kept" test -f "$T/o.tmp-1$D/sub/f"
check "the folder of a live process is kept" test -f "$T/o.tmp-$$/sub/f"
check "another host's folder is kept" test -f "$T/o.tmp-2$D/sub/f"
check "another OUT's folder is kept" test -f "$T/oer.tmp-$D/sub/f"
check "a marked cache entry of a dead gen is removed" test ! -e "$T/cache/0123456789abcdef-0123456789abcdef.tmp-$D-0"
check "an unmarked one is kept" test -f "$T/cache/0123456789abcdef-0123456789abcdef.tmp-$D-1/sub/f"
check "the output holds no marker" test ! -e "$T/o/.rsmc-staging"

# SIGKILL mid-run: the folder stays, marked; the next run into OUT removes it
RSMC_NULL_DELAY_MS=400 "$RSMC" run --shaders "$T/o" --backend null "$CORNELL" -W 32 -H 32 -o "$T/r" \
    >/dev/null 2>&1 &
pid=$!
for _ in $(seq 100); do [ -d "$T/r.tmp-$pid" ] && break; sleep 0.05; done
kill -KILL "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
check "a SIGKILLed run leaves its marked staging folder" grep -q "^rsmc-staging $pid " "$T/r.tmp-$pid/.rsmc-staging"
check_exit "the next run into OUT" 0 "$RSMC" run --shaders "$T/o" --backend null "$CORNELL" -W 32 -H 32 -o "$T/r"
check "... removes it" test ! -e "$T/r.tmp-$pid"
check "... and writes OUT whole, without the marker" bash -c "test -f '$T/r/run.json' && test ! -e '$T/r/.rsmc-staging'"
