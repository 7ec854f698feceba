#include "learners.h"

#include <stdlib.h>
#include <string.h>

#include "hdp/openset.h"
#include "hdpmsg_request_header_t.h"

/* ---- in process --------------------------------------------------------- */

static int inproc_teach(void *user, const char *label, const hdp_bow *view)
{
    tp_inproc *p = user;
    p->last = hdp_teach(p->m, label, view);
    return p->last == HDP_OK ? 0 : -1;
}

static int inproc_correct(void *user, const char *label, const hdp_bow *view)
{
    tp_inproc *p = user;
    p->last = hdp_correct(p->m, label, view);
    return p->last == HDP_OK ? 0 : -1;
}

static int inproc_ask(void *user, const hdp_bow *view, char best[HDP_LABEL_MAX])
{
    tp_inproc *p = user;
    hdp_answer a = {p->ranked, p->scores, hdp_model_config(p->m)->max_categories, 0, 0};
    hdp_category_info info;
    p->last = hdp_ask(p->m, view, &a);
    if (p->last == HDP_OK)
        p->last = hdp_category(p->m, a.best, &info);
    hdp_real u = 0;
    if (p->last == HDP_OK && p->unknown_on)
        p->last = hdp_unknown_score(p->m, a.best, a.scores[0], &u);
    if (p->last != HDP_OK)
        return -1;
    if (p->unknown_on && u > p->unknown_threshold) {
        best[0] = '\0';
        return 0;
    }
    strncpy(best, info.label, HDP_LABEL_MAX - 1);
    best[HDP_LABEL_MAX - 1] = '\0';
    return 0;
}

static int inproc_stored(void *user, double *mean)
{
    tp_inproc *p = user;
    uint32_t n = hdp_num_categories(p->m), total = 0;
    for (uint32_t i = 0; i < n; i++) {
        hdp_category_info info;
        if (hdp_category(p->m, i, &info) != HDP_OK)
            return -1;
        total += p->aic_taught ? info.views_taught : info.views_stored;
    }
    *mean = n ? (double)total / n : 0;
    return 0;
}

int tp_inproc_init(tp_inproc *p, hdp_model *m)
{
    uint32_t cap = hdp_model_config(m)->max_categories;
    p->m = m;
    p->last = HDP_OK;
    p->aic_taught = 0;
    p->unknown_on = 0;
    p->unknown_threshold = 0;
    p->ranked = calloc(cap, sizeof *p->ranked);
    p->scores = calloc(cap, sizeof *p->scores);
    return p->ranked && p->scores ? 0 : -1;
}

void tp_inproc_free(tp_inproc *p)
{
    free(p->ranked);
    free(p->scores);
    p->ranked = NULL;
    p->scores = NULL;
}

void tp_inproc_learner(tp_inproc *p, tp_learner *out)
{
    *out = (tp_learner){p, inproc_teach, inproc_correct, inproc_ask, inproc_stored};
}

/* ---- over LCM ----------------------------------------------------------- */

static int remote_call(tp_remote *r, int8_t op, const char *label, const hdp_bow *view)
{
    if (tc_call_bow(r->client, op, label, view, 0, &r->last) != 0)
        return -1;
    return r->last.status == HDPMSG_RESULT_T_STATUS_OK ? 0 : -1;
}

static int remote_teach(void *user, const char *label, const hdp_bow *view)
{
    return remote_call(user, HDPMSG_REQUEST_HEADER_T_OP_TEACH, label, view);
}

static int remote_correct(void *user, const char *label, const hdp_bow *view)
{
    return remote_call(user, HDPMSG_REQUEST_HEADER_T_OP_CORRECT, label, view);
}

static int remote_ask(void *user, const hdp_bow *view, char best[HDP_LABEL_MAX])
{
    tp_remote *r = user;
    if (remote_call(r, HDPMSG_REQUEST_HEADER_T_OP_ASK, "", view) != 0)
        return -1;
    memcpy(best, r->last.label, HDP_LABEL_MAX);
    best[r->last.unknown ? 0 : HDP_LABEL_MAX - 1] = '\0'; /* unknown: TP_UNKNOWN */
    return 0;
}

static int remote_stored(void *user, double *mean)
{
    tp_remote *r = user;
    const hdpmsg_model_status_t *st;
    if (tc_status(r->client, &st) != 0)
        return -1;
    int64_t total = 0;
    for (int32_t i = 0; i < st->n_categories; i++)
        total += st->categories[i].views_stored;
    *mean = st->n_categories ? (double)total / st->n_categories : 0;
    return 0;
}

void tp_remote_learner(tp_remote *r, tp_learner *out)
{
    *out = (tp_learner){r, remote_teach, remote_correct, remote_ask, remote_stored};
}
