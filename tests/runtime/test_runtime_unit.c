/* Unit tests of the runtime, in one process without LCM: journal, dedup,
 * config, the simulated-teacher protocol, and the recognizer's message
 * handling and durability driven through its transport-free API. Views are
 * synthetic bags of words (support.h). */
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "hdp/openset.h"
#include "heapcount.h"
#include "hdpmsg_request_header_t.h"
#include "hdpmsg_status_request_t.h"
#include "journal.h"
#include "server.h"
#include "support.h"

/* An in-process caller that may teach, as the LCM layer passes one (robot/auth.h). */
static const rec_sender TEACHER = {0, 0, 1, "test"};
static tp_owned_dataset data; /* 6 categories x 12 views, V 90 */

/* ---- journal -------------------------------------------------------------- */

typedef struct collected {
    uint32_t n;
    uint64_t seqs[64];
} collected;

static rec_status collect(void *user, const rec_change *c)
{
    collected *k = user;
    k->seqs[k->n++] = c->seq;
    return REC_OK;
}

static void write_changes(const char *dir, uint32_t n, uint64_t *record_end)
{
    rec_journal *j = calloc(1, sizeof *j);
    rec_change *c = calloc(1, sizeof *c);
    int dfd = open(dir, O_RDONLY | O_DIRECTORY);
    rec_journal_open(j, dfd, "j", 0, NULL);
    for (uint32_t i = 0; i < n; i++) {
        make_change(c, REC_OP_TEACH, "syn00", &data.categories[0].views[i], 5, i + 1);
        c->seq = i + 1;
        rec_journal_append(j, c, NULL);
        record_end[i] = j->bytes;
    }
    rec_journal_close(j);
    close(dfd);
    free(j);
    free(c);
}

static rec_status scan_dir(const char *dir, collected *k, rec_journal_scan_info *info)
{
    static rec_change c;
    static uint8_t buf[REC_JOURNAL_RECORD_MAX];
    int dfd = open(dir, O_RDONLY | O_DIRECTORY);
    memset(k, 0, sizeof *k);
    rec_status st = rec_journal_scan(dfd, "j", 1, &c, buf, collect, k, info, NULL);
    close(dfd);
    return st;
}

static void journal_torn_tail_is_cut_at_the_last_whole_record(void)
{
    char dir[64], path[96];
    uint64_t end[5];
    collected k;
    rec_journal_scan_info info;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    write_changes(dir, 5, end);
    snprintf(path, sizeof path, "%s/j", dir);
    CHECK(scan_dir(dir, &k, &info) == REC_OK && k.n == 5 && info.records == 5 && info.tail[0] == '\0');
    CHECK(truncate(path, (off_t)(end[3] + 7)) == 0); /* part of the 5th record */
    CHECK(scan_dir(dir, &k, &info) == REC_OK);
    CHECK_MSG(k.n == 4 && k.seqs[3] == 4, "read %u records", k.n);
    CHECK(info.valid_bytes == end[3]);
    CHECK_MSG(strstr(info.tail, "torn") != NULL, "tail: %s", info.tail);
    tmp_remove(dir);
}

static void journal_flipped_byte_fails_the_checksum(void)
{
    char dir[64], path[96];
    uint64_t end[5];
    collected k;
    rec_journal_scan_info info;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    write_changes(dir, 5, end);
    snprintf(path, sizeof path, "%s/j", dir);
    int fd = open(path, O_RDWR);
    uint8_t b;
    off_t at = (off_t)(end[1] + 40); /* inside the 3rd record's body */
    CHECK(pread(fd, &b, 1, at) == 1);
    b ^= 0x10;
    CHECK(pwrite(fd, &b, 1, at) == 1);
    close(fd);
    CHECK(scan_dir(dir, &k, &info) == REC_OK);
    CHECK_MSG(k.n == 2 && info.valid_bytes == end[1], "read %u records", k.n);
    CHECK_MSG(strstr(info.tail, "checksum") != NULL, "tail: %s", info.tail);
    tmp_remove(dir);
}

static void dedup_remembers_the_newest_and_forgets_the_oldest(void)
{
    rec_dedup_entry store[4];
    rec_dedup d;
    rec_dedup_init(&d, store, 4);
    for (int64_t i = 1; i <= 6; i++)
        rec_dedup_add(&d, 9, i, (uint64_t)i);
    CHECK(d.count == 4);
    CHECK(rec_dedup_find(&d, 9, 1) == NULL && rec_dedup_find(&d, 9, 2) == NULL);
    CHECK(rec_dedup_find(&d, 9, 3) && rec_dedup_find(&d, 9, 6)->seq == 6);
    CHECK(rec_dedup_find(&d, 8, 6) == NULL);
    CHECK(rec_dedup_at(&d, 0)->request_id == 3 && rec_dedup_at(&d, 3)->request_id == 6);
}

/* ---- config ----------------------------------------------------------------- */

static void config_file_then_flags(void)
{
    char dir[64], path[96];
    rec_config c;
    rec_why why;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    snprintf(path, sizeof path, "%s/r.ini", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "[recognizer]\nmodel_dir = /x\nsnapshot_every = 7\n[core]\nvocab_size = 120\n"
               "max_view_words = 100\nscore = hdp_bound\nkappa = 0.75\nreplay_order = new-last\n");
    fclose(f);
    char *argv[] = {"x", "--set", "core.vocab_size=150", "--config", path, "--model-dir", "/y"};
    rec_config_default(&c);
    CHECK_MSG(rec_config_args(&c, 7, argv, 1, &why) == REC_OK, "%s", why.text);
    CHECK(c.snapshot_every == 7 && strcmp(c.model_dir, "/y") == 0);
    CHECK(c.core.vocab_size == 150 && c.core.max_view_words == 100);
    CHECK(c.core.ask.score == HDP_SCORE_HDP_BOUND && c.core.kappa == 0.75);
    CHECK(c.core.replay_order == HDP_REPLAY_NEW_LAST); /* the older spelling, '-' for '_' */
    char *core_only[] = {"x", "--core-config", path};
    rec_config_default(&c);
    CHECK_MSG(rec_config_args(&c, 3, core_only, 1, &why) == REC_OK, "%s", why.text);
    CHECK(c.core.vocab_size == 120 && c.snapshot_every == 100 && strcmp(c.model_dir, "hdp-model") == 0);
    tmp_remove(dir);
}

static void config_errors_name_the_key(void)
{
    rec_config c;
    rec_why why;
    rec_config_default(&c);
    CHECK(rec_config_set(&c, "core", "max_topicz", "3", &why) == REC_ERR_CONFIG);
    CHECK(strstr(why.text, "max_topicz") != NULL);
    CHECK(rec_config_set(&c, "core", "kappa", "fast", &why) == REC_ERR_CONFIG);
    CHECK(strstr(why.text, "kappa") != NULL);
    CHECK(rec_config_set(&c, "recognizer", "snapshot_every", "0", &why) == REC_ERR_CONFIG);
    char *argv[] = {"x", "--set", "core.kappa=2"};
    CHECK(rec_config_args(&c, 3, argv, 1, &why) == REC_ERR_CONFIG);
    CHECK_MSG(strstr(why.text, "kappa") != NULL, "%s", why.text);
    CHECK(rec_config_load(&c, "/nonexistent/r.ini", NULL, &why) == REC_ERR_CONFIG);
}

static void config_refuses_a_bad_unknown_threshold(void)
{
    rec_config c;
    rec_why why;
    rec_config_default(&c);
    CHECK(c.unknown_on && c.unknown_threshold == REC_UNKNOWN_DEFAULT);
    static const char *const bad[] = {"nan", "NaN", "inf", "-inf", "1e9", "-11", "", "two", "0.5x"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why.text[0] = '\0';
        CHECK_MSG(rec_config_set(&c, "recognizer", "unknown_threshold", bad[i], &why) == REC_ERR_CONFIG,
                  "\"%s\" accepted", bad[i]);
        CHECK_MSG(strstr(why.text, "unknown_threshold") && (strstr(why.text, "range") || strstr(why.text, "number")),
                  "\"%s\": %s", bad[i], why.text);
        CHECK(c.unknown_on && c.unknown_threshold == REC_UNKNOWN_DEFAULT); /* unchanged */
    }
    char *argv[] = {"x", "--set", "recognizer.unknown_threshold=nan"};
    CHECK(rec_config_args(&c, 3, argv, 1, &why) == REC_ERR_CONFIG && strstr(why.text, "unknown_threshold"));
    CHECK(rec_config_set(&c, "recognizer", "unknown_threshold", "2.5", &why) == REC_OK && c.unknown_threshold == 2.5);
    CHECK(rec_config_set(&c, "recognizer", "unknown_threshold", "off", &why) == REC_OK && !c.unknown_on);
}

static void config_refuses_a_bad_cloud_scale(void)
{
    rec_config c;
    rec_why why;
    rec_config_default(&c);
    CHECK(c.cloud_scale == 1.0);
    static const char *const bad[] = {"nan", "inf", "0", "-3", "0.001", "101", "", "three", "3x"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why.text[0] = '\0';
        CHECK_MSG(rec_config_set(&c, "recognizer", "cloud_scale", bad[i], &why) == REC_ERR_CONFIG,
                  "\"%s\" accepted", bad[i]);
        CHECK_MSG(strstr(why.text, "cloud_scale") != NULL, "\"%s\": %s", bad[i], why.text);
        CHECK(c.cloud_scale == 1.0); /* unchanged */
    }
    CHECK(rec_config_set(&c, "recognizer", "cloud_scale", "3", &why) == REC_OK && c.cloud_scale == 3.0);
}

static void config_refuses_a_bad_ask_ranked(void)
{
    rec_config c;
    rec_why why;
    rec_config_default(&c);
    CHECK(c.ask_ranked == REC_RANKED_MAX);
    static const char *const bad[] = {"0", "17", "-1", "", "two", "3x", "1e1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        why.text[0] = '\0';
        CHECK_MSG(rec_config_set(&c, "recognizer", "ask_ranked", bad[i], &why) == REC_ERR_CONFIG,
                  "\"%s\" accepted", bad[i]);
        CHECK_MSG(strstr(why.text, "ask_ranked") != NULL, "\"%s\": %s", bad[i], why.text);
        CHECK(c.ask_ranked == REC_RANKED_MAX); /* unchanged */
    }
    CHECK(rec_config_set(&c, "recognizer", "ask_ranked", "1", &why) == REC_OK && c.ask_ranked == 1);
    c.ask_ranked = 0;
    CHECK(rec_config_check(&c, &why) == REC_ERR_CONFIG && strstr(why.text, "ask_ranked"));
}

/* ---- protocol ------------------------------------------------------------- */

typedef struct fake {
    int mode;           /* 0 always right (echoes the truth it was told), 1 always wrong,
                           2 "unknown" (TP_UNKNOWN) on odd asks, right on even ones */
    const char *truth;  /* set by the test's view lookup */
    uint32_t teaches, corrections, asks;
} fake;

static const char *label_of(const hdp_bow *v)
{
    for (uint32_t c = 0; c < data.data.n_categories; c++) {
        const tp_category *k = &data.categories[c];
        if (v >= k->views && v < k->views + k->n_views)
            return k->label;
    }
    return "?";
}

static int fake_teach(void *u, const char *label, const hdp_bow *v)
{
    (void)label;
    (void)v;
    ((fake *)u)->teaches++;
    return 0;
}

static int fake_correct(void *u, const char *label, const hdp_bow *v)
{
    (void)label;
    (void)v;
    ((fake *)u)->corrections++;
    return 0;
}

static int fake_ask(void *u, const hdp_bow *v, char best[HDP_LABEL_MAX])
{
    fake *f = u;
    f->asks++;
    const char *answer = f->mode == 1 ? "nothing" : f->mode == 2 && f->asks % 2 == 1 ? TP_UNKNOWN : label_of(v);
    strcpy(best, answer);
    return 0;
}

static int fake_stored(void *u, double *mean)
{
    (void)u;
    *mean = 3;
    return 0;
}

static void protocol_perfect_learner_learns_every_category(void)
{
    fake f = {0, NULL, 0, 0, 0};
    tp_learner L = {&f, fake_teach, fake_correct, fake_ask, fake_stored};
    tp_result r;
    uint32_t C = data.data.n_categories;
    CHECK(tp_run(&data.data, 3, &L, NULL, NULL, &r) == 0);
    CHECK(r.stop == TP_STOP_LACK_OF_DATA && r.learned == C);
    /* n questions after the n-th category (window all right): 1 + 2 + ... + C */
    CHECK_MSG(r.iterations == C * (C + 1) / 2, "%u iterations", r.iterations);
    CHECK(f.teaches == TP_TEACH_VIEWS * C && f.corrections == 0 && r.gca == 1.0 && r.apa == 1.0);
}

static void protocol_hopeless_learner_reaches_the_breakpoint(void)
{
    fake f = {1, NULL, 0, 0, 0};
    tp_learner L = {&f, fake_teach, fake_correct, fake_ask, fake_stored};
    tp_result r;
    tp_owned_dataset big;
    CHECK(syn_make(&big, 5, 2, 200, 90, 30) == 0);
    CHECK(tp_run(&big.data, 3, &L, NULL, NULL, &r) == 0);
    CHECK(r.stop == TP_STOP_BREAKPOINT && r.learned == 1);
    CHECK_MSG(r.iterations == TP_WINDOW_FACTOR + TP_BREAKPOINT, "%u iterations", r.iterations);
    CHECK(f.corrections == r.iterations && r.correct == 0);
    tp_free_dataset(&big);
}

static void protocol_unknown_answer_is_a_corrected_miss(void)
{
    fake f = {2, NULL, 0, 0, 0};
    tp_learner L = {&f, fake_teach, fake_correct, fake_ask, fake_stored};
    tp_result r;
    CHECK(tp_run(&data.data, 3, &L, NULL, NULL, &r) == 0);
    /* half right: the window never exceeds 0.67, so the first category stays
     * until its 12 - 3 unseen views are asked */
    CHECK_MSG(r.stop == TP_STOP_VIEWS_EXHAUSTED && r.learned == 1, "stop %d learned %u", r.stop, r.learned);
    CHECK_MSG(r.iterations == 9 && r.unknown == 5, "%u iterations, %u unknown", r.iterations, r.unknown);
    CHECK(r.correct == r.iterations - r.unknown && f.corrections == r.unknown);
    CHECK(fabs(r.gca - 4.0 / 9) < 1e-12 && fabs(r.apa - r.gca) < 1e-12);
}

static void protocol_same_seed_same_run(void)
{
    fake f = {0, NULL, 0, 0, 0};
    tp_learner L = {&f, fake_teach, fake_correct, fake_ask, fake_stored};
    tp_result a, b, c;
    CHECK(tp_run(&data.data, 11, &L, NULL, NULL, &a) == 0);
    CHECK(tp_run(&data.data, 11, &L, NULL, NULL, &b) == 0);
    CHECK(tp_run(&data.data, 12, &L, NULL, NULL, &c) == 0);
    CHECK(a.trace_hash == b.trace_hash && a.iterations == b.iterations);
    CHECK(a.trace_hash != c.trace_hash);
}

static void bow_tsv_groups_views_by_class(void)
{
    char dir[64], path[96], err[128];
    tp_owned_dataset d;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    snprintf(path, sizeof path, "%s/b.tsv", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "# hdp-bow 1\twords 90\nview_id\tclass\tinstance\tkeypoints\twords\n"
               "v1\tcup\tc1\t3\t1:2 5:1\nv2\tbowl\tb1\t2\t7:2\nv3\tcup\tc2\t4\t1:1 2:3\n");
    fclose(f);
    CHECK_MSG(tp_read_dataset(path, &d, err, sizeof err) == 0, "%s", err);
    CHECK(d.data.n_categories == 2 && strcmp(d.categories[0].label, "cup") == 0);
    CHECK(d.categories[0].n_views == 2 && d.categories[1].n_views == 1);
    CHECK(d.categories[0].views[1].n == 2 && d.categories[0].views[1].ids[1] == 2);
    CHECK(d.categories[0].views[1].counts[1] == 3);
    tp_free_dataset(&d);
    CHECK(tp_parse_words("1:2 x:3", NULL, NULL, 0, &d.data.n_categories, err, sizeof err) != 0);
    tmp_remove(dir);
}

/* ---- recognizer (transport-free) ----------------------------------------- */

static rec_server srv;
static char logged[4096];

static void capture(void *user, const char *msg)
{
    (void)user;
    strncat(logged, msg, sizeof logged - strlen(logged) - 2);
    strcat(logged, "\n");
}

static int open_server(const char *dir, uint32_t snapshot_every)
{
    rec_config cfg;
    rec_why why;
    test_config(&cfg, dir, snapshot_every);
    logged[0] = '\0';
    if (rec_server_open(&srv, &cfg, capture, NULL, &why) != REC_OK) {
        printf("# open: %s\n", why.text);
        return -1;
    }
    return 0;
}

static uint8_t msg_buf[65536];
static hdpmsg_request_bow_t req;
static int32_t req_ids[5000]; /* room for an oversize view.n */
static double req_counts[5000];

static size_t encode_request(int8_t op, const char *label, const hdp_bow *v, int64_t request_id)
{
    memset(&req, 0, sizeof req);
    req.header.client_id = 42;
    req.header.request_id = request_id;
    req.header.op = op;
    strncpy((char *)req.header.label, label, HDP_LABEL_MAX - 1);
    tc_bow_message(&req.view, req_ids, req_counts, v);
    return (size_t)hdpmsg_request_bow_t_encode(msg_buf, 0, sizeof msg_buf, &req);
}

static size_t reencode(void)
{
    return (size_t)hdpmsg_request_bow_t_encode(msg_buf, 0, sizeof msg_buf, &req);
}

static hdpmsg_result_t send_bytes(size_t n)
{
    hdpmsg_result_t r;
    rec_server_handle_bow(&srv, msg_buf, n, &TEACHER, rec_now_ns(), &r);
    return r;
}

static hdpmsg_result_t send(int8_t op, const char *label, const hdp_bow *v, int64_t request_id)
{
    return send_bytes(encode_request(op, label, v, request_id));
}

/* Teaches views 0..k-1 of categories 0..cats-1, request ids from 1. */
static int teach_some(uint32_t cats, uint32_t k, ref_model *ref)
{
    int64_t id = 1;
    for (uint32_t v = 0; v < k; v++)
        for (uint32_t c = 0; c < cats; c++) {
            const tp_category *cat = &data.categories[c];
            hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, cat->label, &cat->views[v], id++);
            if (r.status != HDPMSG_RESULT_T_STATUS_OK)
                return -1;
            if (ref && hdp_teach(ref->m, cat->label, &cat->views[v]) != HDP_OK)
                return -1;
        }
    return 0;
}

static void server_teaches_asks_and_corrects(void)
{
    char dir[64];
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 100) == 0);
    const tp_category *a = &data.categories[0], *b = &data.categories[1];
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &a->views[0], 1);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_FAILED && r.core_status == HDP_ERR_NO_CATEGORIES,
              "ask before teach: %d %s", r.status, (char *)r.reason);
    CHECK(teach_some(2, 3, NULL) == 0);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &b->views[5], 50);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_OK, "%s", (char *)r.reason);
    CHECK(r.client_id == 42 && r.request_id == 50 && r.n_ranked == 2 && r.n_categories == 2);
    CHECK(strcmp((char *)r.label, (char *)r.ranked_labels[0]) == 0 && r.scores[0] >= r.scores[1]);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_CORRECT, "syn01", &b->views[6], 51);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK && r.journal_seq == 7);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_CORRECT, "unicorn", &b->views[7], 52);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_FAILED && r.core_status == HDP_ERR_UNKNOWN_LABEL,
              "%d", r.status);
    CHECK(strcmp((char *)r.reason, hdp_status_str(HDP_ERR_UNKNOWN_LABEL)) == 0);
    rec_server_close(&srv);
    tmp_remove(dir);
}

/* A view of up to 8 words that no view of categories 0..cats-1 (views
 * 0..k-1) holds, 20 counts each: far from every category. */
static hdp_bow far_view(uint32_t cats, uint32_t k, uint32_t *ids, hdp_real *counts)
{
    uint8_t used[90] = {0};
    for (uint32_t c = 0; c < cats; c++)
        for (uint32_t v = 0; v < k; v++)
            for (uint32_t i = 0; i < data.categories[c].views[v].n; i++)
                used[data.categories[c].views[v].ids[i]] = 1;
    uint32_t n = 0;
    for (uint32_t w = 0; w < 90 && n < 8; w++)
        if (!used[w]) {
            ids[n] = w;
            counts[n++] = 20;
        }
    return (hdp_bow){ids, counts, n};
}

static void server_answers_unknown_far_from_every_category(void)
{
    char dir[64];
    uint32_t ids[8];
    hdp_real counts[8];
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 100) == 0);
    CHECK(teach_some(2, 3, NULL) == 0);
    const hdp_bow far = far_view(2, 3, ids, counts);
    CHECK_MSG(far.n >= 3, "only %u words unused", far.n);
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &far, 60);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_OK && r.unknown == 1, "far view: status %d unknown %d score %g: %s",
              r.status, r.unknown, r.unknown_score, (char *)r.reason);
    CHECK(r.unknown_score > r.unknown_threshold && r.unknown_threshold == REC_UNKNOWN_DEFAULT);
    CHECK(r.n_ranked == 2 && strcmp((char *)r.label, (char *)r.ranked_labels[0]) == 0); /* the guess stays */
    CHECK_MSG(strstr((char *)r.reason, "unknown") != NULL, "%s", (char *)r.reason);
    const double far_score = r.unknown_score;
    r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &data.categories[1].views[2], 61); /* taught */
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_OK && r.unknown == 0 && strcmp((char *)r.label, "syn01") == 0,
              "taught view: unknown %d score %g label %s", r.unknown, r.unknown_score, (char *)r.label);
    CHECK(r.unknown_score <= r.unknown_threshold && strcmp((char *)r.reason, "ok") == 0);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn00", &data.categories[0].views[4], 62);
    CHECK(r.unknown == 0 && r.unknown_score == 0); /* only asks carry it */
    rec_server_close(&srv);
    /* the threshold off: the same far view is named, with the same score */
    rec_config cfg;
    rec_why why;
    test_config(&cfg, dir, 100);
    cfg.unknown_on = 0;
    CHECK_MSG(rec_server_open(&srv, &cfg, capture, NULL, &why) == REC_OK, "%s", why.text);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn00", &data.categories[0].views[5], 63);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &far, 64);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK && r.unknown == 0 && isnan(r.unknown_threshold));
    CHECK(r.unknown_score > 1.0 && far_score > 1.0);
    rec_server_close(&srv);
    tmp_remove(dir);
}

/* With recognizer.ask_ranked N an ask answers the first N entries of the
 * exhaustive ask of the same model, to the bit, and the same unknown score;
 * the same confidence from N = 2, none (NaN: no runner-up) at N = 1. */
static void server_ask_ranked_answers_the_exhaustive_top_n(void)
{
    static const uint32_t tops[] = {1, 2, 5};
    for (size_t t = 0; t < sizeof tops / sizeof tops[0]; t++) {
        char dir[64];
        rec_config cfg;
        rec_why why;
        ref_model ref;
        CHECK(tmp_dir(dir, sizeof dir) == 0);
        test_config(&cfg, dir, 100);
        cfg.ask_ranked = tops[t];
        CHECK(ref_init(&ref, &cfg.core) == 0);
        CHECK_MSG(rec_server_open(&srv, &cfg, capture, NULL, &why) == REC_OK, "%s", why.text);
        CHECK(teach_some(6, 3, &ref) == 0);
        int same = 1, asked = 0;
        for (uint32_t c = 0; c < 6; c++)
            for (uint32_t v = 3; v < 12; v++) {
                const hdp_bow *view = &data.categories[c].views[v];
                uint32_t ranked[16];
                hdp_real scores[16], u = 0;
                hdp_answer a = {ranked, scores, 16, 0, 0}; /* 16 > 6 categories: exhaustive */
                hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", view, 100 + asked++);
                CHECK(hdp_ask(ref.m, view, &a) == HDP_OK && a.n == 6);
                CHECK(hdp_unknown_score(ref.m, a.best, scores[0], &u) == HDP_OK);
                hdp_open_answer o;
                CHECK(hdp_open_set(ref.m, &a, &o) == HDP_OK);
                same &= r.status == HDPMSG_RESULT_T_STATUS_OK && r.n_ranked == (int32_t)tops[t] &&
                        r.unknown_score == (double)u &&
                        (tops[t] == 1 ? isnan(r.confidence) : r.confidence == (double)o.confidence);
                for (uint32_t i = 0; same && i < tops[t]; i++) {
                    hdp_category_info info;
                    hdp_category(ref.m, ranked[i], &info);
                    same &= strcmp((char *)r.ranked_labels[i], info.label) == 0 &&
                            r.scores[i] == (double)scores[i];
                }
            }
        CHECK_MSG(same, "ask_ranked %u: an answer differs from the exhaustive ask's first entries", tops[t]);
        rec_server_close(&srv);
        ref_free(&ref);
        tmp_remove(dir);
    }
}

/* One malformed message: its result must be an error with a reason and the
 * model must not change. */
static int bad_is_refused(size_t n, const char *want_reason, int8_t want_status)
{
    size_t before_n, after_n;
    uint8_t *before = encode_model(srv.model, &before_n);
    uint64_t seq = srv.state.seq;
    hdpmsg_result_t r = send_bytes(n);
    uint8_t *after = encode_model(srv.model, &after_n);
    int same = before && after && before_n == after_n && memcmp(before, after, before_n) == 0;
    free(before);
    free(after);
    if (r.status != want_status || !strstr((char *)r.reason, want_reason) || !same ||
        srv.state.seq != seq) {
        printf("# wanted status %d \"%s\", got %d \"%s\"; model %s\n", want_status, want_reason,
               r.status, (char *)r.reason, same ? "same" : "changed");
        return 0;
    }
    return 1;
}

static void server_refuses_bad_messages_and_keeps_its_model(void)
{
    char dir[64];
    const int8_t REJ = HDPMSG_RESULT_T_STATUS_REJECTED, TEACH = HDPMSG_REQUEST_HEADER_T_OP_TEACH;
    const hdp_bow *v = &data.categories[0].views[9];
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 100) == 0);
    CHECK(teach_some(3, 3, NULL) == 0);
    size_t n = encode_request(TEACH, "syn00", v, 100);
    CHECK(bad_is_refused(n - 9, "truncated", REJ));
    CHECK(send_bytes(n - 9).request_id == 100); /* ids read from the header anyway */
    CHECK(bad_is_refused(n + 64, "oversize", REJ));
    CHECK(bad_is_refused(3, "malformed", REJ));
    memset(msg_buf, 0xa5, 4000);
    CHECK(bad_is_refused(4000, "unknown type", REJ));
    hdpmsg_status_request_t q = {1, 2, 3};
    size_t qn = (size_t)hdpmsg_status_request_t_encode(msg_buf, 0, sizeof msg_buf, &q);
    CHECK(bad_is_refused(qn, "hdpmsg_status_request_t", REJ));
    encode_request(9, "syn00", v, 101);
    CHECK(bad_is_refused(reencode(), "op 9", REJ));
    encode_request(TEACH, "syn00", v, 102);
    req.view.n = 0;
    CHECK(bad_is_refused(reencode(), "view.n = 0", REJ));
    req.view.n = 5000;
    CHECK(bad_is_refused(reencode(), "view.n = 5000", REJ));
    encode_request(TEACH, "syn00", v, 103);
    req.view.ids[2] = -4;
    CHECK(bad_is_refused(reencode(), "negative", REJ));
    req.view.ids[2] = 90; /* V = 90 */
    CHECK(bad_is_refused(reencode(), hdp_status_str(HDP_ERR_WORD_ID), REJ));
    encode_request(TEACH, "syn00", v, 104);
    req.view.counts[1] = NAN;
    CHECK(bad_is_refused(reencode(), hdp_status_str(HDP_ERR_COUNT), REJ));
    encode_request(TEACH, "syn00", v, 105);
    memset(req.header.label, 'x', HDP_LABEL_MAX);
    CHECK(bad_is_refused(reencode(), "NUL-terminated", REJ));
    encode_request(TEACH, "", v, 106);
    CHECK(bad_is_refused(reencode(), hdp_status_str(HDP_ERR_LABEL_EMPTY), REJ));
    encode_request(TEACH, "syn00", v, 107);
    req.header.client_id = 0;
    CHECK(bad_is_refused(reencode(), "client_id 0", REJ));
    /* and it goes on serving */
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", v, 108);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK && r.n_ranked == 3);
    CHECK(srv.rejected == 15 && srv.requests == 9 + 15 + 1);
    rec_server_close(&srv);
    tmp_remove(dir);
}

static void server_retried_teach_is_acknowledged_once_applied(void)
{
    char dir[64];
    const hdp_bow *v = &data.categories[2].views[0];
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 100) == 0);
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn02", v, 77);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK && r.duplicate == 0 && r.journal_seq == 1);
    size_t n1;
    uint8_t *once = encode_model(srv.model, &n1);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn02", v, 77);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_OK && r.duplicate == 1 && r.journal_seq == 1);
    size_t n2;
    uint8_t *twice = encode_model(srv.model, &n2);
    CHECK(once && twice && n1 == n2 && memcmp(once, twice, n1) == 0 && srv.state.seq == 1);
    free(once);
    free(twice);
    rec_server_close(&srv);
    tmp_remove(dir);
}

static void server_full_table_and_missing_dictionary_are_clear_errors(void)
{
    char dir[64];
    rec_config cfg;
    rec_why why;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    test_config(&cfg, dir, 100);
    cfg.core.max_categories = 2;
    CHECK(rec_server_open(&srv, &cfg, capture, NULL, &why) == REC_OK);
    CHECK(teach_some(2, 1, NULL) == 0);
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn02", &data.categories[2].views[0], 9);
    CHECK(r.status == HDPMSG_RESULT_T_STATUS_FAILED && r.core_status == HDP_ERR_TABLE_FULL);
    CHECK(strcmp((char *)r.reason, hdp_status_str(HDP_ERR_TABLE_FULL)) == 0);
    rec_server_close(&srv);
    test_config(&cfg, dir, 100);
    strcpy(cfg.dictionary, "/nonexistent/dict-90.bin");
    CHECK(rec_server_open(&srv, &cfg, capture, NULL, &why) == REC_ERR_FEATURES);
    CHECK_MSG(strstr(why.text, "/nonexistent/dict-90.bin") != NULL, "%s", why.text);
    tmp_remove(dir);
}

static void server_restart_replays_journal_and_snapshots(void)
{
    char dir[64];
    ref_model ref;
    rec_config cfg;
    test_config(&cfg, "", 100);
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(ref_init(&ref, &cfg.core) == 0);
    CHECK(open_server(dir, 4) == 0); /* snapshots every 4 changes: 3 of them, then 2 in the journal */
    CHECK(teach_some(2, 7, &ref) == 0);
    CHECK(srv.store.snapshot_seq == 12);
    rec_server_close(&srv); /* like a crash: no snapshot at exit */
    CHECK(open_server(dir, 4) == 0);
    CHECK(srv.state.seq == 14 && same_model(srv.model, ref.m));
    CHECK_MSG(strstr(logged, "replayed 2") != NULL, "log: %s", logged);
    /* the dedup table survived too: a retry of request 1 is not applied again */
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "syn00", &data.categories[0].views[0], 1);
    CHECK(r.duplicate == 1 && srv.state.seq == 14);
    rec_server_close(&srv);
    ref_free(&ref);
    tmp_remove(dir);
}

static void server_cuts_a_torn_journal_tail(void)
{
    char dir[64], path[128];
    ref_model ref;
    rec_config cfg;
    test_config(&cfg, "", 100);
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(ref_init(&ref, &cfg.core) == 0);
    CHECK(open_server(dir, 100) == 0);
    CHECK(teach_some(2, 2, &ref) == 0);
    const tp_category *c = &data.categories[0];
    CHECK(send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, c->label, &c->views[5], 99).status == 0);
    uint64_t whole = srv.store.journal.bytes;
    rec_server_close(&srv);
    snprintf(path, sizeof path, "%s/journal-0000000000000000.hdpj", dir);
    struct stat sb;
    CHECK(stat(path, &sb) == 0 && (uint64_t)sb.st_size == whole);
    CHECK(truncate(path, sb.st_size - 30) == 0); /* the last record torn by a crash */
    CHECK(open_server(dir, 100) == 0);
    CHECK_MSG(srv.state.seq == 4 && same_model(srv.model, ref.m), "seq %llu",
              (unsigned long long)srv.state.seq);
    CHECK_MSG(strstr(logged, "torn record") && strstr(logged, "cut"), "log: %s", logged);
    rec_server_close(&srv);
    ref_free(&ref);
    tmp_remove(dir);
}

static void server_falls_back_from_a_corrupt_snapshot(void)
{
    char dir[64], path[128];
    ref_model ref;
    rec_config cfg;
    test_config(&cfg, "", 100);
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(ref_init(&ref, &cfg.core) == 0);
    CHECK(open_server(dir, 3) == 0); /* snapshots at 3, 6, 9; 10 in the journal */
    CHECK(teach_some(2, 5, &ref) == 0);
    rec_server_close(&srv);
    snprintf(path, sizeof path, "%s/snap-0000000000000009.hdps", dir);
    int fd = open(path, O_RDWR);
    CHECK(fd >= 0);
    uint8_t b;
    CHECK(pread(fd, &b, 1, 200) == 1);
    b ^= 0x01;
    CHECK(pwrite(fd, &b, 1, 200) == 1);
    close(fd);
    CHECK(open_server(dir, 3) == 0);
    CHECK_MSG(srv.state.seq == 10 && same_model(srv.model, ref.m), "seq %llu",
              (unsigned long long)srv.state.seq);
    CHECK_MSG(strstr(logged, "checksum mismatch") && strstr(logged, "loaded snap-0000000000000006"),
              "log: %s", logged);
    strcat(path, ".corrupt");
    CHECK(access(path, F_OK) == 0);
    rec_server_close(&srv);
    ref_free(&ref);
    tmp_remove(dir);
}

static void server_serves_bags_of_words_without_allocating(void)
{
    char dir[64];
    const tp_category *c = &data.categories[3];
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 1000) == 0);
    CHECK(teach_some(3, 2, NULL) == 0);
    size_t teach_n = encode_request(HDPMSG_REQUEST_HEADER_T_OP_TEACH, c->label, &c->views[0], 500);
    static uint8_t teach_msg[65536];
    memcpy(teach_msg, msg_buf, teach_n);
    hdpmsg_result_t r[5];
    heapcount_calls = 0;
    heapcount_on = 1;
    rec_server_handle_bow(&srv, teach_msg, teach_n, &TEACHER, rec_now_ns(), &r[0]);       /* new category */
    rec_server_handle_bow(&srv, teach_msg, teach_n, &TEACHER, rec_now_ns(), &r[1]);       /* its retry */
    rec_server_handle_bow(&srv, teach_msg, teach_n - 5, &TEACHER, rec_now_ns(), &r[2]);   /* truncated */
    size_t ask_n = encode_request(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &c->views[4], 501);
    rec_server_handle_bow(&srv, msg_buf, ask_n, &TEACHER, rec_now_ns(), &r[3]);
    size_t fix_n = encode_request(HDPMSG_REQUEST_HEADER_T_OP_CORRECT, c->label, &c->views[5], 502);
    rec_server_handle_bow(&srv, msg_buf, fix_n, &TEACHER, rec_now_ns(), &r[4]);
    heapcount_on = 0;
    CHECK_MSG(heapcount_calls == 0, "%lu allocations while serving", heapcount_calls);
    CHECK(r[0].status == 0 && r[1].duplicate == 1 && r[2].status == HDPMSG_RESULT_T_STATUS_REJECTED);
    CHECK(r[3].status == 0 && r[4].status == 0 && srv.state.seq == 8);
    rec_server_close(&srv);
    tmp_remove(dir);
}

static void server_journal_write_failure_is_not_acknowledged(void)
{
    char dir[64];
    const tp_category *c = &data.categories[1];
    struct rlimit old, small;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 1000) == 0);
    CHECK(teach_some(2, 2, NULL) == 0);
    size_t before_n;
    uint8_t *before = encode_model(srv.model, &before_n);
    CHECK(getrlimit(RLIMIT_FSIZE, &old) == 0);
    small = old;
    small.rlim_cur = (rlim_t)srv.store.journal.bytes + 100; /* the next record does not fit */
    signal(SIGXFSZ, SIG_IGN);
    CHECK(setrlimit(RLIMIT_FSIZE, &small) == 0);
    hdpmsg_result_t r = send(HDPMSG_REQUEST_HEADER_T_OP_TEACH, c->label, &c->views[7], 300);
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, SIG_DFL);
    CHECK_MSG(r.status == HDPMSG_RESULT_T_STATUS_UNAVAILABLE && strstr((char *)r.reason, "journal"),
              "%d %s", r.status, (char *)r.reason);
    size_t after_n;
    uint8_t *after = encode_model(srv.model, &after_n);
    CHECK(before && after && before_n == after_n && memcmp(before, after, before_n) == 0);
    CHECK(srv.state.seq == 4);
    free(before);
    free(after);
    r = send(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", &c->views[7], 301); /* still answers */
    CHECK(r.status == 0 && r.n_categories == 2);
    rec_server_close(&srv);
    tmp_remove(dir);
}

static void server_refuses_a_snapshot_of_another_configuration(void)
{
    char dir[64], path[128];
    rec_config cfg;
    rec_why why;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 2) == 0);
    CHECK(teach_some(2, 2, NULL) == 0); /* snapshots at 2 and 4 */
    rec_server_close(&srv);
    test_config(&cfg, dir, 2);
    cfg.core.max_topics = 30;
    CHECK(rec_server_open(&srv, &cfg, capture, NULL, &why) == REC_ERR_CONFIG);
    CHECK_MSG(strstr(why.text, "snap-0000000000000004") && strstr(why.text, "configuration"), "%s",
              why.text);
    snprintf(path, sizeof path, "%s/snap-0000000000000004.hdps", dir);
    CHECK(access(path, F_OK) == 0); /* kept as it was */
    CHECK(open_server(dir, 2) == 0 && srv.state.seq == 4);
    rec_server_close(&srv);
    tmp_remove(dir);
}

static void server_refuses_a_model_directory_in_use(void)
{
    static rec_server other;
    char dir[64];
    rec_config cfg;
    rec_why why;
    CHECK(tmp_dir(dir, sizeof dir) == 0);
    CHECK(open_server(dir, 100) == 0);
    test_config(&cfg, dir, 100);
    CHECK(rec_server_open(&other, &cfg, capture, NULL, &why) == REC_ERR_IO);
    CHECK_MSG(strstr(why.text, "in use"), "%s", why.text);
    rec_server_close(&srv);
    CHECK(rec_server_open(&other, &cfg, capture, NULL, &why) == REC_OK); /* free again */
    rec_server_close(&other);
    tmp_remove(dir);
}

int main(void)
{
    if (syn_make(&data, 1, 6, 12, 90, 60) != 0)
        return 1;
    RUN(journal_torn_tail_is_cut_at_the_last_whole_record);
    RUN(journal_flipped_byte_fails_the_checksum);
    RUN(dedup_remembers_the_newest_and_forgets_the_oldest);
    RUN(config_file_then_flags);
    RUN(config_errors_name_the_key);
    RUN(config_refuses_a_bad_unknown_threshold);
    RUN(config_refuses_a_bad_cloud_scale);
    RUN(config_refuses_a_bad_ask_ranked);
    RUN(protocol_perfect_learner_learns_every_category);
    RUN(protocol_hopeless_learner_reaches_the_breakpoint);
    RUN(protocol_unknown_answer_is_a_corrected_miss);
    RUN(protocol_same_seed_same_run);
    RUN(bow_tsv_groups_views_by_class);
    RUN(server_teaches_asks_and_corrects);
    RUN(server_answers_unknown_far_from_every_category);
    RUN(server_ask_ranked_answers_the_exhaustive_top_n);
    RUN(server_refuses_bad_messages_and_keeps_its_model);
    RUN(server_retried_teach_is_acknowledged_once_applied);
    RUN(server_full_table_and_missing_dictionary_are_clear_errors);
    RUN(server_restart_replays_journal_and_snapshots);
    RUN(server_cuts_a_torn_journal_tail);
    RUN(server_falls_back_from_a_corrupt_snapshot);
    RUN(server_refuses_a_snapshot_of_another_configuration);
    RUN(server_refuses_a_model_directory_in_use);
    RUN(server_serves_bags_of_words_without_allocating);
    RUN(server_journal_write_failure_is_not_acknowledged);
    tp_free_dataset(&data);
    CHECK_EXIT();
}
