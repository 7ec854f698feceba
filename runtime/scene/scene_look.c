/* A second look (issue 14 item 5): a track whose first view is ambiguous
 * (its best category leads the second by less than look_margin_nats) is not
 * named yet; the side camera is asked for a frame (ROBOT_LOOK), the frame is
 * segmented, the track's object found in it by position in the world frame
 * (scene_fusion_associate), and that view asked too; the track is named by
 * the summed log-likelihoods of its two views (scene_fusion_best). When the
 * side camera does not answer, or does not see the object, the first view
 * names it; a track every view of which was answered "unknown" is unknown
 * (name_track). A view the user teaches or corrects is taught from the side
 * camera too (teach_side_view), in the same way. Every named track's record
 * goes out on ROBOT_FUSION. */
#define _GNU_SOURCE
#include "scene_proc.h"
#include "scene_cloud.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdpmsg_robot_fusion_list_t.h"
#include "hdpmsg_request_header_t.h"
#include "hdpmsg_robot_look_t.h"
#include "hdpmsg_robot_object_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"

#define NO_SECOND 1e300         /* robot_view_fusion_t: a margin with no second category */

/* Names t by the fused answer of its views (the first view's when they share
 * no label). t is unknown (no label, SOURCE_UNKNOWN: the robot asks the
 * person, and never acts on it) when every view was answered "unknown", or
 * when the fused answer leads the second category by less than
 * commit_margin_nats (unsure between two known ones: asking is cheaper than a
 * wrong name). t->best_label keeps the fused answer either way (ROBOT_FUSION). */
static void name_track(const scene_proc *p, scene_track *t)
{
    if (t->look != SCENE_LOOK_NONE)
        t->look = SCENE_LOOK_DONE;
    int best;
    const double level = p->cfg.commit_confidence;
    scene_say say = scene_fusion_say_sure(&t->fusion, (int)t->unknown_views, p->cfg.commit_margin_nats, level, &best,
                                          &t->margin);
    if (best < 0) { /* the views share no label: the first view's answer, by its own margin or confidence */
        t->margin = t->first_margin;
        const int sure = level > 0 && isfinite(t->first_confidence) ? t->first_confidence >= level
                                                                   : t->margin >= p->cfg.commit_margin_nats;
        if (say == SCENE_SAY_UNSURE && sure)
            say = SCENE_SAY_NAME;
    }
    snprintf(t->best_label, sizeof t->best_label, "%s", best >= 0 ? t->fusion.label[best] : t->first_label);
    t->score = best >= 0 ? t->fusion.sum_nats[best] : 0; /* kept when unknown (robot_object_t.score) */
    if (say != SCENE_SAY_NAME) {
        t->label[0] = '\0';
        t->source = HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN;
        return;
    }
    snprintf(t->label, sizeof t->label, "%s", t->best_label);
    t->source = HDPMSG_ROBOT_OBJECT_T_SOURCE_RECOGNIZER;
}

void scene_look_on_answer(scene_proc *p, scene_track *t, const hdpmsg_result_t *r)
{
    const int ok = r->status == HDPMSG_RESULT_T_STATUS_OK &&
                   scene_fusion_add(&t->fusion, (const char(*)[SCENE_FUSION_LABEL_MAX])r->ranked_labels, r->scores,
                                    r->n_ranked) == 0;
    p->asked += r->status == HDPMSG_RESULT_T_STATUS_OK;
    t->unknown_views += ok && r->unknown;
    if (ok) {
        t->unknown_min = fmin(t->unknown_min, r->unknown_score);
        scene_fusion_note(&t->fusion, (const char *)r->ranked_labels[0], r->confidence);
    }
    if (t->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_USER)
        return; /* taught meanwhile: the user's word stands */
    if (t->look == SCENE_LOOK_ASKED) { /* the side view's answer, or its failure */
        name_track(p, t);
        fprintf(stderr,
                "scene: object %d: first view %s by %.2f nats (confidence %.3f), side view %s by %.2f (confidence %.3f), "
                "fused %s by %.2f\n",
                t->id, t->first_label, t->first_margin, t->first_confidence, ok ? (const char *)r->label : "(none)",
                ok && r->n_ranked > 1 ? r->scores[0] - r->scores[1] : 0.0, ok ? r->confidence : NAN, t->label,
                t->margin);
        return;
    }
    if (!ok || t->fusion.views != 1)
        return; /* not answered: asked again with the next frame */
    int best = scene_fusion_best(&t->fusion, &t->first_margin);
    snprintf(t->first_label, sizeof t->first_label, "%s", best >= 0 ? t->fusion.label[best] : "");
    t->first_confidence = r->confidence;
    /* a view too unsure to name is worth a look too, whatever look_margin_nats says */
    const int confidence_rule = p->cfg.commit_confidence > 0 && isfinite(r->confidence);
    const double look_below = fmax(p->cfg.look_margin_nats, confidence_rule ? 0 : p->cfg.commit_margin_nats);
    const int unsure = confidence_rule && p->cfg.look_margin_nats > 0 && r->confidence < p->cfg.commit_confidence;
    if (unsure || (look_below > 0 && scene_fusion_ambiguous(&t->fusion, look_below))) {
        t->look = SCENE_LOOK_WANTED;
        t->look_since_us = scene_wall_us();
        return;
    }
    name_track(p, t);
}

static void request_look(scene_proc *p, int64_t now_us)
{
    hdpmsg_robot_look_t look = {now_us, HDPMSG_ROBOT_LOOK_T_CAMERA_SIDE};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_LOOK", hdpmsg_robot_look_t, &look);
    if (rc == 0)
        p->looks++;
}

void scene_look_teach(scene_proc *p, scene_track *t, int8_t op)
{
    if (!p->cfg.teach_side_view)
        return;
    t->side_teach_op = op;
    t->side_teach_since_us = scene_wall_us();
    request_look(p, t->side_teach_since_us);
}

static int timed_out(const scene_proc *p, int64_t since_us, int64_t now_us)
{
    return now_us - since_us > (int64_t)(p->cfg.look_timeout_s * 1e6);
}

void scene_look_after_frame(scene_proc *p)
{
    int wanted = 0;
    const int64_t now = scene_wall_us();
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (t->side_teach_op && timed_out(p, t->side_teach_since_us, now))
            t->side_teach_op = 0; /* the main camera's view stays taught */
        wanted |= t->side_teach_op != 0;
        if (t->look != SCENE_LOOK_WANTED)
            continue;
        if (timed_out(p, t->look_since_us, now))
            name_track(p, t); /* no side frame came: the first view names it */
        else
            wanted = 1;
    }
    if (wanted)
        request_look(p, now);
}

/* Teaches track t's object as the side camera's frame c sees it (objs[n]
 * segmented from it), when the user taught or corrected it before c's capture. */
static void side_teach(scene_proc *p, scene_track *t, const hdpmsg_robot_scene_cloud_t *c,
                       const robot_scene_object *objs, int n)
{
    if (!t->side_teach_op || t->side_teach_since_us > c->capture_us || !t->matched)
        return;
    int k = scene_fusion_associate(&t->box, objs, n, SCENE_LOOK_RADIUS_M, SCENE_LOOK_HEIGHT_TOL_M);
    if (k >= 0)
        t->side_teach_pending = scene_send_view(p, (const float(*)[3])(p->seg_xyz + 3 * objs[k].first), objs[k].n,
                                                c->camera_rot, c->camera_pos, t->side_teach_op, t->label);
    p->pending += t->side_teach_pending != 0;
    t->side_teach_op = 0;
}

/* The side camera's frame: each track wanting a look since before its
 * capture finds its object in it and asks the recognizer about that view. */
static void on_side_cloud(const robot_auth_msg *m, void *user)
{
    scene_proc *p = user;
    hdpmsg_robot_scene_cloud_t head, *c = &head;
    const float *flat;
    if (scene_cloud_decode(m->data, m->bytes, c, &flat) < 0)
        return; /* inconsistent: ignored */
    int due = 0;
    for (int i = 0; i < p->ntracks; i++)
        due += (p->tracks[i].look == SCENE_LOOK_WANTED && p->tracks[i].look_since_us <= c->capture_us) ||
               (p->tracks[i].side_teach_op && p->tracks[i].side_teach_since_us <= c->capture_us);
    if (!due)
        return; /* nothing to look at */
    if ((size_t)c->n > p->seg_cap) {
        float *grown = realloc(p->seg_xyz, 3 * (size_t)c->n * sizeof(float));
        if (!grown)
            return; /* the looks time out: named from their first views */
        p->seg_xyz = grown;
        p->seg_cap = (size_t)c->n;
    }
    robot_scene_params params = p->params;
    memcpy(params.viewpoint, c->camera_pos, sizeof params.viewpoint);
    robot_scene_object objs[SCENE_MAX_TRACKS];
    int n = 0;
    if (robot_scene_segment(&params, flat, (size_t)c->n, p->seg_xyz, objs, SCENE_MAX_TRACKS, &n, NULL) != ROBOT_OK)
        n = 0;
    p->pending = 0;
    for (int i = 0; i < p->ntracks; i++)
        side_teach(p, &p->tracks[i], c, objs, n);
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (t->look != SCENE_LOOK_WANTED || t->look_since_us > c->capture_us)
            continue;
        int k = scene_fusion_associate(&t->box, objs, n, SCENE_LOOK_RADIUS_M, SCENE_LOOK_HEIGHT_TOL_M);
        t->look = SCENE_LOOK_ASKED;
        if (k >= 0)
            t->pending = scene_send_view(p, (const float(*)[3])(p->seg_xyz + 3 * objs[k].first), objs[k].n,
                                         c->camera_rot, c->camera_pos, HDPMSG_REQUEST_HEADER_T_OP_ASK, NULL);
        if (t->pending)
            p->pending++;
        else
            name_track(p, t); /* not seen from the side (hidden, say): the first view names it */
    }
    scene_wait_pending(p);
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (t->look == SCENE_LOOK_ASKED) /* no answer in time */
            name_track(p, t);
        t->pending = 0;
        t->side_teach_pending = 0;
    }
    p->pending = 0;
    scene_publish_objects(p);
}

robot_auth_sub *scene_look_subscribe(scene_proc *p)
{
    robot_auth_sub *s = robot_auth_subscribe(&p->auth, p->lcm_cloud, "ROBOT_SCENE_CLOUD_SIDE", 0,
                                             on_side_cloud, p);
    if (s)
        lcm_subscription_set_queue_capacity(s->sub, 1);
    return s;
}

void scene_look_publish(scene_proc *p)
{
    static hdpmsg_robot_view_fusion_t v[SCENE_MAX_TRACKS];
    int n = 0;
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (!t->first_label[0] || (t->look != SCENE_LOOK_NONE && t->look != SCENE_LOOK_DONE))
            continue; /* not named by the recognizer yet */
        const int best = scene_fusion_best(&t->fusion, NULL);
        v[n++] = (hdpmsg_robot_view_fusion_t){t->id, (int8_t)t->fusion.views, (int8_t)(t->look == SCENE_LOOK_DONE),
                                              t->first_label, fmin(t->first_margin, NO_SECOND), t->best_label,
                                              fmin(t->margin, NO_SECOND), fmin(t->unknown_min, NO_SECOND),
                                              t->first_confidence,
                                              best >= 0 ? t->fusion.confidence[best] : t->first_confidence};
    }
    hdpmsg_robot_fusion_list_t list = {p->frame, n, v};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_FUSION", hdpmsg_robot_fusion_list_t, &list);
    (void)rc; /* the next frame publishes it again */
}
