#!/usr/bin/env bash
# tests/cli/equivalence.sh — cross-backend equivalence (issue "diff and ref").
#
# For a matrix of variants (all from --preset seed) on the bundled Cornell box
# at 128x128, and the seed variant on the bunny, sponza and conference room
# at 112x112 (from $RSMC_SCENES), in baked and dynamic mode:
#   gen; run on gl, vk (--validate) and gl-spirv, each TWICE;
#   determinism gate: `rsmc diff --same` between the two runs of a backend
#     (a difference there is nondeterminism, not a backend difference);
#   `rsmc diff` of every backend pair (gl-vk, gl-glspirv, vk-glspirv);
#   `rsmc ref` of every backend's run;
#   baked vs dynamic of the same variant on each backend (`rsmc diff`).
# Every check must exit 0. One "ok"/"not ok" line per check, named
# SCENE/VARIANT/MODE followed by what was checked. Two runs at a time.
# Negative checks: wrong variants (and a one-pixel camera shift) must FAIL.
# Under `make asan` (RSMC_ASAN set) a subset of the matrix runs.
# How the default tolerances were measured: docs/EQUIVALENCE.md.
. "$(dirname "$0")/../lib.sh"

CORNELL="$ROOT/scenes/cornell-box/cornell.ini"
CACHE="$T/cache" # per-test shader cache: never reuses a stale entry

# VARIANT NAME -> --set arguments (on top of --preset seed)
declare -A VSET=(
    [seed]=""
    [min]="rsm.samples=1 pcss.samples=1 pcss.blocker_samples=1 ssao.kernel=1 ssao.noise=1 blur.size=1"
    [no-rsm]="rsm.enabled=false"
    [no-ssao]="ssao.enabled=false"
    [shadow-off]="pcss.mode=off"
    [shadow-pcf]="pcss.mode=pcf"
    [shadow-hard]="pcss.mode=hard"
    [w-paper]="rsm.weighting=paper"
    [w-uniform]="rsm.weighting=uniform"
    [ssao-half]="ssao.scale=0.5"
)
CORNELL_VARIANTS=(seed min no-rsm no-ssao shadow-off shadow-pcf shadow-hard w-paper w-uniform ssao-half)
MODELS=(bunny sponza conference)
if [ -n "${RSMC_ASAN:-}" ]; then # `make asan`: about 3x slower, a subset keeps it near 3 minutes
    CORNELL_VARIANTS=(seed min shadow-pcf ssao-half)
    MODELS=(bunny)
    echo "# ASan build: Cornell variants ${CORNELL_VARIANTS[*]}, models ${MODELS[*]} only"
fi
BACKENDS=(gl vk gl-spirv)
PAIRS=("gl vk" "gl gl-spirv" "vk gl-spirv")

# first lines of a failing command's stderr, or the rows of a diff over tolerance
why() { # FILE.out FILE.err
    { grep -E 'FAIL|nondeterminism|missing|^diff:|^ref:' "$1" 2>/dev/null | head -6; head -c 300 "$2"; } |
        tr -s ' \n' ' ;' | head -c 600
}

# run_backend SHADERS BACKEND SCENE W H OUT : runs twice (in parallel) into OUT.1, OUT.2
run_backend() {
    local sh=$1 b=$2 scene=$3 w=$4 h=$5 out=$6 extra=() i pids=() rc=0
    [ "$b" = vk ] && extra=(--validate)
    for i in 1 2; do
        "$RSMC" run --shaders "$sh" --backend "$b" "${extra[@]}" "$scene" -W "$w" -H "$h" -o "$out.$i" \
            >"$out.$i.out" 2>"$out.$i.err" &
        pids+=($!)
    done
    for i in "${pids[@]}"; do wait "$i" || rc=1; done
    return $rc
}

# one NAME SCENE W H VARIANT MODE : the full matrix for one variant in one mode
one() {
    local name=$1 scene=$2 w=$3 h=$4 var=$5 mode=$6
    local d="$T/$name" sets=() s b p a c
    for s in ${VSET[$var]}; do sets+=(--set "$s"); done
    mkdir -p "$d"
    if "$RSMC" gen --preset seed --set rsm.size=256 "${sets[@]}" --mode "$mode" --cache "$CACHE" -o "$d/sh" \
        >"$d/gen.out" 2>"$d/gen.err"; then
        ok "$name gen"
    else
        notok "$name gen: $(why "$d/gen.out" "$d/gen.err")"
        return
    fi
    for b in "${BACKENDS[@]}"; do
        if run_backend "$d/sh" "$b" "$scene" "$w" "$h" "$d/$b"; then
            ok "$name run $b (x2)"
        else
            notok "$name run $b: $(why "$d/$b.1.out" "$d/$b.1.err") $(why "$d/$b.2.out" "$d/$b.2.err")"
            continue
        fi
        if "$RSMC" diff --same "$d/$b.1" "$d/$b.2" >"$d/same-$b.out" 2>"$d/same-$b.err"; then
            ok "$name determinism $b (diff --same, run 1 vs 2)"
        else
            notok "$name determinism $b: NONDETERMINISM (not a backend difference): $(why "$d/same-$b.out" "$d/same-$b.err")"
        fi
        if "$RSMC" ref "$d/$b.1" >"$d/ref-$b.out" 2>"$d/ref-$b.err"; then
            ok "$name ref $b"
        else
            notok "$name ref $b: $(why "$d/ref-$b.out" "$d/ref-$b.err")"
        fi
    done
    for p in "${PAIRS[@]}"; do
        read -r a c <<<"$p"
        [ -d "$d/$a.1" ] && [ -d "$d/$c.1" ] || { notok "$name diff $a-$c: a run is missing"; continue; }
        if "$RSMC" diff "$d/$a.1" "$d/$c.1" >"$d/diff-$a-$c.out" 2>"$d/diff-$a-$c.err"; then
            ok "$name diff $a-$c"
        else
            notok "$name diff $a-$c: backend difference: $(why "$d/diff-$a-$c.out" "$d/diff-$a-$c.err")"
        fi
    done
}

# baked_dynamic NAME_PREFIX : baked vs dynamic run of the same variant on each backend
baked_dynamic() {
    local pre=$1 b
    for b in "${BACKENDS[@]}"; do
        local A="$T/$pre/baked/$b.1" B="$T/$pre/dynamic/$b.1" o="$T/$pre/bd-$b"
        [ -d "$A" ] && [ -d "$B" ] || { notok "$pre baked-vs-dynamic $b: a run is missing"; continue; }
        if "$RSMC" diff "$A" "$B" >"$o.out" 2>"$o.err"; then
            ok "$pre baked-vs-dynamic $b"
        else
            notok "$pre baked-vs-dynamic $b: $(why "$o.out" "$o.err")"
        fi
    done
}

t0=$(date +%s)
for v in "${CORNELL_VARIANTS[@]}"; do
    for m in baked dynamic; do one "cornell/$v/$m" "$CORNELL" 128 128 "$v" "$m"; done
    baked_dynamic "cornell/$v"
done

# the larger models: seed variant only, small images
for s in "${MODELS[@]}"; do
    ini="$ROOT/scenes/$s.ini"
    model=$(sed -n 's/^path *= *\$RSMC_SCENES\///p' "$ini")
    if [ ! -f "$RSMC_SCENES/$model" ]; then
        notok "$s/seed: model $RSMC_SCENES/$model not found (set RSMC_SCENES)"
        continue
    fi
    for m in baked dynamic; do one "$s/seed/$m" "$ini" 112 112 seed "$m"; done
    baked_dynamic "$s/seed"
done
# negative checks: a deliberately wrong variant (or a camera moved by one
# pixel) must FAIL a cross-backend diff against the seed variant's gl run,
# naming the attachment where it shows first
negative() { # NAME ATTACHMENT_REGEX SCENE SET...
    local n=$1 att=$2 scene=$3 d="$T/neg/$1" s sets=()
    shift 3
    for s in "$@"; do sets+=(--set "$s"); done
    mkdir -p "$d"
    if ! "$RSMC" gen --preset seed --set rsm.size=256 "${sets[@]}" --cache "$CACHE" -o "$d/sh" >"$d/gen.out" 2>"$d/gen.err" ||
        ! "$RSMC" run --shaders "$d/sh" --backend vk "$scene" -W 128 -H 128 -o "$d/vk" >"$d/run.out" 2>"$d/run.err"; then
        notok "negative $n (setup): $(why "$d/run.out" "$d/gen.err") $(head -c 200 "$d/run.err")"
        return
    fi
    "$RSMC" diff "$T/cornell/seed/baked/gl.1" "$d/vk" >"$d/diff.out" 2>"$d/diff.err"
    local rc=$?
    if [ "$rc" -eq 1 ] && grep -qE "^$att .* FAIL$" "$d/diff.out"; then
        ok "negative $n: gl seed vs vk wrong variant FAILS diff ($(grep -E "^$att " "$d/diff.out" | awk '{print $1 "." $2 " " $6 " % of pixels over"}'))"
    else
        notok "negative $n: diff exit $rc, want 1 with a FAIL row matching '$att': $(why "$d/diff.out" "$d/diff.err")"
    fi
}
sed -e "s#^path = .*#path = $ROOT/scenes/cornell-box/CornellBox-Original.obj#" \
    -e 's/^eye = 0 1 3.9 /eye = 0.0222 1 3.9 /' -e 's/^target = 0 1 0 /target = 0.0222 1 0 /' "$CORNELL" >"$T/shift.ini"
# 0.0222 = one pixel at the target plane: 2 * 3.9 * tan(20 deg) / 128
if cmp -s "$CORNELL" "$T/shift.ini"; then notok "negative shift (setup): the camera lines of cornell.ini changed"; fi
negative rsm.intensity=1.1 'lighting +color' "$CORNELL" rsm.intensity=1.1
negative rsm.radius=0.1 'lighting +color' "$CORNELL" rsm.radius=0.1
negative ssao.radius=0.6 'ssao +ao' "$CORNELL" ssao.radius=0.6
negative ssao.bias=0.03 'ssao +ao' "$CORNELL" ssao.bias=0.03
negative one-pixel-camera-shift 'gbuffer +position' "$T/shift.ini"
# RSMC_EQUIV_KEEP=DIR keeps every command's output (the diff and ref tables)
if [ -n "${RSMC_EQUIV_KEEP:-}" ]; then
    (cd "$T" && find . -name '*.out' -print0 | xargs -0 -r cp --parents -t "$RSMC_EQUIV_KEEP")
fi
echo "# equivalence: $(($(date +%s) - t0)) s"
