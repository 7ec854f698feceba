/* The sim process: a 500 Hz cycle (two 1 ms physics steps) paced by absolute
 * sleeps, the CAN drive nodes, LCM commands and state, and a camera thread that
 * ray-casts a copy of the world at the configured rate, from the second
 * camera too in the frame after a look request (ROBOT_LOOK). */
#define _GNU_SOURCE
#include "sim_proc.h"

#include <math.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hdpmsg_robot_look_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "robot/auth.h"
#include "robot/robot_lcm.h"
#include "robot/workcell.h"

#define CYCLE_NS 2000000LL
/* Simulated time advances one cycle per cycle. When the process was not run
 * for longer than this (the host took the CPU away: seen up to 100 ms on
 * the 2-core VM even when idle), the time lost is left out instead of being
 * caught up in a burst of cycles: the simulated world stands still while
 * the simulator does, as a real one would not stop, but the drives'
 * watchdog then measures the controller's silence, not the simulator's. */
#define MAX_LAG_NS 10000000LL
#define GRIPPER_OPEN_START 0.08 /* metres */

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

void sim_proc_config_default(sim_proc_config *c)
{
    c->inventory = "build/sim/meshes/inventory.tsv";
    c->can_bus = "auto:vcan0";
    c->lcm_url = ROBOT_LCM_URL;
    c->cloud_url = ROBOT_CLOUD_URL;
    c->camera_hz = 1.0;
    c->side_camera = 1;
    c->width_px = 640;
    c->height_px = 480;
    c->duration_s = 0;
    c->key = NULL;
    c->keyring = NULL;
}

static void measured(const sim_proc *p, double pos[ROBOT_CAN_NODES], double vel[ROBOT_CAN_NODES])
{
    sim_world_joints(&p->w, pos, vel);
    pos[ROBOT_CAN_NODES - 1] = sim_world_gripper_width(&p->w);
    vel[ROBOT_CAN_NODES - 1] = 0;
}

static void on_cmd(const robot_auth_msg *m, const hdpmsg_robot_sim_cmd_t *msg, void *user)
{
    (void)m;
    sim_proc *p = user;
    pthread_mutex_lock(&p->mu);
    int i = sim_world_find(&p->w, msg->name);
    if (msg->op == HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE && i >= 0)
        sim_world_place(&p->w, i, msg->pos[0], msg->pos[1], msg->yaw);
    else if (msg->op == HDPMSG_ROBOT_SIM_CMD_T_OP_PARK && i >= 0)
        sim_world_park(&p->w, i);
    else if (msg->op == HDPMSG_ROBOT_SIM_CMD_T_OP_TARGET)
        sim_world_set_target(&p->w, sim_world_target_at(&p->w, msg->name, msg->pos[0], msg->pos[1]));
    else if (msg->op == HDPMSG_ROBOT_SIM_CMD_T_OP_PNG) {
        snprintf(p->png_prefix, sizeof p->png_prefix, "%s", msg->path);
        p->png_due = 1;
    }
    if (msg->seq > p->applied_seq)
        p->applied_seq = msg->seq;
    pthread_mutex_unlock(&p->mu);
}

static void on_look(const robot_auth_msg *m, const hdpmsg_robot_look_t *msg, void *user)
{
    (void)m;
    sim_proc *p = user;
    if (msg->camera != HDPMSG_ROBOT_LOOK_T_CAMERA_SIDE || !p->cfg.side_camera)
        return;
    pthread_mutex_lock(&p->mu);
    p->look_due = 1;
    pthread_mutex_unlock(&p->mu);
}

static void publish_state(sim_proc *p)
{
    hdpmsg_robot_sim_object_t objs[SIM_MAX_OBJECTS];
    hdpmsg_robot_sim_state_t s;
    memset(&s, 0, sizeof s);
    pthread_mutex_lock(&p->mu);
    s.utime = (p->now_ns - p->t0_ns) / 1000;
    sim_world_joints(&p->w, s.q, s.qd);
    s.gripper_width = sim_world_gripper_width(&p->w);
    s.fault = (int8_t)sim_drives_any_fault(&p->dr);
    s.watchdog_faults = (int32_t)p->dr.watchdog_faults;
    s.can_frames_rx = p->dr.rx.accepted + robot_can_rx_rejected_total(&p->dr.rx);
    s.can_frames_ok = p->dr.rx.accepted;
    s.can_frames_rejected = robot_can_rx_rejected_total(&p->dr.rx);
    s.cloud_frame = p->cloud_frame;
    s.applied_cmd_seq = p->applied_seq;
    s.physics_recoveries = p->w.recoveries;
    s.n = p->w.nobj;
    for (int i = 0; i < p->w.nobj; i++) {
        const sim_object *o = &p->w.obj[i];
        objs[i].name = (char *)o->name;
        objs[i].label = (char *)o->label;
        memcpy(objs[i].pos, p->w.d->xpos + 3 * o->body, sizeof objs[i].pos);
        memcpy(objs[i].quat, p->w.d->xquat + 4 * o->body, sizeof objs[i].quat);
        memcpy(objs[i].size, o->size, sizeof objs[i].size);
        objs[i].grasped = (int8_t)(p->w.grasped == i);
    }
    s.objects = objs;
    pthread_mutex_unlock(&p->mu);
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_SIM_STATE", hdpmsg_robot_sim_state_t, &s);
    (void)rc; /* published again on the next step */
}

/* Camera c's returns in the work cell as a scene cloud on channel ch. */
static void publish_cloud(sim_proc *p, const sim_camera *c, const char *ch, int32_t frame, int64_t utime,
                          int64_t capture_us, int32_t seq)
{
    hdpmsg_robot_scene_cloud_t m;
    m.utime = utime;
    m.capture_us = capture_us;
    struct timespec wall;
    clock_gettime(CLOCK_REALTIME, &wall);
    m.published_us = (int64_t)wall.tv_sec * 1000000 + wall.tv_nsec / 1000;
    m.frame = frame;
    m.width_px = (int32_t)c->cam.width_px;
    m.height_px = (int32_t)c->cam.height_px;
    memcpy(m.camera_pos, c->t, sizeof m.camera_pos);
    memcpy(m.camera_rot, c->R, sizeof m.camera_rot);
    m.applied_cmd_seq = seq;
    m.n = (int32_t)c->n; /* the returns in the work cell's box (sim_camera_set_workcell_roi) */
    for (size_t i = 0; i < c->n; i++)
        p->rows[i] = c->xyz + 3 * i;
    m.xyz = p->rows;
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm_cam, ch, hdpmsg_robot_scene_cloud_t, &m);
    (void)rc; /* the next frame follows */
}

/* What the cameras read of the world: the geoms' poses. mj_copyData would
 * copy the whole mjData, about 376 MB here (the constraint stack for njmax
 * 3000), for 18 ms of every frame with the physics thread locked out. */
static void copy_geom_poses(const mjModel *m, mjData *to, const mjData *from)
{
    memcpy(to->geom_xpos, from->geom_xpos, 3 * (size_t)m->ngeom * sizeof *to->geom_xpos);
    memcpy(to->geom_xmat, from->geom_xmat, 9 * (size_t)m->ngeom * sizeof *to->geom_xmat);
}

/* The main camera's last render as PREFIX_scene.png and PREFIX_depth.png. */
static void write_pictures(const sim_proc *p, const char *prefix)
{
    char a[300], b[300];
    snprintf(a, sizeof a, "%s_scene.png", prefix);
    snprintf(b, sizeof b, "%s_depth.png", prefix);
    if (sim_camera_write_png(&p->cam, p->w.m, a, b) != 0)
        fprintf(stderr, "sim: cannot write %s\n", a);
}

static void *camera_main(void *arg)
{
    sim_proc *p = arg;
    int64_t period = (int64_t)(1e9 / p->cfg.camera_hz), next = now_ns();
    while (!p->stop) {
        next += period;
        struct timespec ts = {next / 1000000000LL, next % 1000000000LL};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        char prefix[256] = "";
        pthread_mutex_lock(&p->mu);
        copy_geom_poses(p->w.m, p->dcam, p->w.d);
        int32_t seq = p->applied_seq, frame = ++p->cloud_frame;
        int64_t utime = (p->now_ns - p->t0_ns) / 1000;
        struct timespec wall;
        clock_gettime(CLOCK_REALTIME, &wall);
        if (p->png_due)
            memcpy(prefix, p->png_prefix, sizeof prefix);
        p->png_due = 0;
        const int look = p->look_due;
        p->look_due = 0;
        pthread_mutex_unlock(&p->mu);
        const int64_t capture_us = (int64_t)wall.tv_sec * 1000000 + wall.tv_nsec / 1000;
        p->cam.render_all = prefix[0] != 0; /* a picture shows the whole view */
        sim_camera_render(&p->cam, p->w.m, p->dcam, (uint64_t)frame);
        publish_cloud(p, &p->cam, "ROBOT_SCENE_CLOUD", frame, utime, capture_us, seq);
        if (look) { /* the same instant from the second camera */
            sim_camera_render(&p->side, p->w.m, p->dcam, (uint64_t)frame);
            publish_cloud(p, &p->side, "ROBOT_SCENE_CLOUD_SIDE", ++p->side_frame, utime, capture_us, seq);
        }
        if (prefix[0]) /* after publishing: a picture for people is no part of the capture */
            write_pictures(p, prefix);
    }
    return NULL;
}

ROBOT_AUTH_DECODED(on_cmd_msg, hdpmsg_robot_sim_cmd_t, on_cmd)
ROBOT_AUTH_DECODED(on_look_msg, hdpmsg_robot_look_t, on_look)

static void auth_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "sim: %s\n", line);
}

/* The drives' CAN side: their keys (the feedback principal's, derived as
 * docs/can-protocol.md says) and the bus. */
static int open_can(sim_proc *p, const sim_proc_config *cfg, const double *pos, char *err, size_t errlen)
{
    robot_can_keys keys;
    char why[240];
    if (robot_can_keys_open(&keys, cfg->key, cfg->keyring, ROBOT_RIGHT_FEEDBACK, why, sizeof why) != ROBOT_CAN_OK) {
        snprintf(err, errlen, "CAN keys: %s", why);
        return -1;
    }
    sim_drives_init(&p->dr, &keys, pos);
    sodium_memzero(&keys, sizeof keys);
    /* Power-on: every drive holds until the master resets it (CiA 402's fault
     * state), so that a controller still streaming the trajectory it sent the
     * previous sim cannot make the arm jump to it (seen at up to 3.6 rad/s). */
    memset(p->dr.fault, 1, sizeof p->dr.fault);
    robot_can_status cs = robot_can_open(&p->bus, cfg->can_bus, ROBOT_CAN_SIDE_DRIVES);
    if (cs != ROBOT_CAN_OK) {
        snprintf(err, errlen, "CAN bus %s: %s", cfg->can_bus, robot_can_status_str(cs));
        return -1;
    }
    return 0;
}

int sim_proc_open(sim_proc *p, const sim_proc_config *cfg, char *err, size_t errlen)
{
    memset(p, 0, sizeof *p);
    p->cfg = *cfg;
    const double home[ROBOT_UR5E_DOF] = ROBOT_WC_HOME_Q;
    if (sim_read_inventory(cfg->inventory, p->inv, SIM_MAX_OBJECTS, &p->ninv, err, errlen) != 0 ||
        sim_world_load(&p->w, p->inv, p->ninv, home, err, errlen) != 0)
        return -1;
    double pos[ROBOT_CAN_NODES] = {0}, vel[ROBOT_CAN_NODES];
    measured(p, pos, vel);
    pos[ROBOT_CAN_NODES - 1] = GRIPPER_OPEN_START;
    if (open_can(p, cfg, pos, err, errlen) != 0)
        return -1;
    robot_auth_why why;
    if (robot_auth_start(&p->auth, cfg->key, cfg->keyring, &why) != ROBOT_AUTH_E_OK) {
        snprintf(err, errlen, "%s", why.text);
        return -1;
    }
    p->auth.log = auth_log;
    p->lcm = lcm_create(cfg->lcm_url);
    p->lcm_cam = lcm_create(cfg->cloud_url);
    if (!p->lcm || !p->lcm_cam) {
        snprintf(err, errlen, "cannot open LCM %s", cfg->lcm_url ? cfg->lcm_url : "(default)");
        return -1;
    }
    const double eye2[3] = {ROBOT_WC_CAM2_X, ROBOT_WC_CAM2_Y, ROBOT_WC_CAM2_Z};
    const double look2[3] = {ROBOT_WC_CAM2_LOOK_X, ROBOT_WC_CAM2_LOOK_Y, ROBOT_WC_CAM2_LOOK_Z};
    if (sim_camera_init(&p->cam, cfg->width_px, cfg->height_px) != 0 || sim_camera_bind(&p->cam, p->w.m) != 0 ||
        sim_camera_init_at(&p->side, cfg->width_px, cfg->height_px, eye2, look2) != 0 ||
        sim_camera_bind(&p->side, p->w.m) != 0 || sim_camera_set_workcell_roi(&p->cam) != 0 ||
        sim_camera_set_workcell_roi(&p->side) != 0 || !(p->dcam = mj_makeData(p->w.m))) {
        snprintf(err, errlen, "camera: bad size or out of memory");
        return -1;
    }
    p->rows = malloc((size_t)cfg->width_px * cfg->height_px * sizeof *p->rows);
    if (!p->rows) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    if (!(p->subs[0] = robot_auth_subscribe(&p->auth, p->lcm, "ROBOT_SIM_CMD", 0, on_cmd_msg, p)) ||
        !(p->subs[1] = robot_auth_subscribe(&p->auth, p->lcm, "ROBOT_LOOK", 0, on_look_msg, p))) {
        snprintf(err, errlen, "cannot subscribe on LCM");
        return -1;
    }
    for (int i = 0; i < 2; i++) /* a flood of forged ones, refused at once, pushes out no real one */
        lcm_subscription_set_queue_capacity(p->subs[i]->sub, 1024);
    pthread_mutex_init(&p->mu, NULL);
    p->t0_ns = p->now_ns = now_ns();
    if (cfg->camera_hz <= 0)
        return 0; /* the camera is off */
    if (pthread_create(&p->cam_thread, NULL, camera_main, p) != 0) {
        snprintf(err, errlen, "cannot start the camera thread");
        return -1;
    }
    p->cam_started = 1;
    return 0;
}

static void send_all(sim_proc *p, const struct canfd_frame *f, int n)
{
    for (int i = 0; i < n; i++)
        robot_can_send(&p->bus, &f[i]); /* no listener yet is not an error for a drive */
}

static void heartbeat(sim_proc *p)
{
    struct canfd_frame f[ROBOT_CAN_NODES];
    send_all(p, f, sim_drives_heartbeat_frames(&p->dr, f));
}

/* The first refusal of each reason goes to the log; all are counted
 * (ROBOT_SIM_STATE's can_frames_rejected, and the log line at the end). */
static void log_refusal(sim_proc *p, const robot_can_rx *before)
{
    for (int s = 1; s < ROBOT_CAN_STATUS_COUNT; s++)
        if (p->dr.rx.rejected[s] > before->rejected[s] && !(p->can_logged & (1u << s))) {
            p->can_logged |= 1u << s;
            fprintf(stderr, "sim: the drives refused a CAN frame: %s (further refusals are counted, not logged)\n",
                    robot_can_status_str((robot_can_status)s));
        }
}

/* One 2 ms cycle: CAN in, watchdog, physics, CAN out. */
static void cycle(sim_proc *p)
{
    struct canfd_frame f, out[ROBOT_CAN_NODES];
    double pos[ROBOT_CAN_NODES], vel[ROBOT_CAN_NODES];
    pthread_mutex_lock(&p->mu);
    p->now_ns += CYCLE_NS;
    const robot_can_rx before = p->dr.rx;
    while (robot_can_recv(&p->bus, &f, 0) == ROBOT_CAN_OK) {
        if (sim_drives_on_frame(&p->dr, &f, p->now_ns)) {
            measured(p, pos, vel);
            send_all(p, out, sim_drives_state_frames(&p->dr, pos, vel, p->w.grasped >= 0, out));
        }
    }
    if (robot_can_rx_rejected_total(&p->dr.rx) != robot_can_rx_rejected_total(&before))
        log_refusal(p, &before);
    measured(p, pos, vel);
    sim_drives_watchdog(&p->dr, pos, p->now_ns);
    send_all(p, out, sim_drives_emcy_frames(&p->dr, out));
    int recoveries = p->w.recoveries;
    for (int k = 0; k < (int)(CYCLE_NS / (SIM_TIMESTEP_S * 1e9) + 0.5); k++)
        sim_world_step(&p->w, p->dr.q, p->dr.v, p->dr.q[ROBOT_CAN_NODES - 1]);
    if (p->w.recoveries != recoveries)
        fprintf(stderr, "sim: a physics step blew up (object %s) and was undone (%d so far)\n",
                p->w.bad_object >= 0 ? p->w.obj[p->w.bad_object].name : "none", p->w.recoveries);
    pthread_mutex_unlock(&p->mu);
}

int sim_proc_run(sim_proc *p)
{
    int64_t next = now_ns(), end = p->cfg.duration_s > 0 ? next + (int64_t)(p->cfg.duration_s * 1e9) : 0;
    for (uint64_t k = 0; !p->stop && (!end || next < end); k++) {
        if (k % 50 == 0)
            heartbeat(p); /* first: its full FV resyncs a controller before the first STATE */
        cycle(p);
        if (k % 50 == 0)
            publish_state(p);
        while (lcm_handle_timeout(p->lcm, 0) > 0)
            ;
        next += CYCLE_NS;
        struct timespec ts = {next / 1000000000LL, next % 1000000000LL};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        const int64_t lag = now_ns() - next;
        if (lag > MAX_LAG_NS) {
            next += lag; /* left out of simulated time */
            if (end)
                end += lag;
        }
    }
    return 0;
}

/* What the drives refused, by reason, for the log (and the security bench). */
static void log_can_counts(const sim_proc *p)
{
    const robot_can_rx *rx = &p->dr.rx;
    fprintf(stderr, "sim: CAN frames accepted %u refused %u", rx->accepted, robot_can_rx_rejected_total(rx));
    for (int s = 1; s < ROBOT_CAN_STATUS_COUNT; s++)
        if (rx->rejected[s])
            fprintf(stderr, "; %s %u", robot_can_status_str((robot_can_status)s), rx->rejected[s]);
    fprintf(stderr, "\n");
}

void sim_proc_close(sim_proc *p)
{
    p->stop = 1;
    if (p->t0_ns)
        log_can_counts(p);
    if (p->cam_started)
        pthread_join(p->cam_thread, NULL);
    if (p->dcam)
        mj_deleteData(p->dcam);
    free(p->rows);
    sim_camera_free(&p->cam);
    sim_camera_free(&p->side);
    char summary[300];
    robot_auth_summary(&p->auth, summary, sizeof summary);
    fprintf(stderr, "sim: messages %s\n", summary);
    for (int i = 0; i < 2; i++)
        if (p->lcm && p->subs[i])
            robot_auth_unsubscribe(p->lcm, p->subs[i]);
    if (p->lcm)
        lcm_destroy(p->lcm);
    if (p->lcm_cam)
        lcm_destroy(p->lcm_cam);
    robot_can_close(&p->bus);
    sim_world_free(&p->w);
}
