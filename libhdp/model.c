/* Local-HDP: one online HDP per category, teach / correct / ask. */
#include "internal.h"

#include <string.h>

/* gensim's random initial lambda is Gamma(1, 1) D 100 / (K V) per entry; here
 * the 100 is cfg->init_mass. A category's HDP takes the corpus size D of one
 * view: gensim's own default, D = 0, would start every topic at exactly eta
 * (the trap of ALGORITHM.md), and a larger D lets the random start outweigh a
 * category's first views (measured in docs/core.md). The shared HDP takes its
 * corpus, see shared_corpus() in baselines.c. */
void hdpi_topics_init(const hdp_model *m, hdpi_category *c, uint32_t index, double corpus_views)
{
    const hdp_config *cfg = &m->cfg;
    const uint32_t K = cfg->max_topics, V = cfg->vocab_size;
    uint64_t rng = cfg->seed ^ (0xd1b54a32d192ed03ull * (index + 1ull));
    const double scale = corpus_views * cfg->init_mass / ((double)K * V);
    c->updates = 0;
    for (uint32_t k = 0; k < K; k++) {
        double sum = 0.0;
        for (uint32_t w = 0; w < V; w++) {
            const double x = hdpi_rng_exponential(&rng) * scale - cfg->eta;
            c->lambda[(size_t)k * V + w] = (hdp_real)x;
            sum += x;
        }
        c->lambda_sum[k] = (hdp_real)sum;
        c->stick_ss[k] = 0;
    }
    hdpi_refresh(m, c);
}

void hdpi_category_init(const hdp_model *m, uint32_t index)
{
    hdpi_category *c = &m->cat[index];
    memset(c->label, 0, sizeof c->label);
    c->views_taught = c->corrections = c->updates = 0;
    c->ring_count = c->ring_next = 0;
    if (m->cfg.method == HDP_METHOD_LOCAL_HDP)
        hdpi_topics_init(m, c, index, 1.0);
    else
        hdpi_baseline_slot_init(m, c, index);
}

hdp_status hdpi_check_label(const char *label)
{
    if (!label)
        return HDP_ERR_NULL;
    if (label[0] == '\0')
        return HDP_ERR_LABEL_EMPTY;
    for (uint32_t i = 0; i < HDP_LABEL_MAX; i++)
        if (label[i] == '\0')
            return HDP_OK;
    return HDP_ERR_LABEL_TOO_LONG;
}

uint32_t hdpi_next_epoch(hdp_scratch *s, uint32_t V)
{
    if (++s->seen_epoch == 0) {
        memset(s->seen, 0, sizeof(uint32_t) * V);
        s->seen_epoch = 1;
    }
    return s->seen_epoch;
}

hdp_status hdpi_check_view(hdp_model *m, const hdp_bow *view)
{
    if (!view)
        return HDP_ERR_NULL;
    if (view->n == 0)
        return HDP_ERR_VIEW_EMPTY;
    if (!view->ids || !view->counts)
        return HDP_ERR_NULL;
    if (view->n > m->cfg.max_view_words)
        return HDP_ERR_VIEW_TOO_MANY_WORDS;
    const uint32_t V = m->cfg.vocab_size;
    for (uint32_t n = 0; n < view->n; n++) {
        if (view->ids[n] >= V)
            return HDP_ERR_WORD_ID;
        const double count = view->counts[n];
        if (!(isfinite(count) && count > 0.0))
            return HDP_ERR_COUNT;
    }
    const uint32_t epoch = hdpi_next_epoch(&m->s, V);
    for (uint32_t n = 0; n < view->n; n++) {
        if (m->s.seen[view->ids[n]] == epoch)
            return HDP_ERR_WORD_DUPLICATE;
        m->s.seen[view->ids[n]] = epoch;
    }
    const bool gibbs = m->cfg.method == HDP_METHOD_LOCAL_LDA || m->cfg.method == HDP_METHOD_SHARED_LDA;
    if (gibbs && hdpi_view_tokens(view) > m->cfg.max_view_tokens)
        return HDP_ERR_VIEW_TOO_MANY_TOKENS;
    return HDP_OK;
}

static uint32_t find_label(const hdp_model *m, const char *label)
{
    for (uint32_t i = 0; i < m->n_categories; i++)
        if (strncmp(m->cat[i].label, label, HDP_LABEL_MAX) == 0)
            return i;
    return UINT32_MAX;
}

static bool all_finite(const hdp_real *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return false;
    return true;
}

/* Wang's "optimal ordering": topics sorted by lambda_sum, largest first, so
 * the stick-breaking prior favours the topics that carry the data. */
static void order_topics(const hdp_model *m, hdpi_category *c)
{
    const uint32_t K = m->cfg.max_topics, V = m->cfg.vocab_size;
    uint32_t *perm = m->s.perm;
    for (uint32_t k = 0; k < K; k++) {
        uint32_t j = k;
        for (; j > 0 && c->lambda_sum[perm[j - 1]] < c->lambda_sum[k]; j--)
            perm[j] = perm[j - 1];
        perm[j] = k;
    }
    hdp_real *tmp = m->s.row;
    for (uint32_t k = 0; k < K; k++)
        tmp[k] = c->lambda_sum[perm[k]];
    memcpy(c->lambda_sum, tmp, sizeof(hdp_real) * K);
    for (uint32_t k = 0; k < K; k++)
        tmp[k] = c->stick_ss[perm[k]];
    memcpy(c->stick_ss, tmp, sizeof(hdp_real) * K);
    /* rows by cycles, new row i = old row perm[i]; the high bit marks done */
    const uint32_t done = 0x80000000u;
    for (uint32_t i = 0; i < K; i++) {
        if (perm[i] & done || perm[i] == i)
            continue;
        memcpy(tmp, &c->lambda[(size_t)i * V], sizeof(hdp_real) * V);
        uint32_t j = i;
        while (perm[j] != i) {
            const uint32_t src = perm[j];
            memcpy(&c->lambda[(size_t)j * V], &c->lambda[(size_t)src * V], sizeof(hdp_real) * V);
            perm[j] |= done;
            j = src;
        }
        memcpy(&c->lambda[(size_t)j * V], tmp, sizeof(hdp_real) * V);
        perm[j] |= done;
    }
}

double hdpi_rho(const hdp_model *m, const hdpi_category *c)
{
    const double t = m->cfg.rate_step == HDP_RATE_PER_UPDATE ? c->updates
                     : c == m->shared                         ? m->views_seen
                                                              : c->views_taught;
    return pow(m->cfg.tau0 + t + 1.0, -m->cfg.kappa);
}

/* Natural-gradient step with rho = hdpi_rho() and the scale |c|. */
static void m_step(const hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    const uint32_t K = m->cfg.max_topics, V = m->cfg.vocab_size, N = view->n;
    const hdp_scratch *s = &m->s;
    const double rho = hdpi_rho(m, c);
    const hdp_real keep = (hdp_real)(1.0 - rho), gain = (hdp_real)(rho * scale);
    for (uint32_t k = 0; k < K; k++) {
        hdp_real *row = &c->lambda[(size_t)k * V];
        const hdp_real *ss = &s->ss_lambda[(size_t)k * N];
        for (uint32_t w = 0; w < V; w++)
            row[w] *= keep;
        hdp_real mass = 0;
        for (uint32_t n = 0; n < N; n++) {
            row[view->ids[n]] += gain * ss[n];
            mass += ss[n];
        }
        c->lambda_sum[k] = keep * c->lambda_sum[k] + gain * mass;
        c->stick_ss[k] = keep * c->stick_ss[k] + gain * s->ss_sticks[k];
    }
    c->updates++;
    order_topics(m, c);
}

/* One E-step and M-step of the view; on a non-finite result nothing changes. */
hdp_status hdpi_update(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
{
    const uint32_t K = m->cfg.max_topics;
    hdpi_category_expectations(m, c, view);
    const hdpi_estep_out out = hdpi_view_estep(m, view, NULL);
    if (!isfinite(out.bound) || !all_finite(m->s.ss_sticks, K) ||
        !all_finite(m->s.ss_lambda, (size_t)K * view->n))
        return HDP_ERR_NUMERIC;
    m_step(m, c, view, scale);
    return HDP_OK;
}

void hdpi_ring_store(const hdp_model *m, hdpi_category *c, const hdp_bow *view)
{
    const uint32_t S = m->cfg.max_stored_views, W = m->cfg.max_view_words;
    const uint32_t slot = c->ring_next;
    memcpy(&c->ring_ids[(size_t)slot * W], view->ids, sizeof(uint32_t) * view->n);
    memcpy(&c->ring_counts[(size_t)slot * W], view->counts, sizeof(hdp_real) * view->n);
    c->ring_n[slot] = view->n;
    c->ring_next = (slot + 1) % S;
    if (c->ring_count < S)
        c->ring_count++;
}

hdp_bow hdpi_ring_view(const hdp_model *m, const hdpi_category *c, uint32_t slot)
{
    const size_t W = m->cfg.max_view_words;
    return (hdp_bow){&c->ring_ids[slot * W], &c->ring_counts[slot * W], c->ring_n[slot]};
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
 * shuffle), seeded by the seed, the category and its teach count. */
static uint32_t others_random(const hdp_model *m, const hdpi_category *c, uint32_t *slots)
{
    const uint32_t S = m->cfg.max_stored_views;
    const uint32_t kept = c->ring_count < S ? c->ring_count : S - 1;
    const uint32_t n = m->cfg.replay_views < kept ? m->cfg.replay_views : kept;
    uint64_t rng = m->cfg.seed ^ (0x9e3779b97f4a7c15ull * (uint64_t)(c - m->cat + 1)) ^
                   ((uint64_t)c->views_taught << 32);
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
static hdp_status local_hdp_teach(hdp_model *m, hdpi_category *c, const hdp_bow *view, double scale)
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

static hdp_status learn(hdp_model *m, const char *label, const hdp_bow *view, bool correction)
{
    if (!m)
        return HDP_ERR_NULL;
    hdp_status st = hdpi_check_label(label);
    if (st == HDP_OK)
        st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    uint32_t index = find_label(m, label);
    const bool is_new = index == UINT32_MAX;
    if (is_new) {
        if (correction)
            return HDP_ERR_UNKNOWN_LABEL;
        if (m->n_categories == m->cfg.max_categories)
            return HDP_ERR_TABLE_FULL;
        index = m->n_categories;
        hdpi_category_init(m, index); /* a free slot: not part of the model until committed */
    }
    hdpi_category *c = &m->cat[index];
    const double scale = c->views_taught + 1.0;
    st = m->cfg.method == HDP_METHOD_LOCAL_HDP ? local_hdp_teach(m, c, view, scale)
                                                : hdpi_baseline_teach(m, c, view, scale);
    if (st != HDP_OK)
        return st;
    if (is_new) {
        memcpy(c->label, label, strlen(label) + 1);
        m->n_categories++;
    }
    c->views_taught++;
    c->corrections += correction;
    return HDP_OK;
}

hdp_status hdp_teach(hdp_model *m, const char *label, const hdp_bow *view)
{
    return learn(m, label, view, false);
}

hdp_status hdp_correct(hdp_model *m, const char *true_label, const hdp_bow *view)
{
    return learn(m, true_label, view, true);
}

double hdpi_nearest_score(const hdp_model *m, double lda_score, double chi2)
{
    return lda_score / m->s.view_tokens - m->cfg.ask.nearest_weight * chi2;
}

hdp_real hdpi_ask_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    if (m->cfg.method != HDP_METHOD_LOCAL_HDP)
        return hdpi_baseline_score(m, c, view);
    if (m->cfg.ask.score == HDP_SCORE_LDA)
        return hdpi_lda_score(m, c, view, NULL);
    if (m->cfg.ask.score == HDP_SCORE_LDA_NEAREST)
        return (hdp_real)hdpi_nearest_score(m, hdpi_lda_score(m, c, view, NULL), hdpi_nearest_chi2(m, c));
    hdpi_category_expectations(m, c, view);
    return hdpi_view_estep(m, view, NULL).bound;
}

/* The view's histogram and token count for HDP_SCORE_LDA_NEAREST. */
static void prepare_nearest(hdp_model *m, const hdp_bow *view)
{
    double tokens = 0.0;
    for (uint32_t n = 0; n < view->n; n++)
        tokens += view->counts[n];
    m->s.view_tokens = tokens;
    hdpi_hist_prepare(m, view);
}

void hdpi_ask_prepare(hdp_model *m, const hdp_bow *view)
{
    if (m->cfg.method != HDP_METHOD_LOCAL_HDP)
        hdpi_baseline_prepare(m, view);
    else if (m->cfg.ask.score == HDP_SCORE_LDA_NEAREST)
        prepare_nearest(m, view);
}

hdp_status hdp_ask(hdp_model *m, const hdp_bow *view, hdp_answer *ans)
{
    if (!m || !ans || !ans->ranked || !ans->scores)
        return HDP_ERR_NULL;
    const hdp_status st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    const uint32_t C = m->n_categories;
    if (C == 0)
        return HDP_ERR_NO_CATEGORIES;
    if (ans->capacity < C)
        return HDP_ERR_BUFFER_SMALL;
    hdp_real *scores = m->s.scores;
    hdpi_ask_prepare(m, view);
    for (uint32_t i = 0; i < C; i++) {
        scores[i] = hdpi_ask_score(m, &m->cat[i], view);
        if (!isfinite(scores[i]))
            return HDP_ERR_NUMERIC;
    }
    hdpi_rank(m, ans);
    return HDP_OK;
}

void hdpi_rank(hdp_model *m, hdp_answer *ans)
{
    const uint32_t C = m->n_categories;
    const hdp_real *scores = m->s.scores;
    uint32_t *order = m->s.order;
    for (uint32_t i = 0; i < C; i++) { /* stable insertion, best first */
        uint32_t j = i;
        for (; j > 0 && scores[order[j - 1]] < scores[i]; j--)
            order[j] = order[j - 1];
        order[j] = i;
    }
    for (uint32_t i = 0; i < C; i++) {
        ans->ranked[i] = order[i];
        ans->scores[i] = scores[order[i]];
    }
    ans->n = C;
    ans->best = order[0];
}

uint32_t hdp_num_categories(const hdp_model *m)
{
    return m ? m->n_categories : 0;
}

hdp_status hdp_category(const hdp_model *m, uint32_t index, hdp_category_info *info)
{
    if (!m || !info)
        return HDP_ERR_NULL;
    if (index >= m->n_categories)
        return HDP_ERR_CATEGORY_INDEX;
    const hdpi_category *c = &m->cat[index];
    *info = (hdp_category_info){
        .label = c->label,
        .views_taught = c->views_taught,
        .corrections = c->corrections,
        .views_stored = c->ring_count,
        .updates = c->updates,
        .topics_used = c->topics_used,
    };
    return HDP_OK;
}

hdp_status hdp_find(const hdp_model *m, const char *label, uint32_t *index)
{
    if (!m || !label || !index)
        return HDP_ERR_NULL;
    const uint32_t i = find_label(m, label);
    if (i == UINT32_MAX)
        return HDP_ERR_UNKNOWN_LABEL;
    *index = i;
    return HDP_OK;
}

const hdp_config *hdp_model_config(const hdp_model *m)
{
    return m ? &m->cfg : NULL;
}

hdp_status hdp_set_ask(hdp_model *m, const hdp_ask_options *ask)
{
    if (!m || !ask)
        return HDP_ERR_NULL;
    const hdp_status st = hdp_ask_check(ask);
    if (st != HDP_OK)
        return st;
    m->cfg.ask = *ask;
    for (uint32_t i = 0; i < m->n_categories && m->cfg.method == HDP_METHOD_LOCAL_HDP; i++)
        hdpi_refresh(m, &m->cat[i]);
    hdpi_baseline_rebuild(m);
    return HDP_OK;
}
