/* Local-HDP, the paper's method: one online HDP per category (online_hdp.c).
 * Teach runs the pass plan of Algorithm 1 over the new view and replayed
 * stored ones; ask scores the view against each category's converted LDA
 * (lda.c), with the nearest stored view's distance (ring.c) in the shipped
 * score, and bounds that score from above for the pruned ask (model.c). */
#include "internal.h"

#include <string.h>

static void slot_init(const hdp_model *m, hdpi_category *c, uint64_t key)
{
    hdpi_topics_init(m, c, key, 1.0);
}

/* Up to replay_views stored views besides the one being taught, as ring
 * slots, newest first: those still stored after this teach (a full ring
 * evicts its oldest). */
static uint32_t others_newest_first(const hdp_model *m, const hdpi_category *c, uint32_t *slots)
{
    const uint32_t S = m->cfg.max_stored_views;
    const uint32_t kept = c->ring_count < S ? c->ring_count : S - 1;
    const uint32_t n = m->cfg.replay_views < kept ? m->cfg.replay_views : kept;
    for (uint32_t r = 0; r < n; r++)
        slots[r] = (c->ring_next + S - 1 - r) % S;
    return n;
}

/* replay_views of the kept views in a random order (a partial Fisher-Yates
 * shuffle), seeded by the category's stream (its label) and its teach count. */
static uint32_t others_random(const hdp_model *m, const hdpi_category *c, uint32_t *slots)
{
    const uint32_t S = m->cfg.max_stored_views;
    const uint32_t kept = c->ring_count < S ? c->ring_count : S - 1;
    const uint32_t n = m->cfg.replay_views < kept ? m->cfg.replay_views : kept;
    uint64_t rng = hdpi_label_key(m, c->label) ^ ((uint64_t)c->views_taught << 32);
    for (uint32_t r = 0; r < kept; r++)
        slots[r] = (c->ring_next + S - 1 - r) % S;
    for (uint32_t r = 0; r < n; r++) {
        const uint32_t j = r + (uint32_t)(hdpi_rng_next(&rng) % (kept - r));
        const uint32_t t = slots[r];
        slots[r] = slots[j];
        slots[j] = t;
    }
    return n;
}

#define NEW_VIEW HDPI_NEW_VIEW
uint32_t hdpi_pass_plan(const hdp_model *m, const hdpi_category *c, uint32_t *plan)
{
    switch (m->cfg.replay_order) {
    case HDP_REPLAY_NEW_LAST: {
        uint32_t n = others_newest_first(m, c, plan + 1);
        for (uint32_t i = 0; i < n; i++)
            plan[i] = plan[n - i];
        plan[n] = NEW_VIEW;
        return n + 1;
    }
    case HDP_REPLAY_RANDOM: {
        const uint32_t n = others_random(m, c, plan);
        plan[n] = NEW_VIEW;
        return n + 1;
    }
    default:
        plan[0] = NEW_VIEW;
        return 1 + others_newest_first(m, c, plan + 1);
    }
}

/* The category's learned state, kept in scratch while a teach runs. */
static void save_topics(hdp_model *m, const hdpi_category *c)
{
    const size_t K = m->cfg.max_topics, V = m->cfg.vocab_size;
    memcpy(m->s.keep_lambda, c->lambda, sizeof(hdp_real) * K * V);
    memcpy(m->s.keep_sums, c->lambda_sum, sizeof(hdp_real) * K);
    memcpy(m->s.keep_sums + K, c->stick_ss, sizeof(hdp_real) * K);
    m->s.keep_updates = c->updates;
}

static void restore_topics(hdp_model *m, hdpi_category *c)
{
    const size_t K = m->cfg.max_topics, V = m->cfg.vocab_size;
    memcpy(c->lambda, m->s.keep_lambda, sizeof(hdp_real) * K * V);
    memcpy(c->lambda_sum, m->s.keep_sums, sizeof(hdp_real) * K);
    memcpy(c->stick_ss, m->s.keep_sums + K, sizeof(hdp_real) * K);
    c->updates = m->s.keep_updates;
    hdpi_refresh(m, c);
}

/* teach_passes passes of the plan; all of them or none (on a non-finite
 * result the category is restored and the view not stored). */
static hdp_status teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    uint32_t *plan = m->s.plan;
    const uint32_t n = hdpi_pass_plan(m, c, plan);
    save_topics(m, c);
    for (uint32_t pass = 0; pass < m->cfg.teach_passes; pass++)
        for (uint32_t i = 0; i < n; i++) {
            const hdp_bow stored = plan[i] == NEW_VIEW ? *view : hdpi_ring_view(m, c, plan[i]);
            if (hdpi_update(m, c, &stored, scale) != HDP_OK) {
                restore_topics(m, c);
                return HDP_ERR_NUMERIC;
            }
        }
    hdpi_ring_store(m, c, view);
    hdpi_refresh(m, c);
    return HDP_OK;
}

double hdpi_nearest_score(const hdp_model *m, double lda_score, double chi2)
{
    return lda_score / m->s.view_tokens - m->cfg.ask.nearest_weight * chi2;
}

static hdp_real score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    if (m->cfg.ask.score == HDP_SCORE_LDA)
        return hdpi_lda_score(m, c, view, NULL);
    if (m->cfg.ask.score == HDP_SCORE_LDA_NEAREST) {
        const double chi2 = m->s.chi2_of == c ? m->s.chi2 : hdpi_nearest_chi2(m, c);
        return (hdp_real)hdpi_nearest_score(m, hdpi_lda_score(m, c, view, NULL), chi2);
    }
    hdpi_category_expectations(m, c, view);
    return hdpi_view_estep(m, view, NULL).bound;
}

/* An upper bound of score() for the LDA scores: hdpi_lda_upper, and for the
 * shipped score hdpi_nearest_lower (ring.c); +inf for the HDP bound, which
 * has none here. */
static double bound(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    if (m->cfg.ask.score == HDP_SCORE_HDP_BOUND)
        return INFINITY;
    const double lda = hdpi_lda_upper(c, view);
    return m->cfg.ask.score == HDP_SCORE_LDA ? lda : hdpi_nearest_score(m, lda, hdpi_nearest_lower(m, c, view));
}

/* The shipped score's bound with its nearest-view term exact (kept for the
 * score() that may follow): only the LDA term is bounded. */
static double refine(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    if (m->cfg.ask.score != HDP_SCORE_LDA_NEAREST)
        return INFINITY;
    m->s.chi2_of = c;
    m->s.chi2 = hdpi_nearest_chi2(m, c);
    return hdpi_nearest_score(m, hdpi_lda_upper(c, view), m->s.chi2);
}

hdp_real hdpi_local_hdp_score_but(hdp_model *m, const hdpi_category *c, const hdp_bow *view, uint32_t skip)
{
    if (m->cfg.ask.score != HDP_SCORE_LDA_NEAREST)
        return score(m, c, view);
    return (hdp_real)hdpi_nearest_score(m, hdpi_lda_score(m, c, view, NULL), hdpi_nearest_chi2_but(m, c, skip, 2.0));
}

/* The view's histogram and token count for HDP_SCORE_LDA_NEAREST. */
static void prepare(hdp_model *m, const hdp_bow *view)
{
    m->s.chi2_of = NULL;
    if (m->cfg.ask.score != HDP_SCORE_LDA_NEAREST)
        return;
    double tokens = 0.0;
    for (uint32_t n = 0; n < view->n; n++)
        tokens += view->counts[n];
    m->s.view_tokens = tokens;
    hdpi_hist_prepare(m, view);
}

static void rebuild(hdp_model *m)
{
    for (uint32_t i = 0; i < m->n_categories; i++) {
        hdpi_refresh(m, &m->cat[i]);
        hdpi_ring_top(m, &m->cat[i]);
    }
}

const hdpi_method_ops hdpi_local_hdp_ops = {
    .slot_init = slot_init,
    .teach = teach,
    .prepare = prepare,
    .score = score,
    .bound = bound,
    .refine = refine,
    .rebuild = rebuild,
};
