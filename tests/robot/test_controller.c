/* The controller: pick-and-place plans, the 500 Hz CAN master loop against
 * the sim's drive nodes (no heap in the loop, fault hold and restart). */
#define _GNU_SOURCE
#include "ctl.h"
#include "offcpu.h"
#include "sim.h"
#include "check.h"
#include "support/can_keys.h"
#include "support/heapcount.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "robot/workcell.h"

static const double home[6] = ROBOT_WC_HOME_Q;

static ctl_object obj(int id, double x, double y, double sx, double sy, double h, double yaw)
{
    ctl_object o = {id, {x, y, h / 2}, {sx / 2, sy / 2, h / 2}, yaw};
    return o;
}

/* The TCP height (metres above the table) where the plan lets go of the object. */
static double release_tcp_z(const ctl_plan *plan)
{
    for (int k = 1; k < plan->n; k++)
        if (plan->step[k - 1].width == 0.0 && plan->step[k].width > 0.0) {
            double q[6], qd[6], tcp[3], local[3] = {0, 0, HDP_GRIPPER_TCP_Z};
            robot_traj_eval(&plan->step[k - 1].traj, 1e9, q, qd);
            hdp_pose f;
            robot_ur5e_fk(q, &f);
            hdp_pose_apply(&f, local, tcp);
            return tcp[2];
        }
    return -1;
}

static void objects_are_lowered_into_the_bin_above_what_is_there(void)
{
    ctl_object cube = obj(1, 0.5, 0.1, 0.06, 0.06, 0.06, 0.2);
    ctl_bin bin;
    ctl_bin_empty(&bin);
    double to[3], zs[2];
    for (int round = 0; round < 2; round++) { /* an empty bin, then one with a 10 cm pile in every slot */
        int slot = ctl_bin_choose(&bin, to);
        CHECK(slot >= 0 && slot < CTL_BIN_SLOTS);
        CHECK(fabs(to[0] - ROBOT_WC_BIN_CX) < ROBOT_WC_BIN_HALF - 0.05 && fabs(to[1] - ROBOT_WC_BIN_CY) < ROBOT_WC_BIN_HALF - 0.05);
        hdp_cl_world *w = NULL;
        ctl_plan plan;
        CHECK(hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, &cube, 0) == ROBOT_OK);
        CHECK(ctl_plan_pick_place_from(w, home, &cube, to, 0.5, 0, &plan) == ROBOT_OK);
        hdp_cl_destroy(w);
        zs[round] = release_tcp_z(&plan);
        for (int k = 0; k < CTL_BIN_SLOTS; k++)
            ctl_bin_put(&bin, k, 0.10);
    }
    /* the cube is held at about its middle: let go with its bottom 2 cm above the floor or the pile */
    CHECK_MSG(zs[0] > 0.02 && zs[0] < 0.02 + 0.06 + 0.01, "empty bin: let go at %g m", zs[0]);
    CHECK_MSG(fabs(zs[1] - zs[0] - 0.10) < 1e-6, "over the piles: let go at %g m", zs[1]);
    for (int k = 0; k < 3; k++)
        ctl_bin_put(&bin, k, 0.10);
    ctl_bin_put(&bin, 3, NAN); /* no height: nothing put */
    CHECK(ctl_bin_choose(&bin, to) == 3); /* the lowest pile */
    CHECK(to[2] == ROBOT_WC_BIN_HEIGHT + 0.03); /* piles of 0.2 m: no lower than the drop over the walls */
    ctl_bin_empty(&bin);
    CHECK(ctl_bin_choose(&bin, to) == 0 && to[2] == CTL_BIN_RELEASE_GAP_M);
}

/* A task acts on the names of the table as it began: an object re-tracked
 * mid-task at the same place keeps its first name. */
static void a_task_keeps_the_names_it_began_with(void)
{
    ctl_seen start[2] = {{obj(1, 0.42, 0.11, 0.08, 0.08, 0.1, 0), "cup", 2}, {obj(2, 0.56, 0.11, 0.06, 0.06, 0.06, 0), "cube", 1}};
    ctl_seen again = {obj(9, 0.425, 0.105, 0.07, 0.07, 0.08, 0), "cube", 1}; /* the cup, named anew */
    ctl_seen elsewhere = {obj(10, 0.68, -0.24, 0.05, 0.05, 0.05, 0), "cube", 1};
    CHECK(strcmp(ctl_task_label(start, 2, &again, 0.03), "cup") == 0);
    CHECK(strcmp(ctl_task_label(start, 2, &elsewhere, 0.03), "cube") == 0);
    CHECK(strcmp(ctl_task_label(start, 0, &again, 0.03), "cube") == 0);
    start[0].label[0] = 0; /* an object unnamed at the start names nothing */
    CHECK(strcmp(ctl_task_label(start, 2, &again, 0.03), "cube") == 0);
}

/* A refused plan is planned once more from a fresh look, then its object is
 * left alone; an aborted pinch gets the other grasp once; slips and faults
 * are tried again up to their counts. */
static void a_refused_plan_is_tried_once_more_then_skipped(void)
{
    ctl_task_tries t;
    ctl_task_tries_init(&t);
    const double a[2] = {0.52, -0.13}, a2[2] = {0.53, -0.13}, b[2] = {0.40, 0.10}, c[2] = {0.60, 0.20};
    CHECK(ctl_task_first_grasp(&t, a) == 0);
    CHECK(ctl_task_after(&t, a, CTL_PICK_REFUSED) == CTL_NEXT_LOOK_AGAIN);
    CHECK(!ctl_task_skipped(&t, a) && t.refusals == 1);
    CHECK(ctl_task_after(&t, a2, CTL_PICK_REFUSED) == CTL_NEXT_SKIP); /* the same place, seen 1 cm off */
    CHECK(ctl_task_skipped(&t, a) && ctl_task_skipped(&t, a2) && !ctl_task_skipped(&t, b));
    CHECK(ctl_task_after(&t, b, CTL_PICK_REFUSED) == CTL_NEXT_LOOK_AGAIN);
    CHECK(ctl_task_after(&t, b, CTL_PICK_MOVED) == CTL_NEXT_CHECK_SCENE && !ctl_task_skipped(&t, b));

    CHECK(ctl_task_after(&t, c, CTL_PICK_NOT_ONLY_TARGET) == CTL_NEXT_OTHER_GRASP && t.replans == 1);
    CHECK(ctl_task_first_grasp(&t, b) == 0); /* elsewhere first: the other grasp is forgotten */
    CHECK(ctl_task_after(&t, c, CTL_PICK_NOT_ONLY_TARGET) == CTL_NEXT_OTHER_GRASP);
    CHECK(ctl_task_first_grasp(&t, c) == 1);
    CHECK(ctl_task_after(&t, c, CTL_PICK_NOT_ONLY_TARGET) == CTL_NEXT_SKIP && ctl_task_skipped(&t, c));

    for (int k = 0; k < CTL_TASK_MAX_SLIPS; k++)
        CHECK(ctl_task_after(&t, b, CTL_PICK_SLIPPED) == CTL_NEXT_PICK_AGAIN);
    CHECK(ctl_task_after(&t, b, CTL_PICK_SLIPPED) == CTL_NEXT_SKIP);
    for (int k = 0; k < CTL_TASK_MAX_FAULTS; k++)
        CHECK(ctl_task_after(&t, a, CTL_PICK_FAULT) == CTL_NEXT_RECOVER);
    CHECK(ctl_task_after(&t, a, CTL_PICK_FAULT) == CTL_NEXT_FAIL);
    ctl_task_tries_init(&t);
    CHECK(ctl_task_after(&t, a, CTL_PICK_MISSED) == CTL_NEXT_SKIP && t.nskip == 1);
}

static void plan_grasps_the_target_and_every_motion_is_free(void)
{
    ctl_object objs[3] = {obj(1, 0.5, 0.1, 0.06, 0.06, 0.06, 0.2), obj(2, 0.6, -0.1, 0.045, 0.045, 0.14, 0),
                          obj(3, 0.4, 0.2, 0.05, 0.04, 0.1, 1.0)};
    for (int t = 0; t < 3; t++) {
        hdp_cl_world *w = NULL;
        CHECK(hdp_cl_create(&w) == ROBOT_OK);
        CHECK(ctl_world_build(w, objs, 3) == ROBOT_OK);
        ctl_plan plan;
        robot_status s = ctl_plan_pick_place(w, home, &objs[t], t, 0.5, &plan);
        CHECK_MSG(s == ROBOT_OK, "object %d: %s", t, robot_status_str(s));
        CHECK(plan.n == 7);
        /* step 1 ends at the grasp: TCP at the object's centre line, fingers across its minor axis */
        double q[6], qd[6];
        robot_traj_eval(&plan.step[1].traj, 1e9, q, qd);
        hdp_pose f;
        robot_ur5e_fk(q, &f);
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
            const robot_traj *tr = &plan.step[k].traj;
            CHECK(tr->count >= 1);
            for (int j = 0; j < 6; j++)
                CHECK(fabs(tr->seg[0].q0[j] - prev[j]) < 1e-12);
            int hit = -1;
            if (k == 0)
                CHECK(hdp_cl_check_traj(w, tr, 0.1, HDP_CL_NONE, 0.01, &hit, NULL) == ROBOT_OK);
            robot_traj_eval(tr, 1e9, prev, qd);
            CHECK(robot_ur5e_in_range(prev));
        }
        for (int j = 0; j < 6; j++)
            CHECK(fabs(prev[j] - home[j]) < 1e-12);
        hdp_cl_destroy(w);
    }
}

/* bench-control scene 12 (2026-12-18): the wooden toy's box came out 1 mm
 * under the table top (the box of noisy points). The grasp went 6 mm above
 * the box's bottom with the fingers, inside the 5 mm collision margin of the
 * table, and the pick was refused twice ("down to the grasp: against the
 * table"). The grasp height now stands on the table when the box reaches
 * under it. */
static void a_box_reaching_under_the_table_is_grasped_above_it(void)
{
    ctl_object toy = {1, {0.555, 0.0, 0.035}, {0.017, 0.015, 0.036}, 2.09};
    hdp_cl_world *w = NULL;
    CHECK(hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, &toy, 1) == ROBOT_OK);
    ctl_plan plan;
    robot_status s = ctl_plan_pick_place(w, home, &toy, 0, 0.5, &plan);
    CHECK_MSG(s == ROBOT_OK, "%s", robot_status_str(s));
    double q[6], qd[6], tcp[3], local[3] = {0, 0, HDP_GRIPPER_TCP_Z};
    robot_traj_eval(&plan.step[1].traj, 1e9, q, qd);
    hdp_pose f;
    robot_ur5e_fk(q, &f);
    hdp_pose_apply(&f, local, tcp);
    double tips = tcp[2] - (2 * HDP_GRIPPER_PALM_HZ + 2 * HDP_GRIPPER_FINGER_HZ - HDP_GRIPPER_TCP_Z);
    CHECK_MSG(tips > 0.005 && tips < 0.015, "fingertips %.4f m above the table", tips);
    hdp_cl_destroy(w);
}

static void unreachable_and_too_wide_objects_are_refused(void)
{
    hdp_cl_world *w = NULL;
    CHECK(hdp_cl_create(&w) == ROBOT_OK);
    ctl_object far = obj(1, 1.15, 0.0, 0.05, 0.05, 0.1, 0), wide = obj(2, 0.5, 0.0, 0.2, 0.15, 0.05, 0);
    CHECK(ctl_world_build(w, NULL, 0) == ROBOT_OK);
    ctl_plan plan;
    CHECK(ctl_plan_pick_place(w, home, &far, 0, 0.5, &plan) == ROBOT_ERR_UNREACHABLE);
    CHECK(ctl_plan_pick_place(w, home, &wide, 0, 0.5, &plan) == ROBOT_ERR_RANGE);
    hdp_cl_destroy(w);
}

static void object_walled_in_is_refused_by_the_collision_check(void)
{
    hdp_cl_world *w = NULL;
    CHECK(hdp_cl_create(&w) == ROBOT_OK);
    ctl_object target = obj(1, 0.5, 0.0, 0.05, 0.05, 0.08, 0);
    CHECK(ctl_world_build(w, &target, 1) == ROBOT_OK);
    hdp_pose lid; /* a plate right above the object: no way down */
    hdp_pose_identity(&lid);
    lid.p[0] = 0.5;
    lid.p[2] = 0.2;
    double half[3] = {0.2, 0.2, 0.01};
    CHECK(hdp_cl_add_box(w, 50, &lid, half) == ROBOT_OK);
    ctl_plan plan;
    CHECK(ctl_plan_pick_place(w, home, &target, 0, 0.5, &plan) == ROBOT_ERR_COLLISION);
    CHECK(plan.rejected > 0);
    char why[96]; /* the controller's log says what was in the way */
    const ctl_object lid_obj = {50, {0.5, 0.0, 0.2}, {0.2, 0.2, 0.01}, 0};
    ctl_plan_blocked_str(&plan, &lid_obj, 1, why, sizeof why);
    CHECK_MSG(plan.blocked_by == 50 && strstr(why, "against the object at 0.50 0.00"), "%s", why);
    hdp_cl_destroy(w);
}

/* The controller's loop and the sim's drive nodes on one local CAN bus; an
 * ideal plant: the measured position is the drive's target. */
typedef struct rig {
    robot_can_bus ctl_bus, drv_bus;
    sim_drives dr;
    ctl_loop loop;
    int64_t now;
} rig;

static rig R;

static void drives_side(rig *r)
{
    struct canfd_frame f, out[8];
    while (robot_can_recv(&r->drv_bus, &f, 0) == ROBOT_CAN_OK)
        if (sim_drives_on_frame(&r->dr, &f, r->now)) {
            double v[7] = {0};
            int n = sim_drives_state_frames(&r->dr, r->dr.q, v, 0, out);
            for (int i = 0; i < n; i++)
                robot_can_send(&r->drv_bus, &out[i]);
        }
    sim_drives_watchdog(&r->dr, r->dr.q, r->now);
    int n = sim_drives_emcy_frames(&r->dr, out);
    for (int i = 0; i < n; i++)
        robot_can_send(&r->drv_bus, &out[i]);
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
    if (robot_can_open(&r->ctl_bus, name, ROBOT_CAN_SIDE_CONTROLLER) != ROBOT_CAN_OK ||
        robot_can_open(&r->drv_bus, name, ROBOT_CAN_SIDE_DRIVES) != ROBOT_CAN_OK)
        return -1;
    double pos[7] = {0.1, -1.5, 0.2, -1.5, 0.1, 0.0, 0.08};
    const robot_can_keys keys = test_can_keys();
    sim_drives_init(&r->dr, &keys, pos);
    ctl_loop_init(&r->loop, &r->ctl_bus, &keys, 0.08);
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
    robot_traj_init(&R.loop.traj[1]);
    CHECK(robot_traj_append(&R.loop.traj[1], st.q, target, 1.0) == ROBOT_OK);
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
    CHECK_MSG(max_step <= robot_ur5e_v_max[0] * 0.002 + 1e-6, "step %g rad in one cycle", max_step);
    CHECK(R.loop.frames_sent >= (uint64_t)cycles * 8);
    CHECK(robot_can_rx_rejected_total(&R.loop.rx) == 0 && robot_can_rx_rejected_total(&R.dr.rx) == 0);
}

static void silence_faults_the_drives_and_a_restarted_controller_resumes(void)
{
    double start[6];
    memcpy(start, R.dr.q, sizeof start);
    /* a trajectory is running when the controller goes silent */
    double target[6] = {0, -1.5, 0.2, -1.5, 0.1, 0.0};
    robot_traj_init(&R.loop.traj[0]);
    CHECK(robot_traj_append(&R.loop.traj[0], start, target, 1.0) == ROBOT_OK);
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
    /* the controller restarts: a fresh loop, whose FVs (the clock) are above the last ones */
    const robot_can_keys keys = test_can_keys();
    ctl_loop_init(&R.loop, &R.ctl_bus, &keys, held[6]);
    struct canfd_frame f;
    while (robot_can_recv(&R.ctl_bus, &f, 0) == ROBOT_CAN_OK)
        ; /* frames sent to the dead controller */
    run_cycles(&R, 10);
    CHECK(!sim_drives_any_fault(&R.dr));
    for (int j = 0; j < 7; j++)
        CHECK_MSG(fabs(R.dr.q[j] - held[j]) < 1e-5, "joint %d jumped by %g", j, R.dr.q[j] - held[j]);
    /* and it moves again */
    ctl_state st;
    ctl_loop_read_state(&R.loop, &st);
    robot_traj_init(&R.loop.traj[1]);
    CHECK(robot_traj_append(&R.loop.traj[1], st.q, target, 1.0) == ROBOT_OK);
    atomic_store(&R.loop.pending, 2);
    run_cycles(&R, (int)(R.loop.traj[1].duration / 0.002) + 5);
    for (int j = 0; j < 6; j++)
        CHECK(fabs(R.dr.q[j] - target[j]) < 1e-5);
    CHECK(R.dr.watchdog_faults == 7);
}

/* STATE frames put on the bus by a third node, forged (another key),
 * tampered (a bit of a genuine one changed, its CRC-8 made right) and
 * replayed: the loop refuses and counts them, its measured state does not
 * move, and the genuine STATEs still come through. */
static void the_loop_refuses_forged_tampered_and_replayed_states(void)
{
    robot_can_bus inj;
    char name[64];
    snprintf(name, sizeof name, "local:ctltest-%d", (int)getpid());
    CHECK(robot_can_open(&inj, name, ROBOT_CAN_SIDE_INJECT) == ROBOT_CAN_OK);
    run_cycles(&R, 2);
    ctl_state before, after;
    ctl_loop_read_state(&R.loop, &before);
    const robot_can_keys keys = test_can_keys();
    uint8_t other[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    memset(other, 0x77, sizeof other);
    robot_can_key wrong;
    robot_can_key_derive(other, &wrong);
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = ROBOT_CAN_STATE;
    m.node = 1;
    m.position = before.q[0] + 1.0; /* a lie about where the arm is */
    m.flags = ROBOT_CAN_ST_FAULT;
    m.fv = robot_can_now_us() + 1000000;
    struct canfd_frame forged, tampered, replayed;
    robot_can_encode(&m, &wrong, &forged);
    robot_can_encode(&m, &keys.nodes, &tampered);
    tampered.data[0] ^= 1;
    tampered.data[15] = robot_can_crc8(tampered.can_id, tampered.data, 15);
    m.fv = robot_can_now_us() - 500000; /* sealed half a second ago */
    robot_can_encode(&m, &keys.nodes, &replayed);
    const uint32_t refused = robot_can_rx_rejected_total(&R.loop.rx);
    const struct canfd_frame *attack[3] = {&forged, &tampered, &replayed};
    for (int k = 0; k < 30; k++) { /* one a cycle: the 7 genuine STATEs and it fit the socket's queue of 10 */
        CHECK(robot_can_send(&inj, attack[k % 3]) == ROBOT_CAN_OK);
        run_cycles(&R, 1);
    }
    robot_can_close(&inj);
    ctl_loop_read_state(&R.loop, &after);
    CHECK_MSG(fabs(after.q[0] - before.q[0]) < 1e-6 && !(after.status[0] & ROBOT_CAN_ST_FAULT), "q0 %g -> %g",
              before.q[0], after.q[0]);
    CHECK_MSG(robot_can_rx_rejected_total(&R.loop.rx) - refused == 30, "refused %u",
              robot_can_rx_rejected_total(&R.loop.rx) - refused);
    CHECK(R.loop.rx.rejected[ROBOT_CAN_ERR_MAC] == 20 && R.loop.rx.rejected[ROBOT_CAN_ERR_STALE] == 10);
    CHECK(atomic_load(&R.loop.faults_seen) == 0 && !atomic_load(&R.loop.aborted));
}

static void jitter_statistics(void)
{
    ctl_loop l;
    ctl_loop_init(&l, NULL, NULL, 0.05);
    for (int i = 0; i < 990; i++)
        ctl_loop_record_lateness(&l, 20000); /* 20 us */
    for (int i = 0; i < 10; i++)
        ctl_loop_record_lateness(&l, 3000000); /* 3 ms: a missed cycle */
    CHECK(ctl_loop_jitter_us(&l, 0.5) == 21);
    CHECK(ctl_loop_jitter_us(&l, 0.999) == 3001);
    CHECK(l.missed == 10);
}

/* ---- missed cycles: kept off the CPU, or the loop's own ---- */
#define MS 1000000LL
#define TICK_NS (10 * MS) /* USER_HZ 100 */
static ctl_loop OL;

static void offcpu_start(void)
{
    ctl_loop_init(&OL, NULL, NULL, 0.05);
    ctl_loop_set_steal_tick(&OL, TICK_NS);
}

/* A wake at t_ms, late_ms after its due time, with the run delay so far. */
static void wake_at(double t_ms, double late_ms, int64_t run_delay_ns, int cpu)
{
    ctl_loop_record_wake(&OL, (int64_t)(t_ms * MS), (int64_t)(late_ms * MS), run_delay_ns, cpu);
}

/* A reading of /proc/stat at t_ms: CPU 0 and CPU 1 have steal s0, s1 ticks. */
static void steal_at(double t_ms, int64_t s0, int64_t s1)
{
    const int64_t s[2] = {s0 * TICK_NS, s1 * TICK_NS};
    ctl_loop_record_steal(&OL, (int64_t)(t_ms * MS), s, 2);
}

/* The loop on time from t0_ms to t1_ms on cpu, as the controller runs it: a
 * wake every 2 ms (20 us late), a steal reading after every fifth. */
static void on_time(int t0_ms, int t1_ms, int64_t run_delay_ns, int cpu, int64_t s0, int64_t s1)
{
    for (int t = t0_ms; t <= t1_ms; t += 2) {
        wake_at(t, 0.02, run_delay_ns, cpu);
        if (t % 10 == 0)
            steal_at(t + 0.05, s0, s1);
    }
}

static int offcpu_sums(void)
{
    const ctl_offcpu_track *o = &OL.off;
    return OL.missed == o->missed_guest + o->missed_host + o->missed_own + o->pending;
}

static void a_miss_with_run_delay_growth_is_the_guest_schedulers(void)
{
    offcpu_start();
    on_time(0, 50, 1 * MS, 0, 100, 100);
    wake_at(57, 5, 4 * MS, 0); /* 5 ms late, 3 ms of it runnable but not running */
    CHECK(OL.missed == 1 && OL.off.missed_guest == 1 && OL.off.pending == 0);
    wake_at(57.1, 3.1, 4 * MS, 0); /* the next due time passed in the stall: catching up is the stall's */
    wake_at(57.2, 1.2, 4 * MS, 0);
    CHECK(OL.missed == 2 && OL.off.missed_guest == 2 && OL.off.pending == 0);
    on_time(58, 100, 4 * MS, 0, 100, 100);
    wake_at(107, 5, 6 * MS, 0); /* 2 ms of run delay: under half of 5 ms */
    CHECK(OL.off.missed_guest == 2 && OL.off.pending == 1);
    on_time(108, 130, 6 * MS, 0, 100, 100);
    CHECK(OL.missed == 3 && OL.off.missed_own == 1 && OL.off.missed_host == 0);
    /* a wake after a guest miss that adds 5 ms of its own, off no queue: judged anew */
    on_time(132, 150, 6 * MS, 0, 100, 100);
    wake_at(157, 5, 9 * MS, 0);
    wake_at(164.1, 10.1, 9 * MS, 0);
    CHECK(OL.missed == 5 && OL.off.missed_guest == 3 && OL.off.pending == 1);
    on_time(166, 180, 9 * MS, 0, 100, 100);
    CHECK(OL.off.missed_own == 2 && OL.off.missed_host == 0);
    CHECK(offcpu_sums());
}

static void a_miss_with_steal_on_the_loops_cpu_is_the_hosts(void)
{
    offcpu_start();
    on_time(0, 50, 1 * MS, 0, 100, 7);
    wake_at(57, 5, 1 * MS, 0);
    steal_at(60.05, 100, 7); /* 3 ms after the miss: steal not seen yet, still pending */
    CHECK(OL.off.pending == 1 && OL.off.missed_host == 0 && OL.off.missed_own == 0);
    on_time(62, 68, 1 * MS, 0, 100, 7);
    steal_at(70.05, 101, 7); /* the reading a tick after the miss: CPU 0 stole one tick */
    CHECK(OL.off.pending == 0 && OL.off.missed_host == 1 && OL.off.missed_own == 0);
    /* the loop slept on CPU 1 and woke late on CPU 0: CPU 1's steal counts */
    on_time(72, 150, 1 * MS, 1, 101, 7);
    wake_at(157, 5, 1 * MS, 0);
    on_time(158, 170, 1 * MS, 0, 101, 8);
    CHECK(OL.missed == 2 && OL.off.missed_host == 2 && OL.off.missed_own == 0);
    /* steal seen in a reading 6 ms before the previous wake: within a tick of it */
    on_time(172, 190, 1 * MS, 0, 101, 8);
    on_time(192, 206, 1 * MS, 0, 102, 8);
    wake_at(213, 5, 1 * MS, 0);
    on_time(214, 230, 1 * MS, 0, 102, 8);
    CHECK(OL.missed == 3 && OL.off.missed_host == 3 && OL.off.missed_own == 0);
    CHECK(offcpu_sums());
}

static void steal_elsewhere_or_later_leaves_a_miss_the_loops_own(void)
{
    offcpu_start();
    on_time(0, 50, 1 * MS, 0, 100, 7);
    wake_at(57, 5, 1 * MS, 0);
    on_time(58, 70, 1 * MS, 0, 100, 8); /* CPU 1 stole, the loop was on CPU 0 */
    CHECK(OL.missed == 1 && OL.off.missed_own == 1 && OL.off.missed_host == 0);
    on_time(72, 100, 1 * MS, 0, 100, 8);
    wake_at(107, 5, 1 * MS, 0);
    on_time(108, 120, 1 * MS, 0, 100, 8); /* the reading at 120 ms closes the window: no steal in it */
    CHECK(OL.off.missed_own == 2 && OL.off.pending == 0);
    on_time(122, 130, 1 * MS, 0, 101, 8); /* steal after the window does not count */
    CHECK(OL.missed == 2 && OL.off.missed_own == 2 && OL.off.missed_host == 0);
    CHECK(offcpu_sums());
}

static void a_miss_with_nothing_off_the_cpu_is_the_loops_own(void)
{
    offcpu_start();
    on_time(0, 50, 1 * MS, 0, 100, 100);
    wake_at(57, 5, 1 * MS, 0);
    wake_at(57.1, 3.1, 1 * MS, 0); /* the next due time passed too: one more miss */
    CHECK(OL.missed == 2 && OL.off.pending == 2);
    on_time(58, 80, 1 * MS, 0, 100, 100);
    CHECK(OL.off.missed_own == 2 && OL.off.missed_guest == 0 && OL.off.missed_host == 0);
    /* a miss still pending at the end counts as own */
    wake_at(87, 5, 1 * MS, 0);
    ctl_loop_offcpu_flush(&OL);
    CHECK(OL.off.missed_own == 3 && OL.off.pending == 0);
    /* without a steal source or a run delay, every miss is the loop's own */
    ctl_loop_init(&OL, NULL, NULL, 0.05);
    wake_at(2, 0.02, -1, -1);
    wake_at(9, 5, -1, -1);
    ctl_loop_record_lateness(&OL, 3 * MS);
    CHECK(OL.missed == 2 && OL.off.missed_own == 2);
    CHECK(offcpu_sums());
}

static void a_burst_of_misses_shares_one_window(void)
{
    offcpu_start();
    on_time(0, 50, 1 * MS, 0, 100, 100);
    wake_at(70, 18, 1 * MS, 0); /* the host kept the vCPU 18 ms */
    wake_at(70.1, 16.1, 1 * MS, 0);
    wake_at(70.2, 14.2, 1 * MS, 0);
    steal_at(70.3, 101, 100); /* before the window's end: pending */
    CHECK(OL.off.pending == 3);
    on_time(72, 80, 1 * MS, 0, 102, 100);
    CHECK(OL.off.pending == 3); /* 80 ms: not yet a tick after the last miss */
    on_time(82, 90, 1 * MS, 0, 102, 100);
    CHECK(OL.missed == 3 && OL.off.missed_host == 3 && OL.off.pending == 0);
    CHECK(offcpu_sums());
}

static void proc_texts_parse_to_run_delay_and_steal(void)
{
    /* the eighth value of a cpuN line is steal; the aggregate "cpu" line is not a CPU */
    const char stat[] = "cpu  3020987 755601 230295 406437 6488 0 3248 15332 2 0\n"
                        "cpu0 1464257 379951 107200 256460 1550 0 992 7610 1 0\n"
                        "cpu1 1556729 375649 123094 149977 4938 0 2255 7721 1 0\n"
                        "cpu3 1 2 3 4 5 6 7 8 9 10\n"
                        "intr 24626848 0 0 0\n";
    int64_t st[8];
    CHECK(ctl_offcpu_parse_stat(stat, sizeof stat - 1, TICK_NS, st, 8) == 4);
    CHECK(st[0] == 7610 * TICK_NS && st[1] == 7721 * TICK_NS && st[2] == -1 && st[3] == 8 * TICK_NS);
    CHECK(ctl_offcpu_parse_stat(stat, 120, TICK_NS, st, 8) == 1); /* cpu1's line cut short: not read */
    CHECK(ctl_offcpu_parse_stat("intr 1 2\n", 9, TICK_NS, st, 8) == -1);
    CHECK(ctl_offcpu_parse_schedstat("0 1476670 1\n", 12) == 1476670);
    CHECK(ctl_offcpu_parse_schedstat("0 14766", 7) == -1);
}

static ctl_offcpu OFF;

/* Why the /proc files cannot be read here; NULL when they can. */
static const char *proc_offcpu_missing(void)
{
    ctl_offcpu_open(&OFF);
    const char *why = OFF.schedstat_fd < 0 ? "no /proc/thread-self/schedstat (a kernel without CONFIG_SCHED_INFO)"
                      : OFF.stat_fd < 0    ? "no readable /proc/stat"
                                           : NULL;
    ctl_offcpu_close(&OFF);
    return why;
}

/* Busy for ms milliseconds of wall clock. */
static void spin_ms(int ms)
{
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    do
        clock_gettime(CLOCK_MONOTONIC, &t);
    while ((t.tv_sec - t0.tv_sec) * 1000 + (t.tv_nsec - t0.tv_nsec) / 1000000 < ms);
}

static void proc_files_give_run_delay_and_steal_without_heap(void)
{
    ctl_offcpu *off = &OFF;
    ctl_offcpu_open(off);
    CHECK(strcmp(ctl_offcpu_source(off), "schedstat+stat") == 0);
    int64_t steal[CTL_STEAL_CPUS];
    atomic_store(&heapcount_on, 1);
    unsigned long before = atomic_load(&heapcount_calls);
    int64_t d0 = ctl_offcpu_run_delay_ns(off);
    int n = ctl_offcpu_steal_ns(off, steal, CTL_STEAL_CPUS);
    unsigned long during = atomic_load(&heapcount_calls) - before;
    atomic_store(&heapcount_on, 0);
    CHECK_MSG(during == 0, "%lu allocations", during);
    int cpu = sched_getcpu();
    CHECK_MSG(n >= 1 && n <= sysconf(_SC_NPROCESSORS_CONF) && cpu >= 0 && cpu < n && steal[cpu] >= 0 &&
                  steal[cpu] % off->tick_ns == 0,
              "%d CPUs read, on CPU %d", n, cpu);
    /* a busy process on this thread's CPU for 150 ms: the thread waits runnable about half the time */
    cpu_set_t one, all;
    CHECK(sched_getaffinity(0, sizeof all, &all) == 0);
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    CHECK(sched_setaffinity(0, sizeof one, &one) == 0);
    pid_t child = fork();
    if (child == 0) {
        spin_ms(150);
        _exit(0);
    }
    spin_ms(150);
    int64_t d1 = ctl_offcpu_run_delay_ns(off);
    waitpid(child, NULL, 0);
    sched_setaffinity(0, sizeof all, &all);
    ctl_offcpu_close(off);
    CHECK_MSG(child > 0 && d0 >= 0 && d1 - d0 >= 30 * MS, "run delay %lld then %lld ns with a competitor on CPU %d",
              (long long)d0, (long long)d1, cpu);
}

static void *stop_loop_later(void *arg)
{
    struct timespec ts = {0, 50 * 1000000L};
    nanosleep(&ts, NULL);
    atomic_store(&((ctl_loop *)arg)->stopped, 1);
    return NULL;
}

/* SIGTERM mid-motion: the loop's thread ends with a trajectory queued. The
 * planner's wait returns -1 instead of waiting for a cycle that never comes
 * (the controller hung on SIGTERM before), and a later motion is refused. */
static void a_motion_waits_no_longer_than_the_loop_lives(void)
{
    static ctl_loop l;
    ctl_loop_init(&l, NULL, NULL, 0.05);
    static robot_traj t;
    memset(&t, 0, sizeof t);
    pthread_t th;
    CHECK(pthread_create(&th, NULL, stop_loop_later, &l) == 0);
    CHECK(ctl_loop_run_traj(&l, &t) == -1); /* no cycle runs: it returns only because the loop stopped */
    pthread_join(th, NULL);
    CHECK(ctl_loop_run_traj(&l, &t) == -1);
}

int main(void)
{
    RUN(plan_grasps_the_target_and_every_motion_is_free);
    RUN(objects_are_lowered_into_the_bin_above_what_is_there);
    RUN(a_task_keeps_the_names_it_began_with);
    RUN(a_refused_plan_is_tried_once_more_then_skipped);
    RUN(a_box_reaching_under_the_table_is_grasped_above_it);
    RUN(unreachable_and_too_wide_objects_are_refused);
    RUN(object_walled_in_is_refused_by_the_collision_check);
    RUN(loop_follows_a_trajectory_over_can_without_heap);
    RUN(the_loop_refuses_forged_tampered_and_replayed_states);
    RUN(silence_faults_the_drives_and_a_restarted_controller_resumes);
    RUN(jitter_statistics);
    RUN(a_motion_waits_no_longer_than_the_loop_lives);
    RUN(a_miss_with_run_delay_growth_is_the_guest_schedulers);
    RUN(a_miss_with_steal_on_the_loops_cpu_is_the_hosts);
    RUN(steal_elsewhere_or_later_leaves_a_miss_the_loops_own);
    RUN(a_miss_with_nothing_off_the_cpu_is_the_loops_own);
    RUN(a_burst_of_misses_shares_one_window);
    RUN(proc_texts_parse_to_run_delay_and_steal);
    const char *why = proc_offcpu_missing();
    if (!why)
        RUN(proc_files_give_run_delay_and_steal_without_heap);
    else
        printf("SKIP proc_files_give_run_delay_and_steal_without_heap: %s\n", why);
    CHECK_EXIT();
}
