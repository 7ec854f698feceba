// hdp-dict: a dictionary of V visual words from the spin images of a manifest's views.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "views_io.hpp"

namespace {

struct options {
    std::string manifest, out;
    uint32_t words = 90, max_iter = 30, jobs = 2;
    size_t max_descriptors = 100000;
    uint64_t seed = 1;
    hdp_feat_params p;
};

bool parse_args(int argc, char **argv, options &o)
{
    hdp_feat_params_default(&o.p);
    for (int i = 1; i + 1 < argc; i += 2) {
        std::string a = argv[i];
        const char *v = argv[i + 1];
        if (a == "--manifest") o.manifest = v;
        else if (a == "--out") o.out = v;
        else if (a == "--words") o.words = uint32_t(std::atoi(v));
        else if (a == "--seed") o.seed = std::strtoull(v, nullptr, 10);
        else if (a == "--max-iter") o.max_iter = uint32_t(std::atoi(v));
        else if (a == "--max-descriptors") o.max_descriptors = size_t(std::atoll(v));
        else if (a == "--jobs") o.jobs = uint32_t(std::max(1, std::atoi(v)));
        else if (a == "--iw") o.p.image_width = uint32_t(std::atoi(v));
        else if (a == "--vs") o.p.voxel_size_m = std::atof(v);
        else if (a == "--sl") o.p.support_length_m = std::atof(v);
        else if (a == "--shape-bins") o.p.shape_bins = uint32_t(std::atoi(v));
        else if (a == "--extent-bins") o.p.extent_bins = uint32_t(std::atoi(v));
        else if (a == "--shape-tokens") o.p.shape_tokens = std::atof(v);
        else if (a == "--shape-max") o.p.shape_max_m = std::atof(v);
        else return false;
    }
    return argc % 2 == 1 && !o.manifest.empty() && !o.out.empty() && hdp_feat_params_check(&o.p) == HDP_FEAT_OK;
}

// Every view's descriptors, concatenated in manifest order.
bool gather(const options &o, const std::vector<manifest_view> &views, std::vector<float> &all)
{
    std::vector<std::vector<float>> per(views.size());
    std::vector<std::string> errs(views.size());
    parallel_for(views.size(), o.jobs, [&](size_t i) {
        hdp_feat_view *v = nullptr;
        errs[i] = describe_file(views[i].path, o.p, &v);
        if (v)
            per[i].assign(hdp_feat_view_descriptors(v),
                          hdp_feat_view_descriptors(v) + size_t(hdp_feat_view_keypoints(v)) * hdp_feat_descriptor_len(&o.p));
        hdp_feat_view_free(v);
    });
    bool ok = true;
    for (size_t i = 0; i < views.size(); i++) {
        if (!errs[i].empty()) {
            std::fprintf(stderr, "hdp-dict: %s\n", errs[i].c_str());
            ok = false;
        }
        all.insert(all.end(), per[i].begin(), per[i].end());
    }
    return ok;
}

// A seeded subset of at most max rows (a partial Fisher-Yates shuffle), kept in order.
void subsample(std::vector<float> &x, uint32_t dim, size_t max, uint64_t seed)
{
    size_t n = x.size() / dim;
    if (n <= max)
        return;
    std::vector<size_t> idx(n);
    for (size_t i = 0; i < n; i++)
        idx[i] = i;
    uint64_t s = seed ^ 0x5eed;
    for (size_t i = 0; i < max; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        std::swap(idx[i], idx[i + size_t((s >> 33) % (n - i))]);
    }
    idx.resize(max);
    std::sort(idx.begin(), idx.end());
    std::vector<float> y(max * dim);
    for (size_t i = 0; i < max; i++)
        std::copy(&x[idx[i] * dim], &x[idx[i] * dim] + dim, &y[i * dim]);
    x.swap(y);
}

} // namespace

int main(int argc, char **argv)
{
    options o;
    if (!parse_args(argc, argv, o)) {
        std::fprintf(stderr, "usage: hdp-dict --manifest M --out DICT [--words V] [--seed S] [--max-iter N]\n"
                             "         [--max-descriptors N] [--jobs J] [--iw IW] [--vs M] [--sl M]\n"
                             "         [--shape-bins N (0 = no shape words)] [--extent-bins N] [--shape-tokens T]\n"
                             "         [--shape-max M]\n");
        return 2;
    }
    std::vector<manifest_view> views;
    std::string err = read_manifest(o.manifest, views);
    if (!err.empty()) {
        std::fprintf(stderr, "hdp-dict: %s\n", err.c_str());
        return 1;
    }
    std::vector<float> desc;
    if (!gather(o, views, desc))
        return 1;
    const uint32_t dim = hdp_feat_descriptor_len(&o.p);
    const size_t total = desc.size() / dim;
    subsample(desc, dim, o.max_descriptors, o.seed);
    hdp_dict *d = nullptr;
    hdp_feat_status st = hdp_dict_build(desc.data(), desc.size() / dim, dim, &o.p, o.words, o.seed, o.max_iter, &d);
    if (st == HDP_FEAT_OK)
        st = hdp_dict_save(d, o.out.c_str());
    if (st != HDP_FEAT_OK) {
        std::fprintf(stderr, "hdp-dict: %s\n", hdp_feat_status_str(st));
        hdp_dict_free(d);
        return 1;
    }
    std::printf("hdp-dict: %u words (+%u shape words) from %zu of %zu descriptors of %zu views -> %s (checksum %016llx)\n",
                o.words, hdp_dict_vocab(d) - o.words, desc.size() / dim, total, views.size(), o.out.c_str(),
                (unsigned long long)hdp_dict_checksum(d));
    hdp_dict_free(d);
    return 0;
}
