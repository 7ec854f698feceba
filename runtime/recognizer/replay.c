#include "replay.h"

#include <lcm/eventlog.h>
#include <string.h>

#include "hdpmsg_channels.h"

/* One event of the log: a request verified and served, else counted. */
static void replay_event(rec_server *s, robot_auth *a, const lcm_eventlog_event_t *e,
                         rec_replay_counts *k)
{
    int bow = strcmp(e->channel, HDPMSG_CH_REQUEST_BOW) == 0;
    if (!bow && strcmp(e->channel, HDPMSG_CH_REQUEST_CLOUD) != 0)
        return;
    k->requests++;
    size_t n;
    robot_auth_sender from;
    if (robot_auth_open_msg(a, e->channel, robot_auth_channel_rights(e->channel), e->data,
                            (size_t)e->datalen, &n, &from) != ROBOT_AUTH_OK) {
        k->refused++;
        return;
    }
    rec_sender who = {from.id, from.counter, (from.rights & ROBOT_RIGHT_TEACH) != 0, from.name};
    hdpmsg_result_t r;
    if (bow)
        rec_server_handle_bow(s, e->data, n, &who, rec_now_ns(), &r);
    else
        rec_server_handle_cloud(s, e->data, n, &who, rec_now_ns(), &r);
    k->applied += r.status == HDPMSG_RESULT_T_STATUS_OK;
}

rec_status rec_replay_log(rec_server *s, robot_auth *a, const char *path, rec_replay_counts *out,
                          rec_why *why)
{
    memset(out, 0, sizeof *out);
    lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
    if (!log)
        return rec_fail(why, REC_ERR_IO, "cannot read the LCM log %s", path);
    lcm_eventlog_event_t *e;
    while ((e = lcm_eventlog_read_next_event(log))) {
        replay_event(s, a, e, out);
        lcm_eventlog_free_event(e);
    }
    lcm_eventlog_destroy(log);
    return REC_OK;
}
