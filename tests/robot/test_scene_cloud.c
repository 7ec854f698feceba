/* The scene process's cloud decoder (runtime/scene/scene_cloud.c) against
 * LCM's generated one: the same fields and points, bit for bit, on clouds
 * LCM encodes; wrong hashes, truncated or padded messages and impossible
 * point counts refused. */
#include "scene_cloud.h"
#include "check.h"

#include <stdlib.h>
#include <string.h>

#define N 5000

static float pts[N][3];
static float *rows[N];
static uint8_t buf[256 + 12 * N];

/* A cloud of n points, encoded into buf; its size. */
static int encode(hdpmsg_robot_scene_cloud_t *c, int n, unsigned seed)
{
    srand(seed);
    memset(c, 0, sizeof *c);
    c->utime = 123456789012345LL;
    c->capture_us = -7;
    c->published_us = 1798069098167000LL;
    c->frame = 71;
    c->width_px = 640;
    c->height_px = 480;
    for (int a = 0; a < 3; a++)
        c->camera_pos[a] = 0.1 * a - 0.37;
    for (int a = 0; a < 9; a++)
        c->camera_rot[a] = a % 4 == 0 ? 1.0 : -1e-3 * a;
    c->applied_cmd_seq = 42;
    c->n = n;
    for (int i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++) /* any float: signs, tiny, large */
            pts[i][a] = (float)((rand() - RAND_MAX / 2) * 1e-6) * (i % 7 == 0 ? 1e30f : 1.f);
        rows[i] = pts[i];
    }
    c->xyz = rows;
    return hdpmsg_robot_scene_cloud_t_encode(buf, 0, (int)sizeof buf, c);
}

static void same_as_lcm(void)
{
    for (int n = 0; n <= N; n += N / 4) {
        hdpmsg_robot_scene_cloud_t in, out;
        int bytes = encode(&in, n, (unsigned)n + 1);
        CHECK(bytes > 0);
        const float *xyz = NULL;
        CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) == 0);
        CHECK(out.utime == in.utime && out.capture_us == in.capture_us && out.published_us == in.published_us);
        CHECK(out.frame == in.frame && out.width_px == in.width_px && out.height_px == in.height_px);
        CHECK(memcmp(out.camera_pos, in.camera_pos, sizeof in.camera_pos) == 0);
        CHECK(memcmp(out.camera_rot, in.camera_rot, sizeof in.camera_rot) == 0);
        CHECK(out.applied_cmd_seq == in.applied_cmd_seq && out.n == n && out.xyz == NULL);
        CHECK(n == 0 || memcmp(xyz, pts, 12 * (size_t)n) == 0);
    }
}

static void refuses_bad_messages(void)
{
    hdpmsg_robot_scene_cloud_t in, out;
    const float *xyz;
    int bytes = encode(&in, 100, 3);
    CHECK(scene_cloud_decode(buf, (size_t)bytes - 1, &out, &xyz) < 0);  /* a byte short */
    CHECK(scene_cloud_decode(buf, (size_t)bytes + 4, &out, &xyz) < 0);  /* longer than n says */
    CHECK(scene_cloud_decode(buf, 20, &out, &xyz) < 0);                 /* no header */
    buf[0] ^= 1;                                                        /* another type's hash */
    CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) < 0);
    buf[0] ^= 1;
    CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) == 0);
    in.width_px = 10, in.height_px = 9; /* 100 points from a 90-pixel camera */
    bytes = hdpmsg_robot_scene_cloud_t_encode(buf, 0, (int)sizeof buf, &in);
    CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) < 0);
    in.width_px = 640, in.height_px = 480;
    bytes = hdpmsg_robot_scene_cloud_t_encode(buf, 0, (int)sizeof buf, &in);
    hdpmsg_robot_scene_cloud_t none = {0};
    const int n_at = hdpmsg_robot_scene_cloud_t_encoded_size(&none) - 4;
    buf[n_at] = 0x80; /* n negative */
    CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) < 0);
    buf[n_at] = 0x7f; /* n far beyond MAX_POINTS */
    CHECK(scene_cloud_decode(buf, (size_t)bytes, &out, &xyz) < 0);
}

int main(void)
{
    RUN(same_as_lcm);
    RUN(refuses_bad_messages);
    CHECK_EXIT();
}
