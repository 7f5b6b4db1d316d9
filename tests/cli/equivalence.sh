#!/usr/bin/env bash
# tests/cli/equivalence.sh — cross-backend equivalence (issue "diff and ref"),
# as a matrix: tests/data/equivalence.ini run by `rsmc matrix` and ninja.
#
# The matrix: every variant from --preset seed; ten variants on the bundled
# Cornell box at 128x128, the seed variant on the bunny, sponza and
# conference room at 112x112 (from $RSMC_SCENES), in baked and dynamic mode:
#   gen; run on gl, vk (--validate) and gl-spirv, each TWICE;
#   determinism gate: `rsmc diff --same` between the two runs of a backend
#     (a difference there is nondeterminism, not a backend difference);
#   `rsmc diff` of every backend pair (gl-vk, gl-gl-spirv, vk-gl-spirv);
#   `rsmc ref` of every backend's run;
#   baked vs dynamic of the same variant on each backend (`rsmc diff`).
# Negative checks ([compare] with expect = fail): wrong variants (and a
# one-pixel camera shift) must FAIL a diff against the seed variant's gl run
# in the attachment named.
# One "ok"/"not ok" line per job (gen, run) and per comparison, read from
# summary.json; `ninja -j2` runs two jobs at a time, as the shell loop did.
# Under `make asan` (RSMC_ASAN set) a subset of the matrix runs (--only).
# How the default tolerances were measured: docs/EQUIVALENCE.md.
. "$(dirname "$0")/../lib.sh"

M="$ROOT/tests/data/equivalence.ini"
CORNELL="$ROOT/scenes/cornell-box/cornell.ini"
# the shifted camera is cornell.ini with eye and target moved by one pixel
sed -e "s#^path = .*#path = ../../scenes/cornell-box/CornellBox-Original.obj#" \
    -e 's/^eye = 0 1 3.9 /eye = 0.0222 1 3.9 /' -e 's/^target = 0 1 0 /target = 0.0222 1 0 /' "$CORNELL" >"$T/shift.ini"
if cmp -s "$T/shift.ini" "$ROOT/tests/data/cornell-shift.ini" && ! cmp -s "$T/shift.ini" "$CORNELL"; then
    ok "tests/data/cornell-shift.ini is cornell.ini moved by one pixel"
else
    notok "tests/data/cornell-shift.ini is not cornell.ini moved by one pixel (regenerate it with the sed above)"
fi

ONLY=() WANT=278 # comparisons in the full matrix (as the shell loop had)
if [ -n "${RSMC_ASAN:-}" ]; then # `make asan`: about 3x slower, a subset keeps it near 3 minutes
    ONLY=(--only 'cornell/seed' --only 'cornell/min' --only 'cornell/shadow-pcf' --only 'cornell/ssao-half'
        --only 'bunny/seed' --only 'negative *')
    WANT=$((5 * 21 + 5))
    echo "# ASan build: ${ONLY[*]}"
fi

t0=$(date +%s)
if ! "$RSMC" matrix "$M" -o "$T/m" "${ONLY[@]}" >"$T/matrix.out" 2>"$T/matrix.err"; then
    notok "rsmc matrix $M: $(head -c 300 "$T/matrix.err")"
    exit 1
fi
if ninja -C "$T/m" -j2 >"$T/ninja.log" 2>&1; then
    ok "ninja -C DIR -j2 ($(tail -1 "$T/ninja.log"))"
else
    notok "ninja: $(tail -5 "$T/ninja.log" | tr '\n' ';' | head -c 600)"
fi
# one line per job and comparison; a failure names what the summary knows
python3 - "$T/m/summary.json" "$WANT" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
def why(e):
    w = e.get('worst') or {}
    parts = [e['status']]
    if e.get('message'): parts.append(e['message'])
    if e.get('first_diverging_pass'): parts.append('first diverging pass ' + e['first_diverging_pass'])
    if w: parts.append('worst %s.%s max_error %.4g' % (w['pass'], w['attachment'], w['max_error']))
    if e['kind'] == 'same' and e['status'] == 'fail': parts.insert(0, 'NONDETERMINISM (not a backend difference)')
    return '; '.join(parts)
for e in s['jobs']:
    print(('ok - ' if e['status'] == 'ok' else 'not ok - ') + e['id'] + ('' if e['status'] == 'ok' else ': ' + why(e)))
for e in s['comparisons']:
    name = e['id']
    if e.get('expect') == 'fail':
        name += ': FAILS diff in %s as it must' % e['expect_over']
    print(('ok - ' if e['status'] == 'pass' else 'not ok - ') + name + ('' if e['status'] == 'pass' else ': ' + why(e)))
n = s['counts']['comparisons']
print(('ok - ' if n == int(sys.argv[2]) else 'not ok - ') + '%d comparisons (want %s)' % (n, sys.argv[2]))
PY
if ninja -C "$T/m" -n 2>&1 | grep -q "no work to do"; then ok "a second ninja has no work to do"; else notok "a second ninja has work: $(ninja -C "$T/m" -n | head -3)"; fi
# RSMC_EQUIV_KEEP=DIR keeps every command's output (the diff and ref tables)
if [ -n "${RSMC_EQUIV_KEEP:-}" ]; then
    (cd "$T/m" && find . -name '*.log' -print0 | xargs -0 -r cp --parents -t "$RSMC_EQUIV_KEEP")
fi
echo "# equivalence: $(($(date +%s) - t0)) s"
