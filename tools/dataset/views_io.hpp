// Reading a manifest's views and describing them in parallel (hdp-dict, hdp-bow).
#ifndef HDP_TOOLS_VIEWS_IO_HPP
#define HDP_TOOLS_VIEWS_IO_HPP

#include <atomic>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "hdp/features.h"
#include "tsv.hpp"

struct manifest_view {
    std::string id, cls, instance, path; // path resolved against the manifest's folder
};

inline std::string read_manifest(const std::string &path, std::vector<manifest_view> &out)
{
    tsv t;
    std::string err = read_tsv(path, t);
    if (!err.empty())
        return err;
    int v = t.column("view_id"), p = t.column("path"), c = t.column("class"), i = t.column("instance");
    if (v < 0 || p < 0 || c < 0 || i < 0)
        return path + ": needs columns view_id, path, instance, class";
    for (const auto &r : t.rows) {
        const std::string &rel = r[size_t(p)];
        out.push_back({r[size_t(v)], r[size_t(c)], r[size_t(i)], rel[0] == '/' ? rel : dir_of(path) + "/" + rel});
    }
    return "";
}

// Calls f(i) for i in [0, n) on jobs threads.
inline void parallel_for(size_t n, unsigned jobs, const std::function<void(size_t)> &f)
{
    std::atomic<size_t> next{0};
    std::vector<std::thread> pool;
    for (unsigned j = 0; j < jobs; j++)
        pool.emplace_back([&] {
            for (size_t i; (i = next++) < n;)
                f(i);
        });
    for (std::thread &t : pool)
        t.join();
}

// Reads a PCD view and describes it with p; "" or an error naming the file.
inline std::string describe_file(const std::string &path, const hdp_feat_params &p, hdp_feat_view **out)
{
    hdp_cloud c{};
    hdp_feat_status st = hdp_pcd_read(path.c_str(), &c);
    if (st == HDP_FEAT_OK)
        st = hdp_feat_describe(c.xyz, c.n, c.viewpoint, &p, out);
    hdp_cloud_free(&c);
    return st == HDP_FEAT_OK ? "" : path + ": " + hdp_feat_status_str(st);
}

#endif
