/* report.h — renders a diff result (diffcore.h) filled by `rsmc diff`
 * (src/diff.c) or `rsmc ref` (src/ref.c): the text table, one JSON object per
 * row and the HTML page. Passes appear in the order of the rows. It only
 * reads the result: the commands call it, never the other way round. */
#ifndef RSMC_REPORT_H
#define RSMC_REPORT_H

#include <stdio.h>

#include <cjson/cJSON.h>

#include "diffcore.h"

/* The compact text table (one line per row). */
void rs_diff_print_table(FILE *f, const rs_diff_result *r);
/* One row as a JSON object (non-finite numbers as null); the caller owns it. */
cJSON *rs_diff_row_json(const rs_diff_row *row, int same);
/* Writes a self-contained HTML page (inline CSS, images by relative path)
 * atomically to PATH. RS_OK or RS_ERR (message printed). */
int rs_report_write_html(const char *path, const rs_diff_result *r);

#endif
