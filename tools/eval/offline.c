/* hdp-eval-offline: train-then-test accuracy of every method by 10-fold
 * cross-validation over P permutations, with folds by view (as the paper)
 * and by instance; optionally a sweep over the feature parameters IW, VS, SL
 * and V (features recomputed by hdp-dict and hdp-bow). docs/evaluation.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "evaldata.h"
#include "folds.h"
#include "outpaths.h"
#include "peer.h"

typedef struct cv_result {
    double mean, std;   /* accuracy over the permutations, fractions */
    double seconds;     /* wall-clock, all permutations and folds */
    double on_peer;     /* accuracy on the peer's folds only (cv_cells), a fraction */
    uint32_t agree, asked; /* libhdp: views whose top-1 ask named the exhaustive ask's best */
    uint32_t perms, folds_run; /* permutations run, folds of each tested */
    int ok;             /* 0: failed, why says why */
    char why[512];
} cv_result;

/* The folds the peer tests: folds 0..folds-1 of permutations 0..perms-1. */
typedef struct cv_cells {
    uint32_t perms, folds;
} cv_cells;

typedef struct cv_job {
    const ev_data *d;
    const hdp_config *cfg;
    const ev_peer_options *peer; /* NULL: the core's cfg->method */
    uint32_t n_folds, n_perms;
    uint32_t folds_run;       /* folds 0..folds_run-1 of each permutation are tested */
    cv_cells peer_cells;      /* where on_peer is measured */
    uint32_t *fold, *order;   /* [perm][view] */
    uint32_t *right, *tested; /* [perm * folds_run + fold] */
    uint32_t *agree;          /* [perm * folds_run + fold]: views of ask_agrees() */
    int *failed;              /* [perm * folds_run + fold] */
    int why_taken;
    char why[512];            /* the first failure's reason */
    uint32_t done;            /* tasks finished, for the progress line */
    const char *what;
} cv_job;

static const char *label_of(const ev_data *d, uint32_t v)
{
    return d->set.data.categories[d->view_class[v]].label;
}

/* Teaches the training views of (perm, fold) in the permutation's order. */
static int train(const cv_job *j, const tp_learner *L, uint32_t p, uint32_t f)
{
    const uint32_t *order = j->order + (size_t)p * j->d->n_views, *fold = j->fold + (size_t)p * j->d->n_views;
    for (uint32_t i = 0; i < j->d->n_views; i++) {
        uint32_t v = order[i];
        if (fold[v] != f && L->teach(L->user, label_of(j->d, v), &j->d->set.views[v]) != 0)
            return -1;
    }
    return 0;
}

/* Whether the shipped top-1 ask (pruned) names the exhaustive ask's best:
 * 1 or 0, -1 when an ask fails. */
static int ask_agrees(hdp_model *m, const hdp_bow *view)
{
    const uint32_t n = hdp_num_categories(m);
    uint32_t *ranked = malloc(sizeof *ranked * (n ? n : 1));
    hdp_real *scores = malloc(sizeof *scores * (n ? n : 1));
    hdp_answer top = {ranked, scores, 1, 0, 0}, all = {ranked, scores, n, 0, 0};
    int rc = ranked && scores && hdp_ask(m, view, &top) == HDP_OK && hdp_ask(m, view, &all) == HDP_OK ? 0 : -1;
    free(ranked);
    free(scores);
    return rc ? rc : top.best == all.best;
}

/* Asks every test view of (perm, fold); a class never taught is a wrong
 * answer. model (NULL for the peer): also counts ask_agrees(). */
static int test(cv_job *j, const tp_learner *L, hdp_model *model, uint32_t p, uint32_t f)
{
    const uint32_t *fold = j->fold + (size_t)p * j->d->n_views;
    size_t k = (size_t)p * j->folds_run + f;
    for (uint32_t v = 0; v < j->d->n_views; v++) {
        char best[HDP_LABEL_MAX];
        if (fold[v] != f)
            continue;
        if (L->ask(L->user, &j->d->set.views[v], best) != 0)
            return -1;
        j->tested[k]++;
        j->right[k] += strcmp(best, label_of(j->d, v)) == 0;
        const int agrees = model ? ask_agrees(model, &j->d->set.views[v]) : 0;
        if (agrees < 0)
            return -1;
        j->agree[k] += (uint32_t)agrees;
    }
    return 0;
}

static void cv_task(void *user, uint32_t k)
{
    cv_job *j = user;
    uint32_t p = k / j->folds_run, f = k % j->folds_run;
    ev_learner l;
    int rc = ev_learner_open(&l, j->cfg, j->peer);
    if (rc == 0)
        rc = train(j, &l.L, p, f);
    if (rc == 0)
        rc = test(j, &l.L, j->peer ? NULL : l.em.m, p, f);
    int expected = 0;
    if (rc != 0 && __atomic_compare_exchange_n(&j->why_taken, &expected, 1, 0, __ATOMIC_ACQ_REL, __ATOMIC_RELAXED))
        snprintf(j->why, sizeof j->why, "%s", ev_learner_error(&l));
    ev_learner_close(&l);
    j->failed[k] = rc != 0;
    uint32_t done = __atomic_add_fetch(&j->done, 1, __ATOMIC_RELAXED);
    if (ev_progress_on())
        fprintf(stderr, "\r%s: %u/%u folds   ", j->what, done, j->n_perms * j->folds_run);
}

/* Mean and sample standard deviation of n accuracies. */
static void mean_std(const double *acc, uint32_t n, double *mean, double *std)
{
    double sum = 0, sq = 0;
    for (uint32_t i = 0; i < n; i++)
        sum += acc[i], sq += acc[i] * acc[i];
    *mean = sum / n;
    *std = n > 1 ? sqrt(fmax(0, (sq - sum * sum / n) / (n - 1))) : 0;
}

/* Accuracy: right / tested over everything (each permutation tests every view
 * once, or the views of its first folds_run folds); its spread over
 * permutations, or over folds when there is one. */
static void summarise(const cv_job *j, cv_result *r)
{
    uint32_t n = j->n_perms > 1 ? j->n_perms : j->folds_run, per = j->n_perms > 1 ? j->folds_run : 1;
    uint32_t all_right = 0, all_tested = 0, peer_right = 0, peer_tested = 0;
    double *acc = calloc(n, sizeof *acc);
    r->ok = acc != NULL;
    snprintf(r->why, sizeof r->why, "%s", acc ? "" : "out of memory");
    for (uint32_t u = 0; acc && u < n; u++) {
        uint32_t right = 0, tested = 0;
        for (uint32_t k = u * per; k < (u + 1) * per; k++) {
            right += j->right[k];
            tested += j->tested[k];
            r->agree += j->agree[k];
            if (j->failed[k] && r->ok) {
                r->ok = 0;
                snprintf(r->why, sizeof r->why, "%s", j->why);
            }
        }
        acc[u] = tested ? (double)right / tested : 0;
        all_right += right;
        all_tested += tested;
    }
    for (uint32_t k = 0; k < j->n_perms * j->folds_run; k++)
        if (k / j->folds_run < j->peer_cells.perms && k % j->folds_run < j->peer_cells.folds)
            peer_right += j->right[k], peer_tested += j->tested[k];
    r->on_peer = peer_tested ? (double)peer_right / peer_tested : 0;
    r->asked = j->peer ? 0 : all_tested;
    if (acc)
        mean_std(acc, n, &r->mean, &r->std);
    r->mean = all_tested ? (double)all_right / all_tested : 0;
    r->perms = j->n_perms;
    r->folds_run = j->folds_run;
    free(acc);
}

/* Cross-validates one learner (cfg's method, or the peer) on one split. */
static int cross_validate(const ev_data *d, const hdp_config *cfg, const ev_peer_options *peer, ev_split split,
                          uint32_t n_folds, uint32_t folds_run, uint32_t n_perms, cv_cells peer_cells, uint64_t seed,
                          uint32_t jobs, cv_result *r)
{
    size_t cells = (size_t)n_perms * folds_run, views = (size_t)n_perms * d->n_views;
    cv_job j = {d, cfg, peer, n_folds, n_perms, folds_run, peer_cells, malloc(views * 4 + 4), malloc(views * 4 + 4),
                calloc(cells, 4), calloc(cells, 4), calloc(cells, 4), calloc(cells, sizeof(int)), 0, "", 0,
                peer ? EV_PEER_KEY : ev_method_key(cfg->method)};
    int rc = j.fold && j.order && j.right && j.tested && j.agree && j.failed ? 0 : -1;
    for (uint32_t p = 0; rc == 0 && p < n_perms; p++)
        rc = ev_folds(d, split, n_folds, seed + p, j.fold + (size_t)p * d->n_views,
                      j.order + (size_t)p * d->n_views);
    if (rc == 0) {
        double t0 = ev_now();
        ev_parallel((uint32_t)cells, jobs, cv_task, &j);
        r->seconds = ev_now() - t0;
        summarise(&j, r);
        if (ev_progress_on())
            fprintf(stderr, "\r%60s\r", "");
    }
    free(j.fold);
    free(j.order);
    free(j.right);
    free(j.tested);
    free(j.agree);
    free(j.failed);
    return rc;
}

/* ---- the command --------------------------------------------------------- */

typedef struct offline_opts {
    ev_options ev;
    ev_peer_options peer;     /* runs: --peer-permutations */
    uint32_t folds, perms;
    uint32_t peer_folds;      /* folds tested per permutation by the peer (0: all) */
    int splits;               /* bit 0 by view, bit 1 by instance */
    const char *json;         /* NULL = none */
    const char *sweep[4];     /* comma lists of IW, VS, SL, V values; NULL = not swept */
} offline_opts;

static void usage(void)
{
    fprintf(stderr,
            "usage: hdp-eval-offline --input PATH [options]\n%s%s"
            "  --folds F (10)  --permutations P (10)  --splits view,instance (both)\n"
            "  --peer-permutations P  the peer on the first P permutations only (default: all)\n"
            "  --peer-folds F   the peer tests the first F folds of each permutation (default: all)\n"
            "  --json PATH      write {method: {accuracy_view_folds, accuracy_instance_folds, seconds,\n"
            "                   permutations, folds_tested, ask_agree_exhaustive}}, and with the peer\n"
            "                   on_peer_folds: the two accuracies on the peer's folds only\n"
            "                   (ask_agree_exhaustive: the share of the tested views whose top-1 ask,\n"
            "                   pruned, names the exhaustive ask's best category; both splits)\n"
            "  --sweep-iw LIST --sweep-vs LIST --sweep-sl LIST --sweep-words LIST\n"
            "                   instead of the method table: one row per value, the other\n"
            "                   parameters at --iw/--vs/--sl/--words (needs views, not a BoW file)\n",
            ev_options_usage, ev_peer_usage);
}

static int parse(int argc, char **argv, offline_opts *o)
{
    char err[256];
    static const char *const sweep_flags[4] = {"--sweep-iw", "--sweep-vs", "--sweep-sl", "--sweep-words"};
    *o = (offline_opts){.folds = 10, .perms = 10, .splits = 3};
    ev_options_default(&o->ev);
    for (int i = 1; i < argc; i++) {
        int rc = ev_parse_option(&o->ev, argc, argv, &i, err, sizeof err);
        if (rc < 0) {
            fprintf(stderr, "hdp-eval-offline: %s\n", err);
            return -1;
        }
        if (rc == 0)
            rc = ev_peer_parse_option(&o->peer, "--peer-permutations", argc, argv, &i);
        if (rc < 0)
            fprintf(stderr, "hdp-eval-offline: bad value for %s: %s\n", argv[i], argv[i + 1]);
        if (rc < 0)
            return -1;
        if (rc > 0)
            continue;
        if (i + 1 >= argc)
            return -1;
        const char *a = argv[i], *v = argv[++i];
        int known = 0;
        for (int s = 0; s < 4; s++)
            if (!strcmp(a, sweep_flags[s]))
                o->sweep[s] = v, known = 1;
        if (!strcmp(a, "--folds")) o->folds = (uint32_t)atoi(v), known = 1;
        if (!strcmp(a, "--permutations")) o->perms = (uint32_t)atoi(v), known = 1;
        if (!strcmp(a, "--peer-folds")) o->peer_folds = (uint32_t)atoi(v), known = o->peer_folds > 0;
        if (!strcmp(a, "--json")) o->json = v, known = 1;
        if (!strcmp(a, "--splits"))
            o->splits = (strstr(v, "view") ? 1 : 0) | (strstr(v, "instance") ? 2 : 0), known = 1;
        if (!known)
            return -1;
    }
    return o->ev.input && o->folds >= 2 && o->perms >= 1 && o->splits && o->peer_folds <= o->folds ? 0 : -1;
}

typedef struct method_row {
    cv_result split[2];
    int ran;
} method_row;

static void print_result(FILE *f, const cv_result *r)
{
    if (!r->ok)
        fprintf(f, " not run: %s |", r->why);
    else
        fprintf(f, " %.2f ± %.2f |", 100 * r->mean, 100 * r->std);
}

/* One split's accuracy as JSON: a fraction, or null when not run or failed. */
static void json_accuracy(FILE *f, const method_row *r, int s, int on_peer)
{
    if (r->ran & (1 << s) && r->split[s].ok)
        fprintf(f, "%.6f", on_peer ? r->split[s].on_peer : r->split[s].mean);
    else
        fprintf(f, "null");
}

static void write_json(const char *path, const method_row *rows, int with_peer_folds)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "hdp-eval-offline: cannot write %s\n", path);
        return;
    }
    fprintf(f, "{");
    int first = 1;
    for (int m = 0; m < EV_METHOD_COUNT; m++) {
        const method_row *r = &rows[m];
        if (!r->ran)
            continue;
        const cv_result *timed = &r->split[r->ran & 1 ? 0 : 1];
        fprintf(f, "%s\n  \"%s\": {\"accuracy_view_folds\": ", first ? "" : ",", ev_method_key((hdp_method)m));
        json_accuracy(f, r, 0, 0);
        fprintf(f, ", \"accuracy_instance_folds\": ");
        json_accuracy(f, r, 1, 0);
        fprintf(f, ", \"seconds\": %.3f, \"permutations\": %u, \"folds_tested\": %u", timed->seconds, timed->perms,
                timed->folds_run);
        const uint32_t agree = r->split[0].agree + r->split[1].agree, asked = r->split[0].asked + r->split[1].asked;
        if (asked)
            fprintf(f, ", \"ask_agree_exhaustive\": %.6f, \"ask_agree_views\": %u", (double)agree / asked, asked);
        if (with_peer_folds) {
            fprintf(f, ", \"on_peer_folds\": {\"accuracy_view_folds\": ");
            json_accuracy(f, r, 0, 1);
            fprintf(f, ", \"accuracy_instance_folds\": ");
            json_accuracy(f, r, 1, 1);
            fprintf(f, "}");
        }
        fprintf(f, "}");
        first = 0;
    }
    fprintf(f, "\n}\n");
    fclose(f);
}

/* The permutations and folds the peer runs on. */
static cv_cells peer_cells_of(const offline_opts *o)
{
    return (cv_cells){o->peer.runs ? o->peer.runs : o->perms, o->peer_folds ? o->peer_folds : o->folds};
}

/* Whether the peer ran on fewer folds than the others, so that every method
 * is also summed over the peer's folds alone. */
static int peer_on_subset(const offline_opts *o)
{
    const cv_cells c = peer_cells_of(o);
    return o->ev.methods & (1u << EV_METHOD_PEER) && (c.perms < o->perms || c.folds < o->folds);
}

/* Runs the selected methods on the selected splits into rows; the peer on
 * the first of the same permutations and folds. */
static void run_methods(const offline_opts *o, const ev_data *d, method_row rows[EV_METHOD_COUNT])
{
    const cv_cells peer_cells = peer_cells_of(o);
    for (int m = 0; m < EV_METHOD_COUNT; m++) {
        if (!(o->ev.methods & (1u << m)))
            continue;
        int is_peer = m == EV_METHOD_PEER;
        hdp_config cfg;
        ev_config(&o->ev, d, is_peer ? HDP_METHOD_LOCAL_HDP : (hdp_method)m, &cfg);
        uint32_t perms = is_peer && o->peer.runs ? o->peer.runs : o->perms;
        uint32_t folds_run = is_peer && o->peer_folds ? o->peer_folds : o->folds;
        for (int s = 0; s < 2; s++)
            if (o->splits & (1 << s) &&
                cross_validate(d, &cfg, is_peer ? &o->peer : NULL, (ev_split)s, o->folds, folds_run, perms,
                               peer_cells, o->ev.seed, o->ev.jobs, &rows[m].split[s]) == 0)
                rows[m].ran |= 1 << s;
    }
}

/* Every method's accuracy on the folds the peer ran, like with like. */
static void print_peer_folds(const offline_opts *o, const method_row *rows)
{
    const cv_cells c = peer_cells_of(o);
    printf("\n(every method on the peer's folds only: the first %u permutation(s), folds 1-%u of each)\n\n"
           "| method | accuracy %%, folds by view | accuracy %%, folds by instance |\n|---|---|---|\n",
           c.perms, c.folds);
    for (int m = 0; m < EV_METHOD_COUNT; m++) {
        if (!rows[m].ran)
            continue;
        printf("| %s |", ev_method_key((hdp_method)m));
        for (int s = 0; s < 2; s++)
            printf(rows[m].ran & (1 << s) && rows[m].split[s].ok ? " %.2f |" : " - |", 100 * rows[m].split[s].on_peer);
        printf("\n");
    }
}

static int method_table(const offline_opts *o, const ev_data *d)
{
    method_row rows[EV_METHOD_COUNT];
    memset(rows, 0, sizeof rows);
    run_methods(o, d, rows);
    printf("\n| method | accuracy %%, folds by view | accuracy %%, folds by instance | seconds, by view | seconds, by "
           "instance |\n|---|---|---|---|---|\n");
    for (int m = 0; m < EV_METHOD_COUNT; m++) {
        if (!rows[m].ran)
            continue;
        printf("| %s |", ev_method_key((hdp_method)m));
        for (int s = 0; s < 2; s++)
            rows[m].ran & (1 << s) ? print_result(stdout, &rows[m].split[s]) : (void)printf(" - |");
        for (int s = 0; s < 2; s++)
            printf(rows[m].ran & (1 << s) ? " %.1f |" : " - |", rows[m].split[s].seconds);
        printf("\n");
    }
    printf("\n(mean ± std over %u permutation(s) of %u-fold cross-validation (with one permutation, the std is over "
           "its folds); wall-clock seconds on %u threads)\n",
           o->perms, o->folds, o->ev.jobs);
    if (o->ev.methods & (1u << EV_METHOD_PEER))
        printf("(%s: the first %u permutation(s), testing the first %u of the %u folds of each)\n", EV_PEER_KEY,
               o->peer.runs ? o->peer.runs : o->perms, o->peer_folds ? o->peer_folds : o->folds, o->folds);
    if (peer_on_subset(o))
        print_peer_folds(o, rows);
    if (o->json)
        write_json(o->json, rows, o->ev.methods & (1u << EV_METHOD_PEER) ? 1 : 0);
    return 0;
}

/* One sweep row: features at f, every selected method. */
static void sweep_row(const offline_opts *o, const ev_features *f)
{
    offline_opts p = *o;
    p.ev.feat = *f;
    ev_data d;
    char err[512];
    double t0 = ev_now();
    if (ev_load(&p.ev, &d, err, sizeof err) != 0) {
        printf("| %u | %g | %g | %u | - | features failed: %s | |\n", f->image_width, f->voxel_size_m,
               f->support_length_m, f->words, err);
        return;
    }
    double feat_s = ev_now() - t0;
    method_row rows[EV_METHOD_COUNT];
    memset(rows, 0, sizeof rows);
    run_methods(&p, &d, rows);
    for (int m = 0; m < EV_METHOD_COUNT; m++)
        for (int s = 0; s < 2; s++)
            if (rows[m].ran & (1 << s)) {
                printf("| %u | %g | %g | %u | %s, by %s |", f->image_width, f->voxel_size_m, f->support_length_m,
                       f->words, ev_method_key((hdp_method)m), s ? "instance" : "view");
                print_result(stdout, &rows[m].split[s]);
                printf(" %.1f | %.1f |\n", rows[m].split[s].seconds, feat_s);
            }
    fflush(stdout);
    ev_free(&d);
}

static int sweep(const offline_opts *o)
{
    if (ev_is_bow(o->ev.input)) {
        fprintf(stderr, "hdp-eval-offline: the sweep recomputes features: give views, not a BoW file\n");
        return 2;
    }
    printf("\n| IW | VS (m) | SL (m) | V | method, folds | accuracy %% | seconds | features seconds |\n"
           "|---|---|---|---|---|---|---|---|\n");
    for (int s = 0; s < 4; s++) {
        if (!o->sweep[s])
            continue;
        char buf[256];
        snprintf(buf, sizeof buf, "%s", o->sweep[s]);
        for (char *save = NULL, *v = strtok_r(buf, ",", &save); v; v = strtok_r(NULL, ",", &save)) {
            ev_features f = o->ev.feat;
            if (s == 0) f.image_width = (uint32_t)atoi(v);
            if (s == 1) f.voxel_size_m = atof(v);
            if (s == 2) f.support_length_m = atof(v);
            if (s == 3) f.words = (uint32_t)atoi(v);
            sweep_row(o, &f);
        }
    }
    printf("\n(features seconds ~0: cached; mean ± std over %u permutation(s), over folds with one)\n", o->perms);
    return 0;
}

/* Refuses, before any work, outputs that cannot be written and a peer that
 * cannot run. */
static int prepare(offline_opts *o)
{
    char err[1024];
    int rc = o->json ? ev_out_file(o->json, err, sizeof err) : 0;
    if (rc == 0 && !ev_is_bow(o->ev.input))
        rc = ev_out_dir(o->ev.work, err, sizeof err);
    if (rc == 0 && o->ev.methods & (1u << EV_METHOD_PEER))
        rc = ev_peer_prepare(&o->peer, err, sizeof err);
    if (rc != 0)
        fprintf(stderr, "hdp-eval-offline: %s\n", err);
    return rc;
}

int main(int argc, char **argv)
{
    offline_opts o;
    if (parse(argc, argv, &o) != 0) {
        usage();
        return 2;
    }
    if (prepare(&o) != 0)
        return 1;
    if (o.sweep[0] || o.sweep[1] || o.sweep[2] || o.sweep[3])
        return sweep(&o);
    ev_data d;
    char err[512], about[1024];
    if (ev_load(&o.ev, &d, err, sizeof err) != 0) {
        fprintf(stderr, "hdp-eval-offline: %s\n", err);
        return 1;
    }
    ev_describe(&d, about, sizeof about);
    printf("data: %s\n", about);
    int rc = method_table(&o, &d);
    ev_free(&d);
    return rc;
}
