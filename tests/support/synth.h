/* Synthetic bags of words from known topic mixtures, for tests and benchmarks.
 * A topic is a word distribution; a "shape" is a mixture of topics; a view is
 * drawn token by token from a shape's mixture (jittered per view). */
#ifndef HDP_TESTS_SYNTH_H
#define HDP_TESTS_SYNTH_H

#include "hdp/hdp.h"

#define SYNTH_MAX_WORDS 2000u
#define SYNTH_MAX_MIX 4u

typedef struct synth_world {
    uint32_t vocab;
    uint32_t n_topics;
    double *topics;          /* [n_topics][vocab], rows sum to 1 */
    uint64_t rng;
} synth_world;

typedef struct synth_shape {
    uint32_t n;              /* topics in the mixture, <= SYNTH_MAX_MIX */
    uint32_t topic[SYNTH_MAX_MIX];
    double weight[SYNTH_MAX_MIX];
} synth_shape;

typedef struct synth_view {
    uint32_t ids[SYNTH_MAX_WORDS];
    hdp_real counts[SYNTH_MAX_WORDS];
    uint32_t n;
    uint32_t tokens;
} synth_view;

/* Topics with Dirichlet(concentration) word weights; sparse when small.
 * `disjoint` gives each topic its own block of vocab / n_topics words. */
int synth_world_init(synth_world *w, uint32_t vocab, uint32_t n_topics, double concentration,
                     int disjoint, uint64_t seed);
void synth_world_free(synth_world *w);
/* A shape over n random distinct topics with Dirichlet(1) weights. */
synth_shape synth_random_shape(synth_world *w, uint32_t n);
/* A view of `tokens` tokens from the shape, capped at max_words distinct words
 * (the rarest dropped). */
void synth_draw_view(synth_world *w, const synth_shape *shape, uint32_t tokens, uint32_t max_words,
                     synth_view *out);
hdp_bow synth_bow(const synth_view *v);
uint32_t synth_uniform(synth_world *w, uint32_t n); /* 0..n-1 */
double synth_unit(synth_world *w);                   /* (0, 1] */

#endif
