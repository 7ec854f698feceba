/* Reference driver: reads a category's parameters and one view as text,
 * prints this library's E-step, ask score and M-step results as text.
 * tests/ref/gensim_reference.py runs gensim on the same numbers.
 *
 * stdin:  K T V alpha0 gamma eta tau0 kappa tolerance max_iter updates scale
 *         N ids[N] counts[N] lambda[K][V] (lambda - eta) lambda_sum[K] stick_ss[K]
 * stdout: bound gensim_bound iterations / ss_sticks[K] / ss_lambda[K][N] /
 *         lda_score / lambda[K][V] lambda_sum[K] stick_ss[K] after the M-step */
#include <stdio.h>
#include <stdlib.h>

#include "internal.h"

static int read_reals(hdp_real *x, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        double v;
        if (scanf("%lf", &v) != 1)
            return -1;
        x[i] = (hdp_real)v;
    }
    return 0;
}

static void print_reals(const hdp_real *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        printf("%.17g%c", (double)x[i], i + 1 == n ? '\n' : ' ');
}

int main(void)
{
    hdp_config cfg;
    hdp_config_default(&cfg);
    unsigned K, T, V, max_iter, updates, N;
    double scale;
    if (scanf("%u %u %u %lf %lf %lf %lf %lf %lf %u %u %lf %u", &K, &T, &V, &cfg.alpha0, &cfg.gamma, &cfg.eta,
              &cfg.tau0, &cfg.kappa, &cfg.estep_tolerance, &max_iter, &updates, &scale, &N) != 13)
        return 2;
    cfg.max_categories = 1;
    cfg.max_topics = K;
    cfg.max_view_topics = T;
    cfg.vocab_size = V;
    cfg.max_view_words = N;
    cfg.estep_max_iter = max_iter;
    const double tolerance = cfg.estep_tolerance;
    cfg.estep_tolerance = 1e-4; /* replaced after init, see below */
    cfg.ask.prune_weight = 0; /* exact: every topic */
    cfg.estep_prune_weight = 0;
    cfg.ask.score_tolerance = 0; /* gensim's stopping rule only */
    const size_t bytes = hdp_arena_bytes(&cfg);
    hdp_model *m;
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + 63) / 64 * 64);
    if (!arena || hdp_init(&cfg, arena, bytes, &m) != HDP_OK)
        return 3;
    /* A negative tolerance (refused by hdp_config_check) runs exactly
     * max_iter iterations, as gensim does with a negative var_converge. */
    m->cfg.estep_tolerance = tolerance;
    uint32_t *ids = calloc(N, sizeof *ids);
    hdp_real *counts = calloc(N, sizeof *counts);
    for (unsigned n = 0; n < N; n++)
        if (scanf("%u", &ids[n]) != 1)
            return 4;
    hdpi_category *c = &m->cat[0];
    if (read_reals(counts, N) || read_reals(c->lambda, (size_t)K * V) || read_reals(c->lambda_sum, K) ||
        read_reals(c->stick_ss, K))
        return 5;
    c->updates = updates;
    const hdp_bow view = {ids, counts, N};
    if (hdpi_check_view(m, &view) != HDP_OK)
        return 6;
    hdpi_refresh(m, c);
    hdpi_category_expectations(m, c, &view);
    const hdpi_estep_out out = hdpi_view_estep(m, &view, NULL);
    printf("%.17g %.17g %u\n", (double)out.bound, (double)out.gensim_bound, out.iterations);
    print_reals(m->s.ss_sticks, K);
    print_reals(m->s.ss_lambda, (size_t)K * N);
    printf("%.17g\n", (double)hdpi_lda_score(m, c, &view, NULL));
    if (hdpi_update(m, c, &view, scale) != HDP_OK)
        return 7;
    print_reals(c->lambda, (size_t)K * V);
    print_reals(c->lambda_sum, K);
    print_reals(c->stick_ss, K);
    free(ids);
    free(counts);
    free(arena);
    return 0;
}
