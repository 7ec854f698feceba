/* libFuzzer target: the recognizer's journal reader (rec_journal_scan) and
 * the replay of what it accepts (rec_change_apply), as at start-up.
 * Input: one mode byte (bit 0: reseal every record's CRC-32 along its stated
 * size, so mutations reach the body decoder; bits 1-7: the first expected
 * sequence number), then the segment file's bytes. */
#include <fcntl.h>
#include <string.h>

#include "fuzz_file.h"
#include "fuzz_rec.h"
#include "journal.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static fuzz_rec_model model;
static rec_change scratch;
static uint8_t record_buf[REC_JOURNAL_RECORD_MAX];
static uint8_t file[1u << 20];

static void reseal_records(uint8_t *p, size_t n)
{
    for (size_t pos = 0; n - pos >= 12;) {
        uint32_t body = fuzz_get_u32(p + pos + 4);
        if (body > n - pos - 12)
            return;
        fuzz_seal(p + pos, 8u + body);
        pos += 12u + body;
    }
}

static rec_status replay(void *user, const rec_change *c)
{
    fuzz_rec_model *r = user;
    if (c->n < 1 || c->n > REC_MAX_WORDS || memchr(c->label, 0, HDP_LABEL_MAX) == NULL)
        abort(); /* the scan let an inconsistent record through */
    (void)rec_change_apply(r->m, &r->dedup, c);
    return REC_OK;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size - 1 > sizeof file)
        return 0;
    size_t n = size - 1;
    memcpy(file, data + 1, n);
    if (data[0] & 1)
        reseal_records(file, n);
    if (fuzz_write("journal", file, n) != 0)
        abort();
    fuzz_rec_reset(&model);
    int dirfd = open(fuzz_dir(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    rec_journal_scan_info info;
    rec_why why;
    rec_status st = rec_journal_scan(dirfd, "journal", data[0] >> 1, &scratch, record_buf, replay,
                                     &model, &info, &why);
    close(dirfd);
    if (st != REC_OK || info.valid_bytes > info.file_bytes || info.file_bytes != n ||
        (info.valid_bytes < n && !info.tail[0]))
        abort(); /* a bad tail must be reported, never be an error or be read past */
    return 0;
}
