/* test_run_gl.c — `rsmc run` on the OpenGL backends: GLSL (gl) and GL
 * SPIR-V (gl-spirv), the semantic suite of tests/tools/run_suite.h. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "tools/run_suite.h"

int main(void)
{
    const struct CMUnitTest tests[] = {RC_SUITE("gl"), RC_SUITE("gl-spirv")};
    return cmocka_run_group_tests_name("run_gl", tests, rc_suite_setup, rc_suite_teardown);
}
