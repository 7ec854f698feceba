// Feature pipeline: key-points, normals and spin images against PCL on real
// rendered views, bag of words, dictionary determinism and its file.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <pcl/features/normal_3d.h>
#include <pcl/features/spin_image.h>
#include <pcl/point_types.h>

#include "check.h"
#include "hdp/features.h"
#include "real_views.hpp"

namespace {

std::vector<std::vector<float>> g_views; // real views of a chair, a bottle and a cup

const std::vector<std::vector<float>> &views()
{
    if (g_views.empty())
        for (const char *name : {"Oak chair", "Wine bottle", "Coffee cup"})
            for (auto &v : real_views(name, 3, 11))
                g_views.push_back(v);
    return g_views;
}

size_t n_points(const std::vector<float> &v) { return v.size() / 3; }

// A seeded pseudo-random cloud in a 0.4 m cube, off the origin.
std::vector<float> random_cloud(size_t n, uint64_t seed)
{
    std::vector<float> x(3 * n);
    for (float &c : x) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        c = 0.4f * float(seed >> 40) / float(1 << 24) - 0.05f;
    }
    return x;
}

void check_keypoints_on(const std::vector<float> &xyz, double vs, const char **why)
{
    size_t n = n_points(xyz), k = 0;
    std::vector<uint32_t> idx(n);
    *why = nullptr;
    if (hdp_feat_keypoints(xyz.data(), n, vs, idx.data(), n, &k) != HDP_FEAT_OK) {
        *why = "status";
        return;
    }
    // brute force: the occupied voxels and the nearest point to each centre
    std::map<std::array<long, 3>, std::pair<double, size_t>> best;
    for (size_t i = 0; i < n; i++) {
        std::array<long, 3> v;
        double d2 = 0;
        for (int a = 0; a < 3; a++) {
            v[size_t(a)] = long(std::floor(double(xyz[3 * i + size_t(a)]) / vs));
            double c = (double(v[size_t(a)]) + 0.5) * vs - xyz[3 * i + size_t(a)];
            d2 += c * c;
        }
        auto it = best.find(v);
        if (it == best.end() || d2 < it->second.first)
            best[v] = {d2, i};
    }
    if (k != best.size()) {
        *why = "count differs from the occupied voxels";
        return;
    }
    std::set<size_t> want, got(idx.begin(), idx.begin() + long(k));
    for (auto &b : best)
        want.insert(b.second.second);
    if (want != got)
        *why = "a key-point is not the point nearest its voxel centre";
}

void keypoints_one_per_voxel_nearest_centre(void)
{
    const char *why;
    check_keypoints_on(random_cloud(5000, 3), 0.03, &why);
    CHECK_MSG(!why, "random cloud: %s", why);
    CHECK(!views().empty());
    for (const auto &v : views()) {
        check_keypoints_on(v, 0.03, &why);
        CHECK_MSG(!why, "rendered view: %s", why);
        check_keypoints_on(v, 0.011, &why);
        CHECK_MSG(!why, "rendered view, VS 0.011: %s", why);
    }
}

void keypoints_voxel_too_small_is_an_error(void)
{
    std::vector<float> xyz = {0, 0, 0, 1e5f, 1e5f, 1e5f, 1, 2, 3};
    std::vector<uint32_t> idx(3);
    size_t k = 99;
    CHECK(hdp_feat_keypoints(xyz.data(), 3, 0.01, idx.data(), 3, &k) == HDP_FEAT_ERR_VOXEL_RANGE);
    CHECK(k == 99);
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    hdp_feat_view *v = nullptr;
    CHECK(hdp_feat_describe(xyz.data(), 3, nullptr, &p, &v) == HDP_FEAT_ERR_VOXEL_RANGE && !v);
    CHECK(hdp_feat_keypoints(xyz.data(), 3, 0.01, idx.data(), 3, nullptr) == HDP_FEAT_ERR_NULL);
    CHECK(hdp_feat_keypoints(xyz.data(), 0, 0.01, idx.data(), 3, &k) == HDP_FEAT_ERR_CLOUD_EMPTY);
    CHECK(hdp_feat_keypoints(xyz.data(), 3, 0.0, idx.data(), 3, &k) == HDP_FEAT_ERR_PARAM);
    CHECK(hdp_feat_keypoints(xyz.data(), 3, 1.0, idx.data(), 1, &k) == HDP_FEAT_ERR_BUFFER_SMALL);
}

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const float *xyz, size_t n)
{
    pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
    for (size_t i = 0; i < n; i++)
        c->push_back(pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
    return c;
}

void normals_equal_pcl_on_real_views(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    for (const auto &xyz : views()) {
        hdp_feat_view *v = nullptr;
        CHECK(hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK);
        auto cloud = to_pcl(xyz.data(), n_points(xyz));
        pcl::IndicesPtr kp(new pcl::Indices(hdp_feat_view_keypoint_index(v),
                                            hdp_feat_view_keypoint_index(v) + hdp_feat_view_keypoints(v)));
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
        ne.setInputCloud(cloud);
        ne.setIndices(kp);
        ne.setRadiusSearch(p.normal_radius_m);
        pcl::PointCloud<pcl::Normal> ref;
        ne.compute(ref);
        size_t compared = 0;
        for (size_t k = 0; k < ref.size(); k++) {
            if (!std::isfinite(ref[k].normal_x))
                continue; // too few neighbours: ours falls back to the view direction
            const float *n = hdp_feat_view_normals(v) + 3 * k;
            double dot = n[0] * ref[k].normal_x + n[1] * ref[k].normal_y + n[2] * ref[k].normal_z;
            CHECK_MSG(dot > 0.9999, "key-point %zu: dot with PCL's normal %f", k, dot);
            compared++;
        }
        CHECK(compared > ref.size() / 2);
        hdp_feat_view_free(v);
    }
}

void spin_images_equal_pcl_on_real_views(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    CHECK(hdp_feat_descriptor_len(&p) == 153);
    size_t compared = 0;
    for (const auto &xyz : views()) {
        hdp_feat_view *v = nullptr;
        CHECK(hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK);
        const uint32_t K = hdp_feat_view_keypoints(v);
        auto surface = to_pcl(xyz.data(), n_points(xyz));
        pcl::PointCloud<pcl::PointXYZ>::Ptr kp(new pcl::PointCloud<pcl::PointXYZ>);
        pcl::PointCloud<pcl::Normal>::Ptr kn(new pcl::PointCloud<pcl::Normal>);
        for (uint32_t k = 0; k < K; k++) {
            kp->push_back((*surface)[hdp_feat_view_keypoint_index(v)[k]]);
            const float *n = hdp_feat_view_normals(v) + 3 * k;
            kn->push_back(pcl::Normal(n[0], n[1], n[2]));
        }
        pcl::SpinImageEstimation<pcl::PointXYZ, pcl::Normal, pcl::Histogram<153>> si(8, 0.0, 0);
        si.setInputCloud(kp);
        si.setInputNormals(kn);
        si.setSearchSurface(surface);
        si.setRadiusSearch(p.support_length_m);
        pcl::PointCloud<pcl::Histogram<153>> ref;
        si.compute(ref);
        CHECK(ref.size() == K);
        const float *ours = hdp_feat_view_descriptors(v);
        for (uint32_t k = 0; k < K; k++) {
            double sum = 0;
            for (int b = 0; b < 153; b++) {
                float d = std::fabs(ours[153 * k + uint32_t(b)] - ref[k].histogram[b]);
                CHECK_MSG(d < 1e-5f, "key-point %u bin %d: ours %g, PCL %g", k, b, ours[153 * k + uint32_t(b)],
                          ref[k].histogram[b]);
                sum += ours[153 * k + uint32_t(b)];
            }
            CHECK_MSG(std::fabs(sum - 1.0) < 1e-4, "image %u sums to %g", k, sum);
            compared++;
        }
        hdp_feat_view_free(v);
    }
    CHECK(compared > 200);
}

// With a support angle, PCL is right only when its input is the whole cloud
// (normals for every point) and the key-points are given as indices.
void spin_images_with_support_angle_equal_pcl(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    p.support_angle_cos = 0.5;
    size_t compared = 0, differ = 0;
    double worst_all = 0;
    for (const auto &xyz : views()) {
        hdp_feat_view *v = nullptr;
        CHECK(hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK);
        auto cloud = to_pcl(xyz.data(), n_points(xyz));
        pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
        pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
        ne.setInputCloud(cloud);
        ne.setRadiusSearch(p.normal_radius_m);
        ne.compute(*normals);
        for (size_t i = 0; i < normals->size(); i++)
            if (!std::isfinite((*normals)[i].normal_x)) { // ours: the direction to the viewpoint
                Eigen::Vector3f t = -(*cloud)[i].getVector3fMap().normalized();
                (*normals)[i] = pcl::Normal(t.x(), t.y(), t.z());
            }
        const uint32_t K = hdp_feat_view_keypoints(v);
        pcl::IndicesPtr kp(new pcl::Indices(hdp_feat_view_keypoint_index(v), hdp_feat_view_keypoint_index(v) + K));
        pcl::SpinImageEstimation<pcl::PointXYZ, pcl::Normal, pcl::Histogram<153>> si(8, p.support_angle_cos, 0);
        si.setInputCloud(cloud);
        si.setInputNormals(normals);
        si.setIndices(kp);
        si.setRadiusSearch(p.support_length_m);
        pcl::PointCloud<pcl::Histogram<153>> ref;
        si.compute(ref);
        CHECK(ref.size() == K);
        for (uint32_t k = 0; k < K; k++) {
            double worst = 0;
            for (int b = 0; b < 153; b++)
                worst = std::max(worst, double(std::fabs(hdp_feat_view_descriptors(v)[153 * k + uint32_t(b)] -
                                                         ref[k].histogram[b])));
            compared++;
            differ += worst > 1e-5;
            worst_all = std::max(worst_all, worst);
        }
        hdp_feat_view_free(v);
    }
    // A neighbour whose normal is within rounding of the support angle may fall
    // on either side (normals of near-degenerate neighbourhoods depend on the
    // summation order): then a point or two move, and bins by ~1e-4 to 3e-3.
    CHECK_MSG(compared > 200 && differ * 50 <= compared && worst_all < 1e-2, "%zu of %zu images differ, by up to %g",
              differ, compared, worst_all);
}

// Descriptors of all views (for dictionaries).
std::vector<float> all_descriptors(const hdp_feat_params &p)
{
    std::vector<float> all;
    for (const auto &xyz : views()) {
        hdp_feat_view *v = nullptr;
        if (hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) != HDP_FEAT_OK)
            continue;
        const float *d = hdp_feat_view_descriptors(v);
        all.insert(all.end(), d, d + size_t(hdp_feat_view_keypoints(v)) * hdp_feat_descriptor_len(&p));
        hdp_feat_view_free(v);
    }
    return all;
}

void dictionary_identical_for_same_seed_and_data(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    std::vector<float> d = all_descriptors(p);
    const size_t n = d.size() / 153;
    CHECK(n > 200);
    hdp_dict *a = nullptr, *b = nullptr, *c = nullptr;
    CHECK(hdp_dict_build(d.data(), n, 153, &p, 40, 5, 20, &a) == HDP_FEAT_OK);
    CHECK(hdp_dict_build(d.data(), n, 153, &p, 40, 5, 20, &b) == HDP_FEAT_OK);
    CHECK(hdp_dict_build(d.data(), n, 153, &p, 40, 6, 20, &c) == HDP_FEAT_OK);
    CHECK(hdp_dict_words(a) == 40 && hdp_dict_dim(a) == 153);
    CHECK(std::memcmp(hdp_dict_centres(a), hdp_dict_centres(b), 40 * 153 * sizeof(float)) == 0);
    CHECK(hdp_dict_checksum(a) == hdp_dict_checksum(b));
    CHECK(hdp_dict_checksum(a) != hdp_dict_checksum(c));
    // every word is used: k-means++ seeds on distinct points and empty clusters are re-seeded
    std::vector<uint32_t> w(n);
    CHECK(hdp_dict_nearest(a, d.data(), n, w.data()) == HDP_FEAT_OK);
    CHECK(std::set<uint32_t>(w.begin(), w.end()).size() == 40);
    hdp_dict_free(a);
    hdp_dict_free(b);
    hdp_dict_free(c);
}

void dictionary_rejects_bad_input(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    std::vector<float> same(153 * 50, 0.01f);
    hdp_dict *d = nullptr;
    CHECK(hdp_dict_build(same.data(), 50, 153, &p, 10, 1, 5, &d) == HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS && !d);
    CHECK(hdp_dict_build(same.data(), 5, 153, &p, 10, 1, 5, &d) == HDP_FEAT_ERR_TOO_FEW_DESCRIPTORS);
    CHECK(hdp_dict_build(same.data(), 50, 152, &p, 10, 1, 5, &d) == HDP_FEAT_ERR_DIM);
    CHECK(hdp_dict_build(same.data(), 50, 153, &p, 1, 1, 5, &d) == HDP_FEAT_ERR_PARAM);
    same[7] = NAN;
    CHECK(hdp_dict_build(same.data(), 50, 153, &p, 10, 1, 5, &d) == HDP_FEAT_ERR_PARAM);
    p.image_width = 1;
    CHECK(hdp_dict_build(same.data(), 50, 153, &p, 10, 1, 5, &d) == HDP_FEAT_ERR_PARAM);
}

void bag_of_words_counts_sum_to_keypoints(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    std::vector<float> d = all_descriptors(p);
    hdp_dict *dict = nullptr;
    CHECK(hdp_dict_build(d.data(), d.size() / 153, 153, &p, 60, 2, 20, &dict) == HDP_FEAT_OK);
    const uint32_t vocab = hdp_dict_vocab(dict);
    CHECK(hdp_dict_words(dict) == 60 && vocab == 60 + 16 + 3 * 8);
    for (const auto &xyz : views()) {
        std::vector<uint32_t> ids(vocab);
        std::vector<hdp_real> counts(vocab);
        uint32_t n = 0, kp = 0;
        CHECK(hdp_feat_cloud_bow(dict, xyz.data(), n_points(xyz), nullptr, ids.data(), counts.data(), vocab, &n,
                                 &kp) == HDP_FEAT_OK);
        double sum = 0, shape = 0;
        for (uint32_t i = 0; i < n; i++) {
            CHECK((i == 0 || ids[i] > ids[i - 1]) && ids[i] < vocab && counts[i] > 0);
            if (ids[i] < 60) {
                CHECK(counts[i] >= 1 && counts[i] == std::floor(counts[i]));
                sum += counts[i];
            } else {
                shape += counts[i];
            }
        }
        CHECK_MSG(sum == kp && kp > 0, "counts sum to %g, %u key-points", sum, kp);
        CHECK_MSG(std::fabs(shape - 2 * p.shape_tokens) < 1e-4, "shape words sum to %g", shape);
        // each key-point's word is the nearest centre (brute force, double precision)
        hdp_feat_view *v = nullptr;
        CHECK(hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK);
        std::vector<uint32_t> w(kp);
        CHECK(hdp_dict_nearest(dict, hdp_feat_view_descriptors(v), kp, w.data()) == HDP_FEAT_OK);
        for (uint32_t k = 0; k < kp; k++) {
            const float *x = hdp_feat_view_descriptors(v) + 153 * k;
            double best = HUGE_VAL, got = 0;
            for (uint32_t c = 0; c < 60; c++) {
                double s = 0;
                for (int b = 0; b < 153; b++) {
                    double e = double(x[b]) - hdp_dict_centres(dict)[153 * c + uint32_t(b)];
                    s += e * e;
                }
                best = std::min(best, s);
                if (c == w[k])
                    got = s;
            }
            CHECK_MSG(got <= best + 1e-6, "key-point %u: word at %g, nearest at %g", k, got, best);
        }
        hdp_feat_view_free(v);
        CHECK(hdp_feat_cloud_bow(dict, xyz.data(), n_points(xyz), nullptr, ids.data(), counts.data(), 1, &n, &kp) ==
              HDP_FEAT_ERR_BUFFER_SMALL);
    }
    hdp_dict_free(dict);
}

// Index of the nearest row of c [v][dim] to x by brute force in double; its distance in *d2.
uint32_t brute_nearest(const float *x, const float *c, uint32_t v, uint32_t dim, double *d2)
{
    uint32_t best = 0;
    *d2 = HUGE_VAL;
    for (uint32_t w = 0; w < v; w++) {
        double s = 0;
        for (uint32_t k = 0; k < dim; k++)
            s += (double(x[k]) - c[size_t(w) * dim + k]) * (double(x[k]) - c[size_t(w) * dim + k]);
        if (s < *d2)
            *d2 = s, best = w;
    }
    return best;
}

void nearest_word_exact_at_large_v(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    std::vector<float> d = all_descriptors(p);
    const size_t n = d.size() / 153;
    std::vector<float> noise = random_cloud(153 * 400 / 3, 5); // unstructured queries: a weak bound
    for (uint32_t words : {500u, 1000u}) {
        hdp_dict *dict = nullptr;
        CHECK(hdp_dict_build(d.data(), n, 153, &p, words, 3, 5, &dict) == HDP_FEAT_OK);
        for (const std::vector<float> *q : {&d, &noise}) {
            const size_t m = q->size() / 153;
            std::vector<uint32_t> w(m);
            CHECK(hdp_dict_nearest(dict, q->data(), m, w.data()) == HDP_FEAT_OK);
            for (size_t i = 0; i < m; i++) {
                double best, got;
                brute_nearest(&(*q)[153 * i], hdp_dict_centres(dict), words, 153, &best);
                brute_nearest(&(*q)[153 * i], hdp_dict_centres(dict) + size_t(w[i]) * 153, 1, 153, &got);
                CHECK_MSG(got <= best * (1 + 1e-5) + 1e-9, "V %u query %zu: word at %g, nearest at %g", words, i, got, best);
            }
        }
        hdp_dict_free(dict);
    }
}

std::vector<unsigned char> slurp(const char *path)
{
    std::vector<unsigned char> b;
    if (FILE *f = std::fopen(path, "rb")) {
        int c;
        while ((c = std::fgetc(f)) != EOF)
            b.push_back((unsigned char)c);
        std::fclose(f);
    }
    return b;
}

void spit(const char *path, const std::vector<unsigned char> &b)
{
    FILE *f = std::fopen(path, "wb");
    if (!b.empty())
        std::fwrite(b.data(), 1, b.size(), f);
    std::fclose(f);
}

hdp_feat_status load_status(const char *path)
{
    hdp_dict *d = nullptr;
    hdp_feat_status st = hdp_dict_load(path, &d);
    hdp_dict_free(d);
    return st;
}

void dictionary_file_roundtrip_and_corruption(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    p.voxel_size_m = 0.03; // not the default: the file must carry it
    std::vector<float> d = all_descriptors(p);
    hdp_dict *a = nullptr, *b = nullptr;
    CHECK(hdp_dict_build(d.data(), d.size() / 153, 153, &p, 30, 9, 10, &a) == HDP_FEAT_OK);
    const std::string path_s = HDP_BUILD_DIR "/test-features-dict.bin";
    const char *path = path_s.c_str();
    CHECK(hdp_dict_save(a, path) == HDP_FEAT_OK);
    CHECK(hdp_dict_load(path, &b) == HDP_FEAT_OK);
    CHECK(hdp_dict_checksum(a) == hdp_dict_checksum(b));
    CHECK(std::memcmp(hdp_dict_centres(a), hdp_dict_centres(b), 30 * 153 * sizeof(float)) == 0);
    hdp_feat_params q;
    hdp_dict_params(b, &q);
    CHECK(q.voxel_size_m == 0.03 && q.image_width == 8 && q.support_length_m == 0.1);
    CHECK(q.shape_bins == 16 && q.extent_bins == 8 && q.shape_tokens == 30 && q.shape_max_m == 0.45);
    CHECK(hdp_dict_vocab(b) == 30 + 40);
    hdp_dict_free(a);
    hdp_dict_free(b);
    const std::vector<unsigned char> good = slurp(path);
    const std::string bad_s = HDP_BUILD_DIR "/test-features-bad.bin";
    const char *bad = bad_s.c_str();
    std::vector<unsigned char> x = good;
    x[100] ^= 0x40;
    spit(bad, x);
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_CHECKSUM);
    spit(bad, std::vector<unsigned char>(good.begin(), good.begin() + long(good.size() / 2)));
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_TRUNCATED);
    spit(bad, std::vector<unsigned char>(good.begin(), good.begin() + 20));
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_TRUNCATED);
    x = good;
    x[0] = 'X';
    spit(bad, x);
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_MAGIC);
    x = good;
    x[8] = 9;
    spit(bad, x);
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_VERSION);
    x = good;
    x.push_back(0);
    spit(bad, x);
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_CORRUPT);
    spit(bad, {});
    CHECK(load_status(bad) == HDP_FEAT_ERR_DICT_MAGIC);
    CHECK(load_status(HDP_BUILD_DIR "/no-such-dictionary.bin") == HDP_FEAT_ERR_IO_OPEN);
    CHECK(hdp_dict_save(nullptr, path) == HDP_FEAT_ERR_NULL);
    // every damage gives a status and never a dictionary: truncations and byte flips
    uint64_t r = 12345;
    for (int k = 0; k < 300; k++) {
        r = r * 6364136223846793005ull + 1442695040888963407ull;
        x = good;
        if (k % 2)
            x.resize(size_t(r >> 33) % good.size());
        else
            x[size_t(r >> 33) % good.size()] ^= uint8_t(1 + (r >> 20) % 255);
        spit(bad, x);
        hdp_feat_status st = load_status(bad);
        CHECK_MSG(st != HDP_FEAT_OK && st < HDP_FEAT_STATUS_COUNT, "damage %d loaded (%d)", k, int(st));
    }
    std::remove(bad);
    std::remove(path);
}

// A seeded uniform solid box lx x ly x lz (metres), rotated by R and moved to t.
std::vector<float> box_cloud(size_t n, double lx, double ly, double lz, const double R[9], const double t[3])
{
    std::vector<float> x = random_cloud(n, 77), out(3 * n);
    for (size_t i = 0; i < n; i++) {
        const double u[3] = {(x[3 * i] + 0.05) / 0.4 * lx, (x[3 * i + 1] + 0.05) / 0.4 * ly, (x[3 * i + 2] + 0.05) / 0.4 * lz};
        for (int r = 0; r < 3; r++)
            out[3 * i + size_t(r)] = float(R[3 * r] * u[0] + R[3 * r + 1] * u[1] + R[3 * r + 2] * u[2] + t[r]);
    }
    return out;
}

// The rotation by angle a about the unit axis of (x, y, z), row-major.
void rotation(double x, double y, double z, double a, double R[9])
{
    const double l = std::sqrt(x * x + y * y + z * z), c = std::cos(a), s = std::sin(a);
    x /= l, y /= l, z /= l;
    const double r[9] = {c + x * x * (1 - c),     x * y * (1 - c) - z * s, x * z * (1 - c) + y * s,
                         y * x * (1 - c) + z * s, c + y * y * (1 - c),     y * z * (1 - c) - x * s,
                         z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)};
    std::copy(r, r + 9, R);
}

std::vector<hdp_real> shape_of(const std::vector<float> &xyz, const hdp_feat_params &p)
{
    hdp_feat_view *v = nullptr;
    std::vector<hdp_real> out;
    if (hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK && hdp_feat_view_shape(v))
        out.assign(hdp_feat_view_shape(v), hdp_feat_view_shape(v) + hdp_feat_shape_words(&p));
    hdp_feat_view_free(v);
    return out;
}

// Sum of |a - b| over entries [from, to).
double l1(const std::vector<hdp_real> &a, const std::vector<hdp_real> &b, size_t from, size_t to)
{
    double s = 0;
    for (size_t i = from; i < to; i++)
        s += std::fabs(double(a[i]) - double(b[i]));
    return s;
}

// The bin of each principal extent (largest first), -1 when its block is not one word of tokens/3.
std::vector<int> extent_bins_of(const std::vector<hdp_real> &s, const hdp_feat_params &p)
{
    std::vector<int> bins;
    for (uint32_t i = 0; i < 3; i++) {
        int bin = -1, nonzero = 0;
        for (uint32_t q = 0; q < p.extent_bins; q++)
            if (s[p.shape_bins + i * p.extent_bins + q] != 0) {
                nonzero++;
                bin = std::fabs(s[p.shape_bins + i * p.extent_bins + q] - p.shape_tokens / 3) < 1e-5 ? int(q) : -1;
            }
        bins.push_back(nonzero == 1 ? bin : -1);
    }
    return bins;
}

// Rotation invariance tolerance: the same point pairs are drawn, so a rigid
// motion changes a D2 distance only by float rounding (~1e-7 m); at most 5
// of the 2000 pairs may cross a bin edge (L1 <= 10 pairs' weight, 0.15 tokens
// of 30), and the extents (PCA on the moved cloud) must land in the same bins.
void shape_words_deterministic_rigid_invariant_scale_variant(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    const size_t S = hdp_feat_shape_words(&p), B = p.shape_bins;
    CHECK(S == 40);
    double R[9];
    rotation(1, 2, 3, 0.7, R);
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[3] = {0.3, -0.2, 1.1}, zero[3] = {0, 0, 0};
    // a box of known extents: 94 % of each edge between the 3rd and 97th percentiles
    std::vector<float> box = box_cloud(20000, 0.4, 0.2, 0.1, I, zero);
    std::vector<hdp_real> a = shape_of(box, p), b = shape_of(box, p), moved = shape_of(box_cloud(20000, 0.4, 0.2, 0.1, R, t), p);
    CHECK(a.size() == S && b.size() == S && moved.size() == S);
    if (a.size() != S || moved.size() != S)
        return;
    CHECK(std::memcmp(a.data(), b.data(), S * sizeof(hdp_real)) == 0);
    CHECK((extent_bins_of(a, p) == std::vector<int>{6, 3, 1})); // 0.376, 0.188, 0.094 m in 0.05625 m bins
    CHECK(extent_bins_of(moved, p) == extent_bins_of(a, p));
    CHECK_MSG(l1(a, moved, 0, B) <= 0.15, "D2 moved by %g tokens", l1(a, moved, 0, B));
    std::vector<hdp_real> half = shape_of(box_cloud(20000, 0.2, 0.1, 0.05, I, zero), p);
    CHECK((extent_bins_of(half, p) == std::vector<int>{3, 1, 0}));
    CHECK_MSG(l1(a, half, 0, B) > 10, "D2 of the half-size box moved by only %g tokens", l1(a, half, 0, B));
    for (const auto &xyz : views()) {
        std::vector<float> rot(xyz.size()), big(xyz.size());
        for (size_t i = 0; i < n_points(xyz); i++)
            for (int r = 0; r < 3; r++) {
                const float *q = &xyz[3 * i];
                rot[3 * i + size_t(r)] = float(R[3 * r] * q[0] + R[3 * r + 1] * q[1] + R[3 * r + 2] * q[2] + t[r]);
                big[3 * i + size_t(r)] = 1.5f * q[r];
            }
        std::vector<hdp_real> s = shape_of(xyz, p), again = shape_of(xyz, p), r = shape_of(rot, p), g = shape_of(big, p);
        CHECK(s.size() == S && r.size() == S && g.size() == S && again == s);
        if (s.size() != S || r.size() != S || g.size() != S)
            continue;
        double d2 = 0, ext = 0;
        for (size_t i = 0; i < S; i++)
            (i < B ? d2 : ext) += s[i];
        CHECK_MSG(std::fabs(d2 - p.shape_tokens) < 1e-4 && std::fabs(ext - p.shape_tokens) < 1e-4,
                  "D2 words sum to %g, extent words to %g (want %g each)", d2, ext, p.shape_tokens);
        CHECK_MSG(l1(s, r, 0, B) <= 0.15, "D2 of a rotated view moved by %g tokens", l1(s, r, 0, B));
        CHECK(extent_bins_of(s, p) == extent_bins_of(r, p) && extent_bins_of(s, p)[0] >= 0);
        CHECK_MSG(l1(s, g, 0, S) > 1, "the 1.5x view's shape words moved by only %g tokens", l1(s, g, 0, S));
    }
    p.shape_bins = 0; // channel off
    CHECK(hdp_feat_shape_words(&p) == 0 && shape_of(box, p).empty());
}

// The defaults are the paper's IW and SL and the study's VS (docs/core.md,
// "The key-point voxel"), with the shape channel on.
void defaults_are_the_studied_ones(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    CHECK(p.image_width == 8 && p.voxel_size_m == 0.025 && p.support_length_m == 0.1);
    CHECK(p.support_angle_cos == 0.0 && p.normal_radius_m == 0.03);
    CHECK(p.shape_bins == 16 && p.extent_bins == 8 && p.shape_tokens == 30 && p.shape_max_m == 0.45);
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_OK);
}

void shape_params_checked(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_OK);
    p.shape_bins = 1025;
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_ERR_PARAM);
    hdp_feat_params_default(&p);
    p.extent_bins = 5000;
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_ERR_PARAM);
    hdp_feat_params_default(&p);
    p.shape_tokens = 0;
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_ERR_PARAM);
    p.shape_tokens = NAN;
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_ERR_PARAM);
    hdp_feat_params_default(&p);
    p.shape_max_m = -0.1;
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_ERR_PARAM);
    hdp_feat_params_default(&p);
    p.extent_bins = 0; // D2 only
    CHECK(hdp_feat_params_check(&p) == HDP_FEAT_OK && hdp_feat_shape_words(&p) == 16);
}

uint64_t fnv1a(const std::vector<unsigned char> &b)
{
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : b)
        h = (h ^ c) * 0x100000001b3ull;
    return h;
}

// A version-1 file (56-byte header, no shape fields) loads with the channel
// off; its bags of words have only spin-image words.
void version1_dictionary_loads_with_shape_off(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    std::vector<float> d = all_descriptors(p);
    hdp_dict *a = nullptr, *b = nullptr;
    CHECK(hdp_dict_build(d.data(), d.size() / 153, 153, &p, 20, 4, 10, &a) == HDP_FEAT_OK);
    const std::string path_s = HDP_BUILD_DIR "/test-features-v2.bin", v1_s = HDP_BUILD_DIR "/test-features-v1.bin";
    CHECK(hdp_dict_save(a, path_s.c_str()) == HDP_FEAT_OK);
    const std::vector<unsigned char> v2 = slurp(path_s.c_str());
    CHECK(v2.size() == 80 + 20 * 153 * 4 + 8 && v2[8] == 2);
    std::vector<unsigned char> v1(v2.begin(), v2.begin() + 56);
    v1[8] = 1;
    v1.insert(v1.end(), v2.begin() + 80, v2.end() - 8);
    const uint64_t h = fnv1a(v1);
    for (int i = 0; i < 8; i++)
        v1.push_back(uint8_t(h >> (8 * i)));
    spit(v1_s.c_str(), v1);
    CHECK(hdp_dict_load(v1_s.c_str(), &b) == HDP_FEAT_OK);
    if (!b) {
        hdp_dict_free(a);
        return;
    }
    hdp_feat_params q;
    hdp_dict_params(b, &q);
    CHECK(q.shape_bins == 0 && hdp_dict_words(b) == 20 && hdp_dict_vocab(b) == 20 && hdp_dict_vocab(a) == 60);
    CHECK(std::memcmp(hdp_dict_centres(a), hdp_dict_centres(b), 20 * 153 * sizeof(float)) == 0);
    const std::vector<float> &xyz = views()[0];
    std::vector<uint32_t> ids(60);
    std::vector<hdp_real> counts(60);
    uint32_t n = 0, kp = 0;
    CHECK(hdp_feat_cloud_bow(b, xyz.data(), n_points(xyz), nullptr, ids.data(), counts.data(), 60, &n, &kp) ==
          HDP_FEAT_OK);
    double sum = 0;
    for (uint32_t i = 0; i < n; i++)
        sum += ids[i] < 20 ? counts[i] : 1e9;
    CHECK_MSG(sum == kp, "v1 bag of words sums to %g, %u key-points", sum, kp);
    // a view described with the shape channel does not fit a dictionary without it
    hdp_feat_view *v = nullptr;
    CHECK(hdp_feat_describe(xyz.data(), n_points(xyz), nullptr, &p, &v) == HDP_FEAT_OK);
    CHECK(hdp_feat_view_bow(b, v, ids.data(), counts.data(), 60, &n) == HDP_FEAT_ERR_DIM);
    CHECK(hdp_feat_view_bow(a, v, ids.data(), counts.data(), 60, &n) == HDP_FEAT_OK);
    hdp_feat_view_free(v);
    hdp_dict_free(a);
    hdp_dict_free(b);
    std::remove(path_s.c_str());
    std::remove(v1_s.c_str());
}

void describe_rejects_bad_clouds(void)
{
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    hdp_feat_view *v = nullptr;
    std::vector<float> xyz = random_cloud(100, 1);
    CHECK(hdp_feat_describe(xyz.data(), 0, nullptr, &p, &v) == HDP_FEAT_ERR_CLOUD_EMPTY && !v);
    xyz[40] = INFINITY;
    CHECK(hdp_feat_describe(xyz.data(), 100, nullptr, &p, &v) == HDP_FEAT_ERR_CLOUD_NONFINITE && !v);
    xyz[40] = 0.1f;
    p.support_length_m = -1;
    CHECK(hdp_feat_describe(xyz.data(), 100, nullptr, &p, &v) == HDP_FEAT_ERR_PARAM && !v);
    hdp_feat_params_default(&p);
    p.image_width = 5; // any width works, not only PCL's precompiled 8
    CHECK(hdp_feat_describe(xyz.data(), 100, nullptr, &p, &v) == HDP_FEAT_OK);
    CHECK(hdp_feat_descriptor_len(&p) == 66 && hdp_feat_view_keypoints(v) > 0);
    hdp_feat_view_free(v);
    for (int s = 0; s < HDP_FEAT_STATUS_COUNT + 1; s++)
        CHECK(hdp_feat_status_str(hdp_feat_status(s)) != nullptr);
}

void support_angle_keeps_only_aligned_neighbours(void)
{
    // two perpendicular planes meeting at x = 0: at a key-point far from the
    // edge with a support angle of 45 degrees, the other plane drops out
    std::vector<float> xyz;
    for (int i = 0; i < 40; i++)
        for (int j = 0; j < 40; j++) {
            float a = float(i) * 0.005f, b = float(j) * 0.005f - 0.1f;
            xyz.insert(xyz.end(), {a, b, 1.0f});        // plane z = 1
            xyz.insert(xyz.end(), {0.0f, b, 1.0f - a}); // plane x = 0
        }
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    hdp_feat_view *all = nullptr, *aligned = nullptr;
    CHECK(hdp_feat_describe(xyz.data(), xyz.size() / 3, nullptr, &p, &all) == HDP_FEAT_OK);
    p.support_angle_cos = std::cos(M_PI / 4);
    CHECK(hdp_feat_describe(xyz.data(), xyz.size() / 3, nullptr, &p, &aligned) == HDP_FEAT_OK);
    size_t differ = 0;
    const uint32_t K = hdp_feat_view_keypoints(all);
    for (size_t i = 0; i < size_t(K) * 153; i++)
        differ += std::fabs(hdp_feat_view_descriptors(all)[i] - hdp_feat_view_descriptors(aligned)[i]) > 1e-6f;
    CHECK(differ > 0);
    // a key-point on a plane, over 0.1 m from the other: its image has no out-of-plane mass
    for (uint32_t k = 0; k < K; k++) {
        const float *q = &xyz[3 * size_t(hdp_feat_view_keypoint_index(aligned)[k])];
        const float *d = hdp_feat_view_descriptors(aligned) + 153 * k;
        if (!(q[2] == 1.0f && q[0] > 0.06f && q[0] < 0.14f))
            continue;
        double off = 0; // columns beta != 0 (|beta| beyond one bin) hold the other plane
        for (int r = 0; r < 9; r++)
            for (int c = 0; c < 17; c++)
                if (c < 7 || c > 9)
                    off += d[r * 17 + c];
        CHECK_MSG(off < 1e-6, "key-point %u keeps %g of the other plane", k, off);
    }
    hdp_feat_view_free(all);
    hdp_feat_view_free(aligned);
}

} // namespace

int main(void)
{
    if (furniture_archives().empty()) {
        std::printf("SKIP features: sweethome3d-furniture is not installed (make deps)\n");
        return 0;
    }
    RUN(keypoints_one_per_voxel_nearest_centre);
    RUN(keypoints_voxel_too_small_is_an_error);
    RUN(normals_equal_pcl_on_real_views);
    RUN(spin_images_equal_pcl_on_real_views);
    RUN(spin_images_with_support_angle_equal_pcl);
    RUN(dictionary_identical_for_same_seed_and_data);
    RUN(dictionary_rejects_bad_input);
    RUN(bag_of_words_counts_sum_to_keypoints);
    RUN(nearest_word_exact_at_large_v);
    RUN(dictionary_file_roundtrip_and_corruption);
    RUN(describe_rejects_bad_clouds);
    RUN(support_angle_keeps_only_aligned_neighbours);
    RUN(shape_words_deterministic_rigid_invariant_scale_variant);
    RUN(defaults_are_the_studied_ones);
    RUN(shape_params_checked);
    RUN(version1_dictionary_loads_with_shape_off);
    CHECK_EXIT();
}
