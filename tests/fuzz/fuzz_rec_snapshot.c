/* libFuzzer target: the recognizer's snapshot file reader (rec_snapshot_load:
 * framing, dedup table, then hdp_decode). Input: one mode byte (bit 0:
 * reseal the file's trailing CRC-32), then the file's bytes. A refused file
 * must leave the state as it was. */
#include <fcntl.h>
#include <string.h>

#include "fuzz_file.h"
#include "fuzz_rec.h"
#include "store.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static fuzz_rec_model model;
static uint8_t file[1u << 22];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size - 1 > sizeof file)
        return 0;
    size_t n = size - 1;
    memcpy(file, data + 1, n);
    if ((data[0] & 1) && n >= 4)
        fuzz_seal(file, n - 4);
    if (fuzz_write("snap", file, n) != 0)
        abort();
    fuzz_rec_reset(&model);
    rec_dedup_add(&model.dedup, 7, 7, 7);
    rec_state st = {model.m, &model.dedup, 77};
    int dirfd = open(fuzz_dir(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    rec_why why;
    rec_status rs = rec_snapshot_load(dirfd, "snap", &st, &why);
    close(dirfd);
    if (rs != REC_OK && (st.seq != 77 || model.dedup.count != 1 || hdp_num_categories(model.m) != 0))
        abort(); /* a refused snapshot changed the state */
    if (rs == REC_OK && model.dedup.count > FUZZ_DEDUP)
        abort();
    return 0;
}
