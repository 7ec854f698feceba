/* Every method (Local-HDP and the baselines) through the same API: it learns,
 * refuses bad input without change, snapshots and restores exactly. */
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "check.h"
#include "support/synth.h"

static synth_view view;

static hdp_config config_for(hdp_method method)
{
    hdp_config c;
    hdp_config_method_default(&c, method);
    c.max_categories = 10;
    c.max_topics = method == HDP_METHOD_LOCAL_LDA ? 10 : method == HDP_METHOD_SHARED_LDA ? 30 : 50;
    c.max_stored_views = 5;
    c.gibbs_sweeps = 10;
    return c;
}

static hdp_model *make(const hdp_config *cfg, void **arena)
{
    const size_t bytes = hdp_arena_bytes(cfg);
    *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m = NULL;
    if (!*arena || hdp_init(cfg, *arena, bytes, &m) != HDP_OK)
        return NULL;
    return m;
}

static unsigned char *encode(const hdp_model *m, size_t *n)
{
    *n = hdp_encoded_bytes(m);
    unsigned char *b = malloc(*n);
    if (b && hdp_encode(m, b, *n, n) != HDP_OK) {
        free(b);
        return NULL;
    }
    return b;
}

static int teach_round(hdp_model *m, synth_world *w, const synth_shape *shapes, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) {
        char label[8];
        snprintf(label, sizeof label, "c%u", i);
        synth_draw_view(w, &shapes[i], 150 + synth_uniform(w, 150), m->cfg.max_view_words, &view);
        const hdp_bow bow = synth_bow(&view);
        if (hdp_teach(m, label, &bow) != HDP_OK)
            return -1;
    }
    return 0;
}

static void every_method_learns_separable_categories(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        const hdp_config cfg = config_for((hdp_method)method);
        void *arena;
        hdp_model *m = make(&cfg, &arena);
        CHECK_MSG(m, "%s: init", hdp_method_names[method]);
        synth_world w;
        CHECK(synth_world_init(&w, cfg.vocab_size, 8, 0.1, 1, 100 + (uint64_t)method) == 0); /* disjoint topics */
        synth_shape shapes[8];
        for (uint32_t i = 0; i < 8; i++)
            shapes[i] = (synth_shape){.n = 1, .topic = {i}, .weight = {1.0}};
        for (int r = 0; r < 4; r++)
            CHECK_MSG(teach_round(m, &w, shapes, 8) == 0, "%s: teach", hdp_method_names[method]);
        uint32_t ranked[10], right = 0;
        hdp_real scores[10];
        for (int r = 0; r < 5; r++)
            for (uint32_t i = 0; i < 8; i++) {
                synth_draw_view(&w, &shapes[i], 200, cfg.max_view_words, &view);
                const hdp_bow bow = synth_bow(&view);
                hdp_answer ans = {ranked, scores, 10, 0, 0};
                CHECK_MSG(hdp_ask(m, &bow, &ans) == HDP_OK && ans.n == 8, "%s: ask", hdp_method_names[method]);
                right += ans.best == i;
            }
        CHECK_MSG(right >= 38, "%s: %u of 40 right", hdp_method_names[method], right);
        synth_world_free(&w);
        free(arena);
    }
}

/* Categories that share topics (each a pair of 8 overlapping topics), as
 * real views do: the shared HDP must not put every view on one topic, and
 * must compare stored views under the topics as they are at ask. Before
 * both held, the nearest neighbour was mostly a tie (15% offline). */
static void shared_hdp_tells_overlapping_categories_apart(void)
{
    hdp_config cfg = config_for(HDP_METHOD_SHARED_HDP);
    cfg.max_stored_views = 10;
    void *arena;
    hdp_model *m = make(&cfg, &arena);
    CHECK(m);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 8, 0.1, 0, 41) == 0);
    synth_shape shapes[6];
    for (uint32_t i = 0; i < 6; i++)
        shapes[i] = (synth_shape){.n = 2, .topic = {i, (i + 3) % 8}, .weight = {0.6, 0.4}};
    for (int r = 0; r < 10; r++)
        CHECK(teach_round(m, &w, shapes, 6) == 0);
    uint32_t ranked[10], right = 0;
    hdp_real scores[10];
    for (int r = 0; r < 5; r++)
        for (uint32_t i = 0; i < 6; i++) {
            synth_draw_view(&w, &shapes[i], 200, cfg.max_view_words, &view);
            const hdp_bow bow = synth_bow(&view);
            hdp_answer ans = {ranked, scores, 10, 0, 0};
            CHECK(hdp_ask(m, &bow, &ans) == HDP_OK);
            right += ans.best == i;
        }
    CHECK_MSG(right >= 18, "%u of 30 right (10 before the fix, chance 5)", right);
    synth_world_free(&w);
    free(arena);
}

static void every_method_refuses_bad_input_unchanged(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        hdp_config cfg = config_for((hdp_method)method);
        cfg.max_view_tokens = 400;
        void *arena;
        hdp_model *m = make(&cfg, &arena);
        CHECK(m);
        synth_world w;
        CHECK(synth_world_init(&w, cfg.vocab_size, 8, 0.2, 0, 5) == 0);
        synth_shape shapes[3] = {synth_random_shape(&w, 2), synth_random_shape(&w, 2), synth_random_shape(&w, 2)};
        CHECK(teach_round(m, &w, shapes, 3) == 0 && teach_round(m, &w, shapes, 3) == 0);
        size_t n0, n1;
        unsigned char *before = encode(m, &n0);
        synth_draw_view(&w, &shapes[0], 200, cfg.max_view_words, &view);
        view.ids[0] = cfg.vocab_size;
        hdp_bow bow = synth_bow(&view);
        CHECK(hdp_teach(m, "c0", &bow) == HDP_ERR_WORD_ID);
        view.ids[0] = view.ids[1];
        CHECK(hdp_correct(m, "c1", &bow) == HDP_ERR_WORD_DUPLICATE);
        synth_draw_view(&w, &shapes[0], 500, cfg.max_view_words, &view);
        bow = synth_bow(&view);
        const hdp_status tokens = hdp_teach(m, "c0", &bow);
        const int gibbs = method == HDP_METHOD_LOCAL_LDA || method == HDP_METHOD_SHARED_LDA;
        unsigned char *after = NULL;
        if (gibbs) {
            CHECK_MSG(tokens == HDP_ERR_VIEW_TOO_MANY_TOKENS, "%s: %s", hdp_method_names[method], hdp_status_str(tokens));
            after = encode(m, &n1);
            CHECK_MSG(after && n0 == n1 && memcmp(before, after, n0) == 0, "%s: model changed", hdp_method_names[method]);
        } else {
            CHECK_MSG(tokens == HDP_OK, "%s: tokens do not limit this method", hdp_method_names[method]);
        }
        free(before);
        free(after);
        synth_world_free(&w);
        free(arena);
    }
}

/* Encode, decode into a fresh model, and both go on identically. */
static void every_method_restores_and_continues_exactly(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        const hdp_config cfg = config_for((hdp_method)method);
        void *arena_a, *arena_b;
        hdp_model *a = make(&cfg, &arena_a), *b = make(&cfg, &arena_b);
        CHECK(a && b);
        synth_world w;
        CHECK(synth_world_init(&w, cfg.vocab_size, 12, 0.1, 0, 9) == 0);
        synth_shape shapes[4];
        for (int i = 0; i < 4; i++)
            shapes[i] = synth_random_shape(&w, 2);
        for (int r = 0; r < 7; r++) /* more than max_stored_views: evictions included */
            CHECK(teach_round(a, &w, shapes, 3) == 0);
        size_t n, n2;
        unsigned char *snap = encode(a, &n);
        CHECK(snap);
        CHECK_MSG(hdp_decode(b, snap, n) == HDP_OK, "%s: decode", hdp_method_names[method]);
        unsigned char *again = encode(b, &n2);
        CHECK_MSG(again && n == n2 && memcmp(snap, again, n) == 0, "%s: re-encoded bytes differ", hdp_method_names[method]);
        snap[n / 2] ^= 1;
        CHECK(hdp_decode(b, snap, n) == HDP_ERR_SNAP_CHECKSUM);
        const uint64_t rng = w.rng;
        CHECK(teach_round(a, &w, shapes, 4) == 0);
        w.rng = rng;
        CHECK(teach_round(b, &w, shapes, 4) == 0);
        free(snap);
        free(again);
        snap = encode(a, &n);
        again = encode(b, &n2);
        CHECK_MSG(n == n2 && memcmp(snap, again, n) == 0, "%s: diverged after restore", hdp_method_names[method]);
        uint32_t ra[10], rb[10];
        hdp_real sa[10], sb[10];
        hdp_answer aa = {ra, sa, 10, 0, 0}, ab = {rb, sb, 10, 0, 0};
        const hdp_bow bow = synth_bow(&view);
        CHECK(hdp_ask(a, &bow, &aa) == HDP_OK && hdp_ask(b, &bow, &ab) == HDP_OK);
        CHECK_MSG(memcmp(sa, sb, sizeof sa[0] * aa.n) == 0, "%s: scores differ", hdp_method_names[method]);
        size_t n3;
        unsigned char *after_ask = encode(a, &n3);
        CHECK_MSG(n3 == n && memcmp(after_ask, snap, n) == 0, "%s: ask changed the model", hdp_method_names[method]);
        free(after_ask);
        free(snap);
        free(again);
        synth_world_free(&w);
        free(arena_a);
        free(arena_b);
    }
}

/* Full tables, full rings of the widest views: the snapshot stays within
 * hdp_encoded_bytes_max, for every method, and so does a category blob within
 * hdp_category_export_bytes_max where the method has blobs. */
static void snapshot_bound_holds_when_full(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        hdp_config cfg = config_for((hdp_method)method);
        cfg.max_categories = 3;
        cfg.max_stored_views = 2;
        cfg.max_view_tokens = 2 * cfg.vocab_size;
        void *arena;
        hdp_model *m = make(&cfg, &arena);
        CHECK(m);
        static uint32_t ids[90];
        static hdp_real counts[90];
        for (uint32_t i = 0; i < cfg.vocab_size; i++) {
            ids[i] = i;
            counts[i] = 2;
        }
        const hdp_bow full = {ids, counts, cfg.vocab_size};
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) {
                const char label[] = {(char)('a' + c), 0};
                CHECK_MSG(hdp_teach(m, label, &full) == HDP_OK, "%s: teach", hdp_method_names[method]);
            }
        const size_t bound = hdp_encoded_bytes_max(&cfg), used = hdp_encoded_bytes(m);
        CHECK_MSG(used <= bound && bound > 0, "%s: %zu bytes > bound %zu", hdp_method_names[method], used, bound);
        size_t blob = 0;
        const hdp_status exported = hdp_category_export(m, "a", NULL, 0, &blob);
        const bool portable = method != HDP_METHOD_SHARED_LDA && method != HDP_METHOD_SHARED_HDP;
        CHECK_MSG(portable ? exported == HDP_OK && blob <= hdp_category_export_bytes_max(&cfg)
                           : exported == HDP_ERR_NOT_PORTABLE,
                  "%s: blob of %zu bytes, bound %zu: \"%s\"", hdp_method_names[method], blob,
                  hdp_category_export_bytes_max(&cfg), hdp_status_str(exported));
        /* loose only by the merged blob ids a category may hold but these lack */
        const size_t slack = 64 + (size_t)cfg.max_categories * 8 * HDP_MERGED_MAX;
        CHECK_MSG(bound - used <= slack, "%s: bound %zu is loose for %zu", hdp_method_names[method], bound, used);
        free(arena);
    }
}

static void unknown_method_is_refused(void)
{
    hdp_config cfg = config_for(HDP_METHOD_BOW);
    cfg.method = HDP_METHOD_COUNT;
    CHECK(hdp_config_check(&cfg) == HDP_ERR_CFG_METHOD && hdp_arena_bytes(&cfg) == 0);
    cfg = config_for(HDP_METHOD_LOCAL_LDA);
    cfg.max_view_tokens = 0;
    CHECK(hdp_config_check(&cfg) == HDP_ERR_CFG_GIBBS);
}

int main(void)
{
    RUN(every_method_learns_separable_categories);
    RUN(shared_hdp_tells_overlapping_categories_apart);
    RUN(every_method_refuses_bad_input_unchanged);
    RUN(every_method_restores_and_continues_exactly);
    RUN(snapshot_bound_holds_when_full);
    RUN(unknown_method_is_refused);
    CHECK_EXIT();
}
