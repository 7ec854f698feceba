/* One answer from several views of one object (include/hdp/fuse.h): the
 * fused scores are the sums of the views' own, one view answers as hdp_ask,
 * a second view corrects an ambiguous first one, bad input is refused. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "hdp/fuse.h"

static hdp_model *model_init(void **arena)
{
    hdp_config c;
    hdp_model *m = NULL;
    hdp_config_default(&c);
    c.max_categories = 4;
    c.max_topics = 20;
    c.vocab_size = 40;
    c.max_view_words = 40;
    const size_t bytes = hdp_arena_bytes(&c);
    *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    return *arena && hdp_init(&c, *arena, bytes, &m) == HDP_OK ? m : NULL;
}

/* A view of words first..first+n-1 (count `count` each) plus words
 * second..second+k-1 (count 5 each). */
typedef struct view {
    uint32_t ids[40];
    hdp_real counts[40];
    hdp_bow bow;
} view;

static const hdp_bow *make(view *v, uint32_t first, uint32_t n, hdp_real count, uint32_t second, uint32_t k)
{
    uint32_t w = 0;
    for (uint32_t i = 0; i < n; i++, w++)
        v->ids[w] = first + i, v->counts[w] = count;
    for (uint32_t i = 0; i < k; i++, w++)
        v->ids[w] = second + i, v->counts[w] = 5;
    v->bow = (hdp_bow){v->ids, v->counts, w};
    return &v->bow;
}

/* "a": words 0..9, "b": words 10..19, three views each (counts 4, 5, 6). */
static int teach_two(hdp_model *m)
{
    view v;
    for (hdp_real c = 4; c <= 6; c++)
        if (hdp_teach(m, "a", make(&v, 0, 10, c, 0, 0)) != HDP_OK ||
            hdp_teach(m, "b", make(&v, 10, 10, c, 0, 0)) != HDP_OK)
            return -1;
    return 0;
}

static void fused_scores_are_the_sums_of_the_views(void)
{
    void *arena;
    hdp_model *m = model_init(&arena);
    CHECK(m && teach_two(m) == 0);
    view v1, v2;
    hdp_bow both[2] = {*make(&v1, 0, 5, 5, 10, 10), *make(&v2, 2, 8, 3, 0, 0)};
    uint32_t r1[4], r2[4], rf[4];
    hdp_real s1[4], s2[4], sf[4];
    hdp_answer a1 = {r1, s1, 4, 0, 0}, a2 = {r2, s2, 4, 0, 0}, af = {rf, sf, 4, 0, 0};
    CHECK(hdp_ask(m, &both[0], &a1) == HDP_OK && hdp_ask(m, &both[1], &a2) == HDP_OK);
    CHECK(hdp_ask_fused(m, both, 2, &af) == HDP_OK && af.n == 2);
    for (uint32_t i = 0; i < 2; i++) {
        const uint32_t c = rf[i];
        const hdp_real want = (r1[0] == c ? s1[0] : s1[1]) + (r2[0] == c ? s2[0] : s2[1]);
        CHECK_MSG(fabs(sf[i] - want) <= (sizeof(hdp_real) == sizeof(float) ? 1e-5 : 1e-9) * fabs(want), "category %u: %g, sum %g", c, (double)sf[i], (double)want);
    }
    /* one view: hdp_ask's answer */
    CHECK(hdp_ask_fused(m, both, 1, &af) == HDP_OK && rf[0] == r1[0] && sf[0] == s1[0] && sf[1] == s1[1]);
    free(arena);
}

static void second_view_corrects_an_ambiguous_first(void)
{
    void *arena;
    hdp_model *m = model_init(&arena);
    CHECK(m && teach_two(m) == 0);
    uint32_t a_index, b_index, r[4];
    hdp_real s[4];
    CHECK(hdp_find(m, "a", &a_index) == HDP_OK && hdp_find(m, "b", &b_index) == HDP_OK);
    view v1, v2;
    /* an "a" seen mostly from its b-like side, then from its own */
    hdp_bow views[2] = {*make(&v1, 0, 3, 5, 10, 10), *make(&v2, 0, 10, 5, 0, 0)};
    hdp_answer a = {r, s, 4, 0, 0};
    CHECK(hdp_ask(m, &views[0], &a) == HDP_OK);
    CHECK_MSG(a.best == b_index, "the first view alone should look like b");
    CHECK(hdp_ask_fused(m, views, 2, &a) == HDP_OK);
    CHECK_MSG(a.best == a_index, "fused: best %u, scores %g %g", a.best, (double)s[0], (double)s[1]);
    free(arena);
}

static void bad_views_are_refused_and_the_answer_kept(void)
{
    void *arena;
    hdp_model *m = model_init(&arena);
    CHECK(m);
    view v1, v2;
    hdp_bow views[2] = {*make(&v1, 0, 10, 5, 0, 0), *make(&v2, 10, 10, 5, 0, 0)};
    uint32_t r[4] = {7, 7, 7, 7};
    hdp_real s[4] = {0};
    hdp_answer a = {r, s, 4, 0, 0};
    CHECK(hdp_ask_fused(m, views, 2, &a) == HDP_ERR_NO_CATEGORIES);
    CHECK(teach_two(m) == 0);
    CHECK(hdp_ask_fused(m, views, 0, &a) == HDP_ERR_VIEW_EMPTY);
    CHECK(hdp_ask_fused(m, NULL, 2, &a) == HDP_ERR_NULL);
    v2.counts[3] = NAN;
    CHECK(hdp_ask_fused(m, views, 2, &a) == HDP_ERR_COUNT);
    v2.counts[3] = 5;
    v2.ids[3] = 40;
    CHECK(hdp_ask_fused(m, views, 2, &a) == HDP_ERR_WORD_ID);
    CHECK(r[0] == 7 && a.n == 0); /* nothing written */
    a.capacity = 1;
    v2.ids[3] = 13;
    CHECK(hdp_ask_fused(m, views, 2, &a) == HDP_ERR_BUFFER_SMALL);
    free(arena);
}

int main(void)
{
    RUN(fused_scores_are_the_sums_of_the_views);
    RUN(second_view_corrects_an_ambiguous_first);
    RUN(bad_views_are_refused_and_the_answer_kept);
    CHECK_EXIT();
}
