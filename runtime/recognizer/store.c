#include "store.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include "bytes.h"

#define SNAP_MAGIC 0x31534448u /* "HDS1" */
#define SNAP_VERSION 3u        /* 3: the fleet's labels after the senders; 2: the senders' counters
                                  after the dedup table; 2 and 1 still read */
#define SNAP_HEAD 20u          /* magic, version, seq, dedup count */
#define DEDUP_ENTRY 24u
#define SENDER_ENTRY 12u       /* u32 principal | u64 counter */
#define FLEET_ENTRY 77u        /* label[32] | u8 state | u64 version | u32 origin | renamed_to[32] */
#define MAX_FILES 64           /* snapshots or segments considered at start-up */
#define NAME_BYTES 48

static void snap_name(char *out, uint64_t seq)
{
    snprintf(out, NAME_BYTES, "snap-%016" PRIx64 ".hdps", seq);
}

static void journal_name(char *out, uint64_t seq)
{
    snprintf(out, NAME_BYTES, "journal-%016" PRIx64 ".hdpj", seq);
}

static void blob_name(char *out, uint64_t seq)
{
    snprintf(out, NAME_BYTES, "blob-%016" PRIx64 ".hdpb", seq);
}

/* ---- listing ------------------------------------------------------------ */

typedef struct seq_list {
    uint64_t seq[MAX_FILES];
    int n;
} seq_list;

static int cmp_seq(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* The seqs of files named prefix<16 hex>suffix, ascending; stray .tmp files
 * (a snapshot write cut short) are removed. */
static rec_status list_files(int dirfd, const char *prefix, const char *suffix, seq_list *out,
                             rec_why *why)
{
    int fd = dup(dirfd);
    DIR *d = fd >= 0 ? fdopendir(fd) : NULL;
    if (!d) {
        if (fd >= 0)
            close(fd);
        return rec_fail(why, REC_ERR_IO, "list model directory: %s", strerror(errno));
    }
    rewinddir(d);
    out->n = 0;
    size_t lp = strlen(prefix), ls = strlen(suffix);
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        size_t len = strlen(e->d_name);
        if (len > 4 && strcmp(e->d_name + len - 4, ".tmp") == 0) {
            unlinkat(dirfd, e->d_name, 0);
            continue;
        }
        if (len != lp + 16 + ls || strncmp(e->d_name, prefix, lp) != 0 ||
            strcmp(e->d_name + lp + 16, suffix) != 0 || out->n == MAX_FILES)
            continue;
        char hex[17];
        memcpy(hex, e->d_name + lp, 16);
        hex[16] = '\0';
        char *end;
        uint64_t seq = strtoull(hex, &end, 16);
        if (*end == '\0')
            out->seq[out->n++] = seq;
    }
    closedir(d);
    qsort(out->seq, (size_t)out->n, sizeof out->seq[0], cmp_seq);
    return REC_OK;
}

/* ---- snapshots ---------------------------------------------------------- */

static rec_status read_file(int dirfd, const char *name, uint8_t **buf, size_t *bytes,
                            rec_why *why)
{
    int fd = openat(dirfd, name, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0) {
        if (fd >= 0)
            close(fd);
        return rec_fail(why, REC_ERR_IO, "open %s: %s", name, strerror(errno));
    }
    *bytes = (size_t)sb.st_size;
    *buf = malloc(*bytes ? *bytes : 1);
    ssize_t got = *buf ? pread(fd, *buf, *bytes, 0) : -1;
    close(fd);
    if (got != (ssize_t)*bytes) {
        free(*buf);
        return rec_fail(why, REC_ERR_IO, "read %s", name);
    }
    return REC_OK;
}

/* Checks a snapshot's framing; "" or why it is bad. */
static const char *check_snapshot(const uint8_t *b, size_t bytes, uint32_t *n_dedup,
                                  uint32_t *n_senders, uint32_t *n_fleet, uint64_t *model_bytes)
{
    if (bytes < SNAP_HEAD + 12u)
        return "shorter than its header";
    if (rec_get_u32(b) != SNAP_MAGIC)
        return "not a recognizer snapshot (bad magic)";
    uint32_t version = rec_get_u32(b + 4);
    if (version < 1u || version > SNAP_VERSION)
        return "unknown snapshot version";
    if ((uint32_t)crc32(0L, b, (uInt)(bytes - 4)) != rec_get_u32(b + bytes - 4))
        return "checksum mismatch";
    *n_dedup = rec_get_u32(b + 16);
    size_t at = SNAP_HEAD + (size_t)*n_dedup * DEDUP_ENTRY;
    if (at + 12u > bytes)
        return "dedup table runs past the end";
    *n_senders = *n_fleet = 0;
    if (version >= 2u) {
        *n_senders = rec_get_u32(b + at);
        if (*n_senders > REC_MAX_SENDERS || at + 4u + *n_senders * SENDER_ENTRY + 12u > bytes)
            return "senders table runs past the end";
        at += 4u + *n_senders * SENDER_ENTRY;
    }
    if (version >= 3u) {
        *n_fleet = rec_get_u32(b + at);
        if (*n_fleet > REC_FLEET_MAX || at + 4u + (size_t)*n_fleet * FLEET_ENTRY + 12u > bytes)
            return "fleet table runs past the end";
        at += 4u + (size_t)*n_fleet * FLEET_ENTRY;
    }
    *model_bytes = rec_get_u64(b + at);
    if (*model_bytes != bytes - at - 12u)
        return "model size disagrees with the file size";
    return "";
}

static void read_fleet(rec_fleet *f, const uint8_t *p, uint32_t n)
{
    f->n = 0;
    for (uint32_t i = 0; i < n; i++, p += FLEET_ENTRY) {
        char label[HDP_LABEL_MAX];
        memcpy(label, p, HDP_LABEL_MAX);
        label[HDP_LABEL_MAX - 1] = '\0';
        rec_fleet_entry *e = rec_fleet_set(f, label, p[32], rec_get_u64(p + 33), rec_get_u32(p + 41));
        if (e) {
            memcpy(e->renamed_to, p + 45, HDP_LABEL_MAX);
            e->renamed_to[HDP_LABEL_MAX - 1] = '\0';
        }
    }
}

static void write_fleet(const rec_fleet *f, uint8_t *p)
{
    rec_put_u32(p, f ? f->n : 0);
    p += 4;
    for (uint32_t i = 0; f && i < f->n; i++, p += FLEET_ENTRY) {
        const rec_fleet_entry *e = &f->e[i];
        memcpy(p, e->label, HDP_LABEL_MAX);
        p[32] = e->state;
        rec_put_u64(p + 33, e->version);
        rec_put_u32(p + 41, e->origin);
        memcpy(p + 45, e->renamed_to, HDP_LABEL_MAX);
    }
}

rec_status rec_snapshot_load(int dirfd, const char *name, rec_state *st, rec_why *why)
{
    uint8_t *b = NULL;
    size_t bytes = 0;
    rec_status rs = read_file(dirfd, name, &b, &bytes, why);
    if (rs != REC_OK)
        return rs;
    uint32_t n_dedup = 0, n_senders = 0, n_fleet = 0;
    uint64_t model_bytes = 0;
    const char *bad = check_snapshot(b, bytes, &n_dedup, &n_senders, &n_fleet, &model_bytes);
    size_t senders_at = SNAP_HEAD + (size_t)n_dedup * DEDUP_ENTRY + 4u;
    size_t fleet_at = senders_at + (size_t)n_senders * SENDER_ENTRY + 4u;
    size_t at = bytes - 12u - (size_t)model_bytes;
    hdp_status hs = *bad ? HDP_OK : hdp_decode(st->model, b + at + 8, (size_t)model_bytes);
    if (!*bad && hs != HDP_OK)
        bad = hdp_status_str(hs);
    if (*bad) {
        free(b);
        /* a sound model this configuration cannot hold (another V, K,
         * dictionary, method, or more than fits): not corrupt */
        const int other = hs == HDP_ERR_SNAP_CONFIG || hs == HDP_ERR_SNAP_VOCAB || hs == HDP_ERR_SNAP_TOPICS ||
                           hs == HDP_ERR_SNAP_DICTIONARY || hs == HDP_ERR_SNAP_FIT;
        return rec_fail(why, other ? REC_ERR_CONFIG : REC_ERR_CORRUPT, "snapshot %s: %s", name, bad);
    }
    st->seq = rec_get_u64(b + 8);
    rec_dedup_clear(st->dedup);
    for (uint32_t i = 0; i < n_dedup; i++) {
        const uint8_t *e = b + SNAP_HEAD + (size_t)i * DEDUP_ENTRY;
        rec_dedup_add(st->dedup, (int64_t)rec_get_u64(e), (int64_t)rec_get_u64(e + 8),
                      rec_get_u64(e + 16));
    }
    for (uint32_t i = 0; i < n_senders; i++) {
        const uint8_t *e = b + senders_at + (size_t)i * SENDER_ENTRY;
        rec_dedup_note_sender(st->dedup, rec_get_u32(e), rec_get_u64(e + 4));
    }
    if (st->fleet)
        read_fleet(st->fleet, b + fleet_at, n_fleet);
    free(b);
    return REC_OK;
}

static rec_status encode_snapshot(rec_store *s, const rec_state *st, size_t *bytes, rec_why *why)
{
    size_t model = hdp_encoded_bytes(st->model);
    size_t senders_at = SNAP_HEAD + (size_t)st->dedup->count * DEDUP_ENTRY;
    size_t fleet_at = senders_at + 4u + (size_t)st->dedup->n_senders * SENDER_ENTRY;
    size_t at = fleet_at + 4u + (st->fleet ? (size_t)st->fleet->n * FLEET_ENTRY : 0);
    *bytes = at + 8u + model + 4u;
    if (*bytes > s->snap_cap) {
        uint8_t *nb = realloc(s->snap_buf, *bytes);
        if (!nb)
            return rec_fail(why, REC_ERR_NO_MEMORY, "snapshot buffer of %zu bytes", *bytes);
        s->snap_buf = nb;
        s->snap_cap = *bytes;
    }
    uint8_t *b = s->snap_buf;
    rec_put_u32(b, SNAP_MAGIC);
    rec_put_u32(b + 4, SNAP_VERSION);
    rec_put_u64(b + 8, st->seq);
    rec_put_u32(b + 16, st->dedup->count);
    for (uint32_t i = 0; i < st->dedup->count; i++) {
        const rec_dedup_entry *e = rec_dedup_at(st->dedup, i);
        uint8_t *p = b + SNAP_HEAD + (size_t)i * DEDUP_ENTRY;
        rec_put_u64(p, (uint64_t)e->client_id);
        rec_put_u64(p + 8, (uint64_t)e->request_id);
        rec_put_u64(p + 16, e->seq);
    }
    rec_put_u32(b + senders_at, st->dedup->n_senders);
    for (uint32_t i = 0; i < st->dedup->n_senders; i++) {
        uint8_t *p = b + senders_at + 4u + (size_t)i * SENDER_ENTRY;
        rec_put_u32(p, st->dedup->senders[i].principal);
        rec_put_u64(p + 4, st->dedup->senders[i].counter);
    }
    write_fleet(st->fleet, b + fleet_at);
    rec_put_u64(b + at, (uint64_t)model);
    size_t written = 0;
    hdp_status hs = hdp_encode(st->model, b + at + 8, model, &written);
    if (hs != HDP_OK || written != model)
        return rec_fail(why, REC_ERR_CORE, "hdp_encode: %s", hdp_status_str(hs));
    rec_put_u32(b + *bytes - 4, (uint32_t)crc32(0L, b, (uInt)(*bytes - 4)));
    return REC_OK;
}

static rec_status write_durably(int dirfd, const char *name, const uint8_t *b, size_t bytes,
                                rec_why *why)
{
    char tmp[NAME_BYTES + 4];
    snprintf(tmp, sizeof tmp, "%s.tmp", name);
    int fd = openat(dirfd, tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    int ok = fd >= 0 && write(fd, b, bytes) == (ssize_t)bytes && fsync(fd) == 0;
    int err = errno;
    if (fd >= 0)
        close(fd);
    ok = ok && renameat(dirfd, tmp, dirfd, name) == 0 && fsync(dirfd) == 0;
    if (!ok) {
        err = err ? err : errno;
        unlinkat(dirfd, tmp, 0);
        return rec_fail(why, REC_ERR_IO, "write snapshot %s: %s", name, strerror(err));
    }
    return REC_OK;
}

/* Keeps the two newest snapshots and the segments from the older one on. */
static void drop_old_files(rec_store *s)
{
    seq_list snaps, segs;
    if (list_files(s->dirfd, "snap-", ".hdps", &snaps, NULL) != REC_OK || snaps.n < 2 ||
        list_files(s->dirfd, "journal-", ".hdpj", &segs, NULL) != REC_OK)
        return;
    uint64_t keep = snaps.seq[snaps.n - 2];
    char name[NAME_BYTES];
    for (int i = 0; i < snaps.n - 2; i++) {
        snap_name(name, snaps.seq[i]);
        unlinkat(s->dirfd, name, 0);
    }
    for (int i = 0; i < segs.n; i++) {
        if (segs.seq[i] >= keep)
            continue;
        journal_name(name, segs.seq[i]);
        unlinkat(s->dirfd, name, 0);
    }
    seq_list blobs; /* an import's blob is needed while its change may be replayed */
    if (list_files(s->dirfd, "blob-", ".hdpb", &blobs, NULL) == REC_OK)
        for (int i = 0; i < blobs.n; i++)
            if (blobs.seq[i] <= keep) {
                blob_name(name, blobs.seq[i]);
                unlinkat(s->dirfd, name, 0);
            }
    fsync(s->dirfd);
}

rec_status rec_store_snapshot(rec_store *s, const rec_state *st, rec_why *why)
{
    size_t bytes;
    char name[NAME_BYTES];
    rec_status rs = encode_snapshot(s, st, &bytes, why);
    snap_name(name, st->seq);
    if (rs == REC_OK)
        rs = write_durably(s->dirfd, name, s->snap_buf, bytes, why);
    if (rs != REC_OK)
        return rs;
    rec_journal_close(&s->journal);
    journal_name(name, st->seq);
    rs = rec_journal_open(&s->journal, s->dirfd, name, 0, why);
    if (rs == REC_OK && fsync(s->dirfd) != 0)
        rs = rec_fail(why, REC_ERR_IO, "fsync model directory: %s", strerror(errno));
    if (rs != REC_OK)
        return rs;
    s->snapshot_seq = st->seq;
    drop_old_files(s);
    return REC_OK;
}

/* ---- start-up ----------------------------------------------------------- */

/* Loads the newest good snapshot; a bad one is renamed *.corrupt. *fell_back
 * tells whether one was skipped. With none good, st stays the empty model. */
static rec_status load_newest(rec_store *s, rec_state *st, int *fell_back, rec_why *why)
{
    seq_list snaps;
    rec_status rs = list_files(s->dirfd, "snap-", ".hdps", &snaps, why);
    *fell_back = 0;
    for (int i = snaps.n - 1; rs == REC_OK && i >= 0; i--) {
        char name[NAME_BYTES], bad[NAME_BYTES + 8];
        rec_why w;
        snap_name(name, snaps.seq[i]);
        rs = rec_snapshot_load(s->dirfd, name, st, &w);
        if (rs == REC_OK) {
            s->snapshot_seq = st->seq;
            rec_say(s->log, s->log_user, "loaded %s (%" PRIu64 " changes)", name, st->seq);
            return REC_OK;
        }
        if (rs == REC_ERR_CONFIG) /* a good model of another configuration: keep it, stop */
            return rec_fail(why, rs, "%s; start with the configuration it was taken with", w.text);
        rs = REC_OK;
        snprintf(bad, sizeof bad, "%s.corrupt", name);
        renameat(s->dirfd, name, s->dirfd, bad);
        rec_say(s->log, s->log_user, "%s; renamed to %s, falling back", w.text, bad);
        *fell_back = 1;
    }
    return rs;
}

typedef struct replay_ctx {
    rec_store *s;
    rec_state *st;
    rec_why *why;
    uint32_t applied;
} replay_ctx;

static rec_status replay_one(void *user, const rec_change *cc)
{
    replay_ctx *r = user;
    rec_change *c = (rec_change *)cc; /* the store's scratch: the blob is attached here */
    uint8_t *blob = NULL;
    if (c->seq <= r->st->seq)
        return REC_OK; /* already in the snapshot */
    if (c->op == REC_OP_IMPORT || (c->flags & REC_CHANGE_BLOB)) {
        char name[NAME_BYTES];
        blob_name(name, c->seq);
        rec_status rs = read_file(r->s->dirfd, name, &blob, &c->blob_bytes, r->why);
        if (rs != REC_OK)
            return rs;
        c->blob = blob;
    }
    hdp_status hs = rec_change_apply_fleet(r->st->model, r->st->dedup, r->st->fleet, c);
    free(blob);
    c->blob = NULL;
    if (hs != HDP_OK)
        return rec_fail(r->why, REC_ERR_CORE, "journal change %" PRIu64 " does not apply: %s",
                        c->seq, hdp_status_str(hs));
    r->st->seq = c->seq;
    r->applied++;
    return REC_OK;
}

static rec_status cut_file(rec_store *s, const char *name, uint64_t bytes, rec_why *why)
{
    int fd = openat(s->dirfd, name, O_WRONLY | O_CLOEXEC);
    int ok = fd >= 0 && ftruncate(fd, (off_t)bytes) == 0 && fsync(fd) == 0;
    int err = errno;
    if (fd >= 0)
        close(fd);
    return ok ? REC_OK : rec_fail(why, REC_ERR_IO, "cut %s: %s", name, strerror(err));
}

/* Replays the segments after st->seq in order (segment X holds changes X+1,
 * X+2, ...); cuts a bad tail of the last one. A bad tail anywhere else, or a
 * gap between segments, means acknowledged changes are lost: an error. */
static rec_status replay(rec_store *s, rec_state *st, uint32_t *applied, int *cut, rec_why *why)
{
    seq_list segs;
    rec_status rs = list_files(s->dirfd, "journal-", ".hdpj", &segs, why);
    replay_ctx r = {s, st, why, 0};
    *cut = 0;
    for (int i = 0; rs == REC_OK && i < segs.n; i++) {
        char name[NAME_BYTES];
        rec_journal_scan_info info;
        journal_name(name, segs.seq[i]);
        if (i + 1 < segs.n && segs.seq[i + 1] <= st->seq)
            continue; /* wholly inside the snapshot */
        if (segs.seq[i] > st->seq) {
            rs = rec_fail(why, REC_ERR_CORRUPT,
                          "%s starts after change %" PRIu64 ": changes in between are missing",
                          name, st->seq);
            break;
        }
        rs = rec_journal_scan(s->dirfd, name, segs.seq[i] + 1, &s->scratch, s->journal.buf,
                              replay_one, &r, &info, why);
        if (rs != REC_OK || !info.tail[0])
            continue;
        if (i + 1 < segs.n)
            return rec_fail(why, REC_ERR_CORRUPT, "%s: %s, and later segments exist", name,
                            info.tail);
        rec_say(s->log, s->log_user, "%s: %s; cut to %" PRIu64 " bytes", name, info.tail,
                info.valid_bytes);
        *cut = 1;
        rs = cut_file(s, name, info.valid_bytes, why);
    }
    *applied = r.applied;
    return rs;
}

/* A new model directory's own name must be durable before the first change
 * in it is acknowledged: POSIX makes only an fsync of the parent promise that
 * (ext4 happens to commit it with the first file's fsync; docs/reliability.md). */
static int sync_parent(const char *dir)
{
    char parent[PATH_MAX];
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/')
        n--;
    while (n > 0 && dir[n - 1] != '/')
        n--;
    if (n == 0)
        snprintf(parent, sizeof parent, ".");
    else if (snprintf(parent, sizeof parent, "%.*s", (int)n, dir) >= (int)sizeof parent) {
        errno = ENAMETOOLONG;
        return -1;
    }
    int fd = open(parent, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    int rc = fd >= 0 ? fsync(fd) : -1;
    if (fd >= 0) {
        int err = errno;
        close(fd);
        errno = err;
    }
    return rc;
}

rec_status rec_store_open(rec_store *s, const char *dir, rec_state *st, rec_log_fn log,
                          void *log_user, rec_why *why)
{
    memset(s, 0, sizeof *s);
    s->dirfd = -1;
    s->lockfd = -1;
    s->journal.fd = -1;
    s->log = log;
    s->log_user = log_user;
    if (mkdir(dir, 0755) == 0) {
        if (sync_parent(dir) != 0)
            return rec_fail(why, REC_ERR_IO, "fsync the directory holding %s: %s", dir, strerror(errno));
    } else if (errno != EEXIST) {
        return rec_fail(why, REC_ERR_IO, "create model directory %s: %s", dir, strerror(errno));
    }
    s->dirfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (s->dirfd < 0)
        return rec_fail(why, REC_ERR_IO, "open model directory %s: %s", dir, strerror(errno));
    s->lockfd = openat(s->dirfd, "lock", O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (s->lockfd < 0 || flock(s->lockfd, LOCK_EX | LOCK_NB) != 0) {
        int err = errno;
        rec_store_close(s);
        return rec_fail(why, REC_ERR_IO, "model directory %s: %s", dir,
                        err == EWOULDBLOCK ? "in use by another recognizer" : strerror(err));
    }
    int fell_back = 0, cut = 0;
    uint32_t applied = 0;
    rec_status rs = load_newest(s, st, &fell_back, why);
    if (rs == REC_OK)
        rs = replay(s, st, &applied, &cut, why);
    if (rs == REC_OK && applied)
        rec_say(s->log, s->log_user, "replayed %u journal changes, now at change %" PRIu64, applied,
                st->seq);
    if (rs == REC_OK && (applied || cut || fell_back))
        rs = rec_store_snapshot(s, st, why);
    else if (rs == REC_OK) {
        char name[NAME_BYTES];
        journal_name(name, st->seq);
        rs = rec_journal_open(&s->journal, s->dirfd, name, 0, why);
        if (rs == REC_OK && fsync(s->dirfd) != 0) /* the segment's name must survive too */
            rs = rec_fail(why, REC_ERR_IO, "fsync model directory: %s", strerror(errno));
    }
    if (rs != REC_OK)
        rec_store_close(s);
    return rs;
}

rec_status rec_store_append(rec_store *s, const rec_change *c, rec_why *why)
{
    if (c->op == REC_OP_IMPORT || (c->flags & REC_CHANGE_BLOB)) { /* on disk before the record naming it */
        char name[NAME_BYTES];
        blob_name(name, c->seq);
        rec_status rs = write_durably(s->dirfd, name, c->blob, c->blob_bytes, why);
        if (rs != REC_OK)
            return rs;
    }
    return rec_journal_append(&s->journal, c, why);
}

void rec_store_close(rec_store *s)
{
    rec_journal_close(&s->journal);
    if (s->lockfd >= 0)
        close(s->lockfd); /* releases the flock */
    if (s->dirfd >= 0)
        close(s->dirfd);
    s->lockfd = -1;
    s->dirfd = -1;
    free(s->snap_buf);
    s->snap_buf = NULL;
    s->snap_cap = 0;
}
