/* The fixed cell of the envelope's fuzz target and its seeds: two
 * principals with keys derived from their ids, so that seeds sealed by
 * gen_auth verify in fuzz_auth. */
#ifndef HDP_FUZZ_AUTH_H
#define HDP_FUZZ_AUTH_H

#include <string.h>

#include "robot/auth.h"

static const char *const FUZZ_AUTH_CHANNELS[] = {"HDP_REQUEST_BOW", "ROBOT_TASK", "HDP_RESULT", "ROBOT_SIM_CMD"};
#define FUZZ_AUTH_NCHANNELS 4u

static inline void fuzz_auth_key(robot_auth_key *k, uint32_t id)
{
    memset(k, 0, sizeof *k);
    snprintf(k->name, sizeof k->name, "p%u", id);
    k->id = id;
    for (unsigned i = 0; i < sizeof k->key; i++)
        k->key[i] = (uint8_t)(id * 31u + i);
}

/* Principal 5 may ask, teach and start tasks; principal 1 gives results. */
static inline void fuzz_auth_ring(robot_auth_keyring *r)
{
    robot_auth_key k;
    memset(r, 0, sizeof *r);
    const uint32_t ids[2] = {5, 1}, rights[2] = {ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH | ROBOT_RIGHT_TASK,
                                                 ROBOT_RIGHT_RESULT};
    for (int i = 0; i < 2; i++) {
        fuzz_auth_key(&k, ids[i]);
        robot_auth_principal *p = &r->p[r->n++];
        snprintf(p->name, sizeof p->name, "%s", k.name);
        p->id = k.id;
        p->rights = rights[i];
        memcpy(p->key, k.key, sizeof p->key);
    }
}

#endif
