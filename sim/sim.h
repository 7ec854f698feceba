/* The MuJoCo 2.2 world of the robot: UR5e, gripper, table, bin, objects;
 * the CAN drive nodes; the ray-cast depth camera. Internal to sim/. */
#ifndef HDP_SIM_SIM_H
#define HDP_SIM_SIM_H

#include <mujoco/mujoco.h>
#include <stddef.h>
#include <stdint.h>

#include "robot/can.h"
#include "depth_sensor.h"
#include "robot/ur5e.h"

#define SIM_MAX_OBJECTS 24
#define SIM_NAME_MAX 32
#define SIM_GRIP_STALL_M 0.002 /* fingers this much wider than commanded: stopped by an object */
#define SIM_FINGER_SPEED_M_S 0.1 /* each finger's closing and opening speed */
#define SIM_TIMESTEP_S 0.001 /* physics at 1 kHz: two steps per 2 ms control cycle */

typedef struct sim_object {
    char name[SIM_NAME_MAX];
    char label[SIM_NAME_MAX];
    char stl[256];
    double size[3];    /* metres, bounding box at zero yaw */
    double mass;       /* kg */
    int body, qadr, dofadr, geom;
} sim_object;

typedef struct sim_world {
    mjModel *m;
    mjData *d;
    int qadr[ROBOT_UR5E_DOF], dofadr[ROBOT_UR5E_DOF], act[ROBOT_UR5E_DOF];
    int finger_qadr[2], finger_act[2], finger_geom[2];
    int gripper_body;
    sim_object obj[SIM_MAX_OBJECTS];
    int nobj;
    int grasped;              /* the gripper's report: object held (by friction) alone by both fingers, -1 none */
    int target;               /* the object the controller plans to grasp, -1 when none */
    unsigned finger_touch;    /* objects touching a finger (bit i: object i) */
    double servo_q[ROBOT_UR5E_DOF]; /* drive set-points, rate-limited toward the commands (radians) */
    double finger_sp;         /* gripper opening set-point, rate-limited toward the command (metres) */
    mjtNum *good_qpos, *good_qvel; /* the state after the last step MuJoCo kept (nq, nv) */
    mjtNum good_time;
    int recoveries;           /* steps MuJoCo reset for a bad qpos, qvel or qacc, undone */
    int bad_object;           /* the object at the last bad DOF, -1 none (or an arm or finger DOF) */
    int bad_streak;           /* recoveries in a row, without a kept step between */
} sim_world;

/* Reads the inventory (mesh_export's inventory.tsv). */
int sim_read_inventory(const char *path, sim_object *obj, int cap, int *n, char *err, size_t errlen);
/* The MJCF of the whole world into buf; returns bytes written (0: too small). */
size_t sim_mjcf(const sim_object *obj, int n, char *buf, size_t cap);
/* Builds and loads the world with the arm at q0; err gets MuJoCo's message. */
int sim_world_load(sim_world *w, const sim_object *obj, int n, const double q0[ROBOT_UR5E_DOF],
                   char *err, size_t errlen);
void sim_world_free(sim_world *w);

/* One physics step driving the joints to (q, qd) and the fingers to width.
 * When the solver blows up (NaN or huge qacc, qvel or qpos), MuJoCo 2.2
 * resets the whole world to the model's start, which would teleport every
 * object to where the MJCF declares it. The step is undone instead: the state
 * after the last kept step comes back with the objects at rest, the object at
 * the bad DOF lifted 5 mm per repeat, and w->recoveries counts it. */
void sim_world_step(sim_world *w, const double q[ROBOT_UR5E_DOF], const double qd[ROBOT_UR5E_DOF],
                    double width_m);
void sim_world_joints(const sim_world *w, double q[ROBOT_UR5E_DOF], double qd[ROBOT_UR5E_DOF]);
double sim_world_gripper_width(const sim_world *w);
int sim_world_find(const sim_world *w, const char *name);
/* Puts object i on the table at (x, y) with yaw, or parks it off the table. */
void sim_world_place(sim_world *w, int i, double x, double y, double yaw);
void sim_world_park(sim_world *w, int i);
/* The object whose body is nearest (x, y) within 5 cm, or -1. */
int sim_world_object_at(const sim_world *w, double x, double y);
/* The controller's target: the object of that label (as the user taught or
 * corrected it) nearest (x, y) within SIM_TARGET_LABEL_M, else the object
 * nearest (x, y) within 5 cm; -1 when none. */
#define SIM_TARGET_LABEL_M 0.06
int sim_world_target_at(const sim_world *w, const char *label, double x, double y);
/* The controller's planned grasp target (-1: none). */
void sim_world_set_target(sim_world *w, int i);
/* The torque the PD drive applies for joint j (N m), for the tests. */
double sim_world_torque(const sim_world *w, int j);

/* ---- CAN drive nodes: commands latched on SYNC, watchdog hold ---- */
#define SIM_WATCHDOG_NS 100000000LL /* 100 ms */

typedef struct sim_drives {
    robot_can_rx rx;          /* COMMAND and SYNC verified with the controller's key, refusals counted by reason */
    robot_can_key key;        /* the drives' CAN key: STATE, EMCY and their heartbeats are sealed with it */
    robot_can_fv fv;          /* the FV of the frames they seal: the realtime clock, rising */
    double pend_q[ROBOT_CAN_NODES], pend_v[ROBOT_CAN_NODES];
    uint8_t pend_flags[ROBOT_CAN_NODES], pend_have[ROBOT_CAN_NODES];
    double q[ROBOT_CAN_NODES], v[ROBOT_CAN_NODES]; /* active targets (radians, rad/s; gripper metres) */
    uint8_t enabled[ROBOT_CAN_NODES], fault[ROBOT_CAN_NODES], emcy_due[ROBOT_CAN_NODES];
    int64_t last_cmd_ns[ROBOT_CAN_NODES];
    uint32_t watchdog_faults;
} sim_drives;

/* keys: the bus's (robot_can_keys_load). Frames sealed before now minus
 * ROBOT_CAN_FV_SKEW_US are never accepted. */
void sim_drives_init(sim_drives *dr, const robot_can_keys *keys, const double pos[ROBOT_CAN_NODES]);
/* Feeds one received frame; returns 1 for a SYNC (reply with state frames). */
int sim_drives_on_frame(sim_drives *dr, const struct canfd_frame *f, int64_t now_ns);
/* Holds every node whose watchdog expired at its measured position pos. */
void sim_drives_watchdog(sim_drives *dr, const double pos[ROBOT_CAN_NODES], int64_t now_ns);
/* State frames of all nodes (measured pos, vel) into out; returns the count. */
int sim_drives_state_frames(sim_drives *dr, const double pos[ROBOT_CAN_NODES],
                            const double vel[ROBOT_CAN_NODES], int grasped, struct canfd_frame *out);
/* EMCY frames due (one per new fault); returns the count. */
int sim_drives_emcy_frames(sim_drives *dr, struct canfd_frame *out);
/* Each node's heartbeat (NMT state, the full FV: a receiver resyncs from it) into out; returns the count. */
int sim_drives_heartbeat_frames(sim_drives *dr, struct canfd_frame *out);
int sim_drives_any_fault(const sim_drives *dr);

/* ---- ray casts (sim/mesh_rays.cpp): Embree over every geom the camera sees,
 * and the reference it replaced, mj_ray plus a BVH per object mesh ---- */
#define SIM_MESH_GROUP 3 /* geom group of the object meshes: mj_ray skips them */
typedef struct sim_mesh_rays sim_mesh_rays;
/* NULL when out of memory, Embree fails or a visible geom is a height field. */
sim_mesh_rays *sim_mesh_rays_create(const mjModel *m);
void sim_mesh_rays_free(sim_mesh_rays *r);
/* The reference's mesh part, after mj_ray: updates *dist, *geom, normal when a mesh is nearer. */
void sim_mesh_rays_cast(const sim_mesh_rays *r, const mjModel *m, const mjData *d, const double origin[3],
                        const double dir[3], double *dist, int *geom, double normal[3]);
/* Embree: moves the scene to the poses of d (kept until the next update), then
 * casts n rays from origin along unit dirs[n][3]: dist (m, <= 0 none), geom
 * (-1 none), world normal of mesh hits (0 0 0 for primitives). */
void sim_mesh_rays_update(sim_mesh_rays *r, const mjData *d);
void sim_mesh_rays_cast_all(const sim_mesh_rays *r, const double origin[3], const double *dirs, size_t n,
                            float *dist, int *geom, float *normal);

/* ---- depth camera ---- */
typedef enum sim_cast { SIM_CAST_EMBREE = 0, SIM_CAST_REFERENCE = 1 } sim_cast;
typedef struct sim_camera_rect {
    int32_t u0, u1, v0, v1; /* pixels [u0, u1) x [v0, v1) */
} sim_camera_rect;
typedef struct sim_camera {
    hdp_depth_camera cam;
    double R[9], t[3];        /* camera to world (camera x right, y down, z forward) */
    double *cam_dir, *dir;    /* [h][w][3] each pixel's ray, in the camera and the world frame */
    float *hit_dist;          /* [h][w] metres along each ray, <= 0: no hit */
    float *hit_normal;        /* [h][w][3] world-frame normal of mesh hits; 0 0 0: from the neighbours */
    int *hit_geom;            /* [h][w] */
    float *xyz;               /* [h][w][3] world-frame returns (those in the region of interest, once set) */
    float *depth;             /* [h][w] measured depth (m), 0: no return */
    size_t n;                 /* returns in xyz */
    sim_mesh_rays *rays;
    sim_cast cast;            /* SIM_CAST_EMBREE unless set after init */
    int threads;              /* rows are cast and measured by this many threads at once (2 after init) */
    size_t *chunk_n;          /* returns of each SIM_CAMERA_CHUNK_ROWS rows in the last render */
    int roi_set;              /* 1 after sim_camera_set_roi */
    double roi_lo[3], roi_hi[3]; /* the region of interest (world frame, m) */
    float *roi_enter, *roi_exit; /* [h][w] metres along each ray into and out of it; exit < 0: it misses */
    uint32_t *cast_u0, *cast_u1; /* [h] the pixels [u0, u1) of each row a region's render casts */
    int render_all;           /* 1: the next renders cast and measure every pixel (for pictures) */
    int reuse_hits;           /* 1 (after init): an Embree render keeps the last hits of pixels no moving geom reaches */
    int *moving;              /* the geoms of bodies not welded to the world (sim_camera_bind) */
    int nmoving;
    sim_camera_rect *rect, *rect_before; /* [nmoving] the pixels each can cover, this render and the one before */
    int have_before;          /* 1: rect_before is the last Embree render's, with the same box */
    int before_cast_all;      /* 1: that render cast every pixel, 0: the box's spans */
    size_t *chunk_cast;       /* rays cast for each SIM_CAMERA_CHUNK_ROWS rows in the last render */
    size_t cast_n;            /* rays the last render cast */
} sim_camera;
#define SIM_CAMERA_MAX_THREADS 8
#define SIM_CAMERA_CHUNK_ROWS 8 /* rows a thread takes at a time */

/* The work cell's main camera (ROBOT_WC_CAM_*), or one at eye looking at target (world frame, metres). */
int sim_camera_init(sim_camera *c, uint32_t width_px, uint32_t height_px);
int sim_camera_init_at(sim_camera *c, uint32_t width_px, uint32_t height_px, const double eye[3],
                       const double target[3]);
/* Builds the mesh ray caster of model m (once per model). */
int sim_camera_bind(sim_camera *c, const mjModel *m);
void sim_camera_free(sim_camera *c);
/* The region of interest: the box [lo, hi] (world frame, metres). From then
 * on a render returns only the points inside it (xyz, n), and casts and
 * measures only the pixels whose return could fall in it: a return lies on
 * its pixel's ray, within hdp_depth_error_bound_m of the true hit. The
 * returns are those of a full render kept to the box, bit for bit. 0, or -1
 * when out of memory or the box is empty or not finite. */
int sim_camera_set_roi(sim_camera *c, const double lo[3], const double hi[3]);
/* The work cell's: ROBOT_WC_ROI_*, 2 cm wider, from 5 cm under the table top. */
int sim_camera_set_workcell_roi(sim_camera *c);
/* Casts the pixels in the data d (kinematics done) and applies the sensor
 * model; the same returns with either cast up to float rounding. Every
 * pixel without a region of interest or with render_all set; else those of
 * sim_camera_set_roi, and the other pixels have no hit and no depth. With
 * Embree and reuse_hits, a pixel that the bounding sphere of no moving geom
 * covers, in this render or the one before, keeps the hit the render before
 * cast: the static geoms never move, so it is the same hit, bit for bit. */
void sim_camera_render(sim_camera *c, const mjModel *m, const mjData *d, uint64_t frame);
/* A Lambert-shaded picture and a depth picture of the last render (PNG). */
int sim_camera_write_png(const sim_camera *c, const mjModel *m, const char *scene_path,
                         const char *depth_path);

#endif
