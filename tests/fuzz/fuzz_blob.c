/* libFuzzer target: hdp_category_import and hdp_category_blob_info (category
 * blobs from other robots, include/hdp/hdp.h "Fleet").
 * Input: one mode byte (method in the low bits; bit 7: "reseal", i.e. fix
 * the stated size and the CRC-32 first, so that mutations reach the decoder
 * behind the checksum), then blob bytes. Each input is imported into the
 * same model (taught "mug" and "cup" first). Checks that a refused blob
 * leaves the model as it was; that an accepted one is the label blob_info
 * read, a second import of it changes nothing, the category exports and its
 * export imports as unchanged, and the model answers an ask; and that a
 * shared-topic method refuses every blob. */
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_model.h"

uint32_t hdpi_crc32(const void *data, size_t bytes); /* libhdp/internal.h */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct fuzz_slot {
    hdp_model *m;
    uint8_t *base, *now, *blob;
    size_t cap, n_base;
} fuzz_slot;

static fuzz_slot slots[HDP_METHOD_COUNT];

/* The method's model, taught two labels, and its snapshot then (base). */
static fuzz_slot *slot(hdp_method method)
{
    fuzz_slot *s = &slots[method];
    if (s->m)
        return s;
    s->m = fuzz_model_new(method);
    s->cap = 1u << 22;
    s->base = malloc(s->cap);
    s->now = malloc(s->cap);
    s->blob = malloc(s->cap);
    if (!s->base || !s->now || !s->blob)
        abort();
    uint32_t ids[FUZZ_VOCAB];
    hdp_real counts[FUZZ_VOCAB];
    hdp_bow v;
    for (uint32_t k = 0; k < 4; k++) {
        fuzz_view(k, 5 + k, ids, counts, &v);
        if (hdp_teach(s->m, k % 2 ? "cup" : "mug", &v) != HDP_OK)
            abort();
    }
    s->n_base = fuzz_encode(s->m, s->base, s->cap);
    return s;
}

/* What an accepted import must be: the label blob_info read, idempotent,
 * exportable, and the model still answers. */
static void check_accepted(fuzz_slot *s, const uint8_t *in, size_t n, const hdp_import_report *rep)
{
    hdp_import_report info, again;
    uint32_t index = 0;
    if (hdp_category_blob_info(in, n, &info) != HDP_OK || strcmp(info.label, rep->label) != 0 ||
        info.blob_id != rep->blob_id || hdp_find(s->m, rep->label, &index) != HDP_OK || index != rep->index)
        abort(); /* accepted, but not what the blob says */
    size_t n1 = fuzz_encode(s->m, s->now, s->cap);
    if (hdp_category_import(s->m, in, n, &again) != HDP_OK || again.action != HDP_IMPORT_UNCHANGED)
        abort(); /* the same blob twice changed something */
    size_t b = 0;
    if (hdp_category_export(s->m, rep->label, s->blob, s->cap, &b) != HDP_OK ||
        hdp_category_import(s->m, s->blob, b, &again) != HDP_OK || again.action != HDP_IMPORT_UNCHANGED)
        abort(); /* the category's own export came back as news */
    if (fuzz_encode(s->m, s->blob, s->cap) != n1 || memcmp(s->blob, s->now, n1) != 0)
        abort(); /* an unchanged import changed the model */
    uint32_t ids[FUZZ_VOCAB], ranked[4];
    hdp_real counts[FUZZ_VOCAB], scores[4];
    hdp_bow v;
    fuzz_view(1, 5, ids, counts, &v);
    hdp_answer a = {ranked, scores, 4, 0, 0};
    (void)hdp_ask(s->m, &v, &a);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size - 1 > (1u << 22))
        return 0;
    const hdp_method method = (hdp_method)((data[0] & 0x7f) % HDP_METHOD_COUNT);
    fuzz_slot *s = slot(method);
    if (hdp_decode(s->m, s->base, s->n_base) != HDP_OK)
        abort();
    uint8_t *in = malloc(size);
    if (!in)
        abort();
    memcpy(in, data + 1, size - 1);
    if (data[0] & 0x80)
        fuzz_reseal(in, size - 1);
    hdp_import_report rep;
    const hdp_status st = hdp_category_import(s->m, in, size - 1, &rep);
    const bool shared = method == HDP_METHOD_SHARED_LDA || method == HDP_METHOD_SHARED_HDP;
    if (shared && st != HDP_ERR_NOT_PORTABLE)
        abort(); /* a shared-topic model took a category */
    if (st == HDP_OK) {
        check_accepted(s, in, size - 1, &rep);
    } else {
        const size_t n = fuzz_encode(s->m, s->now, s->cap);
        if (n != s->n_base || memcmp(s->now, s->base, n) != 0)
            abort(); /* a refused blob changed the model */
    }
    free(in);
    return 0;
}
