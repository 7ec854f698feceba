/* No heap after init: the allocation functions are interposed and counted
 * while teach, ask, correct, encode and decode run (and Local-HDP's unknown
 * score and fused ask, and the fleet's export, import, undo, rename and
 * forget where the method has them). */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "hdp/fuse.h"
#include "hdp/hdp.h"
#include "hdp/openset.h"
#include "support/heapcount.h"
#include "support/synth.h"

static synth_view view;

static void counter_counts_calls(void)
{
    heapcount_on = 1;
    heapcount_calls = 0;
    void *volatile p = malloc(16);
    free(p);
    heapcount_on = 0;
    CHECK_MSG(heapcount_calls == 2, "the counter saw %lu of 2 calls", heapcount_calls);
}

/* copy (m decoded) learns a view more of label and sends it to m as a blob,
 * which merges it; copy then undoes, renames and forgets the label. */
static int fleet_calls(hdp_model *m, hdp_model *copy, const char *label, synth_world *w, const synth_shape *shape)
{
    static unsigned char blob[1 << 20];
    size_t n = 0;
    hdp_import_report rep;
    heapcount_on = 0;
    synth_draw_view(w, shape, 250, hdp_model_config(m)->max_view_words, &view);
    heapcount_on = 1;
    const hdp_bow bow = synth_bow(&view);
    int ok = hdp_teach(copy, label, &bow) == HDP_OK;
    ok &= hdp_category_export(copy, label, blob, sizeof blob, &n) == HDP_OK;
    ok &= hdp_category_import(m, blob, n, &rep) == HDP_OK && rep.action == HDP_IMPORT_MERGED;
    ok &= hdp_category_undo(copy, label) == HDP_OK;
    ok &= hdp_category_rename(copy, label, "renamed") == HDP_OK && hdp_category_forget(copy, "renamed") == HDP_OK;
    return ok;
}

static void no_heap_in(hdp_method method)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.max_categories = 8;
    cfg.method = method;
    cfg.max_topics = method == HDP_METHOD_LOCAL_HDP || method == HDP_METHOD_SHARED_HDP ? 100 : 20;
    const size_t bytes = hdp_arena_bytes(&cfg);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + 63) / 64 * 64);
    hdp_model *m = NULL, *copy = NULL;
    void *arena2 = aligned_alloc(HDP_ARENA_ALIGN, (bytes + 63) / 64 * 64);
    CHECK(arena && arena2 && hdp_init(&cfg, arena, bytes, &m) == HDP_OK && hdp_init(&cfg, arena2, bytes, &copy) == HDP_OK);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 20, 0.1, 0, 5) == 0);
    synth_shape shapes[8];
    for (int i = 0; i < 8; i++)
        shapes[i] = synth_random_shape(&w, 2);
    static unsigned char snap[4 << 20];
    uint32_t ranked[8];
    hdp_real scores[8];
    size_t n = 0;
    int ok = 1;
    heapcount_calls = 0;
    for (int round = 0; round < 4; round++)
        for (int i = 0; i < 8; i++) {
            char label[8] = {'c', (char)('0' + i), 0};
            synth_draw_view(&w, &shapes[i], 250, cfg.max_view_words, &view);
            const hdp_bow bow = synth_bow(&view);
            hdp_answer ans = {ranked, scores, 8, 0, 0};
            heapcount_on = 1;
            ok &= hdp_teach(m, label, &bow) == HDP_OK;
            ok &= hdp_ask(m, &bow, &ans) == HDP_OK;
            hdp_real u;
            const hdp_bow twice[2] = {bow, bow};
            if (method == HDP_METHOD_LOCAL_HDP)
                ok &= hdp_unknown_score(m, ans.best, ans.scores[0], &u) == HDP_OK &&
                      hdp_ask_fused(m, twice, 2, &ans) == HDP_OK;
            ok &= hdp_correct(m, label, &bow) == HDP_OK;
            ok &= hdp_encode(m, snap, sizeof snap, &n) == HDP_OK;
            ok &= hdp_decode(copy, snap, n) == HDP_OK;
            if (method != HDP_METHOD_SHARED_LDA && method != HDP_METHOD_SHARED_HDP)
                ok &= fleet_calls(m, copy, label, &w, &shapes[i]);
            heapcount_on = 0;
        }
    CHECK_MSG(ok, "method %d: a call failed", (int)method);
    CHECK_MSG(heapcount_calls == 0, "method %d: %lu heap calls during inference", (int)method, heapcount_calls);
    synth_world_free(&w);
    free(arena);
    free(arena2);
}

static void no_heap_during_inference_and_snapshots(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        no_heap_in((hdp_method)method);
        if (check_failed_)
            return;
    }
}

int main(void)
{
    RUN(counter_counts_calls);
    RUN(no_heap_during_inference_and_snapshots);
    CHECK_EXIT();
}
