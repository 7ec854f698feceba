// Private to libhdp/features: the opaque objects and the exception barrier.
#ifndef HDP_FEATURES_INTERNAL_HPP
#define HDP_FEATURES_INTERNAL_HPP

#include <cstdint>
#include <new>
#include <vector>

#include "hdp/features.h"

struct hdp_feat_view {
    std::vector<uint32_t> keypoints; // [K] indices into the cloud
    std::vector<float> normals;      // [K][3]
    std::vector<float> descriptors;  // [K][dim]
    uint32_t dim = 0;
};

struct hdp_dict {
    hdp_feat_params params{};
    uint32_t words = 0;
    uint32_t dim = 0;
    std::vector<float> centres; // [words][dim]
    std::vector<float> norms2;  // [words] squared norm of each centre
    uint64_t checksum = 0;      // FNV-1a of the saved bytes before the checksum
};

namespace hdp_feat {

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

// Key-point indices of a cloud (keypoints.cpp).
hdp_feat_status keypoints(const float *xyz, size_t n, double voxel, std::vector<uint32_t> &out);

// Squared norms of the centres and the content checksum (dict.cpp).
void dict_finish(hdp_dict &d);

// FNV-1a 64 over bytes, continuing from h (start with fnv_init).
constexpr uint64_t fnv_init = 0xcbf29ce484222325ull;
uint64_t fnv1a(uint64_t h, const unsigned char *p, size_t n);

} // namespace hdp_feat

#endif
