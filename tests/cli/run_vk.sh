#!/usr/bin/env bash
# CLI tests of `rsmc run --backend vk` (Mesa lavapipe): the run folder,
# --frames, bad inputs (shared with GL: run_common.sh), validation-clean runs
# of the Cornell box and of every bundled scene, the same attachments as GL,
# agreement with GL within `rsmc diff` tolerances, determinism, and the
# failure modes: no Vulkan driver, no validation layer, a validation message.
# The semantic checks (what the passes compute) are in tests/test_vk.c.
. "$(dirname "$0")/../lib.sh"
. "$(dirname "$0")/../run_common.sh"
run_common_setup || exit 1

run_common_outputs vk
run_common_bad_inputs vk
run_common_frames vk

# validated Cornell box: exit 0 and not one message
run_clean() { # NAME OUT ARGS... : exit 0, empty stderr
    local n=$1 out=$2; shift 2
    rm -rf "$out"
    "$RSMC" run "$@" -o "$out" >"$T/clean.out" 2>"$T/clean.err"
    local rc=$?
    if [ $rc -eq 0 ] && [ ! -s "$T/clean.err" ]; then ok "$n"; else notok "$n (exit $rc: $(head -c 300 "$T/clean.err"))"; fi
}
run_clean "vk --validate: Cornell box renders validation-clean" "$T/vk1" --shaders "$SH" --backend vk --validate "$SCENE" -W 160 -H 160
run_clean "vk --validate: second run" "$T/vk2" --shaders "$SH" --backend vk --validate "$SCENE" -W 160 -H 160
run_clean "gl: Cornell box" "$T/gl1" --shaders "$SH" --backend gl "$SCENE" -W 160 -H 160

same=1
same_exrs "$T/vk1" "$T/vk2" "$SH" || same=0
if [ $same -eq 1 ]; then ok "vk: two runs give identical EXRs"; else notok "vk: two runs give identical EXRs"; fi

# every attachment with GL's name, format and size (run.json)
atts() { grep -E '^[[:space:]]*"(name|format|width|height)":' "$1"; }
if [ -s "$T/vk1/run.json" ] && [ "$(atts "$T/vk1/run.json")" = "$(atts "$T/gl1/run.json")" ] &&
   [ "$(atts "$T/vk1/run.json" | grep -c '"format"')" -ge 13 ]; then
    ok "vk: run.json lists GL's attachments, formats and sizes"
else
    notok "vk: run.json lists GL's attachments, formats and sizes ($(diff <(atts "$T/gl1/run.json") <(atts "$T/vk1/run.json") 2>&1 | head -5 | tr '\n' ' '))"
fi
if grep -q '"api":	"Vulkan"' "$T/vk1/run.json" && grep -qE '"version":	"1\.[1-9][0-9]*\.[0-9]+"' "$T/vk1/run.json" &&
   grep -qE '"driver_name":	"[^"]+"' "$T/vk1/run.json"; then
    ok "vk: run.json names the Vulkan API version and driver"
else
    notok "vk: run.json names the Vulkan API version and driver"
fi
"$RSMC" diff "$T/gl1" "$T/vk1" >"$T/diff.out" 2>&1
rc=$?
if [ $rc -eq 0 ]; then ok "vk agrees with gl within rsmc diff tolerances"
else notok "vk agrees with gl within rsmc diff tolerances (exit $rc: $(grep -v PASS "$T/diff.out" | head -5 | tr '\n' ' '))"; fi

# every bundled scene whose model is present renders validation-clean at 128x128
for ini in "$ROOT"/scenes/*.ini; do
    [ -f "$ini" ] || continue
    name=$(basename "$ini" .ini)
    model=$(sed -n 's/^[[:space:]]*path[[:space:]]*=[[:space:]]*\([^;]*\).*/\1/p' "$ini" | head -1 | sed 's/[[:space:]]*$//')
    model=${model//\$RSMC_SCENES/$RSMC_SCENES}
    case $model in /*) ;; *) model=$(dirname "$ini")/$model ;; esac
    if [ ! -f "$model" ]; then
        # only a scene folder that is not there skips; a folder without its model fails
        if [ -d "$(dirname "$model")" ]; then notok "vk --validate: scene $name (model $model missing from its folder)"
        else skip "vk --validate: scene $name" "scene folder $(dirname "$model") not present"; fi
        continue
    fi
    t0=$(date +%s)
    run_clean "vk --validate: scene $name at 128x128" "$T/scene-$name" --shaders "$SH" --backend vk --validate "$ini" -W 128 -H 128
    echo "# scene $name: $(( $(date +%s) - t0 )) s"
    rm -rf "$T/scene-$name"
done

# no Vulkan driver: vk fails with one line, gl still works in the same environment
out=$T/noicd
check_err "vk without a driver: one line, exit 2" '^rsmc: vk: no Vulkan device$' \
    env VK_ICD_FILENAMES=/nonexistent VK_DRIVER_FILES=/nonexistent "$RSMC" run --shaders "$SH" --backend vk "$SCENE" -W 32 -H 32 -o "$out"
no_output "vk without a driver" "$out"
check_exit "gl without a Vulkan driver still renders" 0 \
    env VK_ICD_FILENAMES=/nonexistent VK_DRIVER_FILES=/nonexistent "$RSMC" run --shaders "$SH" --backend gl "$SCENE" -W 32 -H 32 -o "$T/noicd-gl"

# --validate without the layer: one line, exit 2
out=$T/nolayer
check_err "vk --validate without the layer: one line, exit 2" 'vk: --validate: layer VK_LAYER_KHRONOS_validation is not installed' \
    env VK_LAYER_PATH=/nonexistent "$RSMC" run --shaders "$SH" --backend vk --validate "$SCENE" -W 32 -H 32 -o "$out"
no_output "vk --validate without the layer" "$out"

# any validation message fails the run: best-practices checks warn about VK_EXT_debug_utils itself
out=$T/bp
check_err "vk --validate: a validation warning fails the run" '^rsmc: vk: validation: .*BestPractices' \
    env VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_BEST_PRACTICES_EXT "$RSMC" run --shaders "$SH" --backend vk --validate "$SCENE" -W 32 -H 32 -o "$out"
no_output "vk --validate with a validation warning" "$out"

# no Vulkan loader (an unloadable libvulkan.so.1 first on the search path):
# vk fails with one line naming dlerror, gl is unaffected (libvulkan is not linked)
mkdir -p "$T/novk" && : >"$T/novk/libvulkan.so.1"
out=$T/noloader
check_err "vk without a loadable libvulkan: one line, exit 2" '^rsmc: vk: cannot load libvulkan\.so\.1: .*file too short' \
    env LD_LIBRARY_PATH="$T/novk" "$RSMC" run --shaders "$SH" --backend vk "$SCENE" -W 32 -H 32 -o "$out"
no_output "vk without a loadable libvulkan" "$out"
check_exit "gl without a loadable libvulkan still renders" 0 \
    env LD_LIBRARY_PATH="$T/novk" "$RSMC" run --shaders "$SH" --backend gl "$SCENE" -W 32 -H 32 -o "$T/noloader-gl"
