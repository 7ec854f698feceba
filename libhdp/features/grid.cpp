#include "grid.hpp"

#include <utility>

namespace hdp_feat {

hdp_feat_status neighbour_grid::build(const float *xyz, size_t n, double radius_m, int divisions)
{
    const double cell_m = radius_m / divisions;
    cell_ = cell_m;
    radius_ = radius_m;
    reach_ = divisions;
    std::vector<int64_t> ijk(3 * n);
    int64_t hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
    for (int a = 0; a < 3; a++)
        lo_[a] = INT64_MAX;
    for (size_t i = 0; i < 3 * n; i++) {
        double q = std::floor(double(xyz[i]) / cell_m);
        if (!(std::fabs(q) < 4e18))
            return HDP_FEAT_ERR_VOXEL_RANGE;
        ijk[i] = int64_t(q);
        lo_[i % 3] = std::min(lo_[i % 3], ijk[i]);
        hi[i % 3] = std::max(hi[i % 3], ijk[i]);
    }
    for (int a = 0; a < 3; a++)
        if (hi[a] - lo_[a] >= span_)
            return HDP_FEAT_ERR_VOXEL_RANGE;
    std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
    for (size_t i = 0; i < n; i++)
        keyed[i] = {key(ijk[3 * i] - lo_[0], ijk[3 * i + 1] - lo_[1], ijk[3 * i + 2] - lo_[2]), uint32_t(i)};
    std::sort(keyed.begin(), keyed.end());
    keys_.clear();
    start_.clear();
    order_.resize(n);
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
    for (size_t s = 0; s < n; s++) {
        if (s == 0 || keyed[s].first != keyed[s - 1].first) {
            keys_.push_back(keyed[s].first);
            start_.push_back(uint32_t(s));
        }
        const float *q = xyz + 3 * size_t(keyed[s].second);
        order_[s] = keyed[s].second;
        x_[s] = q[0];
        y_[s] = q[1];
        z_[s] = q[2];
    }
    start_.push_back(uint32_t(n));
    return HDP_FEAT_OK;
}

} // namespace hdp_feat
