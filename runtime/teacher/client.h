/* A client of the recognizer over LCM: sends requests and waits for the
 * matching result (same client id and request id). Retries resend the same
 * request id, which the recognizer treats as the same request; each send is
 * sealed afresh with the client's key (robot/auth.h), and only results and
 * statuses sealed by a principal with the right "result" are heard. */
#ifndef TC_CLIENT_H
#define TC_CLIENT_H

#include <stddef.h>
#include <stdint.h>

#include <lcm/lcm.h>

#include "hdp/hdp.h"
#include "robot/auth_lcm.h"
#include "hdpmsg_fleet_list_t.h"
#include "hdpmsg_model_status_t.h"
#include "hdpmsg_request_bow_t.h"
#include "hdpmsg_request_cloud_t.h"
#include "hdpmsg_result_t.h"

typedef struct tc_client {
    lcm_t *lcm;
    robot_auth auth;
    robot_auth_sub *result_sub;
    robot_auth_sub *status_sub;
    int64_t client_id;
    int64_t next_request;   /* request id of the next new request */
    int timeout_ms;         /* wait for one reply */
    int tries;              /* sends of one request before giving up */
    int64_t want_request;   /* the reply being waited for */
    int got;
    hdpmsg_result_t result;
    hdpmsg_model_status_t *status; /* last status received, owned */
    robot_auth_sub *list_sub;
    hdpmsg_fleet_list_t *list;     /* last list received, owned */
    hdpmsg_request_bow_t bow;      /* its view's arrays point at bow_ids, bow_counts */
    int32_t bow_ids[HDPMSG_BOW_T_MAX_WORDS];
    double bow_counts[HDPMSG_BOW_T_MAX_WORDS];
    hdpmsg_request_cloud_t cloud;
    uint8_t *buf;           /* encoded request, then room for its trailer */
    size_t buf_cap;
    char why[200];          /* why tc_open failed, or why a view could not be sent */
    /* when set, every result of this client id heard (tc_send_bow's included) */
    void (*on_any)(const hdpmsg_result_t *r, void *user);
    void *on_any_user;
} tc_client;

/* m, the wire form of view: its ids and counts point at the arrays given
 * (room for view->n entries each, at most HDPMSG_BOW_T_MAX_WORDS for a
 * message the recognizer takes), filled from view. */
void tc_bow_message(hdpmsg_bow_t *m, int32_t *ids, double *counts, const hdp_bow *view);

/* url "" or NULL = LCM's default; client_id 0 = random; key and keyring as
 * robot_auth_paths takes them (NULL: $HDP_KEY, the keyring beside it). 0, or
 * -1 with c->why saying why. */
int tc_open(tc_client *c, const char *url, int64_t client_id, const char *key,
            const char *keyring);
void tc_close(tc_client *c);

/* Sends op (hdpmsg_request_header_t.OP_*) with a bag of words; 0 and *out on
 * a reply (whatever its status), -1 when no reply came after all tries.
 * request_id 0 = the next new id. */
int tc_call_bow(tc_client *c, int8_t op, const char *label, const hdp_bow *view,
                int64_t request_id, hdpmsg_result_t *out);
/* Publishes the request once and returns at once: its request id, or -1. For
 * a client that keeps several requests in flight, hearing their results
 * through on_any while it handles LCM (lcm_handle_timeout on c->lcm). */
int64_t tc_send_bow(tc_client *c, int8_t op, const char *label, const hdp_bow *view);
/* The same with a cloud of n points xyz [n][3] metres; viewpoint may be NULL. */
int tc_call_cloud(tc_client *c, int8_t op, const char *label, const float *xyz, size_t n,
                  const float *viewpoint, int64_t request_id, hdpmsg_result_t *out);
/* Asks for the model status; 0 and *out (valid until the next call or
 * tc_close), or -1 on no reply. */
int tc_status(tc_client *c, const hdpmsg_model_status_t **out);
/* A person's operation on the recognizer's knowledge (issue 31):
 * hdpmsg_fleet_request_t.OP_FORGET, OP_UNDO (label) or OP_RENAME (label to
 * new_label); 0 and *out on a reply, -1 on none. */
int tc_fleet(tc_client *c, int8_t op, const char *label, const char *new_label, hdpmsg_result_t *out);
/* The labels with their views, corrections and provenance; 0 and *out (valid
 * until the next call or tc_close), or -1 on no reply. */
int tc_fleet_list(tc_client *c, const hdpmsg_fleet_list_t **out);
/* Publishes raw bytes, sealed (tests of malformed messages), and waits for any result
 * of this client id or of an unreadable message; 0 and *out, or -1. */
int tc_call_raw(tc_client *c, const char *channel, const void *bytes, size_t n, int64_t request_id,
                hdpmsg_result_t *out);

#endif
