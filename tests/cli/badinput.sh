#!/usr/bin/env bash
# Bad input and faults: every case must exit 2 with exactly ONE stderr line
# naming the file (and key and value where there is one), and leave neither
# the output folder nor a *.tmp-* folder beside it. Small images (64x64) and
# one shared shaders folder (rsm.size=128) keep it fast. The table of these
# messages is docs/BAD_INPUT.md.
source "$(dirname "$0")/../lib.sh"
# Under `make asan`: assimp and libstdc++ have no frame pointers, so with the
# fast unwinder the leaks assimp makes when it throws on a bad model show
# only operator new, and tests/lsan.supp's Assimp::BaseImporter::ReadFile
# entry cannot match them. assimp now runs in the import child, which ends
# with _exit and so never runs the leak check; the model cases (they fail
# before any device is made) still run with the slow unwinder, for a run
# with RSMC_IMPORT_INPROCESS=1; not the renders: the slow unwinder
# deadlocks in libgcc when llvmpipe's JIT registers its EH frames.
slow_unwind() {
    if [ -n "${RSMC_ASAN:-}" ]; then
        ASAN_OPTIONS="${ASAN_OPTIONS:-}:fast_unwind_on_malloc=0" "$@"
    else
        "$@"
    fi
}
D=$ROOT/tests/data
M=$D/models
CORNELL=$ROOT/scenes/cornell-box/cornell.ini
cd "$T" || exit 2

# bad NAME REGEX OUT CMD... : check_err, then OUT and OUT.tmp-* must not exist
bad() {
    local n=$1 re=$2 out=$3; shift 3
    check_err "$n" "$re" "$@"
    # BADINPUT_LOG=FILE collects NAME<TAB>message lines (for docs/BAD_INPUT.md)
    [ -n "${BADINPUT_LOG:-}" ] && printf '%s\t%s\n' "$n" "$(head -1 "$T/err")" >>"$BADINPUT_LOG"
    local left
    left=$(compgen -G "$out.tmp-*")
    if [ -e "$out" ] || [ -n "$left" ]; then
        notok "$n: left output behind: $(ls -d "$out" "$out".tmp-* 2>/dev/null | tr '\n' ' ')"
        rm -rf "$out" "$out".tmp-*
    fi
}

SH=$T/sh
if ! "$RSMC" gen --preset seed --set rsm.size=128 -o "$SH" >"$T/gen.out" 2>&1; then
    notok "badinput: cannot generate the shared shaders: $(head -c 300 "$T/gen.out")"
    exit 1
fi
run64() { "$RSMC" run --shaders "$SH" -W 64 -H 64 "$@"; }

# ---------------------------------------------------------------- gen: INI
printf '[rsm\nsamples = 3\n' >malformed.ini
bad gen_ini_malformed 'malformed\.ini:1: ' o "$RSMC" gen malformed.ini -o o
printf '[rsm]\nsamples' >truncated.ini
bad gen_ini_truncated 'truncated\.ini:2: ' o "$RSMC" gen truncated.ini -o o
printf '[rsm]\nsamples = 8\nbogus = 1\n' >unknown.ini
bad gen_ini_unknown_key "unknown\.ini:3: .*rsm\.bogus" o "$RSMC" gen unknown.ini -o o
printf '[rsm]\nsamples = many\n' >type.ini
bad gen_ini_wrong_type 'type\.ini:2: rsm\.samples=many: not an integer' o "$RSMC" gen type.ini -o o
printf '[rsm]\nsamples = 1025\n' >limit.ini
bad gen_ini_samples_1025 'limit\.ini:2: rsm\.samples=1025: out of range, want 1\.\.1024' o "$RSMC" gen limit.ini -o o
printf '\xff\xfe\x00[rsm]\n' >binary.ini
bad gen_ini_binary 'binary\.ini:1: ' o "$RSMC" gen binary.ini -o o
bad gen_ini_missing 'nope\.ini: cannot read' o "$RSMC" gen nope.ini -o o

# ---------------------------------------------------------------- gen: --set
bad gen_set_wrong_type 'rsm\.samples=abc: not an integer' o "$RSMC" gen --set rsm.samples=abc -o o
bad gen_set_bool 'rsm\.enabled=maybe: not a boolean' o "$RSMC" gen --set rsm.enabled=maybe -o o
bad gen_set_enum 'pcss\.mode=soft: ' o "$RSMC" gen --set pcss.mode=soft -o o
bad gen_set_unknown_key "rsm\.nope" o "$RSMC" gen --set rsm.nope=1 -o o
bad gen_set_nan 'rsm\.radius=nan: not a number' o "$RSMC" gen --set rsm.radius=nan -o o
bad gen_set_inf 'rsm\.radius=inf: not a finite number' o "$RSMC" gen --set rsm.radius=inf -o o
bad gen_set_negative 'rsm\.intensity=-1: out of range, want \[0, 1000\]' o "$RSMC" gen --set rsm.intensity=-1 -o o
bad gen_set_huge 'rsm\.intensity=1e300: out of range' o "$RSMC" gen --set rsm.intensity=1e300 -o o
bad gen_set_huge_int 'rsm\.samples=99999999999999999999: out of range' o "$RSMC" gen --set rsm.samples=99999999999999999999 -o o
for k in rsm.samples pcss.samples pcss.blocker_samples; do
    bad "gen_${k}_0" "${k//./\\.}=0: out of range, want 1\.\.1024" o "$RSMC" gen --set "$k=0" -o o
    bad "gen_${k}_1025" "${k//./\\.}=1025: out of range, want 1\.\.1024" o "$RSMC" gen --set "$k=1025" -o o
done
bad gen_ssao_kernel_257 'ssao\.kernel=257: out of range, want 1\.\.256' o "$RSMC" gen --set ssao.kernel=257 -o o
bad gen_rsm_size_0 'rsm\.size=0: out of range, want 16\.\.8192' o "$RSMC" gen --set rsm.size=0 -o o
bad gen_rsm_size_99999 'rsm\.size=99999: out of range, want 16\.\.8192' o "$RSMC" gen --set rsm.size=99999 -o o
bad gen_sweep_limit 'rsm\.samples=2000: out of range' o "$RSMC" gen --sweep rsm.samples=8,2000 -o o
# limits are checked before anything is compiled: the rejection is immediate
t0=$(date +%s%N)
"$RSMC" gen --sweep rsm.samples=8,16,32,64,1025 -o o >/dev/null 2>&1
t1=$(date +%s%N)
if [ $(((t1 - t0) / 1000000)) -lt 500 ] && [ ! -e o ]; then ok "gen_limits_before_compiling"
else notok "gen_limits_before_compiling ($(((t1 - t0) / 1000000)) ms)"; fi

# ---------------------------------------------------------------- gen: output, points
bad gen_out_proc '/proc/nope: cannot create folder' /proc/nope/x "$RSMC" gen --set rsm.size=128 -o /proc/nope/x
echo x >afile
bad gen_out_under_file 'afile: cannot create folder' afile/x "$RSMC" gen --set rsm.size=128 -o afile/x
for c in junk:'points_junk\.csv:2: .*0\.1,0\.2x' nan:'points_nan\.csv:2: .*nan,0\.1' \
    outside:'points_outside\.csv:3: .*outside the unit disk' toomany:'points_toomany\.csv:1026: too many points' \
    empty:'points_empty\.csv: no points' columns:'points_columns\.csv:2: .*want 2 columns'; do
    bad "gen_points_${c%%:*}" "${c#*:}" o "$RSMC" gen --set "rsm.points=$D/points_${c%%:*}.csv" -o o
done
bad gen_points_missing 'nope\.csv: cannot read' o "$RSMC" gen --set rsm.points=nope.csv -o o
bad gen_blocker_points_nan 'points_nan\.csv:2: ' o "$RSMC" gen --set "pcss.blocker_points=$D/points_nan.csv" -o o

# ---------------------------------------------------------------- run: scene INI and size
cp "$ROOT"/scenes/cornell-box/CornellBox-Original.* .
sed 's/^fov = 40/fov = 40\nzoom = 2/' "$CORNELL" >s_key.ini
bad run_scene_unknown_key 's_key\.ini:[0-9]+: camera\.zoom=2: unknown key' r run64 --backend gl s_key.ini -o r
sed 's/^fov = 40/fov = nan/' "$CORNELL" >s_nan.ini
bad run_scene_nan 's_nan\.ini:[0-9]+: camera\.fov=nan' r run64 --backend gl s_nan.ini -o r
sed 's/^near = 0.1/near = inf/' "$CORNELL" >s_inf.ini
bad run_scene_inf 's_inf\.ini:[0-9]+: camera\.near=inf' r run64 --backend gl s_inf.ini -o r
sed 's/^width = 512/width = -5/' "$CORNELL" >s_neg.ini
bad run_scene_negative_width 's_neg\.ini:[0-9]+: render\.width=-5' r "$RSMC" run --shaders "$SH" --backend gl s_neg.ini -H 64 -o r
sed 's/^color = 3 3 3/color = 3 3/' "$CORNELL" >s_vec.ini
bad run_scene_short_vector 's_vec\.ini:[0-9]+: light\.color=3 3' r run64 --backend gl s_vec.ini -o r
printf '[model]\npath = CornellBox-Original.obj\n[camera\n' >s_trunc.ini
bad run_scene_truncated 's_trunc\.ini:3: ' r run64 --backend gl s_trunc.ini -o r
bad run_W_0 'width=0' r "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W 0 -H 64 -o r
bad run_W_negative 'width=-64' r "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W -64 -H 64 -o r
bad run_W_99999 'width=99999' r "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W 99999 -H 64 -o r
bad run_memory_16384 "width=16384 height=16384 rsm.size=[0-9]+: needs [0-9.]+ GiB .*more than the" r "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W 16384 -H 16384 -o r
bad run_H_text '-H abc' r "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W 64 -H abc -o r
bad run_frames_0 '--frames 0' r run64 --backend gl "$CORNELL" --frames 0 -o r
bad run_backend 'backend dx12' r run64 --backend dx12 "$CORNELL" -o r

# ---------------------------------------------------------------- run: models
sed 's/^path = .*/path = missing.obj/' "$CORNELL" >s_missing.ini
bad run_model_missing 'missing\.obj: cannot load' r slow_unwind run64 --backend gl s_missing.ini -o r
bad run_obj_truncated 'truncated\.obj:4: cannot load: f 1 2 3: vertex index 3, only 2 so far$' r slow_unwind run64 --backend gl "$M/truncated.obj" -o r
bad run_obj_empty 'empty\.obj: no triangles \(the file has no f statement\)$' r slow_unwind run64 --backend gl "$M/empty.obj" -o r
bad run_ply_binary_truncated 'truncated\.ply: cannot load: binary PLY: truncated' r slow_unwind run64 --backend gl "$M/truncated.ply" -o r
head -c 120 "$M/tetra_le.ply" >header_cut.ply
bad run_ply_no_end_header 'header_cut\.ply: cannot load: PLY header: no end_header line' r slow_unwind run64 --backend gl header_cut.ply -o r
ply_head='ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
printf "${ply_head}0 0 0\n1 0 zz\n0 1 0\n3 0 1 2\n" >junk_ascii.ply
bad run_ply_ascii_junk "junk_ascii\\.ply:11: cannot load: PLY: '1 0 zz': vertex 1: property 'z': 'zz' is not a finite number$" r slow_unwind run64 --backend gl junk_ascii.ply -o r
printf "${ply_head}0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n" >index_ascii.ply
bad run_ply_ascii_bad_index 'index_ascii\.ply:13: cannot load: PLY: face 0: vertex index 7, want 0\.\.2$' r slow_unwind run64 --backend gl index_ascii.ply -o r
printf "${ply_head}0 0 0\n1 0 0\n" >trunc_ascii.ply
bad run_ply_ascii_truncated 'trunc_ascii\.ply: cannot load: PLY: truncated: the file ends before vertex 2 of 3$' r slow_unwind run64 --backend gl trunc_ascii.ply -o r
head -c 600 "$M/quad.gltf" >cut.gltf
bad run_gltf_truncated 'cut\.gltf: cannot load: glTF: not valid JSON \(at byte [0-9]+ of 600\)$' r slow_unwind run64 --backend gl cut.gltf -o r
sed 's/"byteLength": *[0-9]*/"byteLength": 999999/' "$M/quad.gltf" >len.gltf
bad run_gltf_bad_length 'len\.gltf: cannot load: glTF: buffers\[0\]\.byteLength=999999: the data URI holds 60 bytes$' r slow_unwind run64 --backend gl len.gltf -o r
bad run_no_triangles 'lines\.obj: no triangles' r slow_unwind run64 --backend gl "$M/lines.obj" -o r
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 4 4 1\n' >degenerate_only.obj
bad run_degenerate_only 'degenerate_only\.obj: no triangles \(all 2 degenerate\)' r slow_unwind run64 --backend gl degenerate_only.obj -o r
printf 'v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n' >nan_vertex.obj
bad run_nan_vertex "nan_vertex\\.obj:2: cannot load: v nan 0 0: 'nan' is not a finite number$" r slow_unwind run64 --backend gl nan_vertex.obj -o r
# strict OBJ (src/obj_check.c): the statement that assimp would take
# without a word, by file, line and the statement as written
obj_head='v 0 0 0\nv 1 0 0\nv 0 1 0\n'
obj_case() { # NAME FILE BODY REGEX
    printf "$3" >"$2"
    bad "$1" "$4" r slow_unwind run64 --backend gl "$2" -o r
}
obj_case run_obj_cut_vertex cut_v.obj 'v 0 0 0\nv 1 0 0\nv 0 1' \
    'cut_v\.obj:3: cannot load: v 0 1: want 3 to 7 numbers \(x y z \[w\], or x y z r g b\), got 2$'
obj_case run_obj_vertex_junk junk_v.obj "${obj_head}v 1 one 0\nf 1 2 3\n" \
    "junk_v\\.obj:4: cannot load: v 1 one 0: 'one' is not a finite number$"
obj_case run_obj_vn_short short_vn.obj "${obj_head}vn 0 1\nf 1//1 2//1 3//1\n" \
    'short_vn\.obj:4: cannot load: vn 0 1: want 3 numbers \(x y z\), got 2$'
obj_case run_obj_vt_junk junk_vt.obj "${obj_head}vt 0 0x1\nf 1/1 2/1 3/1\n" \
    "junk_vt\\.obj:4: cannot load: vt 0 0x1: '0x1' is not a finite number$"
obj_case run_obj_face_two face_two.obj "${obj_head}f 1 2\n" \
    'face_two\.obj:4: cannot load: f 1 2: face with 2 vertices, want 3 or more$'
obj_case run_obj_face_zero face_zero.obj "${obj_head}f 0 1 2\n" \
    'face_zero\.obj:4: cannot load: f 0 1 2: vertex index 0 \(OBJ counts from 1\)$'
obj_case run_obj_face_beyond face_beyond.obj "${obj_head}f 1 2 4\n" \
    'face_beyond\.obj:4: cannot load: f 1 2 4: vertex index 4, only 3 so far$'
obj_case run_obj_face_relative face_rel.obj "${obj_head}f -1 -2 -4\n" \
    'face_rel\.obj:4: cannot load: f -1 -2 -4: vertex index -4, only 3 so far$'
obj_case run_obj_face_uv_index face_vt.obj "${obj_head}vt 0 0\nf 1/1 2/2 3/1\n" \
    'face_vt\.obj:5: cannot load: f 1/1 2/2 3/1: texture coordinate index 2, only 1 so far$'
obj_case run_obj_face_not_integer face_int.obj "${obj_head}f 1 2 3.0\n" \
    "face_int\\.obj:4: cannot load: f 1 2 3\\.0: vertex index '3\\.0' is not an integer$"
bad run_non_utf8_name $'\xff\xfe-missing\\.obj: cannot load' r slow_unwind run64 --backend gl $'\xff\xfe-missing.obj' -o r
cp "$M/tetra_le.ply" $'\xff\xfe.ply'
check_exit run_non_utf8_name_ok 0 run64 --backend gl $'\xff\xfe.ply' -o r_utf
[ -f r_utf/lighting.exr ] && ok run_non_utf8_name_output || notok run_non_utf8_name_output
rm -rf r_utf

# ---------------------------------------------------------------- run: shaders folder
cp -r "$SH" sh_ver
sed -i 's/"generator_version":\([[:space:]]*\)"[^"]*"/"generator_version":\1"0.0.0-other"/' sh_ver/manifest.json
bad run_generator_version 'sh_ver/manifest\.json: generator_version=0\.0\.0-other' r "$RSMC" run --shaders sh_ver --backend gl "$CORNELL" -W 64 -H 64 -o r
bad run_shaders_missing 'nosuch/manifest\.json: cannot read' r "$RSMC" run --shaders nosuch --backend gl "$CORNELL" -W 64 -H 64 -o r
cp -r "$SH" sh_json && head -c 3000 "$SH/manifest.json" >sh_json/manifest.json
bad run_manifest_truncated 'sh_json/manifest\.json: ' r "$RSMC" run --shaders sh_json --backend gl "$CORNELL" -W 64 -H 64 -o r
cp -r "$SH" sh_flip
printf '\x42' | dd of=sh_flip/spv/vk/ssao.frag.spv bs=1 seek=40 conv=notrunc status=none
bad run_spirv_flipped 'sh_flip/spv/vk/ssao\.frag\.spv: hash mismatch' r "$RSMC" run --shaders sh_flip --backend vk "$CORNELL" -W 64 -H 64 -o r
# a flipped word whose hash was updated too: the SPIR-V itself must be refused
cat >rehash.py <<'EOF'
import ctypes, sys
x = ctypes.CDLL('libxxhash.so.0')
x.XXH3_64bits.restype = ctypes.c_uint64
x.XXH3_64bits.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
d, rel, off = sys.argv[1], sys.argv[2], int(sys.argv[3])
b = bytearray(open(d + '/' + rel, 'rb').read())
old = '%016x' % x.XXH3_64bits(bytes(b), len(b))
b[off] ^= 0xff
open(d + '/' + rel, 'wb').write(b)
new = '%016x' % x.XXH3_64bits(bytes(b), len(b))
m = open(d + '/manifest.json').read()
assert m.count(old) == 1
open(d + '/manifest.json', 'w').write(m.replace(old, new))
EOF
# byte 0: the magic number; byte 100: an operand inside the instructions
# (invalid SPIR-V is undefined behaviour for vkCreateShaderModule: the
# backend must validate it first, as gl-spirv does)
for off in 0 100; do
    cp -r "$SH" "sh_bad$off"
    if python3 rehash.py "sh_bad$off" spv/vk/ssao.frag.spv $off && python3 rehash.py "sh_bad$off" spv/gl/ssao.frag.spv $off; then
        bad "run_spirv_invalid_${off}_gl_spirv" "ssao.*(invalid|malformed) SPIR-V" r "$RSMC" run --shaders "sh_bad$off" --backend gl-spirv "$CORNELL" -W 64 -H 64 -o r
        bad "run_spirv_invalid_${off}_vk" "ssao.*(invalid|malformed) SPIR-V" r "$RSMC" run --shaders "sh_bad$off" --backend vk "$CORNELL" -W 64 -H 64 -o r
    else
        notok "run_spirv_invalid_$off: cannot rehash (python3 + libxxhash.so.0)"
    fi
done

# ---------------------------------------------------------------- run: output folder, devices
bad run_out_proc '/proc/nope: cannot create folder' /proc/nope/x run64 --backend gl "$CORNELL" -o /proc/nope/x
bad run_out_under_file 'afile: cannot create folder' afile/x run64 --backend gl "$CORNELL" -o afile/x
bad run_no_egl 'gl: no EGL display' r env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent "$RSMC" run --shaders "$SH" --backend gl "$CORNELL" -W 64 -H 64 -o r
bad run_no_egl_spirv 'gl-spirv: no EGL display' r env __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent "$RSMC" run --shaders "$SH" --backend gl-spirv "$CORNELL" -W 64 -H 64 -o r
bad run_no_vulkan 'vk: no Vulkan device' r env VK_ICD_FILENAMES=/nonexistent VK_DRIVER_FILES=/nonexistent "$RSMC" run --shaders "$SH" --backend vk "$CORNELL" -W 64 -H 64 -o r

# ---------------------------------------------------------------- diff / ref
if run64 --backend gl "$CORNELL" -o good >"$T/run.out" 2>&1; then
    bad diff_missing_run 'nosuch: run folder not found' dd "$RSMC" diff good nosuch -o dd
    bad ref_missing_run 'nosuch: run folder not found' rr "$RSMC" ref nosuch -o rr
    cp -r good cut && truncate -s 2000 cut/ssao.exr
    bad diff_exr_truncated 'cut/ssao\.exr: ' dd "$RSMC" diff good cut -o dd
    bad ref_exr_truncated 'cut/ssao\.exr: ' rr "$RSMC" ref cut -o rr
    cp -r good cut2 && truncate -s 100 cut2/gbuffer.exr
    bad diff_exr_header_cut 'cut2/gbuffer\.exr: ' dd "$RSMC" diff cut2 good -o dd
    bad ref_exr_header_cut 'cut2/gbuffer\.exr: ' rr "$RSMC" ref cut2 -o rr
    cp -r good junk && head -c 4096 /dev/zero >junk/lighting.exr
    bad diff_exr_junk 'junk/lighting\.exr: ' dd "$RSMC" diff good junk -o dd
    printf '[color]\nabs = -1\n' >tol_neg.ini
    bad diff_tol_negative 'tol_neg\.ini:2: \[color\] abs=-1' dd "$RSMC" diff good good --tolerances tol_neg.ini -o dd
    printf '[color]\nabs = nan\n' >tol_nan.ini
    bad diff_tol_nan 'tol_nan\.ini:2: \[color\] abs=nan' dd "$RSMC" diff good good --tolerances tol_nan.ini -o dd
    printf '[color]\nfraction = 2\n' >tol_frac.ini
    bad diff_tol_fraction 'tol_frac\.ini:2: \[color\] fraction=2' dd "$RSMC" diff good good --tolerances tol_frac.ini -o dd
    printf '[colr]\nabs = 1\n' >tol_sec.ini
    bad diff_tol_section 'tol_sec\.ini:[0-9]+: \[colr\]: unknown section' dd "$RSMC" diff good good --tolerances tol_sec.ini -o dd
    bad diff_out_proc '/proc/nope: cannot create folder' /proc/nope/x "$RSMC" diff good good -o /proc/nope/x
    bad ref_out_proc '/proc/nope: cannot create folder' /proc/nope/x "$RSMC" ref good -o /proc/nope/x
else
    notok "badinput: cannot render the reference run: $(head -c 300 "$T/run.out")"
fi
