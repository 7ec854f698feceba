// The global-shape channel: a view's whole-cloud D2 shape distribution and its
// three principal extents, as word counts after the V spin-image words
// (include/hdp/features.h, hdp_feat_params; docs/features.md).
#include <algorithm>
#include <cmath>
#include <functional>

#include <Eigen/Eigenvalues>

#include "internal.hpp"

namespace {

constexpr uint32_t d2_pairs = 2000;                   // random point pairs per cloud
constexpr uint64_t pair_seed = 0x5a4e0d2ull;          // fixed: the same cloud gives the same words
constexpr double extent_lo = 0.03, extent_hi = 0.97;  // percentiles bounding an extent

// Bin of x >= 0 among `bins` linear bins over [0, max), longer values in the last.
uint32_t bin_of(double x, double max, uint32_t bins)
{
    double q = std::floor(x / max * bins);
    return q >= double(bins - 1) ? bins - 1 : uint32_t(std::max(q, 0.0));
}

// The q-quantile of v with linear interpolation between order statistics
// (numpy's default); reorders v.
double quantile(std::vector<double> &v, double q)
{
    const double pos = q * double(v.size() - 1);
    const size_t lo = size_t(std::floor(pos));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(lo), v.end());
    const double a = v[lo];
    if (lo + 1 >= v.size())
        return a;
    const double b = *std::min_element(v.begin() + std::ptrdiff_t(lo + 1), v.end());
    return a + (pos - double(lo)) * (b - a);
}

// D2: distances of seeded random index pairs, histogram scaled to sum `tokens`.
void d2_words(const float *xyz, size_t n, const hdp_feat_params &p, hdp_real *out)
{
    std::vector<double> h(p.shape_bins, 0.0);
    hdp_feat::splitmix64 r{pair_seed};
    for (uint32_t k = 0; k < d2_pairs; k++) {
        const float *a = xyz + 3 * size_t(r.next() % n), *b = xyz + 3 * size_t(r.next() % n);
        double d2 = 0.0;
        for (int c = 0; c < 3; c++)
            d2 += (double(a[c]) - double(b[c])) * (double(a[c]) - double(b[c]));
        h[bin_of(std::sqrt(d2), p.shape_max_m, p.shape_bins)] += 1.0;
    }
    for (uint32_t j = 0; j < p.shape_bins; j++)
        out[j] = hdp_real(h[j] / d2_pairs * p.shape_tokens);
}

// The 3rd-to-97th percentile ranges along the principal axes, largest first (metres).
Eigen::Vector3d principal_extents(const float *xyz, size_t n)
{
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < n; i++)
        mean += Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]).cast<double>();
    mean /= double(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < n; i++) {
        Eigen::Vector3d c = Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]).cast<double>() - mean;
        cov += c * c.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d ext;
    std::vector<double> proj(n);
    for (int a = 0; a < 3; a++) {
        const Eigen::Vector3d axis = eig.eigenvectors().col(a);
        for (size_t i = 0; i < n; i++)
            proj[i] = (Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]).cast<double>() - mean).dot(axis);
        const double lo = quantile(proj, extent_lo);
        ext[a] = quantile(proj, extent_hi) - lo;
    }
    std::sort(ext.data(), ext.data() + 3, std::greater<double>());
    return ext;
}

} // namespace

namespace hdp_feat {

void shape_words(const float *xyz, size_t n, const hdp_feat_params &p, std::vector<hdp_real> &shape)
{
    shape.assign(hdp_feat_shape_words(&p), hdp_real(0));
    if (shape.empty())
        return;
    d2_words(xyz, n, p, shape.data());
    if (p.extent_bins == 0)
        return;
    const Eigen::Vector3d ext = principal_extents(xyz, n);
    for (uint32_t i = 0; i < 3; i++)
        shape[p.shape_bins + i * p.extent_bins + bin_of(ext[i], p.shape_max_m, p.extent_bins)] +=
            hdp_real(p.shape_tokens / 3.0);
}

} // namespace hdp_feat
