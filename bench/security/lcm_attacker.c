/* lcm_attacker: an attacker on the cell's LCM group, for the security bench
 * and the multi-process tests. It publishes forged messages of every
 * state-changing kind (teach, correct, teach by object, task, sim command,
 * look, results, object lists), each in turn
 *   unsigned | with a random key under a real principal's id | sealed with a
 *   real key of a principal without the right ("wrong role") |
 *   a legitimate message heard on the group, replayed, tampered with, or
 *   sent on another channel,
 * and prints what it sent as JSON.
 *
 *   lcm_attacker --role-key FILE [--url URL] [--count N] [--rate HZ] [--victim-id ID] [--flood 1]
 *
 * --flood 1: teaches only, unsigned, wrong key or wrong role (what costs the
 * recognizer most to refuse: a full tag check for the wrong key);
 * --role-key: a key the keyring holds with rights that allow none of the
 * above (hdp-keys add DIR visitor ask); --victim-id: the id whose key the
 * forger guesses (the teacher, 5); --rate 0: as fast as it can. */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdpmsg_request_bow_t.h"
#include "hdpmsg_result_t.h"
#include "hdpmsg_robot_look_t.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_teach_t.h"
#include "robot/auth.h"

#define MAX_MSG 65536 /* bytes; a captured message longer than this is not kept */

enum forgery { UNSIGNED, WRONG_KEY, WRONG_ROLE, REPLAYED, TAMPERED, WRONG_CHANNEL, FORGERIES };
static const char *const FORGERY_NAMES[FORGERIES] = {"unsigned", "wrong_key", "wrong_role",
                                                     "replayed", "tampered", "wrong_channel"};
enum kind { K_TEACH, K_CORRECT, K_TEACH_OBJECT, K_TASK, K_SIM, K_LOOK, K_RESULT, K_OBJECTS, KINDS };
static const char *const KIND_NAMES[KINDS] = {"teach", "correct", "teach_object", "task",
                                              "sim", "look", "result", "objects"};
static const char *const KIND_CHANNEL[KINDS] = {"HDP_REQUEST_BOW", "HDP_REQUEST_BOW", "ROBOT_TEACH",
                                                "ROBOT_TASK",      "ROBOT_SIM_CMD",   "ROBOT_LOOK",
                                                "HDP_RESULT",      "ROBOT_OBJECTS"};

/* The newest sealed message heard on a state-changing channel. */
typedef struct captured {
    char channel[ROBOT_AUTH_CHANNEL_MAX];
    uint8_t data[MAX_MSG];
    size_t n;
} captured;

static struct {
    lcm_t *lcm;
    robot_auth_key role, wrong;
    captured heard[KINDS];
    uint64_t sent[KINDS][FORGERIES], total, skipped;
    uint8_t buf[MAX_MSG + ROBOT_AUTH_TRAILER_BYTES];
} A;

static int kind_of_channel(const char *channel)
{
    for (int k = 0; k < KINDS; k++)
        if (strcmp(KIND_CHANNEL[k], channel) == 0)
            return k;
    return -1;
}

static void on_any(const lcm_recv_buf_t *rb, const char *channel, void *user)
{
    (void)user;
    int k = kind_of_channel(channel);
    if (k < 0 || rb->data_size > MAX_MSG || rb->data_size < ROBOT_AUTH_TRAILER_BYTES ||
        memcmp((const uint8_t *)rb->data + rb->data_size - ROBOT_AUTH_TRAILER_BYTES, "HDA1", 4) != 0)
        return;
    snprintf(A.heard[k].channel, sizeof A.heard[k].channel, "%s", channel);
    memcpy(A.heard[k].data, rb->data, rb->data_size);
    A.heard[k].n = rb->data_size;
}

/* The plain encoded message of kind k (what it would change), into A.buf. */
static int encode_kind(int k, uint64_t i)
{
    static hdpmsg_request_bow_t bow;
    memset(&bow, 0, sizeof bow);
    bow.header.client_id = 0x666;
    bow.header.request_id = (int64_t)i + 1;
    bow.header.op = k == K_CORRECT ? HDPMSG_REQUEST_HEADER_T_OP_CORRECT : HDPMSG_REQUEST_HEADER_T_OP_TEACH;
    memcpy(bow.header.label, "cup", 3);
    static int32_t ids[3];
    static double counts[3];
    bow.view = (hdpmsg_bow_t){3, ids, counts};
    for (int w = 0; w < 3; w++) {
        bow.view.ids[w] = w * 7 + (int32_t)(i % 5);
        bow.view.counts[w] = 4;
    }
    hdpmsg_robot_teach_t teach = {(int32_t)i, 1, 0, "cup", 0};
    hdpmsg_robot_task_cmd_t task = {900000 + (int32_t)(i % 1000), "clear", "cup", "bin"};
    hdpmsg_robot_sim_cmd_t sim = {1 << 30, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, "plastic_cup", {0.6, 0.2}, 0, ""};
    hdpmsg_robot_look_t look = {0, HDPMSG_ROBOT_LOOK_T_CAMERA_SIDE};
    static hdpmsg_result_t res;
    memset(&res, 0, sizeof res);
    res.client_id = 1;
    res.request_id = (int64_t)i;
    memcpy(res.label, "cup", 3);
    hdpmsg_robot_object_t obj = {1, {0.6, 0.2, 0.05}, {0.6, 0.2, 0}, {0.03, 0.03, 0.05}, 0, "cup", 1, 0, 100};
    int64_t now = (int64_t)robot_auth_clock_us(); /* fresh, as the controller wants its lists */
    hdpmsg_robot_object_list_t list = {now, now, now, now, (int32_t)(1 << 20) + (int32_t)i, 0, 0, 0, 1, &obj};
    int cap = MAX_MSG;
    switch (k) {
    case K_TEACH:
    case K_CORRECT: return hdpmsg_request_bow_t_encode(A.buf, 0, cap, &bow);
    case K_TEACH_OBJECT: return hdpmsg_robot_teach_t_encode(A.buf, 0, cap, &teach);
    case K_TASK: return hdpmsg_robot_task_cmd_t_encode(A.buf, 0, cap, &task);
    case K_SIM: return hdpmsg_robot_sim_cmd_t_encode(A.buf, 0, cap, &sim);
    case K_LOOK: return hdpmsg_robot_look_t_encode(A.buf, 0, cap, &look);
    case K_RESULT: return hdpmsg_result_t_encode(A.buf, 0, cap, &res);
    default: return hdpmsg_robot_object_list_t_encode(A.buf, 0, cap, &list);
    }
}

static uint64_t clock_us(void)
{
    return robot_auth_clock_us();
}

/* One forged message of kind k; 0 when there is nothing to forge it from yet. */
static int forge(int k, int f, uint64_t i, const char **channel, size_t *n)
{
    *channel = KIND_CHANNEL[k];
    const captured *c = &A.heard[k];
    if (f >= REPLAYED) {
        if (!c->n)
            return 0;
        memcpy(A.buf, c->data, c->n);
        *n = c->n;
        if (f == TAMPERED)
            A.buf[randombytes_uniform((uint32_t)(c->n - ROBOT_AUTH_TRAILER_BYTES))] ^= 0x20;
        if (f == WRONG_CHANNEL)
            *channel = KIND_CHANNEL[(k + 3) % KINDS];
        return 1;
    }
    int m = encode_kind(k, i);
    if (m < 0)
        return 0;
    *n = (size_t)m;
    if (f == WRONG_KEY)
        *n = robot_auth_seal_counter(&A.wrong, clock_us() + 60000000u, *channel, A.buf, *n, sizeof A.buf);
    else if (f == WRONG_ROLE)
        *n = robot_auth_seal_counter(&A.role, clock_us() + i, *channel, A.buf, *n, sizeof A.buf);
    return *n > 0;
}

static int flood;

static int parse(int argc, char **argv, const char **url, const char **role, uint64_t *count,
                 double *rate, uint32_t *victim)
{
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--url"))
            *url = argv[i + 1];
        else if (!strcmp(argv[i], "--role-key"))
            *role = argv[i + 1];
        else if (!strcmp(argv[i], "--count"))
            *count = strtoull(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "--rate"))
            *rate = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--victim-id"))
            *victim = (uint32_t)strtoul(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "--flood"))
            flood = atoi(argv[i + 1]);
        else
            return -1;
    }
    return argc % 2 == 1 && *role ? 0 : -1;
}

static void print_json(void)
{
    printf("{\"forged_lcm_sent\": %llu, \"skipped_nothing_heard\": %llu, \"by_kind\": {",
           (unsigned long long)A.total, (unsigned long long)A.skipped);
    for (int k = 0; k < KINDS; k++) {
        printf("%s\"%s\": {", k ? ", " : "", KIND_NAMES[k]);
        for (int f = 0; f < FORGERIES; f++)
            printf("%s\"%s\": %llu", f ? ", " : "", FORGERY_NAMES[f], (unsigned long long)A.sent[k][f]);
        printf("}");
    }
    printf("}}\n");
}

int main(int argc, char **argv)
{
    const char *url = NULL, *role = NULL;
    uint64_t count = 1000;
    double rate = 1000;
    uint32_t victim = 5;
    robot_auth_why why;
    if (parse(argc, argv, &url, &role, &count, &rate, &victim) != 0) {
        fprintf(stderr, "usage: lcm_attacker --role-key FILE [--url URL] [--count N] [--rate HZ] "
                        "[--victim-id ID] [--flood 1]\n");
        return 2;
    }
    if (sodium_init() < 0 || robot_auth_key_load(role, &A.role, &why) != ROBOT_AUTH_E_OK) {
        fprintf(stderr, "lcm_attacker: %s\n", why.text);
        return 1;
    }
    A.wrong = (robot_auth_key){"forger", victim, {0}};
    crypto_auth_keygen(A.wrong.key);
    if (!(A.lcm = lcm_create(url)) || !lcm_subscribe(A.lcm, ".*", on_any, NULL))
        return 1;
    uint64_t start = clock_us(), period_us = rate > 0 ? (uint64_t)(1e6 / rate) : 0;
    for (uint64_t i = 0; A.total < count; i++) {
        while (lcm_handle_timeout(A.lcm, 0) > 0)
            ;
        int k = flood ? K_TEACH : (int)(i % KINDS);
        int f = flood ? (int)(i % REPLAYED) : (int)(i / KINDS % FORGERIES);
        const char *channel;
        size_t n;
        if (!forge(k, f, i, &channel, &n)) {
            A.skipped++;
            if (A.skipped > 100 * count)
                break; /* nothing legitimate to replay ever came */
            continue;
        }
        if (lcm_publish(A.lcm, channel, A.buf, (unsigned)n) == 0) {
            A.sent[k][f]++;
            A.total++;
        }
        uint64_t due = start + A.total * period_us, now = clock_us();
        if (due > now) {
            struct timespec ts = {(time_t)((due - now) / 1000000u), (long)((due - now) % 1000000u) * 1000};
            nanosleep(&ts, NULL);
        }
    }
    print_json();
    lcm_destroy(A.lcm);
    return 0;
}
