#define _GNU_SOURCE /* memmem */
/* The core's behaviour: configuration, arena, E-step, learning, failure
 * atomicity, determinism and snapshots. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "check.h"
#include "hdp/openset.h"
#include "support/synth.h"

/* ---- helpers ---- */
typedef struct fixture {
    hdp_config cfg;
    void *arena;
    hdp_model *m;
} fixture;

static hdp_config small_config(void)
{
    hdp_config c;
    hdp_config_default(&c);
    c.max_categories = 12;
    c.max_topics = 30;
    c.vocab_size = 90;
    c.max_view_words = 90;
    c.max_stored_views = 6;
    return c;
}

static int fixture_init(fixture *f, const hdp_config *cfg)
{
    f->cfg = *cfg;
    const size_t bytes = hdp_arena_bytes(cfg);
    f->arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    return f->arena && hdp_init(cfg, f->arena, bytes, &f->m) == HDP_OK ? 0 : -1;
}

static void fixture_free(fixture *f)
{
    free(f->arena);
}

/* The encoded model, for byte comparisons; caller frees. */
static unsigned char *encode(const hdp_model *m, size_t *bytes)
{
    *bytes = hdp_encoded_bytes(m);
    unsigned char *buf = malloc(*bytes);
    if (buf && hdp_encode(m, buf, *bytes, bytes) != HDP_OK) {
        free(buf);
        return NULL;
    }
    return buf;
}

static int same_bytes(const unsigned char *a, size_t na, const unsigned char *b, size_t nb)
{
    return na == nb && memcmp(a, b, na) == 0;
}

/* Teaches `per` views of each of `n` shapes, labelled c0, c1, ... */
static hdp_status teach_shapes(hdp_model *m, synth_world *w, const synth_shape *shapes, uint32_t n,
                               uint32_t per, synth_view *v)
{
    for (uint32_t r = 0; r < per; r++)
        for (uint32_t i = 0; i < n; i++) {
            char label[16];
            snprintf(label, sizeof label, "c%u", i);
            synth_draw_view(w, &shapes[i], 150 + synth_uniform(w, 250), m->cfg.max_view_words, v);
            const hdp_bow bow = synth_bow(v);
            const hdp_status st = hdp_teach(m, label, &bow);
            if (st != HDP_OK)
                return st;
        }
    return HDP_OK;
}

static synth_view view_a, view_b; /* large: kept off the stack */

/* ---- configuration and arena ---- */
#define CONFIG_FIELDS(X) X(max_categories) X(max_topics) X(max_view_topics) X(vocab_size) \
    X(max_view_words) X(max_stored_views) X(alpha0) X(gamma) X(eta) X(tau0) X(kappa) \
    X(estep_tolerance) X(estep_max_iter) X(estep_prune_weight) X(replay_views) X(ask.topic_threshold) \
    X(ask.score) X(ask.tolerance) X(ask.max_iter) X(ask.score_tolerance) X(ask.prune_weight) X(seed) \
    X(method) X(gibbs_sweeps) X(max_view_tokens) X(replay_order) X(teach_passes) X(rate_step) X(init_mass) X(ask.nearest_weight)
#define SAME_FIELD(f) same = same && c.f == expect.f;

/* Each method's defaults are the common ones but for the category BoW's eta;
 * the rate is gensim HdpModel's for every method. */
static void method_defaults_differ_only_where_documented(void)
{
    hdp_config base;
    hdp_config_default(&base);
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        hdp_config c, expect = base;
        hdp_config_method_default(&c, (hdp_method)method);
        expect.method = (hdp_method)method;
        CHECK(c.tau0 == 64.0 && c.kappa == 1.0);
        if (method == HDP_METHOD_BOW_CATEGORY) {
            CHECK(c.eta == 1.0);
            expect.eta = 1.0;
        }
        if (method == HDP_METHOD_SHARED_HDP) {
            CHECK(c.estep_tolerance == 1e-4 && base.estep_tolerance == 3e-4);
            expect.estep_tolerance = 1e-4;
        }
        bool same = true;
        CONFIG_FIELDS(SAME_FIELD)
        CHECK_MSG(same, "method %d", method);
        CHECK(hdp_config_check(&c) == HDP_OK);
    }
}

static void config_rejects_each_invalid_field(void)
{
    hdp_config base = small_config();
    CHECK(hdp_config_check(&base) == HDP_OK);
#define EXPECT(field_expr, status)                                                     \
    do {                                                                               \
        hdp_config c = base;                                                           \
        c.field_expr;                                                                  \
        CHECK_MSG(hdp_config_check(&c) == (status), "%s: got %s", #field_expr,         \
                  hdp_status_str(hdp_config_check(&c)));                               \
        CHECK_MSG(hdp_arena_bytes(&c) == 0, "%s: arena size for a bad config", #field_expr); \
    } while (0)
    EXPECT(max_categories = 0, HDP_ERR_CFG_MAX_CATEGORIES);
    EXPECT(max_topics = 1, HDP_ERR_CFG_MAX_TOPICS);
    EXPECT(max_view_topics = 31, HDP_ERR_CFG_MAX_VIEW_TOPICS);
    EXPECT(vocab_size = 1, HDP_ERR_CFG_VOCAB);
    EXPECT(max_view_words = 91, HDP_ERR_CFG_MAX_VIEW_WORDS);
    EXPECT(max_stored_views = 0, HDP_ERR_CFG_MAX_STORED_VIEWS);
    EXPECT(alpha0 = 0, HDP_ERR_CFG_ALPHA0);
    EXPECT(gamma = NAN, HDP_ERR_CFG_GAMMA);
    EXPECT(eta = -1, HDP_ERR_CFG_ETA);
    EXPECT(tau0 = INFINITY, HDP_ERR_CFG_TAU0);
    EXPECT(kappa = 0.5, HDP_ERR_CFG_KAPPA);
    EXPECT(estep_tolerance = 0, HDP_ERR_CFG_TOLERANCE);
    EXPECT(ask.tolerance = NAN, HDP_ERR_CFG_TOLERANCE);
    EXPECT(ask.score_tolerance = -1e-6, HDP_ERR_CFG_TOLERANCE);
    EXPECT(estep_max_iter = 0, HDP_ERR_CFG_MAX_ITER);
    EXPECT(ask.max_iter = 20000, HDP_ERR_CFG_MAX_ITER);
    EXPECT(replay_views = 7, HDP_ERR_CFG_REPLAY);
    EXPECT(ask.topic_threshold = 1, HDP_ERR_CFG_THRESHOLD);
    EXPECT(ask.prune_weight = -0.1, HDP_ERR_CFG_THRESHOLD);
    EXPECT(replay_order = HDP_REPLAY_COUNT, HDP_ERR_CFG_TEACH);
    EXPECT(rate_step = HDP_RATE_COUNT, HDP_ERR_CFG_TEACH);
    EXPECT(teach_passes = 0, HDP_ERR_CFG_TEACH);
    EXPECT(teach_passes = 101, HDP_ERR_CFG_TEACH);
    EXPECT(init_mass = 0, HDP_ERR_CFG_INIT);
    EXPECT(init_mass = NAN, HDP_ERR_CFG_INIT);
    EXPECT(estep_prune_weight = 2, HDP_ERR_CFG_THRESHOLD);
    EXPECT(ask.score = (hdp_score)7, HDP_ERR_CFG_SCORE);
#undef EXPECT
}

static void status_strings_are_distinct(void)
{
    for (int a = 0; a < HDP_STATUS_COUNT; a++) {
        CHECK_MSG(strcmp(hdp_status_str((hdp_status)a), "unknown status") != 0, "status %d has no text", a);
        for (int b = 0; b < a; b++)
            CHECK_MSG(strcmp(hdp_status_str((hdp_status)a), hdp_status_str((hdp_status)b)) != 0,
                      "statuses %d and %d share a text", a, b);
    }
    CHECK(strcmp(hdp_status_str(HDP_STATUS_COUNT), "unknown status") == 0);
}

static void arena_size_is_exact_and_respected(void)
{
    const hdp_config cfg = small_config();
    const size_t bytes = hdp_arena_bytes(&cfg);
    const size_t guard = 4096;
    /* C11: the size must be a multiple of the alignment (ASan checks it) */
    unsigned char *buf = aligned_alloc(HDP_ARENA_ALIGN, (bytes + guard + 2 * HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    CHECK(buf);
    memset(buf, 0xA5, bytes + guard);
    hdp_model *m = NULL;
    CHECK(hdp_init(&cfg, buf, bytes - 1, &m) == HDP_ERR_ARENA_SMALL);
    CHECK(hdp_init(&cfg, buf + 8, bytes, &m) == HDP_ERR_ARENA_ALIGN);
    CHECK(hdp_init(&cfg, buf, bytes, &m) == HDP_OK);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 20, 0.1, 0, 7) == 0);
    synth_shape shapes[12];
    for (int i = 0; i < 12; i++)
        shapes[i] = synth_random_shape(&w, 2);
    CHECK(teach_shapes(m, &w, shapes, 12, 8, &view_a) == HDP_OK);
    uint32_t ranked[12];
    hdp_real scores[12];
    hdp_answer ans = {ranked, scores, 12, 0, 0};
    const hdp_bow bow = synth_bow(&view_a);
    CHECK(hdp_ask(m, &bow, &ans) == HDP_OK);
    synth_world_free(&w);
    for (size_t i = bytes; i < bytes + guard; i++)
        CHECK_MSG(buf[i] == 0xA5, "byte %zu past the arena was written", i - bytes);
    free(buf);
}

/* ---- E-step ---- */
static void bound_never_decreases_after_third_iteration(void)
{
    hdp_config cfg = small_config();
    cfg.estep_tolerance = 1e-14; /* run many iterations */
    cfg.estep_max_iter = 200;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 15, 0.2, 0, 11) == 0);
    static hdp_real trace[200];
    uint32_t checked = 0;
    for (uint32_t trial = 0; trial < 60; trial++) {
        /* a fresh random model: a new label's stream, plus a few views for half the trials */
        char label[16];
        snprintf(label, sizeof label, "trial %u", trial);
        hdpi_category_init(f.m, 0, label);
        hdpi_category *c = &f.m->cat[0];
        for (uint32_t k = 0; k < cfg.max_topics; k++)
            c->stick_ss[k] = (hdp_real)(trial % 2 ? 0 : 50 * synth_unit(&w));
        const synth_shape shape = synth_random_shape(&w, 1 + trial % 3);
        synth_draw_view(&w, &shape, 50 + synth_uniform(&w, 350), cfg.max_view_words, &view_a);
        const hdp_bow bow = synth_bow(&view_a);
        hdpi_category_expectations(f.m, c, &bow);
        const hdpi_estep_out out = hdpi_view_estep(f.m, &bow, trace);
        CHECK(isfinite(out.bound));
        for (uint32_t i = 3; i < out.iterations; i++) {
            /* rounding: in float the bound is a sum of terms of ~1e5 with cancellations */
            const double slack = (sizeof(hdp_real) == 8 ? 1e-10 : 1e-4) * fabs(trace[i - 1]);
            CHECK_MSG(trace[i] >= trace[i - 1] - slack, "trial %u: bound fell at iteration %u: %.17g -> %.17g",
                      trial, i, trace[i - 1], trace[i]);
            checked++;
        }
    }
    CHECK_MSG(checked > 300, "too few iterations checked (%u)", checked);
    synth_world_free(&w);
    fixture_free(&f);
}

/* The category sticks enter the updates only from the 4th iteration on. */
static void prior_terms_left_out_for_three_iterations(void)
{
    hdp_config cfg = small_config();
    cfg.estep_prune_weight = 0; /* the same topics in both variants */
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 5) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    synth_draw_view(&w, &shape, 6, cfg.max_view_words, &view_a); /* few tokens: the prior matters */
    const hdp_bow bow = synth_bow(&view_a);
    const size_t TK = (size_t)cfg.max_view_topics * cfg.max_topics;
    static hdp_real varphi[2][3000];
    for (uint32_t iters = 1; iters <= 4; iters++) {
        f.m->cfg.estep_max_iter = iters;
        f.m->cfg.estep_tolerance = -1; /* below any change: exactly `iters` iterations */
        for (int variant = 0; variant < 2; variant++) {
            hdpi_category_init(f.m, 0, "a"); /* same label, same stream: same lambda */
            for (uint32_t k = 0; k < cfg.max_topics; k++)
                f.m->cat[0].stick_ss[k] = (hdp_real)(variant ? 1000.0 / (k + 1) : 0.0);
            hdpi_category_expectations(f.m, &f.m->cat[0], &bow);
            hdpi_view_estep(f.m, &bow, NULL);
            memcpy(varphi[variant], f.m->s.varphi, sizeof(hdp_real) * TK);
        }
        const int same = memcmp(varphi[0], varphi[1], sizeof(hdp_real) * TK) == 0;
        CHECK_MSG(iters <= 3 ? same : !same, "after %u iterations the sticks %s the result", iters,
                  same ? "did not change" : "changed");
    }
    synth_world_free(&w);
    fixture_free(&f);
}

/* ---- learning ---- */
static void learns_ten_synthetic_categories(void)
{
    hdp_config cfg = small_config();
    cfg.max_topics = 100;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 30, 0.1, 0, 2024) == 0);
    synth_shape shapes[10];
    for (int i = 0; i < 10; i++)
        shapes[i] = synth_random_shape(&w, 2);
    CHECK(teach_shapes(f.m, &w, shapes, 10, 4, &view_a) == HDP_OK);
    CHECK(hdp_num_categories(f.m) == 10);
    uint32_t ranked[12], right = 0, asked = 0;
    hdp_real scores[12];
    for (int r = 0; r < 20; r++)
        for (uint32_t i = 0; i < 10; i++) {
            synth_draw_view(&w, &shapes[i], 150 + synth_uniform(&w, 250), cfg.max_view_words, &view_a);
            const hdp_bow bow = synth_bow(&view_a);
            hdp_answer ans = {ranked, scores, 12, 0, 0};
            CHECK(hdp_ask(f.m, &bow, &ans) == HDP_OK);
            CHECK(ans.n == 10 && ans.best == ranked[0]);
            for (uint32_t j = 1; j < ans.n; j++)
                CHECK(scores[j - 1] >= scores[j]);
            hdp_category_info info;
            CHECK(hdp_category(f.m, ans.best, &info) == HDP_OK);
            char want[16];
            snprintf(want, sizeof want, "c%u", i);
            right += strcmp(info.label, want) == 0;
            asked++;
        }
    const double accuracy = (double)right / asked;
    CHECK_MSG(accuracy >= 0.95, "accuracy %.3f on %u fresh views", accuracy, asked);
    synth_world_free(&w);
    fixture_free(&f);
}

static void three_shapes_use_more_topics_than_one(void)
{
    hdp_config cfg = small_config();
    cfg.max_topics = 100;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 3, 0.3, 1, 99) == 0); /* 3 disjoint topics */
    synth_shape one[3];
    for (uint32_t i = 0; i < 3; i++)
        one[i] = (synth_shape){.n = 1, .topic = {i}, .weight = {1.0}};
    for (uint32_t r = 0; r < 9; r++) {
        synth_draw_view(&w, &one[r % 3], 300, cfg.max_view_words, &view_a);
        hdp_bow bow = synth_bow(&view_a);
        CHECK(hdp_teach(f.m, "three", &bow) == HDP_OK);
        synth_draw_view(&w, &one[0], 300, cfg.max_view_words, &view_b);
        bow = synth_bow(&view_b);
        CHECK(hdp_teach(f.m, "single", &bow) == HDP_OK);
    }
    hdp_category_info three, single;
    CHECK(hdp_category(f.m, 0, &three) == HDP_OK && hdp_category(f.m, 1, &single) == HDP_OK);
    CHECK_MSG(three.topics_used > single.topics_used, "three shapes: %u topics, one shape: %u",
              three.topics_used, single.topics_used);
    synth_world_free(&w);
    fixture_free(&f);
}

/* One small view per category is enough to tell them apart: what was taught
 * outweighs the random start. */
static void one_view_per_category_is_recognised(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    const uint32_t mug_ids[] = {1, 5, 9, 20}, pan_ids[] = {40, 41, 60, 77};
    const hdp_real mug_counts[] = {4, 2, 7, 1}, pan_counts[] = {3, 5, 2, 4};
    const hdp_bow mug = {mug_ids, mug_counts, 4}, pan = {pan_ids, pan_counts, 4};
    CHECK(hdp_teach(f.m, "mug", &mug) == HDP_OK && hdp_teach(f.m, "pan", &pan) == HDP_OK);
    uint32_t ranked[12];
    hdp_real scores[12];
    hdp_answer ans = {ranked, scores, 12, 0, 0};
    CHECK(hdp_ask(f.m, &mug, &ans) == HDP_OK);
    CHECK_MSG(ans.best == 0, "the mug view was called \"%s\"", f.m->cat[ans.best].label);
    CHECK(hdp_ask(f.m, &pan, &ans) == HDP_OK);
    CHECK_MSG(ans.best == 1, "the pan view was called \"%s\"", f.m->cat[ans.best].label);
    fixture_free(&f);
}

/* The default ring holds the 50 newest views (the study of docs/core.md,
 * "Stored views per category"), and the ask's nearest-view term searches all
 * of them: the first of 50 views taught is still found at distance 0, and
 * the 51st teach evicts it. */
static void default_ring_keeps_the_50_newest_views_for_the_nearest_term(void)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    cfg.max_categories = 2;
    CHECK_MSG(cfg.max_stored_views == 50, "default max_stored_views %u", cfg.max_stored_views);
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 5) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    synth_draw_view(&w, &shape, 200, cfg.max_view_words, &view_b);
    const hdp_bow first = synth_bow(&view_b);
    CHECK(hdp_teach(f.m, "ring", &first) == HDP_OK);
    hdp_real chi2 = -1;
    const double same = sizeof(hdp_real) == sizeof(float) ? 1e-5 : 1e-9; /* the build's rounding */
    for (uint32_t i = 1; i <= cfg.max_stored_views; i++) {
        CHECK(hdp_nearest_distance(f.m, &first, 0, &chi2) == HDP_OK);
        CHECK_MSG(fabs((double)chi2) < same, "after %u teaches the first view is at %g", i, (double)chi2);
        synth_draw_view(&w, &shape, 200, cfg.max_view_words, &view_a);
        const hdp_bow bow = synth_bow(&view_a);
        CHECK(hdp_teach(f.m, "ring", &bow) == HDP_OK);
    }
    CHECK(hdp_nearest_distance(f.m, &first, 0, &chi2) == HDP_OK);
    CHECK_MSG(chi2 > 1e-3, "after %u teaches the first view is still stored (%g)", cfg.max_stored_views + 1,
              (double)chi2);
    synth_world_free(&w);
    fixture_free(&f);
}

static void stored_views_are_a_bounded_ring(void)
{
    const hdp_config cfg = small_config();
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 3) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    uint32_t expected_updates = 0;
    for (uint32_t i = 0; i < cfg.max_stored_views + 4; i++) {
        synth_draw_view(&w, &shape, 200, cfg.max_view_words, &view_a);
        const hdp_bow bow = synth_bow(&view_a);
        CHECK(hdp_teach(f.m, "ring", &bow) == HDP_OK);
        hdp_category_info info;
        CHECK(hdp_category(f.m, 0, &info) == HDP_OK);
        const uint32_t stored = i + 1 < cfg.max_stored_views ? i + 1 : cfg.max_stored_views;
        CHECK(info.views_stored == stored && info.views_taught == i + 1);
        /* one M-step for the view plus one per replayed stored view */
        const uint32_t replays = (stored - 1) < cfg.replay_views ? stored - 1 : cfg.replay_views;
        expected_updates += 1 + replays;
        CHECK_MSG(info.updates == expected_updates, "after %u teaches: %u updates, want %u", i + 1, info.updates,
                  expected_updates);
    }
    /* the newest view sits just before ring_next */
    const hdpi_category *c = &f.m->cat[0];
    const uint32_t newest = (c->ring_next + cfg.max_stored_views - 1) % cfg.max_stored_views;
    CHECK(c->ring_n[newest] == view_a.n);
    CHECK(memcmp(&c->ring_ids[newest * cfg.max_view_words], view_a.ids, view_a.n * sizeof(uint32_t)) == 0);
    synth_world_free(&w);
    fixture_free(&f);
}

/* ---- failure atomicity ---- */
static void bad_input_changes_nothing(void)
{
    hdp_config cfg = small_config();
    cfg.max_categories = 3;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 8) == 0);
    synth_shape shapes[3];
    for (int i = 0; i < 3; i++)
        shapes[i] = synth_random_shape(&w, 2);
    CHECK(teach_shapes(f.m, &w, shapes, 3, 2, &view_a) == HDP_OK);
    size_t n0;
    unsigned char *before = encode(f.m, &n0);
    CHECK(before);
    synth_draw_view(&w, &shapes[0], 200, cfg.max_view_words, &view_b);
    uint32_t ids[100];
    hdp_real counts[100];
    memcpy(ids, view_b.ids, sizeof(uint32_t) * view_b.n);
    memcpy(counts, view_b.counts, sizeof(hdp_real) * view_b.n);
    const uint32_t n = view_b.n;
    CHECK(n >= 3);
    struct {
        const char *what;
        hdp_status want;
        hdp_status got;
    } r[16];
    int k = 0;
#define TRY(desc, want_status, call)                     \
    do {                                                 \
        r[k].what = desc;                                \
        r[k].want = want_status;                         \
        r[k].got = call;                                 \
        k++;                                             \
    } while (0)
    hdp_bow bow = {ids, counts, n};
    ids[1] = cfg.vocab_size;
    TRY("word id >= V", HDP_ERR_WORD_ID, hdp_teach(f.m, "c0", &bow));
    ids[1] = view_b.ids[1];
    counts[2] = 0;
    TRY("zero count", HDP_ERR_COUNT, hdp_teach(f.m, "c0", &bow));
    counts[2] = -1;
    TRY("negative count", HDP_ERR_COUNT, hdp_correct(f.m, "c1", &bow));
    counts[2] = NAN;
    TRY("NaN count", HDP_ERR_COUNT, hdp_teach(f.m, "c0", &bow));
    counts[2] = view_b.counts[2];
    ids[2] = ids[0];
    TRY("duplicate word", HDP_ERR_WORD_DUPLICATE, hdp_teach(f.m, "c0", &bow));
    ids[2] = view_b.ids[2];
    static uint32_t many_ids[91];
    static hdp_real many_counts[91];
    for (uint32_t i = 0; i < 91; i++) {
        many_ids[i] = i;
        many_counts[i] = 1;
    }
    const hdp_bow too_many = {many_ids, many_counts, 91};
    TRY("more words than the cap", HDP_ERR_VIEW_TOO_MANY_WORDS, hdp_teach(f.m, "c0", &too_many));
    const hdp_bow empty = {ids, counts, 0};
    TRY("empty view", HDP_ERR_VIEW_EMPTY, hdp_teach(f.m, "c0", &empty));
    TRY("label too long", HDP_ERR_LABEL_TOO_LONG, hdp_teach(f.m, "a-label-of-thirty-two-characters", &bow));
    TRY("empty label", HDP_ERR_LABEL_EMPTY, hdp_teach(f.m, "", &bow));
    TRY("full category table", HDP_ERR_TABLE_FULL, hdp_teach(f.m, "fourth", &bow));
    TRY("correct to an unknown label", HDP_ERR_UNKNOWN_LABEL, hdp_correct(f.m, "never-taught", &bow));
    TRY("NULL view", HDP_ERR_NULL, hdp_teach(f.m, "c0", NULL));
    uint32_t ranked[1];
    hdp_real scores[1];
    hdp_answer none = {ranked, scores, 0, 0, 0};
    TRY("answer of no entries", HDP_ERR_BUFFER_SMALL, hdp_ask(f.m, &bow, &none));
    for (int i = 0; i < k; i++)
        CHECK_MSG(r[i].got == r[i].want, "%s: got \"%s\", want \"%s\"", r[i].what, hdp_status_str(r[i].got),
                  hdp_status_str(r[i].want));
    size_t n1;
    unsigned char *after = encode(f.m, &n1);
    CHECK(after && same_bytes(before, n0, after, n1));
    free(before);
    free(after);
    synth_world_free(&w);
    fixture_free(&f);
#undef TRY
}

/* ---- determinism and snapshots ---- */
static void same_seed_same_calls_same_bytes(void)
{
    const hdp_config cfg = small_config();
    fixture a, b;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
    synth_world wa, wb;
    CHECK(synth_world_init(&wa, cfg.vocab_size, 12, 0.1, 0, 77) == 0);
    CHECK(synth_world_init(&wb, cfg.vocab_size, 12, 0.1, 0, 77) == 0);
    synth_shape sa[4], sb[4];
    for (int i = 0; i < 4; i++) {
        sa[i] = synth_random_shape(&wa, 2);
        sb[i] = synth_random_shape(&wb, 2);
    }
    CHECK(teach_shapes(a.m, &wa, sa, 4, 3, &view_a) == HDP_OK);
    CHECK(teach_shapes(b.m, &wb, sb, 4, 3, &view_b) == HDP_OK);
    size_t na, nb;
    unsigned char *ea = encode(a.m, &na), *eb = encode(b.m, &nb);
    CHECK(ea && eb && same_bytes(ea, na, eb, nb));
    free(ea);
    free(eb);
    synth_world_free(&wa);
    synth_world_free(&wb);
    fixture_free(&a);
    fixture_free(&b);
}

static void restored_model_continues_exactly(void)
{
    const hdp_config cfg = small_config();
    fixture a, b;
    CHECK(fixture_init(&a, &cfg) == 0 && fixture_init(&b, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 12, 0.1, 0, 31) == 0);
    synth_shape s[5];
    for (int i = 0; i < 5; i++)
        s[i] = synth_random_shape(&w, 2);
    CHECK(teach_shapes(a.m, &w, s, 4, 3, &view_a) == HDP_OK);
    size_t n;
    unsigned char *snap = encode(a.m, &n);
    CHECK(snap && hdp_decode(b.m, snap, n) == HDP_OK);
    size_t n2;
    unsigned char *again = encode(b.m, &n2);
    CHECK(again && same_bytes(snap, n, again, n2));
    free(again);
    /* the same further calls on both, including a new category */
    const uint64_t rng = w.rng;
    CHECK(teach_shapes(a.m, &w, s, 5, 2, &view_a) == HDP_OK);
    w.rng = rng;
    CHECK(teach_shapes(b.m, &w, s, 5, 2, &view_a) == HDP_OK);
    uint32_t ra[8], rb[8];
    hdp_real sa[8], sb[8];
    hdp_answer aa = {ra, sa, 8, 0, 0}, ab = {rb, sb, 8, 0, 0};
    const hdp_bow bow = synth_bow(&view_a);
    CHECK(hdp_ask(a.m, &bow, &aa) == HDP_OK && hdp_ask(b.m, &bow, &ab) == HDP_OK);
    CHECK(memcmp(ra, rb, sizeof ra[0] * aa.n) == 0 && memcmp(sa, sb, sizeof sa[0] * aa.n) == 0);
    size_t na, nb;
    unsigned char *ea = encode(a.m, &na), *eb = encode(b.m, &nb);
    CHECK(ea && eb && same_bytes(ea, na, eb, nb));
    free(ea);
    free(eb);
    free(snap);
    synth_world_free(&w);
    fixture_free(&a);
    fixture_free(&b);
}

static void write_u32_le(unsigned char *p, uint32_t x)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(x >> (8 * i));
}

static void bad_snapshots_are_rejected_and_change_nothing(void)
{
    const hdp_config cfg = small_config();
    fixture src, dst, other;
    hdp_config other_cfg = cfg;
    other_cfg.vocab_size = other_cfg.max_view_words = 80;
    CHECK(fixture_init(&src, &cfg) == 0 && fixture_init(&dst, &cfg) == 0 && fixture_init(&other, &other_cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 12, 0.1, 0, 13) == 0);
    synth_shape s[3];
    for (int i = 0; i < 3; i++)
        s[i] = synth_random_shape(&w, 2);
    CHECK(teach_shapes(src.m, &w, s, 3, 2, &view_a) == HDP_OK);
    CHECK(teach_shapes(dst.m, &w, s, 2, 1, &view_a) == HDP_OK);
    size_t n, n0;
    unsigned char *snap = encode(src.m, &n), *before = encode(dst.m, &n0);
    unsigned char *bad = malloc(n);
    CHECK(snap && before && bad);
    struct {
        const char *what;
        hdp_status want;
        size_t len;
    } cases[8];
    int k = 0;
    hdp_status got[8];
#define CASE(desc, status, length, mutate)                    \
    do {                                                      \
        memcpy(bad, snap, n);                                 \
        mutate;                                               \
        cases[k].what = desc;                                 \
        cases[k].want = status;                               \
        cases[k].len = length;                                \
        got[k] = hdp_decode(dst.m, bad, length);              \
        k++;                                                  \
    } while (0)
    CASE("truncated", HDP_ERR_SNAP_TRUNCATED, n - 100, (void)0);
    CASE("shorter than a header", HDP_ERR_SNAP_TRUNCATED, 7, (void)0);
    CASE("bad magic", HDP_ERR_SNAP_MAGIC, n, bad[0] = 'X');
    CASE("wrong version", HDP_ERR_SNAP_VERSION, n, bad[4] = 99);
    CASE("flipped payload byte", HDP_ERR_SNAP_CHECKSUM, n, bad[n / 2] ^= 0x10);
    /* a view count of 0 with a valid checksum: inconsistent content */
    /* the first category record: its label, then views_taught, corrections, updates, ring_count */
    const unsigned char *label = memmem(snap, n, "c0\0\0\0\0", 6);
    CHECK(label);
    const size_t ring_count_at = (size_t)(label - snap) + HDP_LABEL_MAX + 12;
    CASE("inconsistent content, valid checksum", HDP_ERR_SNAP_CORRUPT, n,
         (write_u32_le(bad + ring_count_at, 0), write_u32_le(bad + n - 4, hdpi_crc32(bad, n - 4))));
    CASE("stated size below the length", HDP_ERR_SNAP_CORRUPT, n, write_u32_le(bad + 8, (uint32_t)n - 1));
#undef CASE
    for (int i = 0; i < k; i++)
        CHECK_MSG(got[i] == cases[i].want, "%s: got \"%s\", want \"%s\"", cases[i].what, hdp_status_str(got[i]),
                  hdp_status_str(cases[i].want));
    CHECK(hdp_decode(other.m, snap, n) == HDP_ERR_SNAP_VOCAB);
    CHECK(hdp_num_categories(other.m) == 0);
    size_t n1;
    unsigned char *after = encode(dst.m, &n1);
    CHECK(after && same_bytes(before, n0, after, n1));
    CHECK(hdp_decode(dst.m, snap, n) == HDP_OK && hdp_num_categories(dst.m) == 3);
    free(after);
    free(bad);
    free(snap);
    free(before);
    synth_world_free(&w);
    fixture_free(&src);
    fixture_free(&dst);
    fixture_free(&other);
}

/* ---- inspection ---- */
static void status_names_are_the_enumerators(void)
{
    CHECK(strcmp(hdp_status_name(HDP_OK), "HDP_OK") == 0);
    CHECK(strcmp(hdp_status_name(HDP_ERR_COUNT), "HDP_ERR_COUNT") == 0);
    CHECK(strcmp(hdp_status_name(HDP_ERR_NO_TOPICS), "HDP_ERR_NO_TOPICS") == 0);
    CHECK(strcmp(hdp_status_name(HDP_STATUS_COUNT), "HDP_STATUS_UNKNOWN") == 0);
    for (int a = 0; a < HDP_STATUS_COUNT; a++) {
        CHECK_MSG(strncmp(hdp_status_name((hdp_status)a), "HDP_", 4) == 0, "status %d has no name", a);
        for (int b = 0; b < a; b++)
            CHECK_MSG(strcmp(hdp_status_name((hdp_status)a), hdp_status_name((hdp_status)b)) != 0,
                      "statuses %d and %d share a name", a, b);
    }
}

static void stored_views_read_back_oldest_first(void)
{
    const hdp_config cfg = small_config();
    const uint32_t S = cfg.max_stored_views, taught = S + 4;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    synth_world w;
    CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 5) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    synth_view *kept = calloc(taught, sizeof *kept);
    CHECK(kept);
    for (uint32_t i = 0; i < taught; i++) {
        synth_draw_view(&w, &shape, 100 + 10 * i, cfg.max_view_words, &kept[i]);
        const hdp_bow bow = synth_bow(&kept[i]);
        CHECK(hdp_teach(f.m, "ring", &bow) == HDP_OK);
    }
    for (uint32_t j = 0; j < S; j++) {
        const synth_view *want = &kept[taught - S + j];
        hdp_bow got;
        CHECK(hdp_category_view(f.m, 0, j, &got) == HDP_OK);
        CHECK_MSG(got.n == want->n && memcmp(got.ids, want->ids, want->n * sizeof(uint32_t)) == 0 &&
                      memcmp(got.counts, want->counts, want->n * sizeof(hdp_real)) == 0,
                  "stored view %u is not the view taught %u-th", j, taught - S + j + 1);
    }
    hdp_bow none;
    CHECK(hdp_category_view(f.m, 0, S, &none) == HDP_ERR_VIEW_INDEX);
    CHECK(hdp_category_view(f.m, 1, 0, &none) == HDP_ERR_CATEGORY_INDEX);
    free(kept);
    synth_world_free(&w);
    fixture_free(&f);
}

/* Tokens in the stored views of every category (or of category `only`). */
static double stored_tokens(const hdp_model *m, uint32_t only)
{
    double tokens = 0;
    for (uint32_t i = 0; i < hdp_num_categories(m); i++) {
        hdp_category_info info;
        hdp_bow v;
        for (uint32_t j = 0; (only == UINT32_MAX || only == i) && hdp_category(m, i, &info) == HDP_OK &&
                             j < info.views_stored && hdp_category_view(m, i, j, &v) == HDP_OK;
             j++)
            tokens += hdpi_view_tokens(&v);
    }
    return tokens;
}

/* Topics as each method holds them: HDP sticks summing to one over positive
 * Dirichlet rows (gensim's random start may put lambda - eta below 0), LDA counts of exactly the stored tokens, none for BoW. */
static void topics_are_readable_for_every_method(void)
{
    for (int method = 0; method < HDP_METHOD_COUNT; method++) {
        hdp_config cfg = small_config();
        hdp_config_method_default(&cfg, (hdp_method)method);
        cfg.max_topics = 12;
        fixture f;
        CHECK(fixture_init(&f, &cfg) == 0);
        synth_world w;
        CHECK(synth_world_init(&w, cfg.vocab_size, 10, 0.2, 0, 7) == 0);
        synth_shape shapes[2] = {synth_random_shape(&w, 2), synth_random_shape(&w, 2)};
        CHECK(teach_shapes(f.m, &w, shapes, 2, 3, &view_a) == HDP_OK);
        const size_t K = cfg.max_topics, KV = K * cfg.vocab_size;
        hdp_real *weight = calloc(K, sizeof *weight), *word = calloc(KV, sizeof *word); /* BoW writes none */
        CHECK(weight && word);
        const hdp_status st = hdp_category_topics(f.m, 1, weight, word);
        double wsum = 0, vsum = 0, vmin = INFINITY;
        for (size_t k = 0; k < K; k++)
            wsum += weight[k];
        for (size_t i = 0; i < KV; i++)
            vsum += word[i], vmin = fmin(vmin, word[i]);
        const bool shared = method == HDP_METHOD_SHARED_LDA || method == HDP_METHOD_SHARED_HDP;
        const double tol = sizeof(hdp_real) == sizeof(float) ? 1e-5 : 1e-9; /* of the weights' sum */
        if (method == HDP_METHOD_BOW || method == HDP_METHOD_BOW_CATEGORY)
            CHECK(st == HDP_ERR_NO_TOPICS);
        else if (method == HDP_METHOD_LOCAL_HDP || method == HDP_METHOD_SHARED_HDP)
            CHECK_MSG(st == HDP_OK && fabs(wsum - 1) < tol && vmin > 0,
                      "method %d: weights sum %g, least lambda %g", method, wsum, vmin);
        else
            CHECK_MSG(st == HDP_OK && fabs(wsum - 1) < tol && vsum == stored_tokens(f.m, shared ? UINT32_MAX : 1),
                      "method %d: weights sum %g, %g counts for %g stored tokens", method, wsum, vsum,
                      stored_tokens(f.m, shared ? UINT32_MAX : 1));
        CHECK(hdp_category_topics(f.m, 2, weight, word) == HDP_ERR_CATEGORY_INDEX);
        free(weight);
        free(word);
        synth_world_free(&w);
        fixture_free(&f);
    }
}

static void snapshot_config_is_the_writers(void)
{
    hdp_config cfg = small_config();
    cfg.seed = 0x1234567890abcdefull;
    cfg.eta = 0.37;
    cfg.ask.score = HDP_SCORE_HDP_BOUND;
    fixture f;
    CHECK(fixture_init(&f, &cfg) == 0);
    size_t n;
    unsigned char *snap = encode(f.m, &n);
    CHECK(snap);
    hdp_config c, expect = cfg, defaults;
    hdp_config_default(&defaults);
    expect.ask = defaults.ask; /* a snapshot records no ask options */
    CHECK(hdp_snapshot_config(snap, n, &c) == HDP_OK);
    bool same = true;
    CONFIG_FIELDS(SAME_FIELD)
    CHECK_MSG(same, "the config read back differs from the writer's");
    hdp_config untouched = small_config();
    c = untouched;
    snap[40] ^= 1;
    CHECK(hdp_snapshot_config(snap, n, &c) == HDP_ERR_SNAP_CHECKSUM);
    expect = untouched;
    same = true;
    CONFIG_FIELDS(SAME_FIELD)
    CHECK_MSG(same, "a refused snapshot wrote the config");
    CHECK(hdp_snapshot_config(snap, 10, &c) == HDP_ERR_SNAP_TRUNCATED);
    free(snap);
    fixture_free(&f);
}


/* One spelling per name: the core's tables cover every value, each name finds
 * its value, the older spelling with '-' reads too, and nothing else does. */
static void names_are_one_spelling_and_the_old_one_reads(void)
{
    const char *const *tables[4] = {hdp_method_names, hdp_score_names, hdp_replay_names, hdp_rate_names};
    const int counts[4] = {HDP_METHOD_COUNT, HDP_SCORE_COUNT, HDP_REPLAY_COUNT, HDP_RATE_COUNT};
    for (int t = 0; t < 4; t++) {
        for (int i = 0; i < counts[t]; i++) {
            char old[32];
            snprintf(old, sizeof old, "%s", tables[t][i]);
            for (char *c = old; *c; c++)
                *c = *c == '_' ? '-' : *c;
            CHECK_MSG(tables[t][i] && strchr(tables[t][i], '-') == NULL && hdp_name_find(tables[t], tables[t][i]) == i &&
                          hdp_name_find(tables[t], old) == i,
                      "table %d, value %d", t, i);
        }
        CHECK_MSG(tables[t][counts[t]] == NULL, "table %d is not NULL-terminated at its count", t);
    }
    CHECK(strcmp(hdp_method_names[HDP_METHOD_LOCAL_HDP], "local_hdp") == 0);
    CHECK(hdp_name_find(hdp_method_names, "local hdp") == -1 && hdp_name_find(hdp_method_names, "local_hd") == -1 &&
          hdp_name_find(hdp_method_names, "local_hdpx") == -1 && hdp_name_find(hdp_method_names, NULL) == -1);
}

/* ---- ask options are not the snapshot's ---- */
typedef struct asked {
    uint32_t ranked[12];
    hdp_real scores[12];
    uint32_t n, topics_used;
} asked;

static hdp_status ask_into(hdp_model *m, const hdp_bow *view, asked *out)
{
    hdp_answer a = {out->ranked, out->scores, 12, 0, 0};
    hdp_category_info info;
    hdp_status st = hdp_ask(m, view, &a);
    out->n = a.n;
    if (st == HDP_OK)
        st = hdp_category(m, 0, &info);
    out->topics_used = st == HDP_OK ? info.topics_used : 0;
    return st;
}

static bool same_answer(const asked *a, const asked *b)
{
    return a->n == b->n && a->topics_used == b->topics_used &&
           memcmp(a->ranked, b->ranked, a->n * sizeof a->ranked[0]) == 0 &&
           memcmp(a->scores, b->scores, a->n * sizeof a->scores[0]) == 0;
}

/* A snapshot written under the default ask options, decoded by a model made
 * with one of them changed: it loads, encodes to the same bytes, and answers
 * exactly as the writer does once hdp_set_ask gives the writer that option. */
static void snapshot_survives_a_change_of_every_ask_option(void)
{
    hdp_config cfg = small_config();
    fixture src;
    synth_world w;
    CHECK(fixture_init(&src, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 0, 23) == 0);
    synth_shape shapes[3] = {synth_random_shape(&w, 2), synth_random_shape(&w, 2), synth_random_shape(&w, 2)};
    CHECK(teach_shapes(src.m, &w, shapes, 3, 3, &view_a) == HDP_OK);
    synth_draw_view(&w, &shapes[1], 250, cfg.max_view_words, &view_b);
    const hdp_bow probe = synth_bow(&view_b);
    size_t n;
    unsigned char *snap = encode(src.m, &n);
    CHECK(snap);
    asked before;
    CHECK(ask_into(src.m, &probe, &before) == HDP_OK);
    hdp_ask_options changed[8];
    const char *what[8];
    int k = 0;
#define CHANGE(field, value) (changed[k] = cfg.ask, changed[k].field = (value), what[k++] = #field " = " #value)
    CHANGE(score, HDP_SCORE_LDA);
    CHANGE(score, HDP_SCORE_HDP_BOUND);
    CHANGE(nearest_weight, 0.5);
    CHANGE(tolerance, 1e-2);
    CHANGE(max_iter, 3);
    CHANGE(score_tolerance, 0);
    CHANGE(prune_weight, 0);
    CHANGE(topic_threshold, 0.2);
#undef CHANGE
    int differ = 0;
    for (int i = 0; i < k; i++) {
        hdp_config other = cfg;
        other.ask = changed[i];
        fixture dst;
        CHECK(fixture_init(&dst, &other) == 0);
        const hdp_status st = hdp_decode(dst.m, snap, n);
        size_t n2 = 0;
        unsigned char *again = st == HDP_OK ? encode(dst.m, &n2) : NULL;
        asked theirs = {0}, mine = {0};
        CHECK(hdp_set_ask(src.m, &changed[i]) == HDP_OK);
        const hdp_status a1 = ask_into(dst.m, &probe, &theirs), a2 = ask_into(src.m, &probe, &mine);
        CHECK_MSG(st == HDP_OK && again && same_bytes(snap, n, again, n2) && a1 == HDP_OK && a2 == HDP_OK &&
                      same_answer(&theirs, &mine),
                  "%s: decode \"%s\", same bytes %d, same answer %d", what[i], hdp_status_str(st),
                  again && same_bytes(snap, n, again, n2), same_answer(&theirs, &mine));
        differ += !same_answer(&theirs, &before);
        free(again);
        fixture_free(&dst);
    }
    /* the options were in force: most of them change the answer */
    CHECK_MSG(differ >= 6, "only %d of %d ask options changed the answer", differ, k);
    CHECK(hdp_set_ask(src.m, &cfg.ask) == HDP_OK);
    asked back;
    CHECK(ask_into(src.m, &probe, &back) == HDP_OK && same_answer(&back, &before));
    hdp_ask_options bad = cfg.ask;
    bad.prune_weight = 2;
    CHECK(hdp_set_ask(src.m, &bad) == HDP_ERR_CFG_THRESHOLD &&
          hdp_model_config(src.m)->ask.prune_weight == cfg.ask.prune_weight);
    free(snap);
    synth_world_free(&w);
    fixture_free(&src);
}

/* ---- version-1 snapshots (tests/ref/snap_v1, written by the version-1 core) ---- */
static unsigned char *read_all(const char *path, size_t *bytes)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = f ? malloc(1 << 16) : NULL;
    *bytes = buf ? fread(buf, 1, 1 << 16, f) : 0;
    if (f)
        fclose(f);
    return buf;
}

/* One line of a fixture's answers: the view, then the labels it ranked. */
static bool read_answer(FILE *f, uint32_t *ids, hdp_real *counts, uint32_t *n, char labels[][HDP_LABEL_MAX])
{
    if (fscanf(f, "%u", n) != 1 || *n > 16)
        return false;
    for (uint32_t i = 0; i < *n; i++) {
        double c;
        if (fscanf(f, " %u:%lf", &ids[i], &c) != 2)
            return false;
        counts[i] = (hdp_real)c;
    }
    return fscanf(f, " -> %31s %31s %31s", labels[0], labels[1], labels[2]) == 3;
}

/* Snapshots of format version 1 load for every method whose layout version 2
 * kept, and answer as the version-1 core did; the shared HDP's, whose layout
 * and learning changed, is refused as a version this build does not read. */
static void v1_snapshots_load_where_the_layout_did_not_change(void)
{
    const char *const names[] = {"local_hdp", "local_lda", "shared_lda", "bow", "shared_hdp"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        char path[128];
        snprintf(path, sizeof path, "tests/ref/snap_v1/%s.hdps", names[k]);
        size_t n;
        unsigned char *snap = read_all(path, &n);
        CHECK_MSG(snap && n > 16 && snap[4] == 1, "%s: not a version-1 snapshot (run from the tree's root)", path);
        hdp_config cfg;
        const hdp_status st = hdp_snapshot_config(snap, n, &cfg);
        /* the shared HDP's is refused in any build; the others, written by a
         * double build, are refused by a float build as another real type */
        const hdp_status refusal = k == 4 ? HDP_ERR_SNAP_VERSION : HDP_ERR_SNAP_CONFIG;
        if (k == 4 || sizeof(hdp_real) != 8) {
            CHECK_MSG(st == refusal, "%s: \"%s\"", names[k], hdp_status_str(st));
            free(snap);
            continue;
        }
        cfg.ask.score = HDP_SCORE_LDA; /* the version-1 core's default */
        fixture f, g;
        CHECK_MSG(st == HDP_OK && fixture_init(&f, &cfg) == 0, "%s: \"%s\"", names[k], hdp_status_str(st));
        const hdp_status dec = hdp_decode(f.m, snap, n);
        CHECK_MSG(dec == HDP_OK && hdp_num_categories(f.m) == 3, "%s: decode \"%s\"", names[k], hdp_status_str(dec));
        snprintf(path, sizeof path, "tests/ref/snap_v1/%s.answers", names[k]);
        FILE *a = fopen(path, "r");
        uint32_t ids[16], nw, ranked[4];
        hdp_real counts[16], scores[4];
        char labels[3][HDP_LABEL_MAX];
        int lines = 0, agree = 0;
        while (a && read_answer(a, ids, counts, &nw, labels)) {
            const hdp_bow v = {ids, counts, nw};
            hdp_answer ans = {ranked, scores, 4, 0, 0};
            hdp_category_info info;
            bool same = hdp_ask(f.m, &v, &ans) == HDP_OK && ans.n == 3;
            for (uint32_t i = 0; same && i < 3; i++)
                same = hdp_category(f.m, ans.ranked[i], &info) == HDP_OK && strcmp(info.label, labels[i]) == 0;
            lines++;
            agree += same;
        }
        if (a)
            fclose(a);
        CHECK_MSG(lines == 3 && agree == lines, "%s: %d of %d answers as the version-1 core's", names[k], agree, lines);
        /* migrated: it encodes as this version and reads back to the same bytes */
        size_t n1, n2;
        unsigned char *v4 = encode(f.m, &n1);
        CHECK(v4 && v4[4] == HDP_SNAPSHOT_VERSION && fixture_init(&g, &cfg) == 0 && hdp_decode(g.m, v4, n1) == HDP_OK);
        unsigned char *again = encode(g.m, &n2);
        CHECK(again && same_bytes(v4, n1, again, n2));
        free(again);
        free(v4);
        free(snap);
        fixture_free(&g);
        fixture_free(&f);
    }
}

/* ---- the teach schedule and the ask shortcuts (docs/core.md, the study) ---- */

/* Teaches n views of one shape to "c0"; views[i] keeps view i. */
static void teach_views(hdp_model *m, synth_world *w, const synth_shape *shape, uint32_t n, synth_view *views)
{
    for (uint32_t i = 0; i < n; i++) {
        synth_draw_view(w, shape, 100 + 10 * i, m->cfg.max_view_words, &views[i]);
        const hdp_bow bow = synth_bow(&views[i]);
        if (hdp_teach(m, "c0", &bow) != HDP_OK)
            return;
    }
}

/* The stored view in slot is views[i]: same first word and length. */
static int slot_holds(const hdp_model *m, uint32_t slot, const synth_view *v)
{
    const hdp_bow b = hdpi_ring_view(m, &m->cat[0], slot);
    return b.n == v->n && b.ids[0] == v->ids[0] && b.counts[0] == v->counts[0];
}

static synth_view plan_views[5];

/* Ring of 4 holding views 0..3, teaching view 4 (view 0 is then evicted). */
static void replay_plans_follow_the_order(void)
{
    synth_world w;
    CHECK(synth_world_init(&w, 90, 8, 0.2, 0, 3) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    const hdp_replay orders[3] = {HDP_REPLAY_NEWEST, HDP_REPLAY_NEW_LAST, HDP_REPLAY_RANDOM};
    for (int o = 0; o < 3; o++) {
        hdp_config cfg = small_config();
        cfg.max_stored_views = 4;
        cfg.replay_views = orders[o] == HDP_REPLAY_RANDOM ? 3 : 2;
        cfg.replay_order = orders[o];
        fixture f;
        CHECK(fixture_init(&f, &cfg) == 0);
        w.rng = 11;
        teach_views(f.m, &w, &shape, 4, plan_views);
        uint32_t plan[5];
        const uint32_t n = hdpi_pass_plan(f.m, &f.m->cat[0], plan);
        if (orders[o] == HDP_REPLAY_NEWEST)
            CHECK(n == 3 && plan[0] == HDPI_NEW_VIEW && slot_holds(f.m, plan[1], &plan_views[3]) &&
                  slot_holds(f.m, plan[2], &plan_views[2]));
        if (orders[o] == HDP_REPLAY_NEW_LAST)
            CHECK(n == 3 && slot_holds(f.m, plan[0], &plan_views[2]) && slot_holds(f.m, plan[1], &plan_views[3]) &&
                  plan[2] == HDPI_NEW_VIEW);
        if (orders[o] == HDP_REPLAY_RANDOM) {
            CHECK(n == 4 && plan[3] == HDPI_NEW_VIEW);
            uint32_t seen = 0, again[5];
            for (uint32_t i = 0; i < 3; i++) {
                CHECK_MSG(!slot_holds(f.m, plan[i], &plan_views[0]), "the view a full ring evicts is replayed");
                seen |= 1u << plan[i];
            }
            CHECK(__builtin_popcount(seen) == 3);
            CHECK(hdpi_pass_plan(f.m, &f.m->cat[0], again) == n && memcmp(again, plan, sizeof plan[0] * n) == 0);
        }
        fixture_free(&f);
    }
    synth_world_free(&w);
}

/* Each teach is teach_passes passes of its plan; per_view keeps one rho per teach. */
static void teach_updates_and_rate_follow_the_schedule(void)
{
    synth_world w;
    CHECK(synth_world_init(&w, 90, 8, 0.2, 0, 5) == 0);
    const synth_shape shape = synth_random_shape(&w, 2);
    for (int rate = 0; rate < HDP_RATE_COUNT; rate++) {
        hdp_config cfg = small_config();
        cfg.replay_views = 2;
        cfg.teach_passes = 3;
        cfg.rate_step = (hdp_rate)rate;
        fixture f;
        CHECK(fixture_init(&f, &cfg) == 0);
        teach_views(f.m, &w, &shape, 4, plan_views);
        hdp_category_info info;
        CHECK(hdp_category(f.m, 0, &info) == HDP_OK);
        CHECK_MSG(info.updates == 3 * (1 + 2 + 3 + 3), "updates %u", info.updates); /* plans of 1, 2, 3, 3 views */
        const double t = rate == HDP_RATE_PER_VIEW ? 4.0 : info.updates;
        CHECK(fabs(hdpi_rho(f.m, &f.m->cat[0]) - pow(cfg.tau0 + t + 1.0, -cfg.kappa)) < 1e-15);
        fixture_free(&f);
    }
    synth_world_free(&w);
}

static synth_view shapes_views[3];

/* An ambiguous view (a 55 / 45 mixture of the two shapes) that "c0" claims,
 * corrected to "c1": afterwards c1 wins it, under the shipped score; under
 * the paper's score (the topics alone) only at Wang's fast rate (tau0 1,
 * kappa 0.6). At the shipped gensim rate one correction moves c1's topics by
 * 1/65 of a view's weight and the paper's score still says c0 (measured:
 * c1 -1300.4, c0 -1252.8): the stored view's nearest-view term is what makes
 * the correction take at once (docs/core.md, "Learning rate"). */
static void correction_moves_the_view_to_its_category(void)
{
    const hdp_score scores[2] = {HDP_SCORE_LDA_NEAREST, HDP_SCORE_LDA};
    for (int sc = 0; sc < 2; sc++) {
        hdp_config cfg = small_config();
        cfg.ask.score = scores[sc];
        if (scores[sc] == HDP_SCORE_LDA) {
            cfg.tau0 = 1.0;
            cfg.kappa = 0.6;
        }
        fixture f;
        synth_world w;
        CHECK(fixture_init(&f, &cfg) == 0 && synth_world_init(&w, 90, 10, 0.2, 0, 17) == 0);
        synth_shape shapes[2] = {synth_random_shape(&w, 2), synth_random_shape(&w, 2)};
        CHECK(teach_shapes(f.m, &w, shapes, 2, 4, &view_a) == HDP_OK);
        synth_shape mix = {4, {0}, {0}};
        for (uint32_t i = 0; i < 2; i++)
            for (uint32_t k = 0; k < 2; k++) {
                mix.topic[2 * i + k] = shapes[i].topic[k];
                mix.weight[2 * i + k] = (i == 0 ? 0.55 : 0.45) * shapes[i].weight[k];
            }
        synth_draw_view(&w, &mix, 300, cfg.max_view_words, &shapes_views[0]);
        const hdp_bow x = synth_bow(&shapes_views[0]);
        uint32_t ranked[2], c1;
        hdp_real s[2];
        hdp_answer a = {ranked, s, 2, 0, 0};
        CHECK(hdp_find(f.m, "c1", &c1) == HDP_OK);
        CHECK_MSG(hdp_ask(f.m, &x, &a) == HDP_OK && a.best != c1, "score %d: c1 wins before", (int)scores[sc]);
        CHECK(hdp_correct(f.m, "c1", &x) == HDP_OK);
        CHECK(hdp_ask(f.m, &x, &a) == HDP_OK);
        CHECK_MSG(a.best == c1, "score %d: after the correction c1 scores %g, c0 %g", (int)scores[sc],
                  s[ranked[0] == c1 ? 0 : 1], s[ranked[0] == c1 ? 1 : 0]);
        synth_world_free(&w);
        fixture_free(&f);
    }
}

/* The shipped shortcuts of ask (topics pruned below ask_prune_weight, the
 * score-based stop) depart from the exact LDA score by a bounded amount and
 * never change the best label on well-separated categories. */
static void exact_and_pruned_ask_agree(void)
{
    hdp_config cfg = small_config(), exact_cfg;
    cfg.ask.score = HDP_SCORE_LDA;
    exact_cfg = cfg;
    exact_cfg.ask.prune_weight = 0;
    exact_cfg.ask.score_tolerance = 0;
    fixture f, e;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && fixture_init(&e, &exact_cfg) == 0);
    CHECK(synth_world_init(&w, 90, 12, 0.1, 1, 23) == 0);
    synth_shape shapes[4];
    for (int i = 0; i < 4; i++)
        shapes[i] = synth_random_shape(&w, 2);
    const uint64_t rng = w.rng;
    CHECK(teach_shapes(f.m, &w, shapes, 4, 5, &view_a) == HDP_OK);
    w.rng = rng;
    CHECK(teach_shapes(e.m, &w, shapes, 4, 5, &view_a) == HDP_OK);
    double worst = 0;
    for (int t = 0; t < 20; t++) {
        synth_draw_view(&w, &shapes[t % 4], 200, cfg.max_view_words, &view_b);
        const hdp_bow x = synth_bow(&view_b);
        uint32_t rf[4], re[4];
        hdp_real sf[4], se[4];
        hdp_answer af = {rf, sf, 4, 0, 0}, ae = {re, se, 4, 0, 0};
        CHECK(hdp_ask(f.m, &x, &af) == HDP_OK && hdp_ask(e.m, &x, &ae) == HDP_OK);
        CHECK_MSG(af.best == ae.best, "view %d: pruned says %u, exact %u", t, af.best, ae.best);
        worst = fmax(worst, fabs(sf[0] - se[0]) / fabs(se[0]));
    }
    CHECK_MSG(worst < 0.01, "the best score departs from the exact one by %g (relative)", worst);
    synth_world_free(&w);
    fixture_free(&f);
    fixture_free(&e);
}


/* The shipped teach truncation (estep_prune_weight) departs from gensim's
 * exact E-step (the reference test's mode) by a bounded amount, measured
 * where it matters: the topics' own score (the paper's, no nearest-view term)
 * of fresh views differs by under 0.02 nats per token (measured: 0.0078 at the
 * shipped rate, 0.0015 at Wang's tau0 1, kappa 0.6; a prune weight of 0.2
 * gives 0.31), and every answer is the same. Topic by topic the lambdas
 * differ by about 3.5 % of their mass at gensim's slow rate (9e-5 at Wang's):
 * the slow rate keeps more of the random start in the tail topics, whose
 * tiny responsibilities the truncation drops; they weigh little in the score. */
static void teach_truncation_departs_from_exact_by_under_2e2_nats(void)
{
    hdp_config cfg = small_config(), exact_cfg;
    cfg.ask.score = HDP_SCORE_LDA;
    exact_cfg = cfg;
    exact_cfg.estep_prune_weight = 0;
    CHECK(cfg.estep_prune_weight > 0);
    fixture f, e;
    synth_world w;
    CHECK(fixture_init(&f, &cfg) == 0 && fixture_init(&e, &exact_cfg) == 0);
    CHECK(synth_world_init(&w, 90, 12, 0.2, 0, 29) == 0);
    synth_shape shapes[3] = {synth_random_shape(&w, 3), synth_random_shape(&w, 3), synth_random_shape(&w, 3)};
    const uint64_t rng = w.rng;
    CHECK(teach_shapes(f.m, &w, shapes, 3, 6, &view_a) == HDP_OK);
    w.rng = rng;
    CHECK(teach_shapes(e.m, &w, shapes, 3, 6, &view_a) == HDP_OK);
    double worst = 0;
    int same = 0;
    for (int k = 0; k < 30; k++) {
        synth_draw_view(&w, &shapes[k % 3], 200, cfg.max_view_words, &view_b);
        const hdp_bow x = synth_bow(&view_b);
        uint32_t rf[3], re[3];
        hdp_real sf[3], se[3], tokens = 0;
        hdp_answer af = {rf, sf, 3, 0, 0}, ae = {re, se, 3, 0, 0};
        CHECK(hdp_ask(f.m, &x, &af) == HDP_OK && hdp_ask(e.m, &x, &ae) == HDP_OK);
        for (uint32_t i = 0; i < x.n; i++)
            tokens += x.counts[i];
        for (uint32_t i = 0; i < 3; i++)
            for (uint32_t j = 0; j < 3; j++)
                if (rf[i] == re[j])
                    worst = fmax(worst, fabs((double)(sf[i] - se[j])) / tokens);
        same += af.best == ae.best;
    }
    printf("# teach truncation: worst score departure %.3g nats per token, %d of 30 answers the same\n", worst, same);
    CHECK_MSG(worst < 2e-2 && same == 30, "departure %g nats per token, %d of 30 the same", worst, same);
    synth_world_free(&w);
    fixture_free(&f);
    fixture_free(&e);
}

/* HDP_SCORE_LDA_NEAREST is the paper's LDA score per token plus a distance
 * term: at nearest_weight 0 it is exactly the LDA score over the tokens, and
 * a category holding the asked view gains exactly nothing from the term. */
static void nearest_score_is_the_lda_score_per_token_plus_a_distance(void)
{
    hdp_config lda = small_config(), near;
    lda.ask.score = HDP_SCORE_LDA;
    near = lda;
    near.ask.score = HDP_SCORE_LDA_NEAREST;
    near.ask.nearest_weight = 0;
    fixture f, g;
    synth_world w;
    CHECK(fixture_init(&f, &lda) == 0 && fixture_init(&g, &near) == 0);
    CHECK(synth_world_init(&w, 90, 10, 0.2, 0, 31) == 0);
    synth_shape shapes[3] = {synth_random_shape(&w, 2), synth_random_shape(&w, 2), synth_random_shape(&w, 2)};
    const uint64_t rng = w.rng;
    CHECK(teach_shapes(f.m, &w, shapes, 3, 3, &view_a) == HDP_OK);
    w.rng = rng;
    CHECK(teach_shapes(g.m, &w, shapes, 3, 3, &view_a) == HDP_OK);
    const hdp_bow x = synth_bow(&view_a); /* the last view taught, stored in c2 */
    double tokens = 0;
    for (uint32_t n = 0; n < x.n; n++)
        tokens += x.counts[n];
    uint32_t rf[3], rg[3];
    hdp_real sf[3], sg[3];
    hdp_answer af = {rf, sf, 3, 0, 0}, ag = {rg, sg, 3, 0, 0};
    CHECK(hdp_ask(f.m, &x, &af) == HDP_OK && hdp_ask(g.m, &x, &ag) == HDP_OK);
    const double tol = sizeof(hdp_real) == sizeof(float) ? 1e-6 : 1e-12; /* the build's precision */
    for (uint32_t i = 0; i < 3; i++)
        CHECK_MSG(rf[i] == rg[i] && fabs(sf[i] / tokens - sg[i]) <= tol * fabs(sg[i]), "rank %u: %g vs %g", i,
                  sf[i] / tokens, (double)sg[i]);
    synth_world_free(&w);
    fixture_free(&f);
    fixture_free(&g);
}

int main(void)
{
    RUN(method_defaults_differ_only_where_documented);
    RUN(config_rejects_each_invalid_field);
    RUN(status_strings_are_distinct);
    RUN(arena_size_is_exact_and_respected);
    RUN(bound_never_decreases_after_third_iteration);
    RUN(prior_terms_left_out_for_three_iterations);
    RUN(learns_ten_synthetic_categories);
    RUN(three_shapes_use_more_topics_than_one);
    RUN(one_view_per_category_is_recognised);
    RUN(stored_views_are_a_bounded_ring);
    RUN(default_ring_keeps_the_50_newest_views_for_the_nearest_term);
    RUN(bad_input_changes_nothing);
    RUN(same_seed_same_calls_same_bytes);
    RUN(restored_model_continues_exactly);
    RUN(bad_snapshots_are_rejected_and_change_nothing);
    RUN(status_names_are_the_enumerators);
    RUN(stored_views_read_back_oldest_first);
    RUN(topics_are_readable_for_every_method);
    RUN(snapshot_config_is_the_writers);
    RUN(snapshot_survives_a_change_of_every_ask_option);
    RUN(names_are_one_spelling_and_the_old_one_reads);
    RUN(v1_snapshots_load_where_the_layout_did_not_change);
    RUN(replay_plans_follow_the_order);
    RUN(teach_updates_and_rate_follow_the_schedule);
    RUN(correction_moves_the_view_to_its_category);
    RUN(exact_and_pruned_ask_agree);
    RUN(teach_truncation_departs_from_exact_by_under_2e2_nats);
    RUN(nearest_score_is_the_lda_score_per_token_plus_a_distance);
    CHECK_EXIT();
}
