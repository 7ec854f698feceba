/* Table-plane removal and Euclidean clustering on synthetic table-top clouds. */
#include "robot/scene.h"
#include "check.h"

#include <math.h>

#define M_PI 3.14159265358979323846
#include <stdlib.h>
#include <string.h>

#define MAXP 200000
static float cloud[MAXP * 3], out[MAXP * 3];
static size_t n;
static unsigned rng = 1;

static double noise(double sigma)
{
    rng = rng * 1664525u + 1013904223u;
    return sigma * ((rng >> 8) / 16777216.0 - 0.5) * 2;
}

static void add(double x, double y, double z)
{
    if (n < MAXP) {
        cloud[3 * n] = (float)(x + noise(0.001));
        cloud[3 * n + 1] = (float)(y + noise(0.001));
        cloud[3 * n + 2] = (float)(z + noise(0.002));
        n++;
    }
}

static void table(double z)
{
    for (double x = 0.3; x <= 0.8; x += 0.004)
        for (double y = -0.32; y <= 0.32; y += 0.004)
            add(x, y, z);
}

static void cylinder(double cx, double cy, double r, double h)
{
    for (double z = 0.004; z <= h; z += 0.003)
        for (double a = 0; a < 2 * M_PI; a += 0.1)
            add(cx + r * cos(a), cy + r * sin(a), z);
    for (double rr = 0; rr <= r; rr += 0.003)
        for (double a = 0; a < 2 * M_PI; a += 0.2)
            add(cx + rr * cos(a), cy + rr * sin(a), h);
}

/* Box with sides sx (along yaw) and sy, standing on z = 0: its four walls and top. */
static void box(double cx, double cy, double yaw, double sx, double sy, double h)
{
    double c = cos(yaw), s = sin(yaw);
    for (double u = -sx / 2; u <= sx / 2; u += 0.003)
        for (double v = -sy / 2; v <= sy / 2; v += 0.003)
            for (double z = 0.004; z <= h; z += 0.003) {
                int wall = fabs(fabs(u) - sx / 2) < 0.0015 || fabs(fabs(v) - sy / 2) < 0.0015;
                if (wall || z + 0.003 > h)
                    add(cx + c * u - s * v, cy + s * u + c * v, z);
            }
}

static const robot_scene_object *near(const robot_scene_object *o, int k, double x, double y)
{
    for (int i = 0; i < k; i++)
        if (hypot(o[i].center[0] - x, o[i].center[1] - y) < 0.02)
            return &o[i];
    return NULL;
}

static void two_objects_on_a_table_are_found(void)
{
    n = 0;
    table(0.0);
    cylinder(0.45, -0.1, 0.025, 0.12);
    box(0.62, 0.15, 0.3, 0.07, 0.04, 0.05);
    size_t table_pts = 0;
    robot_scene_params p;
    robot_scene_params_default(&p);
    for (double x = 0.3; x <= 0.8; x += 0.004)
        for (double y = -0.32; y <= 0.32; y += 0.004)
            table_pts++;
    robot_scene_object o[8];
    int k = 0;
    double tz = 1;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 8, &k, &tz) == ROBOT_OK);
    CHECK_MSG(k == 2, "%d objects", k);
    CHECK_MSG(fabs(tz) < 0.003, "table at %g", tz);
    const robot_scene_object *cyl = near(o, k, 0.45, -0.1), *bx = near(o, k, 0.62, 0.15);
    CHECK(cyl && bx);
    CHECK_MSG(fabs(cyl->half[2] * 2 - 0.12) < 0.01, "cylinder height %g", cyl->half[2] * 2);
    CHECK_MSG(fabs(cyl->half[1] - 0.025) < 0.006, "cylinder half width %g", cyl->half[1]);
    CHECK_MSG(fabs(bx->half[2] * 2 - 0.05) < 0.01, "box height %g", bx->half[2] * 2);
    CHECK(fabs(bx->half[0] - 0.035) < 0.008 && fabs(bx->half[1] - 0.02) < 0.008);
    double dyaw = fmod(fabs(bx->yaw - 0.3), M_PI);
    CHECK_MSG(dyaw < 0.25 || dyaw > M_PI - 0.25, "box yaw %g", bx->yaw);
    /* every object point is off the table and belongs to its object */
    for (int i = 0; i < k; i++)
        for (size_t j = o[i].first; j < o[i].first + o[i].n; j++) {
            CHECK(out[3 * j + 2] > 0.005);
            CHECK(hypot(out[3 * j] - o[i].center[0], out[3 * j + 1] - o[i].center[1]) < 0.06);
        }
    CHECK(o[0].n + o[1].n < n - table_pts / 2);
}

/* A cube standing against a taller bottle: one cluster by distance alone; the
 * step in height between their tops cuts it in two. */
static void touching_objects_of_different_heights_are_separated(void)
{
    n = 0;
    table(0.0);
    cylinder(0.5, 0.0, 0.03, 0.15);
    box(0.5, 0.06, 0.0, 0.06, 0.06, 0.06); /* its face at y = 0.03 touches the cylinder */
    robot_scene_params p;
    robot_scene_params_default(&p);
    robot_scene_object o[8];
    int k = 0;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 8, &k, NULL) == ROBOT_OK);
    CHECK_MSG(k == 2, "%d objects", k);
    const robot_scene_object *cyl = near(o, k, 0.5, 0.0), *bx = near(o, k, 0.5, 0.06);
    CHECK(cyl && bx);
    CHECK_MSG(fabs(cyl->half[2] * 2 - 0.15) < 0.01, "cylinder height %g", cyl->half[2] * 2);
    CHECK_MSG(fabs(bx->half[2] * 2 - 0.06) < 0.01, "box height %g", bx->half[2] * 2);
    size_t stray = 0; /* box points that are the cylinder's: only where they touch */
    for (size_t j = bx->first; j < bx->first + bx->n; j++)
        stray += out[3 * j + 2] > 0.065 || out[3 * j + 1] < 0.027;
    CHECK_MSG(stray * 50 < bx->n, "%zu of %zu box points are the cylinder's", stray, bx->n);
}

static void points_outside_the_region_are_ignored(void)
{
    n = 0;
    table(0.0);
    cylinder(0.45, 0.0, 0.03, 0.1);
    cylinder(0.95, 0.0, 0.03, 0.1); /* beyond x max */
    robot_scene_params p;
    robot_scene_params_default(&p);
    robot_scene_object o[8];
    int k = 0;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 8, &k, NULL) == ROBOT_OK);
    CHECK_MSG(k == 1 && fabs(o[0].center[0] - 0.45) < 0.02, "%d objects", k);
}

static void no_table_is_reported(void)
{
    n = 0;
    cylinder(0.45, 0.0, 0.03, 0.1);
    robot_scene_params p;
    robot_scene_params_default(&p);
    robot_scene_object o[8];
    int k = 5;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 8, &k, NULL) == ROBOT_ERR_EMPTY);
    CHECK(k == 0);
}

static void bad_voxel_sizes_are_refused(void)
{
    n = 0;
    table(0.0);
    robot_scene_params p;
    robot_scene_params_default(&p);
    robot_scene_object o[2];
    int k = 3;
    p.cell_m = 0;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 2, &k, NULL) == ROBOT_ERR_RANGE && k == 0);
    robot_scene_params_default(&p);
    p.cluster_tol_m = 11 * p.cell_m;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 2, &k, NULL) == ROBOT_ERR_RANGE);
}

static void capacity_keeps_the_largest(void)
{
    n = 0;
    table(0.0);
    cylinder(0.40, -0.2, 0.02, 0.06);
    cylinder(0.55, 0.0, 0.035, 0.15);
    cylinder(0.70, 0.2, 0.02, 0.05);
    robot_scene_params p;
    robot_scene_params_default(&p);
    robot_scene_object o[1];
    int k = 0;
    CHECK(robot_scene_segment(&p, cloud, n, out, o, 1, &k, NULL) == ROBOT_OK);
    CHECK(k == 1 && fabs(o[0].center[0] - 0.55) < 0.02);
}

int main(void)
{
    RUN(two_objects_on_a_table_are_found);
    RUN(touching_objects_of_different_heights_are_separated);
    RUN(points_outside_the_region_are_ignored);
    RUN(no_table_is_reported);
    RUN(bad_voxel_sizes_are_refused);
    RUN(capacity_keeps_the_largest);
    CHECK_EXIT();
}
