/* The scene process: each scene cloud is segmented (table plane removed,
 * Euclidean clusters); objects are tracked by position; every new object's
 * cloud goes to the recognizer as an ask, and a user's teach or correction of
 * an object goes to it as a teach or correct request with that object's
 * cloud. An ambiguous answer gets a second look from the side camera
 * (scene_look.c). The object list, with labels, is published after every frame. */
#define _GNU_SOURCE
#include "scene_proc.h"
#include "scene_cloud.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>
#include <unistd.h>

#include "hdpmsg_channels.h"
#include "hdpmsg_request_cloud_t.h"
#include "hdpmsg_result_t.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"
#include "hdpmsg_robot_teach_t.h"
#include "robot/robot_lcm.h"

#define MAX_SCENE_POINTS 307200 /* robot_scene_cloud_t.MAX_POINTS */

static hdpmsg_request_cloud_t request; /* 200 kB: not on the stack */

static int64_t clock_us(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t scene_wall_us(void) { return clock_us(CLOCK_REALTIME); }

/* A frame that asked: where its time went, on stderr (wall ms from the
 * cloud's publishing; the segmentation's thread CPU beside its wall), so
 * that a slow answer in a log shows whether it waited for the cloud, the
 * segmentation or the recognizer. */
static void frame_event(const scene_proc *p, int asks, int64_t seg_us, int64_t seg_cpu_us, int64_t answers_us,
                        int64_t start_us)
{
    fprintf(stderr, "scene: frame %d: %d asked; from the cloud's publishing: received %.1f ms, segmented in %.1f ms "
                    "(CPU %.1f), answered after %.1f ms more (the recognizer's time on them %.1f ms)\n",
            p->frame, asks, (double)(start_us - p->cloud_published_us) / 1000.0, (double)seg_us / 1000.0,
            (double)seg_cpu_us / 1000.0, (double)answers_us / 1000.0, (double)p->asks_served_us / 1000.0);
}

void scene_proc_config_default(scene_proc_config *c)
{
    c->lcm_url = ROBOT_LCM_URL;
    c->cloud_url = ROBOT_CLOUD_URL;
    c->result_timeout_s = 3.0; /* an unanswered ask is asked again with the next frame */
    c->look_margin_nats = SCENE_LOOK_MARGIN_NATS;
    c->look_timeout_s = 4.0;   /* 8 frames of the main camera at 2 Hz */
    c->commit_margin_nats = SCENE_COMMIT_MARGIN_NATS;
    c->commit_confidence = SCENE_COMMIT_CONFIDENCE;
    c->teach_side_view = 1;
}

static void on_result(const robot_auth_msg *m, const hdpmsg_result_t *r, void *user)
{
    (void)m;
    scene_proc *p = user;
    if (r->client_id != p->client_id)
        return;
    for (int i = 0; i < p->ntracks; i++) { /* an ask of recognise_new */
        scene_track *t = &p->tracks[i];
        if (t->pending != r->request_id)
            continue;
        t->pending = 0;
        p->pending--;
        p->asks_served_us += r->elapsed_us;
        scene_look_on_answer(p, t, r);
    }
    for (int i = 0; i < p->ntracks; i++) /* a side view taught (scene_look.c) */
        if (p->tracks[i].side_teach_pending == r->request_id) {
            p->tracks[i].side_teach_pending = 0;
            p->pending--;
            p->side_taught += r->status == HDPMSG_RESULT_T_STATUS_OK;
        }
    if (r->request_id != p->request_id)
        return;
    p->have_result = 1;
    p->result_status = r->status;
    snprintf(p->result_label, sizeof p->result_label, "%.31s", (const char *)r->label);
    p->result_score = r->n_ranked > 0 ? r->scores[0] : 0;
}

int64_t scene_send_view(scene_proc *p, const float (*xyz)[3], size_t n, const double R[9], const double t[3],
                        int8_t op, const char *label)
{
    memset(&request, 0, sizeof request);
    request.header.utime = scene_wall_us();
    request.header.client_id = p->client_id;
    request.header.request_id = ++p->request_id;
    request.header.op = op;
    snprintf((char *)request.header.label, sizeof request.header.label, "%s", label ? label : "");
    request.view.utime = p->utime;
    snprintf((char *)request.view.frame, sizeof request.view.frame, "camera");
    size_t stride = (n + SCENE_MAX_POINTS - 1) / SCENE_MAX_POINTS, k = 0;
    for (size_t i = 0; i < n && k < SCENE_MAX_POINTS; i += stride, k++) {
        double d[3] = {xyz[i][0] - t[0], xyz[i][1] - t[1], xyz[i][2] - t[2]};
        for (int a = 0; a < 3; a++) /* p_cam = R^T (p - t) */
            request.view.xyz[k][a] = (float)(R[a] * d[0] + R[3 + a] * d[1] + R[6 + a] * d[2]);
    }
    request.view.n = (int32_t)k;
    p->have_result = 0;
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm_rec, HDPMSG_CH_REQUEST_CLOUD, hdpmsg_request_cloud_t, &request);
    return rc == 0 ? p->request_id : 0;
}

/* The track's cloud, seen by the main camera. */
static int64_t send_request(scene_proc *p, const scene_track *t, int8_t op, const char *label)
{
    return scene_send_view(p, (const float(*)[3])t->xyz, t->n, p->cam_R, p->cam_t, op, label);
}

/* Handles the recognizer's answers until done(p) or the timeout. */
static void wait_results(scene_proc *p, int (*done)(const scene_proc *))
{
    double waited = 0;
    while (!done(p) && !p->stop && waited < p->cfg.result_timeout_s) {
        lcm_handle_timeout(p->lcm_rec, 100);
        waited += 0.1; /* an upper bound: each call waits at most 100 ms */
    }
}

static int have_result(const scene_proc *p) { return p->have_result; }
static int none_pending(const scene_proc *p) { return p->pending == 0; }

void scene_wait_pending(scene_proc *p) { wait_results(p, none_pending); }

/* Sends the track's cloud as op with label, waits for the answer; returns 1
 * when it came back OK. */
static int ask_recognizer(scene_proc *p, const scene_track *t, int8_t op, const char *label)
{
    if (!send_request(p, t, op, label))
        return 0;
    wait_results(p, have_result);
    return p->have_result && p->result_status == HDPMSG_RESULT_T_STATUS_OK;
}

/* Keeps at most SCENE_MAX_POINTS points, evenly spread. */
static void keep_points(scene_track *t, const float *xyz, size_t n)
{
    size_t stride = (n + SCENE_MAX_POINTS - 1) / SCENE_MAX_POINTS;
    t->n = 0;
    for (size_t i = 0; i < n && t->n < SCENE_MAX_POINTS; i += stride) {
        memcpy(t->xyz[t->n], xyz + 3 * i, 3 * sizeof(float));
        t->n++;
    }
}

/* The nearest track not yet matched in this frame that o can be
 * (scene_same_object: within SCENE_TRACK_RADIUS_M, height within SCENE_TRACK_HEIGHT_TOL_M). */
static scene_track *match(scene_proc *p, const robot_scene_object *o)
{
    scene_track *best = NULL;
    double best_m = SCENE_TRACK_RADIUS_M, d;
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (!t->matched && scene_same_object(&t->box, o, SCENE_TRACK_RADIUS_M, SCENE_TRACK_HEIGHT_TOL_M, &d) &&
            d < best_m) {
            best = t;
            best_m = d;
        }
    }
    return best;
}

/* A track made or dropped, on stderr with the wall clock and the frame, so
 * that a log says when an object was seen anew (and asked about again). */
static void track_event(const scene_proc *p, const scene_track *t, const robot_scene_object *o, const char *what)
{
    int64_t us = scene_wall_us();
    fprintf(stderr, "scene: %lld.%03lld s frame %d: %s track %d \"%s\" at %.3f %.3f, %.3f x %.3f x %.3f m\n",
            (long long)(us / 1000000), (long long)(us / 1000 % 1000), p->frame, what, t->id, t->label, o->center[0],
            o->center[1], 2 * o->half[0], 2 * o->half[1], 2 * o->half[2]);
}

/* New objects become tracks, seen ones are updated, ones not seen for
 * ROBOT_TRACK_KEEP_LISTS dropped. */
static void update_tracks(scene_proc *p, const robot_scene_object *objs, int n)
{
    for (int i = 0; i < p->ntracks; i++)
        p->tracks[i].matched = 0;
    for (int k = 0; k < n; k++) {
        scene_track *t = match(p, &objs[k]);
        if (!t && p->ntracks < SCENE_MAX_TRACKS) {
            t = &p->tracks[p->ntracks++];
            memset(t->label, 0, sizeof t->label);
            t->id = ++p->next_id;
            t->source = HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE;
            t->score = 0;
            scene_fusion_reset(&t->fusion);
            t->unknown_views = 0;
            t->unknown_min = HUGE_VAL;
            t->look = SCENE_LOOK_NONE;
            t->first_label[0] = 0;
            t->first_confidence = NAN;
            t->side_teach_op = 0;
            track_event(p, t, &objs[k], "new");
        }
        if (!t)
            continue;
        t->matched = 1;
        t->hidden_frames = 0;
        t->box = objs[k];
        keep_points(t, p->seg_xyz + 3 * objs[k].first, objs[k].n);
    }
    int w = 0;
    for (int i = 0; i < p->ntracks; i++) {
        if (!p->tracks[i].matched && ++p->tracks[i].hidden_frames > ROBOT_TRACK_KEEP_LISTS) {
            track_event(p, &p->tracks[i], &p->tracks[i].box, "dropped");
            continue;
        }
        if (w != i)
            p->tracks[w] = p->tracks[i];
        w++;
    }
    p->ntracks = w;
}

/* Every new object's cloud to the recognizer at once, then the answers (it
 * works through them in turn; no round trip waits for the one before).
 * Returns how many were asked. */
static int recognise_new(scene_proc *p)
{
    p->asks_served_us = 0;
    p->pending = 0;
    for (int i = 0; i < p->ntracks && !p->stop; i++) {
        scene_track *t = &p->tracks[i];
        t->pending = 0;
        if (t->source != HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE || !t->matched || t->look != SCENE_LOOK_NONE)
            continue;
        if ((t->pending = send_request(p, t, HDPMSG_REQUEST_HEADER_T_OP_ASK, NULL)) != 0)
            p->pending++;
    }
    int asks = p->pending;
    wait_results(p, none_pending); /* an unanswered ask is asked again with the next frame */
    for (int i = 0; i < p->ntracks; i++)
        p->tracks[i].pending = 0;
    p->pending = 0;
    scene_look_after_frame(p);
    return asks;
}

void scene_publish_objects(scene_proc *p)
{
    scene_look_publish(p); /* first: a reader of the list finds its record already there */
    static hdpmsg_robot_object_t objs[SCENE_MAX_TRACKS];
    int n = 0;
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (!t->matched)
            continue; /* hidden: not in the list until seen again */
        hdpmsg_robot_object_t *o = &objs[n++];
        o->id = t->id;
        memcpy(o->centroid, t->box.centroid, sizeof o->centroid);
        memcpy(o->center, t->box.center, sizeof o->center);
        memcpy(o->half_extent, t->box.half, sizeof o->half_extent);
        o->yaw = t->box.yaw;
        o->label = t->label;
        o->source = t->source;
        o->score = t->score;
        o->points = (int32_t)t->n;
    }
    hdpmsg_robot_object_list_t list = {p->utime, p->capture_us, scene_wall_us(), p->cloud_published_us, p->frame,
                                       p->applied_seq, p->asked, p->taught, n, objs};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_OBJECTS", hdpmsg_robot_object_list_t, &list);
    (void)rc; /* the next frame publishes it again */
}

static void on_cloud(const robot_auth_msg *m, void *user)
{
    scene_proc *p = user;
    hdpmsg_robot_scene_cloud_t head, *c = &head;
    const float *flat;
    if (scene_cloud_decode(m->data, m->bytes, c, &flat) < 0)
        return; /* inconsistent: ignored */
    if ((size_t)c->n > p->seg_cap) {
        free(p->seg_xyz);
        p->seg_cap = (size_t)c->n;
        if (!(p->seg_xyz = malloc(3 * p->seg_cap * sizeof(float)))) {
            p->seg_cap = 0;
            return;
        }
    }
    robot_scene_object objs[SCENE_MAX_TRACKS];
    int n = 0;
    int64_t start_us = scene_wall_us(), cpu0_us = clock_us(CLOCK_THREAD_CPUTIME_ID);
    memcpy(p->params.viewpoint, c->camera_pos, sizeof p->params.viewpoint);
    if (robot_scene_segment(&p->params, flat, (size_t)c->n, p->seg_xyz, objs, SCENE_MAX_TRACKS, &n, NULL) != ROBOT_OK)
        n = 0;
    p->frame = c->frame;
    p->applied_seq = c->applied_cmd_seq;
    p->utime = c->utime;
    p->capture_us = c->capture_us;
    p->cloud_published_us = c->published_us;
    memcpy(p->cam_R, c->camera_rot, sizeof p->cam_R);
    memcpy(p->cam_t, c->camera_pos, sizeof p->cam_t);
    int64_t seg_us = scene_wall_us() - start_us, seg_cpu_us = clock_us(CLOCK_THREAD_CPUTIME_ID) - cpu0_us;
    update_tracks(p, objs, n);
    int asks = recognise_new(p);
    if (asks > 0)
        frame_event(p, asks, seg_us, seg_cpu_us, scene_wall_us() - start_us - seg_us, start_us);
    scene_publish_objects(p);
}

static void on_teach(const robot_auth_msg *msg, const hdpmsg_robot_teach_t *m, void *user)
{
    (void)msg;
    scene_proc *p = user;
    for (int i = 0; i < p->ntracks; i++) {
        scene_track *t = &p->tracks[i];
        if (t->id != m->object_id)
            continue;
        int8_t op = m->correct ? HDPMSG_REQUEST_HEADER_T_OP_CORRECT : HDPMSG_REQUEST_HEADER_T_OP_TEACH;
        if (ask_recognizer(p, t, op, m->label)) {
            snprintf(t->label, sizeof t->label, "%s", m->label);
            t->source = HDPMSG_ROBOT_OBJECT_T_SOURCE_USER;
            t->score = 0;
            p->taught++;
            scene_look_teach(p, t, op);
        }
        scene_publish_objects(p);
        return;
    }
}

ROBOT_AUTH_DECODED(on_result_msg, hdpmsg_result_t, on_result)
ROBOT_AUTH_DECODED(on_teach_msg, hdpmsg_robot_teach_t, on_teach)

static void auth_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "scene: %s\n", line);
}

int scene_proc_open(scene_proc *p, const scene_proc_config *cfg, char *err, size_t errlen)
{
    robot_auth_why why;
    memset(p, 0, sizeof *p);
    p->cfg = *cfg;
    if (robot_auth_start(&p->auth, cfg->key, cfg->keyring, &why) != ROBOT_AUTH_E_OK) {
        snprintf(err, errlen, "%s", why.text);
        return -1;
    }
    p->auth.log = auth_log;
    robot_scene_params_default(&p->params);
    p->client_id = ((int64_t)getpid() << 20) ^ (scene_wall_us() & 0xFFFFF);
    p->lcm = lcm_create(cfg->lcm_url);
    p->lcm_rec = lcm_create(cfg->lcm_url);
    p->lcm_cloud = lcm_create(cfg->cloud_url);
    if (!p->lcm || !p->lcm_rec || !p->lcm_cloud) {
        snprintf(err, errlen, "cannot open LCM");
        return -1;
    }
    p->subs[0] = robot_auth_subscribe(&p->auth, p->lcm_rec, HDPMSG_CH_RESULT, 0, on_result_msg, p);
    p->subs[1] = robot_auth_subscribe(&p->auth, p->lcm, "ROBOT_TEACH", 0, on_teach_msg, p);
    p->subs[2] = robot_auth_subscribe(&p->auth, p->lcm_cloud, "ROBOT_SCENE_CLOUD", 0, on_cloud, p);
    if (p->subs[1])
        lcm_subscription_set_queue_capacity(p->subs[1]->sub, SCENE_LCM_QUEUE);
    if (p->subs[0])
        lcm_subscription_set_queue_capacity(p->subs[0]->sub, SCENE_LCM_QUEUE);
    p->subs[3] = scene_look_subscribe(p);
    for (int i = 0; i < 4; i++)
        if (!p->subs[i]) {
            snprintf(err, errlen, "cannot subscribe on LCM");
            return -1;
        }
    lcm_subscription_set_queue_capacity(p->subs[2]->sub, 1); /* only the newest frame */
    return 0;
}

int scene_proc_run(scene_proc *p)
{
    /* the recognizer's channel too: results nobody waits for (late ones,
     * forged ones) are handled, and refused or dropped, as they come */
    lcm_t *each[3] = {p->lcm, p->lcm_cloud, p->lcm_rec};
    while (!p->stop) {
        fd_set fds;
        int top = 0;
        FD_ZERO(&fds);
        for (int i = 0; i < 3; i++) {
            int fd = lcm_get_fileno(each[i]);
            FD_SET(fd, &fds);
            top = fd > top ? fd : top;
        }
        struct timeval tv = {0, 200000};
        if (select(top + 1, &fds, NULL, NULL, &tv) <= 0)
            continue;
        for (int i = 0; i < 3; i++)
            if (FD_ISSET(lcm_get_fileno(each[i]), &fds))
                lcm_handle(each[i]);
    }
    return 0;
}

void scene_proc_close(scene_proc *p)
{
    char summary[300];
    robot_auth_summary(&p->auth, summary, sizeof summary);
    fprintf(stderr, "scene: messages %s\n", summary);
    lcm_t *of[4] = {p->lcm_rec, p->lcm, p->lcm_cloud, p->lcm_cloud};
    for (int i = 0; i < 4; i++)
        if (of[i] && p->subs[i])
            robot_auth_unsubscribe(of[i], p->subs[i]);
    if (p->lcm)
        lcm_destroy(p->lcm);
    if (p->lcm_rec)
        lcm_destroy(p->lcm_rec);
    if (p->lcm_cloud)
        lcm_destroy(p->lcm_cloud);
    free(p->seg_xyz);
}
