#include "rec_lcm.h"

#include <stdlib.h>
#include <string.h>

#include "hdpmsg_channels.h"

static void publish(rec_lcm *l, const char *channel, int n)
{
    size_t sealed = n < 0 ? 0
                          : robot_auth_seal(&l->auth, channel, l->out, (size_t)n, l->out_cap);
    if (!sealed || lcm_publish(l->lcm, channel, l->out, (unsigned)sealed) != 0)
        l->publish_errors++;
}

static void publish_result(rec_lcm *l)
{
    publish(l, HDPMSG_CH_RESULT,
            hdpmsg_result_t_encode(l->out, 0, (int)(l->out_cap - ROBOT_AUTH_TRAILER_BYTES),
                                   &l->result));
}

static rec_sender sender_of(const robot_auth_msg *m)
{
    return (rec_sender){m->from.id, m->from.counter, (m->from.rights & ROBOT_RIGHT_TEACH) != 0,
                        m->from.name};
}

/* A request refused by the access list is answered (its sender is known)
 * and counted as the envelope's refusals are. */
static void after_request(rec_lcm *l, const robot_auth_msg *m, int64_t forbidden_before)
{
    if (l->server->forbidden != forbidden_before)
        robot_auth_refuse(&l->auth, &m->from, ROBOT_AUTH_FORBIDDEN, m->channel);
    publish_result(l);
}

typedef void (*request_fn)(rec_server *s, const void *data, size_t bytes, const rec_sender *from, int64_t recv_ns,
                           hdpmsg_result_t *out);

/* One verified request through the server's handler, then its answer. */
static void serve(rec_lcm *l, const robot_auth_msg *m, request_fn handle)
{
    int64_t t0 = rec_now_ns(), forbidden = l->server->forbidden;
    rec_sender from = sender_of(m);
    handle(l->server, m->data, m->bytes, &from, t0, &l->result);
    after_request(l, m, forbidden);
}

static void on_bow(const robot_auth_msg *m, void *user) { serve(user, m, rec_server_handle_bow); }

static void on_cloud(const robot_auth_msg *m, void *user) { serve(user, m, rec_server_handle_cloud); }

static void on_status(const robot_auth_msg *m, void *user)
{
    rec_lcm *l = user;
    if (rec_server_status(l->server, m->data, m->bytes, &l->status) != 0)
        return; /* not a status request: nobody to answer */
    l->status.auth_accepted = (int64_t)l->auth.accepted;
    for (int v = 0; v < 8 && v < ROBOT_AUTH_VERDICTS; v++)
        l->status.auth_refused[v] = (int64_t)l->auth.refused[v];
    publish(l, HDPMSG_CH_STATUS,
            hdpmsg_model_status_t_encode(l->out, 0, (int)(l->out_cap - ROBOT_AUTH_TRAILER_BYTES),
                                         &l->status));
}

/* The largest of a result and a status with every category, and a trailer. */
static size_t out_bytes(rec_server *s)
{
    hdpmsg_model_status_t st;
    hdpmsg_result_t r;
    memset(&st, 0, sizeof st);
    memset(&r, 0, sizeof r);
    st.n_categories = (int32_t)s->cfg.core.max_categories;
    st.categories = s->cat_status;
    size_t a = (size_t)hdpmsg_model_status_t_encoded_size(&st);
    size_t b = (size_t)hdpmsg_result_t_encoded_size(&r);
    return (a > b ? a : b) + ROBOT_AUTH_TRAILER_BYTES;
}

static void auth_log(void *user, const char *line)
{
    rec_server *s = user;
    rec_say(s->log, s->log_user, "%s", line);
}

/* The envelope's view: keys from the configuration, each sender's
 * freshness from what the model directory recorded. */
static rec_status open_auth(rec_lcm *l, rec_why *why)
{
    robot_auth_why aw;
    const rec_config *c = &l->server->cfg;
    if (robot_auth_start(&l->auth, c->key, c->keyring, &aw) != ROBOT_AUTH_E_OK)
        return rec_fail(why, REC_ERR_CONFIG, "authentication: %s", aw.text);
    l->auth.log = auth_log;
    l->auth.log_user = l->server;
    l->auth.open_rights = c->open_asks ? ROBOT_RIGHT_ASK : 0;
    const rec_dedup *d = &l->server->dedup;
    for (uint32_t i = 0; i < d->n_senders; i++)
        robot_auth_restore_last(&l->auth, d->senders[i].principal, d->senders[i].counter);
    return REC_OK;
}

rec_status rec_lcm_reload_keys(rec_lcm *l, rec_why *why)
{
    const char *key;
    char ring_path[512];
    robot_auth_why aw;
    robot_auth_keyring *ring = calloc(1, sizeof *ring);
    if (!ring)
        return rec_fail(why, REC_ERR_NO_MEMORY, "keyring");
    robot_auth_paths(l->server->cfg.key, l->server->cfg.keyring, &key, ring_path, sizeof ring_path);
    robot_auth_status s = robot_auth_keyring_load(ring_path, ring, &aw);
    if (s == ROBOT_AUTH_E_OK)
        robot_auth_set_keyring(&l->auth, ring);
    free(ring);
    return s == ROBOT_AUTH_E_OK ? REC_OK : rec_fail(why, REC_ERR_CONFIG, "keyring: %s", aw.text);
}

rec_status rec_lcm_open(rec_lcm *l, rec_server *server, const char *url, rec_why *why)
{
    memset(l, 0, sizeof *l);
    l->server = server;
    rec_status rs = open_auth(l, why);
    if (rs != REC_OK)
        return rs;
    l->out_cap = out_bytes(server);
    l->out = malloc(l->out_cap);
    if (!l->out)
        return rec_fail(why, REC_ERR_NO_MEMORY, "LCM output buffer");
    l->lcm = lcm_create(url && url[0] ? url : NULL);
    if (!l->lcm) {
        rec_lcm_close(l);
        return rec_fail(why, REC_ERR_LCM, "lcm_create(%s) failed", url && url[0] ? url : "default");
    }
    if (!(l->subs[0] = robot_auth_subscribe(&l->auth, l->lcm, HDPMSG_CH_REQUEST_BOW, 0, on_bow, l)) ||
        !(l->subs[1] = robot_auth_subscribe(&l->auth, l->lcm, HDPMSG_CH_REQUEST_CLOUD, 0, on_cloud, l)) ||
        !(l->subs[2] = robot_auth_subscribe(&l->auth, l->lcm, HDPMSG_CH_STATUS_REQUEST, 0, on_status, l))) {
        rec_lcm_close(l);
        return rec_fail(why, REC_ERR_LCM, "lcm_subscribe failed");
    }
    /* Deep queues: under a flood of forged requests, each refused before any
     * decode, a real one waits its turn instead of being dropped by LCM. */
    for (int i = 0; i < 3; i++)
        lcm_subscription_set_queue_capacity(l->subs[i]->sub, REC_LCM_QUEUE);
    if ((rs = rec_fleet_lcm_open(l, why)) != REC_OK)
        rec_lcm_close(l);
    return rs;
}

int rec_lcm_serve(rec_lcm *l, int timeout_ms)
{
    int rc = rec_fleet_lcm_handle(l, rec_fleet_lcm_wait_ms(l, timeout_ms));
    rec_fleet_lcm_tick(l);
    return rc;
}

void rec_lcm_close(rec_lcm *l)
{
    rec_fleet_lcm_close(l);
    for (int i = 0; i < 3; i++)
        if (l->lcm && l->subs[i])
            robot_auth_unsubscribe(l->lcm, l->subs[i]);
    if (l->lcm)
        lcm_destroy(l->lcm);
    free(l->out);
    memset(l, 0, sizeof *l);
}
