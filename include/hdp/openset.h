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

/* ---- Novelty and confidence (docs/core.md, "Open set") ------------------
 * hdp_open_set() reads an answer of hdp_ask() (pruned or not: it needs the
 * top two scores, so capacity >= 2 for a margin) and returns, from one pass
 * over the best category's stored views:
 * - novelty: the share of the best category's own stored views whose
 *   leave-one-out score (hdp_score_stored_view) lies above the view's, of
 *   their number + 1, each view counted smoothly (Phi((s_j - score) / h),
 *   h = HDP_NOVELTY_BANDWIDTH): a smoothed conformal rank, 0..1, higher is
 *   more novel. Measured against the category itself, like
 *   hdp_unknown_score, but with no assumption on the shape of the scores'
 *   spread; the smoothing keeps apart views that all score below every
 *   stored one (a plain rank ties them at n / (n + 1)).
 * - confidence: the probability that answer->best is the view's category,
 *   from hdp_confidence(margin, novelty), margin = scores[0] - scores[1]
 *   (HDP_CONFIDENCE_MARGIN_MAX with one category). A view of a category never
 *   taught has no right label, so a novel view gets a low confidence too.
 *   NaN for an answer of one entry when there are several categories (an
 *   ask of capacity 1): the margin needs the runner-up, and its exact score
 *   costs about what a top-2 ask costs, not a top-1.
 * The constants below were fitted by `make open-set` on its selection seeds
 * (101-103, the first half of the classes held out); the report seeds
 * (1-3, the other half) never chose them. */

/* Confidence = 1 / (1 + exp(-(BIAS + LOG_MARGIN ln(min(margin, MAX) + EPS)
 * + NOVELTY novelty))): a logistic fit of "the label is right" (margin in
 * score units, nats per token at HDP_SCORE_LDA_NEAREST). The bias: */
#define HDP_CONFIDENCE_BIAS 2.3664
/* The weight of ln(margin): positive, so the confidence rises with the margin. */
#define HDP_CONFIDENCE_LOG_MARGIN 0.6559
/* The weight of the novelty: negative, a novel view is less likely named right. */
#define HDP_CONFIDENCE_NOVELTY -2.7824
/* Margins above this count as this (and a one-category answer's margin is it). */
#define HDP_CONFIDENCE_MARGIN_MAX 4.0
/* Added to the margin before the logarithm (a margin of 0 stays finite). */
#define HDP_CONFIDENCE_MARGIN_EPS 0.001
/* The kernel width of the novelty, score units: a third of
 * HDP_UNKNOWN_PRIOR_SD (set a priori, not tuned). */
#define HDP_NOVELTY_BANDWIDTH 0.2
/* hdp_open_answer.unknown: novelty above this (chosen on the selection seeds
 * as the highest level flagging at least 0.70 of the held-out classes' views). */
#define HDP_NOVELTY_THRESHOLD 0.8509

/* What hdp_open_set returns. */
typedef struct hdp_open_answer {
    hdp_real unknown_z;  /* hdp_unknown_score of the best category (standard deviations) */
    hdp_real novelty;    /* 0..1, higher is more novel (above) */
    hdp_real confidence; /* 0..1: the probability that the best label is right; NaN without a runner-up */
    int unknown;         /* 1: novelty > HDP_NOVELTY_THRESHOLD */
} hdp_open_answer;

/* The open-set reading of answer a (filled by hdp_ask on view, nothing
 * changed since). Local-HDP only (HDP_ERR_CFG_METHOD); HDP_ERR_NULL for a
 * missing pointer, HDP_ERR_CATEGORY_INDEX for an empty answer. */
hdp_status hdp_open_set(hdp_model *m, const hdp_answer *a, hdp_open_answer *out);

/* The calibrated confidence of a label whose score leads the second by
 * margin (>= 0) with the given novelty (0..1); increasing in margin,
 * decreasing in novelty. HDP_ERR_NUMERIC for a value out of range. */
hdp_status hdp_confidence(hdp_real margin, hdp_real novelty, hdp_real *confidence);

#ifdef __cplusplus
}
#endif
#endif /* HDP_OPENSET_H */
