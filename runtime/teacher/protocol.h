/* The open-ended simulated teacher (Kasaei et al.; the paper's "Open-Ended
 * Evaluation"), test-then-train, against any learner:
 *  1. teach a new category with 3 randomly chosen views;
 *  2. ask about unseen views of the learned categories, round robin over
 *     them; on a wrong answer send a correction (the true label);
 *  3. keep a window of the last 3n answers since the last new category
 *     (n = learned categories; all of them while fewer than 3n); when its
 *     accuracy exceeds 0.67 and at least n questions were asked since the
 *     last new category, introduce the next category;
 *  4. stop when no category is left ("lack of data"), when the learned
 *     categories have no unseen views left, or when 100 questions pass after
 *     the window is full without reaching the threshold ("breakpoint").
 * The category order and each category's view order come from the seed. The
 * learner is reached through callbacks, so the same run can go to a model in
 * this process or to a recognizer over LCM. */
#ifndef TP_PROTOCOL_H
#define TP_PROTOCOL_H

#include <stdint.h>

#include "hdp/hdp.h"

#define TP_TEACH_VIEWS 3u
#define TP_WINDOW_FACTOR 3u      /* window of 3n answers */
#define TP_THRESHOLD 0.67        /* accuracy that introduces the next category */
#define TP_BREAKPOINT 100u       /* questions after a full window without reaching it */

typedef struct tp_category {
    char label[HDP_LABEL_MAX];
    uint32_t n_views;
    const hdp_bow *views;        /* [n_views] */
} tp_category;

typedef struct tp_dataset {
    uint32_t n_categories;
    const tp_category *categories;
} tp_dataset;

/* What the protocol needs of a learner; each returns 0, or -1 to abort. An
 * ask that answers "unknown" (no known category: the open-set answer) leaves
 * best empty (TP_UNKNOWN); since the teacher asks only about categories it
 * introduced, that counts as a miss in the window, #QCI, GCA and APA, and is
 * answered with a correction, as a wrong label is. */
#define TP_UNKNOWN ""
typedef struct tp_learner {
    void *user;
    int (*teach)(void *user, const char *label, const hdp_bow *view);
    int (*correct)(void *user, const char *label, const hdp_bow *view);
    int (*ask)(void *user, const hdp_bow *view, char best[HDP_LABEL_MAX]);
    /* mean views stored per learned category (AIC) */
    int (*stored_views)(void *user, double *mean);
} tp_learner;

typedef enum tp_stop {
    TP_STOP_LACK_OF_DATA = 1,  /* every category was introduced and learned */
    TP_STOP_VIEWS_EXHAUSTED,   /* no unseen views of the learned categories are left */
    TP_STOP_BREAKPOINT,        /* the threshold was not reached in time */
    TP_STOP_LEARNER_ERROR      /* a learner call failed */
} tp_stop;

const char *tp_stop_str(tp_stop s);

/* a[i] = a seeded permutation of 0..n-1 (splitmix64; the protocol's orders). */
void tp_shuffle(uint32_t *a, uint32_t n, uint64_t *rng);

/* Called after each answer (NULL: not called). */
typedef void (*tp_answer_fn)(void *user, uint32_t iteration, const char *truth,
                             const char *predicted);

typedef struct tp_result {
    tp_stop stop;
    uint32_t learned;        /* #LC: categories introduced */
    uint32_t iterations;     /* #QCI: questions asked (each with its correction, if any) */
    uint32_t correct;        /* right answers */
    uint32_t teaches;        /* teach calls (3 per new category) */
    uint32_t unknown;        /* answers "unknown" (TP_UNKNOWN), of iterations */
    double gca;              /* global classification accuracy: correct / iterations */
    double apa;              /* mean over learned categories of their accuracy */
    double aic;              /* mean views stored per category at the end */
    uint64_t trace_hash;     /* FNV-1a over every (truth, answer): equal runs, equal hashes */
} tp_result;

/* Runs the protocol; 0, or -1 when the dataset is unusable or memory ran out. */
int tp_run(const tp_dataset *data, uint64_t seed, const tp_learner *learner, tp_answer_fn on_answer,
           void *answer_user, tp_result *out);

#endif
