/* Writes the version-1 snapshot fixtures of tests/ref/snap_v1 with the core
 * as it was at format version 1 (built by gen_v1.sh from git history): one
 * small model per method, three categories on mostly disjoint words, and the
 * answers that core gave, one line per asked view:
 *   <n> <id>:<count>... -> <label of ranked[0]> <label of ranked[1]> ...
 * Usage: gen_v1 OUTDIR */
#include "hdp/hdp.h"

#include <stdio.h>
#include <stdlib.h>

#define V 12u
static const char *const labels[3] = {"mug", "bowl", "plate"};
static const char *const names[] = {"local_hdp", "local_lda", "shared_lda", "shared_hdp", "bow"};
static const hdp_method methods[] = {HDP_METHOD_LOCAL_HDP, HDP_METHOD_LOCAL_LDA, HDP_METHOD_SHARED_LDA,
                                     HDP_METHOD_SHARED_HDP, HDP_METHOD_BOW};

/* View j of category c: words 4c..4c+3 heavy, one shared word light. */
static void view_of(uint32_t c, uint32_t j, uint32_t *ids, hdp_real *counts, uint32_t *n)
{
    *n = 0;
    for (uint32_t w = 0; w < 4; w++) {
        ids[*n] = 4 * c + w;
        counts[(*n)++] = (hdp_real)(1 + (w + j + c) % 4);
    }
    ids[*n] = (4 * c + 5 + j) % V;
    counts[(*n)++] = 1;
}

static int one(const char *dir, size_t k)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.method = methods[k];
    cfg.max_categories = 4;
    cfg.max_topics = 4;
    cfg.max_view_topics = 2;
    cfg.vocab_size = V;
    cfg.max_view_words = V;
    cfg.max_stored_views = 3;
    cfg.max_view_tokens = 64;
    cfg.seed = 7;
    const size_t bytes = hdp_arena_bytes(&cfg);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m;
    if (!arena || hdp_init(&cfg, arena, bytes, &m) != HDP_OK)
        return 1;
    uint32_t ids[V], n, ranked[4];
    hdp_real counts[V], scores[4];
    for (uint32_t j = 0; j < 4; j++)
        for (uint32_t c = 0; c < 3; c++) {
            view_of(c, j, ids, counts, &n);
            const hdp_bow v = {ids, counts, n};
            if (hdp_teach(m, labels[c], &v) != HDP_OK)
                return 1;
        }
    char path[512];
    static unsigned char snap[1 << 16];
    size_t len;
    if (hdp_encode(m, snap, sizeof snap, &len) != HDP_OK)
        return 1;
    snprintf(path, sizeof path, "%s/%s.hdps", dir, names[k]);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(snap, 1, len, f) != len || fclose(f))
        return 1;
    snprintf(path, sizeof path, "%s/%s.answers", dir, names[k]);
    f = fopen(path, "w");
    for (uint32_t c = 0; f && c < 3; c++) {
        view_of(c, 5, ids, counts, &n);
        const hdp_bow v = {ids, counts, n};
        hdp_answer a = {ranked, scores, 4, 0, 0};
        if (hdp_ask(m, &v, &a) != HDP_OK)
            return 1;
        fprintf(f, "%u", n);
        for (uint32_t i = 0; i < n; i++)
            fprintf(f, " %u:%g", ids[i], (double)counts[i]);
        fprintf(f, " ->");
        for (uint32_t i = 0; i < a.n; i++)
            fprintf(f, " %s", labels[a.ranked[i]]);
        fprintf(f, "\n");
    }
    free(arena);
    return !f || fclose(f);
}

int main(int argc, char **argv)
{
    if (argc != 2)
        return 2;
    for (size_t k = 0; k < sizeof methods / sizeof methods[0]; k++)
        if (one(argv[1], k)) {
            fprintf(stderr, "gen_v1: %s failed\n", names[k]);
            return 1;
        }
    return 0;
}
