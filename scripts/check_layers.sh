#!/usr/bin/env bash
# check_layers.sh [ROOT] — checks the #include "..." lines of gen/ runtime/
# src/ tests/ against the layer map below (drawn in docs/DESIGN.md, "Layers").
# A file may include files of its own layer and group, and of lower layers;
# it fails (exit 1, one line per violation) on
#   - an include of a higher layer:    FILE:LINE: includes HEADER (layer X) from layer Y
#   - an include between peer groups of one layer (gen/ and runtime/)
#   - an include cycle between modules (a .c/.h pair is one module; a
#     NAME_part.c that includes NAME.h belongs to NAME, e.g. image_exr.c)
#   - a file the map does not place, or an include it cannot resolve.
# Includes resolve as the compiler does: the including file's folder, then
# -I. -Isrc -Igen -Iruntime (the Makefile's CPPFLAGS). <...> includes are
# system headers and are not checked. Prints "layers: N files, ok" on success.
set -u
ROOT=${1:-$(cd "$(dirname "$0")/.." && pwd)}
exec python3 - "$ROOT" <<'PY'
import fnmatch, os, re, sys

# ---- the layer map: the one place that says where a file belongs --------
# (layer, group, globs); the first matching line wins.
LAYERS = [
    (0, "base",    ["src/util.*", "src/mathx.*", "src/image.*", "src/image_*.c",
                    "src/spirv_check.*", "src/ini_file.*", "src/obj_check.*", "src/ply_check.*",
                    "src/gltf_check.*", "src/isolate.*", "src/cli.h",
                    "src/paths.*", "src/progress.*", "src/help.*", "src/dynlib.*"]),
    (1, "model",   ["src/variant.*", "src/bake.*", "src/scene.*", "src/scene_*.c",
                    "src/frame.*", "src/frame_layout.h", "src/manifest.*"]),
    (2, "gen",     ["gen/*"]),
    (2, "runtime", ["runtime/*"]),
    (3, "tools",   ["src/diffcore.*", "src/report.*", "src/diff.c", "src/ref.*",
                    "src/bench*", "src/truth*", "src/tune*", "src/matrix*"]),
    (4, "cli",     ["src/main.c", "tests/*"]),
]
SCANNED = ["gen", "runtime", "src", "tests"]
INCLUDE_PATH = [".", "src", "gen", "runtime"]

root = sys.argv[1]
inc_re = re.compile(r'^\s*#\s*include\s+"([^"]+)"')

def place(rel):
    for layer, group, globs in LAYERS:
        for g in globs:
            if fnmatch.fnmatch(rel, g):  # "*" also matches "/": tests/* is all of tests/
                return layer, group
    return None

def sources():
    for top in SCANNED:
        for d, subdirs, files in os.walk(os.path.join(root, top)):
            subdirs.sort()
            for f in sorted(files):
                if f.endswith((".c", ".h")):
                    yield os.path.relpath(os.path.join(d, f), root)

def resolve(rel, name):
    for base in [os.path.dirname(rel)] + INCLUDE_PATH:
        cand = os.path.normpath(os.path.join(base, name))
        if os.path.isfile(os.path.join(root, cand)):
            return cand
    return None

def module(rel, includes):
    stem, ext = os.path.splitext(rel)
    d, base = os.path.split(stem)
    if ext == ".c" and "_" in base:
        owner = os.path.join(d, base.split("_")[0])
        if owner + ".h" in includes:
            return owner
    return stem

def fmt(where):
    return "layer %d %s" % where

errors, edges, files = [], {}, list(sources())
for rel in files:
    where = place(rel)
    if where is None:
        errors.append("%s:1: not in the layer map (scripts/check_layers.sh)" % rel)
        continue
    with open(os.path.join(root, rel), errors="replace") as fh:
        lines = fh.read().split("\n")
    incs = []
    for n, line in enumerate(lines, 1):
        m = inc_re.match(line)
        if not m:
            continue
        target = resolve(rel, m.group(1))
        if target is None:
            errors.append("%s:%d: includes %s, which resolves to no file" % (rel, n, m.group(1)))
            continue
        incs.append((n, m.group(1), target))
        there = place(target)
        if there is None:
            continue  # reported for the header itself
        if there[0] > where[0]:
            errors.append("%s:%d: includes %s (%s) from %s" % (rel, n, m.group(1), fmt(there), fmt(where)))
        elif there[0] == where[0] and there[1] != where[1]:
            errors.append("%s:%d: includes %s (%s) from %s: peers must not include each other"
                          % (rel, n, m.group(1), fmt(there), fmt(where)))
    mod = module(rel, {t for _, _, t in incs})
    for n, name, target in incs:
        tmod = module(target, set())
        if tmod != mod:
            edges.setdefault(mod, {}).setdefault(tmod, (rel, n, name))

# ---- include cycles between modules (depth-first search) ----------------
state, stack, seen_cycles = {}, [], set()
def visit(m):
    state[m] = 1
    stack.append(m)
    for t in sorted(edges.get(m, {})):
        if state.get(t) == 1:
            cyc = stack[stack.index(t):] + [t]
            key = frozenset(cyc)
            if key not in seen_cycles:
                seen_cycles.add(key)
                rel, n, name = edges[m][t]
                errors.append("%s:%d: includes %s: include cycle %s" % (rel, n, name, " -> ".join(cyc)))
        elif t not in state:
            visit(t)
    stack.pop()
    state[m] = 2
for m in sorted(edges):
    if m not in state:
        visit(m)

for e in errors:
    print(e)
if errors:
    print("layers: %d violation(s) in %d files" % (len(errors), len(files)), file=sys.stderr)
    sys.exit(1)
print("layers: %d files, ok" % len(files))
PY
