/* Perception to bin, in one process and faster than real time: each object of
 * the inventory is placed on the table, seen by the depth camera, segmented,
 * planned for (collision-checked) and picked and placed by the sim's drives. */
#include "ctl.h"
#include "sim.h"
#include "check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "robot/scene.h"
#include "robot/workcell.h"

static sim_object inv[SIM_MAX_OBJECTS];
static int ninv;
static sim_world W;
static sim_camera cam;
static float seg[640 * 480 * 3];
static const double home[6] = ROBOT_WC_HOME_Q;
static uint64_t frame;
#define PI 3.14159265358979323846
#define FINGER_MU 1.5 /* sim/mjcf.c */
#define OBJECT_MU 1.2

static void settle(double width, int steps)
{
    double q[6], qd[6];
    sim_world_joints(&W, q, qd);
    for (int i = 0; i < steps; i++)
        sim_world_step(&W, q, (double[6]){0}, width);
}

/* Follows the plan with the sim's drives as the controller does (ctl_proc.c
 * execute): after the fingers close, and after each motion while holding, the
 * grasp is judged from the gripper's report and measured opening. With
 * slip_mu > 0 the fingers' friction is that during the first lift (oily
 * fingers: the object slides out under its weight). */
/* Sliding friction of the fingers and of object obj (MuJoCo takes the larger of a pair's). */
static void set_friction(int obj, double finger_mu, double obj_mu)
{
    for (int f = 0; f < 2; f++)
        W.m->geom_friction[3 * W.finger_geom[f]] = finger_mu;
    W.m->geom_friction[3 * W.obj[obj].geom] = obj_mu;
}

static ctl_grasp_outcome run_plan(const ctl_plan *plan, int obj, double slip_mu)
{
    double q[6], qd[6], width = -1;
    int holding = 0;
    for (int k = 0; k < plan->n; k++) {
        const ctl_step *s = &plan->step[k];
        if (s->width != width) {
            settle(s->width, 600); /* the fingers settle */
            if (width > 0 && s->width < width) {
                ctl_grasp_outcome g = ctl_grasp_judge(s->width, sim_world_gripper_width(&W), W.grasped >= 0);
                if (g != CTL_GRASP_HELD) {
                    settle(plan->step[0].width, 600);
                    return g;
                }
                holding = 1;
            }
            else if (s->width > width)
                holding = 0;
            width = s->width;
        }
        int steps = (int)(s->traj.duration / SIM_TIMESTEP_S) + 200;
        if (holding && slip_mu > 0)
            set_friction(obj, slip_mu, slip_mu);
        for (int i = 0; i < steps; i++) {
            robot_traj_eval(&s->traj, i * SIM_TIMESTEP_S, q, qd);
            sim_world_step(&W, q, qd, s->width);
        }
        set_friction(obj, FINGER_MU, OBJECT_MU);
        slip_mu = holding ? 0 : slip_mu;
        int releases_next = k + 1 < plan->n && plan->step[k + 1].width > s->width;
        if (holding && !releases_next &&
            ctl_grasp_judge(s->width, sim_world_gripper_width(&W), W.grasped >= 0) != CTL_GRASP_HELD)
            return CTL_GRASP_SLIPPED;
    }
    return CTL_GRASP_HELD;
}

static int in_bin(const double *p)
{
    return fabs(p[0] - ROBOT_WC_BIN_CX) < ROBOT_WC_BIN_HALF && fabs(p[1] - ROBOT_WC_BIN_CY) < ROBOT_WC_BIN_HALF &&
           p[2] < ROBOT_WC_BIN_HEIGHT;
}

static void reset_arm(void)
{
    for (int j = 0; j < 6; j++)
        W.d->qpos[W.qadr[j]] = home[j];
    memset(W.d->qvel, 0, sizeof(mjtNum) * (size_t)W.m->nv);
    mj_forward(W.m, W.d);
}

static robot_scene_object last[8]; /* the objects of the last perceive() */

/* Renders, segments and returns the seen object nearest (x, y) as a target. */
static int perceive(double x, double y, ctl_object *target)
{
    sim_camera_render(&cam, W.m, W.d, ++frame);
    robot_scene_params sp;
    robot_scene_params_default(&sp);
    robot_scene_object *o = last;
    int n = 0, best = -1;
    if (robot_scene_segment(&sp, cam.xyz, cam.n, seg, o, 8, &n, NULL) != ROBOT_OK)
        return -1;
    for (int k = 0; k < n; k++)
        if (best < 0 || hypot(o[k].center[0] - x, o[k].center[1] - y) <
                            hypot(o[best].center[0] - x, o[best].center[1] - y))
            best = k;
    if (best < 0)
        return -1;
    *target = (ctl_object){7, {o[best].center[0], o[best].center[1], o[best].center[2]},
                           {o[best].half[0], o[best].half[1], o[best].half[2]}, o[best].yaw};
    return n;
}

static robot_status plan_for(const ctl_object *target, int slot, ctl_plan *plan)
{
    hdp_cl_world *w = NULL;
    robot_status s = hdp_cl_create(&w);
    if (s == ROBOT_OK)
        s = ctl_world_build(w, target, 1);
    if (s == ROBOT_OK)
        s = ctl_plan_pick_place(w, home, target, slot, 0.8, plan);
    hdp_cl_destroy(w);
    return s;
}

/* The arm at home, no target, every object off the table. */
static void reset_scene(void)
{
    sim_world_set_target(&W, -1);
    for (int i = 0; i < W.nobj; i++)
        sim_world_park(&W, i);
    reset_arm();
}

static void every_object_is_seen_picked_and_put_in_the_bin(void)
{
    for (int i = 0; i < W.nobj; i++) {
        reset_scene();
        double x = 0.5 + 0.05 * (i % 3), y = -0.15 + 0.1 * (i % 4), yaw = 0.7 * i;
        sim_world_place(&W, i, x, y, yaw);
        settle(0.08, 300);
        ctl_object target;
        int n = perceive(x, y, &target);
        CHECK_MSG(n == 1, "%s: %d objects seen", W.obj[i].name, n);
        double err = hypot(target.center[0] - x, target.center[1] - y);
        CHECK_MSG(err < 0.015, "%s: centre off by %.3f m", W.obj[i].name, err);
        CHECK_MSG(fabs(2 * target.half[2] - W.obj[i].size[2]) < 0.02, "%s: height %.3f vs %.3f", W.obj[i].name,
                  2 * target.half[2], W.obj[i].size[2]);
        ctl_plan plan;
        robot_status s = plan_for(&target, i, &plan);
        CHECK_MSG(s == ROBOT_OK, "%s: %s", W.obj[i].name, robot_status_str(s));
        sim_world_set_target(&W, sim_world_object_at(&W, target.center[0], target.center[1]));
        ctl_grasp_outcome g = run_plan(&plan, i, 0);
        CHECK_MSG(g == CTL_GRASP_HELD, "%s: %s", W.obj[i].name, ctl_grasp_outcome_str(g));
        const double *p = W.d->xpos + 3 * W.obj[i].body;
        CHECK_MSG(in_bin(p), "%s: ended at %.3f %.3f %.3f", W.obj[i].name, p[0], p[1], p[2]);
        sim_world_park(&W, i);
    }
}

/* The demo's failure (issue 14: a cube standing against the target bottle went
 * into the bin with it): here a cube against the narrower wooden toy, seen as
 * one box (touching objects). The fingers close on the wider cube; before, the
 * sim attached it and it was carried off; now the gripper reports no grasp of
 * the target, and the pinch is aborted before anything is lifted. */
static void a_pinch_touching_another_object_is_aborted(void)
{
    int t = sim_world_find(&W, "wood_toy"), o = sim_world_find(&W, "rubiks_cube_small");
    CHECK(t >= 0 && o >= 0);
    reset_scene();
    /* the toy turned so that its narrow side faces the fingers (x), the cube beside it along y */
    double x = 0.5, y = 0.05, r = W.obj[t].size[0] / 2, h = W.obj[o].size[1] / 2;
    sim_world_place(&W, t, x, y, PI / 2);
    sim_world_place(&W, o, x, y + r + h + 0.001, 0);
    settle(0.08, 300);
    double before[2][3];
    memcpy(before[0], W.d->xpos + 3 * W.obj[t].body, sizeof before[0]);
    memcpy(before[1], W.d->xpos + 3 * W.obj[o].body, sizeof before[1]);
    double lo = y - r, hi = y + r + 2 * h + 0.001, top = fmax(W.obj[t].size[2], W.obj[o].size[2]) / 2;
    /* as one box: major axis along y, the closing axis x */
    ctl_object merged = {7, {x, (lo + hi) / 2, top}, {(hi - lo) / 2, h, top}, PI / 2};
    ctl_plan plan;
    robot_status s = plan_for(&merged, 0, &plan);
    CHECK_MSG(s == ROBOT_OK, "%s", robot_status_str(s));
    sim_world_set_target(&W, sim_world_object_at(&W, x, y)); /* the controller's target: the toy */
    CHECK(W.target == t);
    ctl_grasp_outcome g = run_plan(&plan, t, 0);
    CHECK_MSG(g == CTL_GRASP_NOT_ONLY_TARGET, "outcome %s (width %.3f, touching %#x)", ctl_grasp_outcome_str(g),
              sim_world_gripper_width(&W), W.finger_touch);
    for (int k = 0; k < 2; k++) {
        const double *p = W.d->xpos + 3 * W.obj[k ? o : t].body;
        CHECK_MSG(hypot(p[0] - before[k][0], p[1] - before[k][1]) < 0.02 && fabs(p[2] - before[k][2]) < 0.01,
                  "%s moved to %.3f %.3f %.3f", W.obj[k ? o : t].name, p[0], p[1], p[2]);
    }
    sim_world_set_target(&W, -1);
    sim_world_park(&W, t);
    sim_world_park(&W, o);
}

/* Oily fingers and object during the lift (friction 0.01): the object slides out under
 * its weight; the slip is seen, and the object, seen again where it fell, is
 * picked again with the fingers clean. */
static void a_slip_is_detected_and_the_pick_retried(void)
{
    int i = sim_world_find(&W, "rubiks_cube_small");
    CHECK(i >= 0);
    reset_scene();
    sim_world_place(&W, i, 0.55, -0.05, 0.4);
    settle(0.08, 300);
    ctl_object target;
    ctl_plan plan;
    CHECK(perceive(0.55, -0.05, &target) == 1 && plan_for(&target, 4, &plan) == ROBOT_OK);
    sim_world_set_target(&W, sim_world_object_at(&W, target.center[0], target.center[1]));
    ctl_grasp_outcome g = run_plan(&plan, i, 0.01);
    CHECK_MSG(g == CTL_GRASP_SLIPPED, "outcome %s", ctl_grasp_outcome_str(g));
    const double *p = W.d->xpos + 3 * W.obj[i].body;
    CHECK_MSG(!in_bin(p) && p[2] < 0.04, "after the slip at %.3f %.3f %.3f", p[0], p[1], p[2]);
    settle(0.1, 800); /* the fingers open and the arm stands still before it goes home */
    reset_arm();
    settle(0.1, 500);
    double x = p[0], y = p[1];
    int n = perceive(x, y, &target);
    robot_status s = n >= 1 ? plan_for(&target, 4, &plan) : ROBOT_ERR_RANGE;
    CHECK_MSG(s == ROBOT_OK, "fell to %.3f %.3f %.3f (quat w %.2f), %d seen, box %.3f %.3f %.3f: %s", p[0], p[1], p[2],
              W.d->xquat[4 * W.obj[i].body], n, target.half[0], target.half[1], target.half[2], robot_status_str(s));
    sim_world_set_target(&W, sim_world_object_at(&W, target.center[0], target.center[1]));
    CHECK(W.target == i);
    g = run_plan(&plan, i, 0);
    CHECK_MSG(g == CTL_GRASP_HELD, "retry: %s", ctl_grasp_outcome_str(g));
    CHECK_MSG(in_bin(p), "retry ended at %.3f %.3f %.3f", p[0], p[1], p[2]);
    sim_world_set_target(&W, -1);
    sim_world_park(&W, i);
}

/* The camera sees into a wide cup far from it: its inside, below the rim, is
 * cut from the walls by the step in height. Before it was merged, that inside
 * was a second object at the cup's own place, and every lift of the cup was
 * refused as a collision with it (bench-control, selection scenes 112-120). */
static void a_cup_seen_into_is_one_object(void)
{
    int i = sim_world_find(&W, "plastic_cup");
    CHECK(i >= 0);
    const double at[3][3] = {{0.68, 0.0, 0.0}, {0.67, 0.13, 1.1}, {0.55, 0.0, 2.2}};
    for (int k = 0; k < 3; k++) {
        reset_scene();
        sim_world_place(&W, i, at[k][0], at[k][1], at[k][2]);
        settle(0.08, 300);
        ctl_object o;
        int n = perceive(at[k][0], at[k][1], &o);
        CHECK_MSG(n == 1, "at %.2f %.2f: %d objects", at[k][0], at[k][1], n);
        CHECK_MSG(fabs(2 * o.half[1] - W.obj[i].size[1]) < 0.01, "width %.3f", 2 * o.half[1]);
    }
    sim_world_park(&W, i);
}

/* Segments of the last perceive() within 2 cm of (x, y). */
static int segments_at(const robot_scene_object *o, int n, double x, double y)
{
    int k = 0;
    for (int j = 0; j < n; j++)
        k += hypot(o[j].center[0] - x, o[j].center[1] - y) < 0.02;
    return k;
}

/* bench-perception's scene 20: a cube 1 mm from a beer bottle, on the side
 * the camera sees, the bottle at any yaw. Pieces of the bottle's side joined
 * the cube first, or a few mixed pixels between the two stretched the
 * bottle's rectangle over the cube's centre: one object of two, in 3 of
 * these 48 poses. */
static void a_bottle_touching_a_cube_stays_apart(void)
{
    int b = sim_world_find(&W, "beer_bottle"), c = sim_world_find(&W, "rubiks_cube_small");
    CHECK(b >= 0 && c >= 0);
    const double at[2][2] = {{0.551, -0.130}, {0.42, -0.24}};
    for (int k = 0; k < 2; k++)
        for (int r = 0; r < 24; r++) {
            reset_scene();
            double cy = at[k][1] + 0.5 * (W.obj[b].size[1] + W.obj[c].size[1]) + 0.001;
            double yaw = 0.2618 * r + 0.1 * k; /* 15-degree steps */
            sim_world_place(&W, b, at[k][0], at[k][1], yaw);
            sim_world_place(&W, c, at[k][0], cy, 0);
            settle(0.08, 300);
            ctl_object o;
            int n = perceive(at[k][0], at[k][1], &o);
            CHECK_MSG(n == 2 && segments_at(last, n, at[k][0], at[k][1]) == 1,
                      "bottle at %.3f %.3f, yaw %.2f: %d objects", at[k][0], at[k][1], yaw, n);
        }
    sim_world_park(&W, b);
    sim_world_park(&W, c);
}

/* Scene 4 of the 20-scene bench: three cubes cleared one after another, as
 * the controller does (lowered into the bin beside the ones already there);
 * each must stay in the bin. */
static void objects_put_in_the_bin_one_after_another_stay_in_it(void)
{
    static const char *const names[3] = {"rubiks_cube", "rubiks_cube_small", "wood_toy"};
    static const double at[3][2] = {{0.41, -0.23}, {0.42, 0.25}, {0.55, 0.0}};
    for (int order = 0; order < 3; order++) {
        reset_scene();
        int idx[3];
        for (int k = 0; k < 3; k++) {
            idx[k] = sim_world_find(&W, names[(k + order) % 3]);
            CHECK(idx[k] >= 0);
            sim_world_place(&W, idx[k], at[k][0], at[k][1], 0.4 * k);
        }
        settle(0.08, 300);
        ctl_bin bin;
        ctl_bin_empty(&bin);
        for (int k = 0; k < 3; k++) {
            ctl_object target;
            ctl_plan plan;
            CHECK(perceive(at[k][0], at[k][1], &target) >= 1);
            double to[3];
            int slot = ctl_bin_choose(&bin, to);
            hdp_cl_world *w = NULL;
            CHECK(hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, &target, 1) == ROBOT_OK);
            CHECK(ctl_plan_pick_place_from(w, home, &target, to, 0.8, 0, &plan) == ROBOT_OK);
            hdp_cl_destroy(w);
            ctl_bin_put(&bin, slot, 2 * target.half[2]);
            sim_world_set_target(&W, idx[k]);
            CHECK(run_plan(&plan, idx[k], 0) == CTL_GRASP_HELD);
            settle(0.1, 1000);
            reset_arm();
        }
        for (int k = 0; k < 3; k++) {
            const double *p = W.d->xpos + 3 * W.obj[idx[k]].body;
            CHECK_MSG(in_bin(p), "order %d: %s (slot %d) ended at %.3f %.3f %.3f", order, W.obj[idx[k]].name, k,
                      p[0], p[1], p[2]);
        }
    }
    sim_world_set_target(&W, -1);
}

/* An object pushed off its place is put back there (the controller's
 * check after a place): picked where it is seen, set down on the table. */
static void a_moved_object_is_put_back_on_the_table(void)
{
    int i = sim_world_find(&W, "glass");
    CHECK(i >= 0);
    reset_scene();
    sim_world_place(&W, i, 0.62, 0.12, 0.2);
    settle(0.08, 300);
    ctl_object target;
    ctl_plan plan;
    CHECK(perceive(0.62, 0.12, &target) == 1);
    hdp_cl_world *w = NULL;
    const double to[3] = {0.48, -0.1, 0.005};
    CHECK(hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, &target, 1) == ROBOT_OK);
    robot_status s = ctl_plan_pick_place_from(w, home, &target, to, 0.8, 0, &plan);
    hdp_cl_destroy(w);
    CHECK_MSG(s == ROBOT_OK, "%s", robot_status_str(s));
    sim_world_set_target(&W, sim_world_object_at(&W, target.center[0], target.center[1]));
    ctl_grasp_outcome g = run_plan(&plan, i, 0);
    CHECK_MSG(g == CTL_GRASP_HELD, "%s", ctl_grasp_outcome_str(g));
    settle(0.1, 500);
    const double *p = W.d->xpos + 3 * W.obj[i].body, *q = W.d->xquat + 4 * W.obj[i].body;
    CHECK_MSG(hypot(p[0] - to[0], p[1] - to[1]) < 0.02 && fabs(p[2]) < 0.01 && fabs(q[0] * q[0] + q[3] * q[3] - 1) < 0.01,
              "set down at %.3f %.3f %.3f, quat %.2f %.2f %.2f %.2f", p[0], p[1], p[2], q[0], q[1], q[2], q[3]);
    sim_world_set_target(&W, -1);
    sim_world_park(&W, i);
}

int main(int argc, char **argv)
{
    const char *inventory = argc > 1 ? argv[1] : "build/sim/meshes/inventory.tsv";
    char err[512] = "";
    if (sim_read_inventory(inventory, inv, SIM_MAX_OBJECTS, &ninv, err, sizeof err) != 0 ||
        sim_world_load(&W, inv, ninv, home, err, sizeof err) != 0 || sim_camera_init(&cam, 640, 480) != 0 ||
        sim_camera_bind(&cam, W.m) != 0) {
        printf("FAIL pick_setup: %s\n", err);
        return 1;
    }
    RUN(a_pinch_touching_another_object_is_aborted);
    RUN(a_slip_is_detected_and_the_pick_retried);
    RUN(a_moved_object_is_put_back_on_the_table);
    RUN(objects_put_in_the_bin_one_after_another_stay_in_it);
    RUN(a_cup_seen_into_is_one_object);
    RUN(a_bottle_touching_a_cube_stays_apart);
    RUN(every_object_is_seen_picked_and_put_in_the_bin);
    sim_camera_free(&cam);
    sim_world_free(&W);
    CHECK_EXIT();
}
