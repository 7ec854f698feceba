// Table-plane removal (RANSAC, PCL 1.13) and Euclidean clustering of the
// points above it, downsampled first to a voxel grid.
#include "robot/scene.h"
#include "robot/workcell.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

extern "C" void robot_scene_params_default(robot_scene_params *p)
{
    const double lo[3] = {ROBOT_WC_ROI_XMIN, ROBOT_WC_ROI_YMIN, -0.05};
    const double hi[3] = {ROBOT_WC_ROI_XMAX, ROBOT_WC_ROI_YMAX, ROBOT_WC_ROI_ZMAX};
    std::memcpy(p->roi_min, lo, sizeof lo);
    std::memcpy(p->roi_max, hi, sizeof hi);
    p->plane_tol_m = 0.008;
    p->min_height_m = 0.008;
    p->cluster_tol_m = 0.015;
    p->cell_m = 0.005;
    p->step_m = 0.005;
    p->min_cluster = 80;
    p->max_cluster = 100000;
    p->viewpoint[0] = ROBOT_WC_CAM_X;
    p->viewpoint[1] = ROBOT_WC_CAM_Y;
    p->viewpoint[2] = ROBOT_WC_CAM_Z;
}

namespace {

const size_t PLANE_SAMPLE = 20000; // points the plane is fitted to
const double STACKED_M = 0.03;     // clusters closer than this horizontally are one object
const double INSIDE_MARGIN_M = 0.01; // a centre this far inside another cluster's footprint is inside it
const double FOOTPRINT_SHARE = 0.96; // a footprint spans the middle 96 % of a cluster's points, each way
const double PLANE_SHARE = 1.0 / 3; // the table holds at least this share of the points (an object's top is a plane too)
const int RUN_GAP = 2;             // empty voxels a vertical run bridges

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

bool inside(const robot_scene_params &p, const float *q)
{
    bool in = true; // without a branch: most points are inside
    for (int a = 0; a < 3; a++)
        in &= !(q[a] < p.roi_min[a]) & !(q[a] > p.roi_max[a]);
    return in;
}

// The table plane z = c (normal along z within 10 degrees), fitted to cloud.
bool fit_plane(const robot_scene_params &p, Cloud::Ptr cloud, pcl::ModelCoefficients &coef)
{
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    pcl::PointIndices inliers;
    seg.setOptimizeCoefficients(true);
    seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setAxis(Eigen::Vector3f(0, 0, 1));
    seg.setEpsAngle(10.0 * M_PI / 180.0);
    seg.setDistanceThreshold(p.plane_tol_m);
    seg.setMaxIterations(200);
    seg.setInputCloud(cloud);
    seg.segment(inliers, coef);
    return inliers.indices.size() >= 100 && double(inliers.indices.size()) >= PLANE_SHARE * double(cloud->size()) &&
           coef.values.size() == 4 && std::fabs(coef.values[2]) > 0.5;
}

// The convex hull of pts in the horizontal plane (Andrew's monotone chain):
// extents along any horizontal axis are the hull's.
std::vector<Eigen::Vector2d> hull(const Cloud &pts)
{
    std::vector<Eigen::Vector2d> q(pts.size()), h(2 * pts.size() + 1);
    for (size_t i = 0; i < pts.size(); i++)
        q[i] = Eigen::Vector2d(pts[i].x, pts[i].y);
    std::sort(q.begin(), q.end(), [](const Eigen::Vector2d &a, const Eigen::Vector2d &b) {
        return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    });
    auto turn = [](const Eigen::Vector2d &o, const Eigen::Vector2d &a, const Eigen::Vector2d &b) {
        return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
    };
    size_t k = 0;
    for (size_t i = 0; i < q.size(); i++) { // lower chain
        while (k >= 2 && turn(h[k - 2], h[k - 1], q[i]) <= 0)
            k--;
        h[k++] = q[i];
    }
    for (size_t i = q.size() - 1, lo = k + 1; i-- > 0;) { // upper chain
        while (k >= lo && turn(h[k - 2], h[k - 1], q[i]) <= 0)
            k--;
        h[k++] = q[i];
    }
    h.resize(q.size() < 3 ? q.size() : k - 1);
    if (q.size() < 3)
        std::copy(q.begin(), q.end(), h.begin());
    return h;
}

// Extents of the points along the unit horizontal axis (ax, ay) through c: lo, hi.
void extent(const std::vector<Eigen::Vector2d> &pts, const double c[3], double ax, double ay, double &lo, double &hi)
{
    lo = 1e9;
    hi = -1e9;
    for (const auto &q : pts) {
        double u = (q.x() - c[0]) * ax + (q.y() - c[1]) * ay;
        lo = std::min(lo, u);
        hi = std::max(hi, u);
    }
}

// Oriented box of one object: the smallest-area rectangle around its points
// in the horizontal plane (over yaws in 2 degree steps; principal axes are
// undefined for square and round objects). The camera sees only the near
// side, so the centre is put behind the visible front face by half the
// object's depth, taking that depth as at least its width across the view.
void box(const robot_scene_params &p, const Cloud &pts, double table_z, robot_scene_object &o)
{
    double c[3] = {0, 0, 0}, top = table_z;
    for (const auto &q : pts) {
        c[0] += q.x;
        c[1] += q.y;
        c[2] += q.z;
        top = std::max(top, double(q.z));
    }
    for (double &v : c)
        v /= double(pts.size());
    const std::vector<Eigen::Vector2d> outline = hull(pts);
    double yaw = 0, lo1 = 0, hi1 = 0, lo2 = 0, hi2 = 0, best = 1e18;
    for (int k = 0; k < 90; k += 2) {
        double a = k * M_PI / 180, l1, h1, l2, h2;
        extent(outline, c, std::cos(a), std::sin(a), l1, h1);
        extent(outline, c, -std::sin(a), std::cos(a), l2, h2);
        if ((h1 - l1) * (h2 - l2) < best) {
            best = (h1 - l1) * (h2 - l2);
            bool first_major = h1 - l1 >= h2 - l2; // the major axis first
            yaw = first_major ? a : a + M_PI / 2;
            lo1 = first_major ? l1 : l2;
            hi1 = first_major ? h1 : h2;
            lo2 = first_major ? l2 : l1;
            hi2 = first_major ? h2 : h1;
        }
    }
    double ux = c[0] - p.viewpoint[0], uy = c[1] - p.viewpoint[1], un = std::hypot(ux, uy), ulo, uhi, wlo, whi;
    ux /= un;
    uy /= un;
    extent(outline, c, ux, uy, ulo, uhi);
    extent(outline, c, -uy, ux, wlo, whi);
    double depth = std::max(uhi - ulo, whi - wlo), mu = ulo + depth / 2, mw = (wlo + whi) / 2;
    std::memcpy(o.centroid, c, sizeof c);
    o.center[0] = c[0] + mu * ux - mw * uy;
    o.center[1] = c[1] + mu * uy + mw * ux;
    o.center[2] = table_z + (top - table_z) / 2;
    o.half[0] = (hi1 - lo1) / 2;
    o.half[1] = (hi2 - lo2) / 2;
    o.half[2] = (top - table_z) / 2;
    o.yaw = yaw;
}

// Clusters one above the other belong to one object (a glass's bowl and its
// foot, a bottle's neck and body, cut apart by their steps in height), and so
// does a lower cluster inside another's footprint (a cup's inside, below its
// rim). Two passes:
// - each piece, largest first, joins the larger cluster whose centre is
//   nearest its own, if one is within STACKED_M (a piece of a bottle's side
//   between the bottle and a cube touching it goes to the bottle);
// - then, each object whole, a lower cluster whose centre lies inside
//   another's footprint shrunk by INSIDE_MARGIN_M joins it. The footprint is
//   the rectangle of the middle FOOTPRINT_SHARE of its points along x and y:
//   a few mixed pixels between a bottle and a cube touching it would stretch
//   the bottle's whole rectangle over the cube's centre.
struct centre {
    double sx = 0, sy = 0, n = 0; // sums of x and y, points
    void add(const centre &o) { sx += o.sx, sy += o.sy, n += o.n; }
    double dist(const centre &o) const { return std::hypot(sx / n - o.sx / o.n, sy / n - o.sy / o.n); }
};

struct footprint {
    double x, y, top;         // centre, highest z
    double lo[2], hi[2];      // the rectangle of the middle FOOTPRINT_SHARE of the points
    bool holds(double px, double py) const
    {
        return px > lo[0] + INSIDE_MARGIN_M && px < hi[0] - INSIDE_MARGIN_M && py > lo[1] + INSIDE_MARGIN_M &&
               py < hi[1] - INSIDE_MARGIN_M;
    }
};

void merge_into(std::vector<std::vector<int>> &cl, size_t a, size_t b)
{
    cl[a].insert(cl[a].end(), cl[b].begin(), cl[b].end());
    cl.erase(cl.begin() + long(b));
}

void merge_stacked_pieces(const Cloud &pts, std::vector<std::vector<int>> &cl)
{
    std::vector<centre> c(cl.size());
    for (size_t k = 0; k < cl.size(); k++)
        for (int i : cl[k])
            c[k].add({pts[size_t(i)].x, pts[size_t(i)].y, 1});
    for (size_t b = 1; b < cl.size();) {
        size_t best = b;
        double nearest = STACKED_M;
        for (size_t a = 0; a < b; a++) {
            const double d = c[a].dist(c[b]);
            if (d < nearest)
                nearest = d, best = a;
        }
        if (best == b) {
            b++;
            continue;
        }
        c[best].add(c[b]);
        c.erase(c.begin() + long(b));
        merge_into(cl, best, b);
    }
}

footprint footprint_of(const Cloud &pts, const std::vector<int> &idx)
{
    footprint f{0, 0, -1e30, {0, 0}, {0, 0}};
    std::vector<double> v[2];
    for (int i : idx) {
        const auto &q = pts[size_t(i)];
        f.x += q.x / double(idx.size());
        f.y += q.y / double(idx.size());
        f.top = std::max(f.top, double(q.z));
        v[0].push_back(q.x);
        v[1].push_back(q.y);
    }
    const size_t lo = size_t(double(idx.size() - 1) * (1 - FOOTPRINT_SHARE) / 2), hi = idx.size() - 1 - lo;
    for (int a = 0; a < 2; a++) {
        std::nth_element(v[a].begin(), v[a].begin() + long(lo), v[a].end());
        f.lo[a] = v[a][lo];
        std::nth_element(v[a].begin(), v[a].begin() + long(hi), v[a].end());
        f.hi[a] = v[a][hi];
    }
    return f;
}

// b is lower than a and its centre inside a's footprint.
bool lower_inside(const footprint &a, const footprint &b) { return b.top < a.top && a.holds(b.x, b.y); }

void merge_inside(const Cloud &pts, std::vector<std::vector<int>> &cl)
{
    std::vector<footprint> f;
    for (const auto &k : cl)
        f.push_back(footprint_of(pts, k));
    for (size_t a = 0; a < cl.size(); a++)
        for (size_t b = cl.size(); b-- > a + 1;) {
            if (!lower_inside(f[a], f[b]) && !lower_inside(f[b], f[a]))
                continue;
            size_t outer = lower_inside(f[a], f[b]) ? a : b;
            f[a] = f[outer]; // the outer one's footprint stands for both
            f.erase(f.begin() + long(b));
            merge_into(cl, a, b);
        }
}

void merge_stacked(const Cloud &pts, std::vector<std::vector<int>> &cl)
{
    merge_stacked_pieces(pts, cl);
    merge_inside(pts, cl);
}

// The points above the table, downsampled first: a dense grid of voxels of
// edge cell_m over the region of interest, heights above the table plane.
struct voxels {
    int nx, ny, nz;
    std::vector<int> cell;      // [nx][ny][nz]: voxel index, -1 empty
    std::vector<int> key;       // per voxel: its cell
    std::vector<int> top;       // per voxel: the top of its vertical run (voxel rows)
    std::vector<int> of_point;  // per point: its voxel
    std::vector<uint8_t> used;  // [nx][ny]: the column holds a voxel
};

void voxelise(const robot_scene_params &p, const Cloud &pts, const std::vector<float> &height, voxels &v)
{
    const double c = p.cell_m;
    v.nx = int(std::ceil((p.roi_max[0] - p.roi_min[0]) / c)) + 1;
    v.ny = int(std::ceil((p.roi_max[1] - p.roi_min[1]) / c)) + 1;
    v.nz = int(std::ceil(double(*std::max_element(height.begin(), height.end())) / c)) + 1; // up to the highest point
    v.cell.assign(size_t(v.nx) * size_t(v.ny) * size_t(v.nz), -1);
    v.key.clear();
    v.used.assign(size_t(v.nx) * size_t(v.ny), 0);
    v.of_point.resize(pts.size());
    for (size_t i = 0; i < pts.size(); i++) {
        int ix = std::clamp(int((pts[i].x - p.roi_min[0]) / c), 0, v.nx - 1);
        int iy = std::clamp(int((pts[i].y - p.roi_min[1]) / c), 0, v.ny - 1);
        int iz = std::clamp(int(height[i] / c), 0, v.nz - 1);
        int &k = v.cell[(size_t(ix) * size_t(v.ny) + size_t(iy)) * size_t(v.nz) + size_t(iz)];
        if (k < 0) {
            k = int(v.key.size());
            v.key.push_back(int((size_t(ix) * size_t(v.ny) + size_t(iy)) * size_t(v.nz) + size_t(iz)));
            v.used[size_t(ix) * size_t(v.ny) + size_t(iy)] = 1;
        }
        v.of_point[i] = k;
    }
    // Each voxel's run: the occupied voxels of its column, gaps of up to
    // RUN_GAP empty voxels bridged (drop-outs); a wall's voxels share their
    // run's top, a sloped surface's rise with it.
    v.top.assign(v.key.size(), 0);
    for (size_t col = 0; col < size_t(v.nx) * size_t(v.ny); col++) {
        if (!v.used[col])
            continue; // most columns hold nothing above the table
        const int *z = &v.cell[col * size_t(v.nz)];
        for (int lo = 0; lo < v.nz;) {
            if (z[lo] < 0) {
                lo++;
                continue;
            }
            int hi = lo;
            for (int k = lo + 1; k < v.nz && k <= hi + RUN_GAP + 1; k++)
                if (z[k] >= 0)
                    hi = k;
            for (int k = lo; k <= hi; k++)
                if (z[k] >= 0)
                    v.top[size_t(z[k])] = hi;
            lo = hi + 1;
        }
    }
}

int find(std::vector<int> &parent, int a)
{
    while (parent[size_t(a)] != a)
        a = parent[size_t(a)] = parent[size_t(parent[size_t(a)])];
    return a;
}

// Euclidean clustering of the voxels: two voxels whose centres are within
// cluster_tol_m are one object, unless the tops of their runs differ by more
// than step_m (two touching objects of different heights).
std::vector<std::vector<int>> cluster(const robot_scene_params &p, const voxels &v, size_t n_points)
{
    const int r = int(std::lround(p.cluster_tol_m / p.cell_m)), step = int(std::lround(p.step_m / p.cell_m));
    std::vector<int> parent(v.key.size());
    for (size_t i = 0; i < parent.size(); i++)
        parent[i] = int(i);
    for (size_t i = 0; i < v.key.size(); i++) {
        const int iz = v.key[i] % v.nz, iy = (v.key[i] / v.nz) % v.ny, ix = v.key[i] / v.nz / v.ny;
        for (int dx = 0; dx <= r; dx++)
            for (int dy = -r; dy <= r; dy++)
                for (int dz = -r; dz <= r; dz++) {
                    if (dx * dx + dy * dy + dz * dz > r * r || (dx == 0 && (dy < 0 || (dy == 0 && dz <= 0))))
                        continue; // outside the ball, or the other half of it
                    int jx = ix + dx, jy = iy + dy, jz = iz + dz;
                    if (jx >= v.nx || jy < 0 || jy >= v.ny || jz < 0 || jz >= v.nz)
                        continue;
                    int j = v.cell[(size_t(jx) * size_t(v.ny) + size_t(jy)) * size_t(v.nz) + size_t(jz)];
                    if (j >= 0 && std::abs(v.top[i] - v.top[size_t(j)]) <= step)
                        parent[size_t(find(parent, int(i)))] = find(parent, j);
                }
    }
    std::vector<int> label(v.key.size(), -1);
    std::vector<std::vector<int>> out;
    for (size_t i = 0; i < n_points; i++) {
        int root = find(parent, v.of_point[i]);
        if (label[size_t(root)] < 0) {
            label[size_t(root)] = int(out.size());
            out.emplace_back();
        }
        out[size_t(label[size_t(root)])].push_back(int(i));
    }
    return out;
}

} // namespace

extern "C" robot_status robot_scene_segment(const robot_scene_params *p, const float *xyz, size_t n,
                                           float *out_xyz, robot_scene_object *objs, int cap,
                                           int *n_objs, double *table_z)
{
    if (!p || !xyz || !out_xyz || !objs || !n_objs)
        return ROBOT_ERR_NULL;
    *n_objs = 0;
    if (!(p->cell_m >= 0.001 && p->cluster_tol_m > 0 && p->step_m >= 0 && p->cluster_tol_m <= 10 * p->cell_m))
        return ROBOT_ERR_RANGE; // voxels under 1 mm, or a tolerance over 10 voxels: the grid or the search explodes
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); // the library never prints
    // The points in the region of interest, as indices: a frame's 180 000
    // points copied into a PCL cloud cost more than the plane fit.
    std::vector<uint32_t> roi;
    roi.reserve(n);
    for (size_t i = 0; i < n; i++)
        if (inside(*p, xyz + 3 * i))
            roi.push_back(uint32_t(i));
    const size_t stride = roi.size() / PLANE_SAMPLE + 1; /* the plane is fitted to a sample: it is most points */
    Cloud::Ptr sample(new Cloud);
    sample->reserve(roi.size() / stride + 1);
    for (size_t i = 0; i < roi.size(); i += stride) {
        const float *q = xyz + 3 * size_t(roi[i]);
        sample->push_back(pcl::PointXYZ(q[0], q[1], q[2]));
    }
    pcl::ModelCoefficients coef;
    if (sample->size() < 100 || !fit_plane(*p, sample, coef))
        return ROBOT_ERR_EMPTY;
    const float a = coef.values[0], b = coef.values[1], c = coef.values[2], d = coef.values[3];
    const double plane_z = -d / c; // at the origin; the table is level within 10 degrees
    Cloud::Ptr above(new Cloud);
    std::vector<float> height;
    for (uint32_t i : roi) {
        const float *q = xyz + 3 * size_t(i);
        const float h = (a * q[0] + b * q[1] + c * q[2] + d) / c; // height above the plane
        if (h > p->min_height_m) {
            above->push_back(pcl::PointXYZ(q[0], q[1], q[2]));
            height.push_back(h);
        }
    }
    if (table_z)
        *table_z = plane_z;
    if (above->empty())
        return ROBOT_OK;
    voxels vox;
    voxelise(*p, *above, height, vox);
    std::vector<std::vector<int>> parts = cluster(*p, vox, above->size()), clusters;
    auto larger = [](const std::vector<int> &x, const std::vector<int> &y) { return x.size() > y.size(); };
    std::stable_sort(parts.begin(), parts.end(), larger);
    merge_stacked(*above, parts);
    for (auto &cl : parts)
        if (cl.size() >= p->min_cluster && cl.size() <= p->max_cluster)
            clusters.push_back(std::move(cl));
    std::stable_sort(clusters.begin(), clusters.end(), larger);
    size_t written = 0;
    for (const auto &cl : clusters) {
        if (*n_objs >= cap)
            break;
        Cloud pts;
        for (int i : cl)
            pts.push_back((*above)[size_t(i)]);
        robot_scene_object &o = objs[(*n_objs)++];
        box(*p, pts, plane_z, o);
        o.first = written;
        o.n = pts.size();
        for (const auto &q : pts) {
            out_xyz[3 * written] = q.x;
            out_xyz[3 * written + 1] = q.y;
            out_xyz[3 * written + 2] = q.z;
            written++;
        }
    }
    return ROBOT_OK;
}
