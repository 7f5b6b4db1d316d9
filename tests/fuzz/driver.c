/* driver.c — a main() for the libFuzzer targets outside libFuzzer: feeds
 * each file named on the command line to LLVMFuzzerTestOneInput once, so
 * `make test` replays the seed corpora and every saved crash as regression
 * tests with the ordinary (or ASan) build.
 *
 *   replay/TARGET FILE...          every input must not crash
 *   replay/TARGET --seeds FILE...  every input must also load: the target
 *                                  calls fuzz_accept() (fuzz_common.h) when
 *                                  its parser accepted the input; a seed
 *                                  that is rejected explores nothing past
 *                                  the first check, so it fails (exit 1). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* the strong definition of the weak flag in fuzz_common.h */
int fuzz_accepted;

int main(int argc, char **argv)
{
    int seeds = 0, fail = 0, first = 1;
    if (argc > 1 && !strcmp(argv[1], "--seeds")) {
        seeds = 1;
        first = 2;
    }
    for (int i = first; i < argc; i++) {
        size_t n = 0;
        char *d = rs_read_file(argv[i], &n);
        if (!d)
            return 2;
        fuzz_accepted = 0;
        LLVMFuzzerTestOneInput((const uint8_t *)d, n);
        free(d);
        if (seeds && !fuzz_accepted) {
            printf("not ok - %s: the target rejected this seed (it tests nothing)\n", argv[i]);
            fail = 1;
        } else {
            printf("ok - %s\n", argv[i]);
        }
    }
    return fail;
}
