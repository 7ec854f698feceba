/* libFuzzer target: hdp_decode and hdp_snapshot_config (model snapshots,
 * include/hdp/hdp.h).
 * Input: one mode byte (method in the low bits; bit 7: "reseal", i.e. fix
 * the stated size and the CRC-32 first, so that mutations reach the decoder
 * behind the checksum), then snapshot bytes. Checks that a refused
 * snapshot leaves the model as it was, that an accepted one encodes,
 * re-decodes and answers an ask, and that the config read from a snapshot is
 * valid and, when the snapshot is accepted, the model's. */
#include <stdlib.h>
#include <string.h>

#include "fuzz_model.h"

uint32_t hdpi_crc32(const void *data, size_t bytes); /* libhdp/internal.h */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct fuzz_slot {
    hdp_model *m;
    uint8_t *before, *after;
    size_t cap, n_before; /* n_before: bytes of `before`, the model's encoding now */
} fuzz_slot;

static fuzz_slot slots[HDP_METHOD_COUNT];

static fuzz_slot *slot(hdp_method method)
{
    fuzz_slot *s = &slots[method];
    if (s->m)
        return s;
    s->m = fuzz_model_new(method);
    s->cap = 1u << 22;
    s->before = malloc(s->cap);
    s->after = malloc(s->cap);
    if (!s->before || !s->after)
        abort();
    s->n_before = fuzz_encode(s->m, s->before, s->cap);
    return s;
}

/* Field by field (a struct compare would read padding), the ask options aside:
 * a snapshot does not record them. */
static int same_config(const hdp_config *a, const hdp_config *b)
{
#define SAME(f) (a->f == b->f)
    return SAME(max_categories) && SAME(max_topics) && SAME(max_view_topics) && SAME(vocab_size) &&
           SAME(max_view_words) && SAME(max_stored_views) && SAME(alpha0) && SAME(gamma) && SAME(eta) &&
           SAME(tau0) && SAME(kappa) && SAME(estep_tolerance) && SAME(estep_max_iter) &&
           SAME(estep_prune_weight) && SAME(replay_views) && SAME(seed) && SAME(method) && SAME(gibbs_sweeps) && SAME(max_view_tokens) && SAME(replay_order) &&
           SAME(teach_passes) && SAME(rate_step) && SAME(init_mass);
#undef SAME
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size - 1 > (1u << 22))
        return 0;
    fuzz_slot *s = slot((hdp_method)((data[0] & 0x7f) % HDP_METHOD_COUNT));
    uint8_t *in = malloc(size);
    if (!in)
        abort();
    memcpy(in, data + 1, size - 1);
    if (data[0] & 0x80)
        fuzz_reseal(in, size - 1);
    hdp_config snap_cfg;
    const hdp_status cfg_st = hdp_snapshot_config(in, size - 1, &snap_cfg);
    if (cfg_st == HDP_OK && hdp_config_check(&snap_cfg) != HDP_OK)
        abort(); /* a snapshot's config that no model could take */
    hdp_status st = hdp_decode(s->m, in, size - 1);
    free(in);
    hdp_config taught;
    if (st == HDP_OK && (cfg_st != HDP_OK || hdp_model_taught(s->m, &taught, NULL) != HDP_OK ||
                         !same_config(&snap_cfg, &taught)))
        abort(); /* an accepted snapshot whose config reads back otherwise than it was taught with */
    size_t n = fuzz_encode(s->m, s->after, s->cap);
    if (st != HDP_OK) {
        if (n != s->n_before || memcmp(s->before, s->after, n) != 0)
            abort(); /* a refused snapshot changed the model */
        return 0;
    }
    if (hdp_decode(s->m, s->after, n) != HDP_OK)
        abort(); /* an accepted snapshot does not round-trip */
    uint8_t *swap = s->before; /* the model's encoding now, for the next input */
    s->before = s->after;
    s->after = swap;
    s->n_before = n;
    uint32_t ids[FUZZ_VOCAB], ranked[4];
    hdp_real counts[FUZZ_VOCAB], scores[4];
    hdp_bow v;
    fuzz_view(1, 5, ids, counts, &v);
    hdp_answer a = {ranked, scores, 4, 0, 0};
    (void)hdp_ask(s->m, &v, &a);
    return 0;
}
