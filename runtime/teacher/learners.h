/* The two learners of the simulated teacher: a libhdp model in this process,
 * and a recognizer over LCM. */
#ifndef TP_LEARNERS_H
#define TP_LEARNERS_H

#include "client.h"
#include "protocol.h"

/* In process: calls hdp_teach / hdp_correct / hdp_ask on m. The answer
 * arrays hold max_categories entries each. */
typedef struct tp_inproc {
    hdp_model *m;
    uint32_t *ranked;
    hdp_real *scores;
    hdp_status last;  /* status of the last failed call */
    int aic_taught;   /* AIC from views taught (corrections included) instead of views stored */
    int unknown_on;   /* answer "unknown" (TP_UNKNOWN) when hdp_unknown_score > unknown_threshold */
    double unknown_threshold; /* standard deviations (include/hdp/openset.h) */
} tp_inproc;

int tp_inproc_init(tp_inproc *p, hdp_model *m);
void tp_inproc_free(tp_inproc *p);
void tp_inproc_learner(tp_inproc *p, tp_learner *out);

/* Over LCM through a tc_client; a reply that is not OK fails the call; a
 * reply with unknown set is the answer TP_UNKNOWN. */
typedef struct tp_remote {
    tc_client *client;
    hdpmsg_result_t last; /* the last reply */
} tp_remote;

void tp_remote_learner(tp_remote *r, tp_learner *out);

#endif
