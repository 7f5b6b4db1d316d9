/* main.c — rsmc: one command, subcommands gen, run, diff, ref, bench. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "util.h"

static void usage(FILE *f)
{
    fputs("usage: rsmc gen   [VARIANT.ini] [--preset seed] [--set key=value]... [--mode baked|dynamic]\n"
          "                  [--glsl 450|410] [-O] [--cache DIR | --no-cache] [--sweep key=v1,v2,...]... -o "
          "DIR\n"
          "       rsmc gen   --poisson N [--seed S]\n"
          "       rsmc run   --shaders DIR --backend gl|vk|gl-spirv SCENE.ini|MODEL [-W w -H h]\n"
          "                  [--frames N] [--validate] [--inputs-from RUN] -o DIR\n"
          "       rsmc diff  RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same]\n"
          "       rsmc ref   RUN [-o DIR] [--full | --samples N] [--seed S] [--tolerances FILE.ini]\n"
          "       rsmc bench [--quick] [-o DIR]\n"
          "       rsmc --version\n",
          f);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return RS_EXIT_BAD_INPUT;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "gen"))
        return gen_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "run"))
        return run_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "diff"))
        return diff_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "ref"))
        return ref_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "bench"))
        return bench_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "matrix"))
        return matrix_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "--version")) {
        printf("rsmc %s\n", RS_VERSION);
        return 0;
    }
    if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) {
        usage(stdout);
        return 0;
    }
    rs_error("unknown command '%s' (want gen, run, diff, ref or bench)", cmd);
    usage(stderr);
    return RS_EXIT_BAD_INPUT;
}
