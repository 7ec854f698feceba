// Normals and spin images at the key-points of one view (and its shape words, shape.cpp).
// Normals: PCL's plane fit (pcl::computePointNormal) over a radius
// neighbourhood; neighbours come from neighbour_grid (grid.hpp).
// Spin images: the rectangular, non-angular spin image of
// pcl::SpinImageEstimation (same bins, bilinear weights and normalisation,
// but accumulated in single precision), written here so that any image
// width works (PCL 1.13 precompiles only width 8) and the key-point normals
// are the rotation axes without PCL's search-surface normal trap;
// tests/features checks it equals PCL's.
#include <algorithm>
#include <cmath>
#include <memory>

#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "grid.hpp"
#include "internal.hpp"

namespace {

using cloud_t = pcl::PointCloud<pcl::PointXYZ>;

// Grid cells per search radius: finer cells visit fewer points outside the
// ball but more cells (2 measured best on the dataset's views).
constexpr int grid_divisions = 2;

cloud_t::Ptr make_cloud(const float *xyz, size_t n)
{
    cloud_t::Ptr c(new cloud_t);
    c->resize(n);
    for (size_t i = 0; i < n; i++)
        (*c)[i] = pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    return c;
}

// Unit normal at point i towards the viewpoint; the direction to the viewpoint
// when the neighbourhood is too small for a plane.
Eigen::Vector3f normal_at(const cloud_t &cloud, const hdp_feat::neighbour_grid &grid, size_t i, double radius,
                          const Eigen::Vector3f &vp, pcl::Indices &nn)
{
    const Eigen::Vector3f p = cloud[i].getVector3fMap();
    const float r2 = float(radius * radius);
    nn.clear();
    grid.visit(p.data(), [&](uint32_t j, const float *q) {
        if ((Eigen::Map<const Eigen::Vector3f>(q) - p).squaredNorm() <= r2)
            nn.push_back(pcl::index_t(j));
    });
    Eigen::Vector3f towards = vp - p;
    Eigen::Vector4f plane;
    float curvature;
    if (nn.size() < 3 || !pcl::computePointNormal(cloud, nn, plane, curvature) || !std::isfinite(plane[0])) {
        float len = towards.norm();
        return len > 0.f ? Eigen::Vector3f(towards / len) : Eigen::Vector3f(0.f, 0.f, -1.f);
    }
    Eigen::Vector3f nrm = plane.head<3>();
    if (nrm.dot(towards) < 0.f)
        nrm = -nrm;
    return nrm.normalized();
}

struct spin_geometry {
    int width;          // IW
    float inv_bin;      // 1 / the bin edge (SL / sqrt 2 / IW), 1/metres
    float extent;       // bin * width: the support cylinder's radius and half-height
    double cos_support; // support angle cosine (0 = all)
};

// One neighbour's contribution to the image m [IW+1][2IW+1], as PCL's
// computeSiForPoint (the same bins and bilinear weights) but in single
// precision, with the cylinder test done on squared lengths first (about
// half of the support sphere lies outside it). The bilinear weights are
// continuous across bin edges, so a rounding that moves a point over an edge
// changes the image only by a rounding (tests/features: within 1e-5 of PCL's).
void add_neighbour(const spin_geometry &g, const Eigen::Vector3f &dir, const Eigen::Vector3f &axis, float *m)
{
    const float n2 = dir.squaredNorm();
    if (n2 < 1e-20f)
        return; // the key-point itself
    const float beta = dir.dot(axis);
    if (std::fabs(beta) >= g.extent)
        return; // outside the cylinder
    const float a2 = n2 - beta * beta;
    if (a2 >= g.extent * g.extent)
        return;
    const float as = std::sqrt(std::max(a2, 0.f)) * g.inv_bin, bs = beta * g.inv_bin + float(g.width);
    const int ab = std::min(int(as), g.width - 1), bb = std::min(int(bs), 2 * g.width - 1);
    const float a = std::min(as - float(ab), 1.f), b = std::min(bs - float(bb), 1.f);
    const int cols = 2 * g.width + 1;
    float *row = &m[ab * cols + bb];
    row[0] += (1 - a) * (1 - b);
    row[1] += (1 - a) * b;
    row[cols] += a * (1 - b);
    row[cols + 1] += a * b;
}

// Whether neighbour j passes the support-angle test (normals of both signs count).
bool within_support(const spin_geometry &g, const Eigen::Vector3f &axis, const float *nj)
{
    if (g.cos_support <= 0.0)
        return true;
    double c = axis.x() * nj[0] + axis.y() * nj[1] + axis.z() * nj[2];
    return std::fabs(c) >= g.cos_support;
}

// The spin image at key-point `centre` into out; neighbours from the grid of
// radius SL (the support cylinder lies within SL of the key-point).
void spin_image(const spin_geometry &g, const hdp_feat::neighbour_grid &grid, const float *centre,
                const Eigen::Vector3f &axis, const std::vector<float> &all_normals, std::vector<float> &m,
                float *out)
{
    std::fill(m.begin(), m.end(), 0.f);
    const Eigen::Vector3f o = Eigen::Map<const Eigen::Vector3f>(centre);
    grid.visit(centre, [&](uint32_t j, const float *q) {
        if (all_normals.empty() || within_support(g, axis, &all_normals[3 * size_t(j)]))
            add_neighbour(g, Eigen::Vector3f(Eigen::Map<const Eigen::Vector3f>(q) - o), axis, m.data());
    });
    double sum = 0.0;
    for (float x : m)
        sum += double(x);
    const double scale = sum > 0.0 ? 1.0 / sum : 1.0; // PCL's: normalise unless nothing but the point
    for (size_t k = 0; k < m.size(); k++)
        out[k] = float(double(m[k]) * scale);
}

hdp_feat_status check_cloud(const float *xyz, size_t n)
{
    if (n == 0)
        return HDP_FEAT_ERR_CLOUD_EMPTY;
    if (n > UINT32_MAX)
        return HDP_FEAT_ERR_PARAM;
    for (size_t i = 0; i < 3 * n; i++)
        if (!std::isfinite(xyz[i]))
            return HDP_FEAT_ERR_CLOUD_NONFINITE;
    return HDP_FEAT_OK;
}

hdp_feat_status describe(const float *xyz, size_t n, const Eigen::Vector3f &vp, const hdp_feat_params &p,
                         hdp_feat_view &v)
{
    cloud_t::Ptr cloud = make_cloud(xyz, n);
    hdp_feat::neighbour_grid near, support;
    hdp_feat_status st = near.build(xyz, n, p.normal_radius_m, grid_divisions);
    if (st == HDP_FEAT_OK)
        st = support.build(xyz, n, p.support_length_m, grid_divisions);
    if (st != HDP_FEAT_OK)
        return st;
    const size_t K = v.keypoints.size();
    pcl::Indices nn;
    // Neighbour normals are needed only for a support angle.
    std::vector<float> all_normals;
    if (p.support_angle_cos > 0.0) {
        all_normals.resize(3 * n);
        for (size_t i = 0; i < n; i++) {
            Eigen::Vector3f nrm = normal_at(*cloud, near, i, p.normal_radius_m, vp, nn);
            std::copy(nrm.data(), nrm.data() + 3, &all_normals[3 * i]);
        }
    }
    v.dim = hdp_feat_descriptor_len(&p);
    v.normals.resize(3 * K);
    v.descriptors.resize(size_t(v.dim) * K);
    const double bin = p.support_length_m / p.image_width / std::sqrt(2.0);
    const spin_geometry g{int(p.image_width), float(1.0 / bin), float(bin * p.image_width),
                          p.support_angle_cos};
    std::vector<float> m(v.dim);
    for (size_t k = 0; k < K; k++) {
        size_t i = v.keypoints[k];
        Eigen::Vector3f axis = all_normals.empty() ? normal_at(*cloud, near, i, p.normal_radius_m, vp, nn)
                                                   : Eigen::Vector3f(Eigen::Map<Eigen::Vector3f>(&all_normals[3 * i]));
        std::copy(axis.data(), axis.data() + 3, &v.normals[3 * k]);
        spin_image(g, support, xyz + 3 * i, axis, all_normals, m, &v.descriptors[size_t(v.dim) * k]);
    }
    return HDP_FEAT_OK;
}

} // namespace

extern "C" hdp_feat_status hdp_feat_describe(const float *xyz, size_t n_points, const float *viewpoint,
                                             const hdp_feat_params *p, hdp_feat_view **out)
{
    if (!xyz || !p || !out)
        return HDP_FEAT_ERR_NULL;
    hdp_feat_status st = hdp_feat_params_check(p);
    if (st == HDP_FEAT_OK)
        st = check_cloud(xyz, n_points);
    if (st != HDP_FEAT_OK)
        return st;
    return hdp_feat::guard([&] {
        std::unique_ptr<hdp_feat_view> v(new hdp_feat_view);
        hdp_feat_status s = hdp_feat::keypoints(xyz, n_points, p->voxel_size_m, v->keypoints);
        if (s != HDP_FEAT_OK)
            return s;
        Eigen::Vector3f vp = viewpoint ? Eigen::Vector3f(viewpoint[0], viewpoint[1], viewpoint[2])
                                       : Eigen::Vector3f::Zero();
        s = describe(xyz, n_points, vp, *p, *v);
        if (s != HDP_FEAT_OK)
            return s;
        v->params = *p;
        hdp_feat::shape_words(xyz, n_points, *p, v->shape);
        *out = v.release();
        return s;
    });
}

extern "C" void hdp_feat_view_free(hdp_feat_view *v) { delete v; }

extern "C" uint32_t hdp_feat_view_keypoints(const hdp_feat_view *v)
{
    return v ? uint32_t(v->keypoints.size()) : 0;
}

extern "C" const uint32_t *hdp_feat_view_keypoint_index(const hdp_feat_view *v)
{
    return v ? v->keypoints.data() : nullptr;
}

extern "C" const float *hdp_feat_view_normals(const hdp_feat_view *v) { return v ? v->normals.data() : nullptr; }

extern "C" const float *hdp_feat_view_descriptors(const hdp_feat_view *v)
{
    return v ? v->descriptors.data() : nullptr;
}

extern "C" const hdp_real *hdp_feat_view_shape(const hdp_feat_view *v)
{
    return v && !v->shape.empty() ? v->shape.data() : nullptr;
}
