#!/usr/bin/env bash
# tests/cli/report_browser.sh — renders a `rsmc diff -o` report in headless
# Chromium (/usr/bin/chromium, installed by scripts/deps.sh) and checks the
# screenshot: a PNG of the window size that is not blank (distinct colours
# counted by a small PNG decoder, python3 + zlib), and that report.html
# references local files only. A blank page must fail the same check.
. "$(dirname "$0")/../lib.sh"
SCENE="$ROOT/scenes/cornell-box/cornell.ini"
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
W=1400 H=1800

[ -x "$CHROMIUM" ] || { notok "chromium not found at $CHROMIUM (scripts/deps.sh installs it)"; exit 1; }

# two small runs that differ (rsm.intensity), so the report has FAIL rows and lit heatmaps
"$RSMC" gen --set rsm.size=256 --cache "$T/cache" -o "$T/sh-a" >/dev/null 2>"$T/gen.err" &&
    "$RSMC" gen --set rsm.size=256 --set rsm.intensity=1.5 --cache "$T/cache" -o "$T/sh-b" >/dev/null 2>>"$T/gen.err" ||
    { notok "gen (setup): $(head -c 300 "$T/gen.err")"; exit 1; }
for r in a b; do
    "$RSMC" run --shaders "$T/sh-$r" --backend gl "$SCENE" -W 96 -H 96 -o "$T/run-$r" >/dev/null 2>"$T/run.err" ||
        { notok "run $r (setup): $(head -c 300 "$T/run.err")"; exit 1; }
done
check_exit "diff -o of two variants exits 1" 1 "$RSMC" diff "$T/run-a" "$T/run-b" -o "$T/rep"
check "report.html written" test -s "$T/rep/report.html"
check "report.html has no http/https reference" bash -c "! grep -qiE 'https?:' '$T/rep/report.html'"
local_refs() { # every src=/href= is a relative path to an existing file
    local n=0 ref
    for ref in $(grep -oE '(src|href)="[^"]*"' "$1/report.html" | sed -E 's/^(src|href)="//; s/"$//'); do
        case $ref in \#*) continue ;; /* | *:*) echo "non-local reference: $ref" >&2; return 1 ;; esac
        [ -f "$1/$ref" ] || { echo "missing: $ref" >&2; return 1; }
        n=$((n + 1))
    done
    [ "$n" -ge 42 ] # 14 attachments x (A, B, heat)
}
check "report.html references only local files that exist" local_refs "$T/rep"

cat >"$T/pngcheck.py" <<'PY'
# pngcheck.py FILE.png : prints "WIDTH HEIGHT DISTINCT_COLOURS" (8-bit, non-interlaced PNG)
import struct, sys, zlib
data = open(sys.argv[1], 'rb').read()
if data[:8] != b'\x89PNG\r\n\x1a\n':
    sys.exit('not a PNG')
pos, idat, ihdr = 8, [], None
while pos + 8 <= len(data):
    n, typ = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if typ == b'IHDR':
        ihdr = struct.unpack('>IIBBBBB', body)
    elif typ == b'IDAT':
        idat.append(body)
    elif typ == b'IEND':
        break
    pos += 12 + n
if ihdr is None:
    sys.exit('no IHDR')
w, h, depth, ctype, _, _, interlace = ihdr
if depth != 8 or interlace or ctype not in (0, 2, 4, 6):
    sys.exit('unsupported PNG: depth %d colour type %d interlace %d' % (depth, ctype, interlace))
bpp = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
raw = zlib.decompress(b''.join(idat))
stride = w * bpp
if len(raw) != h * (stride + 1):
    sys.exit('truncated image data')
prev = bytearray(stride)
colours = set()
for y in range(h):
    f = raw[y * (stride + 1)]
    cur = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    if f == 1:
        for i in range(bpp, stride):
            cur[i] = (cur[i] + cur[i - bpp]) & 255
    elif f == 2:
        cur = bytearray((a + b) & 255 for a, b in zip(cur, prev))
    elif f == 3:
        for i in range(stride):
            left = cur[i - bpp] if i >= bpp else 0
            cur[i] = (cur[i] + ((left + prev[i]) >> 1)) & 255
    elif f == 4:
        for i in range(stride):
            a = cur[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            cur[i] = (cur[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    elif f != 0:
        sys.exit('bad filter %d in row %d' % (f, y))
    row = bytes(cur)
    colours.update(row[x:x + bpp] for x in range(0, stride, bpp))
    prev = cur
print(w, h, len(colours))
PY

shoot() { # HTML PNG : headless screenshot
    local prof
    prof=$(mktemp -d "$T/chrome.XXXXXX")
    timeout 120 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-background-networking \
        --disable-component-update --disable-sync --no-first-run --disable-quic --user-data-dir="$prof" \
        --screenshot="$2" --window-size=$W,$H "file://$1" >"$T/chrome.log" 2>&1
}
# the screenshot is not blank: a page of A | B | heatmap images and tables has
# thousands of colours, a blank one a handful
not_blank() { # PNG
    local out w h n
    out=$(python3 "$T/pngcheck.py" "$1") || return 1
    read -r w h n <<<"$out"
    echo "# $1: ${w}x$h, $n colours"
    [ "$w" -eq $W ] && [ "$h" -eq $H ] && [ "$n" -ge 1000 ]
}

shoot "$T/rep/report.html" "$T/shot.png"
check "chromium wrote a screenshot" test -s "$T/shot.png"
check "screenshot is a PNG" bash -c "head -c 8 '$T/shot.png' | od -An -tx1 | grep -q '89 50 4e 47 0d 0a 1a 0a'"
check "screenshot is ${W}x$H and not blank (>= 1000 colours)" not_blank "$T/shot.png"
# the check can fail: a blank page
echo '<!DOCTYPE html><html><body></body></html>' >"$T/blank.html"
shoot "$T/blank.html" "$T/blank.png"
check "a blank page fails the not-blank check" bash -c "test -s '$T/blank.png' && ! python3 '$T/pngcheck.py' '$T/blank.png' | awk '{exit !(\$3 >= 1000)}'"
[ -n "${RSMC_KEEP_SHOT:-}" ] && cp "$T/shot.png" "$RSMC_KEEP_SHOT"
exit 0
