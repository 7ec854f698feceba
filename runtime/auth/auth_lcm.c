/* LCM glue of the authenticated envelope (robot/auth_lcm.h). */
#include "robot/auth_lcm.h"

#include <stdio.h>
#include <string.h>

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    robot_auth_sub *s = user;
    robot_auth_msg m = {.channel = channel};
    robot_auth_verdict v =
        s->unordered ? robot_auth_open_unordered(s->auth, channel, s->need, rbuf->data,
                                                 rbuf->data_size, &m.bytes, &m.from)
                     : robot_auth_open_msg(s->auth, channel, s->need, rbuf->data, rbuf->data_size,
                                           &m.bytes, &m.from);
    if (v != ROBOT_AUTH_OK)
        return;
    m.data = rbuf->data;
    s->fn(&m, s->user);
}

robot_auth_sub *robot_auth_subscribe(robot_auth *a, lcm_t *lcm, const char *channel,
                                     uint32_t need, robot_auth_handler fn, void *user)
{
    robot_auth_sub *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    *s = (robot_auth_sub){a, need ? need : robot_auth_channel_rights(channel), fn, user, NULL, 0};
    if (!(s->sub = lcm_subscribe(lcm, channel, on_raw, s))) {
        free(s);
        return NULL;
    }
    return s;
}

robot_auth_sub *robot_auth_subscribe_unordered(robot_auth *a, lcm_t *lcm, const char *channel,
                                               uint32_t need, robot_auth_handler fn, void *user)
{
    robot_auth_sub *s = robot_auth_subscribe(a, lcm, channel, need, fn, user);
    if (s)
        s->unordered = 1; /* before any message: LCM calls handlers only from lcm_handle */
    return s;
}

void robot_auth_unsubscribe(lcm_t *lcm, robot_auth_sub *s)
{
    if (s) {
        lcm_unsubscribe(lcm, s->sub);
        free(s);
    }
}

robot_auth_status robot_auth_start(robot_auth *a, const char *key_arg, const char *keyring_arg,
                                   robot_auth_why *why)
{
    const char *key;
    char ring[512];
    robot_auth_paths(key_arg, keyring_arg, &key, ring, sizeof ring);
    if (!key) {
        snprintf(why->text, sizeof why->text,
                 "no key file: pass --key FILE or set HDP_KEY (`hdp-keys init DIR` makes a "
                 "cell's keys; docs/security.md)");
        return ROBOT_AUTH_E_ARG;
    }
    robot_auth_status s = robot_auth_open(a, key, ring, why);
    if (s == ROBOT_AUTH_E_OK) {
        uint64_t now = robot_auth_clock_us();
        uint64_t floor = now > ROBOT_AUTH_START_SKEW_US ? now - ROBOT_AUTH_START_SKEW_US : 0;
        for (uint32_t i = 0; i < a->ring.n; i++)
            robot_auth_restore_last(a, a->ring.p[i].id, floor);
    }
    return s;
}
