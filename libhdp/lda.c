/* ask()'s default score, "as in Wang's code" (gensim's hdp_to_lda and
 * lda_e_step): the category is converted to an LDA with alpha_k = alpha0
 * E[sigma_k] and beta_k = lambda_k / sum_w lambda_kw, and the bound of the
 * LDA variational E-step of the view is the score. The converted model is
 * cached per category and refreshed only when the category changes. */
#include "internal.h"

/* Keeps log(phinorm) finite for words no active topic explains (gensim's guard). */
#define PHINORM_FLOOR 1e-100

static void lda_alpha(const hdp_model *m, hdpi_category *c)
{
    hdpi_stick_weights(m, c, c->lda_alpha);
    for (uint32_t k = 0; k < m->cfg.max_topics; k++)
        c->lda_alpha[k] *= (hdp_real)m->cfg.alpha0;
}

static void select_topics(const hdp_model *m, hdpi_category *c)
{
    const uint32_t K = m->cfg.max_topics;
    const double alpha0 = m->cfg.alpha0;
    uint32_t used = 0, n_active = 0, heaviest = 0;
    for (uint32_t k = 0; k < K; k++) {
        const double weight = c->lda_alpha[k] / alpha0; /* E[sigma_k] */
        used += weight > m->cfg.ask.topic_threshold;
        if (weight >= m->cfg.ask.prune_weight)
            c->active[n_active++] = k;
        if (c->lda_alpha[k] > c->lda_alpha[heaviest])
            heaviest = k;
    }
    if (n_active == 0)
        c->active[n_active++] = heaviest;
    c->topics_used = used;
    c->n_active = n_active;
}

void hdpi_refresh(const hdp_model *m, hdpi_category *c)
{
    const uint32_t V = m->cfg.vocab_size;
    const double eta = m->cfg.eta;
    c->self_fresh = false; /* the topics, the ring or the ask's options changed */
    lda_alpha(m, c);
    select_topics(m, c);
    const uint32_t na = c->n_active;
    hdp_real *inv_total = m->s.row;
    for (uint32_t a = 0; a < na; a++)
        inv_total[a] = (hdp_real)(1.0 / (V * eta + c->lambda_sum[c->active[a]]));
    for (uint32_t w = 0; w < V; w++) {
        hdp_real *beta = &c->lda_beta_t[(size_t)w * na];
        hdp_real top = 0;
        for (uint32_t a = 0; a < na; a++) {
            beta[a] = (hdp_real)((c->lambda[(size_t)c->active[a] * V + w] + eta) * inv_total[a]);
            top = beta[a] > top ? beta[a] : top;
        }
        c->lda_log_top[w] = log((double)top + PHINORM_FLOOR);
    }
}

static void expect_theta(hdp_scratch *s, uint32_t na)
{
    double total = 0.0;
    for (uint32_t a = 0; a < na; a++)
        total += s->gamma[a];
    const double dig_total = hdpi_digamma(total);
    for (uint32_t a = 0; a < na; a++) {
        s->elog_theta[a] = (hdp_real)(hdpi_digamma(s->gamma[a]) - dig_total);
        s->exp_theta[a] = (hdp_real)exp(s->elog_theta[a]);
    }
}

static void word_norms(hdp_scratch *s, const hdpi_category *c, const hdp_bow *view)
{
    const uint32_t na = c->n_active;
    for (uint32_t n = 0; n < view->n; n++) {
        const hdp_real *beta = &c->lda_beta_t[(size_t)view->ids[n] * na];
        hdp_real dot = 0;
        for (uint32_t a = 0; a < na; a++)
            dot += s->exp_theta[a] * beta[a];
        s->phinorm[n] = dot + (hdp_real)PHINORM_FLOOR;
    }
}

/* gamma_a <- alpha_a + exp_theta_a sum_n count_n beta_{a,w_n} / phinorm_n; returns mean |change| */
static double update_gamma(hdp_scratch *s, const hdpi_category *c, const hdp_bow *view)
{
    const uint32_t na = c->n_active;
    hdp_real *acc = s->row;
    for (uint32_t a = 0; a < na; a++)
        acc[a] = 0;
    for (uint32_t n = 0; n < view->n; n++) {
        const hdp_real ratio = view->counts[n] / s->phinorm[n];
        const hdp_real *beta = &c->lda_beta_t[(size_t)view->ids[n] * na];
        for (uint32_t a = 0; a < na; a++)
            acc[a] += ratio * beta[a];
    }
    double change = 0.0;
    for (uint32_t a = 0; a < na; a++) {
        const hdp_real next = c->lda_alpha[c->active[a]] + s->exp_theta[a] * acc[a];
        change += fabs((double)next - s->gamma[a]);
        s->gamma[a] = next;
    }
    return change / na;
}

static double lda_bound(const hdp_scratch *s, const hdpi_category *c, const hdp_bow *view)
{
    const uint32_t na = c->n_active;
    double bound = 0.0, alpha_total = 0.0, gamma_total = 0.0;
    for (uint32_t n = 0; n < view->n; n++)
        bound += view->counts[n] * log(s->phinorm[n]);
    for (uint32_t a = 0; a < na; a++) {
        const double alpha = c->lda_alpha[c->active[a]], gamma = s->gamma[a];
        bound += (alpha - gamma) * s->elog_theta[a] + hdpi_lgamma(gamma) - hdpi_lgamma(alpha);
        alpha_total += alpha;
        gamma_total += gamma;
    }
    return bound + hdpi_lgamma(alpha_total) - hdpi_lgamma(gamma_total);
}

/* How often the score-based stop looks at the bound, in iterations. */
#define SCORE_CHECK_EVERY 4u

hdp_real hdpi_lda_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view, uint32_t *iterations)
{
    hdp_scratch *s = &m->s;
    const uint32_t na = c->n_active;
    const double score_tol = m->cfg.ask.score_tolerance;
    for (uint32_t a = 0; a < na; a++)
        s->gamma[a] = 1;
    expect_theta(s, na);
    word_norms(s, c, view);
    double last_score = -INFINITY;
    uint32_t it = 0;
    while (it < m->cfg.ask.max_iter) {
        const double change = update_gamma(s, c, view);
        expect_theta(s, na);
        word_norms(s, c, view);
        it++;
        if (change < m->cfg.ask.tolerance)
            break;
        /* Near-identical topics (the unused tail: almost uniform beta) drift
         * apart for hundreds of iterations after the score has settled. */
        if (score_tol > 0.0 && it % SCORE_CHECK_EVERY == 0) {
            const double score = lda_bound(s, c, view);
            if (fabs(score - last_score) <= score_tol * fabs(score))
                break;
            last_score = score;
        }
    }
    if (iterations)
        *iterations = it;
    return (hdp_real)lda_bound(s, c, view);
}

/* hdpi_lda_score's bound is sum_n count_n log phinorm_n - KL(q(theta) ||
 * p(theta | alpha)). The KL is >= 0, and phinorm_n = sum_a exp(E log
 * theta_a) beta_{a, w_n} + floor <= max_a beta_{a, w_n} + floor, since
 * exp(E log theta_a) <= E theta_a (Jensen) and those sum to 1. */
double hdpi_lda_upper(const hdpi_category *c, const hdp_bow *view)
{
    double upper = 0.0, tokens = 0.0;
    for (uint32_t n = 0; n < view->n; n++) {
        upper += view->counts[n] * c->lda_log_top[view->ids[n]];
        tokens += view->counts[n];
    }
    return upper + HDPI_BOUND_SLACK * tokens; /* per token: the score's terms are hdp_real */
}
