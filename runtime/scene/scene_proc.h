/* The scene process: scene clouds in, one cloud per object to the recognizer,
 * the object list out. */
#ifndef HDP_SCENE_SCENE_PROC_H
#define HDP_SCENE_SCENE_PROC_H

#include <lcm/lcm.h>
#include <signal.h>
#include <stdint.h>

#include "hdp/scene.h"

#define SCENE_MAX_TRACKS 32
#define SCENE_LABEL_MAX 32
#define SCENE_MAX_POINTS 16384 /* hdpmsg_point_cloud_t.MAX_POINTS */

typedef struct scene_track {
    int32_t id;
    hdp_scene_object box;
    char label[SCENE_LABEL_MAX];
    int8_t source;            /* hdpmsg_robot_object_t SOURCE_* */
    double score;
    int matched;              /* seen in the current frame */
    int hidden_frames;        /* frames in a row it was not seen (occluded by the arm, say) */
    int64_t pending;          /* the request id of its ask in flight, 0: none */
    uint32_t n;               /* points in xyz (world frame) */
    float xyz[SCENE_MAX_POINTS][3];
} scene_track;

typedef struct scene_proc_config {
    const char *lcm_url;      /* HDP_ROBOT_LCM_URL by default */
    const char *cloud_url;    /* the camera's multicast group */
    double result_timeout_s;  /* wait for each recognizer answer */
} scene_proc_config;

void scene_proc_config_default(scene_proc_config *c);

typedef struct scene_proc {
    scene_proc_config cfg;
    lcm_t *lcm, *lcm_rec, *lcm_cloud; /* objects and teach; recognizer requests and results; clouds */
    hdp_scene_params params;
    scene_track tracks[SCENE_MAX_TRACKS];
    int ntracks;
    int32_t next_id, frame, applied_seq, asked, taught;
    int64_t utime, capture_us, client_id, request_id;
    double cam_R[9], cam_t[3];
    int have_result;          /* the answer to request_id has arrived */
    int pending;              /* asks in flight */
    int8_t result_status;
    char result_label[SCENE_LABEL_MAX];
    double result_score;
    volatile sig_atomic_t stop;
    float *seg_xyz;           /* segmentation output, [cap][3] */
    size_t seg_cap;
} scene_proc;

int scene_proc_open(scene_proc *p, const scene_proc_config *cfg, char *err, size_t errlen);
int scene_proc_run(scene_proc *p);
void scene_proc_close(scene_proc *p);

#endif
