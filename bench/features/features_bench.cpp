// Feature pipeline benchmark (issue 3): cloud -> bag of words per view at the
// default parameters (V = 90, shape channel on; also with it off) and at V = 2000, over real rendered views, and
// the wall time of the full default dataset build. Prints a JSON summary and
// writes it to bench/out/features.json; exits 1 when a budget is missed.
//   usage: features_bench [--runs N] [--no-dataset]
#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "tsv.hpp"
#include "hdp/features.h"

namespace {

using clock_type = std::chrono::steady_clock;

const double budget_bow_p99_ms = 5.0, budget_dataset_s = 600.0;

double ms_since(clock_type::time_point t0)
{
    return std::chrono::duration<double, std::milli>(clock_type::now() - t0).count();
}

// This thread's CPU time, milliseconds: the cost on one core, without the
// time other processes of a shared machine take the core away.
double cpu_ms()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

double percentile(std::vector<double> v, double q)
{
    std::sort(v.begin(), v.end());
    size_t i = size_t(q * double(v.size() - 1) + 0.5);
    return v[std::min(i, v.size() - 1)];
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

// Real views as the dataset has them: 2 instances of every class, 5 views
// each, built by hdp-dataset and read back from their PCD files.
std::vector<std::vector<float>> bench_views()
{
    std::vector<std::vector<float>> all;
    const std::string out = HDP_BUILD_DIR "/bench-views";
    std::string cmd = "rm -rf " + out + " && " HDP_BUILD_DIR "/hdp-dataset --out " + out +
                      " --views 5 --max-instances 2 --seed 1 --jobs 2 >/dev/null 2>&1";
    tsv t;
    if (std::system(cmd.c_str()) != 0 || !read_tsv(out + "/manifest.tsv", t).empty())
        return all;
    for (const auto &r : t.rows) {
        hdp_cloud c{};
        if (hdp_pcd_read((out + "/" + r[size_t(t.column("path"))]).c_str(), &c) == HDP_FEAT_OK)
            all.emplace_back(c.xyz, c.xyz + 3 * c.n);
        hdp_cloud_free(&c);
    }
    return all;
}

// A dictionary at the default parameters; shape = false turns the shape channel off.
hdp_dict *build_dict(const std::vector<std::vector<float>> &views, uint32_t words, bool shape = true)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    if (!shape)
        p.shape_bins = 0;
    std::vector<float> d;
    for (const auto &xyz : views) {
        hdp_feat_view *v = nullptr;
        if (hdp_feat_describe(xyz.data(), xyz.size() / 3, nullptr, &p, &v) != HDP_FEAT_OK)
            continue;
        d.insert(d.end(), hdp_feat_view_descriptors(v),
                 hdp_feat_view_descriptors(v) + size_t(hdp_feat_view_keypoints(v)) * 153);
        hdp_feat_view_free(v);
    }
    hdp_dict *dict = nullptr;
    hdp_dict_build(d.data(), d.size() / 153, 153, &p, words, 1, 10, &dict);
    return dict;
}

struct timing {
    double p50, p99;                   // cloud -> bag of words, CPU ms
    double describe_p50, describe_p99; // of which key-points, normals, spin images
    double wall_p50, wall_p99;         // cloud -> bag of words, wall-clock ms
};

// Each view's median time over the runs, then p50 and p99 over the views.
timing time_bow(const hdp_dict *d, const std::vector<std::vector<float>> &views, int runs)
{
    hdp_feat_params p;
    hdp_dict_params(d, &p);
    std::vector<uint32_t> ids(hdp_dict_vocab(d));
    std::vector<hdp_real> counts(ids.size());
    std::vector<std::vector<double>> cpu(views.size()), desc(views.size()), wall(views.size());
    for (int r = 0; r < runs; r++) {
        for (size_t i = 0; i < views.size(); i++) {
            const std::vector<float> &xyz = views[i];
            uint32_t n;
            hdp_feat_view *v = nullptr;
            auto t0 = clock_type::now();
            double c0 = cpu_ms();
            hdp_feat_describe(xyz.data(), xyz.size() / 3, nullptr, &p, &v);
            desc[i].push_back(cpu_ms() - c0);
            hdp_feat_view_bow(d, v, ids.data(), counts.data(), uint32_t(ids.size()), &n);
            cpu[i].push_back(cpu_ms() - c0);
            wall[i].push_back(ms_since(t0));
            hdp_feat_view_free(v);
        }
    }
    std::vector<double> c, dd, w;
    for (size_t i = 0; i < views.size(); i++) {
        c.push_back(median(cpu[i]));
        dd.push_back(median(desc[i]));
        w.push_back(median(wall[i]));
    }
    return {percentile(c, 0.5), percentile(c, 0.99), percentile(dd, 0.5), percentile(dd, 0.99),
            percentile(w, 0.5), percentile(w, 0.99)};
}

struct dataset_stats {
    double seconds = -1;
    size_t classes = 0, instances = 0, views = 0;
};

dataset_stats time_dataset()
{
    dataset_stats s;
    const std::string out = HDP_BUILD_DIR "/bench-dataset";
    std::string cmd = "rm -rf " + out + " && " HDP_BUILD_DIR "/hdp-dataset --out " + out +
                      " --views 12 --seed 1 --jobs 2 >/dev/null 2>&1";
    auto t0 = clock_type::now();
    if (std::system(cmd.c_str()) != 0)
        return s;
    s.seconds = ms_since(t0) / 1000.0;
    tsv t;
    if (!read_tsv(out + "/manifest.tsv", t).empty())
        return s;
    std::set<std::string> cls, inst;
    for (const auto &r : t.rows)
        cls.insert(r[3]), inst.insert(r[2]);
    s.classes = cls.size();
    s.instances = inst.size();
    s.views = t.rows.size();
    cmd = "rm -rf " + out; // 170 MB of views, measured and counted
    if (std::system(cmd.c_str()) != 0)
        std::fprintf(stderr, "features_bench: could not remove %s\n", out.c_str());
    return s;
}

} // namespace

int main(int argc, char **argv)
{
    int runs = 5;
    bool dataset = true;
    for (int i = 1; i < argc; i++) {
        if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--no-dataset"))
            dataset = false;
    }
    std::vector<std::vector<float>> views = bench_views();
    if (views.empty()) {
        std::fprintf(stderr, "features_bench: no views (is sweethome3d-furniture installed?)\n");
        return 1;
    }
    std::vector<double> pts;
    for (const auto &v : views)
        pts.push_back(double(v.size() / 3));
    hdp_dict *d90 = build_dict(views, 90), *d2000 = build_dict(views, 2000), *d90_off = build_dict(views, 90, false);
    if (!d90 || !d2000 || !d90_off)
        return 1;
    timing t90 = time_bow(d90, views, runs), t2000 = time_bow(d2000, views, runs), t90_off = time_bow(d90_off, views, runs);
    dataset_stats ds = dataset ? time_dataset() : dataset_stats{};
    char json[2048];
    std::snprintf(json, sizeof json,
                  "{\n  \"views\": %zu,\n  \"points_p50\": %.0f,\n  \"runs\": %d,\n"
                  "  \"bow_p50_ms\": %.3f,\n  \"bow_p99_ms\": %.3f,\n"
                  "  \"describe_p50_ms\": %.3f,\n  \"describe_p99_ms\": %.3f,\n"
                  "  \"bow_wall_p50_ms\": %.3f,\n  \"bow_wall_p99_ms\": %.3f,\n"
                  "  \"bow_v2000_p50_ms\": %.3f,\n  \"bow_v2000_p99_ms\": %.3f,\n"
                  "  \"bow_v2000_wall_p50_ms\": %.3f,\n  \"bow_v2000_wall_p99_ms\": %.3f,\n"
                  "  \"bow_no_shape_p50_ms\": %.3f,\n  \"bow_no_shape_p99_ms\": %.3f,\n"
                  "  \"budget_bow_p99_ms\": %.1f,\n  \"dataset_build_s\": %.2f,\n  \"budget_dataset_build_s\": %.0f,\n"
                  "  \"dataset_classes\": %zu,\n  \"dataset_instances\": %zu,\n  \"dataset_views\": %zu\n}\n",
                  views.size(), median(pts), runs, t90.p50, t90.p99, t90.describe_p50, t90.describe_p99, t90.wall_p50, t90.wall_p99, t2000.p50, t2000.p99, t2000.wall_p50, t2000.wall_p99, t90_off.p50, t90_off.p99, budget_bow_p99_ms,
                  ds.seconds, budget_dataset_s, ds.classes, ds.instances, ds.views);
    std::fputs(json, stdout);
    mkdir("bench/out", 0755);
    if (FILE *f = std::fopen("bench/out/features.json", "w")) {
        std::fputs(json, f);
        std::fclose(f);
    }
    hdp_dict_free(d90);
    hdp_dict_free(d2000);
    hdp_dict_free(d90_off);
    bool ok = t90.p99 <= budget_bow_p99_ms && (!dataset || (ds.seconds >= 0 && ds.seconds <= budget_dataset_s));
    if (!ok)
        std::fprintf(stderr, "features_bench: a budget is missed\n");
    return ok ? 0 : 1;
}
