/*
 * libhdp open-set support: how far a view is from what a category was taught,
 * so that a caller can answer "unknown" (an object of no known category)
 * instead of the best label. Additive to hdp.h; same rules (no allocation,
 * nothing learned changes, a status for every call). docs/core.md, "Open set".
 */
#ifndef HDP_OPENSET_H
#define HDP_OPENSET_H

#include "hdp/hdp.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The ask score of view against category `index` alone: the value hdp_ask()
 * ranks it by (hdp_answer.scores). Any method. */
hdp_status hdp_score_category(hdp_model *m, const hdp_bow *view, uint32_t index, hdp_real *score);

/* Stored view j (hdp_category_view order) of category `index` scored against
 * its own category as an ask would, with view j left out of the nearest-view
 * term of HDP_SCORE_LDA_NEAREST (leave-one-out; the category's LDA was taught
 * it, so that part is not left out). HDP_ERR_VIEW_INDEX for a j past the
 * ring; HDP_ERR_CFG_METHOD for a method other than Local-HDP. */
hdp_status hdp_score_stored_view(hdp_model *m, uint32_t index, uint32_t j, hdp_real *score);

/* The chi-squared distance (0..2) between the view's normalised word counts
 * and the nearest stored view of category `index`. Any method. */
hdp_status hdp_nearest_distance(hdp_model *m, const hdp_bow *view, uint32_t index, hdp_real *chi2);

/* The prior spread of hdp_unknown_score: score units (nats per token at
 * HDP_SCORE_LDA_NEAREST), the median spread of 20 stored views of real
 * classes (docs/core.md, "Open set"). */
#define HDP_UNKNOWN_PRIOR_SD 0.6
/* The weight of that prior spread, in views. */
#define HDP_UNKNOWN_PRIOR_VIEWS 3.0

/* The unknown score of a view whose best category is `index` and whose ask
 * score against it is `score` (hdp_answer.scores[0]): how many standard
 * deviations the score lies below the mean of the leave-one-out scores of the
 * category's own stored views (hdp_score_stored_view). Dimensionless, higher
 * is more unknown; it is measured against the category itself, so it does not
 * depend on how many categories there are. The standard deviation is the
 * stored views' shrunk towards HDP_UNKNOWN_PRIOR_SD with
 * HDP_UNKNOWN_PRIOR_VIEWS pseudo-views: a young category (3 views of one
 * object) has not shown its spread yet. Local-HDP only (HDP_ERR_CFG_METHOD). */
hdp_status hdp_unknown_score(hdp_model *m, uint32_t index, hdp_real score, hdp_real *unknown);

#ifdef __cplusplus
}
#endif
#endif /* HDP_OPENSET_H */
