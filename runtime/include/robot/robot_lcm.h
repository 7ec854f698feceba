/* LCM URLs of the robot's processes, and what they agree on about tracks. Both are LCM's udpm transport: the
 * default group and port with a larger receive buffer (object lists and
 * recognizer requests of a few hundred kB share it), and a group of the
 * camera's own for the scene clouds (a few MB each), which only the scene
 * process joins. */
#ifndef ROBOT_ROBOT_LCM_H
#define ROBOT_ROBOT_LCM_H

#define ROBOT_LCM_URL   "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152"
#define ROBOT_CLOUD_URL "udpm://239.255.76.68:7668?ttl=0&recv_buf_size=4194304"

/* Object lists (ROBOT_OBJECTS, one per main camera frame) that the scene
 * process keeps an unseen object's track through: 10 s at the camera's 2 Hz.
 * The arm hides objects as it works, and a track made anew would be asked
 * again, from a partial view. After this many lists of an empty table, no
 * earlier object's track (or name) is left. */
#define ROBOT_TRACK_KEEP_LISTS 20

#endif
