/* The small core configuration shared by the model-snapshot fuzz target and
 * its seed generator (a snapshot of another configuration is refused before
 * anything else is read, so both sides must agree). The first byte of an
 * input picks the method; the rest is hdp_encode() bytes. */
#ifndef HDP_FUZZ_MODEL_H
#define HDP_FUZZ_MODEL_H

#include <stdint.h>
#include <stdlib.h>

#include "hdp/hdp.h"

#define FUZZ_VOCAB 32u

static inline void fuzz_core_config(hdp_config *c, hdp_method method)
{
    hdp_config_default(c);
    c->max_categories = 4;
    c->max_topics = 8;
    c->max_view_topics = 4;
    c->vocab_size = FUZZ_VOCAB;
    c->max_view_words = FUZZ_VOCAB;
    c->max_stored_views = 3;
    c->method = method;
}

/* A view of n words (n <= FUZZ_VOCAB) drawn from k: ids k, k+1, ... mod V. */
static inline void fuzz_view(uint32_t k, uint32_t n, uint32_t *ids, hdp_real *counts, hdp_bow *v)
{
    for (uint32_t i = 0; i < n; i++) {
        ids[i] = (k * 7u + i) % FUZZ_VOCAB;
        counts[i] = (hdp_real)(1 + (k + i) % 5);
    }
    v->ids = ids;
    v->counts = counts;
    v->n = n;
}

/* The method's model in an arena of its own (both leak: a fuzz target's
 * models live as long as it does); aborts when the core refuses. */
static inline hdp_model *fuzz_model_new(hdp_method method)
{
    hdp_config c;
    fuzz_core_config(&c, method);
    const size_t bytes = hdp_arena_bytes(&c);
    void *arena = aligned_alloc(HDP_ARENA_ALIGN, (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
    hdp_model *m = NULL;
    if (!arena || hdp_init(&c, arena, bytes, &m) != HDP_OK)
        abort();
    return m;
}

/* hdp_encode's bytes of m; aborts when they do not fit in cap. */
static inline size_t fuzz_encode(const hdp_model *m, uint8_t *buf, size_t cap)
{
    size_t n = 0;
    if (hdp_encode(m, buf, cap, &n) != HDP_OK)
        abort();
    return n;
}

uint32_t hdpi_crc32(const void *data, size_t bytes); /* libhdp/internal.h */

/* A snapshot's or blob's stated size (u64 at byte 8) and trailing CRC-32
 * made to match its n bytes, so that mutations reach the decoder behind
 * the checksum. */
static inline void fuzz_reseal(uint8_t *p, size_t n)
{
    if (n < 20)
        return;
    for (int i = 0; i < 8; i++)
        p[8 + i] = (uint8_t)((uint64_t)n >> (8 * i));
    uint32_t crc = hdpi_crc32(p, n - 4);
    for (int i = 0; i < 4; i++)
        p[n - 4 + i] = (uint8_t)(crc >> (8 * i));
}

#endif
