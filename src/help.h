/* help.h — the one place that describes rsmc's command line: each command's
 * synopsis and option table, printed by `rsmc help [CMD]`, `rsmc CMD --help`
 * and quoted by the parsers' usage errors; and `rsmc --version`.
 * docs/rsmc.1 says the same (tests/cli/help.sh checks that every option
 * listed here is in the man page and is accepted by its parser). */
#ifndef RSMC_HELP_H
#define RSMC_HELP_H

#include <stdio.h>

#include "util.h"

/* One option of a command: FLAG as typed with its value's name ("-o DIR",
 * "--quick"), what it does, and its default ("required" for a mandatory one). */
typedef struct rs_help_opt {
    const char *flag;
    const char *text;
    const char *def;
} rs_help_opt;

/* The compact synopsis of CMD ("rsmc gen [VARIANT.ini] ... -o DIR"), one line
 * without newline, for usage errors; NULL for an unknown command. */
const char *rs_help_synopsis(const char *cmd);

/* CMD's option table into *OPTS (static storage); its length, 0 for an
 * unknown command. */
int rs_help_options(const char *cmd, const rs_help_opt **opts);

/* Prints the help of CMD (NULL: the top level: commands, environment, exit
 * status; "scenes": the bundled scene names and files) to F. RS_ERR,
 * printing nothing, when CMD is neither. */
rs_result rs_help_print(FILE *f, const char *cmd);

/* Prints "rsmc VERSION" and then, one per line, the versions of the
 * libraries that decide what rsmc writes: glslang (compiled with), SPIRV-Tools,
 * assimp, OpenEXR and libpng (as linked). */
void rs_version_print(FILE *f);

#endif
