/* hdp_demo: the scripted user of the robot demo. Over LCM it places objects in
 * the sim (the person's hands), teaches each of them to the robot from three
 * views, places new objects, hears the robot name them and corrects it where it
 * is wrong, or answers its "what is this?" where it is unsure (it never acts
 * on an object it asked about), then asks it to clear every object of one
 * category into the bin, and checks the outcome from the sim's own state.
 * One category (seeded) is never taught: 1 or 2 of its objects (--novel) are
 * among the new ones; the robot should ask about them, and the user answers
 * with the new label, which the robot learns (a teach: there is no category
 * to correct into). A name of a known category for one of them is counted
 * apart from the taught categories' answers ("novel named").
 *   hdp_demo [--seed N] [--label L] [--new N] [--novel N] [--out DIR] [--timeout S] [--verbose 0|1]
 *            [--wait-clear 0|1]
 * --wait-clear 1: before teaching, wait until the scene process has dropped
 * every track of an earlier scene (bench/control_bench runs scenes back to
 * back against one scene process; a fresh one has none).
 * --role (the fleet demo, issue 31; tools/demo/run_demo_fleet): "teacher"
 * teaches and corrects as above and stops before the task; "worker" teaches
 * nothing: it places the same seeded objects, waits until the robot names
 * each of them (from categories another robot was taught, shared by the
 * fleet), never corrects it, and asks it to clear the category; "both" (the
 * default) is the one-robot demo. */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "robot/auth_lcm.h"
#include "robot/robot_lcm.h"
#include "robot/workcell.h"
#include "hdpmsg_robot_fusion_list_t.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_task_status_t.h"
#include "hdpmsg_robot_teach_t.h"

#define MAX_OBJ 24
#define NAME_MAX_ 32
#define PI 3.14159265358979323846
#define SPACING_M 0.10 /* centre to centre, metres */

typedef struct item {
    char name[NAME_MAX_], label[NAME_MAX_];
    double size[3];
    double x, y, yaw;
    int role;         /* 0 unused, 1 taught, 2 new (of a taught category), 3 new of the category never taught */
    double pos[3];    /* latest from the sim */
} item;

typedef struct demo {
    lcm_t *lcm;
    robot_auth auth;  /* the scripted user's key: its teaches, tasks and sim commands are sealed */
    item it[MAX_OBJ];
    int n;
    int have_state;
    int physics_recoveries; /* the sim's count of physics steps undone (robot_sim_state_t) */
    double state_q[6];
    int32_t cmd_seq;
    hdpmsg_robot_object_list_t *list; /* latest, owned copy */
    hdpmsg_robot_fusion_list_t *fusion; /* latest views' record (ROBOT_FUSION), owned copy */
    int first_right, looks, looks_changed, no_record; /* the second look's figures (asks) */
    int task_state, task_moved, task_id, task_skipped, task_rejected;
    char task_msg[128];
    unsigned rng;
    int verbose;
    int empty_lists;  /* main camera frames in a row whose object list was empty */
    int32_t last_frame;
} demo;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static double urand(demo *d)
{
    d->rng = d->rng * 1103515245u + 12345u;
    return (d->rng >> 8) / 16777216.0;
}

static void on_state(const robot_auth_msg *m, const hdpmsg_robot_sim_state_t *s, void *u)
{
    (void)m;
    demo *d = u;
    if (!d->have_state) {
        for (int i = 0; i < s->n && i < MAX_OBJ; i++) {
            snprintf(d->it[i].name, NAME_MAX_, "%s", s->objects[i].name);
            snprintf(d->it[i].label, NAME_MAX_, "%s", s->objects[i].label);
            memcpy(d->it[i].size, s->objects[i].size, sizeof d->it[i].size);
        }
        d->n = s->n < MAX_OBJ ? s->n : MAX_OBJ;
    }
    for (int k = 0; k < s->n; k++) /* by name: the demo's order is its own */
        for (int i = 0; i < d->n; i++)
            if (!strcmp(d->it[i].name, s->objects[k].name))
                memcpy(d->it[i].pos, s->objects[k].pos, sizeof d->it[i].pos);
    memcpy(d->state_q, s->q, sizeof d->state_q);
    d->physics_recoveries = s->physics_recoveries;
    if (!d->have_state) /* go on numbering after an earlier run's commands */
        d->cmd_seq = s->applied_cmd_seq;
    d->have_state = 1;
}

static void on_list(const robot_auth_msg *m, const hdpmsg_robot_object_list_t *l, void *u)
{
    (void)m;
    demo *d = u;
    if (d->list)
        hdpmsg_robot_object_list_t_destroy(d->list);
    d->list = hdpmsg_robot_object_list_t_copy(l);
    if (l->frame != d->last_frame) /* a main camera frame's list (teaching and looks list again) */
        d->empty_lists = l->n == 0 ? d->empty_lists + 1 : 0;
    d->last_frame = l->frame;
}

static void on_fusion(const robot_auth_msg *m, const hdpmsg_robot_fusion_list_t *l, void *u)
{
    (void)m;
    demo *d = u;
    if (d->fusion)
        hdpmsg_robot_fusion_list_t_destroy(d->fusion);
    d->fusion = hdpmsg_robot_fusion_list_t_copy(l);
}

ROBOT_AUTH_DECODED(on_state_msg, hdpmsg_robot_sim_state_t, on_state)
ROBOT_AUTH_DECODED(on_list_msg, hdpmsg_robot_object_list_t, on_list)
ROBOT_AUTH_DECODED(on_fusion_msg, hdpmsg_robot_fusion_list_t, on_fusion)

static const hdpmsg_robot_view_fusion_t *fusion_of(const demo *d, int32_t id)
{
    for (int i = 0; d->fusion && i < d->fusion->n; i++)
        if (d->fusion->objects[i].id == id)
            return &d->fusion->objects[i];
    return NULL;
}

/* The views behind the robot's answer o for item it: what the first view alone said. */
static void tell_views(demo *d, const item *it, const hdpmsg_robot_object_t *o)
{
    const int32_t id = o->id; /* o goes with the list, which handling may replace */
    const int said_unknown = o->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN;
    char label[NAME_MAX_];
    snprintf(label, sizeof label, "%s", o->label);
    double end = now_s() + 2.0; /* the record goes out just before the list */
    while (!fusion_of(d, id) && now_s() < end)
        lcm_handle_timeout(d->lcm, 50);
    const hdpmsg_robot_view_fusion_t *v = fusion_of(d, id);
    if (!v) {
        d->no_record++;
        return;
    }
    if (it->role == 2) { /* the second look's figures are of the taught categories' objects */
        d->first_right += !strcmp(v->first_label, it->label);
        d->looks += v->looked;
        d->looks_changed += v->looked && strcmp(v->first_label, label) != 0;
    }
    if (d->verbose || v->looked)
        printf("    (first view: %s by %.1f nats; %d view%s: %s by %.1f nats)\n", v->first_label, v->first_margin,
               v->views, v->views > 1 ? "s" : "", v->label, v->margin);
    /* one line per ask for bench/control_calibrate (the fused answer even where the robot asked instead);
     * an object of the category never taught has its own prefix ("new-category record") */
    printf("%s: truth %s, said %s, fused %s by %.6g nats over %d view%s, first %s by %.6g nats, "
           "unknown score %.6g, confidence %.6g, first confidence %.6g\n", it->role == 3 ? "new-category record" : "ask record",
           it->label, said_unknown ? "(unknown)" : label, v->label[0] ? v->label : "(none)", v->margin, v->views,
           v->views > 1 ? "s" : "", v->first_label, v->first_margin, v->unknown_score, v->confidence,
           v->first_confidence);
}

static void on_task(const robot_auth_msg *m, const hdpmsg_robot_task_status_t *s, void *u)
{
    (void)m;
    demo *d = u;
    if (s->id != d->task_id)
        return;
    if (d->verbose && s->state == HDPMSG_ROBOT_TASK_STATUS_T_STATE_RUNNING && s->message[0])
        printf("  robot: %s\n", s->message);
    d->task_state = s->state;
    d->task_moved = s->moved;
    d->task_skipped = s->skipped;
    d->task_rejected = s->rejected_plans;
    snprintf(d->task_msg, sizeof d->task_msg, "%s", s->message);
}

ROBOT_AUTH_DECODED(on_task_msg, hdpmsg_robot_task_status_t, on_task)

typedef int (*pred_fn)(const demo *d, const void *arg);

static int wait_for(demo *d, pred_fn pred, const void *arg, double timeout_s)
{
    double end = now_s() + timeout_s;
    while (!pred(d, arg)) {
        if (now_s() > end)
            return -1;
        lcm_handle_timeout(d->lcm, 50);
    }
    return 0;
}

static int has_state(const demo *d, const void *a)
{
    (void)a;
    return d->have_state && d->list != NULL;
}

static int list_after(const demo *d, const void *a)
{
    return d->list && d->list->applied_cmd_seq >= *(const int32_t *)a;
}

/* Enough empty lists since the table was cleared that every earlier track is gone. */
static int table_cleared(const demo *d, const void *a)
{
    (void)a;
    return d->empty_lists > ROBOT_TRACK_KEEP_LISTS;
}

static int32_t sim_cmd(demo *d, int8_t op, const char *name, double x, double y, double yaw, const char *path)
{
    hdpmsg_robot_sim_cmd_t c = {++d->cmd_seq, op, (char *)name, {x, y}, yaw, (char *)(path ? path : "")};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &d->auth, d->lcm, "ROBOT_SIM_CMD", hdpmsg_robot_sim_cmd_t, &c);
    (void)rc; /* as a lost datagram: the wait for its effect times out */
    return c.seq;
}

/* The listed object nearest (x, y), within 5 cm; NULL when none. */
static const hdpmsg_robot_object_t *object_at(const demo *d, double x, double y)
{
    const hdpmsg_robot_object_t *best = NULL;
    double bd = 0.05;
    for (int i = 0; d->list && i < d->list->n; i++) {
        const hdpmsg_robot_object_t *o = &d->list->objects[i];
        double dist = hypot(o->center[0] - x, o->center[1] - y);
        if (dist < bd) {
            bd = dist;
            best = o;
        }
    }
    return best;
}

static int taught_at_least(const demo *d, const void *a)
{
    return d->list && d->list->taught >= *(const int32_t *)a;
}

/* Names object it to the robot as label (teach or correction); asks again
 * when no acknowledgement comes (a lost message on a loaded machine). */
static int tell(demo *d, const item *it, const char *label, int correct)
{
    for (int attempt = 0; attempt < 3; attempt++) {
        const hdpmsg_robot_object_t *o = object_at(d, it->x, it->y);
        if (!o) {
            printf("  user: cannot see %s on the table\n", it->name);
            return -1;
        }
        int32_t want = d->list->taught + 1;
        hdpmsg_robot_teach_t t = {d->cmd_seq, o->id, d->list->frame, (char *)label, (int8_t)correct};
        int rc;
        ROBOT_AUTH_PUBLISH(rc, &d->auth, d->lcm, "ROBOT_TEACH", hdpmsg_robot_teach_t, &t);
        (void)rc; /* an unsent teach is not acknowledged: the next attempt sends it again */
        if (wait_for(d, taught_at_least, &want, 15) == 0)
            return 0;
    }
    return -1;
}

static int far_from_others(const demo *d, double x, double y)
{
    for (int i = 0; i < d->n; i++)
        if (d->it[i].x != 0 && hypot(d->it[i].x - x, d->it[i].y - y) < SPACING_M)
            return 0;
    return 1;
}

/* A free spot on the table for item it: a free cell of a 3 x 5 grid over the
 * region of interest, jittered by up to 1 cm, with a random yaw. */
static int spot(demo *d, item *it)
{
    for (int tries = 0; tries < 200; tries++) {
        int cx = (int)(urand(d) * 3), cy = (int)(urand(d) * 5);
        double x = 0.42 + 0.13 * cx + 0.02 * (urand(d) - 0.5), y = -0.24 + 0.12 * cy + 0.02 * (urand(d) - 0.5);
        if (far_from_others(d, x, y)) {
            it->x = x;
            it->y = y;
            it->yaw = 2 * PI * urand(d);
            return 0;
        }
    }
    return -1;
}

/* Roles: one category (seeded; never `keep`, the category to clear when
 * given) is never taught, n_novel (at most) of its objects are new; one
 * instance of each other category is taught, up to n_new others are new. */
static void choose(demo *d, int n_new, int n_novel, const char *keep)
{
    for (int i = d->n - 1; i > 0; i--) { /* seeded shuffle */
        int j = (int)(urand(d) * (i + 1));
        item t = d->it[i];
        d->it[i] = d->it[j];
        d->it[j] = t;
    }
    const char *never = "";
    for (int tries = 0; n_novel > 0 && d->n > 0 && !never[0] && tries < 1000; tries++) {
        const char *l = d->it[(int)(urand(d) * d->n)].label;
        never = keep && !strcmp(l, keep) ? "" : l;
    }
    int placed_new = 0, placed_novel = 0;
    for (int i = 0; i < d->n; i++) {
        int seen = 0;
        for (int k = 0; k < i; k++)
            seen |= d->it[k].role == 1 && !strcmp(d->it[k].label, d->it[i].label);
        if (strcmp(d->it[i].label, never) == 0)
            d->it[i].role = placed_novel++ < n_novel ? 3 : 0;
        else if (!seen)
            d->it[i].role = 1;
    }
    for (int i = 0; i < d->n && placed_new < n_new; i++)
        if (!d->it[i].role && strcmp(d->it[i].label, never) != 0) {
            d->it[i].role = 2;
            placed_new++;
        }
}

static int teach_phase(demo *d, int *taught)
{
    for (int i = 0; i < d->n; i++) {
        item *it = &d->it[i];
        if (it->role != 1)
            continue;
        if (spot(d, it) != 0)
            return -1;
        for (int v = 0; v < 3; v++) { /* three views: the user turns the object */
            int32_t seq = sim_cmd(d, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, it->name, it->x, it->y,
                                  it->yaw + v * 2 * PI / 3, NULL);
            double t0 = now_s();
            if (wait_for(d, list_after, &seq, 30) != 0)
                return -1;
            double t1 = now_s();
            if (tell(d, it, it->label, 0) != 0)
                return -1;
            if (d->verbose)
                printf("    view %d: seen after %.2f s, taught after %.2f s\n", v, t1 - t0, now_s() - t1);
            (*taught)++;
        }
        printf("  user: this is a %s (%s, 3 views)\n", it->label, it->name);
    }
    return 0;
}

static int all_new_named(const demo *d, const void *a)
{
    if (!list_after(d, a))
        return 0;
    for (int i = 0; i < d->n; i++) {
        if (d->it[i].role < 2)
            continue;
        const hdpmsg_robot_object_t *o = object_at(d, d->it[i].x, d->it[i].y);
        if (!o || o->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE)
            return 0;
    }
    return 1;
}

typedef struct ask_counts {
    int asked, right, unknown, corrected; /* new objects of taught categories */
    int novel, novel_asked, novel_named;  /* new objects of the category never taught */
} ask_counts;

/* The user's reply to the robot's answer o for item it, counted in c. */
static int reply(demo *d, item *it, const hdpmsg_robot_object_t *o, ask_counts *c)
{
    const int dunno = o->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN, ok = !dunno && !strcmp(o->label, it->label);
    if (dunno)
        printf("  robot: what is this? (%s)  user: a %s%s\n", it->name, it->label, it->role == 3 ? " (new to it)" : "");
    else
        printf("  robot: is this a %s? (%s)  user: %s%s%s\n", o->label, it->name, ok ? "yes" : "no, a ",
               ok ? "" : it->label, it->role == 3 ? " (new to it)" : "");
    tell_views(d, it, o);
    if (it->role == 3) { /* the label is new to the robot: taught, not corrected */
        c->novel++;
        c->novel_asked += dunno;
        c->novel_named += !dunno;
        return tell(d, it, it->label, 0);
    }
    c->asked++;
    c->unknown += dunno;
    if (ok) {
        c->right++;
        return 0;
    }
    if (tell(d, it, it->label, 1) != 0)
        return -1;
    c->corrected++;
    return 0;
}

static int ask_phase(demo *d, ask_counts *c)
{
    int32_t seq = 0;
    for (int i = 0; i < d->n; i++)
        if (d->it[i].role >= 2) {
            if (spot(d, &d->it[i]) != 0)
                return -1;
            seq = sim_cmd(d, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, d->it[i].name, d->it[i].x, d->it[i].y,
                          d->it[i].yaw, NULL);
        }
    if (wait_for(d, all_new_named, &seq, 60) != 0) {
        printf("  the robot did not name every new object\n");
        return -1;
    }
    for (int i = 0; i < d->n; i++) {
        item *it = &d->it[i];
        if (it->role < 2)
            continue;
        const hdpmsg_robot_object_t *o = object_at(d, it->x, it->y);
        if (reply(d, it, o, c) != 0)
            return -1;
    }
    return 0;
}

static int all_placed_named(const demo *d, const void *a)
{
    if (!list_after(d, a))
        return 0;
    for (int i = 0; i < d->n; i++) {
        if (!d->it[i].role)
            continue;
        const hdpmsg_robot_object_t *o = object_at(d, d->it[i].x, d->it[i].y);
        if (!o || o->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_NONE)
            return 0;
    }
    return 1;
}

/* A robot nobody taught: every chosen object placed, named by the robot
 * from what the fleet shared; the user says nothing. */
static int worker_phase(demo *d, ask_counts *c)
{
    int32_t seq = 0;
    printf("objects on this robot's table (it was taught nothing here):\n");
    for (int i = 0; i < d->n; i++)
        if (d->it[i].role) {
            if (spot(d, &d->it[i]) != 0)
                return -1;
            seq = sim_cmd(d, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, d->it[i].name, d->it[i].x, d->it[i].y,
                          d->it[i].yaw, NULL);
        }
    if (wait_for(d, all_placed_named, &seq, 90) != 0)
        return -1;
    for (int i = 0; i < d->n; i++) {
        const item *it = &d->it[i];
        if (!it->role)
            continue;
        const hdpmsg_robot_object_t *o = object_at(d, it->x, it->y);
        int dunno = o->source == HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN, ok = !dunno && !strcmp(o->label, it->label);
        printf("  robot: %s %s (%s, truly a %s)\n", dunno ? "unsure, best guess" : "this is a", o->label,
               it->name, it->label);
        c->asked++;
        c->unknown += dunno;
        c->right += ok;
    }
    return 0;
}

static int task_over(const demo *d, const void *a)
{
    (void)a;
    return d->task_state == HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE ||
           d->task_state == HDPMSG_ROBOT_TASK_STATUS_T_STATE_FAILED;
}

static int in_bin(const double p[3])
{
    return fabs(p[0] - ROBOT_WC_BIN_CX) < ROBOT_WC_BIN_HALF && fabs(p[1] - ROBOT_WC_BIN_CY) < ROBOT_WC_BIN_HALF &&
           p[2] > -0.01 && p[2] < ROBOT_WC_BIN_HEIGHT;
}

/* Sends the controller task id (verb, label, into the bin); 0 when it ended
 * within timeout_s (done or failed: d->task_state says which). */
static int run_task(demo *d, int id, const char *verb, const char *label, double timeout_s)
{
    d->task_id = id;
    d->task_state = -1;
    hdpmsg_robot_task_cmd_t task = {id, (char *)verb, (char *)label, "bin"};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &d->auth, d->lcm, "ROBOT_TASK", hdpmsg_robot_task_cmd_t, &task);
    if (rc != 0)
        return -1;
    return wait_for(d, task_over, NULL, timeout_s);
}

static int picture(demo *d, const char *out, const char *tag)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", out, tag);
    int32_t seq = sim_cmd(d, HDPMSG_ROBOT_SIM_CMD_T_OP_PNG, "", 0, 0, 0, path);
    return wait_for(d, list_after, &seq, 30);
}

static int verbose, wait_clear;
static const char *role = "both";
static const char *key_arg, *keyring_arg;

static int parse(int argc, char **argv, unsigned *seed, const char **label, int *n_new, int *n_novel,
                 const char **out, double *timeout)
{
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--seed"))
            *seed = (unsigned)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--label"))
            *label = argv[i + 1];
        else if (!strcmp(argv[i], "--new"))
            *n_new = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--novel"))
            *n_novel = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--out"))
            *out = argv[i + 1];
        else if (!strcmp(argv[i], "--timeout"))
            *timeout = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--verbose"))
            verbose = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--wait-clear"))
            wait_clear = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--key"))
            key_arg = argv[i + 1];
        else if (!strcmp(argv[i], "--keyring"))
            keyring_arg = argv[i + 1];
        else if (!strcmp(argv[i], "--role") &&
                 (!strcmp(argv[i + 1], "both") || !strcmp(argv[i + 1], "teacher") || !strcmp(argv[i + 1], "worker")))
            role = argv[i + 1];
        else
            return -1;
    }
    return argc % 2 == 1 ? 0 : -1;
}

int main(int argc, char **argv)
{
    static demo d;
    unsigned seed = 1;
    const char *label = NULL, *out = "build/demo";
    int n_new = 6, n_novel = -1; /* -1: 1 or 2, seeded */
    double timeout = 400; /* the task's; a pick takes 30 to 50 s on the 2-core VM under load */
    if (parse(argc, argv, &seed, &label, &n_new, &n_novel, &out, &timeout) != 0) {
        fprintf(stderr, "usage: %s [--seed N] [--label L] [--new N] [--novel N] [--out DIR] [--timeout S] [--verbose 0|1] "
                        "[--wait-clear 0|1] [--key FILE] [--keyring FILE] [--role both|teacher|worker]\n", argv[0]);
        return 2;
    }
    robot_auth_why why;
    if (robot_auth_start(&d.auth, key_arg, keyring_arg, &why) != ROBOT_AUTH_E_OK) {
        printf("demo: %s\n", why.text);
        return 1;
    }
    double t0 = now_s();
    d.verbose = verbose;
    d.rng = seed * 2654435761u + 1;
    d.lcm = lcm_create(ROBOT_LCM_URL);
    if (!d.lcm)
        return 1;
    if (!robot_auth_subscribe(&d.auth, d.lcm, "ROBOT_SIM_STATE", 0, on_state_msg, &d) ||
        !robot_auth_subscribe(&d.auth, d.lcm, "ROBOT_OBJECTS", 0, on_list_msg, &d) ||
        !robot_auth_subscribe(&d.auth, d.lcm, "ROBOT_TASK_STATUS", 0, on_task_msg, &d) ||
        !robot_auth_subscribe(&d.auth, d.lcm, "ROBOT_FUSION", 0, on_fusion_msg, &d))
        return 1; /* the subscriptions live as long as the process */
    if (wait_for(&d, has_state, NULL, 60) != 0) {
        printf("demo: no sim state or object list (is everything running?)\n");
        return 1;
    }
    for (int i = 0; i < d.n; i++) /* a clear table: objects of an earlier run go away */
        sim_cmd(&d, HDPMSG_ROBOT_SIM_CMD_T_OP_PARK, d.it[i].name, 0, 0, 0, NULL);
    /* the bin went empty too: the robot may lower objects to its floor */
    if (run_task(&d, -(int)seed - 1, "bin_emptied", "", 30) != 0 ||
        d.task_state != HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE) {
        printf("demo: the controller did not take the bin's emptying (is it running?)\n");
        return 1;
    }
    d.empty_lists = 0;
    if (wait_clear && wait_for(&d, table_cleared, NULL, 60) != 0) {
        printf("demo: the scene process kept tracks of an earlier scene\n");
        return 1;
    }
    int recoveries0 = d.physics_recoveries;
    if (n_novel < 0)
        n_novel = 1 + (urand(&d) < 0.5);
    choose(&d, n_new, n_novel, label);
    for (int tries = 0; !label && tries < 1000; tries++) { /* the category to clear: seeded, a taught one */
        const item *it = &d.it[(int)(urand(&d) * d.n)];
        label = it->role == 1 ? it->label : NULL;
    }
    int taught = 0;
    ask_counts c = {0};
    if (!strcmp(role, "worker")) {
        if (worker_phase(&d, &c) != 0) {
            printf("demo: the robot did not name every object\n");
            return 1;
        }
    } else {
        printf("teaching:\n");
        if (teach_phase(&d, &taught) != 0) {
            printf("demo: teaching failed\n");
            return 1;
        }
        printf("new objects (%.1f s):\n", now_s() - t0);
        if (ask_phase(&d, &c) != 0) {
            printf("demo: naming failed\n");
            return 1;
        }
    }
    if (!strcmp(role, "teacher")) {
        printf("taught %d views, asked %d, right %d, unknown %d, corrected %d, time %.1f s: TAUGHT (the task is "
               "another robot's)\n", taught, c.asked, c.right, c.unknown, c.corrected, now_s() - t0);
        lcm_destroy(d.lcm);
        return 0;
    }
    if (picture(&d, out, "before") != 0)
        printf("demo: no picture before the task\n");
    double on_table[MAX_OBJ][3];
    for (int i = 0; i < d.n; i++)
        memcpy(on_table[i], d.it[i].pos, sizeof on_table[i]);
    printf("user: clear every %s into the bin (%.1f s)\n", label, now_s() - t0);
    int done = run_task(&d, (int)seed + 1, "clear", label, timeout) == 0;
    double settle = now_s() + 1.0;
    while (now_s() < settle)
        lcm_handle_timeout(d.lcm, 50);
    picture(&d, out, "after");
    int moved = 0, wrong = 0, missed = 0;
    for (int i = 0; i < d.n; i++) {
        const item *it = &d.it[i];
        if (!it->role)
            continue;
        int target = !strcmp(it->label, label), binned = in_bin(it->pos);
        double shift = hypot(it->pos[0] - on_table[i][0], it->pos[1] - on_table[i][1]);
        printf("  %-18s %-7s %s at %.3f %.3f %.3f (moved %.3f m)\n", it->name, it->label,
               binned ? "in the bin" : "on the table", it->pos[0], it->pos[1], it->pos[2], shift);
        moved += target && binned;
        missed += target && !binned;
        wrong += !target && (binned || shift > 0.03);
    }
    int ok = done && d.task_state == HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE && missed == 0 && wrong == 0;
    printf("second look: asked %d, right from the first view alone %d, second looks %d, answers changed by them %d, "
           "no record %d\n", c.asked, d.first_right, d.looks, d.looks_changed, d.no_record);
    printf("sim: physics steps undone %d (a blown-up step, not reset)\n", d.physics_recoveries - recoveries0);
    printf("never taught: %d new objects, asked %d, named as a known category %d\n", c.novel, c.novel_asked,
           c.novel_named);
    printf("taught %d views, asked %d, right %d, unknown %d, wrong %d, corrected %d, objects moved %d, "
           "objects wrongly moved %d, left behind %d, time %.1f s: %s (%s)\n", taught, c.asked, c.right, c.unknown,
           c.asked - c.right - c.unknown, c.corrected, moved, wrong, missed,
           now_s() - t0, ok ? "SUCCESS" : "FAILURE", d.task_msg);
    if (d.verbose)
        printf("controller: moved %d, skipped %d, motions refused by the collision check %d\n", d.task_moved,
               d.task_skipped, d.task_rejected);
    lcm_destroy(d.lcm);
    return ok ? 0 : 1;
}
