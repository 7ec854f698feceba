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

hdp_status hdp_unknown_score(hdp_model *m, uint32_t index, hdp_real score, hdp_real *unknown)
{
    hdp_status st = unknown ? check_index(m, index) : HDP_ERR_NULL;
    if (st != HDP_OK)
        return st;
    if (m->cfg.method != HDP_METHOD_LOCAL_HDP)
        return HDP_ERR_CFG_METHOD;
    if (!isfinite(score))
        return HDP_ERR_NUMERIC;
    const uint32_t n = m->cat[index].ring_count;
    double sum = 0.0, sq = 0.0;
    for (uint32_t j = 0; j < n; j++) {
        hdp_real s;
        st = hdp_score_stored_view(m, index, j, &s);
        if (st != HDP_OK)
            return st;
        sum += s;
        sq += (double)s * s;
    }
    /* the spread: the stored views' sum of squares, shrunk towards the prior
     * spread with HDP_UNKNOWN_PRIOR_VIEWS pseudo-views */
    const double mean = sum / n, ss = fmax(sq - sum * sum / n, 0.0);
    const double n0 = HDP_UNKNOWN_PRIOR_VIEWS, sd0 = HDP_UNKNOWN_PRIOR_SD;
    const double sd = sqrt((ss + n0 * sd0 * sd0) / (n - 1 + n0));
    *unknown = (hdp_real)((mean - score) / sd);
    return HDP_OK;
}
