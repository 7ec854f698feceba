/* A change to the model: one teach or correct, or (issue 31) one forget,
 * undo, rename or category import, as journaled and replayed.
 * The live path and the journal replay both apply changes with
 * rec_change_apply, so a replayed model is the model that was acknowledged. */
#ifndef REC_CHANGE_H
#define REC_CHANGE_H

#include <stddef.h>
#include <stdint.h>

#include "hdp/hdp.h"

#define REC_MAX_WORDS 1024u /* distinct words of a view; = hdpmsg_bow_t.MAX_WORDS */

typedef enum rec_op {
    REC_OP_TEACH = 1,   /* = hdpmsg_request_header_t.OP_TEACH */
    REC_OP_ASK = 2,
    REC_OP_CORRECT = 3,
    /* the fleet's changes (fleet.h): journaled, never sent as requests */
    REC_OP_FORGET = 4,  /* label forgotten (here, or a tombstone from the fleet) */
    REC_OP_UNDO = 5,    /* label's last teach or correct taken back: journaled as its result
                         * (the category after it as a blob, or none when the undo removed
                         * it), since the core's undo record is not in snapshots */
    REC_OP_RENAME = 6,  /* label renamed to label2 */
    REC_OP_IMPORT = 7   /* a category blob from the fleet (blob) */
} rec_op;

#define REC_CHANGE_REPLACE 1u /* import: forget what this robot holds of the label first */
#define REC_CHANGE_BLOB 2u    /* the change carries a blob (an import; an undo's result) */

typedef struct rec_change {
    uint64_t seq;         /* 1, 2, ...: changes applied since the model was empty */
    int64_t client_id;
    int64_t request_id;
    uint8_t op;           /* REC_OP_TEACH or REC_OP_CORRECT */
    char label[HDP_LABEL_MAX];
    uint32_t principal;   /* who sent it (robot/auth.h); 0: unsigned or journaled before auth */
    uint64_t counter;     /* its authenticated counter: a replay of it is refused after a restart */
    /* the fleet (journal records "HDJ3"; 0 in older ones) */
    char label2[HDP_LABEL_MAX]; /* rename: the new label */
    uint64_t version;     /* the label's fleet version after this change */
    uint32_t origin;      /* principal id that made that version */
    uint64_t clock_ms;    /* hdp_set_clock time for provenance (0: unknown) */
    uint8_t flags;        /* REC_CHANGE_REPLACE */
    const uint8_t *blob;  /* import: the blob (journaled in its own file, store.h) */
    size_t blob_bytes;
    uint32_t n;           /* distinct words, 1..REC_MAX_WORDS (0 for the fleet's ops) */
    uint32_t ids[REC_MAX_WORDS];
    hdp_real counts[REC_MAX_WORDS];
} rec_change;

/* A bounded memory of applied (client id, request id) pairs, so that a retry
 * is acknowledged again and not applied twice. A ring: when full the oldest
 * pair is forgotten. Entries live in caller-supplied storage. */
typedef struct rec_dedup_entry {
    int64_t client_id;
    int64_t request_id;
    uint64_t seq; /* the change that applied it */
} rec_dedup_entry;

/* The highest counter of an applied change, per principal. */
typedef struct rec_sender_fresh {
    uint32_t principal;
    uint64_t counter;
} rec_sender_fresh;
#define REC_MAX_SENDERS 64u /* = ROBOT_AUTH_MAX_PRINCIPALS */

typedef struct rec_dedup {
    rec_dedup_entry *entries; /* [capacity] */
    uint32_t capacity;
    uint32_t count;           /* entries used, <= capacity */
    uint32_t next;            /* slot written next (the oldest when full) */
    rec_sender_fresh senders[REC_MAX_SENDERS]; /* persisted with the snapshots and the journal */
    uint32_t n_senders;
} rec_dedup;

void rec_dedup_init(rec_dedup *d, rec_dedup_entry *storage, uint32_t capacity);
void rec_dedup_clear(rec_dedup *d);
/* The entry of (client, request), or NULL. */
const rec_dedup_entry *rec_dedup_find(const rec_dedup *d, int64_t client_id, int64_t request_id);
void rec_dedup_add(rec_dedup *d, int64_t client_id, int64_t request_id, uint64_t seq);
/* Raises principal's highest applied counter to counter (principal 0 and a
 * full table are ignored: the live filter still refuses replays). */
void rec_dedup_note_sender(rec_dedup *d, uint32_t principal, uint64_t counter);
/* The i-th entry, oldest first, i < count. */
const rec_dedup_entry *rec_dedup_at(const rec_dedup *d, uint32_t i);

/* FNV-1a 64-bit hash of bytes: identifies an encoded model in status
 * messages. (Not a CRC-32: the CRC of bytes that end with their own CRC, as
 * hdp_encode's do, is the same constant for every model.) */
uint64_t rec_hash64(const void *bytes, size_t n);

/* A label's state in the fleet: the highest (version, origin) taken. */
typedef struct rec_fleet_entry {
    char label[HDP_LABEL_MAX];
    uint8_t state;      /* REC_FLEET_KNOWN or REC_FLEET_FORGOTTEN */
    uint8_t dirty;      /* changed here and not yet shared (not persisted) */
    uint64_t version;
    uint32_t origin;
    char renamed_to[HDP_LABEL_MAX];
} rec_fleet_entry;
#define REC_FLEET_KNOWN 1   /* = fleet_category_t.STATE_KNOWN */
#define REC_FLEET_FORGOTTEN 2
#define REC_FLEET_MAX 512u  /* labels (tombstones included) a robot keeps */

typedef struct rec_fleet {
    rec_fleet_entry e[REC_FLEET_MAX];
    uint32_t n;
    int last_import; /* hdp_import_action of the last import applied */
} rec_fleet;

/* The entry of label, or NULL. */
rec_fleet_entry *rec_fleet_find(rec_fleet *f, const char *label);
/* Sets label's state (adding it; the oldest tombstone makes room when full). */
rec_fleet_entry *rec_fleet_set(rec_fleet *f, const char *label, uint8_t state, uint64_t version,
                               uint32_t origin);

/* Applies c to the model (hdp_teach or hdp_correct) and, on success, records
 * it in d. On failure neither changes. */
hdp_status rec_change_apply(hdp_model *m, rec_dedup *d, const rec_change *c);
/* The same for every op, and each change's fleet state into f (NULL for a
 * recognizer outside a fleet: its forgets, undos and renames apply unshared). */
hdp_status rec_change_apply_fleet(hdp_model *m, rec_dedup *d, rec_fleet *f, const rec_change *c);

#endif
