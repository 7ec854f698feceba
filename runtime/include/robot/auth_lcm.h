/* The authenticated envelope on LCM (robot/auth.h): publish sealed, and
 * subscribe through a verifier that hands a handler only messages that pass
 * every check, with the trailer removed and the sender named.
 *
 * A process uses one robot_auth from one thread (every robot process handles
 * LCM on its main thread). */
#ifndef ROBOT_AUTH_LCM_H
#define ROBOT_AUTH_LCM_H

#include <lcm/lcm.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "robot/auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A verified message. */
typedef struct robot_auth_msg {
    const uint8_t *data; /* the encoded LCM message, without its trailer */
    size_t bytes;
    const char *channel;
    robot_auth_sender from;
} robot_auth_msg;

typedef void (*robot_auth_handler)(const robot_auth_msg *m, void *user);

typedef struct robot_auth_sub {
    robot_auth *auth;
    uint32_t need; /* rights of which one suffices */
    robot_auth_handler fn;
    void *user;
    lcm_subscription_t *sub;
    int unordered; /* verified with robot_auth_open_unordered */
} robot_auth_sub;

/* Subscribes fn to channel through the verifier. need 0: the channel's own
 * rights (robot_auth_channel_rights). NULL when LCM refuses. */
robot_auth_sub *robot_auth_subscribe(robot_auth *a, lcm_t *lcm, const char *channel,
                                     uint32_t need, robot_auth_handler fn, void *user);
/* Same, verified without the freshness window (robot_auth_open_unordered). */
robot_auth_sub *robot_auth_subscribe_unordered(robot_auth *a, lcm_t *lcm, const char *channel,
                                               uint32_t need, robot_auth_handler fn, void *user);
void robot_auth_unsubscribe(lcm_t *lcm, robot_auth_sub *s);

/* Publishes *msgp, an lcm-gen message of type TYPE, sealed; rc is 0 or -1. */
#define ROBOT_AUTH_PUBLISH(rc, a, lcm, channel, TYPE, msgp)                                     \
    do {                                                                                       \
        int n_ = TYPE##_encoded_size(msgp);                                                    \
        uint8_t *b_ = n_ > 0 ? (uint8_t *)malloc((size_t)n_ + ROBOT_AUTH_TRAILER_BYTES) : NULL; \
        (rc) = -1;                                                                             \
        if (b_ && TYPE##_encode(b_, 0, n_, msgp) == n_) {                                      \
            size_t s_ = robot_auth_seal((a), (channel), b_, (size_t)n_,                        \
                                        (size_t)n_ + ROBOT_AUTH_TRAILER_BYTES);                \
            (rc) = s_ && lcm_publish((lcm), (channel), b_, (unsigned)s_) == 0 ? 0 : -1;        \
        }                                                                                      \
        free(b_);                                                                              \
    } while (0)

/* Defines a robot_auth_handler NAME that decodes an lcm-gen TYPE and calls
 * FN(const robot_auth_msg *, const TYPE *, void *user); a message that does
 * not decode is dropped. */
#define ROBOT_AUTH_DECODED(NAME, TYPE, FN)                                 \
    static void NAME(const robot_auth_msg *m_, void *user_)               \
    {                                                                      \
        TYPE msg_;                                                         \
        memset(&msg_, 0, sizeof msg_); /* as lcm-gen's own stub: a failed  \
            decode's cleanup frees only what it allocated */                \
        if (TYPE##_decode(m_->data, 0, (int)m_->bytes, &msg_) < 0)         \
            return;                                                        \
        FN(m_, &msg_, user_);                                              \
        TYPE##_decode_cleanup(&msg_);                                      \
    }

/* Opens a process's view from --key / --keyring style arguments (either may
 * be NULL: robot_auth_paths). A process with no key is refused with a
 * reason that says how to make one. Messages sealed more than
 * ROBOT_AUTH_START_SKEW_US before the process started are replays to it
 * (a restarted receiver keeps no counters of its own; the recognizer also
 * restores its senders' from its journal). */
#define ROBOT_AUTH_START_SKEW_US 30000000u /* 30 s: the clocks of a cell's hosts agree better */
robot_auth_status robot_auth_start(robot_auth *a, const char *key_arg, const char *keyring_arg,
                                   robot_auth_why *why);

#ifdef __cplusplus
}
#endif
#endif /* ROBOT_AUTH_LCM_H */
