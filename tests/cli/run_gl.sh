#!/usr/bin/env bash
# CLI tests of `rsmc run` on the OpenGL backends (gl, gl-spirv): the run
# folder, --frames, and bad inputs. The semantic checks (what the passes
# compute) are in tests/test_run_gl.c.
. "$(dirname "$0")/../lib.sh"
. "$(dirname "$0")/../run_common.sh"
run_common_setup || exit 1
for be in gl gl-spirv; do
    run_common_outputs "$be"
    run_common_bad_inputs "$be"
done
run_common_frames gl
run_common_sigint gl
# no EGL vendor (glvnd finds no driver): one line naming the surfaceless platform
check_err "run gl: no EGL display" 'gl: no EGL display \(surfaceless platform\): EGL error 0x' \
    env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json "$RSMC" run --shaders "$SH" --backend gl "$SCENE" -W 16 -H 16 -o "$T/noegl"
no_output "run gl: no EGL display" "$T/noegl"
# --glsl 410: the generator's GLSL 4.10 sources (bound by name) render the same bytes as 4.50
if "$RSMC" gen --glsl 410 --set rsm.size=64 -o "$T/sh410" >/dev/null 2>"$T/gen410.err"; then
    check_exit "run gl --glsl 410" 0 "$RSMC" run --shaders "$T/sh410" --backend gl --glsl 410 "$SCENE" -W 48 -H 48 -o "$T/g410"
    check_exit "run gl --glsl 450" 0 "$RSMC" run --shaders "$T/sh410" --backend gl "$SCENE" -W 48 -H 48 -o "$T/g450"
    same=1
    same_exrs "$T/g410" "$T/g450" "$T/sh410" || same=0
    if [ $same -eq 1 ] && grep -q '"glsl_version":	410' "$T/g410/run.json"; then ok "run gl: GLSL 4.10 and 4.50 give identical EXRs"
    else notok "run gl: GLSL 4.10 and 4.50 give identical EXRs"; fi
else
    notok "gen --glsl 410: $(head -c 300 "$T/gen410.err")"
fi
check_err "run gl --glsl 410 without 4.10 sources" 'manifest.json: glsl_versions' "$RSMC" run --shaders "$SH" --backend gl --glsl 410 "$SCENE" -o "$T/no410"
no_output "run gl --glsl 410 without 4.10 sources" "$T/no410"
check_err "run vk --glsl 410" 'only with --backend gl' "$RSMC" run --shaders "$SH" --backend vk --glsl 410 "$SCENE" -o "$T/vk410"
