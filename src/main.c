/* main.c — rsmc: one command, subcommands gen, run, diff, ref, bench, help.
 * Help and --version are answered here, before any command parses its
 * arguments, so `rsmc CMD --help` works whatever else is on the line. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "help.h"
#include "util.h"

typedef int (*cmd_fn)(int argc, char **argv);

static cmd_fn find_cmd(const char *name)
{
    static const struct {
        const char *name;
        cmd_fn fn;
    } cmds[] = {{"gen", gen_main}, {"run", run_main}, {"diff", diff_main}, {"ref", ref_main}, {"bench", bench_main},
                 {"truth", truth_main}, {"tune", tune_main}, {"matrix", matrix_main}};
    for (size_t i = 0; i < RS_COUNT(cmds); i++)
        if (!strcmp(cmds[i].name, name))
            return cmds[i].fn;
    return NULL;
}

static int is_help(const char *s)
{
    return !strcmp(s, "-h") || !strcmp(s, "--help");
}

/* `rsmc help [CMD]`: exit 0, or 2 for a command that does not exist. */
static int help_main(int argc, char **argv)
{
    if (argc > 2) {
        rs_error("help: want at most one command, got '%s' and '%s'", argv[1], argv[2]);
        return RS_EXIT_BAD_INPUT;
    }
    if (rs_help_print(stdout, argc > 1 ? argv[1] : NULL) != RS_OK) {
        rs_error("help: unknown command '%s' (want gen, run, diff, ref, bench, truth, tune, matrix or scenes)", argv[1]);
        return RS_EXIT_BAD_INPUT;
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        rs_error("no command (want gen, run, diff, ref, bench, truth, tune, matrix or help; rsmc help lists their options)");
        return RS_EXIT_BAD_INPUT;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--version")) {
        rs_version_print(stdout);
        return 0;
    }
    if (is_help(cmd))
        return help_main(1, argv + 1);
    if (!strcmp(cmd, "help"))
        return help_main(argc - 1, argv + 1);
    cmd_fn fn = find_cmd(cmd);
    if (!fn) {
        rs_error("unknown command '%s' (want gen, run, diff, ref, bench, truth, tune, matrix or help)", cmd);
        return RS_EXIT_BAD_INPUT;
    }
    for (int i = 2; i < argc; i++)
        if (is_help(argv[i]))
            return help_main(2, argv);
    return fn(argc - 1, argv + 1);
}
