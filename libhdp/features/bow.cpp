// Bag of words of a view: the nearest word of each key-point, counted.
#include <algorithm>
#include <memory>

#include "internal.hpp"

extern "C" hdp_feat_status hdp_feat_view_bow(const hdp_dict *d, const hdp_feat_view *v, uint32_t *ids,
                                             hdp_real *counts, uint32_t cap, uint32_t *n_out)
{
    if (!d || !v || !ids || !counts || !n_out)
        return HDP_FEAT_ERR_NULL;
    if (v->dim != d->dim)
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
