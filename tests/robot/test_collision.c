/* FCL collision checks of arm configurations and planned motions. */
#include "robot/collision.h"
#include "check.h"

#include <math.h>
#include <string.h>

#define PI 3.14159265358979323846

static hdp_cl_world *world_with_table(void)
{
    hdp_cl_world *w = NULL;
    if (hdp_cl_create(&w) != ROBOT_OK)
        return NULL;
    hdp_pose p;
    hdp_pose_identity(&p);
    p.p[0] = 0.35; /* table top surface at z = 0, base at the origin on it */
    p.p[2] = -0.02;
    double half[3] = {0.7, 0.8, 0.02};
    if (hdp_cl_add_box(w, 100, &p, half) != ROBOT_OK) {
        hdp_cl_destroy(w);
        return NULL;
    }
    return w;
}

static void upright_arm_is_free(void)
{
    hdp_cl_world *w = world_with_table();
    CHECK(w);
    double q[6] = {0, -PI / 2, 0, -PI / 2, 0, 0};
    int hit = -7;
    CHECK(hdp_cl_check_q(w, q, 0.08, HDP_CL_NONE, &hit) == ROBOT_OK);
    CHECK(hit == -7);
    hdp_cl_destroy(w);
}

static void motion_through_the_table_is_rejected(void)
{
    hdp_cl_world *w = world_with_table();
    CHECK(w);
    /* Raised arm to the -x side, then to the +x side: once over the top (q2 through
     * -pi/2, up) and once the other way round (q2 through +pi/2, into the table). */
    double a[6] = {0, -0.3, 0, 0, 0, 0};
    double over[6] = {0, -PI + 0.3, 0, 0, 0, 0};
    double under[6] = {0, PI + 0.3, 0, 0, 0, 0};
    hdp_pose f1, f2;
    robot_ur5e_fk(over, &f1);
    robot_ur5e_fk(under, &f2);
    CHECK(fabs(f1.p[0] - f2.p[0]) < 1e-9 && fabs(f1.p[2] - f2.p[2]) < 1e-9); /* same pose */
    int hit = -1;
    CHECK(hdp_cl_check_q(w, a, 0.08, HDP_CL_NONE, &hit) == ROBOT_OK);
    CHECK(hdp_cl_check_q(w, over, 0.08, HDP_CL_NONE, &hit) == ROBOT_OK);
    robot_traj t;
    robot_traj_init(&t);
    CHECK(robot_traj_append(&t, a, over, 1.0) == ROBOT_OK);
    CHECK(hdp_cl_check_traj(w, &t, 0.08, HDP_CL_NONE, 0.01, &hit, NULL) == ROBOT_OK);
    robot_traj_init(&t);
    CHECK(robot_traj_append(&t, a, under, 1.0) == ROBOT_OK);
    double when = -1;
    CHECK(hdp_cl_check_traj(w, &t, 0.08, HDP_CL_NONE, 0.01, &hit, &when) == ROBOT_ERR_COLLISION);
    CHECK(hit == 100);
    CHECK_MSG(when > 0 && when < t.duration, "collision at %g of %g s", when, t.duration);
    hdp_cl_destroy(w);
}

/* Gripper pointing down with the TCP at (x, y, z). */
static int down_at(double x, double y, double z, double q[6])
{
    hdp_pose p;
    hdp_pose_identity(&p);
    p.r[0] = 1; p.r[4] = -1; p.r[8] = -1; /* flange z down */
    p.p[0] = x;
    p.p[1] = y;
    p.p[2] = z + HDP_GRIPPER_TCP_Z;
    double sols[8][6];
    int n = robot_ur5e_ik_all(&p, sols);
    for (int i = 0; i < n; i++) { /* an elbow-up solution: the forearm stays off the table */
        hdp_pose f[7];
        robot_ur5e_fk_frames(sols[i], f);
        if (f[2].p[2] > f[1].p[2] + 0.1) {
            memcpy(q, sols[i], sizeof sols[i]);
            return 1;
        }
    }
    return 0;
}

static void gripper_in_an_object_collides_unless_it_is_the_target(void)
{
    hdp_cl_world *w = world_with_table();
    CHECK(w);
    hdp_pose p;
    hdp_pose_identity(&p);
    p.p[0] = 0.5;
    p.p[2] = 0.08;
    CHECK(hdp_cl_add_cylinder(w, 3, &p, 0.03, 0.08) == ROBOT_OK); /* 16 cm tall */
    double above[6], at[6];
    CHECK(down_at(0.5, 0, 0.25, above));
    CHECK(down_at(0.5, 0, 0.05, at)); /* tips 2 cm above the table, palm below the object top */
    int hit = -1;
    CHECK(hdp_cl_check_q(w, above, 0.08, HDP_CL_NONE, &hit) == ROBOT_OK);
    CHECK_MSG(hdp_cl_check_q(w, at, 0.08, HDP_CL_NONE, &hit) == ROBOT_ERR_COLLISION && hit == 3, "hit %d", hit);
    CHECK(hdp_cl_check_q(w, at, 0.08, 3, &hit) == ROBOT_OK); /* open fingers around it */
    CHECK(hdp_cl_check_q(w, at, 0.04, 3, &hit) == ROBOT_OK);  /* ignored target */
    hdp_cl_remove(w, 3);
    CHECK(hdp_cl_check_q(w, at, 0.08, HDP_CL_NONE, &hit) == ROBOT_OK);
    hdp_cl_destroy(w);
}

static void carried_object_is_checked(void)
{
    hdp_cl_world *w = world_with_table();
    CHECK(w);
    double q[6];
    CHECK(down_at(0.5, 0.2, 0.12, q)); /* TCP 12 cm above the table */
    int hit = -1;
    CHECK(hdp_cl_check_q(w, q, 0.06, HDP_CL_NONE, &hit) == ROBOT_OK);
    hdp_pose in_flange;
    hdp_pose_identity(&in_flange);
    in_flange.p[2] = HDP_GRIPPER_TCP_Z;
    double half[3] = {0.03, 0.03, 0.15}; /* a tall object reaching below the table top */
    hdp_cl_set_carried(w, &in_flange, half);
    CHECK(hdp_cl_check_q(w, q, 0.06, HDP_CL_NONE, &hit) == ROBOT_ERR_COLLISION && hit == 100);
    hdp_cl_set_carried(w, NULL, NULL);
    CHECK(hdp_cl_check_q(w, q, 0.06, HDP_CL_NONE, &hit) == ROBOT_OK);
    hdp_cl_destroy(w);
}

static void bad_shapes_are_refused(void)
{
    hdp_cl_world *w = world_with_table();
    CHECK(w);
    hdp_pose p;
    hdp_pose_identity(&p);
    double half[3] = {0.1, -0.1, 0.1};
    CHECK(hdp_cl_add_box(w, 1, &p, half) == ROBOT_ERR_RANGE);
    CHECK(hdp_cl_add_cylinder(w, 1, &p, NAN, 0.1) == ROBOT_ERR_RANGE);
    CHECK(hdp_cl_add_box(w, 1, NULL, half) == ROBOT_ERR_NULL);
    hdp_cl_destroy(w);
}

int main(void)
{
    RUN(upright_arm_is_free);
    RUN(motion_through_the_table_is_rejected);
    RUN(gripper_in_an_object_collides_unless_it_is_the_target);
    RUN(carried_object_is_checked);
    RUN(bad_shapes_are_refused);
    CHECK_EXIT();
}
