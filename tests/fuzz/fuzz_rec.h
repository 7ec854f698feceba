/* What the recognizer-file fuzz targets share with their seed generator: a
 * model of the small fuzz configuration with its dedup table, and the
 * CRC-32 (zlib) that seals the journal's records and the snapshot file. */
#ifndef HDP_FUZZ_REC_H
#define HDP_FUZZ_REC_H

#include <stdlib.h>
#include <zlib.h>

#include "change.h"
#include "fuzz_model.h"

#define FUZZ_DEDUP 16u

typedef struct fuzz_rec_model {
    void *arena;
    size_t arena_bytes;
    hdp_config cfg;
    rec_dedup_entry storage[FUZZ_DEDUP];
    rec_dedup dedup;
    hdp_model *m;
} fuzz_rec_model;

/* (Re)initialises r to an empty model and dedup table. */
static inline void fuzz_rec_reset(fuzz_rec_model *r)
{
    if (!r->arena) {
        fuzz_core_config(&r->cfg, HDP_METHOD_LOCAL_HDP);
        r->arena_bytes = hdp_arena_bytes(&r->cfg);
        r->arena = aligned_alloc(HDP_ARENA_ALIGN, (r->arena_bytes + HDP_ARENA_ALIGN - 1) /
                                                      HDP_ARENA_ALIGN * HDP_ARENA_ALIGN);
        if (!r->arena)
            abort();
    }
    if (hdp_init(&r->cfg, r->arena, r->arena_bytes, &r->m) != HDP_OK)
        abort();
    rec_dedup_init(&r->dedup, r->storage, FUZZ_DEDUP);
}

static inline void fuzz_put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static inline uint32_t fuzz_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Writes the CRC-32 of p[0..n) at p + n. */
static inline void fuzz_seal(uint8_t *p, size_t n)
{
    fuzz_put_u32(p + n, (uint32_t)crc32(0L, p, (uInt)n));
}

#endif
