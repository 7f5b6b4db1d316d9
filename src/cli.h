/* cli.h — subcommand entry points; each returns the process exit status
 * (0 ok, 1 "differs" for diff/ref, 2 bad input or error). */
#ifndef RSMC_CLI_H
#define RSMC_CLI_H

int gen_main(int argc, char **argv);   /* gen/gen.c */
int run_main(int argc, char **argv);   /* runtime/run.c */
int diff_main(int argc, char **argv);  /* src/diff.c */
int ref_main(int argc, char **argv);   /* src/ref.c */
int bench_main(int argc, char **argv); /* src/bench.c */
int truth_main(int argc, char **argv); /* src/truth_run.c */
int tune_main(int argc, char **argv);  /* src/tune.c */

int matrix_main(int argc, char **argv); /* src/matrix.c */

#endif
