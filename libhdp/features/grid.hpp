// A sparse uniform grid for fixed-radius neighbour queries: the points sorted
// by cell, so the candidates of a query are a few contiguous runs (one per
// column of cells), stored coordinate by coordinate so that a run's
// geometry vectorises. Used instead of a kd-tree because a spin image's
// support holds thousands of points, which a kd-tree returns one by one into
// an index list.
#ifndef HDP_FEATURES_GRID_HPP
#define HDP_FEATURES_GRID_HPP

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "hdp/features.h"
#include "internal.hpp"

namespace hdp_feat {

class neighbour_grid {
  public:
    // Cells of edge radius_m / divisions over the cloud; VOXEL_RANGE when the
    // cloud spans 2^21 cells or more along an axis.
    hdp_feat_status build(const float *xyz, size_t n, double radius_m, int divisions);

    // Calls f(s0, s1) for every run [s0, s1) of sorted points (see x(), y(),
    // z(), index()) in the cells of one column that meet the ball of radius_m
    // around p: together a superset of the points within radius_m of p, in
    // the same order on every call (columns by x then y, cells by z, points
    // by cloud index within a cell).
    template <class F> void visit_runs(const float *p, F &&f) const
    {
        int64_t c[3];
        for (int a = 0; a < 3; a++)
            c[a] = floor_int(double(p[a]) / cell_) - lo_[a];
        for (int64_t x = std::max<int64_t>(c[0] - reach_, 0); x <= std::min(c[0] + reach_, dims_[0] - 1); x++) {
            const double gx = gap(p[0], x, 0);
            for (int64_t y = std::max<int64_t>(c[1] - reach_, 0); y <= std::min(c[1] + reach_, dims_[1] - 1); y++) {
                const double gy = gap(p[1], y, 1), h2 = radius_ * radius_ - gx * gx - gy * gy;
                if (h2 < 0.0)
                    continue; // the column misses the ball
                const double h = std::sqrt(h2);
                int64_t z0 = std::max<int64_t>(floor_int((p[2] - h) / cell_) - lo_[2], 0);
                int64_t z1 = std::min<int64_t>(floor_int((p[2] + h) / cell_) - lo_[2], dims_[2] - 1);
                uint32_t first, last;
                if (z0 <= z1 && column(uint64_t(x * dims_[1] + y), first, last)) {
                    // a column's cells are consecutive keys, so its points one run
                    const uint64_t *k = keys_.data();
                    first = uint32_t(std::lower_bound(k + first, k + last, key(x, y, z0)) - k);
                    last = uint32_t(std::upper_bound(k + first, k + last, key(x, y, z1)) - k);
                    if (first != last)
                        f(start_[first], start_[last]);
                }
            }
        }
    }

    const float *x() const { return x_.data(); } // [n] sorted points' coordinates, metres
    const float *y() const { return y_.data(); }
    const float *z() const { return z_.data(); }
    uint32_t index(uint32_t s) const { return order_[s]; } // cloud index of sorted point s

  private:
    // Cells are numbered (x * dims_y + y) * dims_z + z: increasing in x, then y, then z.
    uint64_t key(int64_t x, int64_t y, int64_t z) const { return uint64_t((x * dims_[1] + y) * dims_[2] + z); }
    // Distance from coordinate v to cell i of axis a (0 inside it).
    double gap(float v, int64_t i, int a) const
    {
        double lo = double(i + lo_[a]) * cell_, hi = lo + cell_;
        return v < lo ? lo - v : v > hi ? v - hi : 0.0;
    }
    // The occupied cells [first, last) of column col (x * dims_y + y); false when it has none.
    bool column(uint64_t col, uint32_t &first, uint32_t &last) const;
    void index_columns();

    struct column_slot {
        uint64_t col = UINT64_MAX; // UINT64_MAX: empty slot
        uint32_t first = 0, last = 0;
    };
    double cell_ = 1.0, radius_ = 1.0;
    int64_t reach_ = 1; // cells a ball reaches beyond the query's cell
    int64_t lo_[3] = {0, 0, 0}, dims_[3] = {0, 0, 0};
    std::vector<uint64_t> keys_;  // occupied cells, increasing
    std::vector<uint32_t> start_; // [cells + 1] first sorted point of each cell
    std::vector<column_slot> columns_; // open-addressing hash of the occupied columns, a power of 2 long
    std::vector<uint32_t> order_; // cloud index of each sorted point
    std::vector<float> x_, y_, z_; // [n] the points in cell order
};

} // namespace hdp_feat

#endif
