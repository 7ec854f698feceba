// Table-plane removal (RANSAC) and Euclidean clustering with PCL 1.13.
#include "hdp/scene.h"
#include "hdp/workcell.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

extern "C" void hdp_scene_params_default(hdp_scene_params *p)
{
    const double lo[3] = {HDP_WC_ROI_XMIN, HDP_WC_ROI_YMIN, -0.05};
    const double hi[3] = {HDP_WC_ROI_XMAX, HDP_WC_ROI_YMAX, HDP_WC_ROI_ZMAX};
    std::memcpy(p->roi_min, lo, sizeof lo);
    std::memcpy(p->roi_max, hi, sizeof hi);
    p->plane_tol_m = 0.008;
    p->min_height_m = 0.008;
    p->cluster_tol_m = 0.015;
    p->min_cluster = 80;
    p->max_cluster = 100000;
    p->viewpoint[0] = HDP_WC_CAM_X;
    p->viewpoint[1] = HDP_WC_CAM_Y;
    p->viewpoint[2] = HDP_WC_CAM_Z;
}

namespace {

const size_t PLANE_SAMPLE = 20000; // points the plane is fitted to
const double STACKED_M = 0.03;     // clusters closer than this horizontally are one object

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

bool inside(const hdp_scene_params &p, const float *q)
{
    for (int a = 0; a < 3; a++)
        if (q[a] < p.roi_min[a] || q[a] > p.roi_max[a])
            return false;
    return true;
}

// The table plane z = c (normal along z within 10 degrees).
bool fit_plane(const hdp_scene_params &p, Cloud::Ptr cloud, pcl::ModelCoefficients &coef)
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
    return inliers.indices.size() >= 100 && coef.values.size() == 4 && std::fabs(coef.values[2]) > 0.5;
}

// Extents of pts along the unit horizontal axis (ax, ay) through c: lo, hi.
void extent(const Cloud &pts, const double c[3], double ax, double ay, double &lo, double &hi)
{
    lo = 1e9;
    hi = -1e9;
    for (const auto &q : pts) {
        double u = (q.x - c[0]) * ax + (q.y - c[1]) * ay;
        lo = std::min(lo, u);
        hi = std::max(hi, u);
    }
}

// Oriented box of one object: the smallest-area rectangle around its points
// in the horizontal plane (over yaws in 2 degree steps; principal axes are
// undefined for square and round objects). The camera sees only the near
// side, so the centre is put behind the visible front face by half the
// object's depth, taking that depth as at least its width across the view.
void box(const hdp_scene_params &p, const Cloud &pts, double table_z, hdp_scene_object &o)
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
    double yaw = 0, lo1 = 0, hi1 = 0, lo2 = 0, hi2 = 0, best = 1e18;
    for (int k = 0; k < 90; k += 2) {
        double a = k * M_PI / 180, l1, h1, l2, h2;
        extent(pts, c, std::cos(a), std::sin(a), l1, h1);
        extent(pts, c, -std::sin(a), std::cos(a), l2, h2);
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
    extent(pts, c, ux, uy, ulo, uhi);
    extent(pts, c, -uy, ux, wlo, whi);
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
// foot, split where the stem has too few points): merged when their
// horizontal centres are closer than STACKED_M.
void merge_stacked(const Cloud &pts, std::vector<pcl::PointIndices> &cl)
{
    auto centre = [&](const pcl::PointIndices &c, double &x, double &y) {
        x = y = 0;
        for (int i : c.indices) {
            x += pts[size_t(i)].x;
            y += pts[size_t(i)].y;
        }
        x /= double(c.indices.size());
        y /= double(c.indices.size());
    };
    for (size_t a = 0; a < cl.size(); a++)
        for (size_t b = cl.size(); b-- > a + 1;) {
            double ax, ay, bx, by;
            centre(cl[a], ax, ay);
            centre(cl[b], bx, by);
            if (std::hypot(ax - bx, ay - by) < STACKED_M) {
                cl[a].indices.insert(cl[a].indices.end(), cl[b].indices.begin(), cl[b].indices.end());
                cl.erase(cl.begin() + long(b));
            }
        }
}

} // namespace

extern "C" hdp_rb_status hdp_scene_segment(const hdp_scene_params *p, const float *xyz, size_t n,
                                           float *out_xyz, hdp_scene_object *objs, int cap,
                                           int *n_objs, double *table_z)
{
    if (!p || !xyz || !out_xyz || !objs || !n_objs)
        return HDP_RB_ERR_NULL;
    *n_objs = 0;
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); // the library never prints
    Cloud::Ptr roi(new Cloud), sample(new Cloud);
    for (size_t i = 0; i < n; i++)
        if (inside(*p, xyz + 3 * i))
            roi->push_back(pcl::PointXYZ(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
    size_t stride = roi->size() / PLANE_SAMPLE + 1; /* the plane is fitted to a sample: it is most points */
    for (size_t i = 0; i < roi->size(); i += stride)
        sample->push_back((*roi)[i]);
    pcl::ModelCoefficients coef;
    if (sample->size() < 100 || !fit_plane(*p, sample, coef))
        return HDP_RB_ERR_EMPTY;
    const float a = coef.values[0], b = coef.values[1], c = coef.values[2], d = coef.values[3];
    const double plane_z = -d / c; // at the origin; the table is level within 10 degrees
    Cloud::Ptr above(new Cloud);
    for (const auto &q : *roi)
        if ((a * q.x + b * q.y + c * q.z + d) / c > p->min_height_m) // height above the plane
            above->push_back(q);
    if (table_z)
        *table_z = plane_z;
    if (above->empty())
        return HDP_RB_OK;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(above);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(p->cluster_tol_m);
    ec.setMinClusterSize(int(p->min_cluster));
    ec.setMaxClusterSize(int(p->max_cluster));
    ec.setSearchMethod(tree);
    ec.setInputCloud(above);
    ec.extract(clusters); // sorted, largest first
    merge_stacked(*above, clusters);
    size_t written = 0;
    for (const auto &cl : clusters) {
        if (*n_objs >= cap)
            break;
        Cloud pts;
        for (int i : cl.indices)
            pts.push_back((*above)[size_t(i)]);
        hdp_scene_object &o = objs[(*n_objs)++];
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
    return HDP_RB_OK;
}
