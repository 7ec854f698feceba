/* The model directory: snapshots and journal segments.
 *
 *   snap-<seq>.hdps     the model after change <seq> (16 hex digits), written
 *                       to .tmp, fsync'ed, renamed, directory fsync'ed:
 *                       u32 magic "HDS1" | u32 version | u64 seq |
 *                       u32 n | n x (i64 client, i64 request, u64 seq) |
 *                       u32 m | m x (u32 principal, u64 counter) |
 *                       u32 f | f x (label[32], u8 state, u64 version,
 *                                    u32 origin, renamed_to[32]) |
 *                       u64 model bytes | hdp_encode() bytes | u32 CRC-32
 *                       (version 3; version 2, without the fleet's labels, and
 *                       version 1, without the senders either, are still read)
 *   blob-<seq>.hdpb     the category blob of import change <seq>, written
 *                       durably before its journal record; dropped with the
 *                       segments that may replay it
 *   journal-<seq>.hdpj  the changes after snapshot <seq> (see journal.h)
 *
 * Two snapshots are kept, with the journal segments from the older one on, so
 * a corrupt newest snapshot falls back to the older one plus the journal.
 * Start-up (rec_store_open) loads the newest snapshot that passes its checks
 * (a corrupt one is renamed *.corrupt; one taken with another core
 * configuration stops the start with REC_ERR_CONFIG), replays the segments after it in
 * order, cuts a torn or corrupt tail of the last segment, and, when it
 * replayed or cut anything, writes a fresh snapshot. */
#ifndef REC_STORE_H
#define REC_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "change.h"
#include "journal.h"
#include "status.h"

/* What the store persists and restores. */
typedef struct rec_state {
    hdp_model *model;
    rec_dedup *dedup;
    uint64_t seq; /* changes applied since the model was empty */
    rec_fleet *fleet; /* the fleet's labels (issue 31); NULL outside a fleet */
} rec_state;

typedef struct rec_store {
    int dirfd;
    int lockfd;            /* flock on dir/lock: one recognizer per directory */
    uint64_t snapshot_seq; /* seq of the newest snapshot on disk; 0 when none */
    uint8_t *snap_buf;     /* grows with the model at snapshot time only */
    size_t snap_cap;
    rec_change scratch;    /* replay */
    rec_journal journal;   /* the active segment */
    rec_log_fn log;
    void *log_user;
} rec_store;

/* Opens (creating) dir and restores *st from it; st->model must be freshly
 * initialised and st->dedup empty. A directory another process holds open
 * is refused (REC_ERR_IO, "in use"). */
rec_status rec_store_open(rec_store *s, const char *dir, rec_state *st, rec_log_fn log,
                          void *log_user, rec_why *why);
/* Makes c durable (journal append + fdatasync). */
rec_status rec_store_append(rec_store *s, const rec_change *c, rec_why *why);
/* Writes snapshot st->seq atomically, starts its journal segment and drops
 * files older than the previous snapshot. */
rec_status rec_store_snapshot(rec_store *s, const rec_state *st, rec_why *why);
void rec_store_close(rec_store *s);

/* Reads snapshot file dir/name into st (model, dedup, seq); on failure st is
 * unchanged: REC_ERR_CONFIG for a snapshot of another core configuration,
 * REC_ERR_CORRUPT or REC_ERR_IO otherwise. Exposed for tests and tools. */
rec_status rec_snapshot_load(int dirfd, const char *name, rec_state *st, rec_why *why);

#endif
