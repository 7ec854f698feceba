// Bag of words of a view: the nearest word of each key-point, counted, then
// the view's shape words.
#include <algorithm>
#include <memory>

#include "internal.hpp"

namespace {

// Whether the view's shape words are the dictionary's (same layout and scale).
bool same_shape(const hdp_feat_params &a, const hdp_feat_params &b)
{
    if (hdp_feat_shape_words(&a) != hdp_feat_shape_words(&b))
        return false;
    return hdp_feat_shape_words(&a) == 0 || (a.shape_bins == b.shape_bins && a.extent_bins == b.extent_bins &&
                                             a.shape_tokens == b.shape_tokens && a.shape_max_m == b.shape_max_m);
}

} // namespace

extern "C" hdp_feat_status hdp_feat_view_bow(const hdp_dict *d, const hdp_feat_view *v, uint32_t *ids,
                                             hdp_real *counts, uint32_t cap, uint32_t *n_out)
{
    if (!d || !v || !ids || !counts || !n_out)
        return HDP_FEAT_ERR_NULL;
    if (v->dim != d->dim || !same_shape(v->params, d->params))
        return HDP_FEAT_ERR_DIM;
    return hdp_feat::guard([&] {
        std::vector<uint32_t> word(v->keypoints.size());
        hdp_feat_status st = hdp_dict_nearest(d, v->descriptors.data(), word.size(), word.data());
        if (st != HDP_FEAT_OK)
            return st;
        std::sort(word.begin(), word.end());
        uint32_t n = 0;
        for (size_t i = 0; i < word.size();) {
            size_t e = i;
            while (e < word.size() && word[e] == word[i])
                e++;
            if (n == cap)
                return HDP_FEAT_ERR_BUFFER_SMALL;
            ids[n] = word[i];
            counts[n] = hdp_real(e - i);
            n++;
            i = e;
        }
        for (size_t s = 0; s < v->shape.size(); s++) {
            if (!(v->shape[s] > 0))
                continue;
            if (n == cap)
                return HDP_FEAT_ERR_BUFFER_SMALL;
            ids[n] = d->words + uint32_t(s);
            counts[n] = v->shape[s];
            n++;
        }
        *n_out = n;
        return HDP_FEAT_OK;
    });
}

extern "C" hdp_feat_status hdp_feat_cloud_bow(const hdp_dict *d, const float *xyz, size_t n_points,
                                              const float *viewpoint, uint32_t *ids, hdp_real *counts,
                                              uint32_t cap, uint32_t *n_out, uint32_t *n_keypoints)
{
    if (!d)
        return HDP_FEAT_ERR_NULL;
    hdp_feat_view *v = nullptr;
    hdp_feat_status st = hdp_feat_describe(xyz, n_points, viewpoint, &d->params, &v);
    if (st == HDP_FEAT_OK)
        st = hdp_feat_view_bow(d, v, ids, counts, cap, n_out);
    if (st == HDP_FEAT_OK && n_keypoints)
        *n_keypoints = hdp_feat_view_keypoints(v);
    hdp_feat_view_free(v);
    return st;
}
