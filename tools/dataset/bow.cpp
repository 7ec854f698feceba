// hdp-bow: the bag of words of every view of a manifest, as a TSV (docs/features.md);
// "words N" of the header is the dictionary's whole vocabulary (spin-image and shape words).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "views_io.hpp"

namespace {

// "id:count id:count ..." of one view, or an error.
std::string view_words(const hdp_dict *d, const manifest_view &mv, uint32_t &keypoints, std::string &words)
{
    hdp_feat_params p;
    hdp_dict_params(d, &p);
    hdp_feat_view *v = nullptr;
    std::string err = describe_file(mv.path, p, &v);
    if (!err.empty())
        return err;
    std::vector<uint32_t> ids(hdp_dict_vocab(d));
    std::vector<hdp_real> counts(ids.size());
    uint32_t n = 0;
    hdp_feat_status st = hdp_feat_view_bow(d, v, ids.data(), counts.data(), uint32_t(ids.size()), &n);
    keypoints = hdp_feat_view_keypoints(v);
    hdp_feat_view_free(v);
    if (st != HDP_FEAT_OK)
        return mv.path + ": " + hdp_feat_status_str(st);
    char count[32];
    for (uint32_t k = 0; k < n; k++) { // key-point counts are whole; shape-word counts real
        std::snprintf(count, sizeof count, "%.6g", double(counts[k]));
        words += (k ? " " : "") + std::to_string(ids[k]) + ":" + count;
    }
    return "";
}

} // namespace

int main(int argc, char **argv)
{
    std::string manifest, dict_path, out;
    unsigned jobs = 2;
    for (int i = 1; i + 1 < argc; i += 2) {
        std::string a = argv[i];
        if (a == "--manifest") manifest = argv[i + 1];
        else if (a == "--dict") dict_path = argv[i + 1];
        else if (a == "--out") out = argv[i + 1];
        else if (a == "--jobs") jobs = unsigned(std::max(1, std::atoi(argv[i + 1])));
        else manifest.clear(), i = argc;
    }
    if (manifest.empty() || dict_path.empty() || out.empty()) {
        std::fprintf(stderr, "usage: hdp-bow --manifest M --dict DICT --out BOW.tsv [--jobs J]\n");
        return 2;
    }
    hdp_dict *d = nullptr;
    hdp_feat_status st = hdp_dict_load(dict_path.c_str(), &d);
    if (st != HDP_FEAT_OK) {
        std::fprintf(stderr, "hdp-bow: %s: %s\n", dict_path.c_str(), hdp_feat_status_str(st));
        return 1;
    }
    std::vector<manifest_view> views;
    std::string err = read_manifest(manifest, views);
    if (!err.empty()) {
        std::fprintf(stderr, "hdp-bow: %s\n", err.c_str());
        hdp_dict_free(d);
        return 1;
    }
    std::vector<std::string> words(views.size()), errs(views.size());
    std::vector<uint32_t> kps(views.size());
    parallel_for(views.size(), jobs, [&](size_t i) { errs[i] = view_words(d, views[i], kps[i], words[i]); });
    FILE *f = std::fopen(out.c_str(), "w");
    int rc = f ? 0 : 1;
    if (f) {
        hdp_feat_params p;
        hdp_dict_params(d, &p);
        std::fprintf(f, "# hdp-bow 1\twords %u\tdict %016llx\tiw %u\tvs %g\tsl %g\tspin_words %u\tshape %u %u %g %g\n",
                     hdp_dict_vocab(d), (unsigned long long)hdp_dict_checksum(d), p.image_width, p.voxel_size_m,
                     p.support_length_m, hdp_dict_words(d), p.shape_bins, p.extent_bins, p.shape_tokens,
                     p.shape_max_m);
        std::fprintf(f, "view_id\tclass\tinstance\tkeypoints\twords\n");
        for (size_t i = 0; i < views.size(); i++) {
            if (!errs[i].empty()) {
                std::fprintf(stderr, "hdp-bow: %s\n", errs[i].c_str());
                rc = 1;
                continue;
            }
            std::fprintf(f, "%s\t%s\t%s\t%u\t%s\n", views[i].id.c_str(), views[i].cls.c_str(),
                         views[i].instance.c_str(), kps[i], words[i].c_str());
        }
        rc = (std::fclose(f) == 0 && rc == 0) ? 0 : 1;
    }
    hdp_dict_free(d);
    std::printf("hdp-bow: %zu views -> %s\n", views.size(), out.c_str());
    return rc;
}
