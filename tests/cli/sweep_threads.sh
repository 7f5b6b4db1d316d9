#!/usr/bin/env bash
# tests/cli/sweep_threads.sh — `rsmc gen --sweep` compiles its variants in a
# pool of worker threads: the pool's results, its shared cache, every worker
# failing at once (rs_error from several threads: still exactly ONE line) and
# an interrupt while the workers write. Part of `make test`; `make tsan` runs
# it under ThreadSanitizer, where a data race makes rsmc exit 66 and the
# check that ran it fail.
source "$(dirname "$0")/../lib.sh"
export XDG_CACHE_HOME="$T/xdg" # never touch the user's cache
SWEEP=(--sweep rsm.samples=8,16,32 --sweep ssao.kernel=8,16)

check_exit "sweep of 6 variants exits 0" 0 "$RSMC" gen --no-cache "${SWEEP[@]}" -o "$T/a"
check "sweep writes v000..v005 and index.json" \
    bash -c "test -f '$T/a/index.json' && test -f '$T/a/v005/manifest.json' && test ! -e '$T/a/v006'"

# the workers store into one cache, then fetch from it, at the same time
check_exit "sweep into an empty cache exits 0" 0 "$RSMC" gen --cache "$T/cache" "${SWEEP[@]}" -o "$T/b"
check "cached sweep equals the uncached one" diff -r "$T/a" "$T/b"
check_exit "sweep from the cache exits 0" 0 "$RSMC" gen --cache "$T/cache" "${SWEEP[@]}" -o "$T/c"
check "sweep from the cache equals the uncached one" diff -r "$T/a" "$T/c"

# a template that does not compile: all six variants fail, on every worker
rm -rf "$T/tpl"
cp -r "$ROOT/templates" "$T/tpl"
cp "$ROOT/tests/data/bad_templates/compile_error"/* "$T/tpl/"
check_err "every worker fails: one line, exit 2" "tpl/ssao.frag:[0-9]+: .*undeclared_broken" \
    env RSMC_TEMPLATES="$T/tpl" "$RSMC" gen --no-cache "${SWEEP[@]}" -o "$T/bad"
check "failed sweep leaves no DIR (nor its staging folder)" bash -c "! ls -d '$T'/bad* 2>/dev/null"

# SIGTERM while the workers compile: the handler removes the staged folder
# as they write into it
env --default-signal=INT,TERM "$RSMC" gen --no-cache "${SWEEP[@]}" -o "$T/int" >/dev/null 2>"$T/int.err" &
pid=$!
sleep 0.5
kill -TERM "$pid" 2>/dev/null
wait "$pid"
rc=$?
left=$(compgen -G "$T/int.tmp-*")
if [ -n "$left" ]; then notok "SIGTERM during a sweep leaves nothing (left: $left, exit $rc)"
elif [ "$rc" -eq 143 ] || { [ "$rc" -eq 0 ] && [ -f "$T/int/index.json" ]; }; then
    ok "SIGTERM during a sweep leaves nothing (exit $rc)"
else notok "SIGTERM during a sweep leaves nothing (exit $rc: $(head -c 300 "$T/int.err"))"; fi
