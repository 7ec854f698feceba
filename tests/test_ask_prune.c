/* The pruned ask (hdp_answer capacity below the categories): on random
 * models and views its n entries are the exhaustive ask's first n, the same
 * categories, order and scores; it scores fewer categories than there are;
 * and every category's upper bounds (the first and the refined one) are at
 * least its exact score (white-box: the method's bound, refine and score,
 * libhdp/internal.h). */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "internal.h"
#include "support/synth.h"

enum { MODELS = 6, MAX_CATS = 24, ASKS = 30, VOCAB = 90 };

typedef struct fixture {
    void *arena;
    hdp_model *m;
    synth_world w;
} fixture;

static hdp_config config_of(uint32_t seed)
{
    hdp_config c;
    hdp_config_default(&c); /* the shipped score, HDP_SCORE_LDA_NEAREST */
    c.max_categories = MAX_CATS;
    c.max_topics = 20 + 10 * (seed % 3);
    c.vocab_size = VOCAB;
    c.max_view_words = VOCAB;
    c.max_stored_views = 4 + 3 * (seed % 4);
    c.ask.prune_weight = seed % 2 ? 0.0 : c.ask.prune_weight; /* every topic active, or the shipped pruning */
    c.seed = seed;
    return c;
}

/* A model of 8 to MAX_CATS categories of 1 to 3 shapes each, 2 to 9 views taught a category. */
static int fixture_init(fixture *f, uint32_t seed)
{
    const hdp_config cfg = config_of(seed);
    const size_t bytes = hdp_arena_bytes(&cfg);
    f->arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    if (!f->arena || hdp_init(&cfg, f->arena, bytes, &f->m) != HDP_OK ||
        synth_world_init(&f->w, VOCAB, 30, 0.1, 0, 1000 + seed))
        return -1;
    const uint32_t cats = 8 + synth_uniform(&f->w, MAX_CATS - 7);
    for (uint32_t c = 0; c < cats; c++) {
        synth_shape shapes[3];
        const uint32_t n_shapes = 1 + synth_uniform(&f->w, 3);
        for (uint32_t s = 0; s < n_shapes; s++)
            shapes[s] = synth_random_shape(&f->w, 1 + synth_uniform(&f->w, 2));
        char label[16];
        snprintf(label, sizeof label, "c%u", c);
        for (uint32_t v = 0, views = 2 + synth_uniform(&f->w, 8); v < views; v++) {
            synth_view view;
            synth_draw_view(&f->w, &shapes[v % n_shapes], 50 + synth_uniform(&f->w, 300), VOCAB, &view);
            const hdp_bow b = synth_bow(&view);
            if (hdp_teach(f->m, label, &b) != HDP_OK)
                return -1;
        }
    }
    return 0;
}

static void fixture_free(fixture *f)
{
    synth_world_free(&f->w);
    free(f->arena);
}

/* A random view: of a new shape of the world's topics, or of uniform words. */
static hdp_bow random_view(fixture *f, synth_view *view)
{
    const synth_shape shape = synth_random_shape(&f->w, 1 + synth_uniform(&f->w, 3));
    synth_draw_view(&f->w, &shape, 20 + synth_uniform(&f->w, 400), VOCAB, view);
    return synth_bow(view);
}

/* For capacities 1, 2, 3, 5 and C - 1: the pruned answer is the exhaustive
 * one's prefix, to the bit; returns the categories the top-1 asks scored. */
static int same_as_exhaustive(fixture *f, const hdp_bow *view, uint32_t *scored)
{
    const uint32_t C = hdp_num_categories(f->m), caps[5] = {1, 2, 3, 5, C - 1};
    uint32_t ranked_all[MAX_CATS], ranked[MAX_CATS];
    hdp_real scores_all[MAX_CATS], scores[MAX_CATS];
    hdp_answer all = {ranked_all, scores_all, MAX_CATS, 0, 0};
    if (hdp_ask(f->m, view, &all) != HDP_OK || all.n != C)
        return 0;
    for (int k = 0; k < 5; k++) {
        hdp_answer top = {ranked, scores, caps[k], 0, 0};
        if (hdp_ask(f->m, view, &top) != HDP_OK || top.n != caps[k] || top.best != all.best)
            return 0;
        if (memcmp(ranked, ranked_all, sizeof ranked[0] * top.n) != 0 ||
            memcmp(scores, scores_all, sizeof scores[0] * top.n) != 0)
            return 0;
        if (k == 0)
            *scored += f->m->s.evaluated;
    }
    return 1;
}

static void prune_matches_exhaustive(void)
{
    uint32_t asked = 0, scored = 0, cats = 0;
    for (uint32_t seed = 1; seed <= MODELS; seed++) {
        fixture f;
        CHECK(fixture_init(&f, seed) == 0);
        for (hdp_score sc = HDP_SCORE_LDA; sc <= HDP_SCORE_LDA_NEAREST; sc += HDP_SCORE_LDA_NEAREST) {
            hdp_ask_options ask = hdp_model_config(f.m)->ask;
            ask.score = sc;
            CHECK(hdp_set_ask(f.m, &ask) == HDP_OK);
            for (uint32_t a = 0; a < ASKS; a++) {
                synth_view v;
                const hdp_bow view = random_view(&f, &v);
                CHECK_MSG(same_as_exhaustive(&f, &view, &scored), "model %u, score %s, view %u: not the exhaustive answer",
                          seed, hdp_score_names[sc], a);
                asked++;
                cats += hdp_num_categories(f.m);
            }
        }
        fixture_free(&f);
    }
    /* the bounds prune: a top-1 ask scores well under every category */
    printf("# pruned top-1 ask: %u of %u categories scored (%.1f%%)\n", scored, cats, 100.0 * scored / cats);
    CHECK(asked == MODELS * 2 * ASKS && scored < cats / 2);
}

/* Every category's bound against its exact score, for every view asked. */
static void bound_is_a_bound(void)
{
    const hdpi_method_ops *ops = &hdpi_local_hdp_ops;
    uint32_t checked = 0;
    for (uint32_t seed = 1; seed <= MODELS; seed++) {
        fixture f;
        CHECK(fixture_init(&f, seed) == 0);
        hdp_model *m = f.m;
        for (hdp_score sc = HDP_SCORE_LDA; sc <= HDP_SCORE_LDA_NEAREST; sc += HDP_SCORE_LDA_NEAREST) {
            hdp_ask_options ask = hdp_model_config(m)->ask;
            ask.score = sc;
            CHECK(hdp_set_ask(m, &ask) == HDP_OK);
            for (uint32_t a = 0; a < ASKS; a++) {
                synth_view v;
                const hdp_bow view = random_view(&f, &v);
                CHECK(hdpi_check_view(m, &view) == HDP_OK);
                ops->prepare(m, &view);
                for (uint32_t i = 0; i < m->n_categories; i++) {
                    const hdpi_category *c = &m->cat[i];
                    const double exact = ops->score(m, c, &view), upper = ops->bound(m, c, &view);
                    CHECK_MSG(isfinite(upper) && exact <= upper, "model %u, %s, view %u, category %u: score %.17g > bound %.17g",
                              seed, hdp_score_names[sc], a, i, exact, upper);
                    /* the second bound: between the score and the first, and the score
                     * after it (from the distance it kept) the same to the bit */
                    const double refined = ops->refine(m, c, &view), after = ops->score(m, c, &view);
                    CHECK_MSG(exact <= refined && (sc != HDP_SCORE_LDA_NEAREST || refined <= upper) && after == exact,
                              "model %u, %s, view %u, category %u: score %.17g, refined %.17g, bound %.17g, "
                              "score after refine %.17g",
                              seed, hdp_score_names[sc], a, i, exact, refined, upper, after);
                    const double chi2 = hdpi_nearest_chi2(m, c), lower = hdpi_nearest_lower(m, c, &view);
                    CHECK_MSG(sc != HDP_SCORE_LDA_NEAREST || lower <= chi2,
                              "category %u: nearest distance %.17g < its lower bound %.17g", i, chi2, lower);
                    checked++;
                }
            }
        }
        fixture_free(&f);
    }
    CHECK(checked > MODELS * 2 * ASKS * 8 - 1);
}

int main(void)
{
    RUN(prune_matches_exhaustive);
    RUN(bound_is_a_bound);
    CHECK_EXIT();
}
