// Private to libhdp/features: the opaque objects and the exception barrier.
#ifndef HDP_FEATURES_INTERNAL_HPP
#define HDP_FEATURES_INTERNAL_HPP

#include <cstdint>
#include <new>
#include <utility>
#include <vector>

#include "hdp/features.h"

struct hdp_feat_view {
    std::vector<uint32_t> keypoints; // [K] indices into the cloud
    std::vector<float> normals;      // [K][3]
    std::vector<float> descriptors;  // [K][dim]
    std::vector<hdp_real> shape;     // [hdp_feat_shape_words(&params)] shape-word counts
    hdp_feat_params params{};        // the parameters it was described with
    uint32_t dim = 0;
};

namespace hdp_feat {
// The nearest-word search structure of a set of words (nearest.cpp).
struct word_index {
    uint32_t dim = 0, words = 0, rank = 0;
    std::vector<float> basis; // [rank][dim] orthonormal principal axes of the words
    std::vector<float> mean;  // [dim] mean word
    std::vector<float> proj;  // [words][rank] the words projected on the axes
};
} // namespace hdp_feat

struct hdp_dict {
    hdp_feat_params params{};
    uint32_t words = 0;
    uint32_t dim = 0;
    std::vector<float> centres; // [words][dim]
    hdp_feat::word_index index; // for hdp_dict_nearest
    uint64_t checksum = 0;      // FNV-1a of the saved bytes before the checksum
};

namespace hdp_feat {

// splitmix64: a portable generator, so a seed gives the same values everywhere.
struct splitmix64 {
    uint64_t s;
    uint64_t next()
    {
        uint64_t z = (s += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); } // [0, 1)
};

// Runs f and turns any escaping exception into a status: nothing crosses the C API.
template <class F> hdp_feat_status guard(F &&f) noexcept
{
    try {
        return f();
    } catch (const std::bad_alloc &) {
        return HDP_FEAT_ERR_NO_MEMORY;
    } catch (...) {
        return HDP_FEAT_ERR_INTERNAL;
    }
}

// int64_t(std::floor(v)) for |v| < 2^62, inline (std::floor is a library call
// on baseline x86-64, and the grids take several per query).
inline int64_t floor_int(double v)
{
    const int64_t t = int64_t(v); // towards zero
    return t - int64_t(double(t) > v);
}

// Sorts (key, cloud index) pairs by key, stably, so that pairs made in index
// order come out as std::sort gives them; keys at most max_key (grid.cpp: an
// LSD radix sort over max_key's bits).
void sort_keyed(std::vector<std::pair<uint64_t, uint32_t>> &v, uint64_t max_key);

// Key-point indices of a cloud (keypoints.cpp).
hdp_feat_status keypoints(const float *xyz, size_t n, double voxel, std::vector<uint32_t> &out);

// The shape-word counts of a whole cloud [n][3] (shape.cpp): shape.size() ==
// hdp_feat_shape_words(&p), D2 words then extent words.
void shape_words(const float *xyz, size_t n, const hdp_feat_params &p, std::vector<hdp_real> &shape);

void index_build(const float *centres, uint32_t words, uint32_t dim, word_index &ix);
// Nearest word of each of n rows of x [n][dim] (lowest id on ties) and its squared distance (may be NULL).
void index_nearest(const word_index &ix, const float *centres, const float *x, size_t n, uint32_t *word,
                   float *dist2);

// The search index of the centres and the content checksum (dictfile.cpp).
void dict_finish(hdp_dict &d);

// FNV-1a 64 over bytes, continuing from h (start with fnv_init).
constexpr uint64_t fnv_init = 0xcbf29ce484222325ull;
uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n);

} // namespace hdp_feat

#endif
