#include "folds.h"

#include <stdlib.h>

#include "protocol.h"

/* Deals the n units of one class (view or instance indices in unit[]) to the
 * folds in a shuffled order, continuing at *next so fold sizes stay even. */
static int deal(const uint32_t *unit, uint32_t n, uint32_t n_folds, uint64_t *rng, uint32_t *next,
                uint32_t *unit_fold)
{
    uint32_t *perm = malloc((n ? n : 1) * sizeof *perm);
    if (!perm)
        return -1;
    tp_shuffle(perm, n, rng);
    for (uint32_t i = 0; i < n; i++)
        unit_fold[unit[perm[i]]] = (*next)++ % n_folds;
    free(perm);
    return 0;
}

/* The units of class c: its views, or its distinct instances. */
static uint32_t class_units(const ev_data *d, ev_split split, uint32_t c, uint32_t *unit, uint8_t *seen)
{
    uint32_t n = 0;
    for (uint32_t v = 0; v < d->n_views; v++) {
        if (d->view_class[v] != c)
            continue;
        uint32_t u = split == EV_BY_VIEW ? v : d->view_instance[v];
        if (split == EV_BY_INSTANCE && seen[u]++)
            continue;
        unit[n++] = u;
    }
    return n;
}

int ev_folds(const ev_data *d, ev_split split, uint32_t n_folds, uint64_t seed, uint32_t *fold, uint32_t *order)
{
    uint32_t n = d->n_views > d->n_instances ? d->n_views : d->n_instances, next = 0;
    uint32_t *unit = malloc((n + 1) * sizeof *unit), *unit_fold = calloc(n + 1, sizeof *unit_fold);
    uint8_t *seen = calloc(n + 1, 1);
    uint64_t rng = seed;
    int rc = unit && unit_fold && seen ? 0 : -1;
    for (uint32_t c = 0; rc == 0 && c < d->set.data.n_categories; c++)
        rc = deal(unit, class_units(d, split, c, unit, seen), n_folds, &rng, &next, unit_fold);
    for (uint32_t v = 0; rc == 0 && v < d->n_views; v++)
        fold[v] = unit_fold[split == EV_BY_VIEW ? v : d->view_instance[v]];
    if (rc == 0)
        tp_shuffle(order, d->n_views, &rng);
    free(unit);
    free(unit_fold);
    free(seen);
    return rc;
}
