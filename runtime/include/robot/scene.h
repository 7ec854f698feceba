/*
 * Table-top scene segmentation (PCL 1.13 behind a C interface): the table
 * plane is found by RANSAC (SACSegmentation, a plane perpendicular to z) and
 * removed; the rest, downsampled first to a voxel grid, is split into objects
 * by Euclidean clustering of the voxels, where neighbouring voxels whose
 * vertical runs end at heights more than step_m apart are cut (two touching
 * objects of different heights); each object gets an oriented box standing on
 * the table. World frame, metres.
 * Planning-side code: it allocates (PCL) and runs outside any control loop.
 */
#ifndef ROBOT_SCENE_H
#define ROBOT_SCENE_H

#include <stddef.h>

#include "robot/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct robot_scene_params {
    double roi_min[3], roi_max[3]; /* metres: only points inside are used */
    double plane_tol_m;       /* RANSAC inlier distance to the table plane */
    double min_height_m;      /* points closer than this to the plane are table too */
    double cluster_tol_m;     /* Euclidean cluster tolerance */
    double cell_m;            /* voxel edge: points above the table are clustered as voxels */
    double step_m;            /* neighbours whose columns' tops differ by more are two objects */
    size_t min_cluster;       /* points of the smallest object */
    size_t max_cluster;       /* and of the largest */
    double viewpoint[3];      /* camera position: objects are seen from here */
} robot_scene_params;

/* The work cell's ROI (workcell.h) and tolerances for the sim's camera. */
void robot_scene_params_default(robot_scene_params *p);

typedef struct robot_scene_object {
    double centroid[3];  /* mean of its points */
    double center[3];    /* box centre: x, y of the object's middle, z half its height above the table */
    double half[3];      /* half sizes along its major and minor horizontal axes, and of its height */
    double yaw;          /* radians, direction of the major axis from world x */
    size_t first, n;     /* its points: out_xyz[first .. first + n) */
} robot_scene_object;

/* Segments n points xyz[n][3]; ROBOT_ERR_RANGE when cell_m < 1 mm, step_m < 0
 * or cluster_tol_m is not in (0, 10 cell_m]. Object points are written to out_xyz (room for
 * n points), objects to objs (room for cap; the largest are kept). The plane
 * height goes to *table_z (may be NULL). ROBOT_ERR_EMPTY when no plane is found. */
robot_status robot_scene_segment(const robot_scene_params *p, const float *xyz, size_t n,
                                float *out_xyz, robot_scene_object *objs, int cap, int *n_objs,
                                double *table_z);

#ifdef __cplusplus
}
#endif
#endif
