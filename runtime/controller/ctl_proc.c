/* The controller process: a real-time thread runs the 500 Hz CAN loop with
 * absolute-time sleeps; the main thread takes LCM task commands and object
 * lists, plans each pick and place, and hands trajectories to the loop. */
#define _GNU_SOURCE
#include "ctl_proc.h"

#include <math.h>
#include <sched.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "offcpu.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_task_status_t.h"
#include "robot/auth.h"
#include "robot/robot_lcm.h"
#include "robot/workcell.h"

#define FINGER_SETTLE_MS 300
#define FINGER_POLL_MS 100
#define FINGER_WAIT_MS 6000
#define FINGER_STILL_M 0.0005
#define FRESH_WAIT_MS 90000 /* a fresh look took over 30 s with the 2-core VM at load 16 */
#define PUT_BACK_SEARCH_M 0.15 /* an unknown object this near one that moved, of its label, is it */
/* An object seen but not named yet (the scene process may be taking a second
 * look at it, up to its look_timeout_s of 4 s) may be of the task's label:
 * before a task is done, its name is waited for this long. */
#define NAMING_WAIT_MS 8000
#define ARRIVE_RAD 0.005   /* in position: every joint this near where its motion ends, */
#define ARRIVE_STILL_RAD_S 0.01 /* or every joint slower than this, three polls running */
#define ARRIVE_POLL_MS 20
#define ARRIVE_WAIT_MS 120000

static int64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

void ctl_proc_config_default(ctl_proc_config *c)
{
    c->can_bus = "auto:vcan0";
    c->lcm_url = ROBOT_LCM_URL;
    c->speed = 0.6;
    c->duration_s = 0;
    c->stats_path = NULL;
    c->key = NULL;
    c->keyring = NULL;
}

/* The loop: each wake reads the thread's run delay (about 1.2 us of CPU)
 * before the cycle; every steal tick (10 ms), after the cycle, the CPUs'
 * steal (about 9 us), so that a missed cycle can be told from one kept off
 * the CPU. */
static void *rt_main(void *arg)
{
    ctl_proc *p = arg;
    ctl_offcpu off;
    int64_t steal[CTL_STEAL_CPUS];
    ctl_offcpu_open(&off);
    p->offcpu_source = ctl_offcpu_source(&off);
    ctl_loop_set_steal_tick(&p->loop, off.stat_fd >= 0 ? off.tick_ns : 0);
    int64_t next = mono_ns(), steal_read = next - off.tick_ns;
    while (!p->stop) {
        next += CTL_PERIOD_NS;
        struct timespec ts = {next / 1000000000LL, next % 1000000000LL};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
        int64_t now = mono_ns();
        ctl_loop_record_wake(&p->loop, now, now - next, ctl_offcpu_run_delay_ns(&off), sched_getcpu());
        ctl_loop_cycle(&p->loop, now);
        if (off.stat_fd >= 0 && now - steal_read >= off.tick_ns) {
            int n = ctl_offcpu_steal_ns(&off, steal, CTL_STEAL_CPUS);
            ctl_loop_record_steal(&p->loop, steal_read = mono_ns(), steal, n);
        }
        if (now - next > 50 * CTL_PERIOD_NS) /* stalled (stopped process): start a new schedule */
            next = now;
    }
    ctl_offcpu_close(&off);
    atomic_store(&p->loop.stopped, 1);
    return NULL;
}

static void on_objects(const robot_auth_msg *msg, const hdpmsg_robot_object_list_t *m, void *user)
{
    (void)msg;
    ctl_proc *p = user;
    p->nseen = 0;
    for (int i = 0; i < m->n && p->nseen < CTL_MAX_OBJECTS; i++) {
        const hdpmsg_robot_object_t *o = &m->objects[i];
        ctl_seen *s = &p->seen[p->nseen++];
        s->o.id = o->id;
        memcpy(s->o.center, o->center, sizeof s->o.center);
        memcpy(s->o.half, o->half_extent, sizeof s->o.half);
        s->o.yaw = o->yaw;
        snprintf(s->label, sizeof s->label, "%s", o->label);
        s->source = o->source;
    }
    p->seen_frame = m->frame;
    p->seen_capture_us = m->capture_us;
}

static void on_task(const robot_auth_msg *msg, const hdpmsg_robot_task_cmd_t *m, void *user)
{
    (void)msg;
    ctl_proc *p = user;
    p->task_id = m->id;
    snprintf(p->task_verb, sizeof p->task_verb, "%s", m->verb);
    snprintf(p->task_label, sizeof p->task_label, "%s", m->label);
    p->task_due = 1;
}

ROBOT_AUTH_DECODED(on_objects_msg, hdpmsg_robot_object_list_t, on_objects)
ROBOT_AUTH_DECODED(on_task_msg, hdpmsg_robot_task_cmd_t, on_task)

static void auth_log(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "controller: %s\n", line);
}

/* The controller's LCM: object lists and tasks through the verifier. */
static int open_lcm(ctl_proc *p, const ctl_proc_config *cfg, char *err, size_t errlen)
{
    robot_auth_why why;
    if (robot_auth_start(&p->auth, cfg->key, cfg->keyring, &why) != ROBOT_AUTH_E_OK) {
        snprintf(err, errlen, "%s", why.text);
        return -1;
    }
    p->auth.log = auth_log;
    if (!(p->lcm = lcm_create(cfg->lcm_url)) ||
        !(p->subs[0] = robot_auth_subscribe(&p->auth, p->lcm, "ROBOT_OBJECTS", 0, on_objects_msg, p)) ||
        !(p->subs[1] = robot_auth_subscribe(&p->auth, p->lcm, "ROBOT_TASK", 0, on_task_msg, p))) {
        snprintf(err, errlen, "cannot open LCM");
        return -1;
    }
    /* Deep queues: a flood of forged messages, refused at once by the verifier,
     * must not push the legitimate ones out of LCM's queue before it (the
     * handlers only copy: the newest list wins). */
    lcm_subscription_set_queue_capacity(p->subs[0]->sub, CTL_LCM_QUEUE);
    lcm_subscription_set_queue_capacity(p->subs[1]->sub, CTL_LCM_QUEUE);
    return 0;
}

int ctl_proc_open(ctl_proc *p, const ctl_proc_config *cfg, char *err, size_t errlen)
{
    memset(p, 0, sizeof *p);
    p->cfg = *cfg;
    robot_can_keys keys;
    char why[240];
    if (robot_can_keys_open(&keys, cfg->key, cfg->keyring, ROBOT_RIGHT_DRIVE, why, sizeof why) != ROBOT_CAN_OK) {
        snprintf(err, errlen, "CAN keys: %s", why);
        return -1;
    }
    robot_can_status cs = robot_can_open(&p->bus, cfg->can_bus, ROBOT_CAN_SIDE_CONTROLLER);
    if (cs != ROBOT_CAN_OK) {
        snprintf(err, errlen, "CAN bus %s: %s", cfg->can_bus, robot_can_status_str(cs));
        return -1;
    }
    if (open_lcm(p, cfg, err, errlen) != 0)
        return -1;
    ctl_loop_init(&p->loop, &p->bus, &keys, 0.08);
    sodium_memzero(&keys, sizeof keys);
    mlockall(MCL_CURRENT | MCL_FUTURE); /* best effort: no page faults in the loop */
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    struct sched_param sp = {.sched_priority = 80};
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    pthread_attr_setschedparam(&attr, &sp);
    p->rt_fifo = pthread_create(&p->rt, &attr, rt_main, p) == 0;
    if (!p->rt_fifo && pthread_create(&p->rt, NULL, rt_main, p) != 0) { /* no real-time rights */
        pthread_attr_destroy(&attr);
        snprintf(err, errlen, "cannot start the control thread");
        return -1;
    }
    pthread_attr_destroy(&attr);
    p->rt_started = 1;
    return 0;
}

static void status(ctl_proc *p, int8_t state, int moved, int skipped, int rejected, const char *msg)
{
    hdpmsg_robot_task_status_t s = {p->task_id, state, moved, skipped, rejected, (char *)msg};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_TASK_STATUS", hdpmsg_robot_task_status_t, &s);
    (void)rc; /* a status is information: the task goes on either way */
}

/* Handles LCM for up to ms milliseconds (or until stop). */
static void pump(ctl_proc *p, int ms)
{
    int64_t end = mono_ns() + (int64_t)ms * 1000000LL;
    while (!p->stop && mono_ns() < end)
        lcm_handle_timeout(p->lcm, (int)fmax(1, (double)(end - mono_ns()) / 1e6));
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Waits for an object list from a cloud captured after now (the arm at rest
 * out of view): returns 0 or -1. */
static int fresh_objects(ctl_proc *p)
{
    int64_t since = wall_us();
    int64_t end = mono_ns() + FRESH_WAIT_MS * 1000000LL;
    while (!p->stop && mono_ns() < end && p->seen_capture_us <= since)
        lcm_handle_timeout(p->lcm, 50);
    return p->seen_capture_us > since ? 0 : -1;
}

static int unnamed_seen(const ctl_proc *p)
{
    for (int i = 0; i < p->nseen; i++)
        if (p->seen[i].source == HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE)
            return 1;
    return 0;
}

/* Fresh object lists until every object seen is named, or NAMING_WAIT_MS. */
static void wait_named(ctl_proc *p)
{
    int64_t end = mono_ns() + NAMING_WAIT_MS * 1000000LL;
    while (!p->stop && unnamed_seen(p) && mono_ns() < end && fresh_objects(p) == 0)
        ;
}

static int grasped(ctl_proc *p)
{
    ctl_state st;
    ctl_loop_read_state(&p->loop, &st);
    return (st.status[ROBOT_CAN_GRIPPER_NODE - 1] & ROBOT_CAN_ST_GRASPED) != 0;
}

/* The gripper's report judged against the commanded opening. */
static ctl_grasp_outcome grasp_now(ctl_proc *p, double width_cmd)
{
    ctl_state st;
    ctl_loop_read_state(&p->loop, &st);
    return ctl_grasp_judge(width_cmd, st.width, (st.status[ROBOT_CAN_GRIPPER_NODE - 1] & ROBOT_CAN_ST_GRASPED) != 0);
}

/* Waits until the measured opening stood still (FINGER_STILL_M over
 * FINGER_POLL_MS, three times in a row; at least FINGER_SETTLE_MS, at most
 * FINGER_WAIT_MS): a fixed wait judged fingers still closing as stopped by
 * something when the sim ran slower than real time. */
static void fingers_settle(ctl_proc *p)
{
    ctl_state st;
    ctl_loop_read_state(&p->loop, &st);
    double last = st.width;
    int still = 0;
    pump(p, FINGER_SETTLE_MS);
    for (int waited = FINGER_SETTLE_MS; waited < FINGER_WAIT_MS && still < 3 && !p->stop; waited += FINGER_POLL_MS) {
        pump(p, FINGER_POLL_MS);
        ctl_loop_read_state(&p->loop, &st);
        still = fabs(st.width - last) < FINGER_STILL_M ? still + 1 : 0;
        last = st.width;
    }
}

/* Waits until the arm is where trajectory t ends (the in-position window)
 * or has stopped short of it, at most ARRIVE_WAIT_MS: a motion is over for
 * the loop when its trajectory is, but the arm of a sim running slower than
 * real time (the emulated test guest, several times slower) is still on its
 * way; the next motion would cut the corner, and fingers closed or opened
 * before it arrives miss the object or drop it beside the bin. Returns -1
 * when a drive fault was seen since the loop had faults0 (the loop then
 * holds where the arm stood: it stopped, but short of the target), else 0. */
static int arm_arrives(ctl_proc *p, const robot_traj *t, uint_fast64_t faults0)
{
    double q_end[ROBOT_UR5E_DOF], qd_end[ROBOT_UR5E_DOF];
    robot_traj_eval(t, t->duration, q_end, qd_end);
    int still = 0;
    for (int waited = 0; waited < ARRIVE_WAIT_MS && still < 3 && !p->stop; waited += ARRIVE_POLL_MS) {
        ctl_state st;
        ctl_loop_read_state(&p->loop, &st);
        double off = 0, speed = 0;
        for (int j = 0; j < ROBOT_UR5E_DOF; j++) {
            off = fmax(off, fabs(st.q[j] - q_end[j]));
            speed = fmax(speed, fabs(st.qd[j]));
        }
        if (atomic_load(&p->loop.faults_seen) != faults0)
            return -1;
        if (off < ARRIVE_RAD)
            return 0;
        still = speed < ARRIVE_STILL_RAD_S ? still + 1 : 0;
        pump(p, ARRIVE_POLL_MS);
    }
    return atomic_load(&p->loop.faults_seen) != faults0 ? -1 : 0;
}

/* Runs a plan: a ctl_pick_outcome (the fingers open again before anything is
 * lifted when they did not hold the target alone). */

static ctl_pick_outcome execute(ctl_proc *p, const ctl_plan *plan)
{
    double width = -1;
    int holding = 0;
    for (int k = 0; k < plan->n; k++) {
        const ctl_step *s = &plan->step[k];
        if (s->width != width) {
            ctl_loop_set_gripper(&p->loop, s->width);
            fingers_settle(p);
            if (width > 0 && s->width < width) {
                ctl_grasp_outcome g = grasp_now(p, s->width);
                if (g != CTL_GRASP_HELD) {
                    ctl_loop_set_gripper(&p->loop, plan->step[0].width);
                    fingers_settle(p);
                    return g == CTL_GRASP_NOT_ONLY_TARGET ? CTL_PICK_NOT_ONLY_TARGET : CTL_PICK_MISSED;
                }
                holding = 1;
            } else if (s->width > width) {
                holding = 0;
            }
            width = s->width;
        }
        uint_fast64_t faults0 = atomic_load(&p->loop.faults_seen);
        if (ctl_loop_run_traj(&p->loop, &s->traj) != 0 || arm_arrives(p, &s->traj, faults0) != 0)
            return CTL_PICK_FAULT;
        /* the object left the fingers; not judged on the way down to the release, where
         * it is set on the bin's floor or pile (it is let go there anyway) */
        int releases_next = k + 1 < plan->n && plan->step[k + 1].width > s->width;
        if (holding && !releases_next && grasp_now(p, s->width) != CTL_GRASP_HELD) {
            ctl_loop_set_gripper(&p->loop, plan->step[0].width);
            return CTL_PICK_SLIPPED;
        }
    }
    return CTL_PICK_MOVED;
}

static void say(const ctl_proc *p, const char *msg)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    fprintf(stderr, "%lld.%03ld controller: task %d: %s\n", (long long)ts.tv_sec, ts.tv_nsec / 1000000L, p->task_id,
            msg);
    fflush(stderr);
}

/* Tells the sim which object the next grasp is for (robot_sim_cmd_t.OP_TARGET). */
static void declare_target(ctl_proc *p, const ctl_seen *t)
{
    hdpmsg_robot_sim_cmd_t c = {0, HDPMSG_ROBOT_SIM_CMD_T_OP_TARGET, t ? (char *)t->label : "",
                                {t ? t->o.center[0] : 1e3, t ? t->o.center[1] : 1e3}, 0, ""};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &p->auth, p->lcm, "ROBOT_SIM_CMD", hdpmsg_robot_sim_cmd_t, &c);
    (void)rc; /* the sim then grasps what the fingers touch, as without a declared target */
}

/* Home, around the objects last seen. */
static int go_home(ctl_proc *p)
{
    ctl_state st;
    ctl_loop_read_state(&p->loop, &st);
    ctl_object objs[CTL_MAX_OBJECTS];
    for (int i = 0; i < p->nseen; i++)
        objs[i] = p->seen[i].o;
    hdp_cl_world *w = NULL;
    ctl_plan plan;
    int ok = hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, objs, p->nseen) == ROBOT_OK &&
             ctl_plan_home(w, st.q, p->cfg.speed, &plan) == ROBOT_OK && execute(p, &plan) == CTL_PICK_MOVED;
    hdp_cl_destroy(w);
    return ok ? 0 : -1;
}

/* 1 when the object has a name to act on: not yet recognised and the
 * recognizer's "unknown" (the robot asks the person) never are targets. */
static int named(const ctl_seen *s)
{
    return s->source != HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE && s->source != HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN &&
           s->label[0] != '\0';
}

/* The nearest named object carrying label (as named when the task began:
 * start, nstart), not skipped; -1 when none. */
static int next_target(const ctl_proc *p, const char *label, const ctl_seen *start, int nstart,
                       const ctl_task_tries *tries)
{
    int best = -1;
    for (int i = 0; i < p->nseen; i++) {
        const ctl_seen *s = &p->seen[i];
        if (!named(s) || strcmp(ctl_task_label(start, nstart, s, CTL_TASK_SAME_PLACE_M), label) != 0 ||
            ctl_task_skipped(tries, s->o.center))
            continue;
        if (best < 0 || hypot(s->o.center[0], s->o.center[1]) <
                            hypot(p->seen[best].o.center[0], p->seen[best].o.center[1]))
            best = i;
    }
    return best;
}

/* One pick and place of tgt, a copy of seen[t] (the list is replaced while
 * the arm moves), to (x, y, bottom height): into bin slot k, or with slot -1
 * onto the table there, with the grasp directions from the first-th on: a
 * ctl_pick_outcome. A release low in the bin that the collision check refuses is
 * planned again from above the walls. */
static ctl_pick_outcome pick_place(ctl_proc *p, const ctl_seen *tgt, int t, int slot, const double to[3], int first,
                      int *rejected)
{
    ctl_object others[CTL_MAX_OBJECTS];
    int n = 0;
    for (int i = 0; i < p->nseen; i++)
        if (i != t)
            others[n++] = p->seen[i].o;
    const ctl_object target = tgt->o;
    others[n++] = target; /* in the world too: ignored only near the grasp */
    hdp_cl_world *w = NULL;
    ctl_plan plan;
    plan.rejected = 0;
    ctl_state st;
    ctl_loop_read_state(&p->loop, &st);
    ctl_pick_outcome r = CTL_PICK_REFUSED;
    robot_status s = hdp_cl_create(&w);
    if (s == ROBOT_OK)
        s = ctl_world_build(w, others, n);
    if (s == ROBOT_OK)
        s = ctl_plan_pick_place_from(w, st.q, &target, to, p->cfg.speed, first, &plan);
    if (s == ROBOT_ERR_COLLISION && slot >= 0) {
        double high[3];
        ctl_bin_slot(slot, high);
        s = ctl_plan_pick_place_from(w, st.q, &target, high, p->cfg.speed, first, &plan);
    }
    if (s == ROBOT_OK) {
        declare_target(p, tgt);
        r = execute(p, &plan);
    }
    /* a fault while holding it: finish the place */
    for (int tries = 0; slot >= 0 && r == CTL_PICK_FAULT && grasped(p) && tries < 3; tries++) {
        ctl_loop_read_state(&p->loop, &st);
        hdp_cl_remove(w, target.id);
        if (ctl_plan_drop(w, st.q, &target, slot, p->cfg.speed, &plan) == ROBOT_OK)
            r = execute(p, &plan);
    }
    declare_target(p, NULL);
    const char *what = s != ROBOT_OK       ? robot_status_str(s)
                       : r == CTL_PICK_MOVED    ? "moved"
                       : r == CTL_PICK_FAULT    ? "drive fault"
                       : r == CTL_PICK_SLIPPED  ? ctl_grasp_outcome_str(CTL_GRASP_SLIPPED)
                       : r == CTL_PICK_MISSED   ? ctl_grasp_outcome_str(CTL_GRASP_MISSED)
                                            : ctl_grasp_outcome_str(CTL_GRASP_NOT_ONLY_TARGET);
    char blocked[96] = "";
    if (s == ROBOT_ERR_COLLISION)
        ctl_plan_blocked_str(&plan, others, n, blocked, sizeof blocked);
    snprintf(p->why, sizeof p->why, "%s at %.2f %.2f: %s%s%s%s", tgt->label, target.center[0], target.center[1], what,
             blocked[0] ? " (" : "", blocked, blocked[0] ? ")" : "");
    *rejected += plan.rejected;
    int home = r != CTL_PICK_MOVED && r != CTL_PICK_FAULT;
    if (home && r != CTL_PICK_REFUSED) { /* up from where the fingers let go, then home */
        double open = plan.step[0].width;
        ctl_loop_read_state(&p->loop, &st);
        home = !(ctl_plan_retreat(w, st.q, target.id, open, p->cfg.speed, &plan) == ROBOT_OK &&
                 execute(p, &plan) == CTL_PICK_MOVED);
    }
    hdp_cl_destroy(w);
    if (home)
        go_home(p);
    return r;
}

/* The object of the fresh list matching none seen before, nearest b (within
 * PUT_BACK_SEARCH_M) with b's label: where b went; -1 when none. */
static int moved_to(const ctl_proc *p, const ctl_seen *before, int nbefore, const ctl_seen *b)
{
    int best = -1;
    double bd = PUT_BACK_SEARCH_M;
    for (int k = 0; k < p->nseen; k++) {
        const ctl_seen *s = &p->seen[k];
        int known = 0;
        for (int i = 0; i < nbefore && !known; i++)
            known = ctl_same_place(s->o.center, before[i].o.center);
        double d = hypot(s->o.center[0] - b->o.center[0], s->o.center[1] - b->o.center[1]);
        if (!known && d < bd && strcmp(s->label, b->label) == 0) {
            bd = d;
            best = k;
        }
    }
    return best;
}

/* After a place: every object seen before it but the target is looked for
 * where it stood; one not found there moved without being the target. One
 * seen nearby is put back where it stood. Returns the count moved, -1 when
 * no fresh list came. */
static int check_scene(ctl_proc *p, const ctl_seen *before, int nbefore, const ctl_seen *target, char *msg,
                       size_t len, int *rejected)
{
    int moved = 0;
    msg[0] = 0;
    if (fresh_objects(p) != 0)
        return -1;
    for (int i = 0; i < nbefore; i++) {
        const ctl_seen *b = &before[i];
        if (hypot(b->o.center[0] - target->o.center[0], b->o.center[1] - target->o.center[1]) < 1e-6)
            continue;
        int found = 0;
        for (int k = 0; k < p->nseen && !found; k++)
            found = ctl_same_place(p->seen[k].o.center, b->o.center);
        if (found)
            continue;
        int k = moved_to(p, before, nbefore, b);
        const char *fate = "not seen: not put back";
        if (k >= 0) {
            const ctl_seen there = p->seen[k];
            const double to[3] = {b->o.center[0], b->o.center[1], 0.005};
            int back = pick_place(p, &there, k, -1, to, 0, rejected) == CTL_PICK_MOVED;
            fate = back ? "put back" : "could not be put back";
            if (fresh_objects(p) != 0)
                return -1;
        }
        size_t at = strlen(msg);
        snprintf(msg + at, len - at, "%s%s at %.2f %.2f (%s)", moved ? ", " : "", b->label, b->o.center[0],
                 b->o.center[1], fate);
        moved++;
    }
    return moved;
}

/* After a place: the bin's pile, then the scene checked; the message for the
 * person into msg. Returns the objects moved without being the target, -1
 * when no fresh list came. */
static int after_place(ctl_proc *p, const ctl_seen *before, int nbefore, const ctl_seen *target, int slot,
                       char *msg, size_t len, int *rejected)
{
    char report[240], why[sizeof p->why];
    ctl_bin_put(&p->bin, slot, 2 * target->o.half[2]);
    memcpy(why, p->why, sizeof why);
    int n = check_scene(p, before, nbefore, target, report, sizeof report, rejected);
    memcpy(p->why, why, sizeof why);
    if (n > 0)
        snprintf(msg, len, "%s; moved without being the target: %s", p->why, report);
    else
        snprintf(msg, len, "%s", p->why);
    return n;
}

/* The names the task acts on: the table's as it began. */
static int task_start(ctl_proc *p, ctl_seen *start)
{
    int n = 0;
    if (unnamed_seen(p))
        wait_named(p);
    for (int i = 0; i < p->nseen; i++)
        if (named(&p->seen[i]))
            start[n++] = p->seen[i];
    return n;
}

static void clear_label(ctl_proc *p, const char *label)
{
    ctl_task_tries tries;
    ctl_task_tries_init(&tries);
    int moved = 0, rejected = 0, wrong = 0;
    static ctl_seen before[CTL_MAX_OBJECTS], start[CTL_MAX_OBJECTS];
    int nstart = 0;
    char msg[400];
    status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_RUNNING, 0, 0, 0, "clearing");
    int looked = 0; /* the list is from a look after the last motion */
    for (int round = 0; round < 2 * CTL_MAX_OBJECTS && !p->stop; round++) {
        if (!looked && fresh_objects(p) != 0) {
            status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED, moved, tries.nskip, rejected, "no object list");
            return;
        }
        looked = 0;
        if (round == 0)
            nstart = task_start(p, start);
        int t = next_target(p, label, start, nstart, &tries);
        if (t < 0 && unnamed_seen(p)) {
            wait_named(p);
            t = next_target(p, label, start, nstart, &tries);
        }
        if (t < 0) {
            snprintf(msg, sizeof msg,
                     "done; grasps re-planned %d, plans refused once %d, slips %d, other objects moved %d%s%s",
                     tries.replans, tries.refusals, tries.slips, wrong, tries.nskip ? "; last skipped: " : "",
                     tries.nskip ? p->why : "");
            say(p, msg);
            status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE, moved, tries.nskip, rejected, msg);
            return;
        }
        const ctl_seen target = p->seen[t];
        int nbefore = p->nseen;
        memcpy(before, p->seen, (size_t)nbefore * sizeof *before);
        int first = ctl_task_first_grasp(&tries, target.o.center);
        double bin[3];
        int slot = ctl_bin_choose(&p->bin, bin);
        ctl_pick_outcome r = pick_place(p, &target, t, slot, bin, first, &rejected);
        switch (ctl_task_after(&tries, target.o.center, r)) {
        case CTL_NEXT_FAIL:
            status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED, moved, tries.nskip, rejected, "drive faults");
            return;
        case CTL_NEXT_RECOVER: /* a drive fault stopped the motion: recover at home, look again */
            if (go_home(p) != 0) {
                status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED, moved, tries.nskip, rejected, "drive faults");
                return;
            }
            continue;
        case CTL_NEXT_OTHER_GRASP:
            snprintf(msg, sizeof msg, "grasp aborted, re-planning: %s", p->why);
            break;
        case CTL_NEXT_PICK_AGAIN:
            snprintf(msg, sizeof msg, "slip, picking again: %s", p->why);
            break;
        case CTL_NEXT_LOOK_AGAIN:
            snprintf(msg, sizeof msg, "plan refused, looking again: %s", p->why);
            break;
        case CTL_NEXT_CHECK_SCENE: {
            moved++;
            int n = after_place(p, before, nbefore, &target, slot, msg, sizeof msg, &rejected);
            looked = n >= 0;
            wrong += n > 0 ? n : 0;
            break;
        }
        case CTL_NEXT_SKIP:
            snprintf(msg, sizeof msg, "skipped: %s", p->why);
            break;
        }
        say(p, msg);
        status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_RUNNING, moved, tries.nskip, rejected, msg);
    }
    status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED, moved, tries.nskip, rejected, "too many rounds");
}

/* The frames the loop refused, by reason: "can_refused": {"MAC mismatch": N, ...}. */
static void write_can_refused(FILE *f, const robot_can_rx *rx)
{
    fprintf(f, "\"can_accepted\": %u, \"can_refused_total\": %u, \"can_refused\": {", rx->accepted,
            robot_can_rx_rejected_total(rx));
    const char *sep = "";
    for (int s = 1; s < ROBOT_CAN_STATUS_COUNT; s++)
        if (rx->rejected[s]) {
            fprintf(f, "%s\"%s\": %u", sep, robot_can_status_str((robot_can_status)s), rx->rejected[s]);
            sep = ", ";
        }
    fprintf(f, "}");
}

static void write_stats(const ctl_proc *p)
{
    FILE *f = p->cfg.stats_path ? fopen(p->cfg.stats_path, "w") : NULL;
    if (!f)
        return;
    const ctl_loop *l = &p->loop;
    fprintf(f, "{\"cycles\": %llu, \"missed_cycles\": %llu, \"jitter_p50_us\": %.0f, "
               "\"jitter_p99_us\": %.0f, \"jitter_max_us\": %.0f, \"frames_sent\": %llu, "
               "\"frames_received\": %llu, \"sched_fifo\": %d, \"faults_seen\": %llu, "
               "\"missed_offcpu_guest\": %llu, \"missed_offcpu_host\": %llu, \"missed_own\": %llu, "
               "\"offcpu_source\": \"%s\", \"lcm_auth_accepted\": %llu, \"lcm_auth_refused\": %llu, ",
            (unsigned long long)l->cycles, (unsigned long long)l->missed, ctl_loop_jitter_us(l, 0.5),
            ctl_loop_jitter_us(l, 0.99), ctl_loop_jitter_us(l, 1.0), (unsigned long long)l->frames_sent,
            (unsigned long long)l->frames_received, p->rt_fifo, (unsigned long long)atomic_load(&l->faults_seen),
            (unsigned long long)l->off.missed_guest, (unsigned long long)l->off.missed_host,
            (unsigned long long)l->off.missed_own, p->offcpu_source ? p->offcpu_source : "none",
            (unsigned long long)p->auth.accepted, (unsigned long long)robot_auth_refused_total(&p->auth));
    write_can_refused(f, &l->rx);
    fprintf(f, "}\n");
    fclose(f);
}

int ctl_proc_run(ctl_proc *p)
{
    int64_t end = p->cfg.duration_s > 0 ? mono_ns() + (int64_t)(p->cfg.duration_s * 1e9) : 0;
    while (!p->stop && (!end || mono_ns() < end)) {
        lcm_handle_timeout(p->lcm, 50);
        if (!p->task_due)
            continue;
        p->task_due = 0;
        if (!strcmp(p->task_verb, "clear"))
            clear_label(p, p->task_label);
        else if (!strcmp(p->task_verb, "bin_emptied")) {
            ctl_bin_empty(&p->bin);
            status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE, 0, 0, 0, "bin emptied");
        } else if (!strcmp(p->task_verb, "home"))
            status(p, go_home(p) == 0 ? HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE : HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED,
                   0, 0, 0, "home");
        else
            status(p, HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED, 0, 0, 0, "unknown verb");
    }
    return 0;
}

void ctl_proc_close(ctl_proc *p)
{
    p->stop = 1;
    if (p->rt_started)
        pthread_join(p->rt, NULL);
    ctl_loop_offcpu_flush(&p->loop);
    write_stats(p);
    char summary[300];
    robot_auth_summary(&p->auth, summary, sizeof summary);
    fprintf(stderr, "controller: messages %s\n", summary);
    for (int i = 0; i < 2; i++)
        if (p->lcm && p->subs[i])
            robot_auth_unsubscribe(p->lcm, p->subs[i]);
    if (p->lcm)
        lcm_destroy(p->lcm);
    robot_can_close(&p->bus);
}
