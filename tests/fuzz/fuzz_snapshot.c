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
    void *arena;
    hdp_model *m;
    uint8_t *before, *after;
    size_t cap, n_before; /* n_before: bytes of `before`, the model's encoding now */
} fuzz_slot;

static fuzz_slot slots[HDP_METHOD_COUNT];

static size_t encode(const hdp_model *m, uint8_t *buf, size_t cap)
{
    size_t n = 0;
    if (hdp_encode(m, buf, cap, &n) != HDP_OK)
        abort();
    return n;
}

static fuzz_slot *slot(hdp_method method)
{
    fuzz_slot *s = &slots[method];
    if (s->arena)
        return s;
    hdp_config c;
    fuzz_core_config(&c, method);
    size_t bytes = hdp_arena_bytes(&c);
    s->arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    if (!s->arena || hdp_init(&c, s->arena, bytes, &s->m) != HDP_OK)
        abort();
    s->cap = 1u << 22;
    s->before = malloc(s->cap);
    s->after = malloc(s->cap);
    if (!s->before || !s->after)
        abort();
    s->n_before = encode(s->m, s->before, s->cap);
    return s;
}

/* Stated size (u64 at byte 8) and trailing CRC-32 made to match the bytes. */
static void reseal(uint8_t *p, size_t n)
{
    if (n < 20)
        return;
    for (int i = 0; i < 8; i++)
        p[8 + i] = (uint8_t)((uint64_t)n >> (8 * i));
    uint32_t crc = hdpi_crc32(p, n - 4);
    for (int i = 0; i < 4; i++)
        p[n - 4 + i] = (uint8_t)(crc >> (8 * i));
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
        reseal(in, size - 1);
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
    size_t n = encode(s->m, s->after, s->cap);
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
