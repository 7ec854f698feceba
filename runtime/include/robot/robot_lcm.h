/* LCM URLs of the robot's processes. Both are LCM's udpm transport: the
 * default group and port with a larger receive buffer (object lists and
 * recognizer requests of a few hundred kB share it), and a group of the
 * camera's own for the scene clouds (a few MB each), which only the scene
 * process joins. */
#ifndef ROBOT_ROBOT_LCM_H
#define ROBOT_ROBOT_LCM_H

#define HDP_ROBOT_LCM_URL   "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152"
#define HDP_ROBOT_CLOUD_URL "udpm://239.255.76.68:7668?ttl=0&recv_buf_size=4194304"

#endif
