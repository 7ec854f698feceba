/* The append-only journal of applied changes (teach, correct).
 *
 * A segment file holds records one after another, each
 *   u32 magic "HDJ1" | u32 body bytes | body | u32 CRC-32 of all before it
 * with body = u64 seq | i64 client id | i64 request id | u8 op |
 *   label[32] | u32 n | u32 ids[n] | f64 counts[n] | u32 principal |
 *   u64 counter | label2[32] | u64 version | u32 origin | u64 clock ms |
 *   u8 flags, all little-endian (magic "HDJ3", issue 31: the fleet's ops,
 *   forget, undo, rename and import, have n = 0 and an import's blob is the
 *   file blob-<seq>.hdpb beside the journal, store.h; "HDJ2" records end after
 *   the counter, "HDJ1" ones, written before authentication, after counts;
 *   both are still read).
 * Records are appended with one write and made durable with fdatasync before
 * the change is acknowledged. Reading stops at the first record that is
 * short, has a bad magic, size or checksum, or breaks the sequence: that is a
 * torn or corrupt tail, and the caller cuts the file there. */
#ifndef REC_JOURNAL_H
#define REC_JOURNAL_H

#include <stddef.h>
#include <stdint.h>

#include "change.h"
#include "status.h"

#define REC_JOURNAL_RECORD_MAX (8u + 61u + 12u * REC_MAX_WORDS + 12u + 53u + 4u) /* bytes */

/* Encodes c into buf (REC_JOURNAL_RECORD_MAX bytes is always enough);
 * returns the record's size. */
size_t rec_journal_encode(const rec_change *c, uint8_t *buf);

typedef struct rec_journal {
    int fd;         /* -1 when closed */
    uint64_t bytes; /* size of the valid records */
    uint8_t buf[REC_JOURNAL_RECORD_MAX];
} rec_journal;

/* Opens (creating) dir/name for appending after its first valid_bytes bytes,
 * cutting anything after them. */
rec_status rec_journal_open(rec_journal *j, int dirfd, const char *name, uint64_t valid_bytes,
                            rec_why *why);
/* Appends c and waits until it is on disk. On failure the file is cut back
 * to its previous size (best effort) and the change must not be acknowledged. */
rec_status rec_journal_append(rec_journal *j, const rec_change *c, rec_why *why);
void rec_journal_close(rec_journal *j);

/* Called for each valid record of a scan; a status other than REC_OK stops it. */
typedef rec_status (*rec_journal_fn)(void *user, const rec_change *c);

/* The result of a scan. */
typedef struct rec_journal_scan_info {
    uint64_t valid_bytes; /* end of the last valid record */
    uint64_t file_bytes;  /* size of the file */
    uint32_t records;     /* valid records read */
    char tail[160];       /* why reading stopped before file_bytes; "" when it did not */
} rec_journal_scan_info;

/* Reads dir/name from the start, calling fn with each valid record whose seq
 * is first_seq, first_seq + 1, ... in turn. *c and buf (REC_JOURNAL_RECORD_MAX
 * bytes) are scratch. A missing file is an empty one. */
rec_status rec_journal_scan(int dirfd, const char *name, uint64_t first_seq, rec_change *c,
                            uint8_t *buf, rec_journal_fn fn, void *user,
                            rec_journal_scan_info *info, rec_why *why);

#endif
