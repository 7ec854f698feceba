/*
 * UR5e arm: parameters, forward and analytic inverse kinematics, and joint
 * trajectories within the arm's limits. Lengths in metres, angles in radians,
 * time in seconds. Nothing here allocates, prints or exits.
 *
 * Kinematics follow the public standard-DH table of the UR5e:
 *   i   d_i      a_i      alpha_i
 *   1   0.1625   0        +pi/2
 *   2   0       -0.425    0
 *   3   0       -0.3922   0
 *   4   0.1333   0        +pi/2
 *   5   0.0997   0        -pi/2
 *   6   0.0996   0        0
 * with T_{i-1,i} = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); the pose returned is the
 * flange (tool0) in the arm's base frame.
 */
#ifndef ROBOT_UR5E_H
#define ROBOT_UR5E_H

#include <stdint.h>

#include "robot/status.h" /* robot_status */

#ifdef __cplusplus
extern "C" {
#endif

#define ROBOT_UR5E_DOF 6

extern const double robot_ur5e_d[ROBOT_UR5E_DOF];        /* metres */
extern const double robot_ur5e_a[ROBOT_UR5E_DOF];        /* metres */
extern const double robot_ur5e_alpha[ROBOT_UR5E_DOF];    /* radians */
extern const double robot_ur5e_mass[ROBOT_UR5E_DOF];     /* kg, links 1..6 */
extern const double robot_ur5e_q_max[ROBOT_UR5E_DOF];    /* radians, |q| range (elbow pi, others 2 pi) */
extern const double robot_ur5e_v_max[ROBOT_UR5E_DOF];    /* rad/s (180 deg/s) */
extern const double robot_ur5e_a_max[ROBOT_UR5E_DOF];    /* rad/s^2 (this project's planning limit) */
extern const double robot_ur5e_torque_max[ROBOT_UR5E_DOF]; /* N m */

/* Link i (1..6) is, for collision and in the MJCF, a capsule from the origin of
 * DH frame i-1 to the origin of frame i, of this radius (metres). */
extern const double robot_ur5e_link_radius[ROBOT_UR5E_DOF];

/* Parallel gripper on the flange (flange frame: z out of the flange, fingers
 * close along x). All metres. */
#define HDP_GRIPPER_OPEN_MAX    0.11  /* finger opening, inner faces */
#define HDP_GRIPPER_TCP_Z       0.12  /* grasp centre: between the fingers, from the flange */
#define HDP_GRIPPER_PALM_HX     0.045 /* palm box half sizes; centred at z = PALM_HZ */
#define HDP_GRIPPER_PALM_HY     0.03
#define HDP_GRIPPER_PALM_HZ     0.025
#define HDP_GRIPPER_FINGER_HX   0.008 /* finger box half sizes; centred at x = +-(w/2 + HX), */
#define HDP_GRIPPER_FINGER_HY   0.015 /* z = 2 PALM_HZ + FINGER_HZ */
#define HDP_GRIPPER_FINGER_HZ   0.05

/* A rigid transform: rotation r (row-major 3x3) and translation p (metres). */
typedef struct hdp_pose {
    double r[9];
    double p[3];
} hdp_pose;

void hdp_pose_identity(hdp_pose *t);
void hdp_pose_mul(const hdp_pose *a, const hdp_pose *b, hdp_pose *out);   /* out = a * b */
void hdp_pose_inverse(const hdp_pose *a, hdp_pose *out);
void hdp_pose_apply(const hdp_pose *t, const double v[3], double out[3]); /* t * v */

/* Flange pose for joint positions q. */
void robot_ur5e_fk(const double q[ROBOT_UR5E_DOF], hdp_pose *flange);
/* frames[0] = base, frames[i] = DH frame i (frames[6] = flange). */
void robot_ur5e_fk_frames(const double q[ROBOT_UR5E_DOF], hdp_pose frames[ROBOT_UR5E_DOF + 1]);

/* Every analytic solution (up to 8) whose forward kinematics reproduce the pose
 * within 1e-7 m / 1e-7 rad; angles in (-pi, pi]. Returns the count (0 = unreachable). */
int robot_ur5e_ik_all(const hdp_pose *flange, double sols[8][ROBOT_UR5E_DOF]);

/* The angle a + 2 pi k nearest ref within |q| <= q_max (a itself if none is); radians. */
double robot_ur5e_nearest_turn(double a, double ref, double q_max);
/* The solution nearest q_ref (each angle shifted by 2 pi when that is nearer and
 * within range). ROBOT_ERR_UNREACHABLE when none exists. */
robot_status robot_ur5e_ik(const hdp_pose *flange, const double q_ref[ROBOT_UR5E_DOF],
                          double q_out[ROBOT_UR5E_DOF]);
int robot_ur5e_in_range(const double q[ROBOT_UR5E_DOF]);

/* ---- joint trajectories: rest-to-rest trapezoidal segments, all joints in step ---- */
#define HDP_TRAJ_MAX_SEGMENTS 16

typedef struct robot_traj_segment {
    double q0[ROBOT_UR5E_DOF]; /* radians, start */
    double dq[ROBOT_UR5E_DOF]; /* radians, end - start */
    double t_acc;            /* seconds of acceleration (= deceleration) */
    double duration;         /* seconds */
    double s_vel;            /* peak of ds/dt, 1/s, s in [0,1] */
    double s_acc;            /* d2s/dt2 while accelerating, 1/s^2 */
} robot_traj_segment;

typedef struct robot_traj {
    robot_traj_segment seg[HDP_TRAJ_MAX_SEGMENTS];
    int count;
    double duration; /* seconds, all segments */
} robot_traj;

/* speed_scale in (0, 1] scales the velocity and acceleration limits. */
void robot_traj_init(robot_traj *t);
robot_status robot_traj_append(robot_traj *t, const double q_from[ROBOT_UR5E_DOF],
                              const double q_to[ROBOT_UR5E_DOF], double speed_scale);
/* Position and velocity at time t_s (clamped to [0, duration]). */
void robot_traj_eval(const robot_traj *t, double t_s, double q[ROBOT_UR5E_DOF], double qd[ROBOT_UR5E_DOF]);

#ifdef __cplusplus
}
#endif
#endif
