#include "synth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

double synth_unit(synth_world *w)
{
    return ((double)(hdpi_rng_next(&w->rng) >> 11) + 1.0) * 0x1.0p-53;
}

uint32_t synth_uniform(synth_world *w, uint32_t n)
{
    return (uint32_t)(hdpi_rng_next(&w->rng) % n);
}

static double normal(synth_world *w)
{
    return sqrt(-2.0 * log(synth_unit(w))) * cos(6.283185307179586 * synth_unit(w));
}

/* Marsaglia and Tsang; shape < 1 through the boost Gamma(a) = Gamma(a+1) U^(1/a). */
static double gamma_draw(synth_world *w, double shape)
{
    if (shape < 1.0)
        return gamma_draw(w, shape + 1.0) * pow(synth_unit(w), 1.0 / shape);
    const double d = shape - 1.0 / 3.0, c = 1.0 / sqrt(9.0 * d);
    for (;;) {
        double x, v;
        do {
            x = normal(w);
            v = 1.0 + c * x;
        } while (v <= 0.0);
        v = v * v * v;
        const double u = synth_unit(w);
        if (log(u) < 0.5 * x * x + d - d * v + d * log(v))
            return d * v;
    }
}

static void dirichlet(synth_world *w, double concentration, double *out, uint32_t n)
{
    double sum = 0.0;
    for (uint32_t i = 0; i < n; i++)
        sum += out[i] = gamma_draw(w, concentration) + 1e-300;
    for (uint32_t i = 0; i < n; i++)
        out[i] /= sum;
}

int synth_world_init(synth_world *w, uint32_t vocab, uint32_t n_topics, double concentration,
                     int disjoint, uint64_t seed)
{
    *w = (synth_world){.vocab = vocab, .n_topics = n_topics, .rng = seed};
    w->topics = calloc((size_t)vocab * n_topics, sizeof(double));
    if (!w->topics)
        return -1;
    for (uint32_t t = 0; t < n_topics; t++) {
        double *row = &w->topics[(size_t)t * vocab];
        if (!disjoint) {
            dirichlet(w, concentration, row, vocab);
            continue;
        }
        const uint32_t block = vocab / n_topics;
        dirichlet(w, concentration, row + t * block, block);
    }
    return 0;
}

void synth_world_free(synth_world *w)
{
    free(w->topics);
    w->topics = NULL;
}

synth_shape synth_random_shape(synth_world *w, uint32_t n)
{
    synth_shape s = {.n = n};
    for (uint32_t i = 0; i < n; i++) {
        uint32_t t;
        int again;
        do {
            t = synth_uniform(w, w->n_topics);
            again = 0;
            for (uint32_t j = 0; j < i; j++)
                again |= s.topic[j] == t;
        } while (again);
        s.topic[i] = t;
    }
    dirichlet(w, 1.0, s.weight, n);
    return s;
}

static uint32_t pick(synth_world *w, const double *p, uint32_t n)
{
    double u = synth_unit(w);
    for (uint32_t i = 0; i + 1 < n; i++) {
        if (u <= p[i])
            return i;
        u -= p[i];
    }
    return n - 1;
}

void synth_draw_view(synth_world *w, const synth_shape *shape, uint32_t tokens, uint32_t max_words,
                     synth_view *out)
{
    static uint32_t counts[SYNTH_MAX_WORDS];
    memset(counts, 0, sizeof(uint32_t) * w->vocab);
    double mix[SYNTH_MAX_MIX];
    for (uint32_t i = 0; i < shape->n; i++) /* per-view jitter of the proportions */
        mix[i] = shape->weight[i] * (0.5 + synth_unit(w));
    double sum = 0.0;
    for (uint32_t i = 0; i < shape->n; i++)
        sum += mix[i];
    for (uint32_t i = 0; i < shape->n; i++)
        mix[i] /= sum;
    for (uint32_t k = 0; k < tokens; k++) {
        const uint32_t topic = shape->topic[pick(w, mix, shape->n)];
        counts[pick(w, &w->topics[(size_t)topic * w->vocab], w->vocab)]++;
    }
    out->n = 0;
    out->tokens = tokens;
    for (uint32_t v = 0; v < w->vocab; v++) {
        if (!counts[v])
            continue;
        out->ids[out->n] = v;
        out->counts[out->n++] = (hdp_real)counts[v];
    }
    while (out->n > max_words) { /* drop the rarest word */
        uint32_t rare = 0;
        for (uint32_t i = 1; i < out->n; i++)
            if (out->counts[i] < out->counts[rare])
                rare = i;
        out->ids[rare] = out->ids[out->n - 1];
        out->counts[rare] = out->counts[out->n - 1];
        out->n--;
    }
}

hdp_bow synth_bow(const synth_view *v)
{
    return (hdp_bow){v->ids, v->counts, v->n};
}
