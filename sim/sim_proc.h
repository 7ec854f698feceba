/* The sim process: physics loop, CAN drive nodes, LCM, camera thread. */
#ifndef HDP_SIM_SIM_PROC_H
#define HDP_SIM_SIM_PROC_H

#include <lcm/lcm.h>
#include <pthread.h>
#include <signal.h>

#include "robot/auth_lcm.h"
#include "sim.h"

typedef struct sim_proc_config {
    const char *inventory;  /* mesh_export's inventory.tsv */
    const char *can_bus;    /* robot_can_open name, e.g. "auto:vcan0" */
    const char *lcm_url;    /* ROBOT_LCM_URL by default */
    const char *cloud_url;  /* the camera's own multicast group, for the heavy cloud stream */
    double camera_hz;       /* scene clouds per second; 0: no camera thread */
    int side_camera;        /* 1: the second fixed camera answers look requests (ROBOT_LOOK) */
    uint32_t width_px, height_px;
    double duration_s;      /* 0: until SIGTERM / SIGINT */
    const char *key;        /* the sim's key file; NULL = $HDP_KEY (robot/auth.h) */
    const char *keyring;    /* NULL = $HDP_KEYRING, else the keyring beside the key */
} sim_proc_config;

void sim_proc_config_default(sim_proc_config *c);

typedef struct sim_proc {
    sim_proc_config cfg;
    sim_object inv[SIM_MAX_OBJECTS];
    int ninv;
    sim_world w;
    sim_drives dr;
    robot_can_bus bus;
    lcm_t *lcm, *lcm_cam;
    robot_auth auth;        /* sim and look commands heard only when sealed by who may send them */
    robot_auth_sub *subs[2];
    pthread_mutex_t mu;
    pthread_t cam_thread;
    int cam_started;
    sim_camera cam;
    sim_camera side;        /* the second fixed camera, cast only when a look is asked for */
    int look_due;           /* a look request came since the last side frame */
    int32_t side_frame;
    mjData *dcam;           /* the cameras' copy of the geoms' poses (copy_geom_poses) */
    float **rows;           /* row pointers into a camera's returns for the LCM message */
    volatile sig_atomic_t stop;
    int32_t applied_seq, cloud_frame;
    char png_prefix[256];
    int png_due;
    int64_t t0_ns, now_ns;    /* start and simulated time, ns (CLOCK_MONOTONIC at the start) */
    uint32_t can_logged;      /* bit s: a refusal for reason s was logged (once each) */
} sim_proc;

int sim_proc_open(sim_proc *p, const sim_proc_config *cfg, char *err, size_t errlen);
/* Runs until p->stop is set or the configured duration has passed. */
int sim_proc_run(sim_proc *p);
void sim_proc_close(sim_proc *p);

#endif
