/* gltf_check.h — a strict pre-pass over a glTF 2.0 file (.gltf JSON or
 * .glb), before assimp reads it: the references and byte ranges assimp
 * follows without looking, checked in the parent process with cJSON (the
 * importer itself runs in a child, scene.h). What is checked:
 *
 *   .glb   header "glTF", version 2, length within the file; a JSON chunk
 *          first, an optional BIN chunk, each inside the file
 *   JSON   valid, one object (trailing blanks only); asset.version "2.x"
 *          (a "1.x" file goes to assimp's glTF 1 reader unchecked)
 *   buffers      byteLength an integer >= 1, held by the data: a base64
 *                data URI (valid base64), a file beside the model (its
 *                size), or, without uri, the .glb BIN chunk
 *   bufferViews  buffer a valid index; byteOffset + byteLength inside the
 *                buffer; byteStride 4..252
 *   accessors    componentType, type and count >= 1 valid; every element
 *                (byteOffset, stride, element size) inside its bufferView;
 *                sparse indices and values likewise
 *   meshes       primitives with a POSITION attribute; every attribute and
 *                morph target a valid accessor of POSITION's count; indices
 *                an unsigned SCALAR accessor whose values (when its buffer
 *                is at hand) are below that count; mode 0..6; material a
 *                valid index
 *   materials    the texture indices they name; textures' source and
 *                sampler; images' bufferView
 *   nodes        mesh, skin, camera and children valid; every node a child
 *                of at most one parent and never its own ancestor
 *   scenes, scene, skins, animations: the indices they name
 * Counts and offsets are integers in 0..2^32 - 1. Unknown properties and
 * extensions pass unread. */
#ifndef RSMC_GLTF_CHECK_H
#define RSMC_GLTF_CHECK_H

#include <stddef.h>

/* Checks DATA (LEN bytes) of the glTF file NAME (external buffers are
 * looked up beside NAME). RS_OK, or RS_ERR after one error line
 * "NAME: cannot load: glTF: key=value: reason". */
int rs_gltf_check_data(const char *name, const unsigned char *data, size_t len);

#endif
