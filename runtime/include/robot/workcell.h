/*
 * The robot's work cell, shared by the sim, the controller and the scene
 * process. World frame = the arm's base frame: z up, the table top at z = 0,
 * the arm standing on it at the origin. Metres and radians.
 */
#ifndef ROBOT_WORKCELL_H
#define ROBOT_WORKCELL_H

/* Table top: a slab whose top face is z = 0. */
#define ROBOT_WC_TABLE_CX     0.45
#define ROBOT_WC_TABLE_CY     0.0
#define ROBOT_WC_TABLE_HX     0.75
#define ROBOT_WC_TABLE_HY     0.80
#define ROBOT_WC_TABLE_HZ     0.02
#define ROBOT_WC_TABLE_TOP_Z  0.0    /* the table's top surface is the world's z = 0 */

/* Bin on the table: square, open at the top. */
#define ROBOT_WC_BIN_CX       0.30
#define ROBOT_WC_BIN_CY       0.55
#define ROBOT_WC_BIN_HALF     0.15   /* inner half width */
#define ROBOT_WC_BIN_WALL     0.01   /* wall thickness */
#define ROBOT_WC_BIN_HEIGHT   0.12   /* wall height above the table */

/* Where objects are placed and looked for (the camera's region of interest). */
#define ROBOT_WC_ROI_XMIN     0.30
#define ROBOT_WC_ROI_XMAX     0.80
#define ROBOT_WC_ROI_YMIN    -0.32
#define ROBOT_WC_ROI_YMAX     0.32
#define ROBOT_WC_ROI_ZMAX     0.35

/* Depth camera in front of the table, looking back at the objects. */
#define ROBOT_WC_CAM_X        1.10
#define ROBOT_WC_CAM_Y        0.0
#define ROBOT_WC_CAM_Z        0.50
#define ROBOT_WC_CAM_LOOK_X   0.50
#define ROBOT_WC_CAM_LOOK_Y   0.0
#define ROBOT_WC_CAM_LOOK_Z   0.0

/* The second fixed camera, for a second look at an ambiguous object: on the
 * -y side of the table, turned 60 degrees from the main camera about the
 * middle of the objects' grid and about as far from it, so that it sees them
 * from another side. */
#define ROBOT_WC_CAM2_X       0.85
#define ROBOT_WC_CAM2_Y      -0.52
#define ROBOT_WC_CAM2_Z       0.55
#define ROBOT_WC_CAM2_LOOK_X  0.55
#define ROBOT_WC_CAM2_LOOK_Y  0.0
#define ROBOT_WC_CAM2_LOOK_Z  0.0

/* Arm home: upright, out of the camera's region of interest. */
#define ROBOT_WC_HOME_Q { 0.0, -1.5707963267948966, 0.0, -1.5707963267948966, 0.0, 0.0 }

#endif
