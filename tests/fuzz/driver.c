/* driver.c — a main() for the libFuzzer targets outside libFuzzer: feeds
 * each file named on the command line to LLVMFuzzerTestOneInput once, so
 * `make test` replays the seed corpora and every saved crash as regression
 * tests with the ordinary (or ASan) build. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        size_t n = 0;
        char *d = rs_read_file(argv[i], &n);
        if (!d)
            return 2;
        LLVMFuzzerTestOneInput((const uint8_t *)d, n);
        free(d);
        printf("ok - %s\n", argv[i]);
    }
    return 0;
}
