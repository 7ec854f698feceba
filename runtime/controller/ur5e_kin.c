/* UR5e forward and analytic inverse kinematics (standard DH). */
#include "robot/ur5e.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

const double robot_ur5e_d[ROBOT_UR5E_DOF] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
const double robot_ur5e_a[ROBOT_UR5E_DOF] = {0, -0.425, -0.3922, 0, 0, 0};
const double robot_ur5e_alpha[ROBOT_UR5E_DOF] = {PI / 2, 0, 0, PI / 2, -PI / 2, 0};
const double robot_ur5e_mass[ROBOT_UR5E_DOF] = {3.761, 8.058, 2.846, 1.37, 1.3, 0.365};
const double robot_ur5e_q_max[ROBOT_UR5E_DOF] = {2 * PI, 2 * PI, PI, 2 * PI, 2 * PI, 2 * PI};
const double robot_ur5e_v_max[ROBOT_UR5E_DOF] = {PI, PI, PI, PI, PI, PI};
const double robot_ur5e_a_max[ROBOT_UR5E_DOF] = {8.0, 8.0, 8.0, 8.0, 8.0, 8.0};
const double robot_ur5e_link_radius[ROBOT_UR5E_DOF] = {0.075, 0.06, 0.05, 0.045, 0.045, 0.04};
const double robot_ur5e_torque_max[ROBOT_UR5E_DOF] = {150, 150, 150, 28, 28, 28};

static const char *const rb_str[ROBOT_STATUS_COUNT] = {
    "ok", "null pointer", "pose out of reach", "joint limit", "collision",
    "argument out of range", "container full", "nothing found",
};

const char *robot_status_str(robot_status s)
{
    return (unsigned)s < ROBOT_STATUS_COUNT ? rb_str[s] : "unknown status";
}

void hdp_pose_identity(hdp_pose *t)
{
    memset(t, 0, sizeof *t);
    t->r[0] = t->r[4] = t->r[8] = 1.0;
}

void hdp_pose_mul(const hdp_pose *a, const hdp_pose *b, hdp_pose *out)
{
    hdp_pose o;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            o.r[3 * i + j] = a->r[3 * i] * b->r[j] + a->r[3 * i + 1] * b->r[3 + j] +
                             a->r[3 * i + 2] * b->r[6 + j];
        o.p[i] = a->r[3 * i] * b->p[0] + a->r[3 * i + 1] * b->p[1] + a->r[3 * i + 2] * b->p[2] + a->p[i];
    }
    *out = o;
}

void hdp_pose_inverse(const hdp_pose *a, hdp_pose *out)
{
    hdp_pose o;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            o.r[3 * i + j] = a->r[3 * j + i];
    for (int i = 0; i < 3; i++)
        o.p[i] = -(o.r[3 * i] * a->p[0] + o.r[3 * i + 1] * a->p[1] + o.r[3 * i + 2] * a->p[2]);
    *out = o;
}

void hdp_pose_apply(const hdp_pose *t, const double v[3], double out[3])
{
    double o[3];
    for (int i = 0; i < 3; i++)
        o[i] = t->r[3 * i] * v[0] + t->r[3 * i + 1] * v[1] + t->r[3 * i + 2] * v[2] + t->p[i];
    memcpy(out, o, sizeof o);
}

/* T_{i-1,i}(q) = Rz(q) Tz(d) Tx(a) Rx(alpha) */
static void dh(int i, double q, hdp_pose *t)
{
    double cq = cos(q), sq = sin(q), ca = cos(robot_ur5e_alpha[i]), sa = sin(robot_ur5e_alpha[i]);
    double r[9] = {cq, -sq * ca, sq * sa, sq, cq * ca, -cq * sa, 0, sa, ca};
    memcpy(t->r, r, sizeof r);
    t->p[0] = robot_ur5e_a[i] * cq;
    t->p[1] = robot_ur5e_a[i] * sq;
    t->p[2] = robot_ur5e_d[i];
}

void robot_ur5e_fk_frames(const double q[ROBOT_UR5E_DOF], hdp_pose frames[ROBOT_UR5E_DOF + 1])
{
    hdp_pose_identity(&frames[0]);
    for (int i = 0; i < ROBOT_UR5E_DOF; i++) {
        hdp_pose t;
        dh(i, q[i], &t);
        hdp_pose_mul(&frames[i], &t, &frames[i + 1]);
    }
}

void robot_ur5e_fk(const double q[ROBOT_UR5E_DOF], hdp_pose *flange)
{
    hdp_pose f[ROBOT_UR5E_DOF + 1];
    robot_ur5e_fk_frames(q, f);
    *flange = f[ROBOT_UR5E_DOF];
}

static double wrap(double a)
{
    a = fmod(a + PI, 2 * PI);
    if (a <= 0)
        a += 2 * PI;
    return a - PI;
}

static double pose_error(const hdp_pose *a, const hdp_pose *b)
{
    double e = 0;
    for (int i = 0; i < 9; i++)
        e = fmax(e, fabs(a->r[i] - b->r[i]));
    for (int i = 0; i < 3; i++)
        e = fmax(e, fabs(a->p[i] - b->p[i]));
    return e;
}

/* Joints 2..4 for given q1, q5, q6 (Hawkins' planar sub-problem). Returns the count. */
static int solve_planar(const hdp_pose *t06, const double q156[3], double out[2][ROBOT_UR5E_DOF])
{
    hdp_pose t01, t45, t56, t46, t10, t64, tmp, t14;
    dh(0, q156[0], &t01);
    dh(4, q156[1], &t45);
    dh(5, q156[2], &t56);
    hdp_pose_mul(&t45, &t56, &t46);
    hdp_pose_inverse(&t01, &t10);
    hdp_pose_inverse(&t46, &t64);
    hdp_pose_mul(&t10, t06, &tmp);
    hdp_pose_mul(&tmp, &t64, &t14);
    double a2 = robot_ur5e_a[1], a3 = robot_ur5e_a[2];
    double px = t14.p[0], py = t14.p[1];
    double r2 = px * px + py * py;
    double c3 = (r2 - a2 * a2 - a3 * a3) / (2 * a2 * a3);
    if (c3 > 1 + 1e-12 || c3 < -1 - 1e-12)
        return 0;
    c3 = fmax(-1.0, fmin(1.0, c3));
    int n = 0;
    for (int sign = 1; sign >= -1; sign -= 2) {
        double q3 = sign * acos(c3);
        double q2 = atan2(py, px) - atan2(a3 * sin(q3), a2 + a3 * cos(q3));
        hdp_pose t12, t23, t13, t31, t34;
        dh(1, q2, &t12);
        dh(2, q3, &t23);
        hdp_pose_mul(&t12, &t23, &t13);
        hdp_pose_inverse(&t13, &t31);
        hdp_pose_mul(&t31, &t14, &t34);
        double q4 = atan2(t34.r[3], t34.r[0]);
        double s[ROBOT_UR5E_DOF] = {q156[0], q2, q3, q4, q156[1], q156[2]};
        for (int j = 0; j < ROBOT_UR5E_DOF; j++)
            out[n][j] = wrap(s[j]);
        n++;
        if (fabs(c3) >= 1.0)
            break;
    }
    return n;
}

/* Candidate (q1, q5, q6) triples: up to 4. */
static int solve_wrist(const hdp_pose *t, double q156[4][3])
{
    double d4 = robot_ur5e_d[3], d6 = robot_ur5e_d[5];
    double p5x = t->p[0] - d6 * t->r[2], p5y = t->p[1] - d6 * t->r[5];
    double rho = hypot(p5x, p5y);
    if (rho < fabs(d4) || rho < 1e-12)
        return 0;
    double phi = atan2(p5y, p5x), psi = acos(fmin(1.0, d4 / rho));
    int n = 0;
    for (int s1 = 1; s1 >= -1; s1 -= 2) {
        double q1 = phi + s1 * psi + PI / 2;
        double c1 = cos(q1), sn1 = sin(q1);
        double c5 = (t->p[0] * sn1 - t->p[1] * c1 - d4) / d6;
        if (c5 > 1 + 1e-12 || c5 < -1 - 1e-12)
            continue;
        c5 = fmax(-1.0, fmin(1.0, c5));
        for (int s5 = 1; s5 >= -1; s5 -= 2) {
            double q5 = s5 * acos(c5), sn5 = sin(q5);
            /* x and y axes of the base seen from the flange: rows of R^T = columns of R */
            double xx = t->r[0], xy = t->r[1], yx = t->r[3], yy = t->r[4];
            double q6 = 0.0;
            if (fabs(sn5) > 1e-9)
                q6 = atan2((-xy * sn1 + yy * c1) / sn5, (xx * sn1 - yx * c1) / sn5);
            q156[n][0] = q1;
            q156[n][1] = q5;
            q156[n][2] = q6;
            n++;
        }
    }
    return n;
}

int robot_ur5e_ik_all(const hdp_pose *flange, double sols[8][ROBOT_UR5E_DOF])
{
    if (!flange || !sols)
        return 0;
    double q156[4][3];
    int nw = solve_wrist(flange, q156), n = 0;
    for (int w = 0; w < nw; w++) {
        double cand[2][ROBOT_UR5E_DOF];
        int nc = solve_planar(flange, q156[w], cand);
        for (int c = 0; c < nc; c++) {
            hdp_pose check;
            robot_ur5e_fk(cand[c], &check);
            if (pose_error(&check, flange) < 1e-7)
                memcpy(sols[n++], cand[c], sizeof cand[c]);
        }
    }
    return n;
}

int robot_ur5e_in_range(const double q[ROBOT_UR5E_DOF])
{
    for (int j = 0; j < ROBOT_UR5E_DOF; j++)
        if (!isfinite(q[j]) || fabs(q[j]) > robot_ur5e_q_max[j])
            return 0;
    return 1;
}

double robot_ur5e_nearest_turn(double a, double ref, double q_max)
{
    double best = a;
    for (int k = -2; k <= 2; k++) {
        double c = a + 2 * PI * k;
        if (fabs(c) <= q_max && (fabs(best) > q_max || fabs(c - ref) < fabs(best - ref)))
            best = c;
    }
    return best;
}

robot_status robot_ur5e_ik(const hdp_pose *flange, const double q_ref[ROBOT_UR5E_DOF],
                          double q_out[ROBOT_UR5E_DOF])
{
    if (!flange || !q_ref || !q_out)
        return ROBOT_ERR_NULL;
    double sols[8][ROBOT_UR5E_DOF];
    int n = robot_ur5e_ik_all(flange, sols);
    double best_cost = INFINITY;
    for (int i = 0; i < n; i++) {
        double c[ROBOT_UR5E_DOF], cost = 0;
        for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
            c[j] = robot_ur5e_nearest_turn(sols[i][j], q_ref[j], robot_ur5e_q_max[j]);
            cost += (c[j] - q_ref[j]) * (c[j] - q_ref[j]);
        }
        if (robot_ur5e_in_range(c) && cost < best_cost) {
            best_cost = cost;
            memcpy(q_out, c, sizeof c);
        }
    }
    return isfinite(best_cost) ? ROBOT_OK : ROBOT_ERR_UNREACHABLE;
}
