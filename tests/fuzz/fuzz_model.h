/* The small core configuration shared by the model-snapshot fuzz target and
 * its seed generator (a snapshot of another configuration is refused before
 * anything else is read, so both sides must agree). The first byte of an
 * input picks the method; the rest is hdp_encode() bytes. */
#ifndef HDP_FUZZ_MODEL_H
#define HDP_FUZZ_MODEL_H

#include <stdint.h>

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

#endif
