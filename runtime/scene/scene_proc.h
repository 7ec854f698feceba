/* The scene process: scene clouds in, one cloud per object to the recognizer,
 * the object list out. */
#ifndef HDP_SCENE_SCENE_PROC_H
#define HDP_SCENE_SCENE_PROC_H

#include <lcm/lcm.h>
#include <signal.h>
#include <stdint.h>

#include "fusion.h"
#include "robot/auth_lcm.h"
#include "robot/scene.h"
#include "hdpmsg_result_t.h"

#define SCENE_MAX_TRACKS 32
#define SCENE_LCM_QUEUE 1024 /* results and teaches LCM holds between two handle calls: a flood
                              * of forged ones, refused at once, does not push out the real ones */
#define SCENE_LABEL_MAX 32
#define SCENE_MAX_POINTS 16384 /* hdpmsg_point_cloud_t.MAX_POINTS */

/* A track's second look (scene_look.c) */
typedef enum scene_look_state {
    SCENE_LOOK_NONE = 0,   /* one view was enough, or not answered yet */
    SCENE_LOOK_WANTED,     /* the first view was ambiguous: waiting for the side camera's frame */
    SCENE_LOOK_ASKED,      /* the side view is with the recognizer */
    SCENE_LOOK_DONE        /* named from the views it got */
} scene_look_state;

typedef struct scene_track {
    int32_t id;
    robot_scene_object box;
    char label[SCENE_LABEL_MAX];
    int8_t source;            /* hdpmsg_robot_object_t SOURCE_* */
    double score;
    int matched;              /* seen in the current frame */
    int hidden_frames;        /* frames in a row it was not seen (occluded by the arm, say) */
    int64_t pending;          /* the request id of its ask in flight, 0: none */
    scene_fusion fusion;      /* the answers of its views */
    uint32_t unknown_views;   /* of them, answered "unknown" (result_t.unknown) */
    double unknown_min;       /* the lowest result_t.unknown_score of them */
    scene_look_state look;
    int64_t look_since_us;    /* wall clock: when the look was wanted */
    char first_label[SCENE_LABEL_MAX]; /* the first view's answer alone */
    char best_label[SCENE_LABEL_MAX];  /* the fused answer, also when too unsure to name (label "") */
    double first_margin, margin;       /* nats: lead of the first view's answer, of the fused one */
    double first_confidence;           /* the first view's result_t.confidence (NaN: none) */
    int8_t side_teach_op;     /* the user taught or corrected it: the side camera's view is taught too (OP_*), 0: none */
    int64_t side_teach_since_us, side_teach_pending; /* wall clock of the user's teach; request id in flight */
    uint32_t n;               /* points in xyz (world frame) */
    float xyz[SCENE_MAX_POINTS][3];
} scene_track;

/* The default of look_margin_nats: 1 nat, a likelihood ratio of e between
 * the best two categories (with even priors, the best at most 73 % likely of
 * the two). See docs/robot.md "A second look". */
#define SCENE_LOOK_MARGIN_NATS 1.0
/* The default of commit_margin_nats: 0.06 nats, chosen on the selection
 * scenes (bench/control_bench seeds 101-120 with both answers off,
 * bench/control_calibrate --goal 0.025: the most right names with at most
 * half the goal's 5 % wrong, a margin for the selection's small sample) with
 * the learner's defaults of 2026-12-18 (docs/robot.md "When the robot asks"). */
#define SCENE_COMMIT_MARGIN_NATS 0.06
/* The default of commit_confidence: the robot names an object only when the
 * recognizer's calibrated confidence (result_t.confidence) is at least this,
 * else it asks "what is this?". Chosen on the selection scenes
 * (bench/control_bench seeds 101-120, a fresh model each, both rules off;
 * bench/control_calibrate --confidence): the most right names with at most
 * 5 % wrong and at most 10 % of the never-taught category's objects named
 * (docs/robot.md "When the robot asks"). */
#define SCENE_COMMIT_CONFIDENCE 0.6461
/* A segment of the side camera is a track's object when its box centre is
 * within this of the track's, horizontally, and its height within
 * SCENE_LOOK_HEIGHT_TOL_M (tests/robot/test_fusion.c). */
#define SCENE_LOOK_RADIUS_M 0.04
#define SCENE_LOOK_HEIGHT_TOL_M 0.02

typedef struct scene_proc_config {
    const char *lcm_url;      /* ROBOT_LCM_URL by default */
    const char *cloud_url;    /* the camera's multicast group */
    double result_timeout_s;  /* wait for each recognizer answer */
    double look_margin_nats;  /* a first view whose best category leads the second by less is ambiguous:
                                 the side camera is asked for another view; 0: never */
    double look_timeout_s;    /* a look not answered by then: named from the first view */
    double commit_margin_nats; /* a fused answer leading the second category by less is not given:
                                  the robot asks "what is this?" instead; 0: always named */
    double commit_confidence;  /* > 0: the confidence rule instead (scene_fusion_say_sure): a fused answer
                                  no view was this sure of (result_t.confidence) is not given; and a
                                  first view less sure than this gets a second look. 0: the margin rule */
    int teach_side_view;      /* 1: a view the user teaches or corrects is taught from the side camera too,
                                 so that the model knows the objects as the second look sees them */
    const char *key;          /* the scene's key file; NULL = $HDP_KEY (robot/auth.h) */
    const char *keyring;      /* NULL = $HDP_KEYRING, else the keyring beside the key */
} scene_proc_config;

void scene_proc_config_default(scene_proc_config *c);

typedef struct scene_proc {
    scene_proc_config cfg;
    lcm_t *lcm, *lcm_rec, *lcm_cloud; /* objects and teach; recognizer requests and results; clouds */
    robot_auth auth;          /* every message in and out is sealed; those that fail are refused */
    robot_auth_sub *subs[4];  /* results, teach, main and side clouds */
    int32_t looks, side_taught; /* look requests sent; side views taught */
    robot_scene_params params;
    scene_track tracks[SCENE_MAX_TRACKS];
    int ntracks;
    int32_t next_id, frame, applied_seq, asked, taught;
    int64_t utime, capture_us, cloud_published_us, client_id, request_id;
    double cam_R[9], cam_t[3];
    int have_result;          /* the answer to request_id has arrived */
    int pending;              /* asks in flight */
    int64_t asks_served_us;   /* the recognizer's time on this frame's asks (result_t.elapsed_us), summed */
    int8_t result_status;
    char result_label[SCENE_LABEL_MAX];
    double result_score;
    volatile sig_atomic_t stop;
    float *seg_xyz;           /* segmentation output, [cap][3] */
    size_t seg_cap;
} scene_proc;

/* Publishes the points xyz[n][3] (world frame; evenly thinned to the
 * request's bound) in the frame of the camera at (R, t), as op with label;
 * returns the request id, 0 when it could not be sent. */
int64_t scene_send_view(scene_proc *p, const float (*xyz)[3], size_t n, const double R[9], const double t[3],
                        int8_t op, const char *label);
/* Handles the recognizer's answers until no ask is pending or the timeout. */
void scene_wait_pending(scene_proc *p);
/* Wall-clock microseconds since the Unix epoch. */
int64_t scene_wall_us(void);
/* The views' record, then the object list. */
void scene_publish_objects(scene_proc *p);

/* scene_look.c: the answer to a track's ask (any status) goes into its views;
 * the track is named unless another view is wanted. */
void scene_look_on_answer(scene_proc *p, scene_track *t, const hdpmsg_result_t *r);
/* After each main camera frame: asks the side camera for a frame while a
 * track wants a look; names from its first view a track that waited longer
 * than look_timeout_s. */
void scene_look_after_frame(scene_proc *p);
/* The user taught or corrected track t (op): its side view is to be taught too. */
void scene_look_teach(scene_proc *p, scene_track *t, int8_t op);
/* Subscribes to the side camera's clouds; NULL when LCM refuses. */
robot_auth_sub *scene_look_subscribe(scene_proc *p);
/* Publishes the views' record of every named track (ROBOT_FUSION). */
void scene_look_publish(scene_proc *p);

int scene_proc_open(scene_proc *p, const scene_proc_config *cfg, char *err, size_t errlen);
int scene_proc_run(scene_proc *p);
void scene_proc_close(scene_proc *p);

#endif
