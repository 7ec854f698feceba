/* Open-set support (include/hdp/openset.h): one category's score of a view,
 * leave-one-out scores of a category's own stored views, and the unknown
 * score built on them. Scratch memory only; nothing learned changes. */
#include <math.h>

#include "hdp/openset.h"
#include "internal.h"

static hdp_status check_index(const hdp_model *m, uint32_t index)
{
    if (!m)
        return HDP_ERR_NULL;
    return index < m->n_categories ? HDP_OK : HDP_ERR_CATEGORY_INDEX;
}

hdp_status hdp_score_category(hdp_model *m, const hdp_bow *view, uint32_t index, hdp_real *score)
{
    hdp_status st = score ? check_index(m, index) : HDP_ERR_NULL;
    if (st == HDP_OK)
        st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    hdpi_ask_prepare(m, view);
    const hdp_real s = hdpi_ask_score(m, &m->cat[index], view);
    if (!isfinite(s))
        return HDP_ERR_NUMERIC;
    *score = s;
    return HDP_OK;
}

hdp_status hdp_nearest_distance(hdp_model *m, const hdp_bow *view, uint32_t index, hdp_real *chi2)
{
    hdp_status st = chi2 ? check_index(m, index) : HDP_ERR_NULL;
    if (st == HDP_OK)
        st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    hdpi_hist_prepare(m, view);
    *chi2 = (hdp_real)hdpi_nearest_chi2(m, &m->cat[index]);
    return HDP_OK;
}

hdp_status hdp_score_stored_view(hdp_model *m, uint32_t index, uint32_t j, hdp_real *score)
{
    hdp_status st = score ? check_index(m, index) : HDP_ERR_NULL;
    if (st != HDP_OK)
        return st;
    if (m->cfg.method != HDP_METHOD_LOCAL_HDP)
        return HDP_ERR_CFG_METHOD;
    const hdpi_category *c = &m->cat[index];
    if (j >= c->ring_count)
        return HDP_ERR_VIEW_INDEX;
    const uint32_t slot = hdpi_ring_slot(m, c, j);
    const hdp_bow view = hdpi_ring_view(m, c, slot);
    st = hdpi_check_view(m, &view); /* stamps the scratch histogram's words */
    if (st != HDP_OK)
        return st;
    hdpi_ask_prepare(m, &view);
    const hdp_real s = hdpi_local_hdp_score_but(m, c, &view, slot);
    if (!isfinite(s))
        return HDP_ERR_NUMERIC;
    *score = s;
    return HDP_OK;
}

/* The leave-one-out scores of category index's stored views against a
 * view's score: their mean and shrunk spread (hdp_unknown_score) and the
 * smoothed share of them above it (hdp_open_set's novelty). */
typedef struct self_stats {
    double z;       /* standard deviations the score lies below the mean */
    double above;   /* sum over stored views of Phi((s_j - score) / HDP_NOVELTY_BANDWIDTH) */
    uint32_t n;     /* stored views */
} self_stats;

/* Category index's stored views' leave-one-out scores, from its cache or
 * computed into it: they change only when the category does, so an ask's
 * open-set reading costs one pass over S numbers, not S scores. */
static hdp_status self_scores_of(hdp_model *m, uint32_t index, const hdp_real **scores)
{
    hdpi_category *c = &m->cat[index];
    for (uint32_t j = 0; !c->self_fresh && j < c->ring_count; j++) {
        const hdp_status st = hdp_score_stored_view(m, index, j, &c->self_scores[j]);
        if (st != HDP_OK)
            return st;
    }
    c->self_fresh = true;
    *scores = c->self_scores;
    return HDP_OK;
}

static hdp_status self_stats_of(hdp_model *m, uint32_t index, hdp_real score, self_stats *out)
{
    hdp_status st = check_index(m, index);
    if (st != HDP_OK)
        return st;
    if (m->cfg.method != HDP_METHOD_LOCAL_HDP)
        return HDP_ERR_CFG_METHOD;
    if (!isfinite(score))
        return HDP_ERR_NUMERIC;
    const uint32_t n = m->cat[index].ring_count;
    const hdp_real *self = NULL;
    st = self_scores_of(m, index, &self);
    if (st != HDP_OK)
        return st;
    double sum = 0.0, sq = 0.0, above = 0.0;
    for (uint32_t j = 0; j < n; j++) {
        const hdp_real s = self[j];
        sum += s;
        sq += (double)s * s;
        /* a Gaussian kernel of width HDP_NOVELTY_BANDWIDTH: Phi((s - score) / h) */
        above += 0.5 * erfc((score - s) / (HDP_NOVELTY_BANDWIDTH * 1.4142135623730951));
    }
    /* the spread: the stored views' sum of squares, shrunk towards the prior
     * spread with HDP_UNKNOWN_PRIOR_VIEWS pseudo-views */
    const double mean = sum / n, ss = fmax(sq - sum * sum / n, 0.0);
    const double n0 = HDP_UNKNOWN_PRIOR_VIEWS, sd0 = HDP_UNKNOWN_PRIOR_SD;
    const double sd = sqrt((ss + n0 * sd0 * sd0) / (n - 1 + n0));
    *out = (self_stats){(mean - score) / sd, above, n};
    return HDP_OK;
}

hdp_status hdp_unknown_score(hdp_model *m, uint32_t index, hdp_real score, hdp_real *unknown)
{
    self_stats s;
    hdp_status st = unknown ? self_stats_of(m, index, score, &s) : HDP_ERR_NULL;
    if (st == HDP_OK)
        *unknown = (hdp_real)s.z;
    return st;
}

hdp_status hdp_confidence(hdp_real margin, hdp_real novelty, hdp_real *confidence)
{
    if (!confidence)
        return HDP_ERR_NULL;
    if (!(margin >= 0.0) || !(novelty >= 0.0 && novelty <= 1.0))
        return HDP_ERR_NUMERIC;
    const double m = fmin((double)margin, HDP_CONFIDENCE_MARGIN_MAX) + HDP_CONFIDENCE_MARGIN_EPS;
    const double x = HDP_CONFIDENCE_BIAS + HDP_CONFIDENCE_LOG_MARGIN * log(m) + HDP_CONFIDENCE_NOVELTY * novelty;
    *confidence = (hdp_real)(1.0 / (1.0 + exp(-x)));
    return HDP_OK;
}

hdp_status hdp_open_set(hdp_model *m, const hdp_answer *a, hdp_open_answer *out)
{
    if (!a || !out || !a->ranked || !a->scores)
        return HDP_ERR_NULL;
    if (a->n < 1)
        return HDP_ERR_CATEGORY_INDEX;
    self_stats s;
    hdp_status st = self_stats_of(m, a->best, a->scores[0], &s);
    if (st != HDP_OK)
        return st;
    const double novelty = s.above / (s.n + 1);
    hdp_real p = (hdp_real)NAN; /* a top-1 answer of several categories: no runner-up, no margin */
    if (a->n > 1 || m->n_categories == 1) {
        const double margin = a->n > 1 ? (double)(a->scores[0] - a->scores[1]) : HDP_CONFIDENCE_MARGIN_MAX;
        st = hdp_confidence((hdp_real)margin, (hdp_real)novelty, &p);
        if (st != HDP_OK)
            return st;
    }
    *out = (hdp_open_answer){(hdp_real)s.z, (hdp_real)novelty, p, novelty > HDP_NOVELTY_THRESHOLD};
    return HDP_OK;
}
