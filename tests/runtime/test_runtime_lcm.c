/* Multi-process tests: the recognizer as a process, driven over LCM by this
 * test, inside a private network namespace the test makes itself (so no
 * packet leaves the machine). Processes started here are ended by pid. */
#include <fcntl.h>
#include <pthread.h>
#include <sodium.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "hdp/features.h"
#include "hdpmsg_request_header_t.h"
#include "hdpmsg_status_request_t.h"
#include "learners.h"
#include "store.h"
#include "support.h"

#define TEACH HDPMSG_REQUEST_HEADER_T_OP_TEACH
#define ASK HDPMSG_REQUEST_HEADER_T_OP_ASK
#define CORRECT HDPMSG_REQUEST_HEADER_T_OP_CORRECT

/* A recognizer process with its own model directory and config. */
typedef struct proc {
    char dir[64], cfg_path[128], log_path[128], model_dir[128];
    rec_config cfg;
    pid_t pid;
} proc;

static int proc_setup(proc *p, uint32_t snapshot_every, const char *dictionary)
{
    if (tmp_dir(p->dir, sizeof p->dir) != 0)
        return -1;
    snprintf(p->cfg_path, sizeof p->cfg_path, "%s/recognizer.ini", p->dir);
    snprintf(p->log_path, sizeof p->log_path, "%s/recognizer.log", p->dir);
    snprintf(p->model_dir, sizeof p->model_dir, "%s/model", p->dir);
    test_config(&p->cfg, p->model_dir, snapshot_every);
    if (dictionary) { /* the core's vocabulary is the dictionary's (spin-image and shape words) */
        snprintf(p->cfg.dictionary, sizeof p->cfg.dictionary, "%s", dictionary);
        p->cfg.core.vocab_size = p->cfg.core.max_view_words = 0;
    }
    p->pid = -1;
    return write_config(p->cfg_path, &p->cfg);
}

static int proc_start(proc *p, tc_client *c)
{
    p->pid = rec_start(p->cfg_path, p->log_path);
    return p->pid > 0 && rec_wait_ready(c, 5000) == 0 ? 0 : -1;
}

static void proc_done(proc *p, int passed)
{
    if (p->pid > 0)
        rec_stop(p->pid, SIGKILL);
    if (passed)
        tmp_remove(p->dir);
    else
        printf("# kept %s (recognizer.log)\n", p->dir);
}

/* The model in the newest snapshot of a stopped recognizer's directory. */
static int load_final(const proc *p, uint64_t seq, ref_model *out, rec_dedup *d)
{
    char name[64];
    rec_why why;
    snprintf(name, sizeof name, "snap-%016llx.hdps", (unsigned long long)seq);
    int dfd = open(p->model_dir, O_RDONLY | O_DIRECTORY);
    if (dfd < 0 || ref_init(out, &p->cfg.core) != 0)
        return -1;
    rec_state st = {out->m, d, 0, NULL};
    rec_status rs = rec_snapshot_load(dfd, name, &st, &why);
    close(dfd);
    if (rs != REC_OK)
        printf("# %s\n", why.text);
    return rs == REC_OK && st.seq == seq ? 0 : -1;
}

static int file_has(const char *path, const char *needle);
static int teacher(const char *args, char *out, size_t bytes);

/* ---- the open-set answer over LCM ------------------------------------------ */

static void recognizer_answers_unknown_over_lcm(void)
{
    static tp_owned_dataset d;
    proc p;
    tc_client c;
    hdpmsg_result_t r;
    int passed = 0;
    CHECK(syn_make(&d, 5, 2, 4, 90, 60) == 0);
    CHECK(proc_setup(&p, 100, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    p.cfg.unknown_threshold = 1.5; /* from the file, not the default */
    CHECK(write_config(p.cfg_path, &p.cfg) == 0);
    CHECK(proc_start(&p, &c) == 0);
    uint8_t used[90] = {0};
    for (uint32_t k = 0; k < 2; k++)
        for (uint32_t v = 0; v < 3; v++) {
            const hdp_bow *b = &d.categories[k].views[v];
            CHECK(tc_call_bow(&c, TEACH, d.categories[k].label, b, 0, &r) == 0 && r.status == 0);
            for (uint32_t i = 0; i < b->n; i++)
                used[b->ids[i]] = 1;
        }
    uint32_t ids[8], n = 0;
    hdp_real counts[8];
    for (uint32_t w = 0; w < 90 && n < 8; w++)
        if (!used[w])
            ids[n] = w, counts[n++] = 20;
    CHECK_MSG(n >= 3, "only %u words unused", n);
    const hdp_bow far = {ids, counts, n};
    CHECK(tc_call_bow(&c, ASK, "", &far, 0, &r) == 0);
    CHECK_MSG(r.status == 0 && r.unknown == 1 && r.unknown_threshold == 1.5 && r.unknown_score > 1.5,
              "far view: status %d unknown %d score %g threshold %g: %s", r.status, r.unknown, r.unknown_score,
              r.unknown_threshold, (char *)r.reason);
    CHECK(tc_call_bow(&c, ASK, "", &d.categories[0].views[1], 0, &r) == 0);
    CHECK_MSG(r.status == 0 && r.unknown == 0 && r.unknown_score <= 1.5 &&
                  strcmp((char *)r.label, d.categories[0].label) == 0,
              "taught view: unknown %d score %g label %s", r.unknown, r.unknown_score, (char *)r.label);
    passed = 1;
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&d);
}

/* ---- restart after SIGTERM, real rendered views -------------------------- */

typedef struct real_views {
    char dir[64], dict[128], tsv[128], manifest[128];
    tp_owned_dataset bow;
} real_views;

/* Renders 5 classes x 4 instances x 3 views with the perception tools, builds
 * a 90-word dictionary and the bags of words (a few seconds). */
static int build_real_views(real_views *rv)
{
    char cmd[1024];
    char err[256];
    if (tmp_dir(rv->dir, sizeof rv->dir) != 0)
        return -1;
    snprintf(rv->dict, sizeof rv->dict, "%s/dict-90.bin", rv->dir);
    snprintf(rv->tsv, sizeof rv->tsv, "%s/bow-90.tsv", rv->dir);
    snprintf(rv->manifest, sizeof rv->manifest, "%s/manifest.tsv", rv->dir);
    snprintf(cmd, sizeof cmd,
             "%s --out %s --only chair,table,lamp,sofa,bed --max-instances 4 --views 3 --seed 1 "
             "--jobs 2 && %s --manifest %s --words 90 --out %s && %s --manifest %s --dict %s "
             "--out %s",
             DATASET_BIN, rv->dir, DICT_BIN, rv->manifest, rv->dict, BOW_BIN, rv->manifest,
             rv->dict, rv->tsv);
    static char quiet[1200];
    snprintf(quiet, sizeof quiet, "(%s) >%s/build.log 2>&1", cmd, rv->dir);
    if (system(quiet) != 0) {
        printf("# building real views failed: see %s/build.log\n", rv->dir);
        return -1;
    }
    if (tp_read_dataset(rv->tsv, &rv->bow, err, sizeof err) != 0) {
        printf("# %s\n", err);
        return -1;
    }
    return rv->bow.data.n_categories == 5 ? 0 : -1;
}

/* The PCD path of view k of category c, from the manifest's order. */
static int view_pcd(const real_views *rv, const char *label, uint32_t k, char *out, size_t bytes)
{
    FILE *f = fopen(rv->manifest, "r");
    char line[1024];
    uint32_t seen = 0;
    int found = -1;
    while (f && found && fgets(line, sizeof line, f)) {
        char *id = strtok(line, "\t"), *path = strtok(NULL, "\t"), *inst = strtok(NULL, "\t");
        char *cls = strtok(NULL, "\t");
        (void)id;
        (void)inst;
        if (cls && strcmp(cls, label) == 0 && seen++ == k) {
            snprintf(out, bytes, "%s/%s", rv->dir, path);
            found = 0;
        }
    }
    if (f)
        fclose(f);
    return found;
}

static int send_pcd(tc_client *c, int8_t op, const char *label, const char *path,
                    hdpmsg_result_t *r)
{
    hdp_cloud cloud;
    if (hdp_pcd_read(path, &cloud) != HDP_FEAT_OK)
        return -1;
    int rc = tc_call_cloud(c, op, label, cloud.xyz, cloud.n, cloud.viewpoint, 0, r);
    hdp_cloud_free(&cloud);
    return rc;
}

typedef struct snapshot_of {
    hdpmsg_model_status_t *status;
    hdpmsg_result_t answers[5][12];
} snapshot_of;

/* Status and the answers to every bag of words of the data set. */
static int observe(tc_client *c, const tp_owned_dataset *d, snapshot_of *s)
{
    const hdpmsg_model_status_t *st;
    if (tc_status(c, &st) != 0)
        return -1;
    s->status = hdpmsg_model_status_t_copy(st);
    for (uint32_t k = 0; k < 5; k++)
        for (uint32_t v = 0; v < d->categories[k].n_views && v < 12; v++)
            if (tc_call_bow(c, ASK, "", &d->categories[k].views[v], 0, &s->answers[k][v]) != 0)
                return -1;
    return 0;
}

static int same_answers(const hdpmsg_result_t *a, const hdpmsg_result_t *b)
{
    return a->status == b->status && strcmp((char *)a->label, (char *)b->label) == 0 &&
           a->n_ranked == b->n_ranked &&
           memcmp(a->scores, b->scores, sizeof a->scores[0] * (size_t)a->n_ranked) == 0;
}

/* Asks cloud (its points scaled by k about its viewpoint) into *r. */
static int ask_scaled(tc_client *c, const hdp_cloud *cloud, float k, hdpmsg_result_t *r)
{
    float *xyz = malloc(3 * cloud->n * sizeof *xyz);
    if (!xyz)
        return -1;
    for (size_t i = 0; i < 3 * cloud->n; i++)
        xyz[i] = cloud->viewpoint[i % 3] + k * (cloud->xyz[i] - cloud->viewpoint[i % 3]);
    int rc = tc_call_cloud(c, ASK, "", xyz, cloud->n, cloud->viewpoint, 0, r);
    free(xyz);
    return rc == 0 && r->status == 0 ? 0 : -1;
}

/* recognizer.cloud_scale: a cloud sent at half its size to a recognizer that
 * scales clouds by 2 is heard as the cloud itself (the same answer and
 * scores, bit for bit, as the same model at scale 1), and the factor is
 * applied (the whole cloud at scale 2 scores otherwise). */
static void cloud_scale_restores_a_cloud_to_the_dictionary_scale(void)
{
    static real_views rv;
    proc p;
    tc_client c;
    hdpmsg_result_t r, half_at_2, whole_at_2, whole_at_1;
    hdp_cloud cloud = {0};
    char pcd[256];
    int passed = 0;
    CHECK(build_real_views(&rv) == 0);
    CHECK(proc_setup(&p, 100, rv.dict) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    p.cfg.cloud_scale = 2;
    CHECK(write_config(p.cfg_path, &p.cfg) == 0);
    CHECK(proc_start(&p, &c) == 0);
    for (uint32_t k = 0; k < 5; k++)
        for (uint32_t v = 0; v < 3; v++)
            CHECK(tc_call_bow(&c, TEACH, rv.bow.categories[k].label, &rv.bow.categories[k].views[v], 0, &r) == 0 &&
                  r.status == 0);
    CHECK(view_pcd(&rv, rv.bow.categories[1].label, 4, pcd, sizeof pcd) == 0);
    CHECK(hdp_pcd_read(pcd, &cloud) == HDP_FEAT_OK);
    CHECK(ask_scaled(&c, &cloud, 0.5f, &half_at_2) == 0 && ask_scaled(&c, &cloud, 1.0f, &whole_at_2) == 0);
    CHECK_MSG(rec_stop(p.pid, SIGTERM) == 0, "recognizer did not exit 0 on SIGTERM");
    p.cfg.cloud_scale = 1;
    CHECK(write_config(p.cfg_path, &p.cfg) == 0);
    CHECK(proc_start(&p, &c) == 0); /* the same model: cloud_scale is not the core's */
    CHECK(ask_scaled(&c, &cloud, 1.0f, &whole_at_1) == 0);
    CHECK_MSG(same_answers(&half_at_2, &whole_at_1), "half at 2: %s %g, whole at 1: %s %g", (char *)half_at_2.label,
              half_at_2.scores[0], (char *)whole_at_1.label, whole_at_1.scores[0]);
    CHECK(!same_answers(&whole_at_2, &whole_at_1));
    passed = 1;
    hdp_cloud_free(&cloud);
    tc_close(&c);
    proc_done(&p, passed);
}

static void restart_after_sigterm_keeps_model_and_answers(void)
{
    static real_views rv;
    static snapshot_of before, after;
    proc p;
    tc_client c;
    hdpmsg_result_t r;
    char pcd[256];
    int passed = 0;
    CHECK(build_real_views(&rv) == 0);
    CHECK(proc_setup(&p, 100, rv.dict) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    for (uint32_t k = 0; k < 5; k++) { /* teach: 2 clouds and 1 bag of words per class */
        const tp_category *cat = &rv.bow.categories[k];
        for (uint32_t v = 0; v < 2; v++) {
            CHECK(view_pcd(&rv, cat->label, v, pcd, sizeof pcd) == 0);
            CHECK(send_pcd(&c, TEACH, cat->label, pcd, &r) == 0);
            CHECK_MSG(r.status == 0, "teach %s from %s: %s", cat->label, pcd, (char *)r.reason);
        }
        CHECK(tc_call_bow(&c, TEACH, cat->label, &cat->views[2], 0, &r) == 0 && r.status == 0);
    }
    uint32_t corrected = 0;
    for (uint32_t k = 0; k < 5; k++) { /* ask unseen clouds, correct the wrong answers */
        const char *label = rv.bow.categories[k].label;
        for (uint32_t v = 3; v < 6; v++) {
            CHECK(view_pcd(&rv, label, v, pcd, sizeof pcd) == 0);
            CHECK(send_pcd(&c, ASK, "", pcd, &r) == 0 && r.status == 0 && r.n_categories == 5);
            if (strcmp((char *)r.label, label) == 0)
                continue;
            CHECK(send_pcd(&c, CORRECT, label, pcd, &r) == 0 && r.status == 0);
            corrected++;
        }
    }
    /* the command-line tool sends the same cloud and hears the same answer */
    static char out[4096], args[400];
    CHECK(view_pcd(&rv, rv.bow.categories[2].label, 5, pcd, sizeof pcd) == 0);
    CHECK(send_pcd(&c, ASK, "", pcd, &r) == 0 && r.status == 0);
    snprintf(args, sizeof args, "ask %s", pcd);
    CHECK(teacher(args, out, sizeof out) == 0);
    CHECK_MSG(strncmp(out, (char *)r.label, strlen((char *)r.label)) == 0, "tool: %s", out);
    CHECK(observe(&c, &rv.bow, &before) == 0);
    CHECK(before.status->n_categories == 5 && before.status->features == 1);
    CHECK(before.status->journal_seq == 15 + corrected);
    CHECK_MSG(rec_stop(p.pid, SIGTERM) == 0, "recognizer did not exit 0 on SIGTERM");
    p.pid = -1;
    CHECK(proc_start(&p, &c) == 0);
    CHECK(observe(&c, &rv.bow, &after) == 0);
    CHECK(after.status->model_hash == before.status->model_hash);
    CHECK(after.status->model_bytes == before.status->model_bytes);
    CHECK(after.status->journal_seq == before.status->journal_seq);
    for (int32_t i = 0; i < 5; i++) {
        const hdpmsg_category_status_t *x = &before.status->categories[i],
                                       *y = &after.status->categories[i];
        CHECK(strcmp((char *)x->label, (char *)y->label) == 0 && x->views_taught == y->views_taught &&
              x->corrections == y->corrections && x->views_stored == y->views_stored &&
              x->topics_used == y->topics_used);
    }
    for (uint32_t k = 0; k < 5; k++)
        for (uint32_t v = 0; v < rv.bow.categories[k].n_views && v < 12; v++)
            CHECK_MSG(same_answers(&before.answers[k][v], &after.answers[k][v]),
                      "answer to %s view %u changed", rv.bow.categories[k].label, v);
    printf("# restart: 5 classes, %u corrections, model %lld bytes hash %016llx\n", corrected,
           (long long)after.status->model_bytes, (unsigned long long)after.status->model_hash);
    passed = 1;
    hdpmsg_model_status_t_destroy(before.status);
    hdpmsg_model_status_t_destroy(after.status);
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&rv.bow);
    tmp_remove(rv.dir);
}

/* ---- crash safety --------------------------------------------------------- */

#define KILLS 5

static uint64_t next_rand(uint64_t *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return *s >> 33;
}

/* A SIGKILL delay_us after it is armed, from its own thread, so that it lands
 * while a teach is in flight: before, during or after its journal write. */
typedef struct shot {
    pid_t pid;
    long delay_us;
} shot;

static void *fire(void *arg)
{
    shot *s = arg;
    struct timespec ts = {0, s->delay_us * 1000L};
    nanosleep(&ts, NULL);
    kill(s->pid, SIGKILL);
    return NULL;
}

typedef struct stream {
    proc *p;
    tc_client *c;
    const tp_owned_dataset *d;
    uint32_t kill_at[KILLS]; /* request indices, distinct */
    long delay_us[KILLS];
    int kills, duplicates, resent;
    char why[160];
} stream;

static void plan_kills(stream *s, uint64_t seed)
{
    uint64_t rng = seed;
    for (int k = 0; k < KILLS; k++) {
        int fresh;
        do {
            s->kill_at[k] = 1 + (uint32_t)(next_rand(&rng) % 199);
            fresh = 1;
            for (int j = 0; j < k; j++)
                fresh &= s->kill_at[j] != s->kill_at[k];
        } while (!fresh);
        s->delay_us[k] = (long)(next_rand(&rng) % 1500); /* a teach takes ~0.3-3 ms */
    }
}

static int kill_index(const stream *s, uint32_t i)
{
    for (int k = 0; k < KILLS; k++)
        if (s->kill_at[k] == i)
            return k;
    return -1;
}

/* Sends teach i once; with a kill planned for it, kills the recognizer
 * meanwhile and starts a new one. 0 on a reply. */
static int send_teach(stream *s, uint32_t i, int attempt, hdpmsg_result_t *r)
{
    const tp_category *cat = &s->d->categories[i % 10];
    int k = attempt == 0 ? kill_index(s, i) : -1;
    shot sh = {s->p->pid, k >= 0 ? s->delay_us[k] : 0};
    pthread_t th;
    if (k >= 0 && pthread_create(&th, NULL, fire, &sh) != 0)
        return -1;
    int rc = tc_call_bow(s->c, TEACH, cat->label, &cat->views[i / 10], (int64_t)i + 1, r);
    if (k < 0)
        return rc;
    pthread_join(th, NULL);
    int status;
    waitpid(s->p->pid, &status, 0);
    rec_reaped(s->p->pid);
    s->kills++;
    if (proc_start(s->p, s->c) != 0)
        return -2;
    return rc;
}

/* Teaches view i / 10 of category i % 10 as request i + 1, for i < 200, each
 * until acknowledged (resending the same request id). */
static int teach_stream(stream *s)
{
    for (uint32_t i = 0; i < 200; i++) {
        hdpmsg_result_t r;
        int attempt = 0, rc;
        while ((rc = send_teach(s, i, attempt, &r)) == -1 && attempt < 20)
            attempt++;
        if (rc != 0) {
            snprintf(s->why, sizeof s->why, "teach %u: %s", i,
                     rc == -2 ? "recognizer did not restart" : "no acknowledgement");
            return -1;
        }
        if (r.status != HDPMSG_RESULT_T_STATUS_OK) {
            snprintf(s->why, sizeof s->why, "teach %u: %s", i, (char *)r.reason);
            return -1;
        }
        s->duplicates += r.duplicate;
        s->resent += attempt > 0;
    }
    return 0;
}

static void crash_safety_sigkill_during_200_teaches(void)
{
    static tp_owned_dataset d;
    proc p;
    tc_client c;
    uint64_t seed = getenv("HDP_TEST_SEED") ? strtoull(getenv("HDP_TEST_SEED"), NULL, 0)
                                            : (uint64_t)time(NULL);
    stream s = {&p, &c, &d, {0}, {0}, 0, 0, 0, ""};
    plan_kills(&s, seed);
    printf("# crash seed %llu (HDP_TEST_SEED repeats it): SIGKILL during teaches", (unsigned long long)seed);
    for (int k = 0; k < KILLS; k++)
        printf(" %u (+%ld us)", s.kill_at[k], s.delay_us[k]);
    printf("\n");
    CHECK(syn_make(&d, seed, 10, 20, 90, 60) == 0);
    CHECK(proc_setup(&p, 16, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    c.timeout_ms = 150;
    c.tries = 1;
    CHECK_MSG(teach_stream(&s) == 0, "%s", s.why);
    const hdpmsg_model_status_t *st;
    c.timeout_ms = 2000;
    CHECK(tc_status(&c, &st) == 0);
    CHECK_MSG(st->journal_seq == 200, "%lld changes applied", (long long)st->journal_seq);
    CHECK_MSG(rec_stop(p.pid, SIGTERM) == 0, "no clean exit on SIGTERM");
    p.pid = -1;
    ref_model got, want;
    static rec_dedup_entry entries[512];
    rec_dedup dd;
    rec_dedup_init(&dd, entries, 512);
    CHECK(load_final(&p, 200, &got, &dd) == 0);
    CHECK(ref_init(&want, &p.cfg.core) == 0);
    for (uint32_t i = 0; i < 200; i++)
        CHECK(hdp_teach(want.m, d.categories[i % 10].label, &d.categories[i % 10].views[i / 10]) ==
              HDP_OK);
    CHECK_MSG(same_model(got.m, want.m), "the recognizer's model differs from the acknowledged teaches");
    CHECK(dd.count == 200 && s.kills == KILLS);
    printf("# crash: %d kills, %d requests resent, %d acknowledged as duplicates\n", s.kills,
           s.resent, s.duplicates);
    ref_free(&got);
    ref_free(&want);
    tc_close(&c);
    proc_done(&p, 1);
    tp_free_dataset(&d);
}

/* ---- bad messages over LCM ------------------------------------------------ */

static void bad_messages_over_lcm_get_reasons_and_change_nothing(void)
{
    static tp_owned_dataset d;
    static uint8_t buf[70000];
    static hdpmsg_request_bow_t req;
    proc p;
    tc_client c;
    hdpmsg_result_t r;
    const hdpmsg_model_status_t *st;
    int passed = 0;
    CHECK(syn_make(&d, 3, 3, 5, 90, 60) == 0);
    CHECK(proc_setup(&p, 100, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    for (uint32_t k = 0; k < 3; k++)
        CHECK(tc_call_bow(&c, TEACH, d.categories[k].label, &d.categories[k].views[0], 0, &r) == 0);
    CHECK(tc_status(&c, &st) == 0);
    int64_t hash = st->model_hash, seq = st->journal_seq;
    /* wrong type: unreadable, answered with ids 0 */
    hdpmsg_status_request_t q = {0, c.client_id, 900};
    int n = hdpmsg_status_request_t_encode(buf, 0, sizeof buf, &q);
    CHECK(tc_call_raw(&c, "HDP_REQUEST_BOW", buf, (size_t)n, -1, &r) == 0);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_REJECTED && strstr((char *)r.reason, "wrong type"),
              "%s", (char *)r.reason);
    /* oversize and out of range: answered with the request's ids */
    memset(&req, 0, sizeof req);
    req.header.client_id = c.client_id;
    req.header.request_id = 901;
    req.header.op = TEACH;
    strcpy((char *)req.header.label, "syn00");
    int32_t id = 3;
    double count = 1;
    req.view = (hdpmsg_bow_t){1, &id, &count};
    n = hdpmsg_request_bow_t_encode(buf, 0, sizeof buf, &req);
    CHECK(tc_call_raw(&c, "HDP_REQUEST_BOW", buf, (size_t)n + 100, 901, &r) == 0);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_REJECTED && strstr((char *)r.reason, "oversize"));
    req.header.request_id = 902;
    id = 1000;
    n = hdpmsg_request_bow_t_encode(buf, 0, sizeof buf, &req);
    CHECK(tc_call_raw(&c, "HDP_REQUEST_BOW", buf, (size_t)n, 902, &r) == 0);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_REJECTED && r.core_status == HDP_ERR_WORD_ID);
    /* a cloud without a dictionary */
    float xyz[3] = {0.1f, 0.2f, 0.9f};
    CHECK(tc_call_cloud(&c, ASK, "", xyz, 1, NULL, 903, &r) == 0);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_UNAVAILABLE && strstr((char *)r.reason, "dictionary"));
    /* it still serves, and nothing changed */
    CHECK(tc_call_bow(&c, ASK, "", &d.categories[1].views[3], 0, &r) == 0 && r.status == 0);
    CHECK(tc_status(&c, &st) == 0 && st->model_hash == hash && st->journal_seq == seq);
    CHECK(st->rejected == 4);
    rec_stop(p.pid, SIGTERM);
    p.pid = -1;
    CHECK_MSG(file_has(p.log_path, "requests refused since the last report"), "no refusal in the log");
    passed = 1;
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&d);
}

/* ---- simulated teacher: over LCM = in process ----------------------------- */

typedef struct trace {
    uint32_t n;
    char answers[2000][HDP_LABEL_MAX];
} trace;

static void record(void *user, uint32_t iteration, const char *truth, const char *predicted)
{
    trace *t = user;
    (void)iteration;
    (void)truth;
    if (t->n < 2000)
        snprintf(t->answers[t->n++], HDP_LABEL_MAX, "%s", predicted);
}

static void simulated_teacher_over_lcm_equals_in_process(void)
{
    static tp_owned_dataset d;
    static trace local, remote;
    proc p;
    tc_client c;
    ref_model ref;
    tp_inproc ip;
    tp_learner L;
    tp_result a, b;
    const hdpmsg_model_status_t *st;
    int passed = 0;
    CHECK(syn_make(&d, 21, 12, 25, 90, 12) == 0); /* few draws: answers go wrong */
    CHECK(proc_setup(&p, 25, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(ref_init(&ref, &p.cfg.core) == 0 && tp_inproc_init(&ip, ref.m) == 0);
    ip.unknown_on = p.cfg.unknown_on; /* the recognizer's open-set answers too */
    ip.unknown_threshold = p.cfg.unknown_threshold;
    tp_inproc_learner(&ip, &L);
    CHECK(tp_run(&d.data, 99, &L, record, &local, &a) == 0 && a.stop != TP_STOP_LEARNER_ERROR);
    CHECK(proc_start(&p, &c) == 0);
    tp_remote rem = {&c, {0}};
    tp_remote_learner(&rem, &L);
    CHECK(tp_run(&d.data, 99, &L, record, &remote, &b) == 0 && b.stop != TP_STOP_LEARNER_ERROR);
    CHECK(a.stop == b.stop && a.learned == b.learned && a.iterations == b.iterations);
    CHECK(a.correct == b.correct && a.trace_hash == b.trace_hash && a.aic == b.aic);
    CHECK(local.n == remote.n && memcmp(local.answers, remote.answers, sizeof local.answers[0] * local.n) == 0);
    size_t bytes;
    uint8_t *enc = encode_model(ref.m, &bytes);
    CHECK(enc && tc_status(&c, &st) == 0);
    CHECK(st->model_bytes == (int64_t)bytes);
    CHECK((uint64_t)st->model_hash == rec_hash64(enc, bytes));
    free(enc);
    printf("# simulate: stop \"%s\", learned %u, %u iterations, gca %.3f, apa %.3f, aic %.2f\n",
           tp_stop_str(a.stop), a.learned, a.iterations, a.gca, a.apa, a.aic);
    passed = 1;
    tp_inproc_free(&ip);
    ref_free(&ref);
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&d);
}

/* ---- recovery of a damaged model directory, end to end ------------------- */

static int file_has(const char *path, const char *needle)
{
    char buf[16384];
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[n] = '\0';
    return strstr(buf, needle) != NULL;
}

static int flip_byte(const char *path, long at)
{
    FILE *f = fopen(path, "r+b");
    int c = f && fseek(f, at, SEEK_SET) == 0 ? fgetc(f) : EOF;
    int ok = c != EOF && fseek(f, at, SEEK_SET) == 0 && fputc(c ^ 0x40, f) != EOF;
    if (f)
        fclose(f);
    return ok ? 0 : -1;
}

static void restart_survives_corrupt_snapshot_and_torn_journal(void)
{
    static tp_owned_dataset d;
    proc p;
    tc_client c;
    hdpmsg_result_t r;
    const hdpmsg_model_status_t *st;
    char path[256];
    CHECK(syn_make(&d, 8, 4, 5, 90, 60) == 0);
    CHECK(proc_setup(&p, 8, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    for (uint32_t i = 0; i < 20; i++) /* snapshots at 8 and 16, changes 17..20 in the journal */
        CHECK(tc_call_bow(&c, TEACH, d.categories[i % 4].label, &d.categories[i % 4].views[i / 4],
                          (int64_t)i + 1, &r) == 0 && r.status == 0);
    rec_stop(p.pid, SIGKILL);
    p.pid = -1;
    snprintf(path, sizeof path, "%s/snap-0000000000000010.hdps", p.model_dir);
    CHECK(flip_byte(path, 1000) == 0);
    snprintf(path, sizeof path, "%s/journal-0000000000000010.hdpj", p.model_dir);
    FILE *f = fopen(path, "r");
    CHECK(f && fseek(f, 0, SEEK_END) == 0);
    long size = ftell(f);
    fclose(f);
    CHECK(truncate(path, size - 10) == 0); /* change 20 torn */
    CHECK(proc_start(&p, &c) == 0);
    CHECK(tc_status(&c, &st) == 0);
    CHECK_MSG(st->journal_seq == 19, "at change %lld", (long long)st->journal_seq);
    ref_model want;
    CHECK(ref_init(&want, &p.cfg.core) == 0);
    for (uint32_t i = 0; i < 19; i++)
        CHECK(hdp_teach(want.m, d.categories[i % 4].label, &d.categories[i % 4].views[i / 4]) == HDP_OK);
    size_t bytes;
    uint8_t *enc = encode_model(want.m, &bytes);
    CHECK(enc && (uint64_t)st->model_hash == rec_hash64(enc, bytes));
    free(enc);
    ref_free(&want);
    CHECK_MSG(file_has(p.log_path, "checksum mismatch") && file_has(p.log_path, "falling back"),
              "no snapshot fall-back in the log");
    CHECK_MSG(file_has(p.log_path, "torn record") && file_has(p.log_path, "cut to"),
              "no journal cut in the log");
    /* the cut change was lost with its record: resending it applies it */
    CHECK(tc_call_bow(&c, TEACH, d.categories[3].label, &d.categories[3].views[4], 20, &r) == 0);
    CHECK(r.status == 0 && r.duplicate == 0 && r.journal_seq == 20);
    tc_close(&c);
    proc_done(&p, 1);
    tp_free_dataset(&d);
}

static void missing_dictionary_stops_the_start_with_its_name(void)
{
    proc p;
    CHECK(proc_setup(&p, 100, "/nonexistent/dict-90.bin") == 0);
    p.pid = rec_start(p.cfg_path, p.log_path);
    int status = 0;
    CHECK(p.pid > 0 && waitpid(p.pid, &status, 0) == p.pid);
    rec_reaped(p.pid);
    p.pid = -1;
    CHECK(WIFEXITED(status) && WEXITSTATUS(status) == 1);
    CHECK_MSG(file_has(p.log_path, "cannot start: dictionary /nonexistent/dict-90.bin"),
              "log does not name the dictionary");
    proc_done(&p, 1);
}

/* ---- the command-line tool ---------------------------------------------- */

/* Runs the teacher with args; its exit status, stdout into out. */
static int teacher(const char *args, char *out, size_t bytes)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s --timeout-ms 1000 --key %s %s 2>/dev/null", TEACHER_BIN, test_key("teacher"),
             args);
    FILE *f = popen(cmd, "r");
    size_t n = f ? fread(out, 1, bytes - 1, f) : 0;
    out[n] = '\0';
    int status = f ? pclose(f) : -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static int write_view(const char *path, const hdp_bow *v)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "# a synthetic view\n");
    for (uint32_t i = 0; i < v->n; i++)
        fprintf(f, "%u:%g%c", v->ids[i], (double)v->counts[i], i % 8 == 7 ? '\n' : ' ');
    return fclose(f);
}

static int write_tsv(const char *path, const tp_owned_dataset *d)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "# hdp-bow 1\twords 90\nview_id\tclass\tinstance\tkeypoints\twords\n");
    for (uint32_t c = 0; c < d->data.n_categories; c++)
        for (uint32_t v = 0; v < d->categories[c].n_views; v++) {
            const hdp_bow *b = &d->categories[c].views[v];
            fprintf(f, "%s_%u\t%s\t%s_i\t0\t", d->categories[c].label, v, d->categories[c].label,
                    d->categories[c].label);
            for (uint32_t i = 0; i < b->n; i++)
                fprintf(f, "%s%u:%g", i ? " " : "", b->ids[i], (double)b->counts[i]);
            fprintf(f, "\n");
        }
    return fclose(f);
}

static void teacher_tool_commands(void)
{
    static tp_owned_dataset d;
    static char out[65536], local[65536];
    proc p;
    tc_client c;
    char view[160], args[512], tsv[160];
    CHECK(syn_make(&d, 13, 6, 20, 90, 15) == 0);
    CHECK(proc_setup(&p, 100, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    snprintf(view, sizeof view, "%s/view.bow", p.dir);
    CHECK(write_view(view, &d.categories[0].views[0]) == 0);
    snprintf(args, sizeof args, "teach syn00 %s", view);
    CHECK(teacher(args, out, sizeof out) == 0 && strstr(out, "ok taught syn00 change 1"));
    snprintf(args, sizeof args, "ask %s", view);
    CHECK_MSG(teacher(args, out, sizeof out) == 0 && strncmp(out, "syn00\n", 6) == 0, "%s", out);
    snprintf(args, sizeof args, "correct unicorn %s", view);
    CHECK(teacher(args, out, sizeof out) == 1);
    CHECK(teacher("status", out, sizeof out) == 0 && strstr(out, "categories 1 of 16"));
    CHECK(strstr(out, "syn00") && strstr(out, "taught 1"));
    CHECK(teacher("--lcm-url udpm://239.255.76.67:7699?ttl=0 status", out, sizeof out) == 3);
    /* simulate: over LCM (a fresh recognizer) and in process give the same run */
    rec_stop(p.pid, SIGTERM);
    tmp_remove(p.model_dir);
    CHECK(proc_start(&p, &c) == 0);
    snprintf(tsv, sizeof tsv, "%s/bow.tsv", p.dir);
    CHECK(write_tsv(tsv, &d) == 0);
    snprintf(args, sizeof args, "simulate %s --seed 4", tsv);
    CHECK(teacher(args, out, sizeof out) == 0 && strstr(out, "trace "));
    snprintf(args, sizeof args, "simulate %s --seed 4 --inproc --config %s", tsv, p.cfg_path);
    CHECK(teacher(args, local, sizeof local) == 0);
    CHECK_MSG(strcmp(out, local) == 0, "over LCM:\n%s\nin process:\n%s", out, local);
    printf("# teacher simulate: %s", strstr(out, "learned"));
    tc_close(&c);
    proc_done(&p, 1);
    tp_free_dataset(&d);
}

/* ---- authentication over LCM (robot/auth.h) --------------------------------- */

/* The model's taught views and hash, from a status. */
static int model_state(tc_client *c, int64_t *views, int64_t *hash, int64_t *refused)
{
    const hdpmsg_model_status_t *st;
    if (tc_status(c, &st) != 0)
        return -1;
    *views = 0;
    for (int i = 0; i < st->n_categories; i++)
        *views += st->categories[i].views_taught;
    *hash = st->model_hash;
    *refused = 0;
    for (int v = 1; v < 8; v++)
        *refused += st->auth_refused[v];
    return 0;
}

/* Publishes a teach of view v on HDP_REQUEST_BOW sealed by sealer (NULL:
 * unsigned) for channel with counter (0: the sealer's next), one byte
 * flipped after sealing when flip. */
static void publish_teach(tc_client *c, robot_auth *sealer, const char *channel, const hdp_bow *v, uint64_t counter,
                          int flip)
{
    static hdpmsg_request_bow_t m;
    static uint8_t buf[65536];
    memset(&m, 0, sizeof m);
    m.header.client_id = 4242;
    m.header.request_id = (int64_t)(counter % 100000) + 1;
    m.header.op = TEACH;
    memcpy(m.header.label, "forged", 6);
    static int32_t ids[HDPMSG_BOW_T_MAX_WORDS];
    static double counts[HDPMSG_BOW_T_MAX_WORDS];
    tc_bow_message(&m.view, ids, counts, v);
    int n = hdpmsg_request_bow_t_encode(buf, 0, sizeof buf - ROBOT_AUTH_TRAILER_BYTES, &m);
    size_t sealed = (size_t)n;
    if (sealer)
        sealed = counter ? robot_auth_seal_counter(&sealer->self, counter, channel, buf, sealed, sizeof buf)
                         : robot_auth_seal(sealer, channel, buf, sealed, sizeof buf);
    if (flip)
        buf[40] ^= 1;
    lcm_publish(c->lcm, "HDP_REQUEST_BOW", buf, (unsigned)sealed);
}

static void forged_and_replayed_teaches_change_nothing_even_after_a_restart(void)
{
    static tp_owned_dataset d;
    proc p;
    tc_client c, asker;
    hdpmsg_result_t r;
    robot_auth forger;
    int passed = 0;
    int64_t views, hash, refused, views2, hash2, refused2;
    CHECK(syn_make(&d, 9, 2, 3, 90, 60) == 0);
    CHECK(proc_setup(&p, 100, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(tc_open(&asker, "", 0, test_key("asker"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    const hdp_bow *v = &d.categories[0].views[0];
    CHECK(tc_call_bow(&c, TEACH, "mug", v, 0, &r) == 0 && r.status == 0);
    uint64_t taught_counter = c.auth.last_counter;
    int64_t taught_request = c.next_request - 1;
    CHECK(model_state(&c, &views, &hash, &refused) == 0 && views == 1 && refused == 0);
    /* an asker's teach is answered, forbidden */
    CHECK(tc_call_bow(&asker, TEACH, "mug", v, 0, &r) == 0);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_REJECTED && strstr((char *)r.reason, "forbidden"), "%s",
              (char *)r.reason);
    forger = c.auth; /* the teacher's id, another key */
    crypto_auth_keygen(forger.self.key);
    publish_teach(&c, NULL, "HDP_REQUEST_BOW", v, 0, 0);                   /* unsigned */
    publish_teach(&c, &forger, "HDP_REQUEST_BOW", v, 0, 0);                /* wrong key */
    publish_teach(&c, &c.auth, "HDP_REQUEST_BOW", v, taught_counter, 0);   /* replayed counter */
    publish_teach(&c, &c.auth, "HDP_REQUEST_CLOUD", v, 0, 0);              /* sealed for another channel */
    publish_teach(&c, &c.auth, "HDP_REQUEST_BOW", v, 0, 1);                /* tampered */
    CHECK(model_state(&c, &views2, &hash2, &refused2) == 0);
    CHECK_MSG(views2 == 1 && hash2 == hash && refused2 == 6, "views %lld, hash same %d, refused %lld (of 6)",
              (long long)views2, hash2 == hash, (long long)refused2);
    CHECK(rec_stop(p.pid, SIGTERM) == 0);
    p.pid = 0;
    CHECK(proc_start(&p, &c) == 0);
    publish_teach(&c, &c.auth, "HDP_REQUEST_BOW", v, taught_counter, 0);   /* replayed after the restart */
    CHECK(model_state(&c, &views2, &hash2, &refused2) == 0);
    CHECK_MSG(views2 == 1 && hash2 == hash && refused2 == 1, "after restart: views %lld, refused %lld",
              (long long)views2, (long long)refused2);
    /* a retry with a fresh counter is still answered once */
    CHECK(tc_call_bow(&c, TEACH, "mug", v, taught_request, &r) == 0 && r.status == 0 && r.duplicate == 1);
    CHECK(model_state(&c, &views2, &hash2, &refused2) == 0 && views2 == 1);
    passed = 1;
    tc_close(&asker);
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&d);
}

static int keys(const char *verb, const char *name, const char *rights)
{
    char cmd[512], dir[128];
    snprintf(dir, sizeof dir, "%s", test_key("x"));
    dir[strlen(dir) - strlen("/x.key")] = '\0';
    snprintf(cmd, sizeof cmd, "%s %s %s %s %s >/dev/null", KEYS_BIN, verb, dir, name, rights ? rights : "");
    return system(cmd) == 0 ? 0 : -1;
}

static void rotation_and_revocation_take_effect_on_sighup_and_lose_no_teach(void)
{
    static tp_owned_dataset d;
    proc p;
    tc_client c, old, fresh;
    hdpmsg_result_t r;
    int passed = 0;
    int64_t views, hash, refused;
    CHECK(syn_make(&d, 11, 2, 3, 90, 60) == 0);
    CHECK(keys("add", "tablet", "ask,teach") == 0);
    CHECK(proc_setup(&p, 100, NULL) == 0 && tc_open(&c, "", 0, test_key("teacher"), NULL) == 0);
    CHECK(proc_start(&p, &c) == 0);
    CHECK(tc_open(&old, "", 0, test_key("tablet"), NULL) == 0);
    old.tries = 1;
    old.timeout_ms = 500;
    CHECK(tc_call_bow(&old, TEACH, "mug", &d.categories[0].views[0], 0, &r) == 0 && r.status == 0);
    CHECK(keys("rotate", "tablet", NULL) == 0 && kill(p.pid, SIGHUP) == 0);
    CHECK(model_state(&c, &views, &hash, &refused) == 0); /* after the reload */
    CHECK_MSG(tc_call_bow(&old, TEACH, "mug", &d.categories[0].views[1], 0, &r) != 0, "the old key still teaches");
    CHECK(tc_open(&fresh, "", 0, test_key("tablet"), NULL) == 0);
    fresh.tries = 1;
    fresh.timeout_ms = 500;
    CHECK(tc_call_bow(&fresh, TEACH, "mug", &d.categories[0].views[2], 0, &r) == 0 && r.status == 0);
    CHECK(keys("revoke", "tablet", NULL) == 0 && kill(p.pid, SIGHUP) == 0);
    CHECK(model_state(&c, &views, &hash, &refused) == 0);
    CHECK_MSG(tc_call_bow(&fresh, TEACH, "mug", &d.categories[1].views[0], 0, &r) != 0, "a revoked key teaches");
    CHECK(model_state(&c, &views, &hash, &refused) == 0);
    CHECK_MSG(views == 2 && refused == 2, "views %lld (2 acknowledged), refused %lld", (long long)views,
              (long long)refused);
    passed = 1;
    tc_close(&fresh);
    tc_close(&old);
    tc_close(&c);
    proc_done(&p, passed);
    tp_free_dataset(&d);
}

int main(int argc, char **argv)
{
    if (netns_enter(argc, argv) != 0) {
        printf("SKIP runtime_lcm: cannot make a private network namespace (needs unshare -n)\n");
        return 0;
    }
    signal(SIGPIPE, SIG_IGN);
    RUN(restart_after_sigterm_keeps_model_and_answers);
    rec_kill_started();
    RUN(crash_safety_sigkill_during_200_teaches);
    rec_kill_started();
    RUN(bad_messages_over_lcm_get_reasons_and_change_nothing);
    rec_kill_started();
    RUN(simulated_teacher_over_lcm_equals_in_process);
    rec_kill_started();
    RUN(restart_survives_corrupt_snapshot_and_torn_journal);
    rec_kill_started();
    RUN(missing_dictionary_stops_the_start_with_its_name);
    RUN(cloud_scale_restores_a_cloud_to_the_dictionary_scale);
    rec_kill_started();
    RUN(teacher_tool_commands);
    rec_kill_started();
    RUN(recognizer_answers_unknown_over_lcm);
    rec_kill_started();
    RUN(forged_and_replayed_teaches_change_nothing_even_after_a_restart);
    rec_kill_started();
    RUN(rotation_and_revocation_take_effect_on_sighup_and_lose_no_teach);
    rec_kill_started();
    CHECK_EXIT();
}
