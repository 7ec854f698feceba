/* The scene cloud's decoder (scene_cloud.h): LCM's generated one gives each
 * point a heap block of its own (177 000 mallocs for a frame of the work
 * cell), then the scene copied them flat; here the fields are decoded by the
 * generated code, the points straight into one flat array. */
#include "scene_cloud.h"

#include <string.h>

#define MAX_SCENE_POINTS 307200 /* robot_scene_cloud_t.MAX_POINTS */

/* The points of the cloud being handled, [n][3] (3.7 MB: not on the stack). */
static float cloud_xyz[MAX_SCENE_POINTS * 3];

/* The cloud's header fields, the hash checked, without its points. */
static int decode_head(const uint8_t *data, size_t bytes, hdpmsg_robot_scene_cloud_t *c, size_t *head_bytes)
{
    hdpmsg_robot_scene_cloud_t none = {0};
    const int h = hdpmsg_robot_scene_cloud_t_encoded_size(&none); /* hash and fields, n = 0 */
    uint8_t head[256];
    if (h <= 4 || (size_t)h > sizeof head || bytes < (size_t)h)
        return -1;
    memcpy(head, data, (size_t)h);
    memset(head + h - 4, 0, 4); /* n = 0: the points are read below */
    if (hdpmsg_robot_scene_cloud_t_decode(head, 0, h, c) < 0)
        return -1;
    hdpmsg_robot_scene_cloud_t_decode_cleanup(c);
    const uint8_t *n = data + h - 4; /* the real n, big-endian as LCM encodes */
    c->n = (int32_t)((uint32_t)n[0] << 24 | (uint32_t)n[1] << 16 | (uint32_t)n[2] << 8 | n[3]);
    c->xyz = NULL;
    *head_bytes = (size_t)h;
    return 0;
}

int scene_cloud_decode(const uint8_t *data, size_t bytes, hdpmsg_robot_scene_cloud_t *c, const float **xyz)
{
    size_t h;
    if (decode_head(data, bytes, c, &h) < 0 || c->n < 0 || c->n > MAX_SCENE_POINTS ||
        (int64_t)c->n > (int64_t)c->width_px * c->height_px || bytes != h + 12 * (size_t)c->n)
        return -1;
    const uint8_t *q = data + h;
    for (size_t i = 0; i < 3 * (size_t)c->n; i++, q += 4) { /* big-endian IEEE floats */
        uint32_t u = (uint32_t)q[0] << 24 | (uint32_t)q[1] << 16 | (uint32_t)q[2] << 8 | q[3];
        memcpy(&cloud_xyz[i], &u, 4);
    }
    *xyz = cloud_xyz;
    return 0;
}

