/* The user and the eyes of a pick by the real processes (issue 15), run in
 * the test guest (tests/field/test_guest.sh) beside build/sim/hdp_sim (camera
 * off) and build/runtime/hdp_controller, which talk CAN over vcan0:
 *
 *   guest_pick NAME X Y TIMEOUT_S KEY
 *
 * KEY: the key file of a principal of the cell with the rights objects, task
 * and sim (test_guest.sh adds one); every message it publishes is sealed
 * with it, and the keyring beside it is the cell's (robot/auth_lcm.h).
 * Over the robot's LCM (ROBOT_LCM_URL) it places the sim's object NAME at
 * (X, Y) on the table (robot_sim_cmd_t OP_PLACE), then stands in for the
 * camera, the scene process and the recognizer, which are not in the guest:
 * every 0.5 s an object list (ROBOT_OBJECTS) made from the sim's own state,
 * the objects standing on the table in the camera's region of interest with
 * their true boxes and labels. It asks the controller to clear NAME's label
 * into the bin (ROBOT_TASK) and waits for the task's end. Checks, from the
 * sim's state (ROBOT_SIM_STATE): the task done with one object moved and
 * none skipped, the gripper reporting NAME grasped on the way, NAME in the
 * bin at the end, the arm at rest. The drives' watchdog faults and refused
 * frames are printed, not judged: a stalled emulated CPU can fault a drive,
 * and the controller recovers from it. Prints PASS/FAIL lines, the task's progress
 * ("pick-status ..."), and the sim's last state:
 * "pick-end q Q1..Q6 width W can-ok N rejected N watchdog N". */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "robot/auth_lcm.h"
#include "robot/robot_lcm.h"
#include "robot/workcell.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_task_status_t.h"

#define LIST_PERIOD_S 0.5
#define MAX_OBJECTS 32
#define REST_RAD_S 0.01 /* joint speed of an arm at rest */
#define TASK_ID 15

static struct {
    lcm_t *lcm;
    robot_auth auth;
    hdpmsg_robot_sim_state_t *state;
    long states;
    int8_t task_state;
    int32_t moved, skipped;
    char task_msg[400];
    int grasp_seen;
    const char *name;
    double x, y, timeout_s;
} G;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static const hdpmsg_robot_sim_object_t *object(const char *name)
{
    for (int i = 0; G.state && i < G.state->n; i++)
        if (!strcmp(G.state->objects[i].name, name))
            return &G.state->objects[i];
    return NULL;
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_sim_state_t *s, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    if (G.state)
        hdpmsg_robot_sim_state_t_destroy(G.state);
    G.state = hdpmsg_robot_sim_state_t_copy(s);
    G.states++;
    const hdpmsg_robot_sim_object_t *o = object(G.name);
    if (o && o->grasped && !G.grasp_seen) {
        G.grasp_seen = 1;
        printf("pick-grasped %s at sim time %.1f s\n", G.name, (double)s->utime * 1e-6);
        fflush(stdout);
    }
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_task_status_t *s, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    if (s->id != TASK_ID)
        return;
    G.task_state = s->state;
    G.moved = s->moved;
    G.skipped = s->skipped;
    snprintf(G.task_msg, sizeof G.task_msg, "%s", s->message);
    printf("pick-status %d moved %d skipped %d: %s\n", s->state, s->moved, s->skipped, s->message);
    fflush(stdout);
}

static int on_table(const hdpmsg_robot_sim_object_t *o)
{
    return !o->grasped && o->pos[0] > ROBOT_WC_ROI_XMIN && o->pos[0] < ROBOT_WC_ROI_XMAX && o->pos[1] > ROBOT_WC_ROI_YMIN &&
           o->pos[1] < ROBOT_WC_ROI_YMAX && fabs(o->pos[2]) < 0.02;
}

/* What the scene process would publish from a perfect look: the objects on
 * the table, their boxes (major axis first) and true labels. */
static void publish_objects(void)
{
    static int32_t frame;
    hdpmsg_robot_object_t objs[MAX_OBJECTS];
    memset(objs, 0, sizeof objs);
    int n = 0;
    for (int i = 0; G.state && i < G.state->n && n < MAX_OBJECTS; i++) {
        const hdpmsg_robot_sim_object_t *s = &G.state->objects[i];
        if (!on_table(s))
            continue;
        const double *q = s->quat; /* w x y z */
        double yaw = atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
        int x_major = s->size[0] >= s->size[1];
        hdpmsg_robot_object_t *o = &objs[n++];
        o->id = i + 1;
        o->center[0] = o->centroid[0] = s->pos[0];
        o->center[1] = o->centroid[1] = s->pos[1];
        o->center[2] = o->centroid[2] = s->pos[2] + s->size[2] / 2;
        o->half_extent[0] = (x_major ? s->size[0] : s->size[1]) / 2;
        o->half_extent[1] = (x_major ? s->size[1] : s->size[0]) / 2;
        o->half_extent[2] = s->size[2] / 2;
        o->yaw = x_major ? yaw : yaw + M_PI / 2;
        o->label = s->label;
        o->source = HDPMSG_ROBOT_OBJECT_T_SOURCE_USER;
        o->points = 1000;
    }
    int64_t t = wall_us();
    hdpmsg_robot_object_list_t l = {G.state ? G.state->utime : 0, t, t, t, ++frame,
                                    G.state ? G.state->applied_cmd_seq : 0, 0, 0, n, objs};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &G.auth, G.lcm, "ROBOT_OBJECTS", hdpmsg_robot_object_list_t, &l);
    (void)rc; /* the next list, half a second on, stands in for a lost one */
}

/* Handles LCM until pred holds (1) or timeout_s passes (0), publishing
 * object lists when lists is set. */
static int wait_for(int (*pred)(void), double timeout_s, int lists)
{
    double end = now_s() + timeout_s, next_list = 0;
    while (now_s() < end) {
        if (lists && now_s() >= next_list) {
            publish_objects();
            next_list = now_s() + LIST_PERIOD_S;
        }
        lcm_handle_timeout(G.lcm, 20);
        if (G.state && pred())
            return 1;
    }
    return 0;
}

static int drives_enabled(void) { return G.state->can_frames_ok > 100 && !G.state->fault; }

static int placed(void)
{
    const hdpmsg_robot_sim_object_t *o = object(G.name);
    return G.state->applied_cmd_seq >= 1 && o && hypot(o->pos[0] - G.x, o->pos[1] - G.y) < 0.01;
}

static int at_rest(void)
{
    for (int j = 0; j < 6; j++)
        if (fabs(G.state->qd[j]) > REST_RAD_S)
            return 0;
    return 1;
}

static long states_at;
static int later_state(void) { return G.states >= states_at + 10; } /* 1 s of sim state */
static int task_over(void) { return G.task_state >= HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE; }

static int in_bin(const double p[3])
{
    return fabs(p[0] - ROBOT_WC_BIN_CX) < ROBOT_WC_BIN_HALF && fabs(p[1] - ROBOT_WC_BIN_CY) < ROBOT_WC_BIN_HALF &&
           p[2] > -0.01 && p[2] < ROBOT_WC_BIN_HEIGHT;
}

static void pick_by_the_real_processes(void)
{
    double t0 = now_s();
    CHECK_MSG(wait_for(drives_enabled, 60, 0), "no sim state with the drives enabled over CAN within 60 s (%s)",
              G.state ? "faulted" : "no state");
    printf("pick-drives-enabled after %.1f s, sim time %.1f s\n", now_s() - t0, (double)G.state->utime * 1e-6);
    hdpmsg_robot_sim_cmd_t place = {1, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, (char *)G.name, {G.x, G.y}, 0.3, ""};
    int rc;
    ROBOT_AUTH_PUBLISH(rc, &G.auth, G.lcm, "ROBOT_SIM_CMD", hdpmsg_robot_sim_cmd_t, &place);
    CHECK_MSG(rc == 0, "cannot seal and publish the place command");
    CHECK_MSG(wait_for(placed, 20, 0), "the sim did not place %s at %.2f %.2f (sim time %.1f s, applied %d)", G.name, G.x, G.y, (double)G.state->utime * 1e-6, G.state->applied_cmd_seq);
    states_at = G.states;
    wait_for(later_state, 10, 0); /* the object settles */
    const hdpmsg_robot_sim_object_t *o = object(G.name);
    CHECK_MSG(o && on_table(o), "%s not standing on the table after placing", G.name);
    char label[32];
    snprintf(label, sizeof label, "%s", o->label);
    hdpmsg_robot_task_cmd_t task = {TASK_ID, "clear", label, "bin"};
    double t_task = now_s();
    ROBOT_AUTH_PUBLISH(rc, &G.auth, G.lcm, "ROBOT_TASK", hdpmsg_robot_task_cmd_t, &task);
    CHECK_MSG(rc == 0, "cannot seal and publish the task");
    int over = wait_for(task_over, G.timeout_s - (now_s() - t0), 1);
    printf("pick-task %.1f s, sim time %.1f s\n", now_s() - t_task, (double)G.state->utime * 1e-6);
    CHECK_MSG(over, "the task did not end within the time left of %.0f s (state %d: %s)", G.timeout_s, G.task_state,
              G.task_msg);
    CHECK_MSG(G.task_state == HDPMSG_ROBOT_TASK_STATUS_T_STATE_DONE && G.moved == 1 && G.skipped == 0,
              "task state %d, moved %d, skipped %d: %s", G.task_state, G.moved, G.skipped, G.task_msg);
    wait_for(at_rest, 10, 0);
    states_at = G.states;
    wait_for(later_state, 10, 0);
    const hdpmsg_robot_sim_state_t *s = G.state;
    o = object(G.name);
    printf("pick-end q %.6f %.6f %.6f %.6f %.6f %.6f width %.6f can-ok %lld rejected %lld watchdog %d\n", s->q[0],
           s->q[1], s->q[2], s->q[3], s->q[4], s->q[5], s->gripper_width, (long long)s->can_frames_ok,
           (long long)s->can_frames_rejected, s->watchdog_faults);
    printf("pick-object %s at %.3f %.3f %.3f\n", G.name, o->pos[0], o->pos[1], o->pos[2]);
    CHECK_MSG(G.grasp_seen, "the sim never reported %s grasped", G.name);
    CHECK_MSG(in_bin(o->pos), "%s at %.3f %.3f %.3f, not in the bin", G.name, o->pos[0], o->pos[1], o->pos[2]);
    CHECK_MSG(at_rest(), "the arm still moving at the end");
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: guest_pick NAME X Y TIMEOUT_S KEY\n");
        return 2;
    }
    robot_auth_why why;
    if (robot_auth_start(&G.auth, argv[5], NULL, &why) != ROBOT_AUTH_E_OK) {
        printf("FAIL pick_by_the_real_processes: %s\n", why.text);
        return 1;
    }
    G.name = argv[1];
    G.x = atof(argv[2]);
    G.y = atof(argv[3]);
    G.timeout_s = atof(argv[4]);
    if (!(G.lcm = lcm_create(ROBOT_LCM_URL))) {
        printf("FAIL pick_by_the_real_processes: cannot open LCM %s\n", ROBOT_LCM_URL);
        return 1;
    }
    hdpmsg_robot_sim_state_t_subscribe(G.lcm, "ROBOT_SIM_STATE", on_state, NULL);
    hdpmsg_robot_task_status_t_subscribe(G.lcm, "ROBOT_TASK_STATUS", on_status, NULL);
    RUN(pick_by_the_real_processes);
    if (G.state)
        hdpmsg_robot_sim_state_t_destroy(G.state);
    lcm_destroy(G.lcm);
    CHECK_EXIT();
}
