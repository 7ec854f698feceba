/* The controller: pick-and-place plans, the 500 Hz CAN master loop against
 * the sim's drive nodes (no heap in the loop, fault hold and restart). */
#define _GNU_SOURCE
#include "ctl.h"
#include "sim.h"
#include "check.h"
#include "support/heapcount.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "robot/workcell.h"

static const double home[6] = HDP_WC_HOME_Q;

static ctl_object obj(int id, double x, double y, double sx, double sy, double h, double yaw)
{
    ctl_object o = {id, {x, y, h / 2}, {sx / 2, sy / 2, h / 2}, yaw};
    return o;
}

static void plan_grasps_the_target_and_every_motion_is_free(void)
{
    ctl_object objs[3] = {obj(1, 0.5, 0.1, 0.06, 0.06, 0.06, 0.2), obj(2, 0.6, -0.1, 0.045, 0.045, 0.14, 0),
                          obj(3, 0.4, 0.2, 0.05, 0.04, 0.1, 1.0)};
    for (int t = 0; t < 3; t++) {
        hdp_cl_world *w = NULL;
        CHECK(hdp_cl_create(&w) == HDP_RB_OK);
        CHECK(ctl_world_build(w, objs, 3) == HDP_RB_OK);
        ctl_plan plan;
        hdp_rb_status s = ctl_plan_pick_place(w, home, &objs[t], t, 0.5, &plan);
        CHECK_MSG(s == HDP_RB_OK, "object %d: %s", t, hdp_rb_status_str(s));
        CHECK(plan.n == 7);
        /* step 1 ends at the grasp: TCP at the object's centre line, fingers across its minor axis */
        double q[6], qd[6];
        hdp_traj_eval(&plan.step[1].traj, 1e9, q, qd);
        hdp_pose f;
        hdp_ur5e_fk(q, &f);
        double tcp[3], local[3] = {0, 0, HDP_GRIPPER_TCP_Z};
        hdp_pose_apply(&f, local, tcp);
        CHECK_MSG(hypot(tcp[0] - objs[t].center[0], tcp[1] - objs[t].center[1]) < 1e-6, "tcp %g %g", tcp[0], tcp[1]);
        CHECK(tcp[2] > 0.015 && tcp[2] < 2 * objs[t].half[2]);
        double across = fabs(f.r[0] * -sin(objs[t].yaw) + f.r[3] * cos(objs[t].yaw)); /* flange x . minor axis */
        CHECK_MSG(across > 0.999, "closing axis off the minor axis: %g", across);
        CHECK(plan.step[1].width >= 2 * objs[t].half[1] + 0.01 && plan.step[2].width == 0.0);
        /* the steps join up, stay in range and end at home; the first is re-checked here */
        double prev[6];
        memcpy(prev, home, sizeof prev);
        for (int k = 0; k < plan.n; k++) {
            const hdp_traj *tr = &plan.step[k].traj;
            CHECK(tr->count >= 1);
            for (int j = 0; j < 6; j++)
                CHECK(fabs(tr->seg[0].q0[j] - prev[j]) < 1e-12);
            int hit = -1;
            if (k == 0)
                CHECK(hdp_cl_check_traj(w, tr, 0.1, HDP_CL_NONE, 0.01, &hit, NULL) == HDP_RB_OK);
            hdp_traj_eval(tr, 1e9, prev, qd);
            CHECK(hdp_ur5e_in_range(prev));
        }
        for (int j = 0; j < 6; j++)
            CHECK(fabs(prev[j] - home[j]) < 1e-12);
        hdp_cl_destroy(w);
    }
}

static void unreachable_and_too_wide_objects_are_refused(void)
{
    hdp_cl_world *w = NULL;
    CHECK(hdp_cl_create(&w) == HDP_RB_OK);
    ctl_object far = obj(1, 1.15, 0.0, 0.05, 0.05, 0.1, 0), wide = obj(2, 0.5, 0.0, 0.2, 0.15, 0.05, 0);
    CHECK(ctl_world_build(w, NULL, 0) == HDP_RB_OK);
    ctl_plan plan;
    CHECK(ctl_plan_pick_place(w, home, &far, 0, 0.5, &plan) == HDP_RB_ERR_UNREACHABLE);
    CHECK(ctl_plan_pick_place(w, home, &wide, 0, 0.5, &plan) == HDP_RB_ERR_RANGE);
    hdp_cl_destroy(w);
}

static void object_walled_in_is_refused_by_the_collision_check(void)
{
    hdp_cl_world *w = NULL;
    CHECK(hdp_cl_create(&w) == HDP_RB_OK);
    ctl_object target = obj(1, 0.5, 0.0, 0.05, 0.05, 0.08, 0);
    CHECK(ctl_world_build(w, &target, 1) == HDP_RB_OK);
    hdp_pose lid; /* a plate right above the object: no way down */
    hdp_pose_identity(&lid);
    lid.p[0] = 0.5;
    lid.p[2] = 0.2;
    double half[3] = {0.2, 0.2, 0.01};
    CHECK(hdp_cl_add_box(w, 50, &lid, half) == HDP_RB_OK);
    ctl_plan plan;
    CHECK(ctl_plan_pick_place(w, home, &target, 0, 0.5, &plan) == HDP_RB_ERR_COLLISION);
    CHECK(plan.rejected > 0);
    hdp_cl_destroy(w);
}

/* The controller's loop and the sim's drive nodes on one local CAN bus; an
 * ideal plant: the measured position is the drive's target. */
typedef struct rig {
    hdp_can_bus ctl_bus, drv_bus;
    sim_drives dr;
    ctl_loop loop;
    int64_t now;
} rig;

static rig R;

static void drives_side(rig *r)
{
    struct can_frame f, out[8];
    while (hdp_can_recv(&r->drv_bus, &f, 0) == HDP_CAN_OK)
        if (sim_drives_on_frame(&r->dr, &f, r->now)) {
            double v[7] = {0};
            int n = sim_drives_state_frames(&r->dr, r->dr.q, v, 0, out);
            for (int i = 0; i < n; i++)
                hdp_can_send(&r->drv_bus, &out[i]);
        }
    sim_drives_watchdog(&r->dr, r->dr.q, r->now);
    int n = sim_drives_emcy_frames(&r->dr, out);
    for (int i = 0; i < n; i++)
        hdp_can_send(&r->drv_bus, &out[i]);
}

static void run_cycles(rig *r, int n)
{
    for (int k = 0; k < n; k++) {
        ctl_loop_cycle(&r->loop, r->now);
        drives_side(r);
        r->now += CTL_PERIOD_NS;
    }
}

static int rig_open(rig *r)
{
    char name[64];
    snprintf(name, sizeof name, "local:ctltest-%d", (int)getpid());
    if (hdp_can_open(&r->ctl_bus, name, HDP_CAN_SIDE_CONTROLLER) != HDP_CAN_OK ||
        hdp_can_open(&r->drv_bus, name, HDP_CAN_SIDE_DRIVES) != HDP_CAN_OK)
        return -1;
    double pos[7] = {0.1, -1.5, 0.2, -1.5, 0.1, 0.0, 0.08};
    sim_drives_init(&r->dr, pos);
    ctl_loop_init(&r->loop, &r->ctl_bus, 0.08);
    r->now = 1000000000LL;
    return 0;
}

static void loop_follows_a_trajectory_over_can_without_heap(void)
{
    CHECK(rig_open(&R) == 0);
    run_cycles(&R, 5);
    ctl_state st;
    ctl_loop_read_state(&R.loop, &st);
    CHECK(st.valid && fabs(st.q[1] + 1.5) < 1e-6 && fabs(st.width - 0.08) < 1e-6);
    double target[6] = {0.5, -1.2, 0.6, -1.4, -0.3, 0.4};
    hdp_traj_init(&R.loop.traj[1]);
    CHECK(hdp_traj_append(&R.loop.traj[1], st.q, target, 1.0) == HDP_RB_OK);
    int cycles = (int)(R.loop.traj[1].duration / 0.002) + 5;
    atomic_store(&R.loop.pending, 2);
    ctl_loop_set_gripper(&R.loop, 0.03);
    atomic_store(&heapcount_on, 1);
    unsigned long before = atomic_load(&heapcount_calls);
    double max_step = 0, prev = R.dr.q[0];
    for (int k = 0; k < cycles; k++) {
        run_cycles(&R, 1);
        max_step = fmax(max_step, fabs(R.dr.q[0] - prev));
        prev = R.dr.q[0];
    }
    unsigned long during = atomic_load(&heapcount_calls) - before;
    atomic_store(&heapcount_on, 0);
    CHECK_MSG(during == 0, "%lu allocations in %d cycles", during, cycles);
    CHECK(!atomic_load(&R.loop.busy));
    for (int j = 0; j < 6; j++)
        CHECK_MSG(fabs(R.dr.q[j] - target[j]) < 1e-5, "joint %d at %g", j, R.dr.q[j]);
    CHECK(fabs(R.dr.q[6] - 0.03) < 1e-6);
    CHECK_MSG(max_step <= hdp_ur5e_v_max[0] * 0.002 + 1e-6, "step %g rad in one cycle", max_step);
    CHECK(R.loop.frames_sent >= (uint64_t)cycles * 8);
    CHECK(hdp_can_rx_rejected_total(&R.loop.rx) == 0 && hdp_can_rx_rejected_total(&R.dr.rx) == 0);
}

static void silence_faults_the_drives_and_a_restarted_controller_resumes(void)
{
    double start[6];
    memcpy(start, R.dr.q, sizeof start);
    /* a trajectory is running when the controller goes silent */
    double target[6] = {0, -1.5, 0.2, -1.5, 0.1, 0.0};
    hdp_traj_init(&R.loop.traj[0]);
    CHECK(hdp_traj_append(&R.loop.traj[0], start, target, 1.0) == HDP_RB_OK);
    atomic_store(&R.loop.pending, 1);
    run_cycles(&R, 50);
    double held[7];
    memcpy(held, R.dr.q, sizeof held);
    CHECK(fabs(held[0] - start[0]) > 0.01); /* it was moving */
    for (int k = 0; k < 49; k++) { /* 98 ms of silence: still within the watchdog time */
        R.now += CTL_PERIOD_NS;
        drives_side(&R);
    }
    CHECK(!sim_drives_any_fault(&R.dr));
    R.now += 4 * CTL_PERIOD_NS;
    drives_side(&R);
    CHECK(sim_drives_any_fault(&R.dr));
    for (int j = 0; j < 7; j++)
        CHECK(R.dr.q[j] == held[j]); /* holding where it was */
    /* the controller restarts: a fresh loop, counters from zero */
    ctl_loop_init(&R.loop, &R.ctl_bus, held[6]);
    struct can_frame f;
    while (hdp_can_recv(&R.ctl_bus, &f, 0) == HDP_CAN_OK)
        ; /* frames sent to the dead controller */
    run_cycles(&R, 10);
    CHECK(!sim_drives_any_fault(&R.dr));
    for (int j = 0; j < 7; j++)
        CHECK_MSG(fabs(R.dr.q[j] - held[j]) < 1e-5, "joint %d jumped by %g", j, R.dr.q[j] - held[j]);
    /* and it moves again */
    ctl_state st;
    ctl_loop_read_state(&R.loop, &st);
    hdp_traj_init(&R.loop.traj[1]);
    CHECK(hdp_traj_append(&R.loop.traj[1], st.q, target, 1.0) == HDP_RB_OK);
    atomic_store(&R.loop.pending, 2);
    run_cycles(&R, (int)(R.loop.traj[1].duration / 0.002) + 5);
    for (int j = 0; j < 6; j++)
        CHECK(fabs(R.dr.q[j] - target[j]) < 1e-5);
    CHECK(R.dr.watchdog_faults == 7);
}

static void jitter_statistics(void)
{
    ctl_loop l;
    ctl_loop_init(&l, NULL, 0.05);
    for (int i = 0; i < 990; i++)
        ctl_loop_record_lateness(&l, 20000); /* 20 us */
    for (int i = 0; i < 10; i++)
        ctl_loop_record_lateness(&l, 3000000); /* 3 ms: a missed cycle */
    CHECK(ctl_loop_jitter_us(&l, 0.5) == 21);
    CHECK(ctl_loop_jitter_us(&l, 0.999) == 3001);
    CHECK(l.missed == 10);
}

int main(void)
{
    RUN(plan_grasps_the_target_and_every_motion_is_free);
    RUN(unreachable_and_too_wide_objects_are_refused);
    RUN(object_walled_in_is_refused_by_the_collision_check);
    RUN(loop_follows_a_trajectory_over_can_without_heap);
    RUN(silence_faults_the_drives_and_a_restarted_controller_resumes);
    RUN(jitter_statistics);
    CHECK_EXIT();
}
