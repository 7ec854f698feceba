/* The online HDP of one topic model (Wang, Paisley & Blei 2011): its random
 * start, and one view's E-step and natural-gradient M-step. Local-HDP runs one
 * per category, the shared-HDP baseline one over all categories. */
#include "internal.h"

#include <string.h>

/* gensim's random initial lambda is Gamma(1, 1) D 100 / (K V) per entry; here
 * the 100 is cfg->init_mass. A category's HDP takes the corpus size D of one
 * view: gensim's own default, D = 0, would start every topic at exactly eta
 * (the trap of ALGORITHM.md), and a larger D lets the random start outweigh a
 * category's first views (measured in docs/core.md). The shared HDP takes its
 * corpus, see shared_corpus() in baselines.c. */
void hdpi_topics_init(const hdp_model *m, hdpi_category *c, uint64_t key, double corpus_views)
{
    const hdp_config *cfg = &m->cfg;
    const uint32_t K = cfg->max_topics, V = cfg->vocab_size;
    uint64_t rng = key;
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

