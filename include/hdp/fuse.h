/*
 * libhdp: one answer from several views of one object (a tracked object seen
 * from two cameras, or twice), issue 14 item 5 "a second look". Additive to
 * hdp.h; same rules (no allocation, nothing learned changes).
 */
#ifndef HDP_FUSE_H
#define HDP_FUSE_H

#include "hdp/hdp.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Scores every category against each of the n_views views (n_views >= 1)
 * and ranks the categories by the sum of their scores over the views: for
 * the log-likelihood scores, the views are independent evidence of one
 * object. answer->scores holds the sums (higher is better). Every view is
 * checked before any is scored: a bad one fails the call with its status
 * and the answer unchanged. n_views 1 answers as hdp_ask() does. */
hdp_status hdp_ask_fused(hdp_model *m, const hdp_bow *views, uint32_t n_views, hdp_answer *answer);

#ifdef __cplusplus
}
#endif
#endif /* HDP_FUSE_H */
