/* The recognizer on LCM: subscribes the request channels (hdpmsg_channels.h)
 * through the authenticated envelope (robot/auth_lcm.h) and publishes each
 * result, sealed, from a buffer sized at open. */
#ifndef REC_LCM_H
#define REC_LCM_H

#include <lcm/lcm.h>

#include "robot/auth_lcm.h"
#include "server.h"

#define REC_LCM_QUEUE 4096 /* messages LCM holds per request channel between two handle calls */

typedef struct rec_lcm {
    lcm_t *lcm;
    rec_server *server;
    robot_auth auth;
    robot_auth_sub *subs[3];
    hdpmsg_result_t result;
    hdpmsg_model_status_t status;
    uint8_t *out; /* encoded result or status, then its trailer */
    size_t out_cap;
    int publish_errors;
    struct rec_fleet_lcm *fleet; /* the fleet's channels (rec_fleet_lcm.c); NULL outside a fleet */
} rec_lcm;

/* url "" = LCM's default. The key and keyring come from the server's
 * configuration (robot_auth_paths); the freshness of every sender is
 * restored from what the server's model directory recorded. */
rec_status rec_lcm_open(rec_lcm *l, rec_server *server, const char *url, rec_why *why);
/* Reloads the keyring (a rotation or a revocation: SIGHUP); on failure the
 * old one stays in force. */
rec_status rec_lcm_reload_keys(rec_lcm *l, rec_why *why);
/* Serves the messages that arrive within timeout_ms; < 0 on an LCM error
 * (or an interrupting signal), else the number handled (0 or 1). */
int rec_lcm_serve(rec_lcm *l, int timeout_ms);
void rec_lcm_close(rec_lcm *l);

/* The fleet's channels (rec_fleet_lcm.c): HDP_FLEET in and out (batched),
 * HDP_FLEET_SYNC, HDP_FLEET_REQUEST and its answers. */
rec_status rec_fleet_lcm_open(rec_lcm *l, rec_why *why);
/* The longest rec_lcm_serve may wait before the fleet's next batch. */
int rec_fleet_lcm_wait_ms(rec_lcm *l, int timeout_ms);
/* lcm_handle_timeout over the requests' LCM and the fleet's own, when it has one. */
int rec_fleet_lcm_handle(rec_lcm *l, int timeout_ms);
/* Shares what changed when the batch interval has passed. */
void rec_fleet_lcm_tick(rec_lcm *l);
void rec_fleet_lcm_close(rec_lcm *l);

#endif
