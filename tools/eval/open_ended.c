/* hdp-eval-open-ended: the simulated teacher (runtime/teacher/protocol.h)
 * against every method, N experiments each; experiment e uses seed + e for
 * the category and view orders, the same for every method. Writes per-
 * experiment rows, averages, per-answer traces and per-category stored views
 * as TSV (plotted by tools/eval/plot_open_ended.py). docs/evaluation.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "evaldata.h"
#include "outpaths.h"
#include "peer.h"

typedef struct answer_row {
    uint32_t iteration, truth, predicted, learned, correct_so_far;
} answer_row;

typedef struct category_row {
    char label[HDP_LABEL_MAX];
    uint32_t stored, taught, corrections;
} category_row;

typedef struct experiment {
    hdp_method method;         /* or EV_METHOD_PEER */
    uint32_t index;
    tp_result res;
    int ok;                    /* 0: failed, why says why */
    char why[512];
    double seconds;
    answer_row *trace;
    uint32_t n_trace, cap_trace;
    category_row *cats;        /* [n_cats] at the end */
    uint32_t n_cats;
    const ev_learner *l;       /* during the run */
    const ev_data *d;
} experiment;

typedef struct oe_job {
    const ev_options *o;
    const ev_peer_options *peer;
    const ev_data *d;
    experiment *exps;
    uint32_t n_exps, done;
    double unknown_threshold;  /* local_hdp answers "unknown" above it; NAN = never */
} oe_job;

static uint32_t class_index(const ev_data *d, const char *label)
{
    for (uint32_t c = 0; c < d->set.data.n_categories; c++)
        if (strcmp(d->set.data.categories[c].label, label) == 0)
            return c;
    return UINT32_MAX;
}

static void on_answer(void *user, uint32_t iteration, const char *truth, const char *predicted)
{
    experiment *x = user;
    if (x->n_trace == x->cap_trace) {
        uint32_t cap = x->cap_trace ? 2 * x->cap_trace : 1024;
        answer_row *p = realloc(x->trace, cap * sizeof *p);
        if (!p)
            return;
        x->trace = p;
        x->cap_trace = cap;
    }
    uint32_t t = class_index(x->d, truth), prev = x->n_trace ? x->trace[x->n_trace - 1].correct_so_far : 0;
    x->trace[x->n_trace++] = (answer_row){iteration, t, class_index(x->d, predicted), ev_learner_categories(x->l),
                                          prev + (strcmp(truth, predicted) == 0)};
}

static void keep_categories(experiment *x)
{
    x->n_cats = ev_learner_categories(x->l);
    x->cats = calloc(x->n_cats + 1, sizeof *x->cats);
    for (uint32_t i = 0; x->cats && i < x->n_cats; i++) {
        category_row *c = &x->cats[i];
        if (ev_learner_category(x->l, i, c->label, &c->stored, &c->taught, &c->corrections) != 0)
            memset(c, 0, sizeof *c);
    }
}

static void run_experiment(void *user, uint32_t k)
{
    oe_job *j = user;
    experiment *x = &j->exps[j->n_exps - 1 - k]; /* the last first: the slow peer's start early */
    int is_peer = x->method == EV_METHOD_PEER;
    hdp_config cfg;
    ev_learner l;
    ev_config(j->o, j->d, is_peer ? HDP_METHOD_LOCAL_HDP : x->method, &cfg);
    double t0 = ev_now();
    x->ok = ev_learner_open(&l, &cfg, is_peer ? j->peer : NULL) == 0;
    if (x->ok && x->method == HDP_METHOD_LOCAL_HDP && !isnan(j->unknown_threshold)) {
        l.inproc.unknown_on = 1;
        l.inproc.unknown_threshold = j->unknown_threshold;
    }
    if (x->ok) {
        x->l = &l;
        x->ok = tp_run(&j->d->set.data, j->o->seed + x->index, &l.L, on_answer, x, &x->res) == 0 &&
                x->res.stop != TP_STOP_LEARNER_ERROR;
        keep_categories(x);
        x->l = NULL;
    }
    if (!x->ok)
        snprintf(x->why, sizeof x->why, "%s", ev_learner_error(&l)[0] ? ev_learner_error(&l) : "unusable data");
    ev_learner_close(&l);
    x->seconds = ev_now() - t0;
    uint32_t done = __atomic_add_fetch(&j->done, 1, __ATOMIC_RELAXED);
    if (ev_progress_on())
        fprintf(stderr, "\r%u/%u experiments (last: %s #%u, %u categories, %u questions)   ", done, j->n_exps,
                ev_method_key(x->method), x->index + 1, x->res.learned, x->res.iterations);
}

/* ---- output -------------------------------------------------------------- */

typedef struct averages {
    double qci, lc, aic, gca, apa, unknown, seconds, max_seconds;
    uint32_t n, all_learned;
} averages;

static averages average(const experiment *x, uint32_t n, uint32_t n_classes)
{
    averages a = {0};
    for (uint32_t i = 0; i < n; i++) {
        if (!x[i].ok)
            continue;
        a.qci += x[i].res.iterations;
        a.lc += x[i].res.learned;
        a.aic += x[i].res.aic;
        a.gca += x[i].res.gca;
        a.apa += x[i].res.apa;
        a.unknown += x[i].res.iterations ? (double)x[i].res.unknown / x[i].res.iterations : 0;
        a.seconds += x[i].seconds;
        a.max_seconds = x[i].seconds > a.max_seconds ? x[i].seconds : a.max_seconds;
        a.all_learned += x[i].res.learned == n_classes && x[i].res.stop == TP_STOP_LACK_OF_DATA;
        a.n++;
    }
    if (a.n) {
        a.qci /= a.n, a.lc /= a.n, a.aic /= a.n, a.gca /= a.n, a.apa /= a.n, a.unknown /= a.n, a.seconds /= a.n;
    }
    return a;
}

static void print_experiments(const experiment *x, uint32_t n)
{
    printf("\n| method | experiment | #QCI | #LC | AIC | GCA %% | APA %% | unknown %% | stop | seconds |\n"
           "|---|---|---|---|---|---|---|---|---|---|\n");
    for (uint32_t i = 0; i < n; i++) {
        if (!x[i].ok) {
            printf("| %s | %u | not run: %s ||||||||\n", ev_method_key(x[i].method), x[i].index + 1, x[i].why);
            continue;
        }
        const tp_result *r = &x[i].res;
        printf("| %s | %u | %u | %u | %.2f | %.2f | %.2f | %.2f | %s | %.1f |\n", ev_method_key(x[i].method),
               x[i].index + 1, r->iterations, r->learned, r->aic, 100 * r->gca, 100 * r->apa,
               r->iterations ? 100.0 * r->unknown / r->iterations : 0.0, tp_stop_str(r->stop), x[i].seconds);
    }
}

/* The averages of each method's experiments (consecutive in x). */
static void print_averages(const experiment *x, uint32_t n_exps, uint32_t n_classes, const char *json)
{
    FILE *f = json ? fopen(json, "w") : NULL;
    if (json && !f)
        fprintf(stderr, "hdp-eval-open-ended: cannot write %s\n", json);
    printf("\n| method | #QCI | #LC (of %u) | all learned | AIC | GCA %% | APA %% | unknown %% | seconds per experiment, "
           "mean / max |\n|---|---|---|---|---|---|---|---|---|\n",
           n_classes);
    int first = 1;
    for (uint32_t i = 0, per_method = 0; i < n_exps; i += per_method) {
        for (per_method = 1; i + per_method < n_exps && x[i + per_method].method == x[i].method; per_method++)
            ;
        averages a = average(x + i, per_method, n_classes);
        if (!a.n)
            continue;
        printf("| %s | %.1f | %.1f | %u/%u | %.2f | %.2f | %.2f | %.2f | %.1f / %.1f |\n", ev_method_key(x[i].method),
               a.qci, a.lc, a.all_learned, a.n, a.aic, 100 * a.gca, 100 * a.apa, 100 * a.unknown, a.seconds,
               a.max_seconds);
        if (f)
            fprintf(f,
                    "%s\n  \"%s\": {\"LC\": %.4f, \"QCI\": %.2f, \"AIC\": %.4f, \"GCA\": %.6f, \"APA\": %.6f, "
                    "\"unknown_share\": %.6f}",
                    first ? "{" : ",", ev_method_key(x[i].method), a.lc, a.qci, a.aic, a.gca, a.apa, a.unknown);
        first = 0;
    }
    if (f) {
        fprintf(f, "%s\n}\n", first ? "{" : "");
        fclose(f);
    }
}

static FILE *open_out(const char *dir, const char *name, const char *header)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f)
        fprintf(stderr, "hdp-eval-open-ended: cannot write %s\n", path);
    else
        fputs(header, f);
    return f;
}

/* Writes the three tables into dir; 0, or -1 when one could not be written. */
static int write_tables(const char *dir, const ev_data *d, const experiment *x, uint32_t n)
{
    FILE *e = open_out(dir, "open_ended_experiments.tsv",
                       "method\texperiment\tstop\tQCI\tLC\tAIC\tGCA\tAPA\tseconds\ttrace_hash\n");
    FILE *t = open_out(dir, "open_ended_trace.tsv", "method\texperiment\titeration\ttruth\tpredicted\tlearned\tgca\n");
    FILE *c = open_out(dir, "open_ended_categories.tsv",
                       "method\texperiment\tcategory\tviews_stored\tviews_taught\tcorrections\n");
    const tp_category *cats = d->set.data.categories;
    for (uint32_t i = 0; e && t && c && i < n; i++) {
        const char *key = ev_method_key(x[i].method);
        if (!x[i].ok)
            continue;
        fprintf(e, "%s\t%u\t%s\t%u\t%u\t%.4f\t%.6f\t%.6f\t%.3f\t%016llx\n", key, x[i].index + 1,
                tp_stop_str(x[i].res.stop), x[i].res.iterations, x[i].res.learned, x[i].res.aic, x[i].res.gca,
                x[i].res.apa, x[i].seconds, (unsigned long long)x[i].res.trace_hash);
        for (uint32_t k = 0; k < x[i].n_trace; k++) {
            const answer_row *r = &x[i].trace[k];
            fprintf(t, "%s\t%u\t%u\t%s\t%s\t%u\t%.5f\n", key, x[i].index + 1, r->iteration, cats[r->truth].label,
                    r->predicted < d->set.data.n_categories ? cats[r->predicted].label : "(unknown)", r->learned,
                    (double)r->correct_so_far / r->iteration);
        }
        for (uint32_t k = 0; x[i].cats && k < x[i].n_cats; k++)
            fprintf(c, "%s\t%u\t%s\t%u\t%u\t%u\n", key, x[i].index + 1, x[i].cats[k].label, x[i].cats[k].stored,
                    x[i].cats[k].taught, x[i].cats[k].corrections);
    }
    int rc = e && t && c ? 0 : -1;
    if (e) rc |= fclose(e) ? -1 : 0;
    if (t) rc |= fclose(t) ? -1 : 0;
    if (c) rc |= fclose(c) ? -1 : 0;
    return rc;
}

/* ---- the command --------------------------------------------------------- */

typedef struct oe_opts {
    ev_options ev;
    ev_peer_options peer;      /* runs: --peer-experiments */
    uint32_t experiments;      /* per method */
    double unknown_threshold;  /* NAN: local_hdp never answers "unknown" */
    const char *json;
} oe_opts;

/* A finite threshold (standard deviations, include/hdp/openset.h); -1 otherwise. */
static int unknown_threshold(const char *v, double *t)
{
    char *end;
    *t = strtod(v, &end);
    if (end == v || *end || !isfinite(*t)) {
        fprintf(stderr, "hdp-eval-open-ended: --unknown-threshold %s: not a finite number\n", v);
        return -1;
    }
    return 0;
}

static int parse(int argc, char **argv, oe_opts *o)
{
    char err[256];
    *o = (oe_opts){.experiments = 10, .unknown_threshold = NAN};
    ev_options_default(&o->ev);
    for (int i = 1; i < argc; i++) {
        int rc = ev_parse_option(&o->ev, argc, argv, &i, err, sizeof err);
        if (rc < 0)
            fprintf(stderr, "hdp-eval-open-ended: %s\n", err);
        if (rc == 0 && (rc = ev_peer_parse_option(&o->peer, "--peer-experiments", argc, argv, &i)) < 0)
            fprintf(stderr, "hdp-eval-open-ended: bad value for %s: %s\n", argv[i], argv[i + 1]);
        if (rc < 0 || (rc == 0 && i + 1 >= argc))
            return -1;
        if (rc > 0)
            continue;
        if (!strcmp(argv[i], "--experiments"))
            o->experiments = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--json"))
            o->json = argv[++i];
        else if (!strcmp(argv[i], "--unknown-threshold")) {
            if (unknown_threshold(argv[++i], &o->unknown_threshold) != 0)
                return -1;
        } else
            return -1;
    }
    return o->ev.input && o->experiments >= 1 ? 0 : -1;
}

/* Refuses, before any work, outputs that cannot be written (making missing
 * folders) and a peer that cannot run. */
static int prepare(oe_opts *o)
{
    char err[1024];
    int rc = ev_out_dir(o->ev.out, err, sizeof err);
    if (rc == 0 && o->json)
        rc = ev_out_file(o->json, err, sizeof err);
    if (rc == 0 && !ev_is_bow(o->ev.input))
        rc = ev_out_dir(o->ev.work, err, sizeof err);
    if (rc == 0 && o->ev.methods & (1u << EV_METHOD_PEER))
        rc = ev_peer_prepare(&o->peer, err, sizeof err);
    if (rc != 0)
        fprintf(stderr, "hdp-eval-open-ended: %s\n", err);
    return rc;
}

int main(int argc, char **argv)
{
    oe_opts o;
    uint32_t n = 0;
    if (parse(argc, argv, &o) != 0) {
        fprintf(stderr, "usage: hdp-eval-open-ended --input PATH [options]\n%s%s"
                        "  --experiments N  per method (default 10); experiment e uses seed + e - 1\n"
                        "  --peer-experiments N  the peer's experiments: the first N (default: as many)\n"
                        "  --json PATH      write {method: {LC, QCI, AIC, GCA, APA, unknown_share}} (averages)\n"
                        "  --unknown-threshold T  local_hdp answers \"unknown\" when hdp_unknown_score > T\n"
                        "                   (a miss, corrected; default: never)\n"
                        "  writes open_ended_{experiments,trace,categories}.tsv into --out (made if missing)\n",
                ev_options_usage, ev_peer_usage);
        return 2;
    }
    if (prepare(&o) != 0)
        return 1;
    ev_data d;
    char err[512], about[1024];
    if (ev_load(&o.ev, &d, err, sizeof err) != 0) {
        fprintf(stderr, "hdp-eval-open-ended: %s\n", err);
        return 1;
    }
    ev_describe(&d, about, sizeof about);
    printf("data: %s\n", about);
    uint32_t peer_exps = o.peer.runs ? o.peer.runs : o.experiments;
    experiment *x = calloc((size_t)HDP_METHOD_COUNT * o.experiments + peer_exps, sizeof *x);
    for (int m = 0; x && m < EV_METHOD_COUNT; m++)
        for (uint32_t e = 0; o.ev.methods & (1u << m) && e < (m == EV_METHOD_PEER ? peer_exps : o.experiments); e++)
            x[n++] = (experiment){.method = (hdp_method)m, .index = e, .d = &d};
    oe_job j = {&o.ev, &o.peer, &d, x, n, 0, o.unknown_threshold};
    ev_parallel(n, o.ev.jobs, run_experiment, &j);
    if (ev_progress_on())
        fprintf(stderr, "\n");
    print_experiments(x, n);
    print_averages(x, n, d.set.data.n_categories, o.json);
    int rc = write_tables(o.ev.out, &d, x, n) == 0 ? 0 : 1;
    printf("\n(experiment e: category and view orders from seed %llu + e - 1, the same for every method; "
           "seconds are wall-clock with %u experiments in parallel)\n",
           (unsigned long long)o.ev.seed, o.ev.jobs);
    for (uint32_t i = 0; i < n; i++) {
        free(x[i].trace);
        free(x[i].cats);
    }
    free(x);
    ev_free(&d);
    return rc;
}
