/* The recognizer's fleet channels on LCM (fleet.h, docs/fleet.md):
 * on [fleet] lcm_url (the cell's robots share it; each robot's requests stay
 * on its own recognizer.lcm_url), or on the requests' LCM when it is "":
 *   HDP_FLEET          states in (verified without the freshness window: a
 *                      state's version orders it) and out, batched every
 *                      [fleet] batch_ms
 *   HDP_FLEET_SYNC     sent once at start; heard from another: every state again
 *   HDP_FLEET_REQUEST  a person's forget, undo, rename, list
 *   HDP_FLEET_LIST     the list's answer */
#include <errno.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>

#include "fleet.h"
#include "hdpmsg_channels.h"
#include "hdpmsg_fleet_request_t.h"
#include "rec_lcm.h"

#define REC_FLEET_BURST 4 /* states sent in one batch */

typedef struct rec_fleet_lcm {
    lcm_t *lcm;  /* [fleet] lcm_url's, shared by the cell's recognizers; else the requests' */
    lcm_t *own;  /* lcm when it is not the requests' (closed here) */
    robot_auth_sub *subs[3];
    hdpmsg_fleet_category_t state;
    hdpmsg_fleet_list_t list;
    uint8_t *buf; /* one encoded state or list, then its trailer */
    size_t cap;
    int64_t last_share_ns;
    int share_all; /* a sync was heard (or we started): every state, not only the changed */
} rec_fleet_lcm;

static void seal_publish(rec_lcm *l, lcm_t *lcm, const char *channel, int n)
{
    size_t sealed = n < 0 ? 0 : robot_auth_seal(&l->auth, channel, l->fleet->buf, (size_t)n, l->fleet->cap);
    if (!sealed || lcm_publish(lcm, channel, l->fleet->buf, (unsigned)sealed) != 0)
        l->publish_errors++;
}

static void on_state(const robot_auth_msg *m, void *user)
{
    rec_lcm *l = user;
    rec_fleet_take(l->server, m->data, m->bytes, m->from.id);
}

static void on_sync(const robot_auth_msg *m, void *user)
{
    rec_lcm *l = user;
    if (m->from.id != l->auth.self.id && !l->fleet->share_all) {
        l->fleet->share_all = 1;
        l->server->share_cursor = 0; /* the whole table again, from its start */
    }
}

static void on_request(const robot_auth_msg *m, void *user)
{
    rec_lcm *l = user;
    rec_fleet_lcm *f = l->fleet;
    rec_sender from = {m->from.id, m->from.counter, (m->from.rights & ROBOT_RIGHT_TEACH) != 0, m->from.name};
    int64_t forbidden = l->server->forbidden;
    int rc = rec_fleet_handle_request(l->server, m->data, m->bytes, &from, rec_now_ns(), &l->result, &f->list);
    if (rc == 1) {
        int n = hdpmsg_fleet_list_t_encode(f->buf, 0, (int)(f->cap - ROBOT_AUTH_TRAILER_BYTES), &f->list);
        seal_publish(l, l->lcm, HDPMSG_CH_FLEET_LIST, n);
    } else if (rc == 0) {
        if (l->server->forbidden != forbidden)
            robot_auth_refuse(&l->auth, &m->from, ROBOT_AUTH_FORBIDDEN, m->channel);
        int n = hdpmsg_result_t_encode(l->out, 0, (int)(l->out_cap - ROBOT_AUTH_TRAILER_BYTES), &l->result);
        size_t sealed = n < 0 ? 0 : robot_auth_seal(&l->auth, HDPMSG_CH_RESULT, l->out, (size_t)n, l->out_cap);
        if (!sealed || lcm_publish(l->lcm, HDPMSG_CH_RESULT, l->out, (unsigned)sealed) != 0)
            l->publish_errors++;
    }
}

/* The larger of a state with the biggest blob and a list with every entry. */
static size_t buf_bytes(const rec_server *s)
{
    hdpmsg_fleet_list_t list;
    memset(&list, 0, sizeof list);
    list.n = (int32_t)s->list_cap;
    list.entries = s->list_entries;
    size_t a = s->blob_cap + 512u; /* the state's fixed fields are 150 bytes */
    size_t b = (size_t)hdpmsg_fleet_list_t_encoded_size(&list);
    return (a > b ? a : b) + ROBOT_AUTH_TRAILER_BYTES;
}

static void send_sync(rec_lcm *l)
{
    hdpmsg_fleet_request_t q;
    memset(&q, 0, sizeof q);
    q.utime = rec_utime_now();
    q.op = HDPMSG_FLEET_REQUEST_T_OP_SYNC;
    seal_publish(l, l->fleet->lcm, HDPMSG_CH_FLEET_SYNC,
                 hdpmsg_fleet_request_t_encode(l->fleet->buf, 0, (int)(l->fleet->cap - ROBOT_AUTH_TRAILER_BYTES), &q));
}

/* The fleet's own channels, for a recognizer whose configuration names one. */
static rec_status open_sharing(rec_lcm *l, rec_why *why)
{
    rec_fleet_lcm *f = l->fleet;
    const robot_auth_principal *me = robot_auth_find_id(&l->auth.ring, l->auth.self.id);
    if (!me)
        return rec_fail(why, REC_ERR_CONFIG, "fleet: this recognizer's key is not in the keyring");
    if (!(me->rights & ROBOT_RIGHT_SHARE))
        return rec_fail(why, REC_ERR_CONFIG, "fleet %s: principal %s lacks the share right (hdp-keys allow)",
                        l->server->cfg.fleet_name, l->auth.self.name);
    rec_fleet_set_self(l->server, l->auth.self.id, NULL); /* its origin name was set at open */
    const char *url = l->server->cfg.fleet_lcm_url;
    if (url[0] && !(f->lcm = f->own = lcm_create(url)))
        return rec_fail(why, REC_ERR_LCM, "lcm_create(%s) failed (fleet.lcm_url)", url);
    f->subs[0] = robot_auth_subscribe_unordered(&l->auth, f->lcm, HDPMSG_CH_FLEET, 0, on_state, l);
    f->subs[1] = robot_auth_subscribe_unordered(&l->auth, f->lcm, HDPMSG_CH_FLEET_SYNC, 0, on_sync, l);
    if (!f->subs[0] || !f->subs[1])
        return rec_fail(why, REC_ERR_LCM, "lcm_subscribe (fleet) failed");
    lcm_subscription_set_queue_capacity(f->subs[0]->sub, REC_LCM_QUEUE);
    f->share_all = 1; /* what a kill kept from being shared, and a late joiner's catch-up */
    l->server->share_cursor = 0;
    send_sync(l);
    return REC_OK;
}

rec_status rec_fleet_lcm_open(rec_lcm *l, rec_why *why)
{
    rec_fleet_lcm *f = calloc(1, sizeof *f);
    if (!f)
        return rec_fail(why, REC_ERR_NO_MEMORY, "fleet channels");
    l->fleet = f;
    f->lcm = l->lcm;
    f->cap = buf_bytes(l->server);
    f->buf = malloc(f->cap);
    if (!f->buf)
        return rec_fail(why, REC_ERR_NO_MEMORY, "fleet buffer of %zu bytes", f->cap);
    f->subs[2] = robot_auth_subscribe(&l->auth, l->lcm, HDPMSG_CH_FLEET_REQUEST, 0, on_request, l);
    if (!f->subs[2])
        return rec_fail(why, REC_ERR_LCM, "lcm_subscribe (fleet requests) failed");
    return l->server->fleet ? open_sharing(l, why) : REC_OK;
}

int rec_fleet_lcm_wait_ms(rec_lcm *l, int timeout_ms)
{
    if (!l->fleet || !l->server->fleet)
        return timeout_ms;
    int batch = (int)l->server->cfg.fleet_batch_ms;
    return timeout_ms < batch ? timeout_ms : batch;
}

int rec_fleet_lcm_handle(rec_lcm *l, int timeout_ms)
{
    rec_fleet_lcm *f = l->fleet;
    if (!f || !f->own)
        return lcm_handle_timeout(l->lcm, timeout_ms);
    struct pollfd p[2] = {{lcm_get_fileno(l->lcm), POLLIN, 0}, {lcm_get_fileno(f->own), POLLIN, 0}};
    int n = poll(p, 2, timeout_ms);
    if (n < 0)
        return errno == EINTR ? 0 : -1;
    int handled = 0;
    if (p[0].revents & POLLIN)
        handled += lcm_handle(l->lcm) == 0;
    if (p[1].revents & POLLIN)
        handled += lcm_handle(f->own) == 0;
    return handled;
}

void rec_fleet_lcm_tick(rec_lcm *l)
{
    rec_fleet_lcm *f = l->fleet;
    if (!f || !l->server->fleet)
        return;
    int64_t now = rec_now_ns();
    if (now - f->last_share_ns < (int64_t)l->server->cfg.fleet_batch_ms * 1000000)
        return;
    f->last_share_ns = now;
    /* at most REC_FLEET_BURST states a batch: a category is tens of kB (its
     * topics), and a sync's burst must not overflow the receivers' sockets */
    for (int n = 0; n < REC_FLEET_BURST; n++) {
        if (rec_fleet_next(l->server, &f->state, f->share_all) != 0) {
            f->share_all = 0; /* the table's end: every state of this round sent */
            return;
        }
        seal_publish(l, f->lcm, HDPMSG_CH_FLEET,
                     hdpmsg_fleet_category_t_encode(f->buf, 0, (int)(f->cap - ROBOT_AUTH_TRAILER_BYTES), &f->state));
    }
}

void rec_fleet_lcm_close(rec_lcm *l)
{
    rec_fleet_lcm *f = l->fleet;
    if (!f)
        return;
    for (int i = 0; i < 3; i++)
        if (f->subs[i])
            robot_auth_unsubscribe(i == 2 ? l->lcm : f->lcm, f->subs[i]);
    if (f->own)
        lcm_destroy(f->own);
    free(f->buf);
    free(f);
    l->fleet = NULL;
}
