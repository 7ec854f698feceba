#include "grid.hpp"

namespace hdp_feat {

void sort_keyed(std::vector<std::pair<uint64_t, uint32_t>> &v, uint64_t max_key)
{
    constexpr unsigned digit_bits = 11;
    constexpr size_t digits = size_t(1) << digit_bits;
    std::vector<std::pair<uint64_t, uint32_t>> tmp(v.size());
    std::vector<uint32_t> at(digits + 1);
    for (unsigned shift = 0; shift < 64 && (max_key >> shift) != 0; shift += digit_bits) {
        std::fill(at.begin(), at.end(), 0u);
        for (const auto &e : v)
            at[((e.first >> shift) & (digits - 1)) + 1]++;
        for (size_t d = 1; d <= digits; d++)
            at[d] += at[d - 1];
        for (const auto &e : v)
            tmp[at[(e.first >> shift) & (digits - 1)]++] = e;
        v.swap(tmp);
    }
}

namespace {

constexpr int64_t axis_span = int64_t(1) << 21; // cells per axis a grid may span

uint64_t slot_of(uint64_t col, size_t slots) { return (col * 0x9e3779b97f4a7c15ull >> 20) & (slots - 1); }

} // namespace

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
        const double q = double(xyz[i]) / cell_m;
        if (!(std::fabs(q) < 4e18))
            return HDP_FEAT_ERR_VOXEL_RANGE;
        ijk[i] = floor_int(q);
        lo_[i % 3] = std::min(lo_[i % 3], ijk[i]);
        hi[i % 3] = std::max(hi[i % 3], ijk[i]);
    }
    for (int a = 0; a < 3; a++) {
        if (hi[a] - lo_[a] >= axis_span)
            return HDP_FEAT_ERR_VOXEL_RANGE;
        dims_[a] = hi[a] - lo_[a] + 1;
    }
    std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
    for (size_t i = 0; i < n; i++)
        keyed[i] = {key(ijk[3 * i] - lo_[0], ijk[3 * i + 1] - lo_[1], ijk[3 * i + 2] - lo_[2]), uint32_t(i)};
    sort_keyed(keyed, key(dims_[0] - 1, dims_[1] - 1, dims_[2] - 1));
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
    index_columns();
    return HDP_FEAT_OK;
}

// Each occupied column's cells, in a hash table at most half full.
void neighbour_grid::index_columns()
{
    size_t slots = 16;
    while (slots < 2 * keys_.size())
        slots *= 2;
    columns_.assign(slots, column_slot{});
    for (uint32_t c = 0; c < keys_.size();) {
        const uint64_t col = keys_[c] / uint64_t(dims_[2]);
        uint32_t e = c + 1;
        while (e < keys_.size() && keys_[e] / uint64_t(dims_[2]) == col)
            e++;
        uint64_t s = slot_of(col, slots);
        while (columns_[s].col != UINT64_MAX)
            s = (s + 1) & (slots - 1);
        columns_[s] = {col, c, e};
        c = e;
    }
}

bool neighbour_grid::column(uint64_t col, uint32_t &first, uint32_t &last) const
{
    for (uint64_t s = slot_of(col, columns_.size());; s = (s + 1) & (columns_.size() - 1)) {
        if (columns_[s].col == col) {
            first = columns_[s].first;
            last = columns_[s].last;
            return true;
        }
        if (columns_[s].col == UINT64_MAX)
            return false;
    }
}

} // namespace hdp_feat
