/* UR5e kinematics and trajectories. */
#include "robot/ur5e.h"
#include "check.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

static double urand(unsigned *s, double lo, double hi)
{
    *s ^= *s << 13; /* xorshift32 */
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return lo + (hi - lo) * (*s / 4294967295.0);
}

static double pose_err(const hdp_pose *a, const hdp_pose *b)
{
    double e = 0;
    for (int i = 0; i < 9; i++)
        e = fmax(e, fabs(a->r[i] - b->r[i]));
    for (int i = 0; i < 3; i++)
        e = fmax(e, fabs(a->p[i] - b->p[i]));
    return e;
}

static void zero_pose_matches_dh_table(void)
{
    /* At q = 0 the arm is stretched along -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5. */
    double q[6] = {0};
    hdp_pose f;
    robot_ur5e_fk(q, &f);
    CHECK(fabs(f.p[0] - (-0.425 - 0.3922)) < 1e-12);
    CHECK(fabs(f.p[1] - (-(0.1333 + 0.0996))) < 1e-12);
    CHECK(fabs(f.p[2] - (0.1625 - 0.0997)) < 1e-12);
}

static void forward_of_inverse_is_the_pose(void)
{
    unsigned seed = 12345;
    int poses = 0;
    for (int k = 0; k < 5000; k++) {
        double q[6];
        for (int j = 0; j < 6; j++)
            q[j] = urand(&seed, -PI, PI);
        hdp_pose target, back;
        robot_ur5e_fk(q, &target);
        double sols[8][6];
        int n = robot_ur5e_ik_all(&target, sols);
        if (fabs(sin(q[4])) < 1e-3)
            continue; /* wrist singularity: q6 is not defined */
        CHECK_MSG(n >= 1, "no solution for a reachable pose, sample %d", k);
        for (int i = 0; i < n; i++) {
            robot_ur5e_fk(sols[i], &back);
            CHECK_MSG(pose_err(&back, &target) < 1e-7, "sample %d solution %d", k, i);
        }
        double ref[6] = {0}, qs[6];
        CHECK(robot_ur5e_ik(&target, ref, qs) == ROBOT_OK);
        robot_ur5e_fk(qs, &back);
        CHECK(pose_err(&back, &target) < 1e-7);
        poses++;
    }
    CHECK(poses > 4900);
}

static void generic_pose_has_eight_solutions_including_the_source(void)
{
    double q[6] = {0.3, -1.2, 1.4, -1.1, -1.4, 0.5};
    hdp_pose t;
    robot_ur5e_fk(q, &t);
    double sols[8][6];
    CHECK(robot_ur5e_ik_all(&t, sols) == 8);
    double out[6];
    CHECK(robot_ur5e_ik(&t, q, out) == ROBOT_OK);
    for (int j = 0; j < 6; j++)
        CHECK_MSG(fabs(out[j] - q[j]) < 1e-7, "joint %d: %g vs %g", j, out[j], q[j]);
}

static void unreachable_pose_is_reported(void)
{
    double q[6] = {0.3, -1.2, 1.4, -1.1, -1.4, 0.5}, out[6];
    hdp_pose t;
    robot_ur5e_fk(q, &t);
    t.p[0] = 1.2; /* beyond a2 + a3 + wrist */
    t.p[1] = 0.6;
    double sols[8][6];
    CHECK(robot_ur5e_ik_all(&t, sols) == 0);
    CHECK(robot_ur5e_ik(&t, q, out) == ROBOT_ERR_UNREACHABLE);
    t.p[0] = 0.0; /* inside the shoulder's cylinder of radius d4 */
    t.p[1] = 0.02;
    t.r[2] = t.r[5] = 0;
    CHECK(robot_ur5e_ik(&t, q, out) == ROBOT_ERR_UNREACHABLE);
}

static void trajectory_respects_limits(void)
{
    unsigned seed = 7;
    for (int k = 0; k < 50; k++) {
        robot_traj tr;
        robot_traj_init(&tr);
        double a[6], b[6], c[6];
        for (int j = 0; j < 6; j++) {
            a[j] = urand(&seed, -0.9, 0.9) * robot_ur5e_q_max[j];
            b[j] = urand(&seed, -0.9, 0.9) * robot_ur5e_q_max[j];
            c[j] = b[j] + (j == k % 6 ? 1e-3 : 0); /* a tiny move: triangle profile */
        }
        double scale = urand(&seed, 0.2, 1.0);
        CHECK(robot_traj_append(&tr, a, b, scale) == ROBOT_OK);
        CHECK(robot_traj_append(&tr, b, c, scale) == ROBOT_OK);
        const double dt = 1e-4;
        double q[6], qd[6], prev_qd[6], prev_q[6];
        robot_traj_eval(&tr, 0, prev_q, prev_qd);
        for (int j = 0; j < 6; j++)
            CHECK(fabs(prev_q[j] - a[j]) < 1e-12 && prev_qd[j] == 0);
        for (double t = dt; t <= tr.duration + 10 * dt; t += dt) {
            robot_traj_eval(&tr, t, q, qd);
            CHECK(robot_ur5e_in_range(q));
            for (int j = 0; j < 6; j++) {
                double v = (q[j] - prev_q[j]) / dt, acc = (qd[j] - prev_qd[j]) / dt;
                CHECK_MSG(fabs(qd[j]) <= scale * robot_ur5e_v_max[j] * (1 + 1e-9), "v %g", qd[j]);
                CHECK_MSG(fabs(v) <= scale * robot_ur5e_v_max[j] * (1 + 1e-6), "dq/dt %g", v);
                CHECK_MSG(fabs(acc) <= scale * robot_ur5e_a_max[j] * (1 + 1e-6) + 1e-9, "a %g", acc);
            }
            memcpy(prev_q, q, sizeof q);
            memcpy(prev_qd, qd, sizeof qd);
        }
        for (int j = 0; j < 6; j++)
            CHECK(fabs(q[j] - c[j]) < 1e-12 && qd[j] == 0);
    }
}

static void trajectory_is_time_optimal_for_the_slowest_joint(void)
{
    /* One joint moving 2 rad at pi rad/s, 8 rad/s^2: t = 2/v + v/a. */
    double a[6] = {0}, b[6] = {0};
    b[0] = 2.0;
    robot_traj tr;
    robot_traj_init(&tr);
    CHECK(robot_traj_append(&tr, a, b, 1.0) == ROBOT_OK);
    double expect = 2.0 / robot_ur5e_v_max[0] + robot_ur5e_v_max[0] / robot_ur5e_a_max[0];
    CHECK_MSG(fabs(tr.duration - expect) < 1e-9, "%g vs %g", tr.duration, expect);
}

static void trajectory_rejects_targets_out_of_range(void)
{
    double a[6] = {0}, b[6] = {0};
    b[2] = 3.5; /* elbow range is +-pi */
    robot_traj tr;
    robot_traj_init(&tr);
    CHECK(robot_traj_append(&tr, a, b, 1.0) == ROBOT_ERR_JOINT_LIMIT);
    b[2] = NAN;
    CHECK(robot_traj_append(&tr, a, b, 1.0) == ROBOT_ERR_JOINT_LIMIT);
    b[2] = 0;
    CHECK(robot_traj_append(&tr, a, b, 1.5) == ROBOT_ERR_RANGE);
    for (int i = 0; i < HDP_TRAJ_MAX_SEGMENTS; i++)
        CHECK(robot_traj_append(&tr, a, b, 1.0) == ROBOT_OK);
    CHECK(robot_traj_append(&tr, a, b, 1.0) == ROBOT_ERR_FULL);
}

int main(void)
{
    RUN(zero_pose_matches_dh_table);
    RUN(forward_of_inverse_is_the_pose);
    RUN(generic_pose_has_eight_solutions_including_the_source);
    RUN(unreachable_pose_is_reported);
    RUN(trajectory_respects_limits);
    RUN(trajectory_is_time_optimal_for_the_slowest_joint);
    RUN(trajectory_rejects_targets_out_of_range);
    CHECK_EXIT();
}
