#include "protocol.h"

#include <stdlib.h>
#include <string.h>

const char *tp_stop_str(tp_stop s)
{
    switch (s) {
    case TP_STOP_LACK_OF_DATA: return "lack of data (every category learned)";
    case TP_STOP_VIEWS_EXHAUSTED: return "no unseen views left";
    case TP_STOP_BREAKPOINT: return "breakpoint (threshold not reached)";
    case TP_STOP_LEARNER_ERROR: return "learner error";
    }
    return "unknown";
}

/* splitmix64: small, seeded, the same everywhere. */
static uint64_t next_random(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void tp_shuffle(uint32_t *a, uint32_t n, uint64_t *rng)
{
    for (uint32_t i = 0; i < n; i++)
        a[i] = i;
    for (uint32_t i = n; i > 1; i--) {
        uint32_t j = (uint32_t)(next_random(rng) % i);
        uint32_t t = a[i - 1];
        a[i - 1] = a[j];
        a[j] = t;
    }
}

static uint64_t fnv1a(uint64_t h, const char *s)
{
    for (size_t i = 0; i <= strlen(s); i++)
        h = (h ^ (uint8_t)s[i]) * 0x100000001b3ULL;
    return h;
}

/* The run's state; arrays sized by the dataset. */
typedef struct run {
    const tp_dataset *data;
    const tp_learner *L;
    uint32_t *order;        /* [C] category introduced k-th */
    uint32_t **views;       /* [C][n_views] view order of each category */
    uint32_t *next_view;    /* [C] views used so far */
    uint32_t *asked;        /* [C] questions about it */
    uint32_t *right;        /* [C] right answers about it */
    uint8_t *window;        /* [3C] ring of right (1) / wrong (0) since the last introduction */
    uint32_t since_intro;   /* answers since the last new category */
    uint32_t rr;            /* round-robin position among the learned */
    tp_result *res;
} run;

static int alloc_run(run *r, const tp_dataset *d, uint64_t *rng)
{
    uint32_t C = d->n_categories;
    r->order = calloc(C, sizeof *r->order);
    r->views = calloc(C, sizeof *r->views);
    r->next_view = calloc(C, sizeof *r->next_view);
    r->asked = calloc(C, sizeof *r->asked);
    r->right = calloc(C, sizeof *r->right);
    r->window = calloc((size_t)TP_WINDOW_FACTOR * C, 1);
    if (!r->order || !r->views || !r->next_view || !r->asked || !r->right || !r->window)
        return -1;
    tp_shuffle(r->order, C, rng);
    for (uint32_t c = 0; c < C; c++) {
        r->views[c] = calloc(d->categories[c].n_views ? d->categories[c].n_views : 1, sizeof(uint32_t));
        if (!r->views[c])
            return -1;
        tp_shuffle(r->views[c], d->categories[c].n_views, rng);
    }
    return 0;
}

static void free_run(run *r)
{
    for (uint32_t c = 0; r->views && c < r->data->n_categories; c++)
        free(r->views[c]);
    free(r->order);
    free(r->views);
    free(r->next_view);
    free(r->asked);
    free(r->right);
    free(r->window);
}

/* The next unseen view of category c, or NULL. */
static const hdp_bow *take_view(run *r, uint32_t c)
{
    const tp_category *cat = &r->data->categories[c];
    if (r->next_view[c] >= cat->n_views)
        return NULL;
    return &cat->views[r->views[c][r->next_view[c]++]];
}

static int introduce(run *r)
{
    uint32_t c = r->order[r->res->learned];
    const char *label = r->data->categories[c].label;
    for (uint32_t i = 0; i < TP_TEACH_VIEWS; i++) {
        const hdp_bow *v = take_view(r, c);
        if (!v)
            break;
        if (r->L->teach(r->L->user, label, v) != 0)
            return -1;
        r->res->teaches++;
    }
    r->res->learned++;
    r->since_intro = 0;
    return 0;
}

/* The next learned category with an unseen view, round robin; UINT32_MAX when none. */
static uint32_t next_category(run *r)
{
    uint32_t n = r->res->learned;
    for (uint32_t k = 0; k < n; k++) {
        uint32_t c = r->order[(r->rr + k) % n];
        if (r->next_view[c] < r->data->categories[c].n_views) {
            r->rr = (r->rr + k + 1) % n;
            return c;
        }
    }
    return UINT32_MAX;
}

static double window_accuracy(const run *r, uint32_t size)
{
    uint32_t cap = TP_WINDOW_FACTOR * r->data->n_categories, right = 0;
    for (uint32_t i = 0; i < size; i++)
        right += r->window[(r->since_intro - 1 - i) % cap];
    return (double)right / size;
}

/* One question about category c: ask, correct when wrong, record. */
static int question(run *r, uint32_t c, tp_answer_fn on_answer, void *user)
{
    const char *truth = r->data->categories[c].label;
    const hdp_bow *v = take_view(r, c);
    char best[HDP_LABEL_MAX] = "";
    if (r->L->ask(r->L->user, v, best) != 0)
        return -1;
    int ok = strcmp(best, truth) == 0;
    if (!ok && r->L->correct(r->L->user, truth, v) != 0)
        return -1;
    r->res->iterations++;
    r->res->correct += (uint32_t)ok;
    r->res->unknown += best[0] == '\0';
    r->asked[c]++;
    r->right[c] += (uint32_t)ok;
    r->window[r->since_intro % (TP_WINDOW_FACTOR * r->data->n_categories)] = (uint8_t)ok;
    r->since_intro++;
    r->res->trace_hash = fnv1a(fnv1a(r->res->trace_hash, truth), best);
    if (on_answer)
        on_answer(user, r->res->iterations, truth, best);
    return 0;
}

/* What to do after an answer: 0 go on, -1 introduce the next category, or a tp_stop. */
static int decide(const run *r)
{
    uint32_t n = r->res->learned, full = TP_WINDOW_FACTOR * n;
    uint32_t size = r->since_intro < full ? r->since_intro : full;
    if (r->since_intro >= n && window_accuracy(r, size) > TP_THRESHOLD)
        return r->res->learned == r->data->n_categories ? TP_STOP_LACK_OF_DATA : -1;
    if (r->since_intro >= full + TP_BREAKPOINT)
        return TP_STOP_BREAKPOINT;
    return 0;
}

static tp_stop loop(run *r, tp_answer_fn on_answer, void *user)
{
    if (introduce(r) != 0)
        return TP_STOP_LEARNER_ERROR;
    for (;;) {
        uint32_t c = next_category(r);
        if (c == UINT32_MAX)
            return TP_STOP_VIEWS_EXHAUSTED;
        if (question(r, c, on_answer, user) != 0)
            return TP_STOP_LEARNER_ERROR;
        int next = decide(r);
        if (next < 0 && introduce(r) != 0)
            return TP_STOP_LEARNER_ERROR;
        if (next > 0)
            return (tp_stop)next;
    }
}

static void summarise(const run *r)
{
    tp_result *res = r->res;
    uint32_t cats = 0;
    double sum = 0;
    res->gca = res->iterations ? (double)res->correct / res->iterations : 0;
    for (uint32_t k = 0; k < res->learned; k++) {
        uint32_t c = r->order[k];
        if (r->asked[c]) {
            sum += (double)r->right[c] / r->asked[c];
            cats++;
        }
    }
    res->apa = cats ? sum / cats : 0;
    if (r->L->stored_views(r->L->user, &res->aic) != 0)
        res->aic = 0;
}

int tp_run(const tp_dataset *data, uint64_t seed, const tp_learner *learner, tp_answer_fn on_answer,
           void *answer_user, tp_result *out)
{
    run r;
    memset(&r, 0, sizeof r);
    memset(out, 0, sizeof *out);
    out->trace_hash = 0xcbf29ce484222325ULL;
    if (!data || data->n_categories == 0 || !learner)
        return -1;
    r.data = data;
    r.L = learner;
    r.res = out;
    uint64_t rng = seed;
    int rc = alloc_run(&r, data, &rng);
    if (rc == 0) {
        out->stop = loop(&r, on_answer, answer_user);
        summarise(&r);
    }
    free_run(&r);
    return rc;
}
