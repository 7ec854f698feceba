/* The view E-step of online HDP (Wang, Paisley & Blei 2011, as in gensim's
 * HdpModel.doc_e_step): coordinate ascent on the view's topic map varphi
 * [T][K], word map zeta [N][T] and stick parameters (a, b), against one
 * category's expectations. All loops over K run over contiguous memory. */
#include "internal.h"

/* Wang's code leaves the prior terms out of the first iterations so the view
 * does not collapse onto the first sticks before the data has spoken. */
#define PRIOR_FREE_ITERATIONS 3u

void hdpi_stick_weights(const hdp_model *m, const hdpi_category *c, hdp_real *weight)
{
    const uint32_t K = m->cfg.max_topics;
    double tail = 0.0; /* sum_{l>k} ss_l, then the stick left after topic k */
    for (uint32_t k = K; k-- > 0;) {
        weight[k] = (hdp_real)(m->cfg.gamma + tail); /* v_k for now */
        tail += c->stick_ss[k];
    }
    double left = 1.0;
    for (uint32_t k = 0; k + 1 < K; k++) {
        const double u = 1.0 + c->stick_ss[k];
        const double w = u / (u + weight[k]) * left;
        weight[k] = (hdp_real)w;
        left -= w;
    }
    weight[K - 1] = (hdp_real)left;
}

/* The E-step's truncation: topics up to the last whose expected weight
 * reaches estep_prune_weight (all K when it is 0). Topics are kept sorted by
 * mass, so this is the used topics and a tail of spare ones, the spares being
 * where a new topic can start. */
static uint32_t live_topics(const hdp_model *m, const hdpi_category *c)
{
    const uint32_t K = m->cfg.max_topics;
    if (m->cfg.estep_prune_weight <= 0.0)
        return K;
    hdp_real *weight = m->s.exp_theta;
    hdpi_stick_weights(m, c, weight);
    uint32_t live = 1;
    for (uint32_t k = 0; k < K; k++)
        if (weight[k] >= m->cfg.estep_prune_weight)
            live = k + 1;
    return live;
}

void hdpi_category_expectations(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    const hdp_config *cfg = &m->cfg;
    const uint32_t K = cfg->max_topics, V = cfg->vocab_size;
    hdp_scratch *s = &m->s;
    const uint32_t KE = s->live = live_topics(m, c);
    hdp_real *dig_row_sum = s->row;
    for (uint32_t k = 0; k < KE; k++)
        dig_row_sum[k] = (hdp_real)hdpi_digamma(V * cfg->eta + c->lambda_sum[k]);
    for (uint32_t n = 0; n < view->n; n++) {
        const uint32_t w = view->ids[n];
        hdp_real *eb = &s->elogbeta[(size_t)n * K];
        for (uint32_t k = 0; k < KE; k++)
            eb[k] = (hdp_real)hdpi_digamma(c->lambda[(size_t)k * V + w] + cfg->eta) - dig_row_sum[k];
    }
    /* category sticks: u_k = 1 + ss_k, v_k = gamma + sum_{l>k} ss_l */
    hdp_real *u = s->gamma, *v = s->last_gamma;
    double tail = 0.0;
    for (uint32_t k = K; k-- > 0;) {
        u[k] = 1 + c->stick_ss[k];
        v[k] = (hdp_real)(cfg->gamma + tail);
        tail += c->stick_ss[k];
    }
    hdpi_expect_log_sticks(u, v, K, s->elog_top);
}

/* Columns summed per block: up to BLOCK accumulators stay in registers. */
#define BLOCK 8u

/* out[j] = init[j] (0 when init is NULL) + sum_{i < n} a[i] b[i stride + j]
 * for the `width` columns from j0 (a constant where it is called, so the
 * inner loop vectorises), each sum in i's order: the plain loop's rounding. */
static inline void block_sums(hdp_real *out, const hdp_real *init, const hdp_real *a, const hdp_real *b, uint32_t n,
                              size_t stride, uint32_t j0, uint32_t width)
{
    hdp_real acc[BLOCK];
    for (uint32_t j = 0; j < width; j++)
        acc[j] = init ? init[j0 + j] : 0;
    for (uint32_t i = 0; i < n; i++)
        for (uint32_t j = 0; j < width; j++)
            acc[j] += a[i] * b[i * stride + j0 + j];
    for (uint32_t j = 0; j < width; j++)
        out[j0 + j] = acc[j];
}

/* block_sums over columns j < cols: blocks of 8, then of 4, 2 and 1 (the
 * view's T = 10 topics are a block of 8 and one of 2, both vectorised). */
static void column_sums(hdp_real *out, const hdp_real *init, const hdp_real *a, const hdp_real *b, uint32_t n,
                        size_t stride, uint32_t cols)
{
    uint32_t j0 = 0;
    for (; cols - j0 >= BLOCK; j0 += BLOCK)
        block_sums(out, init, a, b, n, stride, j0, BLOCK);
    if (cols - j0 >= 4) {
        block_sums(out, init, a, b, n, stride, j0, 4);
        j0 += 4;
    }
    if (cols - j0 >= 2) {
        block_sums(out, init, a, b, n, stride, j0, 2);
        j0 += 2;
    }
    if (cols - j0 == 1)
        block_sums(out, init, a, b, n, stride, j0, 1);
}

/* log varphi_tk = [E log sigma_k] + sum_n zeta_nt count_n E[log beta_{k, w_n}] */
static void update_varphi(hdp_model *m, const hdp_bow *view, bool with_prior)
{
    const uint32_t K = m->cfg.max_topics, KE = m->s.live, T = m->cfg.max_view_topics, N = view->n;
    hdp_scratch *s = &m->s;
    for (uint32_t n = 0; n < N; n++)
        for (uint32_t t = 0; t < T; t++)
            s->zeta_w[t * N + n] = s->zeta[n * T + t] * view->counts[n];
    for (uint32_t t = 0; t < T; t++) {
        hdp_real *row = &s->log_varphi[t * K];
        column_sums(row, with_prior ? s->elog_top : NULL, &s->zeta_w[t * N], s->elogbeta, N, K, KE);
        hdp_real *varphi = &s->varphi[t * K];
        hdpi_log_normalize(row, KE, varphi);
        for (uint32_t k = 0; k < KE; k++)
            s->varphi_t[k * T + t] = varphi[k];
    }
}

/* log zeta_nt = [E log pi_t] + sum_k varphi_tk E[log beta_{k, w_n}] (data) */
static void update_zeta(hdp_model *m, const hdp_bow *view, bool with_prior)
{
    const uint32_t K = m->cfg.max_topics, KE = m->s.live, T = m->cfg.max_view_topics;
    hdp_scratch *s = &m->s;
    for (uint32_t n = 0; n < view->n; n++) {
        hdp_real *lz = &s->log_zeta[n * T], *dot = &s->data[n * T];
        column_sums(dot, NULL, &s->elogbeta[(size_t)n * K], s->varphi_t, KE, T, T);
        for (uint32_t t = 0; t < T; t++)
            lz[t] = dot[t] + (with_prior ? s->elog_view[t] : 0);
        hdpi_log_normalize(lz, T, &s->zeta[n * T]);
    }
}

/* a_t = 1 + sum_n count_n zeta_nt; b_t = alpha0 + sum_n count_n sum_{s>t} zeta_ns */
static void update_view_sticks(hdp_model *m, const hdp_bow *view)
{
    const uint32_t T = m->cfg.max_view_topics;
    hdp_scratch *s = &m->s;
    hdp_real *mass = s->row;
    for (uint32_t t = 0; t < T; t++)
        mass[t] = 0;
    for (uint32_t n = 0; n < view->n; n++)
        for (uint32_t t = 0; t < T; t++)
            mass[t] += view->counts[n] * s->zeta[n * T + t];
    double tail = 0.0;
    for (uint32_t t = T; t-- > 0;) {
        s->a[t] = 1 + mass[t];
        s->b[t] = (hdp_real)(m->cfg.alpha0 + tail);
        tail += mass[t];
    }
    hdpi_expect_log_sticks(s->a, s->b, T, s->elog_view);
}

static double entropy_term(const hdp_real *p, const hdp_real *logp, const hdp_real *prior, uint32_t n)
{
    double sum = 0.0;
    for (uint32_t i = 0; i < n; i++)
        sum += (prior[i] - logp[i]) * p[i];
    return sum;
}

/* The view's lower bound (ELBO), term by term as gensim's doc_e_step, with one
 * difference: Wang's code and gensim leave the counts out of the word-topic
 * term E[log p(z | pi)] + H(q(z)), although every one of a word's count_n
 * tokens has it (the a, b update counts them). Their value is not the
 * objective the updates ascend and can fall; this one cannot. gensim's value
 * is returned in *gensim_bound for the reference test. */
static double view_bound(const hdp_model *m, const hdp_bow *view, double *gensim_bound)
{
    const uint32_t K = m->cfg.max_topics, KE = m->s.live, T = m->cfg.max_view_topics;
    const double alpha = m->cfg.alpha0;
    const hdp_scratch *s = &m->s;
    double bound = 0.0;
    for (uint32_t t = 0; t < T; t++)
        bound += entropy_term(&s->varphi[t * K], &s->log_varphi[t * K], s->elog_top, KE);
    bound += (T - 1) * log(alpha);
    for (uint32_t t = 0; t + 1 < T; t++) {
        const double a = s->a[t], b = s->b[t], dig_sum = hdpi_digamma(a + b);
        bound += (1 - a) * (hdpi_digamma(a) - dig_sum) + (alpha - b) * (hdpi_digamma(b) - dig_sum);
        bound -= hdpi_lgamma(a + b) - hdpi_lgamma(a) - hdpi_lgamma(b);
    }
    for (uint32_t n = 0; n < view->n; n++) {
        const double words = entropy_term(&s->zeta[n * T], &s->log_zeta[n * T], s->elog_view, T);
        bound += view->counts[n] * words;
        *gensim_bound += (1 - view->counts[n]) * words;
        for (uint32_t t = 0; t < T; t++)
            bound += s->zeta[n * T + t] * s->data[n * T + t] * view->counts[n];
    }
    *gensim_bound += bound;
    return bound;
}

static void sufficient_stats(hdp_model *m, const hdp_bow *view)
{
    const uint32_t K = m->cfg.max_topics, KE = m->s.live, T = m->cfg.max_view_topics, N = view->n;
    hdp_scratch *s = &m->s;
    for (uint32_t k = 0; k < K; k++) {
        hdp_real sticks = 0;
        for (uint32_t t = 0; k < KE && t < T; t++)
            sticks += s->varphi[t * K + k];
        s->ss_sticks[k] = sticks;
        for (uint32_t n = 0; n < N; n++) {
            hdp_real sum = 0;
            for (uint32_t t = 0; k < KE && t < T; t++)
                sum += s->varphi[t * K + k] * s->zeta[n * T + t];
            s->ss_lambda[(size_t)k * N + n] = sum * view->counts[n];
        }
    }
}

hdpi_estep_out hdpi_view_estep(hdp_model *m, const hdp_bow *view, hdp_real *bound_trace)
{
    const uint32_t T = m->cfg.max_view_topics;
    hdp_scratch *s = &m->s;
    for (uint32_t i = 0; i < view->n * T; i++)
        s->zeta[i] = (hdp_real)(1.0 / T);
    hdpi_estep_out out = {0};
    double bound = 0.0, old_bound = -1e200, converge = 1.0;
    uint32_t iter = 0;
    /* Unlike Wang's code, convergence is not tested during the prior-free
     * iterations: from the uniform zeta they keep every view topic identical,
     * the bound repeats exactly, and Wang's test stops there, before the
     * priors ever enter (what gensim does for most views). */
    while (iter < m->cfg.estep_max_iter &&
           (iter <= PRIOR_FREE_ITERATIONS || converge < 0.0 || converge > m->cfg.estep_tolerance)) {
        const bool with_prior = iter >= PRIOR_FREE_ITERATIONS;
        update_varphi(m, view, with_prior);
        update_zeta(m, view, with_prior);
        update_view_sticks(m, view);
        double gensim_bound = 0.0;
        bound = view_bound(m, view, &gensim_bound);
        out.gensim_bound = (hdp_real)gensim_bound;
        if (bound_trace)
            bound_trace[iter] = (hdp_real)bound;
        converge = (bound - old_bound) / fabs(old_bound);
        old_bound = bound;
        iter++;
    }
    sufficient_stats(m, view);
    out.bound = (hdp_real)bound;
    out.iterations = iter;
    return out;
}
