/* Pick-and-place planning: top-down grasps, analytic IK with the solution
 * chosen among collision-free ones, joint trajectories within the arm's
 * limits, every motion checked against the world with FCL. */
#include "ctl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "robot/workcell.h"

#define PI 3.14159265358979323846
#define CHECK_STEP_RAD 0.01   /* no joint moves more than this between collision samples */
#define OPEN_WIDTH 0.10       /* metres, approach opening */
#define TRANSIT_Z 0.32        /* metres, TCP height for moves across the table */
#define APPROACH_DZ 0.12      /* metres above the grasp */
#define APPROACH_GAP 0.045    /* metres of opening beyond the object's width */
#define LINE_STEP_M 0.025     /* metres between the waypoints of a straight move */
#define ELBOW_ABOVE_M 0.1      /* metres the elbow stays above the shoulder */
#define ROUND_M 0.008         /* major - minor half size below which an object is round */
#define TIP_BELOW_TCP (2 * HDP_GRIPPER_PALM_HZ + 2 * HDP_GRIPPER_FINGER_HZ - HDP_GRIPPER_TCP_Z)
#define PALM_BELOW_TCP (HDP_GRIPPER_TCP_Z - 2 * HDP_GRIPPER_PALM_HZ)

static void pose_at(double x, double y, double z, double yaw, hdp_pose *p)
{
    hdp_pose_identity(p);
    /* flange z down, flange x (finger closing axis) along yaw */
    double c = cos(yaw), s = sin(yaw);
    double r[9] = {c, s, 0, s, -c, 0, 0, 0, -1};
    memcpy(p->r, r, sizeof r);
    p->p[0] = x;
    p->p[1] = y;
    p->p[2] = z + HDP_GRIPPER_TCP_Z;
}

static robot_status box(hdp_cl_world *w, int id, double x, double y, double z, double hx, double hy,
                         double hz, double yaw)
{
    hdp_pose p;
    hdp_pose_identity(&p);
    p.r[0] = cos(yaw);
    p.r[1] = -sin(yaw);
    p.r[3] = sin(yaw);
    p.r[4] = cos(yaw);
    p.p[0] = x;
    p.p[1] = y;
    p.p[2] = z;
    double half[3] = {hx, hy, hz};
    return hdp_cl_add_box(w, id, &p, half);
}

robot_status ctl_world_build(hdp_cl_world *w, const ctl_object *objs, int n)
{
    robot_status s = box(w, CTL_OBSTACLE_TABLE, ROBOT_WC_TABLE_CX, ROBOT_WC_TABLE_CY,
                          ROBOT_WC_TABLE_TOP_Z - ROBOT_WC_TABLE_HZ, ROBOT_WC_TABLE_HX, ROBOT_WC_TABLE_HY,
                          ROBOT_WC_TABLE_HZ, 0);
    double in = ROBOT_WC_BIN_HALF, t = ROBOT_WC_BIN_WALL / 2, h = ROBOT_WC_BIN_HEIGHT / 2, off = in + t;
    double cx = ROBOT_WC_BIN_CX, cy = ROBOT_WC_BIN_CY;
    if (s == ROBOT_OK)
        s = box(w, CTL_OBSTACLE_BIN, cx + off, cy, h, t, in + 2 * t, h, 0);
    if (s == ROBOT_OK)
        s = box(w, CTL_OBSTACLE_BIN, cx - off, cy, h, t, in + 2 * t, h, 0);
    if (s == ROBOT_OK)
        s = box(w, CTL_OBSTACLE_BIN, cx, cy + off, h, in, t, h, 0);
    if (s == ROBOT_OK)
        s = box(w, CTL_OBSTACLE_BIN, cx, cy - off, h, in, t, h, 0);
    for (int i = 0; s == ROBOT_OK && i < n; i++)
        s = box(w, objs[i].id, objs[i].center[0], objs[i].center[1], objs[i].center[2], objs[i].half[0],
                objs[i].half[1], objs[i].half[2], objs[i].yaw);
    return s;
}

static double joint_dist(const double a[ROBOT_UR5E_DOF], const double b[ROBOT_UR5E_DOF])
{
    double d = 0;
    for (int j = 0; j < ROBOT_UR5E_DOF; j++)
        d = fmax(d, fabs(a[j] - b[j]));
    return d;
}

/* The elbow well above the shoulder: the branch whose arm stays off the table. */
static int elbow_up(const double q[ROBOT_UR5E_DOF])
{
    hdp_pose f[ROBOT_UR5E_DOF + 1];
    robot_ur5e_fk_frames(q, f);
    return f[2].p[2] > f[1].p[2] + ELBOW_ABOVE_M;
}

typedef struct motion_ctx {
    hdp_cl_world *w;
    double width;   /* gripper opening during the motion */
    int ignore;     /* obstacle id not checked (the object being grasped) */
    double speed;
    ctl_plan *plan; /* counts the refused motions, and keeps the last one's obstacle */
} motion_ctx;

static void refused(const motion_ctx *c, int hit)
{
    c->plan->rejected++;
    c->plan->blocked_by = hit;
    c->plan->blocked_step = c->plan->n - 1;
}

/* A checked joint motion from q to the flange pose p (trying both finger
 * directions and every IK branch, nearest first); q_out gets the end. */
static robot_status move_to_pose(const motion_ctx *c, const double q[ROBOT_UR5E_DOF], const hdp_pose *p0,
                                  robot_traj *t, double q_out[ROBOT_UR5E_DOF])
{
    double cand[16][ROBOT_UR5E_DOF], cost[16];
    int n = 0;
    for (int flip = 0; flip < 2; flip++) {
        hdp_pose p = *p0;
        if (flip) /* the same grasp with the fingers swapped: rotate pi about the flange z */
            for (int i = 0; i < 3; i++) {
                p.r[3 * i] = -p.r[3 * i];
                p.r[3 * i + 1] = -p.r[3 * i + 1];
            }
        double sols[8][ROBOT_UR5E_DOF];
        int k = robot_ur5e_ik_all(&p, sols);
        for (int i = 0; i < k; i++) {
            for (int j = 0; j < ROBOT_UR5E_DOF; j++)
                cand[n][j] = robot_ur5e_nearest_turn(sols[i][j], q[j], robot_ur5e_q_max[j]);
            if (!robot_ur5e_in_range(cand[n]) || !elbow_up(cand[n]))
                continue;
            cost[n] = joint_dist(cand[n], q);
            n++;
        }
    }
    if (n == 0)
        return ROBOT_ERR_UNREACHABLE;
    for (int tries = 0; tries < n; tries++) {
        int best = -1;
        for (int i = 0; i < n; i++)
            if (cost[i] >= 0 && (best < 0 || cost[i] < cost[best]))
                best = i;
        cost[best] = -1;
        robot_traj_init(t);
        int hit = -1;
        if (robot_traj_append(t, q, cand[best], c->speed) != ROBOT_OK)
            continue;
        if (hdp_cl_check_traj(c->w, t, c->width, c->ignore, CHECK_STEP_RAD, &hit, NULL) == ROBOT_OK) {
            memcpy(q_out, cand[best], sizeof cand[best]);
            return ROBOT_OK;
        }
        refused(c, hit);
    }
    return ROBOT_ERR_COLLISION;
}

static ctl_step *next_step(ctl_plan *plan, double width)
{
    if (plan->n >= CTL_PLAN_MAX_STEPS)
        return NULL;
    ctl_step *s = &plan->step[plan->n++];
    robot_traj_init(&s->traj);
    s->width = width;
    return s;
}

/* Appends a motion to pose p (x, y, tcp z, yaw) as a step. */
static robot_status step_to(ctl_plan *plan, const motion_ctx *c, double q[ROBOT_UR5E_DOF], double x,
                             double y, double z, double yaw, double width)
{
    hdp_pose p;
    pose_at(x, y, z, yaw, &p);
    ctl_step *s = next_step(plan, width);
    if (!s)
        return ROBOT_ERR_FULL;
    return move_to_pose(c, q, &p, &s->traj, q);
}

/* Appends a straight vertical TCP move to height z (the approach, the lift,
 * the drop): IK waypoints at most LINE_STEP_M apart on the same branch, so the
 * fingers never swing sideways into the object they go around. */
static robot_status step_line(ctl_plan *plan, const motion_ctx *c, double q[ROBOT_UR5E_DOF], double z,
                               double width)
{
    hdp_pose from;
    robot_ur5e_fk(q, &from);
    double z0 = from.p[2], dz = z + HDP_GRIPPER_TCP_Z - z0;
    int n = (int)ceil(fabs(dz) / LINE_STEP_M);
    ctl_step *s = next_step(plan, width);
    if (!s)
        return ROBOT_ERR_FULL;
    if (n > HDP_TRAJ_MAX_SEGMENTS)
        return ROBOT_ERR_RANGE;
    for (int k = 1; k <= n; k++) {
        hdp_pose p = from;
        double next[ROBOT_UR5E_DOF];
        p.p[2] = z0 + dz * k / n;
        if (robot_ur5e_ik(&p, q, next) != ROBOT_OK || joint_dist(next, q) > 0.5 || !elbow_up(next))
            return ROBOT_ERR_UNREACHABLE; /* out of reach, or a branch change on the way */
        robot_status st = robot_traj_append(&s->traj, q, next, c->speed);
        if (st != ROBOT_OK)
            return st;
        memcpy(q, next, sizeof next);
    }
    int hit;
    robot_status st = hdp_cl_check_traj(c->w, &s->traj, c->width, c->ignore, CHECK_STEP_RAD, &hit, NULL);
    if (st == ROBOT_ERR_COLLISION)
        refused(c, hit);
    return st;
}

static robot_status step_home(ctl_plan *plan, const motion_ctx *c, double q[ROBOT_UR5E_DOF])
{
    const double home[ROBOT_UR5E_DOF] = ROBOT_WC_HOME_Q;
    ctl_step *s = next_step(plan, OPEN_WIDTH);
    if (!s)
        return ROBOT_ERR_FULL;
    robot_status st = robot_traj_append(&s->traj, q, home, c->speed);
    int hit;
    if (st == ROBOT_OK)
        st = hdp_cl_check_traj(c->w, &s->traj, c->width, c->ignore, CHECK_STEP_RAD, &hit, NULL);
    if (st == ROBOT_ERR_COLLISION)
        refused(c, hit);
    memcpy(q, home, sizeof home);
    return st;
}

robot_status ctl_plan_home(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], double speed,
                            ctl_plan *plan)
{
    memset(plan, 0, sizeof *plan);
    double q[ROBOT_UR5E_DOF];
    memcpy(q, q_now, sizeof q);
    motion_ctx c = {w, OPEN_WIDTH, HDP_CL_NONE, speed, plan};
    return step_home(plan, &c, q);
}

robot_status ctl_plan_retreat(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], int ignore, double width,
                               double speed, ctl_plan *plan)
{
    memset(plan, 0, sizeof *plan);
    double q[ROBOT_UR5E_DOF];
    memcpy(q, q_now, sizeof q);
    hdp_pose f;
    robot_ur5e_fk(q, &f);
    motion_ctx c = {w, width, ignore, speed, plan};
    robot_status s = step_line(plan, &c, q, fmax(TRANSIT_Z, f.p[2] - HDP_GRIPPER_TCP_Z), width);
    c.width = OPEN_WIDTH;
    if (s == ROBOT_OK)
        s = step_home(plan, &c, q);
    return s;
}

/* The pick and place with the fingers closing along yaw. */
static robot_status plan_with_yaw(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], const ctl_object *o,
                                   const double to[3], double speed, double yaw, ctl_plan *plan)
{
    int rejected = plan->rejected, by = plan->blocked_by, step = plan->blocked_step;
    memset(plan, 0, sizeof *plan);
    plan->rejected = rejected; /* summed over the grasp directions tried, with the last one refused */
    plan->blocked_by = by;
    plan->blocked_step = step;
    double q[ROBOT_UR5E_DOF];
    memcpy(q, q_now, sizeof q);
    /* the object's bottom, but not under the table's top: a box of noisy
     * points can reach a millimetre below it */
    double table = fmax(o->center[2] - o->half[2], ROBOT_WC_TABLE_TOP_Z), top = o->center[2] + o->half[2];
    /* TCP as low as the fingertips allow, but the palm above the object's top */
    double z = fmax(table + TIP_BELOW_TCP + 0.006, top - PALM_BELOW_TCP + 0.012);
    z = fmin(z, o->center[2] + o->half[2] * 0.5 + 0.02);
    double x = o->center[0], y = o->center[1], open = fmin(OPEN_WIDTH, 2 * o->half[1] + APPROACH_GAP);
    double lift = z - table; /* grasp height above the object's bottom */
    motion_ctx c = {w, open, HDP_CL_NONE, speed, plan};
    robot_status s = step_to(plan, &c, q, x, y, fmax(TRANSIT_Z, z + APPROACH_DZ), yaw, open);
    c.ignore = o->id; /* the fingers go around the target */
    if (s == ROBOT_OK)
        s = step_line(plan, &c, q, z, open);
    /* close, then carry the object: checked as a box held by the gripper */
    hdp_pose held;
    hdp_pose_identity(&held);
    /* flange z points down; the box is kept 1 cm clear of the table it stands on */
    held.p[2] = HDP_GRIPPER_TCP_Z + (lift - o->half[2]) - 0.005;
    double half[3] = {o->half[1], o->half[0], o->half[2] - 0.005};
    hdp_cl_set_carried(w, &held, half);
    c.width = 2 * o->half[1];
    double drop_z = to[2] + lift;
    if (s == ROBOT_OK)
        s = step_line(plan, &c, q, fmax(TRANSIT_Z, drop_z + 0.05), 0.0);
    if (s == ROBOT_OK)
        s = step_to(plan, &c, q, to[0], to[1], fmax(TRANSIT_Z, drop_z + 0.05), yaw, 0.0);
    if (s == ROBOT_OK)
        s = step_line(plan, &c, q, drop_z, 0.0);
    hdp_cl_set_carried(w, NULL, NULL);
    c.width = OPEN_WIDTH;
    if (s == ROBOT_OK) /* open there, then up and home */
        s = step_line(plan, &c, q, fmax(TRANSIT_Z, drop_z + 0.05), OPEN_WIDTH);
    if (s == ROBOT_OK)
        s = step_home(plan, &c, q);
    return s;
}

robot_status ctl_plan_drop(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], const ctl_object *o, int slot,
                            double speed, ctl_plan *plan)
{
    memset(plan, 0, sizeof *plan);
    double q[ROBOT_UR5E_DOF];
    memcpy(q, q_now, sizeof q);
    hdp_pose f;
    robot_ur5e_fk(q, &f);
    double yaw = atan2(f.r[3], f.r[0]), lift = 2 * o->half[2] * 0.6; /* the grasp height is not known: assume */
    double to[3];
    ctl_bin_slot(slot, to);
    double bx = to[0], by = to[1], drop_z = to[2] + lift, width = 2 * o->half[1];
    motion_ctx c = {w, width, o->id, speed, plan};
    robot_status s = step_line(plan, &c, q, fmax(TRANSIT_Z, drop_z + 0.05), 0.0);
    if (s == ROBOT_OK)
        s = step_to(plan, &c, q, bx, by, fmax(TRANSIT_Z, drop_z + 0.05), yaw, 0.0);
    c.width = OPEN_WIDTH;
    if (s == ROBOT_OK)
        s = step_home(plan, &c, q);
    if (s == ROBOT_OK && plan->n == 3)
        plan->step[2].width = OPEN_WIDTH; /* opens over the bin, then goes home */
    return s;
}

void ctl_bin_slot(int slot, double to[3])
{
    to[0] = ROBOT_WC_BIN_CX + 0.07 * ((slot % 3) - 1);
    to[1] = ROBOT_WC_BIN_CY + 0.07 * (((slot / 3) % 3) - 1);
    to[2] = ROBOT_WC_BIN_HEIGHT + 0.03; /* dropped from above the walls */
}

void ctl_plan_blocked_str(const ctl_plan *plan, const ctl_object *objs, int n, char *buf, size_t len)
{
    static const char *const steps[] = {"approach", "down to the grasp", "lift", "carry", "down to the release",
                                        "up", "home"};
    int k = plan->blocked_step;
    const char *step = k >= 0 && k < (int)(sizeof steps / sizeof steps[0]) ? steps[k] : "motion";
    if (plan->blocked_by == CTL_OBSTACLE_TABLE || plan->blocked_by == CTL_OBSTACLE_BIN) {
        snprintf(buf, len, "%s: against the %s", step, plan->blocked_by == CTL_OBSTACLE_TABLE ? "table" : "bin");
        return;
    }
    for (int i = 0; i < n; i++)
        if (objs[i].id == plan->blocked_by) {
            snprintf(buf, len, "%s: against the object at %.2f %.2f", step, objs[i].center[0], objs[i].center[1]);
            return;
        }
    snprintf(buf, len, "%s: against obstacle %d", step, plan->blocked_by);
}

void ctl_bin_empty(ctl_bin *b)
{
    memset(b, 0, sizeof *b);
}

int ctl_bin_choose(const ctl_bin *b, double to[3])
{
    int best = 0;
    for (int k = 1; k < CTL_BIN_SLOTS; k++)
        if (b->pile_m[k] < b->pile_m[best])
            best = k;
    ctl_bin_slot(best, to);
    to[2] = fmin(to[2], b->pile_m[best] + CTL_BIN_RELEASE_GAP_M);
    return best;
}

void ctl_bin_put(ctl_bin *b, int slot, double height_m)
{
    if (slot >= 0 && slot < CTL_BIN_SLOTS && isfinite(height_m) && height_m > 0)
        b->pile_m[slot] += height_m;
}

robot_status ctl_plan_pick_place(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF],
                                  const ctl_object *o, int slot, double speed, ctl_plan *plan)
{
    double to[3];
    ctl_bin_slot(slot, to);
    return ctl_plan_pick_place_from(w, q_now, o, to, speed, 0, plan);
}

robot_status ctl_plan_pick_place_from(hdp_cl_world *w, const double q_now[ROBOT_UR5E_DOF], const ctl_object *o,
                                       const double to[3], double speed, int first, ctl_plan *plan)
{
    memset(plan, 0, sizeof *plan);
    plan->blocked_by = plan->blocked_step = -1;
    if (2 * o->half[1] > OPEN_WIDTH - 0.015)
        return ROBOT_ERR_RANGE; /* wider than the open gripper */
    /* across the minor axis; a round object (both axes alike) also at 45 and 90 degrees; an
     * elongated one also across its major axis when that fits the gripper */
    int round = o->half[0] - o->half[1] < ROUND_M;
    double yaws[4] = {o->yaw + PI / 2, round ? o->yaw + PI / 4 : o->yaw, o->yaw - PI / 4, o->yaw};
    int n = round ? 4 : 2 * o->half[0] <= OPEN_WIDTH - 0.015 ? 2 : 1;
    robot_status s = first < n ? ROBOT_ERR_UNREACHABLE : ROBOT_ERR_RANGE;
    for (int i = first; i < n; i++) {
        s = plan_with_yaw(w, q_now, o, to, speed, yaws[i], plan);
        if (s == ROBOT_OK)
            break;
    }
    return s;
}

ctl_grasp_outcome ctl_grasp_judge(double width_cmd_m, double width_m, int target_held)
{
    if (target_held)
        return CTL_GRASP_HELD;
    return width_m > width_cmd_m + CTL_GRASP_STALL_M ? CTL_GRASP_NOT_ONLY_TARGET : CTL_GRASP_MISSED;
}

const char *ctl_grasp_outcome_str(ctl_grasp_outcome g)
{
    switch (g) {
    case CTL_GRASP_HELD: return "held";
    case CTL_GRASP_MISSED: return "grasp missed";
    case CTL_GRASP_NOT_ONLY_TARGET: return "the pinch touches another object";
    case CTL_GRASP_SLIPPED: return "the object slipped out of the fingers";
    }
    return "?";
}
