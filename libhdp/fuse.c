/* One answer from several views of one object (include/hdp/fuse.h): the
 * categories' scores summed over the views, ranked as hdp_ask() ranks. */
#include <math.h>

#include "hdp/fuse.h"
#include "internal.h"

hdp_status hdp_ask_fused(hdp_model *m, const hdp_bow *views, uint32_t n_views, hdp_answer *ans)
{
    if (!m || !views || !ans || !ans->ranked || !ans->scores)
        return HDP_ERR_NULL;
    if (n_views == 0)
        return HDP_ERR_VIEW_EMPTY;
    for (uint32_t v = 0; v < n_views; v++) {
        const hdp_status st = hdpi_check_view(m, &views[v]);
        if (st != HDP_OK)
            return st;
    }
    const uint32_t C = m->n_categories;
    if (C == 0)
        return HDP_ERR_NO_CATEGORIES;
    if (ans->capacity < C)
        return HDP_ERR_BUFFER_SMALL;
    hdp_real *sum = m->s.scores;
    for (uint32_t i = 0; i < C; i++)
        sum[i] = 0;
    for (uint32_t v = 0; v < n_views; v++) {
        hdpi_check_view(m, &views[v]); /* stamps the view's words for the nearest-view term */
        hdpi_ask_prepare(m, &views[v]);
        for (uint32_t i = 0; i < C; i++) {
            sum[i] += hdpi_ask_score(m, &m->cat[i], &views[v]);
            if (!isfinite(sum[i]))
                return HDP_ERR_NUMERIC;
        }
    }
    hdpi_rank(m, ans);
    return HDP_OK;
}
