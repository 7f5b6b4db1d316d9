/* util.h — shared helpers: error reporting, files, staged output folders,
 * hashing, half floats, round-trip float formatting.
 *
 * Error convention (whole project): a function that fails on bad input prints
 * exactly ONE line through rs_error() naming file[:line], key and value, and
 * returns RS_ERR (an rs_result). Callers do not print again; they return
 * RS_ERR upward and main() exits with status 2 (RS_EXIT_BAD_INPUT). */
#ifndef RSMC_UTIL_H
#define RSMC_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* The results of a fallible function: one list gives the enum and the names
 * (sokol's _SG_LOG_ITEMS). RS_OK must stay first (value 0): callers test
 * `!= RS_OK` and zeroed structs start out RS_OK. */
#define RS_RESULT_LIST(X)                                                                                    \
    X(RS_OK, "ok")                                                                                           \
    X(RS_ERR, "error")

#define RS_RESULT_ENUM_(id, name) id,
typedef enum rs_result { RS_RESULT_LIST(RS_RESULT_ENUM_) RS_RESULT_COUNT } rs_result;
#undef RS_RESULT_ENUM_
/* "ok", "error"; "?" for a value outside the list. */
const char *rs_result_name(rs_result r);

/* Process exit status (not an rs_result): main() maps RS_ERR to this. */
#define RS_EXIT_BAD_INPUT 2
#define RS_PRINTF(a, b) __attribute__((format(printf, a, b)))
#define RS_COUNT(a) (sizeof(a) / sizeof((a)[0]))
#define RS_VERSION "0.3.0"

/* Prints "rsmc: <msg>\n" to stderr. Only the first call per process prints
 * unless rs_error_reset() is called (one line per failure). Thread-safe: when
 * worker threads (gen --sweep) fail at once, exactly one line is printed and
 * the count includes every call. */
void rs_error(const char *fmt, ...) RS_PRINTF(1, 2);
void rs_error_reset(void);
int rs_error_count(void);
/* Prints "rsmc: warning: <msg>\n" to stderr (not limited; each line whole,
 * even from several threads). */
void rs_warn(const char *fmt, ...) RS_PRINTF(1, 2);
/* Prints "rsmc: <msg>\n" to stderr when RSMC_VERBOSE is set. */
void rs_log(const char *fmt, ...) RS_PRINTF(1, 2);

/* Allocation that aborts on out-of-memory (programmer/system error). */
void *rs_malloc(size_t n);
void *rs_calloc(size_t n, size_t size);
void *rs_realloc(void *p, size_t n);
char *rs_strdup(const char *s);
/* snprintf into a malloc'd string. */
char *rs_sprintf(const char *fmt, ...) RS_PRINTF(1, 2);

/* Reads a whole file; NUL-terminates (len excludes the NUL). Returns NULL
 * and prints "PATH: cannot read: strerror" on failure. */
char *rs_read_file(const char *path, size_t *len);
/* Same, but prints nothing on failure. */
char *rs_read_file_quiet(const char *path, size_t *len);
/* Writes PATH.tmp-PID then renames onto PATH. Prints an error and returns
 * RS_ERR on failure. */
rs_result rs_write_file_atomic(const char *path, const void *data, size_t len);
/* The same without a message (errno tells why): for best-effort caches. */
rs_result rs_write_file_atomic_quiet(const char *path, const void *data, size_t len);
/* cJSON_Print(J) and a final newline, malloc'd: the form of every JSON file
 * rsmc writes. */
struct cJSON;
char *rs_json_text(const struct cJSON *j);
/* Writes rs_json_text(J) to PATH with rs_write_file_atomic. */
rs_result rs_write_json(const char *path, const struct cJSON *j);
/* mkdir -p; prints an error naming the folder and returns RS_ERR on failure. */
rs_result rs_mkdir_p(const char *path);
/* rm -rf (silent; RS_OK if the path is gone afterwards, else RS_ERR). */
rs_result rs_remove_tree(const char *path);
int rs_file_exists(const char *path);
int rs_is_dir(const char *path);
/* Joins with '/', malloc'd. */
char *rs_path_join(const char *a, const char *b);
/* Directory part of PATH ("." if none), malloc'd. */
char *rs_dirname(const char *path);
/* Pointer to the last path component inside PATH. */
const char *rs_basename(const char *path);
/* Lowercased extension without the dot, into buf ("" if none). */
void rs_extension(const char *path, char *buf, size_t cap);

/* Staged output folder: everything is written into a temporary sibling
 * folder, which replaces FINAL only on commit. Interrupting the process
 * (SIGINT/SIGTERM) removes the temporary folder. One stage at a time. */
typedef struct rs_stage {
    char *final_dir; /* the folder the user named */
    char *tmp_dir;   /* where to write now */
} rs_stage;
/* rs_stage_begin first removes the stale staging folders of FINAL (see
 * rs_stage_sweep), then creates FINAL.tmp-PID holding the marker. */
rs_result rs_stage_begin(rs_stage *st, const char *final_dir); /* RS_ERR: printed */
rs_result rs_stage_commit(rs_stage *st); /* renames tmp onto final, frees; RS_ERR: printed */
void rs_stage_abort(rs_stage *st);       /* removes tmp, frees */
/* The marker file in every staging folder rsmc makes (FINAL.tmp-PID, the
 * FINAL.old-PID a commit moves aside, gen's cache entries being written):
 * one line "rsmc-staging PID HOST". Commit removes it before the rename,
 * so no output keeps it. */
#define RS_STAGE_MARKER ".rsmc-staging"
/* Writes DIR/RS_STAGE_MARKER naming this process (silent; RS_ERR with errno). */
rs_result rs_stage_mark(const char *dir);
/* Removes the staging folders left in PARENT by processes that are gone (a
 * SIGKILL, a crash): folders named BASE.tmp-* or BASE.old-* (BASE NULL: any
 * NAME.tmp-*) that carry the marker of a process of this host that no longer
 * exists (kill(PID, 0) fails with ESRCH). A folder without the marker, of a
 * live process or of another host is never touched. Silent; returns how
 * many it removed. */
int rs_stage_sweep(const char *parent, const char *base);

/* 64-bit content hash (XXH3-64) and its 16-digit lowercase hex form. */
uint64_t rs_hash64(const void *data, size_t len, uint64_t seed);
void rs_hex64(uint64_t h, char out[17]);
/* Incremental hashing (XXH3-64 streaming). */
typedef struct rs_hasher rs_hasher;
rs_hasher *rs_hasher_create(void);
void rs_hasher_update(rs_hasher *h, const void *data, size_t len);
uint64_t rs_hasher_digest(const rs_hasher *h);
void rs_hasher_destroy(rs_hasher *h);

/* Monotonic wall clock in seconds. */
double rs_now(void);

/* IEEE half <-> float (round to nearest even). */
float rs_half_to_float(uint16_t h);
uint16_t rs_float_to_half(float f);

/* Shortest text that parses back (strtof) to exactly F, always with a '.'
 * or an exponent so GLSL reads it as a float literal ("1.0", "0.1", "1e-05").
 * Non-finite values assert. Returns buf. */
char *rs_fmt_float(char buf[32], float f);
/* The float whose rs_fmt_float text parses (as a double, the way cJSON reads
 * numbers) to D: the float that was written, even where (float)D would round
 * twice. Beyond the float range: +-infinity. */
float rs_float_from_text_double(double d);

/* Strict number parsing of a whole token (leading/trailing blanks allowed).
 * RS_OK and *OUT set on success; RS_ERR (nothing printed, *OUT untouched) if
 * not a finite number / not an integer / out of the type's range. */
rs_result rs_parse_double(const char *s, double *out);
rs_result rs_parse_long(const char *s, long *out);
/* Whether the blank-separated word list LIST holds the word W. */
int rs_has_word(const char *list, const char *w);
/* Splits BUF in place at any of the characters in SEP into at most MAX
 * words (pointers into BUF); returns their count, or MAX + 1 when there
 * are more (thread-safe: strtok_r). */
int rs_split_words(char *buf, const char *sep, char **words, int max);

/* Dynamic string buffer. */
typedef struct rs_buf {
    char *data;
    size_t len, cap;
} rs_buf;
void rs_buf_append(rs_buf *b, const char *s, size_t n);
void rs_buf_puts(rs_buf *b, const char *s);
void rs_buf_printf(rs_buf *b, const char *fmt, ...) RS_PRINTF(2, 3);
void rs_buf_free(rs_buf *b);
/* Appends S to B with < > & " escaped for HTML and XML text and attributes;
 * with DROP_CONTROLS, control characters but tab are left out (XML 1.0
 * forbids most of them). */
void rs_buf_put_escaped(rs_buf *b, const char *s, int drop_controls);

#endif
