/* The robot libraries' status type (kinematics, trajectories, collision,
 * scene), apart from the arm so that a library that only returns it (the
 * scene's) needs no arm. */
#ifndef ROBOT_STATUS_H
#define ROBOT_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/* One status type for the robot libraries (kinematics, trajectories, collision, scene). */
typedef enum hdp_rb_status {
    HDP_RB_OK = 0,
    HDP_RB_ERR_NULL,        /* a required pointer is NULL */
    HDP_RB_ERR_UNREACHABLE, /* no inverse-kinematics solution: the pose is out of reach */
    HDP_RB_ERR_JOINT_LIMIT, /* a position outside the joint range */
    HDP_RB_ERR_COLLISION,   /* the motion collides with the world */
    HDP_RB_ERR_RANGE,       /* an argument outside its valid range (NaN, too many items) */
    HDP_RB_ERR_FULL,        /* a fixed-capacity container is full */
    HDP_RB_ERR_EMPTY,       /* nothing found (no plane, no cluster) */
    HDP_RB_STATUS_COUNT
} hdp_rb_status;

/* A short English reason for a status (in the arm library, runtime/controller). */
const char *hdp_rb_status_str(hdp_rb_status s);

#ifdef __cplusplus
}
#endif
#endif /* ROBOT_STATUS_H */
