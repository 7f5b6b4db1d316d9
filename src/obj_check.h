/* obj_check.h — a strict pre-pass over the text of an OBJ file, before
 * assimp reads it. assimp accepts malformed lines without a word (a `v`
 * line with two numbers, cut off by a truncated download, gets whatever
 * coordinate was left in its buffer; a face index beyond the vertices is
 * found only after the whole import), so the lines that carry geometry are
 * checked here, in one pass:
 *   v   3 to 7 numbers (x y z [w] or x y z r g b [a]: assimp's colours)
 *   vt  1 to 3 numbers;  vn exactly 3 numbers
 *   f   3 or more vertices; l 2 or more; p 1 or more
 *   each vertex v, v/vt, v//vn or v/vt/vn: integers, not 0, a positive
 *   index at most the count of its kind so far, a negative (relative) one
 *   at most that count back.
 * Numbers are finite decimal numbers (no nan, no inf). usemtl and mtllib
 * name something; the other statements of the format (o, g, s, mg, the
 * free-form ones, comments) pass unread; any other word is refused, as are
 * control bytes (an OBJ file is text: a NUL or ESC is a damaged file).
 * CR LF line ends are fine. */
#ifndef RSMC_OBJ_CHECK_H
#define RSMC_OBJ_CHECK_H

#include <stddef.h>

/* Checks TEXT (LEN bytes, need not be NUL-terminated) of the OBJ file NAME.
 * RS_OK, or RS_ERR after one error line
 * "NAME:LINE: cannot load: STATEMENT: reason" (the statement as written,
 * cut at 80 characters). */
int rs_obj_check_text(const char *name, const char *text, size_t len);

/* The same, and that the file has a face: "NAME: no triangles (the file
 * has no f statement)" otherwise. What the model loader runs. */
int rs_obj_check_model(const char *name, const char *text, size_t len);

#endif
