/* What one ask costs the recognizer, part by part (issue 29): the runtime
 * bench's model (51 synthetic categories, 3 views each, V 90, K 100, T 10)
 * in this process, without LCM, each part timed on this thread's CPU clock
 * over the bench's 2000 asks:
 *   handle      rec_server_handle_bow at recognizer.ask_ranked 1 and 16: all
 *               the recognizer does between verifying and publishing
 *   core ask    hdp_ask for the top 1, 2 and 16, and every category
 *   unknown     hdp_unknown_score of the best, with 3 stored views a category,
 *               after the bench's 300 further teaches, and with every
 *               category's ring of stored views full (50, a model of its own)
 *   seal/verify the envelope of one 12 kB request (robot/auth.h)
 *   decode      the request's generated decoder
 * Prints medians and p99s in microseconds; writes no figure of the budget
 * table (runtime_bench does). docs/runtime.md, "What an ask costs". */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdp/openset.h"
#include "hdpmsg_channels.h"
#include "hdpmsg_request_header_t.h"
#include "robot/auth.h"
#include "server.h"
#include "support.h"

#define CATEGORIES 51
#define ASKS 2000
#define MORE_TEACHES 300
#define RING 50 /* hdp_config_default's max_stored_views */

static double cpu_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void report(const char *what, double *us, int n)
{
    qsort(us, (size_t)n, sizeof *us, cmp_double);
    printf("  %-44s p50 %7.1f us  p99 %7.1f us\n", what, us[n / 2], us[(int)(0.99 * (n - 1) + 0.5)]);
}

static rec_server servers[2]; /* ask_ranked 1 and 16 */
static hdpmsg_request_bow_t req;
static uint8_t buf[65536];
static const rec_sender TEACHER = {0, 0, 1, "bench"};

/* The view as a request of op, encoded into buf; its size. */
static size_t encode(int8_t op, const char *label, const hdp_bow *v, int64_t request_id)
{
    memset(&req, 0, sizeof req);
    req.header.client_id = 9;
    req.header.request_id = request_id;
    req.header.op = op;
    snprintf((char *)req.header.label, sizeof req.header.label, "%s", label);
    static int32_t ids[HDPMSG_BOW_T_MAX_WORDS];
    static double counts[HDPMSG_BOW_T_MAX_WORDS];
    tc_bow_message(&req.view, ids, counts, v);
    return (size_t)hdpmsg_request_bow_t_encode(buf, 0, (int)(sizeof buf - ROBOT_AUTH_TRAILER_BYTES), &req);
}

/* Teaches view v of each category (views [from, to)) to both servers. */
static int teach(const tp_owned_dataset *d, int from, int to, int64_t *id)
{
    for (int i = from; i < to; i++) {
        const tp_category *cat = &d->categories[i % CATEGORIES];
        int j = i - 3 * CATEGORIES; /* the bench's teach phase: views 3.. round robin */
        const hdp_bow *v = &cat->views[j < 0 ? i / CATEGORIES : 3 + (j / CATEGORIES) % 9];
        size_t n = encode(HDPMSG_REQUEST_HEADER_T_OP_TEACH, cat->label, v, (*id)++);
        for (int s = 0; s < 2; s++) {
            hdpmsg_result_t r;
            rec_server_handle_bow(&servers[s], buf, n, &TEACHER, rec_now_ns(), &r);
            if (r.status != HDPMSG_RESULT_T_STATUS_OK)
                return -1;
        }
    }
    return 0;
}

static const hdp_bow *ask_view(const tp_owned_dataset *d, int i)
{
    const tp_category *cat = &d->categories[i % CATEGORIES];
    return &cat->views[3 + (i / CATEGORIES) % (cat->n_views - 3)];
}

static void time_core(rec_server *s, const tp_owned_dataset *d, uint32_t top, const char *what)
{
    static double us[ASKS];
    uint32_t ranked[64];
    hdp_real scores[64];
    for (int i = 0; i < ASKS; i++) {
        hdp_answer a = {ranked, scores, top, 0, 0};
        double t0 = cpu_us();
        hdp_ask(s->model, ask_view(d, i), &a);
        us[i] = cpu_us() - t0;
    }
    report(what, us, ASKS);
}

static void time_unknown(rec_server *s, const tp_owned_dataset *d, const char *what)
{
    static double us[ASKS];
    uint32_t ranked[1];
    hdp_real scores[1], u;
    for (int i = 0; i < ASKS; i++) {
        hdp_answer a = {ranked, scores, 1, 0, 0};
        hdp_ask(s->model, ask_view(d, i), &a);
        double t0 = cpu_us();
        hdp_unknown_score(s->model, a.best, scores[0], &u);
        us[i] = cpu_us() - t0;
    }
    report(what, us, ASKS);
}

static void time_handle(rec_server *s, const tp_owned_dataset *d, int64_t *id, const char *what)
{
    static double us[ASKS];
    for (int i = 0; i < ASKS; i++) {
        hdpmsg_result_t r;
        size_t n = encode(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", ask_view(d, i), (*id)++);
        double t0 = cpu_us();
        rec_server_handle_bow(s, buf, n, &TEACHER, rec_now_ns(), &r);
        us[i] = cpu_us() - t0;
    }
    report(what, us, ASKS);
}

/* Seal (teacher) and verify (recognizer) of one request; decode. */
static int time_envelope(const tp_owned_dataset *d)
{
    static robot_auth teacher, recognizer;
    static double seal_us[ASKS], verify_us[ASKS], decode_us[ASKS];
    robot_auth_why why;
    if (robot_auth_start(&teacher, test_key("teacher"), NULL, &why) != ROBOT_AUTH_E_OK ||
        robot_auth_start(&recognizer, test_key("recognizer"), NULL, &why) != ROBOT_AUTH_E_OK) {
        printf("ask_cost: %s\n", why.text);
        return -1;
    }
    const uint32_t need = robot_auth_channel_rights(HDPMSG_CH_REQUEST_BOW);
    for (int i = 0; i < ASKS; i++) {
        size_t n = encode(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", ask_view(d, i), i + 1), bytes;
        robot_auth_sender from;
        double t0 = cpu_us();
        size_t sealed = robot_auth_seal(&teacher, HDPMSG_CH_REQUEST_BOW, buf, n, sizeof buf);
        double t1 = cpu_us();
        int verdict =
            robot_auth_open_msg(&recognizer, HDPMSG_CH_REQUEST_BOW, need, buf, sealed, &bytes, &from);
        double t2 = cpu_us();
        hdpmsg_request_bow_t_decode(buf, 0, (int)bytes, &req);
        double t3 = cpu_us();
        if (!sealed || verdict != ROBOT_AUTH_OK) {
            printf("ask_cost: the envelope refused a request (%s)\n", robot_auth_verdict_str(verdict));
            return -1;
        }
        seal_us[i] = t1 - t0;
        verify_us[i] = t2 - t1;
        decode_us[i] = t3 - t2;
    }
    printf("  (request of %zu bytes sealed)\n",
           (size_t)hdpmsg_request_bow_t_encoded_size(&req) + ROBOT_AUTH_TRAILER_BYTES);
    report("seal a request (the client)", seal_us, ASKS);
    report("verify it (the recognizer)", verify_us, ASKS);
    report("decode it", decode_us, ASKS);
    return 0;
}

/* The top-1 ask and its unknown score once every ring is full: a model of
 * RING views a category (the recognizer's journal would fsync each). */
static int time_full_rings(void)
{
    static double ask_us[ASKS], unknown_us[ASKS];
    hdp_config cfg;
    ref_model ref;
    tp_owned_dataset d;
    hdp_config_default(&cfg);
    cfg.max_categories = 64;
    cfg.vocab_size = 90;
    cfg.max_view_words = 90;
    if (cfg.max_stored_views != RING || ref_init(&ref, &cfg) != 0 ||
        syn_make(&d, 5, CATEGORIES, RING + 10, 90, 60) != 0)
        return -1;
    int rc = 0;
    for (uint32_t v = 0; rc == 0 && v < RING; v++)
        for (uint32_t k = 0; rc == 0 && k < CATEGORIES; k++)
            rc = hdp_teach(ref.m, d.categories[k].label, &d.categories[k].views[v]) == HDP_OK ? 0 : -1;
    for (int i = 0; rc == 0 && i < ASKS; i++) {
        uint32_t ranked[1];
        hdp_real scores[1], u;
        hdp_answer a = {ranked, scores, 1, 0, 0};
        const hdp_bow *v = &d.categories[i % CATEGORIES].views[RING + (i / CATEGORIES) % 10];
        double t0 = cpu_us();
        rc = hdp_ask(ref.m, v, &a) == HDP_OK ? 0 : -1;
        double t1 = cpu_us();
        rc = rc == 0 && hdp_unknown_score(ref.m, a.best, scores[0], &u) == HDP_OK ? 0 : -1;
        ask_us[i] = t1 - t0;
        unknown_us[i] = cpu_us() - t1;
    }
    if (rc == 0) {
        report("every ring full (50 views): hdp_ask, top 1", ask_us, ASKS);
        report("every ring full: hdp_unknown_score", unknown_us, ASKS);
    }
    ref_free(&ref);
    tp_free_dataset(&d);
    return rc;
}

static int open_servers(const char *dir)
{
    for (int s = 0; s < 2; s++) {
        rec_config cfg;
        rec_why why;
        char model_dir[96];
        snprintf(model_dir, sizeof model_dir, "%s/model-%d", dir, s);
        test_config(&cfg, model_dir, 1000000);
        hdp_config_default(&cfg.core); /* as runtime_bench: the paper's core settings */
        cfg.core.max_categories = 64;
        cfg.core.vocab_size = 90;
        cfg.core.max_view_words = 0;
        cfg.ask_ranked = s == 0 ? 1 : 16;
        if (rec_server_open(&servers[s], &cfg, NULL, NULL, &why) != REC_OK) {
            printf("ask_cost: %s\n", why.text);
            return -1;
        }
    }
    return 0;
}

int main(void)
{
    char dir[64];
    tp_owned_dataset d;
    int64_t id = 1;
    if (tmp_dir(dir, sizeof dir) != 0 || syn_make(&d, 5, CATEGORIES, 12, 90, 60) != 0 ||
        open_servers(dir) != 0 || teach(&d, 0, 3 * CATEGORIES, &id) != 0)
        return 1;
    printf("ask_cost: one ask in the recognizer, thread CPU time, %d asks, %d categories of 3 views\n", ASKS,
           CATEGORIES);
    time_handle(&servers[0], &d, &id, "handle an ask, ask_ranked 1");
    time_handle(&servers[1], &d, &id, "handle an ask, ask_ranked 16");
    time_core(&servers[0], &d, 1, "of which hdp_ask, top 1");
    time_core(&servers[0], &d, 2, "hdp_ask, top 2");
    time_core(&servers[0], &d, 16, "hdp_ask, top 16");
    time_core(&servers[0], &d, 64, "hdp_ask, every category");
    time_unknown(&servers[0], &d, "hdp_unknown_score, 3 stored views");
    int rc = time_envelope(&d);
    if (rc == 0 && teach(&d, 3 * CATEGORIES, 3 * CATEGORIES + MORE_TEACHES, &id) == 0) {
        time_unknown(&servers[0], &d, "hdp_unknown_score, after 300 more teaches");
        time_handle(&servers[0], &d, &id, "handle an ask, ask_ranked 1, after them");
    }
    for (int s = 0; s < 2; s++)
        rec_server_close(&servers[s]);
    tp_free_dataset(&d);
    tmp_remove(dir);
    if (rc == 0 && time_full_rings() != 0) {
        printf("ask_cost: the model of full rings failed\n");
        rc = 1;
    }
    return rc;
}
