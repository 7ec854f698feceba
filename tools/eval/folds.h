/* Cross-validation folds of the offline evaluation, stratified by class: a
 * class's views (by view) or instances (by instance) are shuffled and dealt
 * to the folds in turn, so every view is tested exactly once per permutation
 * and, by instance, no instance is in training and test at once. */
#ifndef EV_FOLDS_H
#define EV_FOLDS_H

#include <stdint.h>

#include "evaldata.h"

typedef enum ev_split { EV_BY_VIEW = 0, EV_BY_INSTANCE } ev_split;

/* fold[v] in [0, n_folds) for every view of d, and order[] a permutation of
 * the views (the teaching order); both a function of (d, split, seed) only.
 * 0, or -1 when memory ran out. */
int ev_folds(const ev_data *d, ev_split split, uint32_t n_folds, uint64_t seed, uint32_t *fold, uint32_t *order);

#endif
