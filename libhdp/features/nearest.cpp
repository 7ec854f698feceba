// Exact nearest-word search with a projection lower bound.
//
// The rows of P (the top principal axes of the words) are orthonormal, so
// |P(x - c)|^2 <= |x - c|^2: a word whose projected distance already exceeds
// the best full distance found cannot be nearer and is skipped. Spin images
// are strongly correlated, so a few axes bound most words away and only a
// handful of full 153-value distances are computed per key-point; this is
// what keeps V = 2000 cheap (a brute-force scan is V full distances).
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "internal.hpp"

namespace {

using mat_t = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using cmap_t = Eigen::Map<const mat_t>;
using vmap_t = Eigen::Map<const Eigen::VectorXf>;

constexpr uint32_t max_rank = 16; // projection axes
constexpr uint32_t chunk = 32;    // values between early-exit checks

// |x - c|^2, stopping once it exceeds limit (then any value > limit is returned).
float full_dist2(const float *x, const float *c, uint32_t dim, float limit)
{
    float acc = 0.f;
    for (uint32_t k = 0; k < dim && acc <= limit; k += chunk) {
        uint32_t len = std::min(chunk, dim - k);
        acc += (vmap_t(x + k, len) - vmap_t(c + k, len)).squaredNorm();
    }
    return acc;
}

} // namespace

namespace hdp_feat {

void index_build(const float *centres, uint32_t words, uint32_t dim, word_index &ix)
{
    cmap_t C(centres, words, dim);
    Eigen::RowVectorXd mean = C.cast<double>().colwise().mean();
    Eigen::MatrixXd centred = C.cast<double>().rowwise() - mean;
    Eigen::MatrixXd cov = centred.transpose() * centred;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov); // eigenvalues ascending
    ix.rank = std::min<uint32_t>(max_rank, dim);
    ix.dim = dim;
    ix.words = words;
    mat_t P(ix.rank, dim);
    for (uint32_t r = 0; r < ix.rank; r++)
        P.row(r) = eig.eigenvectors().col(Eigen::Index(dim - 1 - r)).transpose().cast<float>();
    ix.basis.assign(P.data(), P.data() + P.size());
    ix.mean.resize(dim);
    Eigen::Map<Eigen::RowVectorXf>(ix.mean.data(), dim) = mean.cast<float>();
    mat_t proj = (C.rowwise() - Eigen::Map<const Eigen::RowVectorXf>(ix.mean.data(), dim)) * P.transpose();
    ix.proj.assign(proj.data(), proj.data() + proj.size());
}

void index_nearest(const word_index &ix, const float *centres, const float *x, size_t n, uint32_t *word,
                   float *dist2)
{
    cmap_t P(ix.basis.data(), ix.rank, ix.dim), proj(ix.proj.data(), ix.words, ix.rank);
    Eigen::Map<const Eigen::RowVectorXf> mean(ix.mean.data(), ix.dim);
    Eigen::VectorXf lb(ix.words);
    for (size_t i = 0; i < n; i++) {
        const float *xi = x + i * ix.dim;
        Eigen::RowVectorXf px = (Eigen::Map<const Eigen::RowVectorXf>(xi, ix.dim) - mean) * P.transpose();
        lb = (proj.rowwise() - px).rowwise().squaredNorm();
        Eigen::Index start;
        lb.minCoeff(&start);
        uint32_t best = uint32_t(start);
        float bd = full_dist2(xi, centres + size_t(best) * ix.dim, ix.dim, HUGE_VALF);
        for (uint32_t c = 0; c < ix.words; c++) {
            // the bound is rounded too: skip only words clearly beyond the best
            if (c == best || lb[c] > bd * (1.f + 1e-4f) + 1e-12f)
                continue;
            float d = full_dist2(xi, centres + size_t(c) * ix.dim, ix.dim, bd);
            if (d < bd || (d == bd && c < best))
                bd = d, best = c;
        }
        word[i] = best;
        if (dist2)
            dist2[i] = bd;
    }
}

} // namespace hdp_feat
