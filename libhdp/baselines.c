/* The paper's baselines, under the same fixed-memory rules and the same
 * teach / ask / correct interface as Local-HDP:
 *   Local-LDA   one LDA per category (max_topics topics), collapsed Gibbs;
 *               ask: the view's likelihood under each category's LDA
 *   shared LDA  one LDA over all categories; ask: nearest stored view by the
 *               chi-squared distance of topic proportions
 *   shared HDP  one online HDP over all categories, same nearest-view rule;
 *               the stored views' proportions are taken under the topics
 *               as they are at ask (proportions computed when a view was
 *               taught refer to topics that have moved on since)
 *   BoW         nearest stored view by chi-squared distance of normalised
 *               bags of words
 *   category BoW one word histogram per category over every view taught, not
 *               only the stored ones (multinomial naive Bayes, the category
 *               model of Kasaei et al. 2015); ask: log p(view | category)
 *               with counts smoothed by eta
 * The LDA document prior is alpha0 / K per topic, the word prior eta. */
#include "internal.h"

#include <string.h>

/* The shared HDP's corpus size D (gensim's m_D): the views the model can
 * hold, C_max S, or the views seen when more. Scaled by the views seen so far
 * (D = 1 at the first view), one view's statistics outweigh the random start
 * of every other topic and all views fall onto one topic: proportions that
 * cannot tell categories apart (measured in docs/core.md, "The baselines"). */
static double shared_corpus(const hdp_model *m)
{
    const double capacity = (double)m->cfg.max_categories * m->cfg.max_stored_views;
    return m->views_seen + 1.0 > capacity ? m->views_seen + 1.0 : capacity;
}

uint32_t hdpi_count_tokens(hdp_real count)
{
    const double r = floor((double)count + 0.5);
    return r < 1.0 ? 1u : r > 65535.0 ? 65535u : (uint32_t)r;
}

uint32_t hdpi_view_tokens(const hdp_bow *view)
{
    uint64_t total = 0;
    for (uint32_t n = 0; n < view->n; n++)
        total += hdpi_count_tokens(view->counts[n]);
    return total > UINT32_MAX ? UINT32_MAX : (uint32_t)total;
}

/* The view as tokens (word ids, repeated), into scratch; returns how many. */
static uint32_t expand(const hdp_model *m, const hdp_bow *view)
{
    uint32_t t = 0;
    for (uint32_t n = 0; n < view->n; n++)
        for (uint32_t r = hdpi_count_tokens(view->counts[n]); r-- > 0;)
            m->s.words[t++] = view->ids[n];
    return t;
}

static uint64_t slot_seed(const hdp_model *m, uint32_t index)
{
    return m->cfg.seed ^ (0x9e3779b97f4a7c15ull * (index + 7ull));
}

static hdpi_category *lda_of(const hdp_model *m, const hdpi_category *c)
{
    return m->cfg.method == HDP_METHOD_SHARED_LDA ? m->shared : (hdpi_category *)c;
}

static void clear_counts(const hdp_model *m, hdpi_category *lda)
{
    memset(lda->nkw, 0, sizeof(uint32_t) * m->cfg.max_topics * m->cfg.vocab_size);
    memset(lda->nk, 0, sizeof(uint32_t) * m->cfg.max_topics);
}

static void shared_hdp_init(hdp_model *m)
{
    const uint64_t key = m->cfg.seed ^ (0xd1b54a32d192ed03ull * (m->cfg.max_categories + 1ull));
    hdpi_topics_init(m, m->shared, key, shared_corpus(m));
}

static void shared_lda_init(hdp_model *m)
{
    clear_counts(m, m->shared);
    m->shared->rng = slot_seed(m, m->cfg.max_categories);
}

static void slot_init(const hdp_model *m, hdpi_category *c, uint64_t key)
{
    (void)m;
    c->topics_used = 0;
    c->rng = key;
}

static void local_lda_slot_init(const hdp_model *m, hdpi_category *c, uint64_t key)
{
    slot_init(m, c, key);
    clear_counts(m, c);
}

static void category_bow_slot_init(const hdp_model *m, hdpi_category *c, uint64_t key)
{
    slot_init(m, c, key);
    memset(c->word_total, 0, sizeof(hdp_real) * (m->cfg.vocab_size + 1u));
}

/* ---- collapsed Gibbs ---- */
static void add_tokens(const hdp_model *m, hdpi_category *lda, const uint16_t *z, uint32_t n, int sign)
{
    const uint32_t V = m->cfg.vocab_size;
    for (uint32_t i = 0; i < n; i++) {
        lda->nkw[(size_t)z[i] * V + m->s.words[i]] += (uint32_t)sign;
        lda->nk[z[i]] += (uint32_t)sign;
    }
}

static uint32_t draw(uint64_t *rng, const hdp_real *cumulative, uint32_t K)
{
    const double u = ((double)(hdpi_rng_next(rng) >> 11) + 0.5) * 0x1.0p-53 * cumulative[K - 1];
    uint32_t k = 0;
    while (k + 1 < K && cumulative[k] < u)
        k++;
    return k;
}

/* Gibbs sweeps over one view's tokens (in scratch words). learn: the tokens
 * are part of lda's counts and move with them; else lda is held fixed. */
static void sweep(const hdp_model *m, hdpi_category *lda, uint64_t *rng, uint16_t *z, uint32_t n, bool learn)
{
    const uint32_t K = m->cfg.max_topics, V = m->cfg.vocab_size;
    const double alpha = m->cfg.alpha0 / K, eta = m->cfg.eta, v_eta = V * eta;
    uint32_t *ndk = m->s.ndk;
    hdp_real *cum = m->s.prob;
    memset(ndk, 0, sizeof(uint32_t) * K);
    for (uint32_t i = 0; i < n; i++)
        ndk[z[i]]++;
    for (uint32_t pass = 0; pass < m->cfg.gibbs_sweeps; pass++)
        for (uint32_t i = 0; i < n; i++) {
            const uint32_t w = m->s.words[i];
            ndk[z[i]]--;
            if (learn) {
                lda->nkw[(size_t)z[i] * V + w]--;
                lda->nk[z[i]]--;
            }
            double total = 0.0;
            for (uint32_t k = 0; k < K; k++) {
                total += (ndk[k] + alpha) * (lda->nkw[(size_t)k * V + w] + eta) / (lda->nk[k] + v_eta);
                cum[k] = (hdp_real)total;
            }
            z[i] = (uint16_t)draw(rng, cum, K);
            ndk[z[i]]++;
            if (learn) {
                lda->nkw[(size_t)z[i] * V + w]++;
                lda->nk[z[i]]++;
            }
        }
}

static void random_topics(const hdp_model *m, uint64_t *rng, uint16_t *z, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++)
        z[i] = (uint16_t)(hdpi_rng_next(rng) % m->cfg.max_topics);
}

static uint16_t *stored_z(const hdp_model *m, const hdpi_category *c, uint32_t slot)
{
    return &c->z[(size_t)slot * m->cfg.max_view_tokens];
}

static void lda_sweep_slot(const hdp_model *m, hdpi_category *c, uint32_t slot)
{
    hdpi_category *lda = lda_of(m, c);
    const hdp_bow stored = hdpi_ring_view(m, c, slot);
    sweep(m, lda, &lda->rng, stored_z(m, c, slot), expand(m, &stored), true);
}

static hdp_status lda_teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    const uint32_t S = m->cfg.max_stored_views, slot = c->ring_next;
    hdpi_category *lda = lda_of(m, c);
    if (c->ring_count == S) { /* the oldest view leaves the counts with the ring */
        const hdp_bow old = hdpi_ring_view(m, c, slot);
        add_tokens(m, lda, stored_z(m, c, slot), expand(m, &old), -1);
    }
    hdpi_ring_store(m, c, view);
    const uint32_t n = expand(m, view);
    random_topics(m, &lda->rng, stored_z(m, c, slot), n);
    add_tokens(m, lda, stored_z(m, c, slot), n, +1);
    lda_sweep_slot(m, c, slot);
    for (uint32_t r = 1; r <= m->cfg.replay_views && r < c->ring_count; r++)
        lda_sweep_slot(m, c, (slot + S - r) % S);
    uint32_t used = 0;
    for (uint32_t k = 0; k < m->cfg.max_topics; k++)
        used += lda->nk[k] > 0;
    c->topics_used = used;
    c->updates++;
    (void)scale; /* a Gibbs sampler counts tokens, not views */
    return HDP_OK;
}

/* ---- topic proportions ---- */
/* Proportions of the view's tokens under a fixed LDA, by Gibbs from a
 * deterministic start (ask never touches the model's own streams). */
static void lda_infer(const hdp_model *m, const hdpi_category *lda, const hdp_bow *view, uint64_t seed, hdp_real *theta)
{
    const uint32_t K = m->cfg.max_topics, n = expand(m, view);
    uint64_t rng = seed;
    random_topics(m, &rng, m->s.zq, n);
    sweep(m, (hdpi_category *)lda, &rng, m->s.zq, n, false);
    const double alpha = m->cfg.alpha0 / K;
    for (uint32_t k = 0; k < K; k++)
        theta[k] = (hdp_real)((m->s.ndk[k] + alpha) / (n + K * alpha));
}

/* Share of the view's tokens each topic took in the last E-step. */
static void hdp_theta(const hdp_model *m, const hdp_bow *view, hdp_real *theta)
{
    const uint32_t K = m->cfg.max_topics, N = view->n;
    double total = 0.0;
    for (uint32_t n = 0; n < N; n++)
        total += view->counts[n];
    for (uint32_t k = 0; k < K; k++) {
        double mass = 0.0;
        for (uint32_t n = 0; n < N; n++)
            mass += m->s.ss_lambda[(size_t)k * N + n];
        theta[k] = (hdp_real)(mass / total);
    }
}

/* The proportions of the view under the shared topics (E-step of the view alone). */
static void shared_hdp_theta(hdp_model *m, const hdp_bow *view, hdp_real *theta)
{
    hdpi_category_expectations(m, m->shared, view);
    hdpi_view_estep(m, view, NULL);
    hdp_theta(m, view, theta);
}

static void shared_hdp_refresh_thetas(hdp_model *m)
{
    for (uint32_t i = 0; i < m->n_categories; i++) {
        hdpi_category *c = &m->cat[i];
        for (uint32_t slot = 0; slot < c->ring_count; slot++) {
            const hdp_bow stored = hdpi_ring_view(m, c, slot);
            shared_hdp_theta(m, &stored, &c->theta[(size_t)slot * m->cfg.max_topics]);
        }
    }
    m->thetas_fresh = true;
}

static hdp_status shared_hdp_teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    const uint32_t S = m->cfg.max_stored_views, slot = c->ring_next;
    const hdp_status st = hdpi_update(m, m->shared, view, shared_corpus(m));
    if (st != HDP_OK)
        return st;
    m->views_seen++;
    m->thetas_fresh = false;
    hdpi_ring_store(m, c, view);
    for (uint32_t r = 1; r <= m->cfg.replay_views && r < c->ring_count; r++) {
        const hdp_bow stored = hdpi_ring_view(m, c, (slot + S - r) % S);
        if (hdpi_update(m, m->shared, &stored, shared_corpus(m)) != HDP_OK)
            break;
    }
    hdpi_refresh(m, m->shared);
    c->updates++;
    (void)scale; /* the shared model's scale is the views it has seen */
    return HDP_OK;
}

static hdp_status category_bow_teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    for (uint32_t n = 0; n < view->n; n++) {
        c->word_total[view->ids[n]] += view->counts[n];
        c->word_total[m->cfg.vocab_size] += view->counts[n];
    }
    hdpi_ring_store(m, c, view);
    (void)scale; /* counts of every view taught */
    return HDP_OK;
}

/* BoW: the stored views are the model. */
static hdp_status bow_teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    hdpi_ring_store(m, c, view);
    (void)scale;
    return HDP_OK;
}

/* ---- ask ---- */
static void shared_lda_prepare(hdp_model *m, const hdp_bow *view)
{
    lda_infer(m, m->shared, view, slot_seed(m, UINT32_MAX - 1), m->s.view_theta);
}

static void shared_hdp_prepare(hdp_model *m, const hdp_bow *view)
{
    if (!m->thetas_fresh)
        shared_hdp_refresh_thetas(m);
    shared_hdp_theta(m, view, m->s.view_theta);
}

static double chi2_dense(const hdp_real *a, const hdp_real *b, uint32_t n)
{
    double d = 0.0;
    for (uint32_t i = 0; i < n; i++)
        d += hdpi_chi2(a[i], b[i]);
    return d;
}

static double stored_distance(hdp_model *m, const hdpi_category *c, uint32_t slot)
{
    const uint32_t K = m->cfg.max_topics;
    switch (m->cfg.method) {
    case HDP_METHOD_SHARED_HDP:
        return chi2_dense(m->s.view_theta, &c->theta[(size_t)slot * K], K);
    case HDP_METHOD_SHARED_LDA: {
        const hdp_bow stored = hdpi_ring_view(m, c, slot);
        const uint32_t n = expand(m, &stored);
        const uint16_t *z = stored_z(m, c, slot);
        const double alpha = m->cfg.alpha0 / K;
        double d = 0.0;
        memset(m->s.ndk, 0, sizeof(uint32_t) * K);
        for (uint32_t i = 0; i < n; i++)
            m->s.ndk[z[i]]++;
        for (uint32_t k = 0; k < K; k++)
            d += hdpi_chi2(m->s.view_theta[k], (m->s.ndk[k] + alpha) / (n + K * alpha));
        return d;
    }
    default: {
        const hdp_bow stored = hdpi_ring_view(m, c, slot);
        return hdpi_chi2_to(m, &stored);
    }
    }
}

/* log p(view | theta, phi) under a category's LDA, theta inferred by Gibbs. */
static double local_lda_likelihood(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    const uint32_t K = m->cfg.max_topics, V = m->cfg.vocab_size;
    const double eta = m->cfg.eta;
    hdp_real *theta = m->s.view_theta;
    lda_infer(m, c, view, hdpi_label_key(m, c->label) ^ 0xa5a5a5a5u, theta);
    double score = 0.0;
    for (uint32_t n = 0; n < view->n; n++) {
        double p = 0.0;
        for (uint32_t k = 0; k < K; k++)
            p += theta[k] * (c->nkw[(size_t)k * V + view->ids[n]] + eta) / (c->nk[k] + V * eta);
        score += view->counts[n] * log(p);
    }
    return score;
}

/* log p(view | category) under the category's smoothed word histogram. */
static double category_bow_likelihood(const hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    const uint32_t V = m->cfg.vocab_size;
    const double eta = m->cfg.eta, log_total = log(c->word_total[V] + V * eta);
    double score = 0.0;
    for (uint32_t n = 0; n < view->n; n++)
        score += view->counts[n] * (log(c->word_total[view->ids[n]] + eta) - log_total);
    return score;
}

static hdp_real local_lda_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    return (hdp_real)local_lda_likelihood(m, c, view);
}

static hdp_real category_bow_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    return (hdp_real)category_bow_likelihood(m, c, view);
}

/* The nearest stored view's distance, negated (higher is better). */
static hdp_real nearest_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    (void)view; /* prepare() took what the distances need */
    double best = INFINITY;
    for (uint32_t slot = 0; slot < c->ring_count; slot++) {
        const double d = stored_distance(m, c, slot);
        best = d < best ? d : best;
    }
    return (hdp_real)-best;
}

static void shared_hdp_rebuild(hdp_model *m)
{
    m->thetas_fresh = false;
    hdpi_refresh(m, m->shared);
}

/* The Gibbs counts, from every stored view's token topics. */
static void gibbs_rebuild(hdp_model *m)
{
    const bool shared = m->cfg.method == HDP_METHOD_SHARED_LDA;
    if (shared)
        clear_counts(m, m->shared);
    for (uint32_t i = 0; i < m->n_categories; i++) {
        hdpi_category *c = &m->cat[i], *lda = lda_of(m, c);
        if (!shared)
            clear_counts(m, c);
        for (uint32_t slot = 0; slot < c->ring_count; slot++) {
            const hdp_bow stored = hdpi_ring_view(m, c, slot);
            add_tokens(m, lda, stored_z(m, c, slot), expand(m, &stored), +1);
        }
        uint32_t used = 0;
        for (uint32_t k = 0; k < m->cfg.max_topics && !shared; k++)
            used += c->nk[k] > 0;
        c->topics_used = used;
    }
}

const hdpi_method_ops hdpi_local_lda_ops = {
    .slot_init = local_lda_slot_init, .teach = lda_teach, .score = local_lda_score,
    .rebuild = gibbs_rebuild, .tokens = true,
};
const hdpi_method_ops hdpi_shared_lda_ops = {
    .init = shared_lda_init, .slot_init = slot_init, .teach = lda_teach, .prepare = shared_lda_prepare,
    .score = nearest_score, .rebuild = gibbs_rebuild, .tokens = true,
};
const hdpi_method_ops hdpi_shared_hdp_ops = {
    .init = shared_hdp_init, .slot_init = slot_init, .teach = shared_hdp_teach, .prepare = shared_hdp_prepare,
    .score = nearest_score, .rebuild = shared_hdp_rebuild,
};
const hdpi_method_ops hdpi_bow_ops = {
    .slot_init = slot_init, .teach = bow_teach, .prepare = hdpi_hist_prepare, .score = nearest_score,
};
const hdpi_method_ops hdpi_bow_category_ops = {
    .slot_init = category_bow_slot_init, .teach = category_bow_teach, .score = category_bow_score,
};
