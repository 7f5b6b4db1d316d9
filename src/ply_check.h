/* ply_check.h — a strict pre-pass over a PLY file, before assimp reads it.
 * assimp crashed on PLY headers it half understood (tests/fuzz/crashes/:
 * a NUL byte, "plY", no end_header, "property$x list ...") and read past
 * the end of truncated binary bodies, so the whole file is checked here,
 * in the parent process (the importer itself runs in a child, scene.h):
 *
 * Header (ASCII, printable bytes and tabs only, LF or CR LF line ends):
 *   ply                                   the first line, exactly
 *   format ascii|binary_little_endian|binary_big_endian 1.0
 *                                         once, before the first element
 *   comment ... | obj_info ...            anything
 *   element NAME COUNT                    COUNT decimal, at most 2^32 - 1;
 *                                         names unique
 *   property TYPE NAME                    TYPE char uchar short ushort int
 *   property list CTYPE TYPE NAME         uint float double or int8 uint8
 *                                         int16 uint16 int32 uint32 float32
 *                                         float64; CTYPE an integer type;
 *                                         names unique in their element
 *   end_header
 * An element with instances has at least one property.
 *
 * Body: every instance of every element, in order. Binary: each value
 * inside the file (so each COUNT is held against the file's size), list
 * counts >= 0. ASCII: one line per instance holding exactly its values,
 * integers for integer types (in the type's range), finite decimal numbers
 * for float types, list counts >= 0. Both: each index of a face's
 * vertex_indices (or vertex_index) list is >= 0 and below the vertex
 * count. What follows the last instance is not read. */
#ifndef RSMC_PLY_CHECK_H
#define RSMC_PLY_CHECK_H

#include <stddef.h>

/* Checks DATA (LEN bytes) of the PLY file NAME. RS_OK, or RS_ERR after one
 * error line "NAME[:LINE]: cannot load: PLY...: reason". */
int rs_ply_check_data(const char *name, const unsigned char *data, size_t len);

#endif
