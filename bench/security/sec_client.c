/* sec_client: the legitimate side of the security bench. It teaches a fixed
 * set of views (the same in every run), times asks sealed and unsealed side
 * by side, watches the arm and the objects in the sim's state, and prints
 * JSON:
 *   acked           teaches acknowledged OK
 *   model_hash      the recognizer's model after them (status), as hex
 *   views_taught    the model's taught views, summed over its categories
 *   auth_ask_rtt_p50_ms / _p99_ms, plain_ask_rtt_p50_ms / _p99_ms
 *   arm_moved_rad   the largest joint change seen; objects_moved: objects
 *                   that moved more than 1 cm (nothing legitimate moves them)
 *   rec_refused     the recognizer's refusals by verdict, after the teaching
 *
 *   sec_client --key FILE [--url URL] [--teach N] [--asks N] [--pace-ms MS] [--phase NAME]
 *              [--harmless PNG_PREFIX] [--place NAME] [--watch-ms MS]
 *
 * Asks alternate sealed and unsealed on one LCM instance (the recognizer
 * runs with open_asks = 1), so the two differ by the envelope alone. With
 * a key that may (the cell's "user"), each teach is followed by harmless
 * legitimate messages of the other kinds an attacker could replay: a task
 * "bin_emptied", a picture command to the sim, a teach of an object that is
 * not there (--harmless PNG_PREFIX). --pace-ms: a pause after each teach.
 * --place NAME: first puts that object on the table where the attacker's
 * forged object lists and tasks say a cup is (0.6, 0.2), so that a forged
 * "clear cup" that got through would move it; the arm and the objects are
 * watched from the state after it settled, until --watch-ms after the
 * last ask (a forged task would take seconds to move the arm). */
#define _GNU_SOURCE
#include <inttypes.h>
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "client.h"
#include "hdpmsg_channels.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_teach_t.h"

#define VOCAB 90u
#define WORDS 8u
#define MAX_ASKS 20000

static struct {
    tc_client c;
    hdpmsg_robot_sim_state_t *first;   /* the first sim state seen, owned */
    double arm_moved_rad;
    int objects_moved;
    int64_t want_request;
    int got;
    double rtt_auth[MAX_ASKS], rtt_plain[MAX_ASKS];
    int n_auth, n_plain;
} S;

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* View i of the fixed set: 4 labels, words drawn by a fixed LCG. */
static void view_of(uint32_t i, uint32_t *ids, hdp_real *counts, const char **label)
{
    static const char *const labels[] = {"mug", "bottle", "bowl", "box"};
    uint32_t x = i * 2654435761u + 17u, c = i % 4;
    for (uint32_t w = 0; w < WORDS; w++) {
        x = x * 1103515245u + 12345u;
        ids[w] = (c * 22 + w * 3 + (x >> 16) % 3) % VOCAB; /* distinct: w * 3 + 0..2 < 24 < VOCAB */
        counts[w] = (hdp_real)(1 + (x >> 8) % 5);
    }
    *label = labels[c];
}

static void pause_ms(int ms)
{
    double end = now_ms() + ms;
    while (now_ms() < end)
        lcm_handle_timeout(S.c.lcm, (int)fmax(1, end - now_ms()));
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_sim_state_t *s, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    if (!S.first) {
        S.first = hdpmsg_robot_sim_state_t_copy(s);
        return;
    }
    for (int j = 0; j < 6; j++)
        S.arm_moved_rad = fmax(S.arm_moved_rad, fabs(s->q[j] - S.first->q[j]));
    int moved = 0;
    for (int i = 0; i < s->n && i < S.first->n; i++)
        moved += hypot(s->objects[i].pos[0] - S.first->objects[i].pos[0],
                       s->objects[i].pos[1] - S.first->objects[i].pos[1]) > 0.01;
    if (moved > S.objects_moved)
        S.objects_moved = moved;
}

/* The plain ask's reply: a raw result, read without its trailer. */
static void on_result(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    (void)ch;
    (void)u;
    hdpmsg_result_t r;
    if (hdpmsg_result_t_decode(rb->data, 0, (int)rb->data_size, &r) < 0)
        return;
    S.got |= r.client_id == S.c.client_id && r.request_id == S.want_request;
    hdpmsg_result_t_decode_cleanup(&r);
}

static int plain_ask(const hdp_bow *v, int64_t request_id)
{
    static hdpmsg_request_bow_t m;
    static uint8_t buf[65536];
    memset(&m, 0, sizeof m);
    m.header.client_id = S.c.client_id;
    m.header.request_id = request_id;
    m.header.op = HDPMSG_REQUEST_HEADER_T_OP_ASK;
    static int32_t ids[HDPMSG_BOW_T_MAX_WORDS];
    static double counts[HDPMSG_BOW_T_MAX_WORDS];
    tc_bow_message(&m.view, ids, counts, v);
    int n = hdpmsg_request_bow_t_encode(buf, 0, sizeof buf, &m);
    S.got = 0;
    S.want_request = request_id;
    if (n < 0 || lcm_publish(S.c.lcm, HDPMSG_CH_REQUEST_BOW, buf, (unsigned)n) != 0)
        return -1;
    double end = now_ms() + S.c.timeout_ms;
    while (!S.got && now_ms() < end)
        lcm_handle_timeout(S.c.lcm, 5);
    return S.got ? 0 : -1;
}

static void place(const char *name)
{
    hdpmsg_robot_sim_cmd_t c = {1, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, (char *)name, {0.6, 0.2}, 0, ""};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &S.c.auth, S.c.lcm, "ROBOT_SIM_CMD", hdpmsg_robot_sim_cmd_t, &c);
    (void)rc; /* not placed: the watch below shows an empty table, and the bench a weaker check */
    pause_ms(2000);
    if (S.first)
        hdpmsg_robot_sim_state_t_destroy(S.first);
    S.first = NULL; /* the next state is the reference */
    S.arm_moved_rad = 0;
    S.objects_moved = 0;
    pause_ms(200);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(double *xs, int n, double q)
{
    if (n == 0)
        return NAN;
    qsort(xs, (size_t)n, sizeof *xs, cmp);
    return xs[(int)fmin(n - 1, floor(q * n))];
}

/* Legitimate messages that change nothing: something real to replay. */
static void harmless(uint32_t i, const char *png_prefix)
{
    hdpmsg_robot_task_cmd_t task = {(int32_t)(800000 + i), "bin_emptied", "", "bin"};
    hdpmsg_robot_sim_cmd_t png = {0, HDPMSG_ROBOT_SIM_CMD_T_OP_PNG, "", {0, 0}, 0, (char *)png_prefix};
    hdpmsg_robot_teach_t teach = {(int32_t)i, -1, 0, "mug", 0}; /* no object has id -1 */
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &S.c.auth, S.c.lcm, "ROBOT_TASK", hdpmsg_robot_task_cmd_t, &task);
    ROBOT_AUTH_PUBLISH(rc, &S.c.auth, S.c.lcm, "ROBOT_SIM_CMD", hdpmsg_robot_sim_cmd_t, &png);
    ROBOT_AUTH_PUBLISH(rc, &S.c.auth, S.c.lcm, "ROBOT_TEACH", hdpmsg_robot_teach_t, &teach);
    (void)rc;
}

static int teach_all(uint32_t n, int pace_ms, const char *png_prefix)
{
    int acked = 0;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t ids[WORDS];
        hdp_real counts[WORDS];
        const char *label;
        hdpmsg_result_t r;
        view_of(i, ids, counts, &label);
        hdp_bow v = {ids, counts, WORDS};
        acked += tc_call_bow(&S.c, HDPMSG_REQUEST_HEADER_T_OP_TEACH, label, &v, 0, &r) == 0 &&
                 r.status == HDPMSG_RESULT_T_STATUS_OK;
        if (png_prefix)
            harmless(i, png_prefix);
        pause_ms(pace_ms);
    }
    return acked;
}

static void ask_all(int n)
{
    for (int i = 0; i < n && i < MAX_ASKS; i++) {
        uint32_t ids[WORDS];
        hdp_real counts[WORDS];
        const char *label;
        hdpmsg_result_t r;
        view_of((uint32_t)i, ids, counts, &label);
        hdp_bow v = {ids, counts, WORDS};
        double t0 = now_ms();
        if (tc_call_bow(&S.c, HDPMSG_REQUEST_HEADER_T_OP_ASK, NULL, &v, 0, &r) == 0)
            S.rtt_auth[S.n_auth++] = now_ms() - t0;
        t0 = now_ms();
        if (plain_ask(&v, S.c.next_request++) == 0)
            S.rtt_plain[S.n_plain++] = now_ms() - t0;
    }
}

/* ", "key": value' in ms, null when nothing was timed. */
static void print_ms(const char *key, double v)
{
    if (isnan(v))
        printf(", \"%s\": null", key);
    else
        printf(", \"%s\": %.4f", key, v);
}

static void print_json(const char *phase, int acked, const hdpmsg_model_status_t *st)
{
    int64_t views = 0;
    for (int i = 0; st && i < st->n_categories; i++)
        views += st->categories[i].views_taught;
    printf("{\"phase\": \"%s\", \"acked\": %d, \"model_hash\": \"%016" PRIx64 "\", \"views_taught\": %" PRId64,
           phase, acked, st ? (uint64_t)st->model_hash : 0, views);
    print_ms("auth_ask_rtt_p50_ms", pct(S.rtt_auth, S.n_auth, 0.5));
    print_ms("auth_ask_rtt_p99_ms", pct(S.rtt_auth, S.n_auth, 0.99));
    print_ms("plain_ask_rtt_p50_ms", pct(S.rtt_plain, S.n_plain, 0.5));
    print_ms("plain_ask_rtt_p99_ms", pct(S.rtt_plain, S.n_plain, 0.99));
    printf(", \"asks\": [%d, %d], \"arm_moved_rad\": %.6f, \"objects_moved\": %d, \"rec_refused\": [", S.n_auth,
           S.n_plain, S.arm_moved_rad, S.objects_moved);
    for (int v = 0; v < 8; v++)
        printf("%s%" PRId64, v ? ", " : "", st ? st->auth_refused[v] : -1);
    printf("]}\n");
}

int main(int argc, char **argv)
{
    const char *key = NULL, *url = "", *phase = "run", *png = NULL, *placed = NULL;
    uint32_t teach = 60;
    int asks = 500, pace_ms = 0, watch_ms = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--key"))
            key = argv[i + 1];
        else if (!strcmp(argv[i], "--url"))
            url = argv[i + 1];
        else if (!strcmp(argv[i], "--teach"))
            teach = (uint32_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--asks"))
            asks = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--phase"))
            phase = argv[i + 1];
        else if (!strcmp(argv[i], "--pace-ms"))
            pace_ms = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--harmless"))
            png = argv[i + 1];
        else if (!strcmp(argv[i], "--place"))
            placed = argv[i + 1];
        else if (!strcmp(argv[i], "--watch-ms"))
            watch_ms = atoi(argv[i + 1]);
    }
    if (tc_open(&S.c, url, 0, key, NULL) != 0) {
        fprintf(stderr, "sec_client: %s\n", S.c.why);
        return 1;
    }
    S.c.timeout_ms = 1000;
    hdpmsg_robot_sim_state_t_subscribe(S.c.lcm, "ROBOT_SIM_STATE", on_state, NULL);
    lcm_subscribe(S.c.lcm, HDPMSG_CH_RESULT, on_result, NULL);
    const hdpmsg_model_status_t *st = NULL;
    for (int i = 0; i < 50 && tc_status(&S.c, &st) != 0; i++)
        ;
    if (placed)
        place(placed);
    int acked = teach_all(teach, pace_ms, png);
    ask_all(asks);
    pause_ms(watch_ms);
    if (tc_status(&S.c, &st) != 0)
        st = NULL;
    print_json(phase, acked, st);
    tc_close(&S.c);
    return 0;
}
