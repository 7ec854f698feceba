#include "views.hpp"

#include <cmath>

using namespace hdp_geometry; // mesh, bvh, the catalogue (libhdp/sensor)

namespace {

uint64_t mix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

double uniform(uint64_t seed, uint64_t key, uint64_t draw)
{
    return double(mix64(seed ^ mix64(key ^ mix64(draw))) >> 11) * (1.0 / 9007199254740992.0);
}

void normalise(double v[3])
{
    double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; k++)
        v[k] /= n;
}

void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

} // namespace

uint64_t string_key(const std::string &s)
{
    uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : s)
        h = (h ^ c) * 0x100000001b3ull;
    return h;
}

viewpoint pick_viewpoint(const view_ranges &r, uint64_t seed, uint64_t key, uint32_t j, uint32_t n)
{
    uint64_t k = key ^ (uint64_t(j) << 40);
    viewpoint vp;
    vp.azimuth_deg = 360.0 * (double(j) + uniform(seed, k, 0)) / double(n);
    vp.elevation_deg = r.elev_lo_deg + (r.elev_hi_deg - r.elev_lo_deg) * uniform(seed, k, 1);
    vp.distance_m = r.dist_lo_m + (r.dist_hi_m - r.dist_lo_m) * uniform(seed, k, 2);
    return vp;
}

void render_view(const hdp_depth_camera &cam, const bvh &tree, double height_m, const viewpoint &vp,
                 uint64_t frame, std::vector<float> &xyz)
{
    const double deg = M_PI / 180.0;
    const double az = vp.azimuth_deg * deg, el = vp.elevation_deg * deg;
    const double target[3] = {0, 0, 0.5 * height_m};
    const double eye[3] = {target[0] + vp.distance_m * std::cos(el) * std::cos(az),
                           target[1] + vp.distance_m * std::cos(el) * std::sin(az),
                           target[2] + vp.distance_m * std::sin(el)};
    // camera axes in the world: x right, y down, z forward (camera-to-world columns)
    double f[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]}, x[3], y[3];
    const double up[3] = {0, 0, 1};
    normalise(f);
    cross(f, up, x);
    normalise(x);
    cross(f, x, y);
    const double R[9] = {x[0], y[0], f[0], x[1], y[1], f[1], x[2], y[2], f[2]};
    size_t cap = size_t(cam.width_px) * cam.height_px, n = 0;
    xyz.resize(3 * cap);
    hdp_depth_render(&cam, R, eye, &bvh::cast_cb, const_cast<bvh *>(&tree), frame, xyz.data(), nullptr, cap, &n);
    xyz.resize(3 * n);
}
