/* The MuJoCo world: the MJCF matches the DH kinematics, the drives hold and
 * track, grasping, the CAN drive nodes' watchdog, the depth camera. */
#include "sim.h"
#include "check.h"
#include "support/can_keys.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "robot/workcell.h"

#define PI 3.14159265358979323846

static sim_object inv[SIM_MAX_OBJECTS];
static int ninv;
static sim_world W;
static const double home[6] = ROBOT_WC_HOME_Q;
static int mujoco_warnings;

static void count_warning(const char *msg)
{
    (void)msg;
    mujoco_warnings++;
}

static void run_steps(sim_world *w, const double q[6], double width, int steps)
{
    double zero[6] = {0};
    for (int k = 0; k < steps; k++)
        sim_world_step(w, q, zero, width);
}

static void mjcf_matches_dh_kinematics(void)
{
    unsigned s = 99;
    int tcp = mj_name2id(W.m, mjOBJ_SITE, "tcp");
    CHECK(tcp >= 0);
    for (int k = 0; k < 50; k++) {
        double q[6];
        for (int j = 0; j < 6; j++) {
            s = s * 1103515245u + 12345u;
            q[j] = ((s >> 8) / 16777216.0 * 2 - 1) * PI;
            W.d->qpos[W.qadr[j]] = q[j];
        }
        mj_kinematics(W.m, W.d);
        hdp_pose f;
        robot_ur5e_fk(q, &f);
        double tcp_dh[3], local[3] = {0, 0, HDP_GRIPPER_TCP_Z};
        hdp_pose_apply(&f, local, tcp_dh);
        for (int i = 0; i < 3; i++)
            CHECK_MSG(fabs(W.d->site_xpos[3 * tcp + i] - tcp_dh[i]) < 1e-6, "axis %d: %g vs %g", i,
                      W.d->site_xpos[3 * tcp + i], tcp_dh[i]);
        for (int i = 0; i < 9; i++)
            CHECK(fabs(W.d->site_xmat[9 * tcp + i] - f.r[i]) < 1e-6);
    }
    for (int j = 0; j < 6; j++)
        W.d->qpos[W.qadr[j]] = home[j];
    memset(W.d->qvel, 0, sizeof(mjtNum) * (size_t)W.m->nv);
    mj_forward(W.m, W.d);
}

static void drives_hold_against_gravity_within_torque_limits(void)
{
    double q[6] = {0.2, -1.0, 1.2, -1.5, -1.57, 0.3};
    double qd[6] = {0};
    for (int k = 0; k < 3000; k++) { /* 3 s */
        double a = fmin(1.0, k / 1500.0), t[6];
        for (int j = 0; j < 6; j++)
            t[j] = home[j] + a * (q[j] - home[j]);
        sim_world_step(&W, t, qd, 0.08);
        for (int j = 0; j < 6; j++)
            CHECK(fabs(sim_world_torque(&W, j)) <= robot_ur5e_torque_max[j] + 1e-9);
    }
    double now[6], v[6];
    sim_world_joints(&W, now, v);
    for (int j = 0; j < 6; j++)
        CHECK_MSG(fabs(now[j] - q[j]) < 2e-3, "joint %d off by %g rad", j, now[j] - q[j]);
    CHECK(fabs(sim_world_gripper_width(&W) - 0.08) < 2e-3);
}

static void move_to(const double q_to[6], double width);

/* Each drive in turn fed a step of 1.5 rad with a 10 rad/s velocity command
 * (a controller gone wrong): no joint moves faster than its rated speed. */
static void an_over_fast_command_is_held_to_the_rated_speed(void)
{
    double q0[6], v[6], q[6], qd[6];
    move_to(home, 0.08);
    double worst = 0;
    int wj = 0;
    for (int c = 0; c < 12; c++) {
        int dir = c % 2 ? -1 : 1;
        sim_world_joints(&W, q, v);
        memset(qd, 0, sizeof qd);
        q[c / 2] += dir * 1.5;
        qd[c / 2] = dir * 10.0;
        for (int k = 0; k < 1500; k++) {
            sim_world_step(&W, q, qd, 0.08);
            sim_world_joints(&W, q0, v);
            for (int j = 0; j < 6; j++)
                if (fabs(v[j]) / robot_ur5e_v_max[j] > worst) {
                    worst = fabs(v[j]) / robot_ur5e_v_max[j];
                    wj = j;
                }
        }
    }
    move_to(home, 0.08);
    printf("# joint speed: at most %.4f of the rated speed (joint %d)\n", worst, wj + 1);
    CHECK_MSG(worst <= 1.0 + 1e-6, "joint %d at %.4f of its rated speed", wj + 1, worst);
    CHECK(worst > 0.9); /* the step was fast enough to reach the rating */
}

/* Gripper pointing down, TCP at (x, y, z), fingers closing along yaw. */
static int down_at(double x, double y, double z, double yaw, const double ref[6], double q[6])
{
    hdp_pose p;
    hdp_pose_identity(&p);
    double c = cos(yaw), s = sin(yaw);
    double r[9] = {c, s, 0, s, -c, 0, 0, 0, -1};
    memcpy(p.r, r, sizeof r);
    p.p[0] = x;
    p.p[1] = y;
    p.p[2] = z + HDP_GRIPPER_TCP_Z;
    /* the elbow-up solution (elbow above the shoulder) nearest ref */
    double sols[8][6], best = INFINITY;
    int n = robot_ur5e_ik_all(&p, sols);
    for (int i = 0; i < n; i++) {
        hdp_pose f[7];
        robot_ur5e_fk_frames(sols[i], f);
        double d = 0;
        for (int j = 0; j < 6; j++)
            d += (sols[i][j] - ref[j]) * (sols[i][j] - ref[j]);
        if (f[2].p[2] > f[1].p[2] + 0.1 && d < best) {
            best = d;
            memcpy(q, sols[i], sizeof sols[i]);
        }
    }
    return isfinite(best);
}

static void move_to(const double q_to[6], double width)
{
    double q0[6], v[6], q[6], qd[6];
    sim_world_joints(&W, q0, v);
    robot_traj t;
    robot_traj_init(&t);
    if (robot_traj_append(&t, q0, q_to, 0.5) != ROBOT_OK)
        return;
    int steps = (int)(t.duration / SIM_TIMESTEP_S) + 300;
    for (int k = 0; k < steps; k++) {
        robot_traj_eval(&t, k * SIM_TIMESTEP_S, q, qd);
        sim_world_step(&W, q, qd, width);
    }
}


static void grasp_lift_and_release(void)
{
    int i = sim_world_find(&W, "rubiks_cube");
    CHECK(i >= 0);
    sim_world_place(&W, i, 0.5, 0.1, 0.3);
    run_steps(&W, (double[6])ROBOT_WC_HOME_Q, 0.1, 200);
    const double *p = W.d->xpos + 3 * W.obj[i].body;
    CHECK_MSG(fabs(p[2]) < 0.005 && fabs(p[0] - 0.5) < 0.005, "settled at %g %g %g", p[0], p[1], p[2]);
    double ref[6] = {0, -PI / 2, PI / 2, -PI / 2, -PI / 2, 0}, above[6], at[6];
    double h = W.obj[i].size[2];
    double z = fmax(h / 2, 0.04); /* fingertips 1 cm above the table */
    CHECK(down_at(0.5, 0.1, z + 0.15, 0.3, ref, above));
    CHECK(down_at(0.5, 0.1, z, 0.3, above, at));
    move_to(above, 0.1);
    move_to(at, 0.1);
    CHECK(W.grasped < 0);
    run_steps(&W, at, 0.0, 800); /* the fingers close at 0.1 m/s each */
    CHECK_MSG(W.grasped == i, "grasped %d (width %.3f, touching %#x)", W.grasped, sim_world_gripper_width(&W),
              W.finger_touch);
    CHECK(fabs(sim_world_gripper_width(&W) - W.obj[i].size[0]) < 0.01);
    move_to(above, 0.0);
    CHECK_MSG(p[2] > 0.12, "lifted to %g", p[2]);
    run_steps(&W, above, 0.1, 800);
    CHECK(W.grasped < 0);
    CHECK_MSG(p[2] < 0.01, "dropped to %g", p[2]);
    sim_world_park(&W, i);
}

/* MuJoCo 2.2 answers a bad state by resetting the whole world to the
 * model's start (every object teleported); the sim undoes that step. */
static void a_blown_up_step_is_undone_not_reset(void)
{
    int a = sim_world_find(&W, "rubiks_cube"), b = sim_world_find(&W, "wood_toy");
    CHECK(a >= 0 && b >= 0);
    sim_world_place(&W, a, 0.5, 0.1, 0.3);
    sim_world_place(&W, b, 0.4, -0.1, 0.0);
    run_steps(&W, (double[6])ROBOT_WC_HOME_Q, 0.1, 300);
    double pa[3], pb[3], q[6], qd[6], t = W.d->time;
    memcpy(pa, W.d->xpos + 3 * W.obj[a].body, sizeof pa);
    memcpy(pb, W.d->xpos + 3 * W.obj[b].body, sizeof pb);
    sim_world_joints(&W, q, qd);
    int before = W.recoveries, warned = mujoco_warnings;
    W.d->qvel[W.obj[b].dofadr + 1] = NAN; /* what a blown-up contact leaves */
    run_steps(&W, (double[6])ROBOT_WC_HOME_Q, 0.1, 1);
    CHECK_MSG(W.recoveries == before + 1 && W.bad_object == b, "recoveries %d, object %d", W.recoveries,
              W.bad_object);
    CHECK(mujoco_warnings == warned + 1); /* MuJoCo did reset, and said so */
    CHECK_MSG(fabs(W.d->time - t) < 1e-9, "time %g, was %g", W.d->time, t);
    double q2[6];
    sim_world_joints(&W, q2, qd);
    for (int j = 0; j < 6; j++)
        CHECK_MSG(fabs(q2[j] - q[j]) < 1e-6, "joint %d at %g, was %g", j, q2[j], q[j]);
    run_steps(&W, (double[6])ROBOT_WC_HOME_Q, 0.1, 300); /* the lifted object settles again */
    const double *na = W.d->xpos + 3 * W.obj[a].body, *nb = W.d->xpos + 3 * W.obj[b].body;
    for (int k = 0; k < 3; k++)
        CHECK_MSG(fabs(na[k] - pa[k]) < 0.002 && fabs(nb[k] - pb[k]) < 0.002, "axis %d: %g %g, were %g %g", k,
                  na[k], nb[k], pa[k], pb[k]);
    CHECK(W.recoveries == before + 1);
    sim_world_park(&W, a);
    sim_world_park(&W, b);
}

/* The controller's frames, sealed with FV fv (microseconds after now). */
static struct canfd_frame cmd(uint8_t node, uint64_t fv, double pos, uint8_t flags)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = ROBOT_CAN_COMMAND;
    m.node = node;
    m.fv = robot_can_now_us() + fv;
    m.position = pos;
    m.flags = flags;
    struct canfd_frame f;
    const robot_can_keys keys = test_can_keys();
    robot_can_encode(&m, &keys.master, &f);
    return f;
}

static struct canfd_frame sync_frame(uint64_t fv)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = ROBOT_CAN_SYNC;
    m.fv = robot_can_now_us() + fv;
    struct canfd_frame f;
    const robot_can_keys keys = test_can_keys();
    robot_can_encode(&m, &keys.master, &f);
    return f;
}

static void drives_latch_on_sync_and_hold_on_watchdog(void)
{
    sim_drives dr;
    double pos[7] = {0.1, -1.0, 1.0, -1.0, -1.5, 0.0, 0.05};
    const robot_can_keys keys = test_can_keys();
    sim_drives_init(&dr, &keys, pos);
    int64_t t = 1000000000;
    uint64_t cycle = 0; /* the FVs' offset, microseconds */
    for (int k = 0; k < 10; k++, t += 2000000) { /* controller alive at 500 Hz */
        cycle++;
        for (uint8_t n = 1; n <= 7; n++) {
            struct canfd_frame f = cmd(n, cycle, n == 7 ? 0.02 : 0.5, ROBOT_CAN_CTL_ENABLE);
            CHECK(sim_drives_on_frame(&dr, &f, t) == 0);
            CHECK(k > 0 || dr.q[n - 1] == pos[n - 1]); /* not before the first SYNC */
        }
        struct canfd_frame s = sync_frame(cycle);
        CHECK(sim_drives_on_frame(&dr, &s, t) == 1);
        CHECK(dr.q[0] == 0.5 && dr.q[6] == 0.02 && dr.enabled[0]);
        sim_drives_watchdog(&dr, pos, t);
        CHECK(!sim_drives_any_fault(&dr));
    }
    /* Silence: nothing for up to the watchdog time, then a hold at the measured position. */
    double measured[7] = {0.45, -0.9, 0.9, -1.1, -1.4, 0.1, 0.03};
    sim_drives_watchdog(&dr, measured, t + SIM_WATCHDOG_NS - 2000000);
    CHECK(!sim_drives_any_fault(&dr));
    sim_drives_watchdog(&dr, measured, t + SIM_WATCHDOG_NS + 1000000);
    CHECK(sim_drives_any_fault(&dr) && dr.watchdog_faults == 7);
    for (int n = 0; n < 7; n++)
        CHECK(dr.q[n] == measured[n] && dr.v[n] == 0);
    struct canfd_frame out[8];
    CHECK(sim_drives_emcy_frames(&dr, out) == 7);
    robot_can_msg m;
    CHECK(robot_can_decode(&out[2], &m) == ROBOT_CAN_OK && m.kind == ROBOT_CAN_EMCY && m.emcy == ROBOT_CAN_EMCY_HEARTBEAT);
    CHECK(sim_drives_emcy_frames(&dr, out) == 0); /* once per fault */
    CHECK(sim_drives_state_frames(&dr, measured, pos, 0, out) == 7);
    CHECK(robot_can_decode(&out[0], &m) == ROBOT_CAN_OK && (m.flags & ROBOT_CAN_ST_FAULT));
    /* A restarted controller: its FV, the clock, above the last one; without fault reset nothing moves. */
    t += SIM_WATCHDOG_NS * 3;
    struct canfd_frame f = cmd(1, 100, 0.7, ROBOT_CAN_CTL_ENABLE), s = sync_frame(101);
    sim_drives_on_frame(&dr, &f, t);
    sim_drives_on_frame(&dr, &s, t);
    CHECK(dr.q[0] == measured[0] && dr.fault[0]);
    for (uint8_t n = 1; n <= 7; n++) {
        f = cmd(n, 200, n == 7 ? 0.03 : measured[n - 1], ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET);
        sim_drives_on_frame(&dr, &f, t);
    }
    s = sync_frame(201);
    CHECK(sim_drives_on_frame(&dr, &s, t) == 1);
    CHECK(!sim_drives_any_fault(&dr) && dr.enabled[0] && dr.q[0] == measured[0]);
    CHECK(sim_drives_state_frames(&dr, measured, pos, 0, out) == 7);
    CHECK(robot_can_decode(&out[0], &m) == ROBOT_CAN_OK && !(m.flags & ROBOT_CAN_ST_FAULT));
}

static void camera_sees_the_object_on_the_table(void)
{
    sim_camera cam;
    CHECK(sim_camera_init(&cam, 320, 240) == 0 && sim_camera_bind(&cam, W.m) == 0);
    int i = sim_world_find(&W, "yogurt_bottle");
    CHECK(i >= 0);
    for (int j = 0; j < 6; j++) /* the arm out of the way */
        W.d->qpos[W.qadr[j]] = home[j];
    mj_forward(W.m, W.d);
    sim_camera_render(&cam, W.m, W.d, 1);
    size_t above_empty = 0, table = 0;
    for (size_t k = 0; k < cam.n; k++) {
        const float *p = cam.xyz + 3 * k;
        int in_roi = p[0] > 0.4 && p[0] < 0.6 && p[1] > -0.1 && p[1] < 0.1;
        above_empty += in_roi && p[2] > 0.01;
        table += in_roi && fabs(p[2]) < 0.01;
    }
    CHECK_MSG(above_empty == 0 && table > 500, "empty table: %zu above, %zu on", above_empty, table);
    sim_world_place(&W, i, 0.5, 0.0, 0.0);
    sim_camera_render(&cam, W.m, W.d, 2);
    size_t on = 0, off = 0;
    double r = W.obj[i].size[0] / 2, h = W.obj[i].size[2];
    for (size_t k = 0; k < cam.n; k++) {
        const float *p = cam.xyz + 3 * k;
        if (p[2] < 0.01 || p[0] < 0.4 || p[0] > 0.6 || fabs(p[1]) > 0.1)
            continue;
        double rho = hypot(p[0] - 0.5, p[1]);
        if (rho <= r + 0.01 && p[2] <= h + 0.01)
            on++;
        else
            off++;
    }
    CHECK_MSG(on > 100 && off < on / 50, "%zu points on the bottle, %zu elsewhere", on, off);
    char scene[64], depth[64];
    snprintf(scene, sizeof scene, "/tmp/test_sim_%d_scene.png", (int)getpid());
    snprintf(depth, sizeof depth, "/tmp/test_sim_%d_depth.png", (int)getpid());
    CHECK(sim_camera_write_png(&cam, W.m, scene, depth) == 0);
    FILE *f = fopen(scene, "rb");
    unsigned char sig[8] = {0};
    CHECK(f && fread(sig, 1, 8, f) == 8 && sig[1] == 'P' && sig[2] == 'N' && sig[3] == 'G');
    fclose(f);
    unlink(scene);
    unlink(depth);
    sim_world_park(&W, i);
    sim_camera_free(&cam);
}

/* The returns of c's last render inside its box (set since), in order. */
static size_t kept_to_box(const sim_camera *c, float *out)
{
    size_t n = 0;
    for (size_t k = 0; k < c->n; k++) {
        const float *p = c->xyz + 3 * k;
        int in = 1;
        for (int i = 0; i < 3; i++)
            in &= p[i] >= c->roi_lo[i] && p[i] <= c->roi_hi[i];
        if (in)
            memcpy(out + 3 * n++, p, 3 * sizeof *p);
    }
    return n;
}

/* Pixels with a measured depth. */
static size_t pixels_measured(const sim_camera *c)
{
    size_t n = 0;
    for (size_t k = 0; k < (size_t)c->cam.width_px * c->cam.height_px; k++)
        n += c->depth[k] > 0;
    return n;
}

/* A render in the work cell's box returns what a full render does inside the
 * box, bit for bit, from both of the work cell's cameras, and measures fewer
 * pixels; a picture's render (render_all) measures every pixel and returns
 * the same; a bad box is refused and the region kept. */
static void a_box_render_returns_the_full_render_kept_to_the_box(void)
{
    static float want[640 * 480 * 3];
    const double eyes[2][3] = {{ROBOT_WC_CAM_X, ROBOT_WC_CAM_Y, ROBOT_WC_CAM_Z},
                               {ROBOT_WC_CAM2_X, ROBOT_WC_CAM2_Y, ROBOT_WC_CAM2_Z}};
    const double looks[2][3] = {{ROBOT_WC_CAM_LOOK_X, ROBOT_WC_CAM_LOOK_Y, ROBOT_WC_CAM_LOOK_Z},
                                {ROBOT_WC_CAM2_LOOK_X, ROBOT_WC_CAM2_LOOK_Y, ROBOT_WC_CAM2_LOOK_Z}};
    const char *names[3] = {"yogurt_bottle", "rubiks_cube", "plastic_cup"};
    for (int k = 0; k < 3; k++) { /* one near the box's far edge */
        int i = sim_world_find(&W, names[k]);
        if (i >= 0)
            sim_world_place(&W, i, k == 2 ? ROBOT_WC_ROI_XMIN + 0.03 : 0.5, -0.15 + 0.15 * k, 0.3 * k);
    }
    for (int c = 0; c < 2; c++) {
        sim_camera cam;
        CHECK(sim_camera_init_at(&cam, 640, 480, eyes[c], looks[c]) == 0 && sim_camera_bind(&cam, W.m) == 0);
        sim_camera_render(&cam, W.m, W.d, 7);
        size_t full_measured = pixels_measured(&cam);
        CHECK(sim_camera_set_workcell_roi(&cam) == 0);
        size_t n_want = kept_to_box(&cam, want);
        sim_camera_render(&cam, W.m, W.d, 7);
        CHECK_MSG(n_want > 10000 && cam.n == n_want && !memcmp(cam.xyz, want, 3 * n_want * sizeof *want),
                  "camera %d: %zu returns in the box, %zu from the full render", c, cam.n, n_want);
        CHECK_MSG(pixels_measured(&cam) < full_measured * 9 / 10, "camera %d: %zu of %zu pixels measured", c,
                  pixels_measured(&cam), full_measured);
        cam.render_all = 1;
        sim_camera_render(&cam, W.m, W.d, 7);
        CHECK(pixels_measured(&cam) == full_measured && cam.n == n_want && !memcmp(cam.xyz, want, 3 * n_want * sizeof *want));
        const double lo[3] = {0, 0, 0}, bad[3] = {1, NAN, 1}, flat[3] = {1, 0, 1};
        CHECK(sim_camera_set_roi(&cam, lo, bad) == -1 && sim_camera_set_roi(&cam, lo, flat) == -1);
        cam.render_all = 0;
        sim_camera_render(&cam, W.m, W.d, 7);
        CHECK(cam.n == n_want && !memcmp(cam.xyz, want, 3 * n_want * sizeof *want));
        sim_camera_free(&cam);
    }
    for (int k = 0; k < 3; k++) {
        int i = sim_world_find(&W, names[k]);
        if (i >= 0)
            sim_world_park(&W, i);
    }
}

/* The hits a render keeps from the one before (reuse_hits) are those a
 * fresh cast finds, bit for bit, while the arm sweeps through the view and
 * an object is moved; a frame with nothing moved casts only the pixels the
 * moving geoms could cover. */
static void kept_hits_are_the_hits_of_a_fresh_cast(void)
{
    sim_camera keep, fresh;
    CHECK(sim_camera_init(&keep, 640, 480) == 0 && sim_camera_bind(&keep, W.m) == 0 &&
          sim_camera_set_workcell_roi(&keep) == 0);
    CHECK(sim_camera_init(&fresh, 640, 480) == 0 && sim_camera_bind(&fresh, W.m) == 0 &&
          sim_camera_set_workcell_roi(&fresh) == 0);
    fresh.reuse_hits = 0;
    int cup = sim_world_find(&W, "plastic_cup");
    CHECK(cup >= 0);
    sim_world_place(&W, cup, 0.5, 0.1, 0.0);
    const double reach[6] = {0.0, -1.2, 1.6, -1.9, -1.57, 0.0}; /* the tool over the table */
    size_t px = 640 * 480, kept_cast = 0, fresh_cast = 0;
    for (int f = 0; f <= 8; f++) {
        for (int j = 0; j < 6; j++)
            W.d->qpos[W.qadr[j]] = home[j] + (reach[j] - home[j]) * (f < 8 ? f : 7) / 7.0;
        mj_forward(W.m, W.d);
        if (f == 5)
            sim_world_place(&W, cup, 0.62, -0.12, 1.0);
        sim_camera_render(&keep, W.m, W.d, (uint64_t)f + 1);
        sim_camera_render(&fresh, W.m, W.d, (uint64_t)f + 1);
        CHECK_MSG(!memcmp(keep.hit_dist, fresh.hit_dist, px * sizeof *keep.hit_dist) &&
                      !memcmp(keep.hit_geom, fresh.hit_geom, px * sizeof *keep.hit_geom) &&
                      !memcmp(keep.hit_normal, fresh.hit_normal, 3 * px * sizeof *keep.hit_normal),
                  "frame %d: the kept hits differ", f);
        CHECK(keep.n == fresh.n && !memcmp(keep.xyz, fresh.xyz, 3 * keep.n * sizeof *keep.xyz));
        kept_cast = keep.cast_n;
        fresh_cast = fresh.cast_n;
    }
    /* frame 8 moved nothing: only the moving geoms' pixels were cast */
    CHECK_MSG(fresh_cast == px && kept_cast < px / 2, "%zu of %zu rays cast in a still frame", kept_cast, px);
    for (int j = 0; j < 6; j++)
        W.d->qpos[W.qadr[j]] = home[j];
    mj_forward(W.m, W.d);
    sim_world_park(&W, cup);
    sim_camera_free(&keep);
    sim_camera_free(&fresh);
}

/* Embree (the camera's default, 2 threads) and the reference it replaced
 * (mj_ray + the meshes' BVH) see the same: objects, the arm in view, the bin. */
static void embree_and_reference_casts_agree(void)
{
    static sim_camera a, b;
    CHECK(sim_camera_init(&a, 320, 240) == 0 && sim_camera_bind(&a, W.m) == 0);
    CHECK(sim_camera_init(&b, 320, 240) == 0 && sim_camera_bind(&b, W.m) == 0);
    b.cast = SIM_CAST_REFERENCE;
    b.threads = 1;
    for (int i = 0; i < W.nobj; i++)
        sim_world_place(&W, i, 0.42 + 0.13 * (i % 3), -0.24 + 0.06 * i, 0.7 * i);
    const double reach[6] = {0.3, -1.2, 1.4, -1.8, -1.57, 0}; /* the arm over the table */
    for (int j = 0; j < 6; j++)
        W.d->qpos[W.qadr[j]] = reach[j];
    mj_forward(W.m, W.d);
    sim_camera_render(&a, W.m, W.d, 3);
    sim_camera_render(&b, W.m, W.d, 3);
    size_t n = 320 * 240, same = 0, both[64] = {0}, ref_px[64] = {0};
    for (size_t k = 0; k < n; k++) {
        /* the same hit within 0.1 mm; the geom may differ where two faces
         * coincide (the bin's floor on the table top) */
        int ok = (a.hit_geom[k] >= 0) == (b.hit_geom[k] >= 0) && fabsf(a.hit_dist[k] - b.hit_dist[k]) < 1e-4f;
        same += ok;
        if (b.hit_geom[k] >= 0 && b.hit_geom[k] < 64) {
            ref_px[b.hit_geom[k]]++;
            both[b.hit_geom[k]] += ok;
        }
    }
    CHECK_MSG(same * 1000 >= n * 995, "%zu of %zu pixels agree", same, n);
    size_t geoms = 0;
    for (int g = 0; g < 64; g++) {
        CHECK_MSG(both[g] * 100 >= ref_px[g] * 95, "geom %d: %zu of %zu pixels agree", g, both[g], ref_px[g]);
        geoms += ref_px[g] > 0;
    }
    CHECK_MSG(geoms >= (size_t)W.nobj + 3, "%zu geoms seen", geoms);
    CHECK_MSG(a.n > n / 2 && (a.n > b.n ? a.n - b.n : b.n - a.n) * 1000 < b.n, "%zu vs %zu returns", a.n, b.n);
    for (int i = 0; i < W.nobj; i++)
        sim_world_park(&W, i);
    sim_camera_free(&a);
    sim_camera_free(&b);
}

int main(int argc, char **argv)
{
    const char *inventory = argc > 1 ? argv[1] : "build/sim/meshes/inventory.tsv";
    mju_user_warning = count_warning;
    char err[512] = "";
    if (sim_read_inventory(inventory, inv, SIM_MAX_OBJECTS, &ninv, err, sizeof err) != 0 ||
        sim_world_load(&W, inv, ninv, home, err, sizeof err) != 0) {
        printf("FAIL sim_world_loads: %s\n", err);
        return 1;
    }
    printf("PASS sim_world_loads\n");
    RUN(mjcf_matches_dh_kinematics);
    RUN(drives_hold_against_gravity_within_torque_limits);
    RUN(grasp_lift_and_release);
    RUN(an_over_fast_command_is_held_to_the_rated_speed);
    RUN(a_blown_up_step_is_undone_not_reset);
    RUN(drives_latch_on_sync_and_hold_on_watchdog);
    RUN(camera_sees_the_object_on_the_table);
    RUN(embree_and_reference_casts_agree);
    RUN(a_box_render_returns_the_full_render_kept_to_the_box);
    RUN(kept_hits_are_the_hits_of_a_fresh_cast);
    sim_world_free(&W);
    CHECK_EXIT();
}
