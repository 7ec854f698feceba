/* What a category blob costs at the core's defaults (V = 90, K = 100, 50
 * stored views): two models each teach "mug" 50 synthetic views of 250
 * tokens (full rings); then, 3 times, B's blob is exported, imported into an
 * empty model (a new label) and into A (a merge). Prints one JSON object:
 * the blob's bytes and the median thread CPU time of each step. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "hdp/hdp.h"
#include "support/synth.h"

#define RUNS 3

static double cpu_us(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec * 1e6 + (double)t.tv_nsec / 1e3;
}

static hdp_model *model(const hdp_config *c, void **arena)
{
    const size_t n = hdp_arena_bytes(c);
    hdp_model *m = NULL;
    *arena = aligned_alloc(HDP_ARENA_ALIGN, (n + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    if (!*arena || hdp_init(c, *arena, n, &m) != HDP_OK)
        exit(1);
    return m;
}

static double median3(double *x)
{
    for (int i = 0; i < RUNS; i++)
        for (int j = i + 1; j < RUNS; j++)
            if (x[j] < x[i]) {
                const double t = x[i];
                x[i] = x[j];
                x[j] = t;
            }
    return x[RUNS / 2];
}

static synth_view view;
static uint8_t blob[1 << 20], snap[1 << 22];

int main(void)
{
    hdp_config c;
    hdp_config_default(&c);
    void *arena_a, *arena_b;
    hdp_model *a = model(&c, &arena_a), *b = model(&c, &arena_b);
    synth_world w;
    if (synth_world_init(&w, c.vocab_size, 20, 0.1, 0, 5) != 0)
        return 1;
    const synth_shape sa = synth_random_shape(&w, 2), sb = synth_random_shape(&w, 2);
    for (uint32_t i = 0; i < c.max_stored_views; i++) {
        synth_draw_view(&w, &sa, 250, c.max_view_words, &view);
        hdp_bow v = synth_bow(&view);
        int ok = hdp_teach(a, "mug", &v) == HDP_OK;
        synth_draw_view(&w, &sb, 250, c.max_view_words, &view);
        v = synth_bow(&view);
        if (!ok || hdp_teach(b, "mug", &v) != HDP_OK)
            return 1;
    }
    size_t bn = 0, sn = 0;
    if (hdp_encode(a, snap, sizeof snap, &sn) != HDP_OK)
        return 1;
    double export_us[RUNS], add_us[RUNS], merge_us[RUNS];
    for (int r = 0; r < RUNS; r++) {
        void *arena_e;
        hdp_model *empty = model(&c, &arena_e);
        hdp_import_report rep;
        const double t0 = cpu_us();
        int ok = hdp_category_export(b, "mug", blob, sizeof blob, &bn) == HDP_OK;
        const double t1 = cpu_us();
        ok &= hdp_category_import(empty, blob, bn, &rep) == HDP_OK && rep.action == HDP_IMPORT_ADDED;
        const double t2 = cpu_us();
        ok &= hdp_category_import(a, blob, bn, &rep) == HDP_OK && rep.action == HDP_IMPORT_MERGED;
        const double t3 = cpu_us();
        ok &= hdp_decode(a, snap, sn) == HDP_OK; /* A as it was, for the next run */
        free(arena_e);
        if (!ok)
            return 1;
        export_us[r] = t1 - t0;
        add_us[r] = t2 - t1;
        merge_us[r] = t3 - t2;
    }
    printf("{\"blob_bytes_v90\": %zu, \"export_us\": %.0f, \"import_added_us\": %.0f, \"import_merged_ms\": %.1f}\n",
           bn, median3(export_us), median3(add_us), median3(merge_us) / 1000.0);
    synth_world_free(&w);
    free(arena_a);
    free(arena_b);
    return 0;
}
