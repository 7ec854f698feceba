// Normals and spin images at the key-points of one view (and its shape words, shape.cpp).
// Normals: PCL's plane fit (pcl::computePointNormal's arithmetic, summed
// while the neighbours are visited) over a radius neighbourhood; neighbours
// come from neighbour_grid (grid.hpp).
// Spin images: the rectangular, non-angular spin image of
// pcl::SpinImageEstimation (same bins, bilinear weights and normalisation,
// but accumulated in single precision), written here so that any image
// width works (PCL 1.13 precompiles only width 8) and the key-point normals
// are the rotation axes without PCL's search-surface normal trap;
// tests/features checks it equals PCL's.
#include <algorithm>
#include <cmath>
#include <memory>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <pcl/features/normal_3d.h>

#include "grid.hpp"
#include "internal.hpp"

namespace {

// Grid cells per search radius: finer cells visit fewer points outside the
// ball but more cells (2 measured best on the dataset's views).
constexpr int grid_divisions = 2;

// PCL's computeMeanAndCovarianceMatrix (pcl/common/impl/centroid.hpp),
// accumulated point by point as it does (shifted by the first point, in
// single precision, in the neighbours' order) without an index list.
struct covariance_sum {
    Eigen::Matrix<float, 1, 9, Eigen::RowMajor> accu = Eigen::Matrix<float, 1, 9, Eigen::RowMajor>::Zero();
    Eigen::Vector3f shift = Eigen::Vector3f::Zero();
    size_t count = 0;

    void add(float qx, float qy, float qz)
    {
        if (count++ == 0)
            shift = Eigen::Vector3f(qx, qy, qz);
        const float x = qx - shift.x(), y = qy - shift.y(), z = qz - shift.z();
        accu[0] += x * x;
        accu[1] += x * y;
        accu[2] += x * z;
        accu[3] += y * y;
        accu[4] += y * z;
        accu[5] += z * z;
        accu[6] += x;
        accu[7] += y;
        accu[8] += z;
    }

    // PCL's computePointNormal from the sums: false when too few points for a plane.
    bool plane(Eigen::Vector4f &plane_out) const
    {
        if (count < 3)
            return false;
        Eigen::Matrix<float, 1, 9, Eigen::RowMajor> a = accu;
        a /= float(count);
        const Eigen::Vector4f centroid(a[6] + shift.x(), a[7] + shift.y(), a[8] + shift.z(), 1.f);
        Eigen::Matrix3f cov;
        cov.coeffRef(0) = a[0] - a[6] * a[6];
        cov.coeffRef(1) = a[1] - a[6] * a[7];
        cov.coeffRef(2) = a[2] - a[6] * a[8];
        cov.coeffRef(4) = a[3] - a[7] * a[7];
        cov.coeffRef(5) = a[4] - a[7] * a[8];
        cov.coeffRef(8) = a[5] - a[8] * a[8];
        cov.coeffRef(3) = cov.coeff(1);
        cov.coeffRef(6) = cov.coeff(2);
        cov.coeffRef(7) = cov.coeff(5);
        float curvature;
        pcl::solvePlaneParameters(cov, centroid, plane_out, curvature);
        return true;
    }
};

// Points of a run tested for the ball at a time (fits the stack, vectorises).
constexpr uint32_t ball_block = 64;

// in[l] = 1 when point l of the block lies within the ball of squared radius
// r2 around p, 0 otherwise; summed as Eigen's squaredNorm. Branch-free, so the
// compiler vectorises it (the same operations, so the same verdicts).
__attribute__((target_clones("avx512f", "avx2", "default"))) void
within_ball(const float *__restrict X, const float *__restrict Y, const float *__restrict Z, uint32_t len,
            const float *p, float r2, uint8_t *__restrict in)
{
    const float p0 = p[0], p1 = p[1], p2 = p[2];
    for (uint32_t l = 0; l < len; l++) {
        const float dx = X[l] - p0, dy = Y[l] - p1, dz = Z[l] - p2;
        in[l] = dx * dx + (dy * dy + dz * dz) <= r2;
    }
}

// Unit normal at p towards the viewpoint, from the points within radius_m;
// the direction to the viewpoint when the neighbourhood is too small for a plane.
Eigen::Vector3f normal_at(const hdp_feat::neighbour_grid &grid, const float *p, double radius_m,
                          const Eigen::Vector3f &vp)
{
    const float r2 = float(radius_m * radius_m);
    const float *X = grid.x(), *Y = grid.y(), *Z = grid.z();
    covariance_sum sum;
    grid.visit_runs(p, [&](uint32_t s0, uint32_t s1) {
        uint8_t in[ball_block];
        uint32_t kept[ball_block];
        for (uint32_t s = s0; s < s1; s += ball_block) {
            const uint32_t len = std::min(ball_block, s1 - s);
            within_ball(X + s, Y + s, Z + s, len, p, r2, in);
            uint32_t n = 0; // the points inside, in order, without a branch
            for (uint32_t l = 0; l < len; l++) {
                kept[n] = s + l;
                n += in[l];
            }
            for (uint32_t k = 0; k < n; k++)
                sum.add(X[kept[k]], Y[kept[k]], Z[kept[k]]);
        }
    });
    const Eigen::Vector3f towards = vp - Eigen::Map<const Eigen::Vector3f>(p);
    Eigen::Vector4f plane;
    if (!sum.plane(plane) || !std::isfinite(plane[0])) {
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

// Points of a run whose geometry is computed before they are added (fits the stack, vectorises).
constexpr uint32_t spin_block = 64;

// The bins and bilinear weights of a block of points, as PCL's
// computeSiForPoint (the same bins and weights) but in single precision, with
// the cylinder test done on squared lengths. b.bin[l] is the top-left bin of
// point l's 2 x 2 in the image [IW+1][2IW+1], -1 outside the cylinder (or the
// key-point itself). Branch-free, so the compiler vectorises it (AVX2 where
// the CPU has it: the same operations, so the same values); the integer
// conversions are clamped first, which changes no bin of a point inside.
struct spin_block_geometry {
    int32_t bin[spin_block];
    float a[spin_block], b[spin_block]; // the fractions along the rows and the columns
};

__attribute__((target_clones("avx512f", "avx2", "default"))) void
spin_geometry_of(const spin_geometry &g, const float *__restrict X, const float *__restrict Y,
                 const float *__restrict Z, uint32_t len, const float *o, const float *axis,
                 spin_block_geometry &__restrict b)
{
    const float e2 = g.extent * g.extent, w = float(g.width), extent = g.extent, inv_bin = g.inv_bin;
    const float o0 = o[0], o1 = o[1], o2 = o[2], a0 = axis[0], a1 = axis[1], a2 = axis[2];
    const int width = g.width, cols = 2 * g.width + 1;
    for (uint32_t l = 0; l < len; l++) {
        const float dx = X[l] - o0, dy = Y[l] - o1, dz = Z[l] - o2;
        // summed as Eigen sums a 3-vector: x + (y + z)
        const float n2 = dx * dx + (dy * dy + dz * dz), beta = dx * a0 + (dy * a1 + dz * a2);
        const float r2 = n2 - beta * beta; // squared distance from the axis
        const bool in = (n2 >= 1e-20f) & (std::fabs(beta) < extent) & (r2 < e2);
        const float as = std::sqrt(std::max(r2, 0.f)) * inv_bin, bs = beta * inv_bin + w;
        const int ab = std::min(int(std::min(as, w)), width - 1);
        const int bb = std::min(int(std::min(std::max(bs, 0.f), 2 * w)), 2 * width - 1);
        b.a[l] = std::min(as - float(ab), 1.f);
        b.b[l] = std::min(bs - float(bb), 1.f);
        b.bin[l] = in ? ab * cols + bb : -1;
    }
}

// Whether neighbour j passes the support-angle test (normals of both signs count).
bool within_support(const spin_geometry &g, const float *axis, const float *nj)
{
    if (g.cos_support <= 0.0)
        return true;
    double c = axis[0] * nj[0] + axis[1] * nj[1] + axis[2] * nj[2];
    return std::fabs(c) >= g.cos_support;
}

// Appends the points of b[from, len) inside the cylinder (bin >= 0) to bin,
// a and c from position at, in order; returns the new length. The arrays
// have room for spin_block values beyond it (stores run past the last kept).
uint32_t spin_compact_portable(const spin_block_geometry &b, uint32_t from, uint32_t len, uint32_t at, int32_t *bin,
                               float *a, float *c)
{
    for (uint32_t l = from; l < len; l++) { // without a branch
        bin[at] = b.bin[l];
        a[at] = b.a[l];
        c[at] = b.b[l];
        at += b.bin[l] >= 0;
    }
    return at;
}

#if defined(__x86_64__) && defined(__GNUC__)
// The same with AVX-512's compress, 16 points at a time (data moved, not computed: the same result).
__attribute__((target("avx512f"))) uint32_t spin_compact_avx512(const spin_block_geometry &b, uint32_t len,
                                                                uint32_t at, int32_t *bin, float *a, float *c)
{
    uint32_t l = 0;
    for (; l + 16 <= len; l += 16) {
        const __m512i k = _mm512_loadu_si512(b.bin + l);
        const __mmask16 in = _mm512_cmpge_epi32_mask(k, _mm512_setzero_si512());
        _mm512_storeu_si512(bin + at, _mm512_maskz_compress_epi32(in, k));
        _mm512_storeu_ps(a + at, _mm512_maskz_compress_ps(in, _mm512_loadu_ps(b.a + l)));
        _mm512_storeu_ps(c + at, _mm512_maskz_compress_ps(in, _mm512_loadu_ps(b.b + l)));
        at += uint32_t(__builtin_popcount(in));
    }
    return spin_compact_portable(b, l, len, at, bin, a, c);
}
#endif

uint32_t spin_compact(const spin_block_geometry &b, uint32_t len, uint32_t at, int32_t *bin, float *a, float *c)
{
#if defined(__x86_64__) && defined(__GNUC__)
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512)
        return spin_compact_avx512(b, len, at, bin, a, c);
#endif
    return spin_compact_portable(b, 0, len, at, bin, a, c);
}

// One key-point's points inside its support cylinder, in the grid's order
// (columns, cells, cloud index): each one's top-left bin and fractions
// (spin_block_geometry). Sized for a whole cloud, so never reallocated.
struct spin_points {
    std::vector<int32_t> bin;
    std::vector<float> a, b;
    uint32_t len = 0;
    explicit spin_points(size_t n) : bin(n + spin_block), a(n + spin_block), b(n + spin_block) {}
};

// Appends the points of the sorted run [s0, s1) of the grid that lie inside
// the cylinder around o (and within the support angle) to out, in order.
void spin_run(const spin_geometry &g, const hdp_feat::neighbour_grid &grid, uint32_t s0, uint32_t s1,
              const float *o, const float *axis, const std::vector<float> &all_normals, spin_points &out)
{
    spin_block_geometry b;
    for (uint32_t s = s0; s < s1; s += spin_block) {
        const uint32_t len = std::min(spin_block, s1 - s);
        spin_geometry_of(g, grid.x() + s, grid.y() + s, grid.z() + s, len, o, axis, b);
        if (!all_normals.empty())
            for (uint32_t l = 0; l < len; l++)
                if (!within_support(g, axis, &all_normals[3 * size_t(grid.index(s + l))]))
                    b.bin[l] = -1;
        out.len = spin_compact(b, len, out.len, out.bin.data(), out.a.data(), out.b.data());
    }
}

// The points of key-point `centre`'s image; neighbours from the grid of
// radius SL (the support cylinder lies within SL of the key-point).
void spin_collect(const spin_geometry &g, const hdp_feat::neighbour_grid &grid, const float *centre,
                  const float *axis, const std::vector<float> &all_normals, spin_points &out)
{
    out.len = 0;
    grid.visit_runs(centre, [&](uint32_t s0, uint32_t s1) { spin_run(g, grid, s0, s1, centre, axis, all_normals, out); });
}

// Key-points whose images are accumulated together (spin_accumulate).
constexpr size_t spin_lanes = 4;

// Adds the bilinear weights of each image's points to its image m[q]
// ([IW+1][2IW+1], zeroed), the images' points interleaved: every bin of an
// image still sums its points' weights in the points' order, so each image
// is bit for bit what it is alone (tests/features checks it against PCL's
// within 1e-5). The interleaving only lets the CPU overlap the additions of
// different images: within one image, consecutive points mostly fall in the
// same bins, and each addition waits for the one before through memory.
void spin_accumulate(const spin_geometry &g, const spin_points *const *pts, size_t lanes, float *const *m)
{
    const int cols = 2 * g.width + 1;
    uint32_t most = 0;
    for (size_t q = 0; q < lanes; q++)
        most = std::max(most, pts[q]->len);
    for (uint32_t j = 0; j < most; j++)
        for (size_t q = 0; q < spin_lanes; q++) {
            if (q >= lanes || j >= pts[q]->len)
                continue;
            const float a = pts[q]->a[j], c = pts[q]->b[j];
            float *row = m[q] + pts[q]->bin[j];
            row[0] += (1 - a) * (1 - c);
            row[1] += (1 - a) * c;
            row[cols] += a * (1 - c);
            row[cols + 1] += a * c;
        }
}

// Image m ([dim]) normalised into out as PCL does: to sum 1 unless nothing but the point.
void spin_normalise(const std::vector<float> &m, float *out)
{
    double sum = 0.0;
    for (float x : m)
        sum += double(x);
    const double scale = sum > 0.0 ? 1.0 / sum : 1.0;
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
    hdp_feat::neighbour_grid near, support;
    hdp_feat_status st = near.build(xyz, n, p.normal_radius_m, grid_divisions);
    if (st == HDP_FEAT_OK)
        st = support.build(xyz, n, p.support_length_m, grid_divisions);
    if (st != HDP_FEAT_OK)
        return st;
    const size_t K = v.keypoints.size();
    // Neighbour normals are needed only for a support angle.
    std::vector<float> all_normals;
    if (p.support_angle_cos > 0.0) {
        all_normals.resize(3 * n);
        for (size_t i = 0; i < n; i++) {
            Eigen::Vector3f nrm = normal_at(near, xyz + 3 * i, p.normal_radius_m, vp);
            std::copy(nrm.data(), nrm.data() + 3, &all_normals[3 * i]);
        }
    }
    v.dim = hdp_feat_descriptor_len(&p);
    v.normals.resize(3 * K);
    v.descriptors.resize(size_t(v.dim) * K);
    const double bin = p.support_length_m / p.image_width / std::sqrt(2.0);
    const spin_geometry g{int(p.image_width), float(1.0 / bin), float(bin * p.image_width),
                          p.support_angle_cos};
    for (size_t k = 0; k < K; k++) {
        size_t i = v.keypoints[k];
        Eigen::Vector3f axis = all_normals.empty() ? normal_at(near, xyz + 3 * i, p.normal_radius_m, vp)
                                                   : Eigen::Vector3f(Eigen::Map<Eigen::Vector3f>(&all_normals[3 * i]));
        std::copy(axis.data(), axis.data() + 3, &v.normals[3 * k]);
    }
    std::vector<spin_points> pts(spin_lanes, spin_points(n));
    std::vector<std::vector<float>> m(spin_lanes, std::vector<float>(v.dim));
    const spin_points *lane_pts[spin_lanes];
    float *lane_m[spin_lanes];
    for (size_t k0 = 0; k0 < K; k0 += spin_lanes) {
        const size_t lanes = std::min(spin_lanes, K - k0);
        for (size_t q = 0; q < lanes; q++) {
            spin_collect(g, support, xyz + 3 * size_t(v.keypoints[k0 + q]), &v.normals[3 * (k0 + q)], all_normals,
                         pts[q]);
            std::fill(m[q].begin(), m[q].end(), 0.f);
            lane_pts[q] = &pts[q];
            lane_m[q] = m[q].data();
        }
        spin_accumulate(g, lane_pts, lanes, lane_m);
        for (size_t q = 0; q < lanes; q++)
            spin_normalise(m[q], &v.descriptors[size_t(v.dim) * (k0 + q)]);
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
