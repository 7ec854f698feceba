/* The CAN MAC keys of a cell: derived (robot_can_key_derive) from the keys
 * of the principals the keyring gives the rights drive and feedback. */
#include "robot/auth.h"
#include "robot/can.h"

#include <sodium.h>
#include <stdio.h>
#include <string.h>

static robot_can_status fail(char *why, size_t cap, const char *text, const char *detail)
{
    snprintf(why, cap, "%s%s%s", text, detail ? ": " : "", detail ? detail : "");
    return ROBOT_CAN_ERR_KEY;
}

/* The one principal of the keyring, not revoked, with right (NULL: none or
 * several; *several tells which). */
static const robot_auth_principal *only_with(const robot_auth_keyring *r, uint32_t right, int *several)
{
    const robot_auth_principal *found = NULL;
    *several = 0;
    for (uint32_t i = 0; i < r->n; i++) {
        if (r->p[i].revoked || !(r->p[i].rights & right))
            continue;
        *several |= found != NULL;
        found = &r->p[i];
    }
    return *several ? NULL : found;
}

static robot_can_status derive_of(const robot_auth_keyring *r, uint32_t right, const char *name,
                                  robot_can_key *out, char *why, size_t cap)
{
    int several;
    const robot_auth_principal *p = only_with(r, right, &several);
    if (!p)
        return fail(why, cap,
                    several ? "the keyring gives more than one principal the right (a CAN frame has no room "
                              "for its sender's id)"
                            : "no principal of the keyring has the right",
                    name);
    robot_can_key_derive(p->key, out);
    return ROBOT_CAN_OK;
}

/* Checks the key file's principal is the keyring's, with own_right. */
static robot_can_status check_self(const robot_auth_key *self, const robot_auth_keyring *r, uint32_t own_right,
                                   char *why, size_t cap)
{
    const robot_auth_principal *p = robot_auth_find_id(r, self->id);
    if (!p || p->revoked || sodium_memcmp(p->key, self->key, sizeof p->key) != 0)
        return fail(why, cap, "the key file's principal is not in the keyring (revoked, or another key)",
                    self->name);
    if (!(p->rights & own_right))
        return fail(why, cap, "the key file's principal lacks the CAN right it needs (drive or feedback)",
                    self->name);
    return ROBOT_CAN_OK;
}

static robot_can_status load_both(robot_can_keys *out, const char *key_path, const char *keyring_path,
                                  uint32_t own_right, robot_auth_key *self, robot_auth_keyring *ring, char *why,
                                  size_t cap)
{
    robot_auth_why w;
    if (!key_path && own_right)
        return fail(why, cap, "no key: --key FILE or HDP_KEY (hdp-keys init DIR makes a cell's keys)", NULL);
    if ((key_path && robot_auth_key_load(key_path, self, &w) != ROBOT_AUTH_E_OK) ||
        robot_auth_keyring_load(keyring_path, ring, &w) != ROBOT_AUTH_E_OK)
        return fail(why, cap, w.text, NULL);
    robot_can_status s = own_right ? check_self(self, ring, own_right, why, cap) : ROBOT_CAN_OK;
    if (s == ROBOT_CAN_OK)
        s = derive_of(ring, ROBOT_RIGHT_DRIVE, "drive", &out->master, why, cap);
    if (s == ROBOT_CAN_OK)
        s = derive_of(ring, ROBOT_RIGHT_FEEDBACK, "feedback", &out->nodes, why, cap);
    return s;
}

robot_can_status robot_can_keys_load(robot_can_keys *out, const char *key_path, const char *keyring_path,
                                     uint32_t own_right, char *why, size_t why_cap)
{
    if (!out || !keyring_path || !why)
        return ROBOT_CAN_ERR_NULL;
    if (sodium_init() < 0)
        return fail(why, why_cap, "libsodium failed to start", NULL);
    robot_auth_key self;
    robot_auth_keyring ring; /* about 5 kB, on the stack: nothing here allocates */
    robot_can_status s = load_both(out, key_path, keyring_path, own_right, &self, &ring, why, why_cap);
    sodium_memzero(&self, sizeof self);
    sodium_memzero(&ring, sizeof ring);
    return s;
}

robot_can_status robot_can_keys_open(robot_can_keys *out, const char *key_arg, const char *keyring_arg,
                                     uint32_t own_right, char *why, size_t why_cap)
{
    char ring[512];
    const char *key;
    robot_auth_paths(key_arg, keyring_arg, &key, ring, sizeof ring);
    return robot_can_keys_load(out, key, ring, own_right, why, why_cap);
}
