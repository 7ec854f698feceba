/* The controller process: the real-time loop thread and the task executor. */
#ifndef HDP_CONTROLLER_CTL_PROC_H
#define HDP_CONTROLLER_CTL_PROC_H

#include <lcm/lcm.h>
#include <pthread.h>
#include <signal.h>

#include "ctl.h"

#define CTL_MAX_OBJECTS 32

typedef struct ctl_proc_config {
    const char *can_bus;   /* robot_can_open name */
    const char *lcm_url;   /* ROBOT_LCM_URL by default */
    double speed;          /* fraction of the arm's speed and acceleration limits, (0, 1] */
    double duration_s;     /* 0: until SIGTERM */
    const char *stats_path; /* loop statistics as JSON at exit (may be NULL) */
    const char *key_path;     /* the controller principal's key file (robot_auth_paths: NULL when none) */
    const char *keyring_path; /* the cell's keyring */
} ctl_proc_config;

void ctl_proc_config_default(ctl_proc_config *c);

typedef struct ctl_proc {
    ctl_proc_config cfg;
    robot_can_bus bus;
    ctl_loop loop;
    pthread_t rt;
    int rt_started, rt_fifo;
    const char *offcpu_source; /* what the loop reads its off-CPU time from (ctl_offcpu_source) */
    volatile sig_atomic_t stop;
    lcm_t *lcm;
    ctl_seen seen[CTL_MAX_OBJECTS];
    int nseen;
    int32_t seen_frame;
    int64_t seen_capture_us; /* wall-clock capture time of the cloud of the latest list */
    int32_t task_id;
    char task_verb[16], task_label[CTL_LABEL_MAX];
    int task_due;
    char why[160];         /* what happened to the last object skipped */
    ctl_bin bin;           /* what the robot put in the bin (task "bin_emptied" empties it) */
} ctl_proc;

int ctl_proc_open(ctl_proc *p, const ctl_proc_config *cfg, char *err, size_t errlen);
int ctl_proc_run(ctl_proc *p);
void ctl_proc_close(ctl_proc *p);

#endif
