# tests/lib.sh — helpers for CLI tests. Source it; each check prints
# "ok - NAME", "not ok - NAME" or "ok - NAME # SKIP REASON" (counted by
# tests/run_tests.sh).
# Environment: RSMC (the binary), ROOT (repo root), BUILD.
set -u
: "${ROOT:=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
: "${BUILD:=build}"
: "${RSMC:=$ROOT/$BUILD/rsmc}"
: "${RSMC_SCENES:=$ROOT/../shared/scenes}"
export RSMC_SCENES
T=$(mktemp -d "${TMPDIR:-/tmp}/rsmc-test.XXXXXX")
trap 'rm -rf "$T"' EXIT
ok() { echo "ok - $*"; }
notok() { echo "not ok - $*"; }
# skip NAME REASON : a check that cannot run because what it needs is absent
# from this machine (counted as skipped, not passed). Something present that
# fails is notok, never a skip.
skip() { echo "ok - $1 # SKIP $2"; }
# check NAME CMD... : passes when CMD exits 0
check() { local n=$1; shift; if "$@"; then ok "$n"; else notok "$n"; fi; }
# check_exit NAME STATUS CMD... : passes when CMD exits with STATUS
check_exit() {
    local n=$1 want=$2; shift 2
    "$@" >"$T/out" 2>"$T/err"; local rc=$?
    if [ "$rc" -eq "$want" ]; then ok "$n"; else notok "$n (exit $rc, want $want: $(head -c 300 "$T/err"))"; fi
}
# check_err NAME REGEX CMD... : exit 2, stderr is ONE line matching REGEX
check_err() {
    local n=$1 re=$2; shift 2
    "$@" >"$T/out" 2>"$T/err"; local rc=$?
    local lines; lines=$(grep -c '' "$T/err")
    if [ "$rc" -eq 2 ] && [ "$lines" -eq 1 ] && grep -qE -- "$re" "$T/err"; then ok "$n"
    else notok "$n (exit $rc, $lines lines: $(head -c 300 "$T/err"))"; fi
}
# manifest_passes SHADERS : the pass names of SHADERS/manifest.json, one per line
manifest_passes() {
    python3 -c "import json,sys; print('\n'.join(p['name'] for p in json.load(open(sys.argv[1]+'/manifest.json'))['passes']))" "$1"
}
# same_exrs RUN_A RUN_B SHADERS : every pass's EXR of SHADERS is byte-identical in both runs
same_exrs() {
    local p rc=0
    for p in $(manifest_passes "$3"); do cmp -s "$1/$p.exr" "$2/$p.exr" || { rc=1; echo "# $p.exr differs"; }; done
    return $rc
}
