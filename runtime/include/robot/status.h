/* The robot libraries' status type (kinematics, trajectories, collision,
 * scene), apart from the arm so that a library that only returns it (the
 * scene's) needs no arm. */
#ifndef ROBOT_STATUS_H
#define ROBOT_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/* One status type for the robot libraries (kinematics, trajectories, collision, scene). */
typedef enum robot_status {
    ROBOT_OK = 0,
    ROBOT_ERR_NULL,        /* a required pointer is NULL */
    ROBOT_ERR_UNREACHABLE, /* no inverse-kinematics solution: the pose is out of reach */
    ROBOT_ERR_JOINT_LIMIT, /* a position outside the joint range */
    ROBOT_ERR_COLLISION,   /* the motion collides with the world */
    ROBOT_ERR_RANGE,       /* an argument outside its valid range (NaN, too many items) */
    ROBOT_ERR_FULL,        /* a fixed-capacity container is full */
    ROBOT_ERR_EMPTY,       /* nothing found (no plane, no cluster) */
    ROBOT_STATUS_COUNT
} robot_status;

/* A short English reason for a status (in the arm library, runtime/controller). */
const char *robot_status_str(robot_status s);

#ifdef __cplusplus
}
#endif
#endif /* ROBOT_STATUS_H */
