/* The fleet's bridge between a cell's LCM and an MQTT broker (issue 31,
 * docs/fleet.md). Transport glue only: it never decodes a category blob, and
 * it forwards the sealed bytes as they are, so a recognizer at another site
 * verifies the sealer of a category itself and the broker is trusted with
 * nothing but delivery.
 *
 *   up:   a category state (HDP_FLEET) sealed by one of this cell's
 *         recognizers (--local) -> topic fleet/<fleet>/category/<label>,
 *         retained, QoS 1
 *   down: a message on fleet/<fleet>/category/# that verifies against the
 *         keyring (the "share" right), whose label is its topic's and whose
 *         sealer is not local -> HDP_FLEET on the cell's LCM, and kept, so
 *         that a recognizer's HDP_FLEET_SYNC (it started) is answered with
 *         every remote state again. */
#ifndef FLEET_BRIDGE_H
#define FLEET_BRIDGE_H

#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include "robot/auth_lcm.h"

#define FLEET_BRIDGE_MAX_LOCAL 8u     /* principals of the cell whose states go up */
#define FLEET_BRIDGE_MAX_LABELS 512u  /* remote states kept for a sync */
#define FLEET_NAME_MAX 32u            /* = fleet_category_t.fleet bytes, NUL included */
#define FLEET_MSG_MAX (4u << 20)      /* bytes of one sealed state: larger is refused */

struct mosquitto;

typedef struct fleet_bridge_opts {
    const char *key, *keyring;  /* the bridge's own principal and the fleet's keyring */
    const char *fleet;
    const char *host;
    int port;
    const char *cafile;         /* the broker's CA: TLS is not optional */
    const char *user;           /* the robot's MQTT user name */
    const char *password_file;  /* its password, mode 0600 */
    const char *lcm_url;        /* "" = LCM's default */
    const char *local[FLEET_BRIDGE_MAX_LOCAL];
    uint32_t n_local;
} fleet_bridge_opts;

typedef struct fleet_kept {
    char label[32];
    uint8_t *bytes; /* sealed */
    size_t n;
} fleet_kept;

typedef struct fleet_bridge {
    fleet_bridge_opts o;
    robot_auth auth;
    lcm_t *lcm;
    robot_auth_sub *sub_fleet, *sub_sync;
    struct mosquitto *mq;
    int connected;
    time_t last_reconnect;
    char topic_prefix[96];      /* fleet/<fleet>/category/ */
    fleet_kept remote[FLEET_BRIDGE_MAX_LABELS];
    fleet_kept local[FLEET_BRIDGE_MAX_LABELS]; /* sent again after a reconnect */
    uint32_t n_remote, n_local;
    uint64_t up, down, refused, resent;
    char last_error[200];
} fleet_bridge;

/* 0, or -1 with why (200 bytes) filled. */
int fleet_bridge_open(fleet_bridge *b, const fleet_bridge_opts *o, char *why);
/* Serves both sides for up to timeout_ms; -1 on an LCM error. */
int fleet_bridge_serve(fleet_bridge *b, int timeout_ms);
void fleet_bridge_close(fleet_bridge *b);

/* "fleet/<fleet>/category/<label>" into out; 0, or -1 when it does not fit
 * or a name holds an MQTT wildcard or separator (+ # / or NUL). */
int fleet_topic(char *out, size_t cap, const char *fleet, const char *label);

#endif
