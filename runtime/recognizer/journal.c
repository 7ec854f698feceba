#include "journal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include "bytes.h"

#define JOURNAL_MAGIC_V1 0x314a4448u /* "HDJ1": before authentication */
#define JOURNAL_MAGIC_V2 0x324a4448u /* "HDJ2": v1's body, then u32 principal | u64 counter */
#define JOURNAL_MAGIC 0x334a4448u    /* "HDJ3": v2's body, then the fleet's tail */
#define BODY_FIXED 61u               /* body bytes before the word arrays */
#define BODY_SENDER 12u              /* v2's principal and counter after them */
#define BODY_FLEET 53u               /* v3's label2[32] | u64 version | u32 origin | u64 clock ms | u8 flags */

static int is_fleet_op(uint8_t op)
{
    return op >= REC_OP_FORGET && op <= REC_OP_IMPORT;
}

static uint32_t crc_of(const uint8_t *p, size_t n)
{
    return (uint32_t)crc32(0L, p, (uInt)n);
}

size_t rec_journal_encode(const rec_change *c, uint8_t *buf)
{
    uint32_t body = BODY_FIXED + 12u * c->n + BODY_SENDER + BODY_FLEET;
    uint8_t *p = buf + 8;
    rec_put_u32(buf, JOURNAL_MAGIC);
    rec_put_u32(buf + 4, body);
    rec_put_u64(p, c->seq);
    rec_put_u64(p + 8, (uint64_t)c->client_id);
    rec_put_u64(p + 16, (uint64_t)c->request_id);
    p[24] = c->op;
    memset(p + 25, 0, HDP_LABEL_MAX);
    memcpy(p + 25, c->label, strnlen(c->label, HDP_LABEL_MAX - 1));
    rec_put_u32(p + 57, c->n);
    p += BODY_FIXED;
    for (uint32_t i = 0; i < c->n; i++, p += 4)
        rec_put_u32(p, c->ids[i]);
    for (uint32_t i = 0; i < c->n; i++, p += 8)
        rec_put_f64(p, (double)c->counts[i]);
    rec_put_u32(p, c->principal);
    rec_put_u64(p + 4, c->counter);
    p += BODY_SENDER;
    memset(p, 0, HDP_LABEL_MAX);
    memcpy(p, c->label2, strnlen(c->label2, HDP_LABEL_MAX - 1));
    rec_put_u64(p + 32, c->version);
    rec_put_u32(p + 40, c->origin);
    rec_put_u64(p + 44, c->clock_ms);
    p[52] = c->flags;
    p += BODY_FLEET;
    rec_put_u32(p, crc_of(buf, 8u + body));
    return 8u + body + 4u;
}

/* Decodes a body whose checksum was verified; "" or the reason it is inconsistent. */
static const char *decode_body(const uint8_t *p, uint32_t body, uint32_t sender_bytes,
                               uint32_t fleet_bytes, rec_change *c)
{
    c->seq = rec_get_u64(p);
    c->client_id = (int64_t)rec_get_u64(p + 8);
    c->request_id = (int64_t)rec_get_u64(p + 16);
    c->op = p[24];
    memcpy(c->label, p + 25, HDP_LABEL_MAX);
    c->n = rec_get_u32(p + 57);
    if (c->op != REC_OP_TEACH && c->op != REC_OP_CORRECT && !(fleet_bytes && is_fleet_op(c->op)))
        return "record op is not teach, correct, forget, undo, rename or import";
    if (c->label[HDP_LABEL_MAX - 1] != '\0')
        return "record label is not NUL-terminated";
    if ((c->n < 1 && !is_fleet_op(c->op)) || c->n > REC_MAX_WORDS ||
        body != BODY_FIXED + 12u * c->n + sender_bytes + fleet_bytes)
        return "record word count disagrees with its size";
    p += BODY_FIXED;
    for (uint32_t i = 0; i < c->n; i++, p += 4)
        c->ids[i] = rec_get_u32(p);
    for (uint32_t i = 0; i < c->n; i++, p += 8)
        c->counts[i] = (hdp_real)rec_get_f64(p);
    c->principal = sender_bytes ? rec_get_u32(p) : 0;
    c->counter = sender_bytes ? rec_get_u64(p + 4) : 0;
    p += sender_bytes;
    memset(c->label2, 0, HDP_LABEL_MAX);
    c->version = c->clock_ms = 0;
    c->origin = 0;
    c->flags = 0;
    c->blob = NULL;
    c->blob_bytes = 0;
    if (fleet_bytes) {
        memcpy(c->label2, p, HDP_LABEL_MAX);
        if (c->label2[HDP_LABEL_MAX - 1] != '\0')
            return "record's second label is not NUL-terminated";
        c->version = rec_get_u64(p + 32);
        c->origin = rec_get_u32(p + 40);
        c->clock_ms = rec_get_u64(p + 44);
        c->flags = p[52];
    }
    return "";
}

/* The body of a record read whole, by its magic's version. */
static const char *decode_record(const uint8_t *buf, uint32_t n, rec_change *c)
{
    uint32_t magic = rec_get_u32(buf);
    return decode_body(buf + 8, n - 12u, magic == JOURNAL_MAGIC_V1 ? 0 : BODY_SENDER,
                       magic == JOURNAL_MAGIC ? BODY_FLEET : 0, c);
}

rec_status rec_journal_open(rec_journal *j, int dirfd, const char *name, uint64_t valid_bytes,
                            rec_why *why)
{
    j->fd = openat(dirfd, name, O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (j->fd < 0)
        return rec_fail(why, REC_ERR_IO, "open journal %s: %s", name, strerror(errno));
    if (ftruncate(j->fd, (off_t)valid_bytes) != 0 || lseek(j->fd, (off_t)valid_bytes, SEEK_SET) < 0 ||
        fdatasync(j->fd) != 0) {
        int err = errno;
        rec_journal_close(j);
        return rec_fail(why, REC_ERR_IO, "cut journal %s at %llu bytes: %s", name,
                        (unsigned long long)valid_bytes, strerror(err));
    }
    j->bytes = valid_bytes;
    return REC_OK;
}

rec_status rec_journal_append(rec_journal *j, const rec_change *c, rec_why *why)
{
    size_t n = rec_journal_encode(c, j->buf);
    ssize_t w = pwrite(j->fd, j->buf, n, (off_t)j->bytes);
    if (w != (ssize_t)n || fdatasync(j->fd) != 0) {
        int err = w < 0 ? errno : (w != (ssize_t)n ? ENOSPC : errno);
        if (ftruncate(j->fd, (off_t)j->bytes) == 0)
            (void)fdatasync(j->fd);
        return rec_fail(why, REC_ERR_IO, "append to journal: %s", strerror(err));
    }
    j->bytes += n;
    return REC_OK;
}

void rec_journal_close(rec_journal *j)
{
    if (j->fd >= 0)
        close(j->fd);
    j->fd = -1;
}

/* Reads the record at pos into buf; "" or why it is not a valid record. */
static const char *read_record(int fd, uint64_t pos, uint64_t file_bytes, uint8_t *buf,
                               uint32_t *record_bytes)
{
    if (file_bytes - pos < 8)
        return "torn record header";
    if (pread(fd, buf, 8, (off_t)pos) != 8)
        return "read error";
    uint32_t body = rec_get_u32(buf + 4);
    uint32_t magic = rec_get_u32(buf);
    if (magic != JOURNAL_MAGIC && magic != JOURNAL_MAGIC_V2 && magic != JOURNAL_MAGIC_V1)
        return "bad record magic";
    if (body < BODY_FIXED || body > BODY_FIXED + 12u * REC_MAX_WORDS + BODY_SENDER + BODY_FLEET)
        return "record size out of range";
    *record_bytes = 8u + body + 4u;
    if (file_bytes - pos < *record_bytes)
        return "torn record (file ends inside it)";
    if (pread(fd, buf + 8, body + 4u, (off_t)(pos + 8)) != (ssize_t)(body + 4u))
        return "read error";
    if (crc_of(buf, 8u + body) != rec_get_u32(buf + 8 + body))
        return "record checksum mismatch";
    return "";
}

rec_status rec_journal_scan(int dirfd, const char *name, uint64_t first_seq, rec_change *c,
                            uint8_t *buf, rec_journal_fn fn, void *user,
                            rec_journal_scan_info *info, rec_why *why)
{
    memset(info, 0, sizeof *info);
    int fd = openat(dirfd, name, O_RDONLY | O_CLOEXEC);
    if (fd < 0 && errno == ENOENT)
        return REC_OK;
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0) {
        if (fd >= 0)
            close(fd);
        return rec_fail(why, REC_ERR_IO, "open journal %s: %s", name, strerror(errno));
    }
    info->file_bytes = (uint64_t)sb.st_size;
    rec_status st = REC_OK;
    uint64_t pos = 0, want = first_seq;
    while (pos < info->file_bytes && st == REC_OK) {
        uint32_t n = 0;
        const char *bad = read_record(fd, pos, info->file_bytes, buf, &n);
        if (!*bad)
            bad = decode_record(buf, n, c);
        if (!*bad && c->seq != want)
            bad = "record out of sequence";
        if (*bad) {
            snprintf(info->tail, sizeof info->tail, "%s at byte %llu of %llu", bad,
                     (unsigned long long)pos, (unsigned long long)info->file_bytes);
            break;
        }
        st = fn(user, c);
        if (st != REC_OK)
            break;
        want = c->seq + 1;
        pos += n;
        info->records++;
        info->valid_bytes = pos;
    }
    close(fd);
    return st;
}
