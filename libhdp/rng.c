/* splitmix64 (Steele, Lea, Flood 2014): tiny, fast, and fully determined by
 * its 64-bit state, so a category's initial draw depends only on
 * (seed, label): hdpi_label_key. */
#include "internal.h"

uint64_t hdpi_rng_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

double hdpi_rng_exponential(uint64_t *state)
{
    /* uniform in (0, 1]: 53 random bits, offset by one ulp so log() is finite */
    const double u = ((double)(hdpi_rng_next(state) >> 11) + 1.0) * 0x1.0p-53;
    return -log(u);
}
