#!/usr/bin/env bash
# CLI tests of `rsmc run` on the OpenGL backends (gl, gl-spirv): the run
# folder, --frames, and bad inputs. The semantic checks (what the passes
# compute) are in tests/test_run_gl.c.
. "$(dirname "$0")/../lib.sh"
. "$(dirname "$0")/run_common.sh"
run_common_setup || exit 1
for be in gl gl-spirv; do
    run_common_outputs "$be"
    run_common_bad_inputs "$be"
done
run_common_frames gl
