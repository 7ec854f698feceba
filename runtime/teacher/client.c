#include "client.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdpmsg_channels.h"
#include "hdpmsg_fleet_request_t.h"
#include "hdpmsg_request_header_t.h"
#include "hdpmsg_status_request_t.h"

static int64_t utime_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static void on_result(const robot_auth_msg *m, const hdpmsg_result_t *r, void *user)
{
    tc_client *c = user;
    (void)m;
    int mine = r->client_id == c->client_id && r->request_id == c->want_request;
    int unreadable = r->client_id == 0 && r->request_id == 0 && c->want_request < 0;
    if (c->on_any && r->client_id == c->client_id)
        c->on_any(r, c->on_any_user);
    if (!c->got && (mine || unreadable)) {
        c->result = *r;
        c->got = 1;
    }
}

static void on_status(const robot_auth_msg *m, const hdpmsg_model_status_t *s, void *user)
{
    tc_client *c = user;
    (void)m;
    if (c->got || s->client_id != c->client_id || s->request_id != c->want_request)
        return;
    if (c->status)
        hdpmsg_model_status_t_destroy(c->status);
    c->status = hdpmsg_model_status_t_copy(s);
    c->got = 1;
}

static void on_list(const robot_auth_msg *m, const hdpmsg_fleet_list_t *l, void *user)
{
    tc_client *c = user;
    (void)m;
    if (c->got || l->client_id != c->client_id || l->request_id != c->want_request)
        return;
    if (c->list)
        hdpmsg_fleet_list_t_destroy(c->list);
    c->list = hdpmsg_fleet_list_t_copy(l);
    c->got = 1;
}

ROBOT_AUTH_DECODED(on_list_msg, hdpmsg_fleet_list_t, on_list)
ROBOT_AUTH_DECODED(on_result_msg, hdpmsg_result_t, on_result)
ROBOT_AUTH_DECODED(on_status_msg, hdpmsg_model_status_t, on_status)

static uint64_t random_id(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t x = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^ (uint64_t)clock();
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    return x >> 1;
}

int tc_open(tc_client *c, const char *url, int64_t client_id, const char *key,
            const char *keyring)
{
    robot_auth_why why;
    memset(c, 0, sizeof *c);
    if (robot_auth_start(&c->auth, key, keyring, &why) != ROBOT_AUTH_E_OK) {
        snprintf(c->why, sizeof c->why, "%s", why.text);
        return -1;
    }
    c->client_id = client_id ? client_id : (int64_t)random_id() | 1;
    c->next_request = 1;
    c->timeout_ms = 2000;
    c->tries = 3;
    memset(&c->bow, 0, sizeof c->bow);
    memset(&c->cloud, 0, sizeof c->cloud);
    size_t a = (size_t)hdpmsg_request_bow_t_encoded_size(&c->bow);
    size_t b = (size_t)hdpmsg_request_cloud_t_encoded_size(&c->cloud);
    c->buf_cap = (a > b ? a : b) + ROBOT_AUTH_TRAILER_BYTES;
    c->buf = malloc(c->buf_cap);
    c->lcm = lcm_create(url && url[0] ? url : NULL);
    if (c->lcm) {
        c->result_sub = robot_auth_subscribe(&c->auth, c->lcm, HDPMSG_CH_RESULT, 0, on_result_msg, c);
        c->status_sub = robot_auth_subscribe(&c->auth, c->lcm, HDPMSG_CH_STATUS, 0, on_status_msg, c);
        c->list_sub = robot_auth_subscribe(&c->auth, c->lcm, HDPMSG_CH_FLEET_LIST, 0, on_list_msg, c);
    }
    if (!c->buf || !c->lcm || !c->result_sub || !c->status_sub || !c->list_sub) {
        tc_close(c);
        snprintf(c->why, sizeof c->why, "cannot open LCM (%s)", url && url[0] ? url : "default URL");
        return -1;
    }
    return 0;
}

void tc_close(tc_client *c)
{
    robot_auth_unsubscribe(c->lcm, c->result_sub);
    robot_auth_unsubscribe(c->lcm, c->status_sub);
    robot_auth_unsubscribe(c->lcm, c->list_sub);
    if (c->list)
        hdpmsg_fleet_list_t_destroy(c->list);
    if (c->lcm)
        lcm_destroy(c->lcm);
    if (c->status)
        hdpmsg_model_status_t_destroy(c->status);
    free(c->buf);
    memset(c, 0, sizeof *c);
}

/* Waits up to timeout_ms for c->got. */
static int wait_reply(tc_client *c)
{
    int64_t end = mono_ms() + c->timeout_ms;
    for (int64_t now = mono_ms(); !c->got && now < end; now = mono_ms())
        lcm_handle_timeout(c->lcm, (int)(end - now));
    return c->got ? 0 : -1;
}

/* Publishes buf[0..n) on channel up to c->tries times until a reply to
 * want_request arrives. */
static int exchange(tc_client *c, const char *channel, size_t n, int64_t want_request)
{
    c->want_request = want_request;
    for (int t = 0; t < c->tries; t++) {
        c->got = 0;
        size_t sealed = robot_auth_seal(&c->auth, channel, c->buf, n, c->buf_cap);
        if (sealed && lcm_publish(c->lcm, channel, c->buf, (unsigned)sealed) == 0 &&
            wait_reply(c) == 0)
            return 0;
    }
    return -1;
}

static void fill_header(tc_client *c, hdpmsg_request_header_t *h, int8_t op, const char *label,
                        int64_t request_id)
{
    memset(h, 0, sizeof *h);
    h->utime = utime_now();
    h->client_id = c->client_id;
    h->request_id = request_id ? request_id : c->next_request++;
    h->op = op;
    if (label)
        memcpy(h->label, label, strnlen(label, HDP_LABEL_MAX - 1));
}

void tc_bow_message(hdpmsg_bow_t *m, int32_t *ids, double *counts, const hdp_bow *view)
{
    *m = (hdpmsg_bow_t){(int32_t)view->n, ids, counts};
    for (uint32_t i = 0; i < view->n; i++) {
        ids[i] = (int32_t)view->ids[i];
        counts[i] = (double)view->counts[i];
    }
}

/* Encodes a bag-of-words request into c->buf; its size, or -1. */
static int encode_bow(tc_client *c, int8_t op, const char *label, const hdp_bow *view, int64_t request_id)
{
    hdpmsg_request_bow_t *m = &c->bow;
    if (view->n > HDPMSG_BOW_T_MAX_WORDS) {
        snprintf(c->why, sizeof c->why, "a view of %u words: bow_t carries at most %d", view->n,
                 HDPMSG_BOW_T_MAX_WORDS);
        return -1;
    }
    fill_header(c, &m->header, op, label, request_id);
    tc_bow_message(&m->view, c->bow_ids, c->bow_counts, view);
    return hdpmsg_request_bow_t_encode(c->buf, 0, (int)(c->buf_cap - ROBOT_AUTH_TRAILER_BYTES), m);
}

int tc_call_bow(tc_client *c, int8_t op, const char *label, const hdp_bow *view,
                int64_t request_id, hdpmsg_result_t *out)
{
    int bytes = encode_bow(c, op, label, view, request_id);
    if (bytes < 0 || exchange(c, HDPMSG_CH_REQUEST_BOW, (size_t)bytes, c->bow.header.request_id) != 0)
        return -1;
    *out = c->result;
    return 0;
}

int64_t tc_send_bow(tc_client *c, int8_t op, const char *label, const hdp_bow *view)
{
    int bytes = encode_bow(c, op, label, view, 0);
    size_t sealed =
        bytes < 0 ? 0 : robot_auth_seal(&c->auth, HDPMSG_CH_REQUEST_BOW, c->buf, (size_t)bytes, c->buf_cap);
    if (!sealed || lcm_publish(c->lcm, HDPMSG_CH_REQUEST_BOW, c->buf, (unsigned)sealed) != 0)
        return -1;
    return c->bow.header.request_id;
}

int tc_call_cloud(tc_client *c, int8_t op, const char *label, const float *xyz, size_t n,
                  const float *viewpoint, int64_t request_id, hdpmsg_result_t *out)
{
    hdpmsg_request_cloud_t *m = &c->cloud;
    size_t used = n < HDPMSG_POINT_CLOUD_T_MAX_POINTS ? n : HDPMSG_POINT_CLOUD_T_MAX_POINTS;
    fill_header(c, &m->header, op, label, request_id);
    memset(&m->view, 0, sizeof m->view);
    m->view.utime = m->header.utime;
    memcpy(m->view.frame, "camera", 6);
    m->view.n = (int32_t)n;
    if (viewpoint)
        memcpy(m->view.viewpoint, viewpoint, sizeof m->view.viewpoint);
    memcpy(m->view.xyz, xyz, used * 3 * sizeof(float));
    int bytes = hdpmsg_request_cloud_t_encode(c->buf, 0, (int)(c->buf_cap - ROBOT_AUTH_TRAILER_BYTES), m);
    if (bytes < 0 || exchange(c, HDPMSG_CH_REQUEST_CLOUD, (size_t)bytes, m->header.request_id) != 0)
        return -1;
    *out = c->result;
    return 0;
}

int tc_status(tc_client *c, const hdpmsg_model_status_t **out)
{
    hdpmsg_status_request_t q = {utime_now(), c->client_id, c->next_request++};
    int bytes = hdpmsg_status_request_t_encode(c->buf, 0, (int)(c->buf_cap - ROBOT_AUTH_TRAILER_BYTES), &q);
    if (bytes < 0 || exchange(c, HDPMSG_CH_STATUS_REQUEST, (size_t)bytes, q.request_id) != 0)
        return -1;
    *out = c->status;
    return 0;
}

static int fleet_request(tc_client *c, int8_t op, const char *label, const char *new_label)
{
    hdpmsg_fleet_request_t q;
    memset(&q, 0, sizeof q);
    q.utime = utime_now();
    q.client_id = c->client_id;
    q.request_id = c->next_request++;
    q.op = op;
    if (label)
        memcpy(q.label, label, strnlen(label, HDP_LABEL_MAX - 1));
    if (new_label)
        memcpy(q.new_label, new_label, strnlen(new_label, HDP_LABEL_MAX - 1));
    int bytes = hdpmsg_fleet_request_t_encode(c->buf, 0, (int)(c->buf_cap - ROBOT_AUTH_TRAILER_BYTES), &q);
    return bytes < 0 ? -1 : exchange(c, HDPMSG_CH_FLEET_REQUEST, (size_t)bytes, q.request_id);
}

int tc_fleet(tc_client *c, int8_t op, const char *label, const char *new_label, hdpmsg_result_t *out)
{
    if (fleet_request(c, op, label, new_label) != 0)
        return -1;
    *out = c->result;
    return 0;
}

int tc_fleet_list(tc_client *c, const hdpmsg_fleet_list_t **out)
{
    if (fleet_request(c, HDPMSG_FLEET_REQUEST_T_OP_LIST, "", "") != 0)
        return -1;
    *out = c->list;
    return 0;
}

int tc_call_raw(tc_client *c, const char *channel, const void *bytes, size_t n, int64_t request_id,
                hdpmsg_result_t *out)
{
    if (n + ROBOT_AUTH_TRAILER_BYTES > c->buf_cap) {
        uint8_t *nb = realloc(c->buf, n + ROBOT_AUTH_TRAILER_BYTES);
        if (!nb)
            return -1;
        c->buf = nb;
        c->buf_cap = n + ROBOT_AUTH_TRAILER_BYTES;
    }
    memcpy(c->buf, bytes, n);
    int tries = c->tries;
    c->tries = 1; /* a broken message may not be idempotent to its sender's eyes */
    int rc = exchange(c, channel, n, request_id);
    c->tries = tries;
    if (rc == 0)
        *out = c->result;
    return rc;
}
