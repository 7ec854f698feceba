/* Decoding the sim camera's clouds for the scene process (scene_cloud.c). */
#ifndef HDP_SCENE_SCENE_CLOUD_H
#define HDP_SCENE_SCENE_CLOUD_H

#include <stddef.h>
#include <stdint.h>

#include "hdpmsg_robot_scene_cloud_t.h"

/* Decodes a ROBOT_SCENE_CLOUD(_SIDE) message (data[bytes], as LCM encodes
 * it) into c's fields, with c->xyz NULL, and its points into *xyz
 * ([c->n][3], one static array: valid until the next call, not reentrant);
 * -1 when the hash or the size is wrong, or n is not 0..MAX_POINTS and at
 * most width x height. */
int scene_cloud_decode(const uint8_t *data, size_t bytes, hdpmsg_robot_scene_cloud_t *c, const float **xyz);

#endif
