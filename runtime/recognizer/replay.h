/* Rebuilding a model from an lcm-logger log: every request in it is
 * verified with the cell's keyring from an empty counter state (no
 * durable counters, no start-time floor: the log is old by design) and
 * applied as the live recognizer applied it. A live recognizer that
 * already saw those messages refuses them as replays. */
#ifndef REC_REPLAY_H
#define REC_REPLAY_H

#include <stdint.h>

#include "robot/auth.h"
#include "server.h"

typedef struct rec_replay_counts {
    uint64_t requests;  /* request messages read from the log */
    uint64_t applied;   /* of which verified and answered OK */
    uint64_t refused;   /* of which refused by the envelope (unsigned, forged, replayed, ...) */
} rec_replay_counts;

/* Replays the log at path into s, verifying with a (whose counters start
 * empty). REC_ERR_IO when the log cannot be read. */
rec_status rec_replay_log(rec_server *s, robot_auth *a, const char *path, rec_replay_counts *out,
                          rec_why *why);

#endif
