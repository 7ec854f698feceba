/* Bags of words from files.
 *  - one view: "id:count id:count ..." tokens, '#' starts a comment;
 *  - a dataset: the TSV of tools/dataset's hdp-bow (docs/features.md): a
 *    "# hdp-bow 1" line, a header "view_id class instance keypoints words",
 *    then one view a row; the class is the label. */
#ifndef TP_BOWFILE_H
#define TP_BOWFILE_H

#include <stddef.h>
#include <stdint.h>

#include "protocol.h"

/* Parses tokens into ids/counts (cap entries); 0, or -1 with err filled. */
int tp_parse_words(const char *text, uint32_t *ids, hdp_real *counts, uint32_t cap, uint32_t *n,
                   char *err, size_t err_bytes);
/* Reads a one-view file. */
int tp_read_view(const char *path, uint32_t *ids, hdp_real *counts, uint32_t cap, uint32_t *n,
                 char *err, size_t err_bytes);

/* A dataset read from a TSV, grouped by class in order of first appearance. */
typedef struct tp_owned_dataset {
    tp_dataset data;
    tp_category *categories;
    hdp_bow *views;          /* all views, category by category */
    char **instances;        /* [views] each view's instance column ("" when empty) */
    uint32_t *ids;           /* all words */
    hdp_real *counts;
} tp_owned_dataset;

int tp_read_dataset(const char *path, tp_owned_dataset *out, char *err, size_t err_bytes);
void tp_free_dataset(tp_owned_dataset *d);

#endif
