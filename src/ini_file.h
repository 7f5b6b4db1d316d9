/* ini_file.h — INI files through inih, with the line number of every key.
 *
 * Debian's inih is built without INI_HANDLER_LINENO, so the reader counts
 * lines itself. Leading blanks are dropped, so an indented key is a key and
 * never inih's continuation of the previous value. Comments start with ';'
 * or '#' at the start of a line, or with " ;" after a value.
 *
 * Errors are one line, reported in file order (the first one wins):
 *   FILE: cannot read: REASON
 *   FILE:LINE: line longer than N characters (inih's line buffer)
 *   FILE:LINE: 'TEXT': cannot parse line (want [section] or key = value)
 *   whatever the handler wrote into ERR (it names FILE:LINE, key and value)
 */
#ifndef RSMC_INI_FILE_H
#define RSMC_INI_FILE_H

#include <stddef.h>

/* Called for every `key = value` (SECTION "" before the first header) and,
 * with KEY NULL, for every `[section]` header line. Returns RS_OK, or
 * RS_ERR after writing one message (without a newline) into ERR. */
typedef int (*rs_ini_handler)(void *user, const char *section, const char *key, const char *value, int line,
                              char *err, size_t cap);

/* Parses PATH. RS_OK, or RS_ERR with one message printed through rs_error. */
int rs_ini_load(const char *path, rs_ini_handler handler, void *user);

#endif
