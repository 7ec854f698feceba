/* A second look (issue 14 item 5): the views of one tracked object are
 * associated by position in the world frame, and their recognizer answers
 * fused by summing each category's log-likelihood bound over the views (the
 * views taken as independent given the category: the joint log-likelihood).
 * No allocation, no I/O. */
#ifndef HDP_SCENE_FUSION_H
#define HDP_SCENE_FUSION_H

#include "robot/scene.h"

#define SCENE_FUSION_LABELS 16   /* hdpmsg_result_t.MAX_RANKED */
#define SCENE_FUSION_LABEL_MAX 32

typedef struct scene_fusion {
    int views;                   /* views added */
    int n;                       /* labels in label[] */
    char label[SCENE_FUSION_LABELS][SCENE_FUSION_LABEL_MAX];
    double sum_nats[SCENE_FUSION_LABELS]; /* summed log-likelihood bounds over the views that ranked it */
    int ranked_by[SCENE_FUSION_LABELS];   /* views that ranked it */
    double confidence[SCENE_FUSION_LABELS]; /* the highest result_t.confidence of the views that ranked it
                                               first (scene_fusion_note); NaN: none did */
} scene_fusion;

void scene_fusion_reset(scene_fusion *f);
/* Adds one view's answer: n labels (NUL-terminated, at most
 * SCENE_FUSION_LABEL_MAX - 1 bytes) with their scores in nats, any order.
 * Returns -1 (nothing added) when n is not in 1..SCENE_FUSION_LABELS, a label
 * is empty or repeated, a score is not finite, or the view has labels the
 * first did not (no room); else 0. */
int scene_fusion_add(scene_fusion *f, const char (*labels)[SCENE_FUSION_LABEL_MAX], const double *scores, int n);
/* The fused answer: the label of the highest sum among those ranked by every
 * view (one missing from a view's list, say beyond its MAX_RANKED, is out);
 * *margin_nats (may be NULL) gets its lead over the second, HUGE_VAL when
 * there is no second. -1 when no label was ranked by every view. */
int scene_fusion_best(const scene_fusion *f, double *margin_nats);
/* What the robot says of a track whose views' answers are f, unknown_views
 * of them "unknown" (result_t.unknown): SCENE_SAY_NAME (the fused answer,
 * *best its index), SCENE_SAY_NOVEL (every view said unknown) or
 * SCENE_SAY_UNSURE (the fused answer leads the second category by less than
 * commit_margin_nats, or no category was ranked by every view). *best (-1
 * when none) and *margin_nats (HUGE_VAL with no second) are set in every case. */
typedef enum scene_say { SCENE_SAY_NAME, SCENE_SAY_NOVEL, SCENE_SAY_UNSURE } scene_say;
scene_say scene_fusion_say(const scene_fusion *f, int unknown_views, double commit_margin_nats, int *best,
                           double *margin_nats);
/* Notes that a view added with label first carried confidence (result_t:
 * the calibrated probability that its label is right); a label not in f or
 * a confidence that is not a number is ignored. */
void scene_fusion_note(scene_fusion *f, const char *label, double confidence);
/* scene_fusion_say with the confidence rule (commit_confidence > 0): the
 * fused answer is named when some view that ranked it first was at least
 * commit_confidence sure of it, else SCENE_SAY_UNSURE ("what is this?");
 * SCENE_SAY_NOVEL as scene_fusion_say. Where no view carried a confidence
 * (a recognizer before result_t.confidence), the margin rule decides. */
scene_say scene_fusion_say_sure(const scene_fusion *f, int unknown_views, double commit_margin_nats,
                                double commit_confidence, int *best, double *margin_nats);
/* 1 when the answer so far is one view whose margin is below threshold_nats
 * (ambiguous: another view is wanted). */
int scene_fusion_ambiguous(const scene_fusion *f, double threshold_nats);

/* The tracker's rule (scene_proc.c): a segment of the next frame continues
 * a track when its centre is within SCENE_TRACK_RADIUS_M and its height within
 * SCENE_TRACK_HEIGHT_TOL_M. The height check keeps an object put where
 * another stood (swapped while hidden) from inheriting the old one's name;
 * the arm hides objects from the side, which leaves their height in view. */
#define SCENE_TRACK_RADIUS_M 0.03
#define SCENE_TRACK_HEIGHT_TOL_M 0.02

/* 1 when boxes a and b can be one object: centres within radius_m
 * horizontally and heights within height_tol_m. *dist_m (may be NULL) gets
 * the horizontal distance. The tracker (continuing a track in the next
 * frame) and the second look (finding a track in another camera) share it. */
int scene_same_object(const robot_scene_object *a, const robot_scene_object *b, double radius_m, double height_tol_m,
                      double *dist_m);
/* The object of objs[0..n) (segmented from another camera) that is the
 * tracked object box: the nearest box centre within radius_m horizontally
 * whose height is within height_tol_m of the track's; -1 when none. */
int scene_fusion_associate(const robot_scene_object *box, const robot_scene_object *objs, int n, double radius_m,
                           double height_tol_m);

#endif
