// Median-split BVH with slab tests and Moller-Trumbore triangle tests.
#include "bvh.hpp"

#include <algorithm>
#include <cmath>

namespace hdp_geometry {

namespace {
constexpr uint32_t leaf_size = 4;

void sub(const float *a, const float *b, double out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = double(a[k]) - double(b[k]);
}

void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
} // namespace

bvh::bvh(const mesh &m) : m_(m)
{
    uint32_t nt = uint32_t(m.tri.size() / 3);
    order_.resize(nt);
    std::vector<float> centroid(3 * size_t(nt));
    for (uint32_t t = 0; t < nt; t++) {
        order_[t] = t;
        for (int a = 0; a < 3; a++) {
            float s = 0.f;
            for (int c = 0; c < 3; c++)
                s += m.v[3 * size_t(m.tri[3 * size_t(t) + size_t(c)]) + size_t(a)];
            centroid[3 * size_t(t) + size_t(a)] = s / 3.f;
        }
    }
    nodes_.reserve(2 * size_t(nt / leaf_size + 1));
    nodes_.push_back(node{});
    build(0, 0, nt, centroid);
}

void bvh::build(uint32_t n, uint32_t first, uint32_t count, std::vector<float> &centroid)
{
    node b{{HUGE_VALF, HUGE_VALF, HUGE_VALF}, {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF}, first, count};
    float clo[3] = {HUGE_VALF, HUGE_VALF, HUGE_VALF}, chi[3] = {-HUGE_VALF, -HUGE_VALF, -HUGE_VALF};
    for (uint32_t i = first; i < first + count; i++) {
        for (int c = 0; c < 3; c++) {
            const float *p = &m_.v[3 * size_t(m_.tri[3 * size_t(order_[i]) + size_t(c)])];
            for (int a = 0; a < 3; a++)
                b.lo[a] = std::min(b.lo[a], p[a]), b.hi[a] = std::max(b.hi[a], p[a]);
        }
        for (int a = 0; a < 3; a++) {
            float cv = centroid[3 * size_t(order_[i]) + size_t(a)];
            clo[a] = std::min(clo[a], cv), chi[a] = std::max(chi[a], cv);
        }
    }
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (chi[a] - clo[a] > chi[axis] - clo[axis])
            axis = a;
    if (count <= leaf_size || !(chi[axis] > clo[axis])) {
        nodes_[n] = b;
        return;
    }
    uint32_t half = count / 2;
    std::nth_element(order_.begin() + first, order_.begin() + first + half, order_.begin() + first + count,
                     [&](uint32_t x, uint32_t y) { return centroid[3 * size_t(x) + size_t(axis)] < centroid[3 * size_t(y) + size_t(axis)]; });
    uint32_t left = uint32_t(nodes_.size());
    nodes_.push_back(node{});
    nodes_.push_back(node{});
    b.first = left;
    b.count = 0;
    nodes_[n] = b;
    build(left, first, half, centroid);
    build(left + 1, first + half, count - half, centroid);
}

bool bvh::hit_triangle(uint32_t t, const double o[3], const double d[3], double &best) const
{
    const float *p0 = &m_.v[3 * size_t(m_.tri[3 * size_t(t)])];
    const float *p1 = &m_.v[3 * size_t(m_.tri[3 * size_t(t) + 1])];
    const float *p2 = &m_.v[3 * size_t(m_.tri[3 * size_t(t) + 2])];
    double e1[3], e2[3], pv[3], tv[3], qv[3];
    sub(p1, p0, e1);
    sub(p2, p0, e2);
    cross(d, e2, pv);
    double det = dot(e1, pv);
    if (std::fabs(det) < 1e-18)
        return false;
    double inv = 1.0 / det;
    for (int k = 0; k < 3; k++)
        tv[k] = o[k] - double(p0[k]);
    double u = dot(tv, pv) * inv;
    if (u < 0.0 || u > 1.0)
        return false;
    cross(tv, e1, qv);
    double v = dot(d, qv) * inv;
    if (v < 0.0 || u + v > 1.0)
        return false;
    double dist = dot(e2, qv) * inv;
    if (dist <= 1e-9 || dist >= best)
        return false;
    best = dist;
    return true;
}

namespace {
// Entry distance of the ray into a box, or HUGE_VAL when it misses.
double slab(const float lo[3], const float hi[3], const double o[3], const double inv[3], double best)
{
    double t0 = 0.0, t1 = best;
    for (int a = 0; a < 3; a++) {
        double ta = (double(lo[a]) - o[a]) * inv[a], tb = (double(hi[a]) - o[a]) * inv[a];
        if (ta > tb)
            std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1)
            return HUGE_VAL;
    }
    return t0;
}
} // namespace

bool bvh::cast(const double o[3], const double d[3], double &dist, double normal[3]) const
{
    if (order_.empty())
        return false;
    double inv[3];
    for (int a = 0; a < 3; a++)
        inv[a] = 1.0 / d[a]; // +-inf for an axis-parallel ray: the slab test still works
    double best = HUGE_VAL;
    uint32_t best_t = UINT32_MAX;
    uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const node &n = nodes_[stack[--top]];
        if (slab(n.lo, n.hi, o, inv, best) == HUGE_VAL)
            continue;
        if (n.count == 0) {
            stack[top++] = n.first;
            stack[top++] = n.first + 1;
            continue;
        }
        for (uint32_t i = n.first; i < n.first + n.count; i++)
            if (hit_triangle(order_[i], o, d, best))
                best_t = order_[i];
    }
    if (best_t == UINT32_MAX)
        return false;
    double e1[3], e2[3];
    const float *p0 = &m_.v[3 * size_t(m_.tri[3 * size_t(best_t)])];
    sub(&m_.v[3 * size_t(m_.tri[3 * size_t(best_t) + 1])], p0, e1);
    sub(&m_.v[3 * size_t(m_.tri[3 * size_t(best_t) + 2])], p0, e2);
    cross(e1, e2, normal);
    double len = std::sqrt(dot(normal, normal));
    double sign = dot(normal, d) > 0.0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; k++)
        normal[k] *= sign / len;
    dist = best;
    return true;
}

int bvh::cast_cb(void *user, const double origin[3], const double dir[3], double *dist_m, double normal[3])
{
    return static_cast<const bvh *>(user)->cast(origin, dir, *dist_m, normal) ? 1 : 0;
}

} // namespace hdp_geometry
