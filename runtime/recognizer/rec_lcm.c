#include "rec_lcm.h"

#include <stdlib.h>
#include <string.h>

#include "hdpmsg_channels.h"

static void publish_result(rec_lcm *l)
{
    int n = hdpmsg_result_t_encode(l->out, 0, (int)l->out_cap, &l->result);
    if (n < 0 || lcm_publish(l->lcm, HDPMSG_CH_RESULT, l->out, (unsigned)n) != 0)
        l->publish_errors++;
}

static void on_bow(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rec_lcm *l = user;
    int64_t t0 = rec_now_ns();
    (void)channel;
    rec_server_handle_bow(l->server, rbuf->data, rbuf->data_size, t0, &l->result);
    publish_result(l);
}

static void on_cloud(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rec_lcm *l = user;
    int64_t t0 = rec_now_ns();
    (void)channel;
    rec_server_handle_cloud(l->server, rbuf->data, rbuf->data_size, t0, &l->result);
    publish_result(l);
}

static void on_status(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rec_lcm *l = user;
    (void)channel;
    if (rec_server_status(l->server, rbuf->data, rbuf->data_size, &l->status) != 0)
        return; /* not a status request: nobody to answer */
    int n = hdpmsg_model_status_t_encode(l->out, 0, (int)l->out_cap, &l->status);
    if (n < 0 || lcm_publish(l->lcm, HDPMSG_CH_STATUS, l->out, (unsigned)n) != 0)
        l->publish_errors++;
}

/* The largest of a result and a status with every category. */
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
    return a > b ? a : b;
}

rec_status rec_lcm_open(rec_lcm *l, rec_server *server, const char *url, rec_why *why)
{
    memset(l, 0, sizeof *l);
    l->server = server;
    l->out_cap = out_bytes(server);
    l->out = malloc(l->out_cap);
    if (!l->out)
        return rec_fail(why, REC_ERR_NO_MEMORY, "LCM output buffer");
    l->lcm = lcm_create(url && url[0] ? url : NULL);
    if (!l->lcm) {
        rec_lcm_close(l);
        return rec_fail(why, REC_ERR_LCM, "lcm_create(%s) failed", url && url[0] ? url : "default");
    }
    if (!lcm_subscribe(l->lcm, HDPMSG_CH_REQUEST_BOW, on_bow, l) ||
        !lcm_subscribe(l->lcm, HDPMSG_CH_REQUEST_CLOUD, on_cloud, l) ||
        !lcm_subscribe(l->lcm, HDPMSG_CH_STATUS_REQUEST, on_status, l)) {
        rec_lcm_close(l);
        return rec_fail(why, REC_ERR_LCM, "lcm_subscribe failed");
    }
    return REC_OK;
}

int rec_lcm_serve(rec_lcm *l, int timeout_ms)
{
    return lcm_handle_timeout(l->lcm, timeout_ms);
}

void rec_lcm_close(rec_lcm *l)
{
    if (l->lcm)
        lcm_destroy(l->lcm);
    free(l->out);
    memset(l, 0, sizeof *l);
}
