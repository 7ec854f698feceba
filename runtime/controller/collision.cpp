// Collision checks with FCL 0.7 (GJK/EPA from libccd beneath it).
#include "robot/collision.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>

#include <cmath>
#include <memory>
#include <new>
#include <vector>

namespace {

struct Obstacle {
    int id;
    std::unique_ptr<fcl::CollisionObjectd> obj;
};

fcl::Transform3d to_fcl(const hdp_pose &p)
{
    fcl::Transform3d t = fcl::Transform3d::Identity();
    fcl::Matrix3d r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r(i, j) = p.r[3 * i + j];
    t.linear() = r;
    t.translation() = fcl::Vector3d(p.p[0], p.p[1], p.p[2]);
    return t;
}

// Capsule of FCL is centred on its origin along z: place it between a and b.
fcl::Transform3d segment_pose(const double a[3], const double b[3])
{
    fcl::Vector3d pa(a[0], a[1], a[2]), pb(b[0], b[1], b[2]);
    fcl::Vector3d axis = pb - pa;
    double len = axis.norm();
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.translation() = 0.5 * (pa + pb);
    if (len > 1e-12)
        t.linear() = fcl::Quaterniond::FromTwoVectors(fcl::Vector3d::UnitZ(), axis / len).toRotationMatrix();
    return t;
}

} // namespace

struct hdp_cl_world {
    std::vector<Obstacle> obstacles;
    double margin = 0.005;
    bool carried = false;
    hdp_pose carried_pose{};
    double carried_half[3] = {0, 0, 0};
};

extern "C" {

robot_status hdp_cl_create(hdp_cl_world **out)
{
    if (!out)
        return ROBOT_ERR_NULL;
    hdp_cl_world *w = new (std::nothrow) hdp_cl_world();
    if (!w)
        return ROBOT_ERR_FULL;
    w->obstacles.reserve(HDP_CL_MAX_OBSTACLES);
    *out = w;
    return ROBOT_OK;
}

void hdp_cl_destroy(hdp_cl_world *w) { delete w; }

void hdp_cl_set_margin(hdp_cl_world *w, double margin_m)
{
    if (w && std::isfinite(margin_m) && margin_m >= 0)
        w->margin = margin_m;
}

static robot_status add(hdp_cl_world *w, int id, const hdp_pose *pose,
                         std::shared_ptr<fcl::CollisionGeometryd> g)
{
    if (w->obstacles.size() >= HDP_CL_MAX_OBSTACLES)
        return ROBOT_ERR_FULL;
    auto obj = std::make_unique<fcl::CollisionObjectd>(g, to_fcl(*pose));
    obj->computeAABB();
    w->obstacles.push_back(Obstacle{id, std::move(obj)});
    return ROBOT_OK;
}

robot_status hdp_cl_add_box(hdp_cl_world *w, int id, const hdp_pose *pose, const double half[3])
{
    if (!w || !pose || !half)
        return ROBOT_ERR_NULL;
    for (int i = 0; i < 3; i++)
        if (!(half[i] > 0) || !std::isfinite(half[i]))
            return ROBOT_ERR_RANGE;
    return add(w, id, pose, std::make_shared<fcl::Boxd>(2 * half[0], 2 * half[1], 2 * half[2]));
}

robot_status hdp_cl_add_cylinder(hdp_cl_world *w, int id, const hdp_pose *pose, double radius,
                                  double half_height)
{
    if (!w || !pose)
        return ROBOT_ERR_NULL;
    if (!(radius > 0 && half_height > 0) || !std::isfinite(radius) || !std::isfinite(half_height))
        return ROBOT_ERR_RANGE;
    return add(w, id, pose, std::make_shared<fcl::Cylinderd>(radius, 2 * half_height));
}

void hdp_cl_remove(hdp_cl_world *w, int id)
{
    if (!w)
        return;
    auto &v = w->obstacles;
    for (size_t i = v.size(); i-- > 0;)
        if (v[i].id == id)
            v.erase(v.begin() + (long)i);
}

void hdp_cl_set_carried(hdp_cl_world *w, const hdp_pose *in_flange, const double half[3])
{
    if (!w)
        return;
    w->carried = in_flange && half;
    if (w->carried) {
        w->carried_pose = *in_flange;
        for (int i = 0; i < 3; i++)
            w->carried_half[i] = half[i];
    }
}

}

namespace {

struct Part {
    std::shared_ptr<fcl::CollisionGeometryd> geom;
    fcl::Transform3d pose;
};

// The arm's parts at q (links 2..6, palm, fingers, carried load); link 1 is the
// base column standing on the table and is not checked.
int arm_parts(const hdp_cl_world *w, const double q[ROBOT_UR5E_DOF], double width, Part parts[12])
{
    hdp_pose f[ROBOT_UR5E_DOF + 1];
    robot_ur5e_fk_frames(q, f);
    int n = 0;
    double m = w->margin;
    for (int i = 1; i < ROBOT_UR5E_DOF; i++) {
        double len = std::sqrt((f[i + 1].p[0] - f[i].p[0]) * (f[i + 1].p[0] - f[i].p[0]) +
                               (f[i + 1].p[1] - f[i].p[1]) * (f[i + 1].p[1] - f[i].p[1]) +
                               (f[i + 1].p[2] - f[i].p[2]) * (f[i + 1].p[2] - f[i].p[2]));
        parts[n].geom = std::make_shared<fcl::Capsuled>(robot_ur5e_link_radius[i] + m, len);
        parts[n++].pose = segment_pose(f[i].p, f[i + 1].p);
    }
    fcl::Transform3d flange = to_fcl(f[ROBOT_UR5E_DOF]);
    fcl::Transform3d local = fcl::Transform3d::Identity();
    local.translation() = fcl::Vector3d(0, 0, HDP_GRIPPER_PALM_HZ);
    parts[n].geom = std::make_shared<fcl::Boxd>(2 * (HDP_GRIPPER_PALM_HX + m), 2 * (HDP_GRIPPER_PALM_HY + m),
                                               2 * (HDP_GRIPPER_PALM_HZ + m));
    parts[n++].pose = flange * local;
    for (int s = -1; s <= 1; s += 2) {
        local.translation() = fcl::Vector3d(s * (0.5 * width + HDP_GRIPPER_FINGER_HX), 0,
                                            2 * HDP_GRIPPER_PALM_HZ + HDP_GRIPPER_FINGER_HZ);
        parts[n].geom = std::make_shared<fcl::Boxd>(2 * (HDP_GRIPPER_FINGER_HX + m),
                                                   2 * (HDP_GRIPPER_FINGER_HY + m),
                                                   2 * (HDP_GRIPPER_FINGER_HZ + m));
        parts[n++].pose = flange * local;
    }
    if (w->carried) {
        parts[n].geom = std::make_shared<fcl::Boxd>(2 * w->carried_half[0], 2 * w->carried_half[1],
                                                   2 * w->carried_half[2]);
        parts[n++].pose = flange * to_fcl(w->carried_pose);
    }
    return n;
}

} // namespace

extern "C" {

robot_status hdp_cl_check_q(const hdp_cl_world *w, const double q[ROBOT_UR5E_DOF], double width_m,
                             int ignore_id, int *hit_id)
{
    if (!w || !q)
        return ROBOT_ERR_NULL;
    Part parts[12];
    int n = arm_parts(w, q, width_m, parts);
    for (int i = 0; i < n; i++) {
        fcl::CollisionObjectd a(parts[i].geom, parts[i].pose);
        a.computeAABB();
        for (const Obstacle &o : w->obstacles) {
            if (ignore_id != HDP_CL_NONE && o.id == ignore_id)
                continue;
            if (!a.getAABB().overlap(o.obj->getAABB()))
                continue;
            fcl::CollisionRequestd req;
            fcl::CollisionResultd res;
            if (fcl::collide(&a, o.obj.get(), req, res) > 0) {
                if (hit_id)
                    *hit_id = o.id;
                return ROBOT_ERR_COLLISION;
            }
        }
    }
    return ROBOT_OK;
}

robot_status hdp_cl_check_traj(const hdp_cl_world *w, const robot_traj *t, double width_m,
                                int ignore_id, double step_rad, int *hit_id, double *hit_t_s)
{
    if (!w || !t)
        return ROBOT_ERR_NULL;
    if (!(step_rad > 0))
        return ROBOT_ERR_RANGE;
    double t0 = 0;
    for (int s = 0; s < t->count; s++) {
        const robot_traj_segment &seg = t->seg[s];
        double max_dq = 0;
        for (int j = 0; j < ROBOT_UR5E_DOF; j++)
            max_dq = std::fmax(max_dq, std::fabs(seg.dq[j]));
        int steps = (int)std::ceil(max_dq / step_rad);
        for (int k = 0; k <= steps; k++) {
            double frac = steps ? (double)k / steps : 1.0, q[ROBOT_UR5E_DOF];
            for (int j = 0; j < ROBOT_UR5E_DOF; j++)
                q[j] = seg.q0[j] + frac * seg.dq[j];
            robot_status st = hdp_cl_check_q(w, q, width_m, ignore_id, hit_id);
            if (st != ROBOT_OK) {
                if (hit_t_s) // time of the sample along the segment's path
                    *hit_t_s = t0 + frac * seg.duration;
                return st;
            }
        }
        t0 += seg.duration;
    }
    return ROBOT_OK;
}

}
