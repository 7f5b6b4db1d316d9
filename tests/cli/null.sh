#!/usr/bin/env bash
# The fast tier: `rsmc run --backend null` with GL and Vulkan pointed at
# drivers that do not exist, so the core of the run command (run.json,
# staging and rename, error lines, interrupts) is checked in a few seconds
# without a driver. The saved values themselves (each attachment exactly
# its clear value, --inputs-from round trips) are checked in process by
# tests/test_run_null.c.
source "$(dirname "$0")/../lib.sh"
CORNELL=$ROOT/scenes/cornell-box/cornell.ini
cd "$T" || exit 2
export LIBGL_DRIVERS_PATH=/nonexistent VK_ICD_FILENAMES=/nonexistent
unset RSMC_NULL_DELAY_MS

# a 32^2 RSM keeps the EXRs small: the whole tier stays at a few seconds
if ! "$RSMC" gen --preset seed --set rsm.size=32 -o sh >"$T/gen.out" 2>&1; then
    notok "null: cannot generate shaders: $(head -c 300 "$T/gen.out")"
    exit 1
fi
run() { "$RSMC" run --shaders sh --backend null "$CORNELL" -W 37 -H 23 "$@"; }
# leftovers PREFIX : staged or renamed-away folders left beside PREFIX
leftovers() { compgen -G "$1.tmp-*"; compgen -G "$1.old-*"; }

# the environment really has no driver: the real backends fail in it
# (gl: Mesa's libEGL adds its own warning lines, so only rsmc's line is matched)
"$RSMC" run --shaders sh --backend gl "$CORNELL" -W 16 -H 16 -o g >/dev/null 2>"$T/gl.err"
rc=$?
if [ "$rc" -eq 2 ] && grep -q '^rsmc: gl: no EGL display' "$T/gl.err" && [ ! -e g ]; then ok null_env_has_no_gl
else notok "null_env_has_no_gl (exit $rc: $(tail -c 300 "$T/gl.err"))"; fi
check_err null_env_has_no_vk 'vk: no Vulkan device' \
    "$RSMC" run --shaders sh --backend vk "$CORNELL" -W 16 -H 16 -o g

check_exit null_run 0 run --frames 2 -o r

# run.json against the manifest: backend, device info, passes in manifest
# order, each attachment's format and size (rsm square, screen_half and
# screen_quarter rounded up), frames and the 0 ms the null backend reports
if python3 - sh/manifest.json r/run.json 2>"$T/py.err" <<'EOF'; then ok null_run_json; else notok "null_run_json: $(tail -c 300 "$T/py.err")"; fi
import json, sys
m = json.load(open(sys.argv[1])); r = json.load(open(sys.argv[2]))
assert (r["backend"], r["api"], r["renderer"]) == ("null", "null", "null"), r
assert (r["width"], r["height"], r["rsm_size"]) == (37, 23, 32), r
assert (r["frames"], r["warmup_frames"]) == (2, 1), r
sizes = {"screen": (37, 23), "rsm": (32, 32), "screen_half": (19, 12), "screen_quarter": (10, 6),
         "rsm_half": (16, 16), "rsm_quarter": (8, 8)}
assert [p["name"] for p in r["passes"]] == [p["name"] for p in m["passes"]], r["passes"]
for mp, rp in zip(m["passes"], r["passes"]):
    w, h = sizes[mp["size"]]
    got = [(a["name"], a["format"], a["width"], a["height"]) for a in rp["attachments"]]
    want = [(o["name"], o["format"], w, h) for o in mp["outputs"]]
    assert got == want, (mp["name"], got, want)
    assert rp["gpu_ms_frames"] == [0, 0] and rp["gpu_ms_mean"] == 0, rp
EOF

# the run folder is whole: one EXR per pass, one preview per attachment
missing=$(python3 - sh/manifest.json r <<'EOF'
import json, os, sys
m = json.load(open(sys.argv[1])); d = sys.argv[2]
want = ["run.json", "overview.png"] + [p["name"] + ".exr" for p in m["passes"]]
want += ["png/%s.%s.png" % (p["name"], o["name"]) for p in m["passes"] for o in p["outputs"]]
print(" ".join(f for f in want if not os.path.isfile(os.path.join(d, f))))
EOF
)
if [ -z "$missing" ] && [ -z "$(leftovers r)" ]; then ok null_run_folder_whole
else notok "null_run_folder_whole: missing '$missing', left $(leftovers r)"; fi

# deterministic: a second run gives the same EXRs and PNGs
check_exit null_run_again 0 run --frames 2 -o r2
check null_runs_identical "$RSMC" diff r r2 --same

# an existing output folder is replaced as a whole
mkdir -p keep && echo old >keep/marker
check_exit null_replace_run 0 run -o keep
if [ -f keep/run.json ] && [ ! -e keep/marker ] && [ -z "$(leftovers keep)" ]; then ok null_replaces_existing_folder
else notok "null_replaces_existing_folder: $(ls -A keep | tr '\n' ' ') left: $(leftovers keep)"; fi

# unwritable output folders: one line, exit 2, nothing left anywhere
check_err null_unwritable_proc '/proc/nope' run -o /proc/nope/r
echo file >plain
check_err null_output_under_file 'plain' run -o plain/r
if [ -z "$(leftovers plain)$(compgen -G '*.tmp-*')" ] && [ "$(cat plain)" = file ]; then ok null_unwritable_leaves_nothing
else notok "null_unwritable_leaves_nothing: $(ls -A | tr '\n' ' ')"; fi

# the test-only delay is checked like any other input
check_err null_bad_delay 'RSMC_NULL_DELAY_MS=abc: want an integer' env RSMC_NULL_DELAY_MS=abc \
    "$RSMC" run --shaders sh --backend null "$CORNELL" -W 37 -H 23 -o bad
if [ ! -e bad ] && [ -z "$(leftovers bad)" ]; then ok null_bad_delay_leaves_nothing
else notok "null_bad_delay_leaves_nothing: $(ls -d bad* | tr '\n' ' ')"; fi

# interrupted SIG WANT_RC OUT : a run whose passes take 100 ms each (21
# frames x 5 passes, ~10 s) gets SIG at 0.5 s, inside the render loop; it
# must end by the signal within 5 s (exit 128 + signal number) and leave
# no staged folder. Prints the exit status.
interrupted() {
    local sig=$1 out=$2
    # bash starts background jobs of a script with SIGINT ignored: give
    # the command the default dispositions, as in a terminal
    env --default-signal=INT,TERM RSMC_NULL_DELAY_MS=100 \
        "$RSMC" run --shaders sh --backend null "$CORNELL" -W 37 -H 23 --frames 20 -o "$out" \
        >/dev/null 2>"$T/int.err" &
    local pid=$!
    sleep 0.5
    kill -s "$sig" "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null
    wait "$pid"
}
for c in INT:130 TERM:143; do
    IFS=: read -r sig want <<<"$c"
    interrupted "$sig" ri
    rc=$?
    if [ "$rc" -eq "$want" ] && [ ! -e ri ] && [ -z "$(leftovers ri)" ]; then ok "null_interrupt_$sig (exit $rc)"
    else notok "null_interrupt_$sig: exit $rc, want $want; left: $(ls -d ri* 2>/dev/null | tr '\n' ' ')"; fi
done
# an interrupted re-run leaves the existing folder untouched
interrupted TERM keep
rc=$?
if [ "$rc" -eq 143 ] && [ -f keep/run.json ] && [ -z "$(leftovers keep)" ] && "$RSMC" diff keep r --same >/dev/null 2>&1; then
    ok null_interrupt_keeps_old_output
else
    notok "null_interrupt_keeps_old_output: exit $rc: $(ls -d keep* | tr '\n' ' ')"
fi
