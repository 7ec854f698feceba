// A sparse uniform grid for fixed-radius neighbour queries: the points sorted
// by cell, so the candidates of a query are a few contiguous runs. Used
// instead of a kd-tree because a spin image's support holds thousands of
// points, which a kd-tree returns one by one into an index list.
#ifndef HDP_FEATURES_GRID_HPP
#define HDP_FEATURES_GRID_HPP

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "hdp/features.h"

namespace hdp_feat {

class neighbour_grid {
  public:
    // Cells of edge cell_m (metres) over the cloud; VOXEL_RANGE when the cloud
    // spans 2^21 cells or more along an axis.
    hdp_feat_status build(const float *xyz, size_t n, double cell_m);

    // Calls f(j, q) for every point j (index into the cloud, q its xyz) in the
    // 3x3x3 cells around p: a superset of the points within cell_m of p.
    template <class F> void visit(const float *p, F &&f) const
    {
        int64_t c[3];
        for (int a = 0; a < 3; a++)
            c[a] = int64_t(std::floor(double(p[a]) / cell_)) - lo_[a];
        for (int64_t x = c[0] - 1; x <= c[0] + 1; x++)
            for (int64_t y = c[1] - 1; y <= c[1] + 1; y++) {
                if (x < 0 || y < 0 || x >= span_ || y >= span_)
                    continue;
                int64_t z0 = std::max<int64_t>(c[2] - 1, 0), z1 = std::min<int64_t>(c[2] + 1, span_ - 1);
                if (z0 > z1)
                    continue;
                auto from = std::lower_bound(keys_.begin(), keys_.end(), key(x, y, z0));
                for (auto it = from; it != keys_.end() && *it <= key(x, y, z1); ++it) {
                    size_t cell = size_t(it - keys_.begin());
                    for (uint32_t s = start_[cell]; s < start_[cell + 1]; s++)
                        f(order_[s], &sorted_[3 * size_t(s)]);
                }
            }
    }

  private:
    static constexpr int64_t span_ = int64_t(1) << 21;
    static uint64_t key(int64_t x, int64_t y, int64_t z) { return uint64_t(x) << 42 | uint64_t(y) << 21 | uint64_t(z); }
    double cell_ = 1.0;
    int64_t lo_[3] = {0, 0, 0};
    std::vector<uint64_t> keys_;  // occupied cells, increasing
    std::vector<uint32_t> start_; // [cells + 1] first sorted point of each cell
    std::vector<uint32_t> order_; // cloud index of each sorted point
    std::vector<float> sorted_;   // [n][3] the points in cell order
};

} // namespace hdp_feat

#endif
