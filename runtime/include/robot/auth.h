/* Who may talk to the robot: principals, their keys, the cell's access list,
 * and the authenticated envelope every state-changing LCM message travels in.
 *
 * A principal is a process, a person or a tool (recognizer, scene,
 * controller, sim, teacher, the demo's scripted user, a tablet). Each has a
 * 32-byte secret key in its own key file; the cell's keyring holds, for each
 * principal, its id, what it may do (its rights) and its key, for the
 * processes that verify it. Both files are refused unless only their owner
 * can read them (docs/security.md).
 *
 * A sealed message is the encoded LCM message followed by a trailer of
 * ROBOT_AUTH_TRAILER_BYTES bytes, all little-endian:
 *
 *   [0..3]   magic "HDA1"
 *   [4..7]   principal id (u32, not 0)
 *   [8..15]  counter (u64): rises with every message of that principal
 *   [16..23] the channel's id: BLAKE2b-64 of the channel name
 *   [24..55] tag: HMAC-SHA-512-256 (libsodium crypto_auth) under the
 *            principal's key over  u8 len(channel) | channel | message |
 *            trailer[0..23]
 *
 * LCM's generated decoders read a message from the start of the buffer and
 * ignore what follows, so lcm-spy and lcm-logger logs still show the
 * messages. Verification is bounded before anything is decoded: a length
 * and magic check, a table lookup, two compares, a window search, then one
 * HMAC over the message (docs/security.md has the order and the costs).
 *
 * The counter is the sender's realtime clock in microseconds, forced to rise
 * by at least 1 per message, so a restarted sender needs no stored state. A
 * receiver keeps, per principal, the ROBOT_AUTH_WINDOW highest counters it
 * accepted and a floor below which everything is a replay; messages that
 * cross each other in flight (two LCM sockets of one process) are accepted
 * in either order. */
#ifndef ROBOT_AUTH_H
#define ROBOT_AUTH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ROBOT_AUTH_KEY_BYTES 32u      /* = crypto_auth_KEYBYTES */
#define ROBOT_AUTH_TAG_BYTES 32u      /* = crypto_auth_BYTES */
#define ROBOT_AUTH_TRAILER_BYTES 56u  /* magic, principal, counter, channel id, tag */
#define ROBOT_AUTH_NAME_MAX 32u       /* bytes of a principal's name, NUL included */
#define ROBOT_AUTH_MAX_PRINCIPALS 64u /* principals a keyring holds */
#define ROBOT_AUTH_WINDOW 32u         /* accepted counters remembered per principal */
#define ROBOT_AUTH_CHANNEL_MAX 64u    /* bytes of a channel name, NUL included */

/* What a principal may do: one bit per right. A channel needs one of its
 * rights (robot_auth_channel_rights); the recognizer further needs
 * ROBOT_RIGHT_TEACH for a teach or correct on its request channels. */
typedef enum robot_right {
    ROBOT_RIGHT_ASK = 1u << 0,      /* ask the recognizer, ask its status */
    ROBOT_RIGHT_TEACH = 1u << 1,    /* teach, correct, teach by object */
    ROBOT_RIGHT_TASK = 1u << 2,     /* start a task (ROBOT_TASK) */
    ROBOT_RIGHT_SIM = 1u << 3,      /* sim commands (place, grasp, release) */
    ROBOT_RIGHT_LOOK = 1u << 4,     /* point the side camera (ROBOT_LOOK) */
    ROBOT_RIGHT_RESULT = 1u << 5,   /* the recognizer's answers and status */
    ROBOT_RIGHT_OBJECTS = 1u << 6,  /* the scene's object and fusion lists */
    ROBOT_RIGHT_SENSE = 1u << 7,    /* the sim's clouds and state */
    ROBOT_RIGHT_STATUS = 1u << 8,   /* the controller's task status */
    ROBOT_RIGHT_DRIVE = 1u << 9,    /* CAN: COMMAND and SYNC frames (the controller) */
    ROBOT_RIGHT_FEEDBACK = 1u << 10, /* CAN: STATE frames (the drives) */
    ROBOT_RIGHT_SHARE = 1u << 11     /* a fleet's categories and tombstones (HDP_FLEET) */
} robot_right;
#define ROBOT_RIGHT_COUNT 12u

/* Why a message was refused; ROBOT_AUTH_OK when it was not. */
typedef enum robot_auth_verdict {
    ROBOT_AUTH_OK = 0,
    ROBOT_AUTH_UNSIGNED,      /* no trailer (or shorter than one) */
    ROBOT_AUTH_UNKNOWN_KEY,   /* a principal id the keyring does not hold */
    ROBOT_AUTH_REVOKED,       /* a principal the keyring marks revoked */
    ROBOT_AUTH_WRONG_CHANNEL, /* sealed for another channel */
    ROBOT_AUTH_FORBIDDEN,     /* the access list does not allow it for that operation */
    ROBOT_AUTH_REPLAYED,      /* a counter at or below what was already accepted */
    ROBOT_AUTH_TAMPERED,      /* the tag does not match the bytes */
    ROBOT_AUTH_VERDICTS
} robot_auth_verdict;

/* Errors of the key files and the keyring. */
typedef enum robot_auth_status {
    ROBOT_AUTH_E_OK = 0,
    ROBOT_AUTH_E_IO,         /* missing or unreadable file */
    ROBOT_AUTH_E_MODE,       /* readable by group or others */
    ROBOT_AUTH_E_FORMAT,     /* a malformed line */
    ROBOT_AUTH_E_FULL,       /* more than ROBOT_AUTH_MAX_PRINCIPALS */
    ROBOT_AUTH_E_CRYPTO,     /* libsodium could not start */
    ROBOT_AUTH_E_ARG         /* an argument out of range */
} robot_auth_status;

/* A reason, for a status: which file, which line, what was wrong. */
typedef struct robot_auth_why {
    char text[200];
} robot_auth_why;

/* One principal's secret key, as its key file holds it. */
typedef struct robot_auth_key {
    char name[ROBOT_AUTH_NAME_MAX];
    uint32_t id;
    uint8_t key[ROBOT_AUTH_KEY_BYTES];
} robot_auth_key;

/* One line of the keyring. */
typedef struct robot_auth_principal {
    char name[ROBOT_AUTH_NAME_MAX];
    uint32_t id;
    uint32_t rights;  /* robot_right bits */
    int revoked;      /* its messages are refused; its id is never reused */
    uint8_t key[ROBOT_AUTH_KEY_BYTES];
} robot_auth_principal;

typedef struct robot_auth_keyring {
    robot_auth_principal p[ROBOT_AUTH_MAX_PRINCIPALS];
    uint32_t n;
} robot_auth_keyring;

/* The freshness a receiver keeps per principal. */
typedef struct robot_auth_fresh {
    uint64_t floor;                     /* every counter <= floor is a replay */
    uint64_t seen[ROBOT_AUTH_WINDOW];   /* the highest accepted counters above floor */
    uint32_t n_seen;
} robot_auth_fresh;

/* Who sent a verified message. */
typedef struct robot_auth_sender {
    uint32_t id;         /* 0: unsigned, let through by the open rights */
    uint32_t rights;
    uint64_t counter;
    const char *name;    /* the keyring's name, "anyone" when unsigned */
} robot_auth_sender;

/* Called once per sender with a line saying why its message was refused. */
typedef void (*robot_auth_log_fn)(void *user, const char *line);

/* One process's view of the cell: its own key, the keyring it verifies
 * with, and the receivers' freshness and counts. Plain data, no heap. */
typedef struct robot_auth {
    robot_auth_key self;
    robot_auth_keyring ring;
    robot_auth_fresh fresh[ROBOT_AUTH_MAX_PRINCIPALS]; /* by ring slot */
    uint64_t last_counter;                  /* the last counter this process sealed with
                                             * (sealing is thread-safe; verifying is one thread's) */
    uint32_t open_rights;                   /* rights granted to unsigned messages (0) */
    uint64_t accepted;
    uint64_t refused[ROBOT_AUTH_VERDICTS];  /* by verdict; [ROBOT_AUTH_OK] unused */
    uint8_t logged[ROBOT_AUTH_MAX_PRINCIPALS + 1]; /* by ring slot; [MAX]: unsigned or unknown */
    robot_auth_log_fn log;
    void *log_user;
} robot_auth;

/* Reads a key file (refused when group or others may read it). */
robot_auth_status robot_auth_key_load(const char *path, robot_auth_key *out, robot_auth_why *why);
/* Writes one, mode 0600, atomically (a temporary file renamed over path). */
robot_auth_status robot_auth_key_save(const char *path, const robot_auth_key *k,
                                      robot_auth_why *why);
/* Reads a keyring (the same mode rule); on failure *out is unchanged. */
robot_auth_status robot_auth_keyring_load(const char *path, robot_auth_keyring *out,
                                          robot_auth_why *why);
robot_auth_status robot_auth_keyring_save(const char *path, const robot_auth_keyring *r,
                                          robot_auth_why *why);
/* The entry of a name or an id, or NULL. */
robot_auth_principal *robot_auth_find_name(robot_auth_keyring *r, const char *name);
const robot_auth_principal *robot_auth_find_id(const robot_auth_keyring *r, uint32_t id);

/* Rights as text: "ask,teach,task"; robot_auth_rights_parse returns -1 for
 * an unknown word. */
int robot_auth_rights_parse(const char *text, uint32_t *rights);
void robot_auth_rights_format(uint32_t rights, char *buf, size_t cap);
/* The rights that may publish on channel (any one of them suffices); 0 for a
 * channel the cell does not know, which nobody may publish on. */
uint32_t robot_auth_channel_rights(const char *channel);
const char *robot_auth_verdict_str(robot_auth_verdict v);
const char *robot_auth_status_str(robot_auth_status s);

/* Starts a process's view: self (may be NULL for a process that only
 * verifies) and the keyring are copied. */
robot_auth_status robot_auth_init(robot_auth *a, const robot_auth_key *self,
                                  const robot_auth_keyring *ring);
/* Loads the key file and the keyring (robot_auth_paths) and starts a view. */
robot_auth_status robot_auth_open(robot_auth *a, const char *key_path, const char *keyring_path,
                                  robot_auth_why *why);
/* Replaces the keyring (a rotation or revocation), keeping each remaining
 * principal's freshness by id. */
void robot_auth_set_keyring(robot_auth *a, const robot_auth_keyring *ring);

/* Appends the trailer to the n bytes of msg in buf (cap bytes, at least
 * n + ROBOT_AUTH_TRAILER_BYTES); returns the sealed size, 0 when it does not
 * fit or the process has no key. */
size_t robot_auth_seal(robot_auth *a, const char *channel, uint8_t *buf, size_t n, size_t cap);
/* Same, with an explicit counter (tests, the attacker bench's replays). */
size_t robot_auth_seal_counter(const robot_auth_key *k, uint64_t counter, const char *channel,
                               uint8_t *buf, size_t n, size_t cap);

/* Verifies a received message: on ROBOT_AUTH_OK, *msg_bytes is the message
 * without its trailer and *from who sent it, and the counter is recorded; on
 * any other verdict nothing is recorded but the refusal count (and one log
 * line for the first refusal of a sender). need: the rights of which one
 * suffices (robot_auth_channel_rights(channel) for a plain subscriber). */
robot_auth_verdict robot_auth_open_msg(robot_auth *a, const char *channel, uint32_t need,
                                       const uint8_t *data, size_t bytes, size_t *msg_bytes,
                                       robot_auth_sender *from);
/* Every check of robot_auth_open_msg but freshness, and nothing recorded
 * but counts: for a message whose payload carries its own order and whose
 * second arrival changes nothing (a fleet's category states, retained by an
 * MQTT broker for hours: each label's version decides, docs/fleet.md). */
robot_auth_verdict robot_auth_open_unordered(robot_auth *a, const char *channel, uint32_t need,
                                             const uint8_t *data, size_t bytes, size_t *msg_bytes,
                                             robot_auth_sender *from);
/* Counts and logs a refusal decided above this layer (the recognizer's
 * per-operation check). */
void robot_auth_refuse(robot_auth *a, const robot_auth_sender *from, robot_auth_verdict v,
                       const char *what);

/* Freshness kept durably by a receiver (the recognizer's journal): the
 * highest counter accepted from principal id, and a restore of it. */
uint64_t robot_auth_last(const robot_auth *a, uint32_t id);
void robot_auth_restore_last(robot_auth *a, uint32_t id, uint64_t counter);

/* "accepted A, refused R (unsigned u, unknown key k, ...)" into buf. */
void robot_auth_summary(const robot_auth *a, char *buf, size_t cap);
/* Refusals of every verdict, summed. */
uint64_t robot_auth_refused_total(const robot_auth *a);

/* The clock counters come from: CLOCK_REALTIME, microseconds. */
uint64_t robot_auth_clock_us(void);

/* The window filter alone: 1 when counter is fresh (and records it). */
int robot_auth_fresh_take(robot_auth_fresh *f, uint64_t counter);

/* Where a process finds its files: key_arg, else $HDP_KEY; the keyring is
 * keyring_arg, else $HDP_KEYRING, else "keyring" beside the key file.
 * *key_path is NULL when no key is given. */
void robot_auth_paths(const char *key_arg, const char *keyring_arg, const char **key_path,
                      char *keyring_path, size_t cap);

#ifdef __cplusplus
}
#endif
#endif /* ROBOT_AUTH_H */
