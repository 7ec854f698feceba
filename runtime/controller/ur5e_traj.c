/* Rest-to-rest trapezoidal joint trajectories: every joint follows the same
 * normalised profile s(t) in [0, 1], scaled so no joint exceeds its speed or
 * acceleration limit. */
#include "robot/ur5e.h"

#include <math.h>
#include <string.h>

void robot_traj_init(robot_traj *t)
{
    memset(t, 0, sizeof *t);
}

/* Trapezoid for unit distance with peak speed v and acceleration a. */
static void unit_profile(double v, double a, robot_traj_segment *s)
{
    double t_acc = v / a;
    if (v * t_acc >= 1.0) { /* triangle: never reaches v */
        t_acc = sqrt(1.0 / a);
        v = a * t_acc;
    }
    s->t_acc = t_acc;
    s->s_vel = v;
    s->s_acc = a;
    s->duration = 2 * t_acc + (1.0 - v * t_acc) / v;
}

robot_status robot_traj_append(robot_traj *t, const double q_from[ROBOT_UR5E_DOF],
                              const double q_to[ROBOT_UR5E_DOF], double speed_scale)
{
    if (!t || !q_from || !q_to)
        return ROBOT_ERR_NULL;
    if (!(speed_scale > 0 && speed_scale <= 1))
        return ROBOT_ERR_RANGE;
    if (!robot_ur5e_in_range(q_from) || !robot_ur5e_in_range(q_to))
        return ROBOT_ERR_JOINT_LIMIT;
    if (t->count >= HDP_TRAJ_MAX_SEGMENTS)
        return ROBOT_ERR_FULL;
    robot_traj_segment *s = &t->seg[t->count];
    double v = INFINITY, a = INFINITY;
    for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
        s->q0[j] = q_from[j];
        s->dq[j] = q_to[j] - q_from[j];
        double d = fabs(s->dq[j]);
        if (d > 1e-12) {
            v = fmin(v, speed_scale * robot_ur5e_v_max[j] / d);
            a = fmin(a, speed_scale * robot_ur5e_a_max[j] / d);
        }
    }
    if (isinf(v)) { /* no motion */
        s->t_acc = s->duration = 0;
        s->s_vel = s->s_acc = 0;
    } else {
        unit_profile(v, a, s);
    }
    t->duration += s->duration;
    t->count++;
    return ROBOT_OK;
}

static void unit_eval(const robot_traj_segment *s, double tau, double *p, double *v)
{
    double T = s->duration, ta = s->t_acc;
    if (T <= 0) {
        *p = 1;
        *v = 0;
    } else if (tau < ta) {
        *p = 0.5 * s->s_acc * tau * tau;
        *v = s->s_acc * tau;
    } else if (tau < T - ta) {
        *p = 0.5 * s->s_acc * ta * ta + s->s_vel * (tau - ta);
        *v = s->s_vel;
    } else if (tau < T) {
        double r = T - tau;
        *p = 1.0 - 0.5 * s->s_acc * r * r;
        *v = s->s_acc * r;
    } else {
        *p = 1;
        *v = 0;
    }
}

void robot_traj_eval(const robot_traj *t, double t_s, double q[ROBOT_UR5E_DOF], double qd[ROBOT_UR5E_DOF])
{
    if (t->count == 0)
        return;
    int i = 0;
    while (i < t->count - 1 && t_s >= t->seg[i].duration) {
        t_s -= t->seg[i].duration;
        i++;
    }
    const robot_traj_segment *s = &t->seg[i];
    double p, v;
    unit_eval(s, t_s < 0 ? 0 : t_s, &p, &v);
    for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
        q[j] = s->q0[j] + p * s->dq[j];
        qd[j] = v * s->dq[j];
    }
}
