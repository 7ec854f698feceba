#include "commands.h"

#include "hdpmsg_fleet_category_t.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bowfile.h"
#include "client.h"
#include "config.h"
#include "hdp/features.h"
#include "learners.h"
#include "log.h"

enum { EXIT_REFUSED = 1, EXIT_USAGE = 2, EXIT_NO_REPLY = 3 };

static int open_client(const tt_options *o, tc_client *c)
{
    if (tc_open(c, o->lcm_url, 0, o->key, o->keyring) != 0) {
        rt_log("%s", c->why);
        return -1;
    }
    c->timeout_ms = o->timeout_ms;
    return 0;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

/* Sends the view at path (cloud or bag of words) with op. */
static int call_view(tc_client *c, int8_t op, const char *label, const char *path,
                     hdpmsg_result_t *r)
{
    static uint32_t ids[HDPMSG_BOW_T_MAX_WORDS];
    static hdp_real counts[HDPMSG_BOW_T_MAX_WORDS];
    char err[256];
    if (ends_with(path, ".pcd")) {
        hdp_cloud cloud;
        hdp_feat_status fs = hdp_pcd_read(path, &cloud);
        if (fs != HDP_FEAT_OK) {
            rt_log("%s: %s", path, hdp_feat_status_str(fs));
            return EXIT_USAGE;
        }
        int rc = tc_call_cloud(c, op, label, cloud.xyz, cloud.n, cloud.viewpoint, 0, r);
        hdp_cloud_free(&cloud);
        return rc == 0 ? 0 : EXIT_NO_REPLY;
    }
    uint32_t n = 0;
    if (tp_read_view(path, ids, counts, HDPMSG_BOW_T_MAX_WORDS, &n, err, sizeof err) != 0) {
        rt_log("%s", err);
        return EXIT_USAGE;
    }
    hdp_bow view = {ids, counts, n};
    return tc_call_bow(c, op, label, &view, 0, r) == 0 ? 0 : EXIT_NO_REPLY;
}

static int verdict(const hdpmsg_result_t *r)
{
    if (r->status == HDPMSG_RESULT_T_STATUS_OK)
        return 0;
    rt_log("refused (status %d): %s", r->status, (const char *)r->reason);
    return EXIT_REFUSED;
}

int tt_change(const tt_options *o, int op, const char *label, const char *view_path)
{
    tc_client c;
    hdpmsg_result_t r;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    int rc = call_view(&c, (int8_t)op, label, view_path, &r);
    if (rc == EXIT_NO_REPLY)
        rt_log("no reply from the recognizer");
    if (rc == 0 && (rc = verdict(&r)) == 0)
        printf("ok %s %s change %" PRId64 "%s\n", op == 1 ? "taught" : "corrected",
               (const char *)r.label, r.journal_seq, r.duplicate ? " (duplicate)" : "");
    tc_close(&c);
    return rc;
}

int tt_ask(const tt_options *o, const char *view_path)
{
    tc_client c;
    hdpmsg_result_t r;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    int rc = call_view(&c, 2, "", view_path, &r);
    if (rc == EXIT_NO_REPLY)
        rt_log("no reply from the recognizer");
    if (rc == 0 && (rc = verdict(&r)) == 0) {
        if (r.unknown)
            printf("unknown (best guess %s)\n", (const char *)r.label);
        else
            printf("%s\n", (const char *)r.label);
        printf("  unknown score %.3f, threshold %.3f (standard deviations)\n", r.unknown_score, r.unknown_threshold);
        for (int32_t i = 0; i < r.n_ranked; i++)
            printf("  %-31s %.6g\n", (const char *)r.ranked_labels[i], r.scores[i]);
        printf("  (%" PRId64 " us in the recognizer)\n", r.elapsed_us);
    }
    tc_close(&c);
    return rc;
}

int tt_status(const tt_options *o)
{
    tc_client c;
    const hdpmsg_model_status_t *s;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    if (tc_status(&c, &s) != 0) {
        rt_log("no reply from the recognizer");
        tc_close(&c);
        return EXIT_NO_REPLY;
    }
    printf("categories %d of %d, V %d, change %" PRId64 ", snapshot at %" PRId64 "\n",
           s->n_categories, s->max_categories, s->vocab_size, s->journal_seq, s->snapshot_seq);
    printf("arena %" PRId64 " bytes, model %" PRId64 " bytes, hash %016" PRIx64
           ", requests %" PRId64 " (%" PRId64 " not ok), dedup %d, clouds %s\n",
           s->arena_bytes, s->model_bytes, (uint64_t)s->model_hash, s->requests, s->rejected,
           s->dedup_entries, s->features ? "yes" : "no");
    for (int32_t i = 0; i < s->n_categories; i++) {
        const hdpmsg_category_status_t *k = &s->categories[i];
        printf("  %-31s taught %d corrected %d stored %d updates %d topics %d\n",
               (const char *)k->label, k->views_taught, k->corrections, k->views_stored,
               k->updates, k->topics_used);
    }
    tc_close(&c);
    return 0;
}

/* ---- what the robot knows (issue 31) -------------------------------------- */

int tt_fleet(const tt_options *o, int op, const char *label, const char *new_label)
{
    static const char *const done[] = {"", "forgot", "undid the last teach or correct of", "renamed"};
    tc_client c;
    hdpmsg_result_t r;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    int rc = tc_fleet(&c, (int8_t)op, label, new_label, &r) == 0 ? 0 : EXIT_NO_REPLY;
    if (rc == EXIT_NO_REPLY)
        rt_log("no reply from the recognizer");
    if (rc == 0 && (rc = verdict(&r)) == 0)
        printf("ok %s %s%s%s change %" PRId64 "%s\n", done[op], label, new_label ? " to " : "",
               new_label ? new_label : "", r.journal_seq, r.duplicate ? " (duplicate)" : "");
    tc_close(&c);
    return rc;
}

int tt_list(const tt_options *o)
{
    tc_client c;
    const hdpmsg_fleet_list_t *l;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    if (tc_fleet_list(&c, &l) != 0) {
        rt_log("no reply from the recognizer");
        tc_close(&c);
        return EXIT_NO_REPLY;
    }
    printf("fleet %s, robot %d, change %" PRId64 ", %d labels\n", l->fleet[0] ? (const char *)l->fleet : "(none)",
           l->self, l->journal_seq, l->n);
    for (int32_t i = 0; i < l->n; i++) {
        const hdpmsg_fleet_entry_t *e = &l->entries[i];
        if (e->state == HDPMSG_FLEET_CATEGORY_T_STATE_FORGOTTEN)
            printf("  %-31s forgotten%s%s, version %" PRId64 " by %d\n", (const char *)e->label,
                   e->renamed_to[0] ? ": renamed to " : "", (const char *)e->renamed_to, e->version, e->origin);
        else
            printf("  %-31s taught %d corrected %d stored %d imported %d (%d blobs), first taught by %s, "
                   "version %" PRId64 " by %d, changed %" PRId64 " ms\n",
                   (const char *)e->label, e->views_taught, e->corrections, e->views_stored, e->views_imported,
                   e->imports, e->first_taught_by[0] ? (const char *)e->first_taught_by : "?", e->version,
                   e->origin, e->changed_ms);
    }
    tc_close(&c);
    return 0;
}

/* ---- simulate ----------------------------------------------------------- */

static void print_answer(void *user, uint32_t iteration, const char *truth, const char *predicted)
{
    (void)user;
    printf("%u\t%s\t%s\t%s\n", iteration, truth, predicted[0] ? predicted : "(unknown)",
           !predicted[0] ? "unknown" : strcmp(truth, predicted) ? "wrong" : "right");
}

static void print_result(const tp_result *r)
{
    printf("stop: %s\nlearned %u iterations %u teaches %u gca %.4f apa %.4f aic %.2f trace %016" PRIx64
           "\n",
           tp_stop_str(r->stop), r->learned, r->iterations, r->teaches, r->gca, r->apa, r->aic,
           r->trace_hash);
    printf("unknown answers %u share %.4f (misses, corrected)\n", r->unknown,
           r->iterations ? (double)r->unknown / r->iterations : 0.0);
}

typedef struct sim_args {
    const char *tsv;
    uint64_t seed;
    int trace;
    int inproc;
    int first_flag; /* argv index of the --inproc flags */
} sim_args;

static int parse_sim(int argc, char **argv, sim_args *a)
{
    memset(a, 0, sizeof *a);
    a->tsv = argv[0];
    a->seed = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc)
            a->seed = strtoull(argv[++i], NULL, 0);
        else if (strcmp(argv[i], "--trace") == 0)
            a->trace = 1;
        else if (strcmp(argv[i], "--inproc") == 0) {
            a->inproc = 1;
            a->first_flag = i + 1;
            return 0;
        } else
            return -1;
    }
    return 0;
}

static int run_inproc(const tp_dataset *d, const sim_args *a, int argc, char **argv, tp_result *res)
{
    rec_config cfg;
    rec_why why;
    rec_config_default(&cfg);
    if (rec_config_args(&cfg, argc, argv, a->first_flag, &why) != REC_OK) {
        rt_log("%s", why.text);
        return EXIT_USAGE;
    }
    size_t bytes = hdp_arena_bytes(&cfg.core);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN *
                                                     HDP_ARENA_ALIGN);
    hdp_model *m = NULL;
    tp_inproc p = {0};
    tp_learner L;
    int rc = arena && hdp_init(&cfg.core, arena, bytes, &m) == HDP_OK && tp_inproc_init(&p, m) == 0
                 ? 0
                 : EXIT_REFUSED;
    if (rc == 0) {
        p.unknown_on = cfg.unknown_on;
        p.unknown_threshold = cfg.unknown_threshold;
        tp_inproc_learner(&p, &L);
        rc = tp_run(d, a->seed, &L, a->trace ? print_answer : NULL, NULL, res) == 0 ? 0 : EXIT_USAGE;
        if (res->stop == TP_STOP_LEARNER_ERROR)
            rt_log("learner error: %s", hdp_status_str(p.last));
    }
    tp_inproc_free(&p);
    free(arena);
    return rc;
}

static int run_remote(const tt_options *o, const tp_dataset *d, const sim_args *a, tp_result *res)
{
    tc_client c;
    if (open_client(o, &c) != 0)
        return EXIT_NO_REPLY;
    tp_remote r = {&c, {0}};
    tp_learner L;
    tp_remote_learner(&r, &L);
    int rc = tp_run(d, a->seed, &L, a->trace ? print_answer : NULL, NULL, res) == 0 ? 0 : EXIT_USAGE;
    if (res->stop == TP_STOP_LEARNER_ERROR)
        rt_log("learner error: %s", r.last.status ? (const char *)r.last.reason : "no reply");
    tc_close(&c);
    return rc;
}

int tt_simulate(const tt_options *o, int argc, char **argv)
{
    sim_args a;
    tp_owned_dataset d;
    tp_result res;
    char err[256];
    if (parse_sim(argc, argv, &a) != 0)
        return EXIT_USAGE;
    if (tp_read_dataset(a.tsv, &d, err, sizeof err) != 0) {
        rt_log("%s", err);
        return EXIT_USAGE;
    }
    int rc = a.inproc ? run_inproc(&d.data, &a, argc, argv, &res) : run_remote(o, &d.data, &a, &res);
    if (rc == 0)
        print_result(&res);
    if (rc == 0 && res.stop == TP_STOP_LEARNER_ERROR)
        rc = EXIT_REFUSED;
    tp_free_dataset(&d);
    return rc;
}
