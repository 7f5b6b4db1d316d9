#!/usr/bin/env bash
# Interrupts: SIGINT / SIGTERM sent to `rsmc run` and `rsmc gen --sweep`
# while they work (the delays land in different passes: loading, rendering,
# read-back, EXR/PNG writing). Afterwards the output folder must not exist
# (or, when the command beat the signal and exited 0, be complete) and no
# *.tmp-* / *.old-* folder may be left beside it.
source "$(dirname "$0")/../lib.sh"
CORNELL=$ROOT/scenes/cornell-box/cornell.ini
cd "$T" || exit 2

# interrupted NAME SIG DELAY OUT WANT_FILE CMD... : runs CMD in the background,
# sends SIG after DELAY seconds, waits, checks what is left
interrupted() {
    local n=$1 sig=$2 delay=$3 out=$4 want=$5; shift 5
    # bash starts background jobs of a script with SIGINT ignored: give the
    # command the default dispositions, as in a terminal
    env --default-signal=INT,TERM "$@" >"$T/int.out" 2>"$T/int.err" &
    local pid=$!
    sleep "$delay"
    kill -s "$sig" "$pid" 2>/dev/null
    local t0=$SECONDS hung=0
    # a process that does not die within 20 s hangs (it did: the handler
    # once called malloc and deadlocked); kill it so the suite goes on
    while kill -0 "$pid" 2>/dev/null && [ $((SECONDS - t0)) -lt 20 ]; do sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
        hung=1
        kill -KILL "$pid" 2>/dev/null
    fi
    wait "$pid"
    local rc=$? waited=$((SECONDS - t0))
    local left
    left=$(compgen -G "$out.tmp-*"; compgen -G "$out.old-*")
    if [ "$hung" -eq 1 ]; then
        notok "$n: still running 20 s after $sig (hung), killed"
    elif [ -n "$left" ]; then
        notok "$n: left behind: $left (exit $rc)"
    elif [ "$rc" -eq 0 ]; then
        # finished before the signal: then the output must be whole
        if [ -f "$out/$want" ]; then ok "$n (finished before $sig at ${delay}s)"
        else notok "$n: exit 0 but $out/$want missing"; fi
    elif [ -e "$out" ]; then
        # the signal came while the finished folder was being renamed into
        # place (signals are blocked there): the commit completes, then the
        # signal ends the process. The folder must then be whole.
        if [ -f "$out/$want" ]; then ok "$n (committed whole as $sig arrived, exit $rc)"
        else notok "$n: $out exists after $sig but $out/$want is missing (exit $rc)"; fi
    elif [ "$waited" -gt 10 ]; then
        notok "$n: took ${waited}s to stop after $sig"
    elif [ "$rc" -eq 130 ] || [ "$rc" -eq 143 ] || [ "$rc" -eq 2 ]; then
        ok "$n ($sig at ${delay}s, exit $rc)"
    else
        notok "$n: exit $rc after $sig: $(head -c 300 "$T/int.err")"
    fi
    rm -rf "$out" "$out".tmp-* "$out".old-*
}

# seed variant at full size (rsm.size 1024), 512x512: a few seconds a run
if ! "$RSMC" gen --preset seed -o sh >"$T/gen.out" 2>&1; then
    notok "interrupt: cannot generate shaders: $(head -c 300 "$T/gen.out")"
    exit 1
fi
# BACKEND:DELAY:SIGNAL - the delays land in loading, shader set-up,
# rendering, read-back and EXR/PNG writing (about 3 s a run here)
for c in gl:0.05:TERM gl:0.4:INT gl:1:TERM gl:2:INT gl:2.6:TERM \
    vk:0.05:INT vk:0.4:TERM vk:1:INT vk:2:TERM vk:2.6:INT; do
    IFS=: read -r be d sig <<<"$c"
    interrupted "run_${be}_${sig}_${d}" "$sig" "$d" "r_$be" run.json \
        "$RSMC" run --shaders sh --backend "$be" "$CORNELL" -W 512 -H 512 -o "r_$be"
done
# many frames at a small size: the signal lands inside the render loop
interrupted run_gl_frames_TERM TERM 1.5 rf run.json \
    "$RSMC" run --shaders sh --backend gl "$CORNELL" -W 128 -H 128 --frames 50 -o rf
interrupted run_vk_frames_INT INT 1.5 rf run.json \
    "$RSMC" run --shaders sh --backend vk "$CORNELL" -W 128 -H 128 --frames 50 -o rf
# a SIGINT ignored on entry (nohup, `cmd &` in a script) stays ignored
"$RSMC" run --shaders sh --backend gl "$CORNELL" -W 256 -H 256 -o ign >/dev/null 2>&1 &
pid=$!
sleep 0.7
kill -INT "$pid" 2>/dev/null
wait "$pid"
rc=$?
if [ "$rc" -eq 0 ] && [ -f ign/run.json ]; then ok "run_ignored_sigint_stays_ignored"
else notok "run_ignored_sigint_stays_ignored (exit $rc)"; fi
rm -rf ign
# an existing output folder must survive an interrupted re-run untouched
mkdir -p keep && echo old >keep/marker
env --default-signal=TERM "$RSMC" run --shaders sh --backend gl "$CORNELL" -W 512 -H 512 -o keep >/dev/null 2>&1 &
pid=$!
sleep 1
kill -TERM "$pid" 2>/dev/null
for _ in $(seq 200); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -KILL "$pid" 2>/dev/null
wait "$pid"
rc=$?
if [ "$rc" -ne 0 ] && [ "$(cat keep/marker 2>/dev/null)" = old ] && [ -z "$(compgen -G 'keep.*')" ]; then
    ok "run_interrupted_keeps_old_output"
elif [ "$rc" -eq 0 ] && [ -f keep/run.json ] && [ -z "$(compgen -G 'keep.*')" ]; then
    ok "run_interrupted_keeps_old_output (finished first)"
else
    notok "run_interrupted_keeps_old_output (exit $rc: $(ls -d keep* | tr '\n' ' '))"
fi

# gen --sweep: several variants compiled one after another (no cache, so
# every variant is compiled)
for c in 0.3:TERM 0.8:INT 1.4:TERM 2:INT; do
    IFS=: read -r d sig <<<"$c"
    interrupted "gen_sweep_${sig}_${d}" "$sig" "$d" g index.json \
        "$RSMC" gen --preset seed --no-cache --sweep rsm.samples=8,16,32,64,128,256 \
        --sweep ssao.kernel=8,16 -o g
done
