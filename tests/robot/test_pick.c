/* Perception to bin, in one process and faster than real time: each object of
 * the inventory is placed on the table, seen by the depth camera, segmented,
 * planned for (collision-checked) and picked and placed by the sim's drives. */
#include "../../runtime/controller/ctl.h"
#include "../../sim/sim.h"
#include "../check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hdp/scene.h"
#include "hdp/workcell.h"

static sim_object inv[SIM_MAX_OBJECTS];
static int ninv;
static sim_world W;
static sim_camera cam;
static float seg[640 * 480 * 3];
static const double home[6] = HDP_WC_HOME_Q;

/* Follows the plan with the sim's drives: 1 when the object was held through it. */
static int run_plan(const ctl_plan *plan, int obj)
{
    double q[6], qd[6];
    int held = 0;
    for (int k = 0; k < plan->n; k++) {
        const ctl_step *s = &plan->step[k];
        sim_world_joints(&W, q, qd);
        for (int i = 0; i < 600; i++) /* the fingers settle */
            sim_world_step(&W, q, (double[6]){0}, s->width);
        held |= W.grasped == obj;
        int steps = (int)(s->traj.duration / SIM_TIMESTEP_S) + 200;
        for (int i = 0; i < steps; i++) {
            hdp_traj_eval(&s->traj, i * SIM_TIMESTEP_S, q, qd);
            sim_world_step(&W, q, qd, s->width);
        }
    }
    return held;
}

static int in_bin(const double *p)
{
    return fabs(p[0] - HDP_WC_BIN_CX) < HDP_WC_BIN_HALF && fabs(p[1] - HDP_WC_BIN_CY) < HDP_WC_BIN_HALF &&
           p[2] < HDP_WC_BIN_HEIGHT;
}

static void reset_arm(void)
{
    for (int j = 0; j < 6; j++)
        W.d->qpos[W.qadr[j]] = home[j];
    memset(W.d->qvel, 0, sizeof(mjtNum) * (size_t)W.m->nv);
    mj_forward(W.m, W.d);
}

static void every_object_is_seen_picked_and_put_in_the_bin(void)
{
    for (int i = 0; i < W.nobj; i++) {
        reset_arm();
        double x = 0.5 + 0.05 * (i % 3), y = -0.15 + 0.1 * (i % 4), yaw = 0.7 * i;
        sim_world_place(&W, i, x, y, yaw);
        for (int k = 0; k < 300; k++)
            sim_world_step(&W, home, (double[6]){0}, 0.08);
        sim_camera_render(&cam, W.m, W.d, (uint64_t)i + 1);
        hdp_scene_params sp;
        hdp_scene_params_default(&sp);
        hdp_scene_object o[4];
        int n = 0;
        CHECK(hdp_scene_segment(&sp, cam.xyz, cam.n, seg, o, 4, &n, NULL) == HDP_RB_OK);
        CHECK_MSG(n == 1, "%s: %d objects seen", W.obj[i].name, n);
        double err = hypot(o[0].center[0] - x, o[0].center[1] - y);
        CHECK_MSG(err < 0.015, "%s: centre off by %.3f m", W.obj[i].name, err);
        CHECK_MSG(fabs(2 * o[0].half[2] - W.obj[i].size[2]) < 0.02, "%s: height %.3f vs %.3f", W.obj[i].name,
                  2 * o[0].half[2], W.obj[i].size[2]);
        ctl_object target = {7, {o[0].center[0], o[0].center[1], o[0].center[2]},
                             {o[0].half[0], o[0].half[1], o[0].half[2]}, o[0].yaw};
        hdp_cl_world *w = NULL;
        ctl_plan plan;
        CHECK(hdp_cl_create(&w) == HDP_RB_OK && ctl_world_build(w, &target, 1) == HDP_RB_OK);
        hdp_rb_status s = ctl_plan_pick_place(w, home, &target, i, 0.8, &plan);
        hdp_cl_destroy(w);
        CHECK_MSG(s == HDP_RB_OK, "%s: %s", W.obj[i].name, hdp_rb_status_str(s));
        CHECK_MSG(run_plan(&plan, i), "%s: not grasped", W.obj[i].name);
        const double *p = W.d->xpos + 3 * W.obj[i].body;
        CHECK_MSG(in_bin(p), "%s: ended at %.3f %.3f %.3f", W.obj[i].name, p[0], p[1], p[2]);
        sim_world_park(&W, i);
    }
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
    RUN(every_object_is_seen_picked_and_put_in_the_bin);
    sim_camera_free(&cam);
    sim_world_free(&W);
    CHECK_EXIT();
}
