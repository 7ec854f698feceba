// Voxel-grid key-points: the cloud point nearest each occupied voxel's centre.
// Written here rather than with pcl::VoxelGrid, which gives centroids (not
// cloud points) and silently returns its input when the leaf is too small.
#include <algorithm>
#include <cmath>
#include <utility>

#include "internal.hpp"

namespace {

constexpr int64_t axis_span = int64_t(1) << 21; // voxels per axis (the documented limit)

struct voxel_coords {
    std::vector<int64_t> ijk; // [n][3] floor(x / voxel)
    int64_t lo[3], dims[3];   // the lowest voxel and the voxels spanned, per axis
};

hdp_feat_status voxelise(const float *xyz, size_t n, double voxel, voxel_coords &vc)
{
    vc.ijk.resize(3 * n);
    for (int a = 0; a < 3; a++)
        vc.lo[a] = INT64_MAX;
    int64_t hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    for (size_t i = 0; i < 3 * n; i++) {
        if (!std::isfinite(xyz[i]))
            return HDP_FEAT_ERR_CLOUD_NONFINITE;
        const double q = double(xyz[i]) / voxel;
        if (std::fabs(q) > 4e18)
            return HDP_FEAT_ERR_VOXEL_RANGE;
        int a = int(i % 3);
        vc.ijk[i] = hdp_feat::floor_int(q);
        vc.lo[a] = std::min(vc.lo[a], vc.ijk[i]);
        hi[a] = std::max(hi[a], vc.ijk[i]);
    }
    for (int a = 0; a < 3; a++) {
        if (hi[a] - vc.lo[a] >= axis_span)
            return HDP_FEAT_ERR_VOXEL_RANGE;
        vc.dims[a] = hi[a] - vc.lo[a] + 1;
    }
    return HDP_FEAT_OK;
}

// Voxels numbered (x * dims_y + y) * dims_z + z: increasing in x, then y, then z.
uint64_t voxel_key(const voxel_coords &vc, const int64_t *ijk)
{
    uint64_t k = 0;
    for (int a = 0; a < 3; a++)
        k = k * uint64_t(vc.dims[a]) + uint64_t(ijk[a] - vc.lo[a]);
    return k;
}

double dist2_to_centre(const float *p, const int64_t *ijk, double voxel)
{
    double d2 = 0.0;
    for (int a = 0; a < 3; a++) {
        double c = (double(ijk[a]) + 0.5) * voxel;
        d2 += (double(p[a]) - c) * (double(p[a]) - c);
    }
    return d2;
}

} // namespace

namespace hdp_feat {

// Key-point indices of a cloud (increasing voxel key; ties to the lowest index).
hdp_feat_status keypoints(const float *xyz, size_t n, double voxel, std::vector<uint32_t> &out)
{
    voxel_coords vc;
    hdp_feat_status st = voxelise(xyz, n, voxel, vc);
    if (st != HDP_FEAT_OK)
        return st;
    std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
    for (size_t i = 0; i < n; i++)
        keyed[i] = {voxel_key(vc, &vc.ijk[3 * i]), uint32_t(i)};
    const int64_t top[3] = {vc.lo[0] + vc.dims[0] - 1, vc.lo[1] + vc.dims[1] - 1, vc.lo[2] + vc.dims[2] - 1};
    hdp_feat::sort_keyed(keyed, voxel_key(vc, top));
    out.clear();
    for (size_t g = 0; g < n;) {
        size_t best = keyed[g].second;
        double best_d2 = dist2_to_centre(xyz + 3 * best, &vc.ijk[3 * best], voxel);
        size_t e = g + 1;
        for (; e < n && keyed[e].first == keyed[g].first; e++) {
            size_t i = keyed[e].second;
            double d2 = dist2_to_centre(xyz + 3 * i, &vc.ijk[3 * i], voxel);
            if (d2 < best_d2)
                best = i, best_d2 = d2;
        }
        out.push_back(uint32_t(best));
        g = e;
    }
    return HDP_FEAT_OK;
}

} // namespace hdp_feat

extern "C" hdp_feat_status hdp_feat_keypoints(const float *xyz, size_t n_points, double voxel_size_m,
                                              uint32_t *idx, size_t cap, size_t *n_out)
{
    if (!xyz || !idx || !n_out)
        return HDP_FEAT_ERR_NULL;
    if (n_points == 0)
        return HDP_FEAT_ERR_CLOUD_EMPTY;
    if (!(std::isfinite(voxel_size_m) && voxel_size_m > 0.0) || n_points > UINT32_MAX)
        return HDP_FEAT_ERR_PARAM;
    return hdp_feat::guard([&] {
        std::vector<uint32_t> kp;
        hdp_feat_status st = hdp_feat::keypoints(xyz, n_points, voxel_size_m, kp);
        if (st != HDP_FEAT_OK)
            return st;
        if (kp.size() > cap)
            return HDP_FEAT_ERR_BUFFER_SMALL;
        std::copy(kp.begin(), kp.end(), idx);
        *n_out = kp.size();
        return HDP_FEAT_OK;
    });
}
