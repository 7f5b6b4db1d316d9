# tests/cli/run_common.sh — shared parts of the `rsmc run` CLI tests, for
# every backend (run_gl.sh; a Vulkan test sources this too and calls the
# same functions with vk). Source after tests/lib.sh.
#
#   run_common_setup           gen a small variant into $SH (rsm.size=256) and
#                              a Cornell box scene into $SCENE
#   run_common_outputs BE      one run: the SPEC §5 folder is complete
#   run_common_frames BE       --frames 3 prints per-pass mean/median
#   run_common_bad_inputs BE   each bad input: exit 2, one line, no folder left
#   run_common_sigint BE       SIGINT during a run leaves no folder

run_common_setup() {
    SH=$T/sh
    "$RSMC" gen --set rsm.size=256 -o "$SH" >/dev/null 2>"$T/gen.err" || { notok "gen for run tests: $(head -c 300 "$T/gen.err")"; return 1; }
    if [ -f "$ROOT/scenes/cornell-box/cornell.ini" ]; then
        SCENE=$ROOT/scenes/cornell-box/cornell.ini
    else
        SCENE=$T/cornell.ini
        printf '[model]\npath = %s/cornell-box-original/CornellBox-Original.obj\nhide = ceiling light\n' "$RSMC_SCENES" >"$SCENE"
    fi
}

# no_output NAME DIR : DIR and any staging sibling DIR.tmp-* are absent
no_output() {
    local n=$1 d=$2
    if [ -e "$d" ] || compgen -G "$d.tmp-*" >/dev/null; then notok "$n leaves nothing ($d exists)"; else ok "$n leaves nothing"; fi
}

run_common_outputs() {
    local be=$1 out=$T/out-$1
    check_exit "run $be exits 0" 0 "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 64 -H 48 -o "$out"
    local missing=""
    for f in run.json rsm.exr gbuffer.exr ssao.exr blur.exr lighting.exr overview.png \
             png/rsm.position.png png/rsm.normal.png png/rsm.flux.png png/rsm.depth.png \
             png/gbuffer.position.png png/gbuffer.normal.png png/gbuffer.albedo.png png/gbuffer.lightpos.png \
             png/gbuffer.depth.png png/ssao.ao.png png/blur.ao.png png/lighting.color.png; do
        [ -s "$out/$f" ] || missing="$missing $f"
    done
    if [ -z "$missing" ]; then ok "run $be writes the SPEC run folder"; else notok "run $be writes the SPEC run folder (missing:$missing)"; fi
    local keys
    keys=$(grep -oE '^	"[a-z_]+"' "$out/run.json" | tr -d '\t"' | tr '\n' ' ')
    local want="backend api vendor renderer version driver_name driver_info variant_key generator_version mode shaders scene width height rsm_size frames triangles vertices materials textures attachment_bytes warmup_frames passes frame_wall_ms frame_wall_ms_median frame_cpu_ms frame_cpu_ms_median wall_ms inputs_from glsl_version "
    if [ "$keys" = "$want" ]; then ok "run $be: run.json keys in order"; else notok "run $be: run.json keys in order (got: $keys)"; fi
    if grep -q '"width":	64' "$out/run.json" && grep -q '"height":	48' "$out/run.json" && grep -q "\"backend\":	\"$be\"" "$out/run.json"; then
        ok "run $be: run.json size and backend"; else notok "run $be: run.json size and backend"; fi
}

run_common_frames() {
    local be=$1
    "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 32 -H 32 --frames 3 -o "$T/frames-$be" >"$T/frames.out" 2>"$T/frames.err"
    local rc=$?
    local last np
    last=$(manifest_passes "$SH" | tail -1)
    np=$(manifest_passes "$SH" | grep -c .)
    if [ $rc -eq 0 ] && grep -qE "^$last +[0-9.]+ +[0-9.]+" "$T/frames.out" && grep -q '"frames":	3' "$T/frames-$be/run.json"; then
        ok "run $be --frames 3 reports per-pass times"
    else
        notok "run $be --frames 3 reports per-pass times (exit $rc: $(head -c 300 "$T/frames.err"))"
    fi
    # each pass lists its 3 timed frames (gpu_ms_frames), all positive
    local n
    n=$(tr -d ' \t\n' <"$T/frames-$be/run.json" | grep -oE '"gpu_ms_frames":\[[0-9.e+-]+,[0-9.e+-]+,[0-9.e+-]+\]' | grep -vcE '[[,]-|[[,]0[],]')
    if [ "$n" -eq "$np" ]; then ok "run $be: gpu_ms_frames has 3 positive times for each of the $np passes"
    else notok "run $be: gpu_ms_frames has 3 positive times for each of the $np passes (got $n)"; fi
    # the wall clock per timed frame (frame_wall_ms), 3 positive values, the
    # median one of them and at least the median of the sum of the GPU times' frames
    python3 - "$T/frames-$be/run.json" <<'PY' >"$T/frames.wall" 2>&1
import json, sys
j = json.load(open(sys.argv[1]))
fw = j["frame_wall_ms"]
assert len(fw) == 3 and all(v > 0 for v in fw), fw
assert j["frame_wall_ms_median"] == sorted(fw)[1], (j["frame_wall_ms_median"], fw)
gpu = [sum(p["gpu_ms_frames"][f] for p in j["passes"]) for f in range(3)]
assert sorted(fw)[1] >= 0.5 * sorted(gpu)[1], (fw, gpu)
fc = j["frame_cpu_ms"]
assert len(fc) == 3 and all(v > 0 for v in fc) and j["frame_cpu_ms_median"] == sorted(fc)[1], fc
PY
    if [ $? -eq 0 ]; then ok "run $be: frame_wall_ms and frame_cpu_ms have 3 positive times and their median"
    else notok "run $be: frame_wall_ms and frame_cpu_ms have 3 positive times and their median ($(head -c 300 "$T/frames.wall"))"; fi
}

run_common_bad_inputs() {
    local be=$1 i=0 out
    printf '[model]\npath = no-such-model.obj\n' >"$T/missing.ini"
    printf '[model]\npath = %s/cornell-box-original/CornellBox-Original.obj\n[camera]\nzoom = 2\n' "$RSMC_SCENES" >"$T/badkey.ini"
    rm -rf "$T/sh-old" "$T/sh-tamper"
    cp -r "$SH" "$T/sh-old"
    sed -i 's/"generator_version":[^,]*,/"generator_version": "0.0.0-other",/' "$T/sh-old/manifest.json"
    cp -r "$SH" "$T/sh-tamper"
    local spv
    spv=$(find "$T/sh-tamper" -name '*.spv' | sort | head -1)
    if [ -n "$spv" ]; then printf '\x07' >>"$spv"; fi

    out=$T/bad-$be-missing;   check_err "run $be: missing model" 'no-such-model' "$RSMC" run --shaders "$SH" --backend "$be" "$T/missing.ini" -o "$out"; no_output "run $be: missing model" "$out"
    out=$T/bad-$be-key;       check_err "run $be: unknown INI key" 'badkey.ini:[0-9]+.*zoom' "$RSMC" run --shaders "$SH" --backend "$be" "$T/badkey.ini" -o "$out"; no_output "run $be: unknown INI key" "$out"
    out=$T/bad-$be-w0;        check_err "run $be: -W 0" 'width=0' "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 0 -o "$out"; no_output "run $be: -W 0" "$out"
    out=$T/bad-$be-wbig;      check_err "run $be: -W 99999" "width=99999.*(limit|want)" "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 99999 -H 16 -o "$out"; no_output "run $be: -W 99999" "$out"
    out=$T/bad-$be-version;   check_err "run $be: shaders from another version" 'manifest.json.*(version|0\.0\.0-other)' "$RSMC" run --shaders "$T/sh-old" --backend "$be" "$SCENE" -o "$out"; no_output "run $be: other version" "$out"
    if [ -n "$spv" ]; then
        out=$T/bad-$be-tamper; check_err "run $be: tampered SPIR-V" "$(basename "$spv")" "$RSMC" run --shaders "$T/sh-tamper" --backend "$be" "$SCENE" -o "$out"; no_output "run $be: tampered SPIR-V" "$out"
    else
        notok "run $be: tampered SPIR-V (no .spv file in the generated folder)"
    fi
    check_err "run $be: unwritable output" '/proc/x' "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 16 -H 16 -o /proc/x
    check_err "run $be: unknown backend" 'backend' "$RSMC" run --shaders "$SH" --backend nope "$SCENE" -o "$T/bad-nope"
    no_output "run: unknown backend" "$T/bad-nope"
}

# run_common_sigint BE : SIGINT in the middle of a run leaves no folder
run_common_sigint() {
    local be=$1 out=$T/sigint-$1
    # bash starts background jobs with SIGINT ignored; rsmc keeps an ignored
    # SIGINT ignored (like nohup), so restore the default for this job
    env --default-signal=INT,TERM "$RSMC" run --shaders "$SH" --backend "$be" "$SCENE" -W 256 -H 256 --frames 200 -o "$out" >/dev/null 2>&1 &
    local pid=$!
    sleep 2
    kill -INT "$pid" 2>/dev/null
    wait "$pid"
    local rc=$?
    if [ "$rc" -ne 0 ]; then ok "run $be: SIGINT stops the run (status $rc)"; else notok "run $be: SIGINT stops the run (it finished first)"; fi
    no_output "run $be: SIGINT" "$out"
}
