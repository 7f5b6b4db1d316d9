/* paths.h — where rsmc's own data lives: the templates and the bundled
 * scenes, found from the executable's location so that an installed rsmc
 * (PREFIX/bin/rsmc with PREFIX/share/rsmc/...) and one in the build tree
 * (build/rsmc next to templates/ and scenes/) both work from any folder.
 *
 * Lookup of a data folder NAME ("templates" or "scenes"), first match wins:
 *   1. <exe folder>/../share/rsmc/NAME   (make install)
 *   2. <exe folder>/../NAME              (the build tree: build/rsmc)
 *   3. ./NAME                            (the current folder)
 * RSMC_TEMPLATES, when set, overrides the templates folder (gen/gen.c). */
#ifndef RSMC_PATHS_H
#define RSMC_PATHS_H

#include "util.h"

/* The folder NAME by the lookup above, holding the file PROBE (e.g.
 * "common.glsl"), malloc'd; NULL (nothing printed) when none holds it. */
char *rs_data_dir(const char *name, const char *probe);

/* Resolves the scene argument ARG of `rsmc run` (and bench) to a path into
 * *PATH (malloc'd, caller frees):
 *   - ARG names an existing file: ARG itself (a path that exists wins);
 *   - else ARG relative to the bundled scenes folder, if that file exists
 *     ("cornell-box/cornell.ini", "bunny.ini");
 *   - else a bundled scene name: NAME.ini in the scenes folder or in one of
 *     its subfolders ("cornell" -> cornell-box/cornell.ini, "bunny");
 *   - else, when ARG looks like a path (has a '/' or a '.'), ARG unchanged:
 *     the scene loader then names the file it cannot read.
 * A bare name that is none of these prints one line listing the bundled
 * names and returns RS_ERR. */
rs_result rs_scene_find(const char *arg, char **path);

/* The bundled scene names, sorted and comma-separated, malloc'd ("" when
 * there is no scenes folder): RS_SCENES_LOADABLE those whose model file is
 * there (the bundled Cornell box always is), RS_SCENES_MISSING the others
 * (their models are not installed: RSMC_SCENES=DIR names their folder). */
enum { RS_SCENES_LOADABLE, RS_SCENES_MISSING };
char *rs_scene_names(int which);

/* The model file that scene INI INI_PATH names with WRITTEN (its [model]
 * path as written), malloc'd: relative to the INI's folder, or, for
 * "$RSMC_SCENES/REST", REST in $RSMC_SCENES, or when that is unset or empty
 * in the first existing of <INI folder>/../shared/scenes,
 * ../../shared/scenes, ../../../shared/scenes (else the second). */
char *rs_scene_model_path(const char *ini_path, const char *written);
/* The model file of scene INI INI ([model] path, resolved as above),
 * malloc'd; NULL when the file cannot be read or names none. Silent: a
 * line scan with the rules of src/ini_file.h (the scene loader reports
 * what is wrong with a file). */
char *rs_scene_ini_model(const char *ini);

#endif
