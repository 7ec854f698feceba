/* The core's open-set support (include/hdp/openset.h): a view far from every
 * category gets a high unknown score, a taught view a low one; the
 * leave-one-out scores of stored views; bad input. */
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "hdp/openset.h"
#include "support/synth.h"

typedef struct fixture {
    void *arena;
    hdp_model *m;
} fixture;

static int fixture_init(fixture *f, const hdp_config *cfg)
{
    const size_t bytes = hdp_arena_bytes(cfg);
    f->arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    return f->arena && hdp_init(cfg, f->arena, bytes, &f->m) == HDP_OK ? 0 : -1;
}

static hdp_config small_config(void)
{
    hdp_config c;
    hdp_config_default(&c); /* HDP_SCORE_LDA_NEAREST, the shipped score */
    c.max_categories = 8;
    c.max_topics = 30;
    c.vocab_size = 90;
    c.max_view_words = 90;
    c.max_stored_views = 8;
    return c;
}

static synth_view views[3][6]; /* [category][view] */

/* Three categories of 6 views each from sparse disjoint topics (9 words each). */
static int teach_three(hdp_model *m, synth_world *w)
{
    for (uint32_t c = 0; c < 3; c++) {
        const synth_shape s = synth_random_shape(w, 1);
        for (uint32_t v = 0; v < 6; v++) {
            char label[8];
            snprintf(label, sizeof label, "c%u", c);
            synth_draw_view(w, &s, 200, 90, &views[c][v]);
            const hdp_bow b = synth_bow(&views[c][v]);
            if (hdp_teach(m, label, &b) != HDP_OK)
                return -1;
        }
    }
    return 0;
}

/* A view of up to 8 words that no taught view holds, 20 counts each. */
static uint32_t far_view(uint32_t *ids, hdp_real *counts)
{
    uint8_t used[90] = {0};
    for (uint32_t c = 0; c < 3; c++)
        for (uint32_t v = 0; v < 6; v++)
            for (uint32_t k = 0; k < views[c][v].n; k++)
                used[views[c][v].ids[k]] = 1;
    uint32_t n = 0;
    for (uint32_t w = 0; w < 90 && n < 8; w++)
        if (!used[w]) {
            ids[n] = w;
            counts[n++] = 20;
        }
    return n;
}

static int best_and_unknown(hdp_model *m, const hdp_bow *v, uint32_t *best, double *u)
{
    uint32_t ranked[8];
    hdp_real scores[8], un;
    hdp_answer a = {ranked, scores, 8, 0, 0};
    if (hdp_ask(m, v, &a) != HDP_OK || hdp_unknown_score(m, a.best, a.scores[0], &un) != HDP_OK)
        return -1;
    *best = a.best;
    *u = un;
    return 0;
}

static void far_view_is_unknown_and_a_taught_view_is_not(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 5) == 0);
    CHECK(teach_three(f.m, &w) == 0);
    uint32_t ids[8], best;
    hdp_real counts[8];
    const uint32_t n = far_view(ids, counts);
    CHECK_MSG(n >= 3, "only %u words unused by the taught views", n);
    const hdp_bow far = {ids, counts, n}, taught = synth_bow(&views[1][4]);
    double u_far, u_taught;
    CHECK(best_and_unknown(f.m, &far, &best, &u_far) == 0);
    CHECK(best_and_unknown(f.m, &taught, &best, &u_taught) == 0 && best == 1);
    /* the shipped recognizer threshold is 0.963 standard deviations */
    CHECK_MSG(u_far > 3.0, "far view: %g standard deviations", u_far);
    CHECK_MSG(u_taught < 0.963, "taught view: %g standard deviations", u_taught);
    synth_world_free(&w);
    free(f.arena);
}

static void stored_view_scores_leave_the_view_out_of_the_nearest_term(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 6) == 0);
    CHECK(teach_three(f.m, &w) == 0);
    for (uint32_t j = 0; j < 6; j++) {
        hdp_bow stored;
        hdp_real loo, asked, chi2;
        CHECK(hdp_category_view(f.m, 2, j, &stored) == HDP_OK);
        CHECK(hdp_score_stored_view(f.m, 2, j, &loo) == HDP_OK);
        CHECK(hdp_score_category(f.m, &stored, 2, &asked) == HDP_OK);
        CHECK(hdp_nearest_distance(f.m, &stored, 2, &chi2) == HDP_OK && chi2 < 1e-9); /* itself */
        /* the same LDA part; the nearest-view term of another view costs weight 3 x its distance */
        CHECK_MSG(loo < asked - 1e-6, "view %u: leave-one-out %g, asked %g", j, (double)loo, (double)asked);
    }
    hdp_real s;
    CHECK(hdp_score_stored_view(f.m, 2, 6, &s) == HDP_ERR_VIEW_INDEX);
    synth_world_free(&w);
    free(f.arena);
}

static void bad_input_is_refused(void)
{
    hdp_config cfg = small_config();
    fixture f, g;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 7) == 0);
    hdp_real u;
    CHECK(hdp_unknown_score(f.m, 0, -1, &u) == HDP_ERR_CATEGORY_INDEX); /* nothing taught */
    CHECK(teach_three(f.m, &w) == 0);
    CHECK(hdp_unknown_score(f.m, 3, -1, &u) == HDP_ERR_CATEGORY_INDEX);
    CHECK(hdp_unknown_score(f.m, 0, NAN, &u) == HDP_ERR_NUMERIC);
    CHECK(hdp_unknown_score(f.m, 0, -1, NULL) == HDP_ERR_NULL);
    CHECK(hdp_unknown_score(NULL, 0, -1, &u) == HDP_ERR_NULL);
    const uint32_t dup_ids[2] = {3, 3};
    const hdp_real dup_counts[2] = {1, 1};
    const hdp_bow dup = {dup_ids, dup_counts, 2};
    CHECK(hdp_score_category(f.m, &dup, 0, &u) == HDP_ERR_WORD_DUPLICATE);
    cfg.method = HDP_METHOD_BOW;
    CHECK(fixture_init(&g, &cfg) == 0);
    const hdp_bow b = synth_bow(&views[0][0]);
    CHECK(hdp_teach(g.m, "c0", &b) == HDP_OK);
    CHECK(hdp_unknown_score(g.m, 0, -1, &u) == HDP_ERR_CFG_METHOD);
    synth_world_free(&w);
    free(f.arena);
    free(g.arena);
}

/* Three categories of 6 views each, one disjoint topic each (topics 0..2);
 * then 4 held-out views of each taught category and 4 views of topic 7,
 * never taught: each of the latter is more novel than every held-out view of
 * a taught one, and less confidently named. */
static void untaught_category_is_more_novel_than_new_views_of_taught_ones(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 8) == 0);
    synth_view v;
    for (uint32_t c = 0; c < 3; c++) {
        const synth_shape s = {1, {c}, {1.0}};
        char label[8];
        snprintf(label, sizeof label, "c%u", c);
        for (uint32_t k = 0; k < 6; k++) {
            synth_draw_view(&w, &s, 200, 90, &v);
            const hdp_bow b = synth_bow(&v);
            CHECK(hdp_teach(f.m, label, &b) == HDP_OK);
        }
    }
    double known_novelty = 0, known_conf = 1, new_novelty = 1, new_conf = 0;
    for (uint32_t c = 0; c < 4; c++) {
        const synth_shape s = {1, {c < 3 ? c : 7}, {1.0}};
        for (uint32_t k = 0; k < 4; k++) {
            uint32_t ranked[8];
            hdp_real scores[8];
            hdp_answer a = {ranked, scores, 2, 0, 0}; /* a pruned ask: the top two */
            hdp_open_answer o;
            synth_draw_view(&w, &s, 200, 90, &v);
            const hdp_bow b = synth_bow(&v);
            CHECK(hdp_ask(f.m, &b, &a) == HDP_OK && hdp_open_set(f.m, &a, &o) == HDP_OK);
            CHECK(o.novelty >= 0 && o.novelty < 1 && o.confidence > 0 && o.confidence < 1);
            if (c < 3) {
                CHECK_MSG(a.best == c, "held-out view of c%u named c%u", c, a.best);
                known_novelty = fmax(known_novelty, o.novelty), known_conf = fmin(known_conf, o.confidence);
            } else {
                new_novelty = fmin(new_novelty, o.novelty), new_conf = fmax(new_conf, o.confidence);
            }
        }
    }
    CHECK_MSG(new_novelty > known_novelty, "untaught: novelty >= %g, taught: <= %g", new_novelty, known_novelty);
    CHECK_MSG(new_conf < known_conf, "untaught: confidence <= %g, taught: >= %g", new_conf, known_conf);
    synth_world_free(&w);
    free(f.arena);
}

/* hdp_confidence rises with the margin, falls with the novelty, stays in
 * (0, 1), and refuses what is out of range. */
static void confidence_is_monotone_in_margin_and_novelty(void)
{
    hdp_real prev = 0, p;
    for (int i = 0; i <= 60; i++) {
        const hdp_real margin = (hdp_real)(i * 0.05);
        CHECK(hdp_confidence(margin, 0.3, &p) == HDP_OK);
        CHECK_MSG(p > 0 && p < 1 && p > prev, "margin %g: %g after %g", (double)margin, (double)p, (double)prev);
        prev = p;
    }
    prev = 1;
    for (int i = 0; i <= 10; i++) {
        CHECK(hdp_confidence(0.2, (hdp_real)(i * 0.1), &p) == HDP_OK);
        CHECK_MSG(p < prev, "novelty %g: %g after %g", i * 0.1, (double)p, (double)prev);
        prev = p;
    }
    CHECK(hdp_confidence(-0.1, 0.3, &p) == HDP_ERR_NUMERIC);
    CHECK(hdp_confidence(NAN, 0.3, &p) == HDP_ERR_NUMERIC);
    CHECK(hdp_confidence(0.1, 1.5, &p) == HDP_ERR_NUMERIC);
    CHECK(hdp_confidence(0.1, 0.3, NULL) == HDP_ERR_NULL);
}

/* hdp_open_set's unknown_z is hdp_unknown_score's; its novelty is the
 * smoothed share of the stored views scoring above; its confidence
 * hdp_confidence's of the top two's margin, NaN from a top-1 answer; bad
 * answers are refused. */
static void open_set_agrees_with_its_parts(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 9) == 0);
    CHECK(teach_three(f.m, &w) == 0);
    uint32_t ranked[8];
    hdp_real scores[8], u, s;
    hdp_answer a = {ranked, scores, 8, 0, 0};
    hdp_open_answer o;
    const hdp_bow b = synth_bow(&views[2][1]);
    CHECK(hdp_ask(f.m, &b, &a) == HDP_OK && hdp_open_set(f.m, &a, &o) == HDP_OK);
    CHECK(hdp_unknown_score(f.m, a.best, a.scores[0], &u) == HDP_OK && o.unknown_z == u);
    double above = 0;
    for (uint32_t j = 0; j < 6; j++) {
        CHECK(hdp_score_stored_view(f.m, a.best, j, &s) == HDP_OK);
        above += 0.5 * erfc((a.scores[0] - s) / (HDP_NOVELTY_BANDWIDTH * sqrt(2.0)));
    }
    CHECK_MSG(fabs(o.novelty - above / 7.0) < 1e-6, "novelty %g, %g of 6 above", (double)o.novelty, above);
    CHECK(o.unknown == (o.novelty > HDP_NOVELTY_THRESHOLD));
    hdp_real p;
    CHECK(hdp_confidence(a.scores[0] - a.scores[1], o.novelty, &p) == HDP_OK && o.confidence == p);
    /* a top-1 answer has no runner-up: no margin, so no confidence; the rest is the same */
    hdp_answer top1 = {ranked, scores, 1, 0, 0};
    hdp_open_answer o1;
    CHECK(hdp_ask(f.m, &b, &top1) == HDP_OK && hdp_open_set(f.m, &top1, &o1) == HDP_OK);
    CHECK_MSG(isnan(o1.confidence) && o1.novelty == o.novelty && o1.unknown_z == o.unknown_z,
              "top-1 confidence %g", (double)o1.confidence);
    CHECK(hdp_open_set(f.m, NULL, &o) == HDP_ERR_NULL && hdp_open_set(f.m, &a, NULL) == HDP_ERR_NULL);
    hdp_answer empty = {ranked, scores, 8, 0, 0};
    CHECK(hdp_open_set(f.m, &empty, &o) == HDP_ERR_CATEGORY_INDEX);
    synth_world_free(&w);
    free(f.arena);
}

/* The open-set reading of m and of a model decoded from m's snapshot (every
 * cache fresh) for view b: the same answer, bit for bit. */
static bool reads_as_fresh(hdp_model *m, const hdp_bow *b, hdp_open_answer *o)
{
    const hdp_config *cfg = hdp_model_config(m);
    fixture g;
    const size_t bytes = hdp_encoded_bytes(m);
    unsigned char *snap = malloc(bytes);
    bool ok = snap && fixture_init(&g, cfg) == 0 && hdp_encode(m, snap, bytes, NULL) == HDP_OK &&
              hdp_decode(g.m, snap, bytes) == HDP_OK && hdp_set_ask(g.m, &cfg->ask) == HDP_OK;
    uint32_t ranked[2][8];
    hdp_real scores[2][8];
    hdp_answer a = {ranked[0], scores[0], 8, 0, 0}, fa = {ranked[1], scores[1], 8, 0, 0};
    hdp_open_answer fo;
    ok = ok && hdp_ask(m, b, &a) == HDP_OK && hdp_open_set(m, &a, o) == HDP_OK && hdp_ask(g.m, b, &fa) == HDP_OK &&
         hdp_open_set(g.m, &fa, &fo) == HDP_OK;
    ok = ok && o->novelty == fo.novelty && o->unknown_z == fo.unknown_z && o->confidence == fo.confidence;
    free(snap);
    free(g.arena);
    return ok;
}

/* The stored views' scores are kept between asks: a teach, an undo and new
 * ask options each make the reading what a fresh model's is. */
static void the_kept_stored_scores_follow_every_change(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 1, 9) == 0);
    CHECK(teach_three(f.m, &w) == 0);
    const hdp_bow b = synth_bow(&views[2][1]), more = synth_bow(&views[2][4]);
    hdp_open_answer before, taught, undone, asked;
    CHECK(reads_as_fresh(f.m, &b, &before) && reads_as_fresh(f.m, &b, &before));
    CHECK(hdp_teach(f.m, "c2", &more) == HDP_OK);
    CHECK_MSG(reads_as_fresh(f.m, &b, &taught), "after a teach");
    CHECK(taught.novelty != before.novelty);
    CHECK(hdp_category_undo(f.m, "c2") == HDP_OK);
    CHECK_MSG(reads_as_fresh(f.m, &b, &undone), "after an undo");
    CHECK(undone.novelty == before.novelty && undone.unknown_z == before.unknown_z);
    hdp_ask_options ask = hdp_model_config(f.m)->ask;
    ask.nearest_weight *= 2;
    CHECK(hdp_set_ask(f.m, &ask) == HDP_OK);
    CHECK_MSG(reads_as_fresh(f.m, &b, &asked), "after new ask options");
    CHECK(asked.unknown_z != before.unknown_z);
    synth_world_free(&w);
    free(f.arena);
}

int main(void)
{
    RUN(far_view_is_unknown_and_a_taught_view_is_not);
    RUN(stored_view_scores_leave_the_view_out_of_the_nearest_term);
    RUN(bad_input_is_refused);
    RUN(untaught_category_is_more_novel_than_new_views_of_taught_ones);
    RUN(confidence_is_monotone_in_margin_and_novelty);
    RUN(open_set_agrees_with_its_parts);
    RUN(the_kept_stored_scores_follow_every_change);
    CHECK_EXIT();
}
