// The dictionary of visual words: seeded k-means++ and Lloyd iterations,
// nearest-word search, and the checksummed file.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include <Eigen/Core>

#include "internal.hpp"

namespace {

using mat_t = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using cmap_t = Eigen::Map<const mat_t>;

using rng = hdp_feat::splitmix64;

// k-means++ seeding: each next centre drawn with probability proportional to
// the squared distance to the nearest centre chosen so far.
hdp_feat_status seed_centres(const float *x, size_t n, uint32_t dim, uint32_t words, rng &r,
                             std::vector<float> &centres)
{
    cmap_t X(x, Eigen::Index(n), dim);
    centres.assign(size_t(words) * dim, 0.f);
    Eigen::VectorXf d2 = Eigen::VectorXf::Constant(Eigen::Index(n), HUGE_VALF);
    size_t pick = size_t(r.next() % n);
    for (uint32_t c = 0; c < words; c++) {
        std::copy(x + pick * dim, x + (pick + 1) * dim, &centres[size_t(c) * dim]);
        // vectorised by Eigen: |x_i - c|^2 for every row
        d2 = d2.cwiseMin((X.rowwise() - X.row(Eigen::Index(pick))).rowwise().squaredNorm());
        if (c + 1 == words)
            break;
        double total = 0.0;
        for (Eigen::Index i = 0; i < d2.size(); i++)
            total += d2[i];
        if (!(total > 0.0))
            return HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS;
        double target = r.uniform() * total, acc = 0.0;
        pick = n - 1;
        for (size_t i = 0; i < n; i++) {
            acc += d2[Eigen::Index(i)];
            if (acc > target && d2[Eigen::Index(i)] > 0.f) {
                pick = i;
                break;
            }
        }
        while (d2[Eigen::Index(pick)] <= 0.f) // rounding at the end of the sum
            pick--;
    }
    return HDP_FEAT_OK;
}

// Means of the assigned points; an empty cluster takes the point farthest
// from its centre (deterministic), so no word is wasted.
void update_centres(const float *x, size_t n, uint32_t dim, const std::vector<uint32_t> &word,
                    std::vector<float> best_d, std::vector<float> &centres)
{
    size_t words = centres.size() / dim;
    std::vector<double> sum(centres.size(), 0.0);
    std::vector<size_t> count(words, 0);
    for (size_t i = 0; i < n; i++) {
        count[word[i]]++;
        for (uint32_t k = 0; k < dim; k++)
            sum[size_t(word[i]) * dim + k] += x[i * dim + k];
    }
    for (size_t w = 0; w < words; w++) {
        if (count[w] == 0) {
            size_t far = size_t(std::max_element(best_d.begin(), best_d.end()) - best_d.begin());
            best_d[far] = -HUGE_VALF;
            std::copy(x + far * dim, x + (far + 1) * dim, &centres[w * dim]);
            continue;
        }
        for (uint32_t k = 0; k < dim; k++)
            centres[w * dim + k] = float(sum[w * dim + k] / double(count[w]));
    }
}

void lloyd(const float *x, size_t n, uint32_t dim, uint32_t max_iter, hdp_dict &d)
{
    std::vector<uint32_t> word(n), prev;
    std::vector<float> best_d(n);
    for (uint32_t it = 0; it < max_iter; it++) {
        hdp_feat::index_build(d.centres.data(), d.words, dim, d.index);
        hdp_feat::index_nearest(d.index, d.centres.data(), x, n, word.data(), best_d.data());
        if (word == prev)
            break;
        update_centres(x, n, dim, word, best_d, d.centres);
        prev = word;
    }
}

bool all_finite(const float *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!std::isfinite(x[i]))
            return false;
    return true;
}

} // namespace

extern "C" hdp_feat_status hdp_dict_build(const float *descriptors, size_t n, uint32_t dim,
                                          const hdp_feat_params *p, uint32_t words, uint64_t seed,
                                          uint32_t max_iter, hdp_dict **out)
{
    if (!descriptors || !p || !out)
        return HDP_FEAT_ERR_NULL;
    hdp_feat_status st = hdp_feat_params_check(p);
    if (st != HDP_FEAT_OK)
        return st;
    if (dim != hdp_feat_descriptor_len(p))
        return HDP_FEAT_ERR_DIM;
    if (words < 2 || words > 100000 || max_iter < 1)
        return HDP_FEAT_ERR_PARAM;
    if (n < words)
        return HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS;
    if (!all_finite(descriptors, n * dim))
        return HDP_FEAT_ERR_PARAM;
    return hdp_feat::guard([&] {
        std::unique_ptr<hdp_dict> d(new hdp_dict);
        d->params = *p;
        d->words = words;
        d->dim = dim;
        rng r{seed};
        hdp_feat_status s = seed_centres(descriptors, n, dim, words, r, d->centres);
        if (s != HDP_FEAT_OK)
            return s;
        lloyd(descriptors, n, dim, max_iter, *d);
        hdp_feat::dict_finish(*d);
        *out = d.release();
        return HDP_FEAT_OK;
    });
}

extern "C" void hdp_dict_free(hdp_dict *d) { delete d; }
extern "C" uint32_t hdp_dict_words(const hdp_dict *d) { return d ? d->words : 0; }
extern "C" uint32_t hdp_dict_vocab(const hdp_dict *d)
{
    return d ? d->words + hdp_feat_shape_words(&d->params) : 0;
}
extern "C" uint32_t hdp_dict_dim(const hdp_dict *d) { return d ? d->dim : 0; }
extern "C" const float *hdp_dict_centres(const hdp_dict *d) { return d ? d->centres.data() : nullptr; }
extern "C" uint64_t hdp_dict_checksum(const hdp_dict *d) { return d ? d->checksum : 0; }

extern "C" void hdp_dict_params(const hdp_dict *d, hdp_feat_params *p)
{
    if (d && p)
        *p = d->params;
}

extern "C" hdp_feat_status hdp_dict_nearest(const hdp_dict *d, const float *descriptors, size_t n,
                                            uint32_t *word)
{
    if (!d || (!descriptors && n) || (!word && n))
        return HDP_FEAT_ERR_NULL;
    return hdp_feat::guard([&] {
        hdp_feat::index_nearest(d->index, d->centres.data(), descriptors, n, word, nullptr);
        return HDP_FEAT_OK;
    });
}
