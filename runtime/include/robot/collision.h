/*
 * Collision checks of planned arm motions (FCL 0.7 over libccd), behind a C
 * interface. The world holds boxes and cylinders (table, bin walls, objects),
 * each with an id; the arm is its link capsules (ur5e.h) and the gripper boxes,
 * plus optionally a carried object. Lengths in metres, world frame = arm base.
 * Planning-time code: it allocates (FCL shapes) and must not run inside the
 * control loop.
 */
#ifndef ROBOT_COLLISION_H
#define ROBOT_COLLISION_H

#include "robot/ur5e.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hdp_cl_world hdp_cl_world;

#define HDP_CL_MAX_OBSTACLES 64
#define HDP_CL_NONE (-1)

robot_status hdp_cl_create(hdp_cl_world **out);
void hdp_cl_destroy(hdp_cl_world *w);

/* Safety margin added to every arm part (metres, default 0.005). */
void hdp_cl_set_margin(hdp_cl_world *w, double margin_m);
/* Obstacles; id >= 0 names it in reports (ids need not be unique). */
robot_status hdp_cl_add_box(hdp_cl_world *w, int id, const hdp_pose *pose, const double half[3]);
robot_status hdp_cl_add_cylinder(hdp_cl_world *w, int id, const hdp_pose *pose, double radius,
                                  double half_height); /* axis along the pose's z */
/* Removes every obstacle with this id. */
void hdp_cl_remove(hdp_cl_world *w, int id);
/* A box carried by the gripper, pose relative to the flange; half = NULL drops it. */
void hdp_cl_set_carried(hdp_cl_world *w, const hdp_pose *in_flange, const double half[3]);

/* Arm at q with the gripper open by width_m; obstacles with id == ignore_id are
 * skipped (the object being grasped). ROBOT_ERR_COLLISION with *hit_id set. */
robot_status hdp_cl_check_q(const hdp_cl_world *w, const double q[ROBOT_UR5E_DOF], double width_m,
                             int ignore_id, int *hit_id);
/* Every point of the trajectory, sampled so that no joint moves more than
 * step_rad between samples; *hit_t_s is the first colliding time. */
robot_status hdp_cl_check_traj(const hdp_cl_world *w, const robot_traj *t, double width_m,
                                int ignore_id, double step_rad, int *hit_id, double *hit_t_s);

#ifdef __cplusplus
}
#endif
#endif
