/* hdp-eval-open-set: how well "unknown" is told from a known category, with
 * classes held out (never taught). Per run (seed s): N classes drawn from a
 * pool are held out; the views of the other classes are dealt to folds (by
 * instance unless --split view); for each fold a Local-HDP model is taught
 * every known-class view outside the fold and asked the fold's views, those
 * of the known classes and those of the held-out ones. Every candidate
 * unknown score of each answer is kept; the tool prints the AUROC of each,
 * and for the shipped one (hdp_unknown_score) the true-unknown and
 * false-unknown rates at the given threshold, or at the threshold that
 * maximises their difference on these runs when none is given.
 * docs/evaluation.md, "Open-set answers". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "evaldata.h"
#include "folds.h"
#include "hdp/openset.h"
#include "outpaths.h"

/* The candidate unknown scores, higher = more unknown. */
enum { U_NOVELTY, U_SELF_Z, U_SELF_RANK, U_SELF_GAP, U_NEAREST, U_SCORE, U_MARGIN,
       U_D1, U_D2, U_D3, U_Z1, U_Z2, U_Z3, U_Q1, U_Q2, U_Q3, U_LDA, U_LDA_Z, U_AGREE, U_MEAN1, U_SD1, U_MEAN3, U_SD3,
       U_D1B, U_N, U_UNSURE, U_COUNT };
static const char *const u_names[U_COUNT] = {"novelty", "self_z", "self_rank", "self_gap", "nearest_chi2", "neg_score",
                                             "neg_margin", "d1", "d2", "d3", "z1", "z2", "z3", "q1", "q2", "q3",
                                             "neg_lda", "lda_z", "disagree", "mean1", "sd1", "mean3", "sd3",
                                             "d1_second", "ring_n", "unsure"};
static const char *const u_about[U_COUNT] = {
    "hdp_open_set novelty: share of the best category's own stored views scoring above the view (shipped)",
    "std devs below the best category's own stored views (hdp_unknown_score)",
    "share of the best category's own stored views scoring above the view (conformal)",
    "mean score of the best category's own stored views minus the view's",
    "chi-squared distance to the nearest stored view of any category",
    "minus the best category's score",
    "minus (best score - second score)",
    "1st nearest chi2 to the best category", "2nd", "3rd",
    "z of d1 against the category's leave-one-out 1st-nearest distances", "z of d2 (LOO 2nd)", "z of d3 (LOO 3rd)",
    "quantile of d1 among LOO 1st-nearest", "q of d2", "q of d3",
    "minus the LDA part of the best score", "z of the LDA part against stored views' LOO",
    "nearest-view category differs from the best (plus self_z/100)", "mean LOO d1", "sd LOO d1",
    "mean LOO d3", "sd LOO d3", "d1 to the second category", "stored views",
    "1 - hdp_open_set confidence"};

typedef struct answer {
    double u[U_COUNT];
    uint8_t unknown; /* the view's class was held out */
    uint8_t right;   /* known class and the best label is it */
} answer;

typedef struct os_opts {
    ev_options ev;
    uint32_t held_out, runs, folds, folds_run;
    int pool;            /* 0 every class, 1 the first half, 2 the second (classes shuffled by seed 0) */
    ev_split split;
    double threshold;    /* NAN: choose */
    const char *json;
    const char *answers; /* NULL, or a TSV of every answer's scores */
    const char *from;    /* NULL, or such a TSV to report from instead of running */
} os_opts;

typedef struct os_job {
    const os_opts *o;
    const ev_data *d;
    hdp_config cfg;
    uint64_t seed;
    const uint8_t *held;        /* [classes] 1 = held out */
    uint32_t *fold, *order;     /* [views] */
    answer *ans;                /* [views]: one answer per view */
    uint8_t *asked;             /* [views] */
    int failed;
    char why[256];
} os_job;

/* ---- one fold ------------------------------------------------------------ */

static double rank_above(const hdp_real *self, uint32_t n, double score)
{
    uint32_t above = 0;
    for (uint32_t j = 0; j < n; j++)
        above += self[j] > score;
    return (double)above / (n + 1);
}

/* The leave-one-out k-th nearest distances (k = 1..3) of a category's
 * stored views among its others, computed once a fold (the model does not
 * change while the fold is asked). */
typedef struct loo_cache {
    uint8_t *done;   /* [categories] */
    double *loo;     /* [categories][stored][3] */
    double *dense;   /* [vocab] zero between calls */
    hdp_bow *ring;   /* [stored] */
    uint32_t stored;
} loo_cache;

static double chi2_bow(const hdp_bow *a, const hdp_bow *b, double *dense)
{
    double ta = 0, tb = 0, d = 0, overlap = 0;
    for (uint32_t n = 0; n < a->n; n++)
        ta += a->counts[n];
    for (uint32_t n = 0; n < a->n; n++)
        dense[a->ids[n]] = a->counts[n] / ta;
    for (uint32_t n = 0; n < b->n; n++)
        tb += b->counts[n];
    for (uint32_t n = 0; n < b->n; n++) {
        double p = dense[b->ids[n]], q = b->counts[n] / tb;
        d += p + q > 0 ? (p - q) * (p - q) / (p + q) : 0;
        overlap += p;
    }
    for (uint32_t n = 0; n < a->n; n++)
        dense[a->ids[n]] = 0;
    return d + (1.0 - overlap);
}

/* The three smallest distances from v to the ring's views but `skip`. */
static void nearest3(const hdp_bow *v, const hdp_bow *ring, uint32_t n, uint32_t skip, double *dense, double *k3)
{
    k3[0] = k3[1] = k3[2] = 2.0;
    for (uint32_t j = 0; j < n; j++) {
        if (j == skip)
            continue;
        double d = chi2_bow(v, &ring[j], dense);
        if (d < k3[2]) {
            k3[2] = d;
            for (int i = 2; i > 0 && k3[i] < k3[i - 1]; i--) {
                double t = k3[i]; k3[i] = k3[i - 1]; k3[i - 1] = t;
            }
        }
    }
}

static hdp_status load_ring(hdp_model *m, uint32_t c, loo_cache *lc, uint32_t *n)
{
    hdp_category_info info;
    hdp_status st = hdp_category(m, c, &info);
    for (uint32_t j = 0; st == HDP_OK && j < info.views_stored; j++)
        st = hdp_category_view(m, c, j, &lc->ring[j]);
    *n = info.views_stored;
    return st;
}

static hdp_status loo_of(hdp_model *m, uint32_t c, loo_cache *lc, const double **out)
{
    uint32_t n;
    hdp_status st = HDP_OK;
    if (!lc->done[c]) {
        st = load_ring(m, c, lc, &n);
        for (uint32_t j = 0; st == HDP_OK && j < n; j++)
            nearest3(&lc->ring[j], lc->ring, n, j, lc->dense, &lc->loo[((size_t)c * lc->stored + j) * 3]);
        lc->done[c] = st == HDP_OK;
    }
    *out = &lc->loo[(size_t)c * lc->stored * 3];
    return st;
}

static double zq(const double *loo, uint32_t n, int k, double d, double *q)
{
    double sum = 0, sq = 0, below = 0;
    for (uint32_t j = 0; j < n; j++) {
        double x = loo[j * 3 + k];
        sum += x, sq += x * x;
        below += x < d ? 1.0 : x == d ? 0.5 : 0.0;
    }
    double mean = sum / n, sd = sqrt(fmax(sq / n - mean * mean, 0.0) + 1e-4);
    *q = (below + 1.0) / (n + 2.0) + 1e-3 * d; /* d breaks ties among the saturated */
    return (d - mean) / sd;
}

/* The candidates of one answer a (best first) of view v. */
static hdp_status candidates(hdp_model *m, const hdp_bow *v, const hdp_answer *a, hdp_real *self, answer *out,
                             loo_cache *lc, double weight)
{
    hdp_category_info info;
    hdp_status st = hdp_category(m, a->best, &info);
    double nearest = 2.0;
    for (uint32_t j = 0; st == HDP_OK && j < info.views_stored; j++)
        st = hdp_score_stored_view(m, a->best, j, &self[j]);
    double mean = 0;
    for (uint32_t j = 0; st == HDP_OK && j < info.views_stored; j++)
        mean += self[j] / info.views_stored;
    out->u[U_SELF_GAP] = mean - a->scores[0];
    if (st == HDP_OK)
        out->u[U_SELF_RANK] = rank_above(self, info.views_stored, a->scores[0]);
    hdp_real u = 0;
    if (st == HDP_OK)
        st = hdp_unknown_score(m, a->best, a->scores[0], &u);
    out->u[U_SELF_Z] = u;
    uint32_t arg = a->best;
    for (uint32_t c = 0; st == HDP_OK && c < a->n; c++) {
        hdp_real chi2;
        st = hdp_nearest_distance(m, v, a->ranked[c], &chi2);
        if (chi2 < nearest)
            nearest = chi2, arg = a->ranked[c];
        if (c == 1)
            out->u[U_D1B] = chi2;
    }
    out->u[U_NEAREST] = nearest;
    out->u[U_SCORE] = -a->scores[0];
    out->u[U_MARGIN] = a->n > 1 ? -(a->scores[0] - a->scores[1]) : 0;
    const double *loo = NULL;
    uint32_t n = 0;
    if (st == HDP_OK)
        st = loo_of(m, a->best, lc, &loo);
    if (st == HDP_OK)
        st = load_ring(m, a->best, lc, &n);
    if (st != HDP_OK)
        return st;
    double k3[3];
    nearest3(v, lc->ring, n, UINT32_MAX, lc->dense, k3);
    for (int k = 0; k < 3; k++) {
        out->u[U_D1 + k] = k3[k];
        out->u[U_Z1 + k] = zq(loo, n, k, k3[k], &out->u[U_Q1 + k]);
    }
    double lda = a->scores[0] + weight * k3[0], lsum = 0, lsq = 0;
    for (uint32_t j = 0; j < n; j++) {
        double x = self[j] + weight * loo[j * 3];
        lsum += x, lsq += x * x;
    }
    double lmean = lsum / n, lsd = sqrt(fmax(lsq / n - lmean * lmean, 0.0) + 1e-4);
    out->u[U_LDA] = -lda;
    out->u[U_LDA_Z] = (lmean - lda) / lsd;
    out->u[U_AGREE] = (arg != a->best) + u / 100.0;
    double s1 = 0, q1 = 0, s3 = 0, q3 = 0;
    for (uint32_t j = 0; j < n; j++) {
        s1 += loo[j * 3], q1 += loo[j * 3] * loo[j * 3];
        s3 += loo[j * 3 + 2], q3 += loo[j * 3 + 2] * loo[j * 3 + 2];
    }
    out->u[U_MEAN1] = s1 / n;
    out->u[U_SD1] = sqrt(fmax(q1 / n - s1 * s1 / n / n, 0));
    out->u[U_MEAN3] = s3 / n;
    out->u[U_SD3] = sqrt(fmax(q3 / n - s3 * s3 / n / n, 0));
    out->u[U_N] = n;
    hdp_open_answer oa;
    st = hdp_open_set(m, a, &oa);
    out->u[U_NOVELTY] = oa.novelty;
    out->u[U_UNSURE] = 1.0 - oa.confidence;
    return st;
}

static const char *label_of(const ev_data *d, uint32_t v)
{
    return d->set.data.categories[d->view_class[v]].label;
}

static hdp_status run_fold(os_job *j, uint32_t f, hdp_model *m, uint32_t *ranked, hdp_real *scores, hdp_real *self,
                           loo_cache *lc)
{
    const ev_data *d = j->d;
    hdp_status st = HDP_OK;
    for (uint32_t i = 0; st == HDP_OK && i < d->n_views; i++) {
        uint32_t v = j->order[i];
        if (j->fold[v] != f && !j->held[d->view_class[v]])
            st = hdp_teach(m, label_of(d, v), &d->set.views[v]);
    }
    for (uint32_t v = 0; st == HDP_OK && v < d->n_views; v++) {
        if (j->fold[v] != f)
            continue;
        hdp_answer a = {ranked, scores, j->cfg.max_categories, 0, 0};
        hdp_category_info info;
        st = hdp_ask(m, &d->set.views[v], &a);
        if (st == HDP_OK)
            st = hdp_category(m, a.best, &info);
        if (st == HDP_OK)
            st = candidates(m, &d->set.views[v], &a, self, &j->ans[v], lc, j->cfg.ask.nearest_weight);
        j->ans[v].unknown = j->held[d->view_class[v]];
        j->ans[v].right = !j->ans[v].unknown && st == HDP_OK && strcmp(info.label, label_of(d, v)) == 0;
        j->asked[v] = st == HDP_OK;
    }
    return st;
}

static void fold_task(void *user, uint32_t f)
{
    os_job *j = user;
    ev_model em;
    uint32_t *ranked = calloc(j->cfg.max_categories, sizeof *ranked);
    hdp_real *scores = calloc(j->cfg.max_categories, sizeof *scores);
    hdp_real *self = calloc(j->cfg.max_stored_views, sizeof *self);
    const uint32_t C = j->cfg.max_categories, S = j->cfg.max_stored_views;
    loo_cache lc = {calloc(C, 1), calloc((size_t)C * S * 3, sizeof(double)), calloc(j->d->vocab + 1, sizeof(double)),
                    calloc(S, sizeof(hdp_bow)), S};
    hdp_status st = ranked && scores && self && lc.done && lc.loo && lc.dense && lc.ring ? ev_model_init(&em, &j->cfg)
                                                                                      : HDP_ERR_ARENA_SMALL;
    if (st == HDP_OK) {
        st = run_fold(j, f, em.m, ranked, scores, self, &lc);
        ev_model_free(&em);
    }
    if (st != HDP_OK) {
        j->failed = 1;
        snprintf(j->why, sizeof j->why, "fold %u: %s", f, hdp_status_str(st));
    }
    free(ranked);
    free(scores);
    free(self);
    free(lc.done);
    free(lc.loo);
    free(lc.dense);
    free(lc.ring);
}

/* ---- runs ---------------------------------------------------------------- */

/* held[c] = 1 for n classes drawn with seed from the pool. */
static void draw_held_out(const os_opts *o, uint32_t C, uint64_t seed, uint8_t *held)
{
    uint32_t *all = calloc(C, sizeof *all), *pick = calloc(C, sizeof *pick);
    uint64_t rng0 = 0, rng = seed;
    tp_shuffle(all, C, &rng0); /* the fixed split of the classes into two pools */
    uint32_t lo = o->pool == 2 ? C / 2 : 0, hi = o->pool == 1 ? C / 2 : C, n = hi - lo;
    tp_shuffle(pick, n, &rng);
    memset(held, 0, C);
    for (uint32_t k = 0; k < o->held_out && k < n; k++)
        held[all[lo + pick[k]]] = 1;
    free(all);
    free(pick);
}

/* Runs one seed into ans[] / asked[]; 0 or -1 (why printed). */
static int one_run(const os_opts *o, const ev_data *d, uint64_t seed, uint8_t *held, answer *ans, uint8_t *asked)
{
    os_job j = {.o = o, .d = d, .seed = seed, .held = held, .ans = ans, .asked = asked};
    ev_options ev = o->ev;
    ev.seed = seed;
    ev_config(&ev, d, HDP_METHOD_LOCAL_HDP, &j.cfg);
    draw_held_out(o, d->set.data.n_categories, seed, held);
    j.fold = malloc(d->n_views * sizeof *j.fold);
    j.order = malloc(d->n_views * sizeof *j.order);
    int rc = j.fold && j.order ? ev_folds(d, o->split, o->folds, seed, j.fold, j.order) : -1;
    if (rc == 0) {
        ev_parallel(o->folds_run, o->ev.jobs, fold_task, &j);
        if (j.failed)
            fprintf(stderr, "hdp-eval-open-set: seed %llu: %s\n", (unsigned long long)seed, j.why);
        rc = j.failed ? -1 : 0;
    }
    free(j.fold);
    free(j.order);
    return rc;
}

/* ---- figures -------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Mann-Whitney AUROC of score k, unknown the positive class (ties count half). */
static double auroc(const answer *a, uint32_t n, int k)
{
    double *neg = malloc((n + 1) * sizeof *neg), sum = 0;
    uint32_t nn = 0, np = 0;
    for (uint32_t i = 0; i < n; i++)
        if (!a[i].unknown)
            neg[nn++] = a[i].u[k];
    qsort(neg, nn, sizeof *neg, cmp_double);
    for (uint32_t i = 0; i < n; i++) {
        if (!a[i].unknown)
            continue;
        np++;
        uint32_t lo = 0, hi = nn; /* negatives < x, then <= x */
        while (lo < hi) {
            uint32_t mid = (lo + hi) / 2;
            if (neg[mid] < a[i].u[k]) lo = mid + 1; else hi = mid;
        }
        uint32_t below = lo;
        for (hi = nn; lo < hi;) {
            uint32_t mid = (lo + hi) / 2;
            if (neg[mid] <= a[i].u[k]) lo = mid + 1; else hi = mid;
        }
        sum += below + 0.5 * (lo - below);
    }
    free(neg);
    return np && nn ? sum / ((double)np * nn) : NAN;
}

typedef struct rates {
    double tur, fur;          /* unknown views flagged; known views flagged */
    double wrong, wrong_left; /* known views named wrong; of which not flagged (share of known) */
    double right_left;        /* known views named right and not flagged (share of known) */
} rates;

static rates rates_at(const answer *a, uint32_t n, double t)
{
    uint32_t np = 0, nn = 0, tp = 0, fp = 0, wrong = 0, wrong_left = 0, right_left = 0;
    for (uint32_t i = 0; i < n; i++) {
        int flag = a[i].u[U_NOVELTY] > t;
        if (a[i].unknown) {
            np++;
            tp += flag;
        } else {
            nn++;
            fp += flag;
            wrong += !a[i].right;
            wrong_left += !a[i].right && !flag;
            right_left += a[i].right && !flag;
        }
    }
    return (rates){np ? (double)tp / np : NAN, nn ? (double)fp / nn : NAN, nn ? (double)wrong / nn : NAN,
                   nn ? (double)wrong_left / nn : NAN, nn ? (double)right_left / nn : NAN};
}

/* The highest threshold of the shipped score whose true-unknown rate is at
 * least TUR_WANTED (issue 30's operating point), midway between
 * neighbouring values. */
#define TUR_WANTED 0.70
static double choose_threshold(const answer *a, uint32_t n)
{
    double *v = malloc((n + 1) * sizeof *v), best_t = 0;
    for (uint32_t i = 0; i < n; i++)
        v[i] = a[i].u[U_NOVELTY];
    qsort(v, n, sizeof *v, cmp_double);
    for (uint32_t i = 0; i + 1 < n; i++) {
        if (v[i] == v[i + 1])
            continue;
        double t = 0.5 * (v[i] + v[i + 1]);
        if (rates_at(a, n, t).tur >= TUR_WANTED)
            best_t = t;
    }
    free(v);
    return best_t;
}

/* ---- the confidence -------------------------------------------------------- */

#define ECE_BINS 10
/* Expected calibration error of the confidence (1 - U_UNSURE) against
 * "the label is right" (a held-out class's view never is): equal-width bins,
 * each weighted by its share of the answers. */
static double ece(const answer *a, uint32_t n)
{
    double conf[ECE_BINS] = {0}, right[ECE_BINS] = {0}, count[ECE_BINS] = {0}, e = 0;
    for (uint32_t i = 0; i < n; i++) {
        double p = 1.0 - a[i].u[U_UNSURE];
        int b = p >= 1.0 ? ECE_BINS - 1 : (int)(p * ECE_BINS);
        conf[b] += p, right[b] += a[i].right, count[b] += 1;
    }
    for (int b = 0; b < ECE_BINS; b++)
        e += count[b] ? fabs(conf[b] - right[b]) / n : 0;
    return e;
}

/* The features of hdp_confidence: 1, ln(min(margin, MAX) + EPS), novelty. */
static void conf_features(const answer *a, double x[3])
{
    x[0] = 1.0;
    x[1] = log(fmin(-a->u[U_MARGIN], HDP_CONFIDENCE_MARGIN_MAX) + HDP_CONFIDENCE_MARGIN_EPS);
    x[2] = a->u[U_NOVELTY];
}

/* Logistic regression of "right" on conf_features by Newton's method
 * (3 x 3 solve by Cramer's rule); w: bias, log margin, novelty. */
static void fit_confidence(const answer *a, uint32_t n, double w[3])
{
    w[0] = w[1] = w[2] = 0;
    for (int it = 0; it < 30; it++) {
        double g[3] = {0}, H[3][3] = {{1e-6, 0, 0}, {0, 1e-6, 0}, {0, 0, 1e-6}}, x[3];
        for (uint32_t i = 0; i < n; i++) {
            conf_features(&a[i], x);
            double p = 1.0 / (1.0 + exp(-(w[0] * x[0] + w[1] * x[1] + w[2] * x[2])));
            for (int r = 0; r < 3; r++) {
                g[r] += (a[i].right - p) * x[r];
                for (int c = 0; c < 3; c++)
                    H[r][c] += p * (1 - p) * x[r] * x[c];
            }
        }
        double det = H[0][0] * (H[1][1] * H[2][2] - H[1][2] * H[2][1]) - H[0][1] * (H[1][0] * H[2][2] - H[1][2] * H[2][0]) +
                     H[0][2] * (H[1][0] * H[2][1] - H[1][1] * H[2][0]);
        for (int c = 0; c < 3; c++) { /* w += H^-1 g: column c replaced by g */
            double M[3][3];
            memcpy(M, H, sizeof M);
            for (int r = 0; r < 3; r++)
                M[r][c] = g[r];
            w[c] += (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                     M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
        }
    }
}

/* ---- the command ---------------------------------------------------------- */

static void usage(void)
{
    fprintf(stderr,
            "usage: hdp-eval-open-set --input PATH [options]\n%s"
            "  --held-out-classes N (5)  classes never taught, drawn per run from the pool\n"
            "  --pool all|first|second   (all) the classes' halves (a fixed shuffle): draw from one\n"
            "                   half to choose the threshold, the other to report\n"
            "  --runs R (3)     seeds S..S+R-1 (--seed S)\n"
            "  --folds F (10) --folds-run F (all)  --split instance|view (instance)\n"
            "  --threshold T    report at T (default: choose the best on these runs)\n"
            "  --json PATH      write the figures (bench/out/openset.json)\n"
            "  --answers PATH   write every answer: unknown (held out), right, each candidate score\n"
            "  --from-answers PATH  report from such a file (another --threshold) instead of running;\n"
            "                   give the --seed --runs --pool of the run that wrote it, for the JSON\n",
            ev_options_usage);
}

static int parse_one(os_opts *o, const char *a, const char *v)
{
    char *end;
    if (!strcmp(a, "--held-out-classes")) o->held_out = (uint32_t)strtoul(v, &end, 10);
    else if (!strcmp(a, "--runs")) o->runs = (uint32_t)strtoul(v, &end, 10);
    else if (!strcmp(a, "--folds")) o->folds = (uint32_t)strtoul(v, &end, 10);
    else if (!strcmp(a, "--folds-run")) o->folds_run = (uint32_t)strtoul(v, &end, 10);
    else if (!strcmp(a, "--threshold")) o->threshold = strtod(v, &end);
    else if (!strcmp(a, "--json")) return o->json = v, 0;
    else if (!strcmp(a, "--answers")) return o->answers = v, 0;
    else if (!strcmp(a, "--from-answers")) return o->from = v, 0;
    else if (!strcmp(a, "--pool"))
        return (o->pool = !strcmp(v, "all") ? 0 : !strcmp(v, "first") ? 1 : !strcmp(v, "second") ? 2 : -1) < 0;
    else if (!strcmp(a, "--split"))
        return o->split = !strcmp(v, "view") ? EV_BY_VIEW : EV_BY_INSTANCE, strcmp(v, "view") && strcmp(v, "instance");
    else
        return -1;
    return *end != '\0' || end == v;
}

static int parse(int argc, char **argv, os_opts *o)
{
    char err[256];
    *o = (os_opts){.held_out = 5, .runs = 3, .folds = 10, .split = EV_BY_INSTANCE, .threshold = NAN};
    ev_options_default(&o->ev);
    for (int i = 1; i < argc; i++) {
        int rc = ev_parse_option(&o->ev, argc, argv, &i, err, sizeof err);
        if (rc < 0)
            fprintf(stderr, "hdp-eval-open-set: %s\n", err);
        if (rc < 0)
            return -1;
        if (rc > 0)
            continue;
        if (i + 1 >= argc || parse_one(o, argv[i], argv[i + 1]) != 0) {
            fprintf(stderr, "hdp-eval-open-set: bad option %s%s%s\n", argv[i], i + 1 < argc ? " " : "",
                    i + 1 < argc ? argv[i + 1] : "");
            return -1;
        }
        i++;
    }
    if (!o->folds_run || o->folds_run > o->folds)
        o->folds_run = o->folds;
    return (o->ev.input || o->from) && o->folds >= 2 && o->runs >= 1 && o->held_out >= 1 ? 0 : -1;
}

static void write_answers(const char *path, const answer *a, uint32_t n)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "hdp-eval-open-set: cannot write %s\n", path);
        return;
    }
    fprintf(f, "unknown\tright");
    for (int k = 0; k < U_COUNT; k++)
        fprintf(f, "\t%s", u_names[k]);
    fprintf(f, "\n");
    for (uint32_t i = 0; i < n; i++) {
        fprintf(f, "%u\t%u", a[i].unknown, a[i].right);
        for (int k = 0; k < U_COUNT; k++)
            fprintf(f, "\t%.9g", a[i].u[k]);
        fprintf(f, "\n");
    }
    fclose(f);
}

static void report(const os_opts *o, const answer *a, uint32_t n, const char *held_names)
{
    if (o->answers)
        write_answers(o->answers, a, n);
    double au[U_COUNT];
    uint32_t unknown = 0;
    for (uint32_t i = 0; i < n; i++)
        unknown += a[i].unknown;
    printf("\n| unknown score | AUROC |\n|---|---|\n");
    for (int k = 0; k < U_COUNT; k++) {
        au[k] = auroc(a, n, k);
        printf("| %s: %s | %.4f |\n", u_names[k], u_about[k], au[k]);
    }
    int chosen = isnan(o->threshold);
    double t = chosen ? choose_threshold(a, n) : o->threshold, w[3], e = ece(a, n);
    rates r = rates_at(a, n, t);
    fit_confidence(a, n, w);
    printf("\nthreshold on novelty: %.4f (%s)\n"
           "| views | asked | flagged unknown |\n|---|---|---|\n"
           "| of held-out classes (true-unknown rate) | %u | %.4f |\n"
           "| of known classes (false-unknown rate) | %u | %.4f |\n"
           "known classes: named wrong %.4f without the unknown answer, %.4f with it (wrong and not flagged); "
           "named right and not flagged %.4f\n"
           "confidence (hdp_open_set): ECE %.4f over %u answers (%d bins; a held-out class's view is never right)\n"
           "confidence refitted on these runs: bias %.4f, log margin %.4f, novelty %.4f\n",
           t, chosen ? "chosen on these runs: the highest flagging at least 0.70 of held-out views" : "given",
           unknown, r.tur, n - unknown, r.fur, r.wrong, r.wrong_left, r.right_left, e, n, ECE_BINS, w[0], w[1], w[2]);
    printf("held out: %s\n", held_names);
    if (!o->json)
        return;
    FILE *f = fopen(o->json, "w");
    if (!f) {
        fprintf(stderr, "hdp-eval-open-set: cannot write %s\n", o->json);
        return;
    }
    fprintf(f,
            "{\n \"unknown_score\": \"novelty\",\n \"auroc\": %.6f,\n \"threshold\": %.6f,\n"
            " \"threshold_chosen_here\": %s,\n \"true_unknown_rate\": %.6f,\n \"false_unknown_rate\": %.6f,\n"
            " \"ece\": %.6f,\n \"ece_bins\": %d,\n"
            " \"confidence_fit_here\": [%.6f, %.6f, %.6f],\n"
            " \"known_wrong_rate\": %.6f,\n \"known_wrong_unflagged_rate\": %.6f,\n"
            " \"unknown_views\": %u,\n \"known_views\": %u,\n \"held_out_classes\": %u,\n"
            " \"pool\": \"%s\",\n \"split\": \"%s\",\n \"seed_first\": %llu,\n \"runs\": %u,\n"
            " \"held_out\": \"%s\",\n \"auroc_by_score\": {",
            au[U_NOVELTY], t, chosen ? "true" : "false", r.tur, r.fur, e, ECE_BINS, w[0], w[1], w[2], r.wrong,
            r.wrong_left, unknown, n - unknown, o->held_out, o->pool == 0 ? "all" : o->pool == 1 ? "first" : "second",
            o->split == EV_BY_VIEW ? "view" : "instance", (unsigned long long)o->ev.seed, o->runs, held_names);
    for (int k = 0; k < U_COUNT; k++)
        fprintf(f, "%s\"%s\": %.6f", k ? ", " : "", u_names[k], au[k]);
    fprintf(f, "}\n}\n");
    fclose(f);
}

/* The answers of a --answers file into *out (malloc'ed); their number, or -1. */
static long read_answers(const char *path, answer **out)
{
    FILE *f = fopen(path, "r");
    char line[4096];
    long n = 0, cap = 0, bad = !f || !fgets(line, sizeof line, f) || strncmp(line, "unknown\tright\t", 14) != 0;
    *out = NULL;
    while (!bad && fgets(line, sizeof line, f)) {
        if (n == cap) {
            answer *p = realloc(*out, (size_t)(cap = cap ? 2 * cap : 4096) * sizeof *p);
            if (!p)
                break;
            *out = p;
        }
        answer *a = &(*out)[n];
        unsigned u, r;
        char *at = line;
        int used = 0;
        bad = sscanf(at, "%u\t%u%n", &u, &r, &used) != 2;
        for (int k = 0; !bad && k < U_COUNT; k++) {
            at += used;
            bad = sscanf(at, "%lf%n", &a->u[k], &used) != 1;
        }
        a->unknown = (uint8_t)u;
        a->right = (uint8_t)r;
        n += !bad;
    }
    if (f)
        fclose(f);
    return bad ? -1 : n;
}

static int report_from(const os_opts *o)
{
    answer *a;
    long n = read_answers(o->from, &a);
    char about[600];
    if (n <= 0) {
        fprintf(stderr, "hdp-eval-open-set: %s: not an --answers file\n", o->from);
        free(a);
        return 1;
    }
    snprintf(about, sizeof about, "(the runs of %s)", o->from);
    os_opts p = *o;
    p.answers = NULL;
    report(&p, a, (uint32_t)n, about);
    free(a);
    return 0;
}

int main(int argc, char **argv)
{
    os_opts o;
    if (parse(argc, argv, &o) != 0) {
        usage();
        return 2;
    }
    char err[1024], about[1024];
    if (o.from)
        return report_from(&o);
    if ((o.json && ev_out_file(o.json, err, sizeof err) != 0) ||
        (o.answers && ev_out_file(o.answers, err, sizeof err) != 0) ||
        (!ev_is_bow(o.ev.input) && ev_out_dir(o.ev.work, err, sizeof err) != 0)) {
        fprintf(stderr, "hdp-eval-open-set: %s\n", err);
        return 1;
    }
    ev_data d;
    if (ev_load(&o.ev, &d, err, sizeof err) != 0) {
        fprintf(stderr, "hdp-eval-open-set: %s\n", err);
        return 1;
    }
    ev_describe(&d, about, sizeof about);
    printf("data: %s\n", about);
    const uint32_t C = d.set.data.n_categories, V = d.n_views;
    answer *all = calloc((size_t)V * o.runs, sizeof *all), *ans = calloc(V, sizeof *ans);
    uint8_t *asked = calloc(V, 1), *held = calloc(C, 1);
    char held_names[2048] = "";
    size_t used = 0, n = 0;
    int rc = all && ans && asked && held ? 0 : 1;
    for (uint32_t r = 0; rc == 0 && r < o.runs; r++) {
        uint64_t seed = o.ev.seed + r;
        memset(asked, 0, V);
        if (one_run(&o, &d, seed, held, ans, asked) != 0) {
            rc = 1;
            break;
        }
        used += (size_t)snprintf(held_names + used, sizeof held_names - used, "%sseed %llu:", r ? "; " : "",
                                 (unsigned long long)seed);
        for (uint32_t c = 0; c < C && used < sizeof held_names; c++)
            if (held[c])
                used += (size_t)snprintf(held_names + used, sizeof held_names - used, " %s",
                                         d.set.data.categories[c].label);
        for (uint32_t v = 0; v < V; v++)
            if (asked[v])
                all[n++] = ans[v];
    }
    if (rc == 0)
        report(&o, all, (uint32_t)n, held_names);
    free(all);
    free(ans);
    free(asked);
    free(held);
    ev_free(&d);
    return rc;
}
