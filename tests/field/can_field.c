/* The controller and the sim's drive nodes over a real SocketCAN interface
 * (issue 15), run inside the test guest (tests/field/test_guest.sh):
 *
 *   can_field pick IF KEYRING a planned pick (home, over the object, down, close
 *                            the gripper, up) run by the controller's 500 Hz
 *                            loop against the sim's drives, both on IF; the
 *                            drives follow the commands exactly (an ideal
 *                            plant), and at the end every joint must be where
 *                            each motion ended. Prints PASS/FAIL lines and
 *                            "pick-frames controller N drives N".
 *   can_field drives IF N S KEYRING
 *                            the sim's drive nodes on IF for N frames or S
 *                            seconds, with the keys of the cell's KEYRING:
 *                            each frame is printed "accepted KIND NODE" or
 *                            "refused REASON" as the drives' own receiver
 *                            judged it, a SYNC's latch as "latched NODE
 *                            POSITION" for every node that took a command.
 * Both take their keys from the cell's KEYRING (the controller's and the
 * drives' CAN keys, as hdp_controller and hdp_sim derive them).
 */
#define _GNU_SOURCE
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "check.h"
#include "ctl.h"
#include "robot/workcell.h"
#include "sim.h"

static const char *const kind_name[ROBOT_CAN_KINDS] = {"sync", "command", "state", "heartbeat", "emcy"};
static char bus_name[64];

typedef struct rig {
    robot_can_bus ctl_bus, drv_bus;
    sim_drives dr;
    ctl_loop loop;
    int64_t now;
    uint64_t drv_sent;
    int lost_sync;
} rig;

static rig R;


static int wait_readable(int fd, int timeout_ms)
{
    struct pollfd p = {fd, POLLIN, 0};
    return poll(&p, 1, timeout_ms) == 1;
}

/* The drives: every frame up to the SYNC (the bus delivers asynchronously),
 * then the state frames, the watchdog and its EMCYs. */
static void drives_side(rig *r)
{
    struct canfd_frame f, out[8];
    int synced = 0;
    while (!synced && robot_can_recv(&r->drv_bus, &f, 1000000000LL) == ROBOT_CAN_OK)
        if (sim_drives_on_frame(&r->dr, &f, r->now)) {
            double v[7] = {0};
            int n = sim_drives_state_frames(&r->dr, r->dr.q, v, 0, out);
            for (int i = 0; i < n; i++)
                r->drv_sent += robot_can_send(&r->drv_bus, &out[i]) == ROBOT_CAN_OK;
            synced = 1;
        }
    r->lost_sync += !synced;
    sim_drives_watchdog(&r->dr, r->dr.q, r->now);
    int n = sim_drives_emcy_frames(&r->dr, out);
    for (int i = 0; i < n; i++)
        r->drv_sent += robot_can_send(&r->drv_bus, &out[i]) == ROBOT_CAN_OK;
    wait_readable(r->ctl_bus.fd, 1000); /* the controller reads what has come */
}

static void run_cycles(rig *r, int n)
{
    for (int k = 0; k < n; k++) {
        ctl_loop_cycle(&r->loop, r->now);
        drives_side(r);
        r->now += CTL_PERIOD_NS;
    }
}

static robot_can_keys cell_keys;

/* The CAN keys of the cell's keyring (0), or a FAIL line (-1). */
static int load_keys(const char *keyring)
{
    char why[240];
    if (robot_can_keys_load(&cell_keys, NULL, keyring, 0, why, sizeof why) == ROBOT_CAN_OK)
        return 0;
    printf("FAIL can_field_keys: %s\n", why);
    return -1;
}

static void pick_over_socketcan(void)
{
    CHECK(robot_can_open(&R.ctl_bus, bus_name, ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_OK);
    CHECK(robot_can_open(&R.drv_bus, bus_name, ROBOT_CAN_SIDE_DRIVES) == ROBOT_CAN_OK);
    CHECK(R.ctl_bus.link == ROBOT_CAN_LINK_SOCKETCAN && R.drv_bus.link == ROBOT_CAN_LINK_SOCKETCAN);
    const double home[6] = ROBOT_WC_HOME_Q;
    double pos[7] = {home[0], home[1], home[2], home[3], home[4], home[5], 0.08};
    sim_drives_init(&R.dr, &cell_keys, pos);
    ctl_loop_init(&R.loop, &R.ctl_bus, &cell_keys, 0.08);
    R.now = 1000000000LL;
    run_cycles(&R, 10); /* power-on fault, cleared by the controller's fault reset */
    ctl_state st;
    ctl_loop_read_state(&R.loop, &st);
    CHECK_MSG(st.valid && !sim_drives_any_fault(&R.dr), "state valid %d, fault %d", st.valid,
              sim_drives_any_fault(&R.dr));
    ctl_object box = {1, {0.5, 0.0, 0.03}, {0.03, 0.02, 0.03}, 0.3};
    hdp_cl_world *w = NULL;
    ctl_plan plan;
    CHECK(hdp_cl_create(&w) == ROBOT_OK && ctl_world_build(w, &box, 1) == ROBOT_OK);
    robot_status ps = ctl_plan_pick_place(w, st.q, &box, 0, 1.0, &plan);
    hdp_cl_destroy(w);
    CHECK_MSG(ps == ROBOT_OK && plan.n >= 3, "plan: %s, %d steps", robot_status_str(ps), plan.n);
    /* the pick: every step until the gripper has closed and the arm moved on */
    int steps = 0, closed = 0;
    while (steps < plan.n && !(closed && plan.step[steps - 1].width < 0.079)) {
        const ctl_step *s = &plan.step[steps++];
        ctl_loop_set_gripper(&R.loop, s->width);
        closed |= s->width < 0.079;
        R.loop.traj[1 - R.loop.active] = s->traj;
        atomic_store(&R.loop.pending, 2 - R.loop.active);
        run_cycles(&R, (int)(s->traj.duration / 0.002) + 5);
        CHECK_MSG(!atomic_load(&R.loop.busy), "step %d still running", steps);
        double q_end[6], qd_end[6];
        robot_traj_eval(&s->traj, s->traj.duration, q_end, qd_end);
        for (int j = 0; j < 6; j++)
            CHECK_MSG(fabs(R.dr.q[j] - q_end[j]) < 1e-5, "step %d joint %d at %.6f, not %.6f", steps, j,
                      R.dr.q[j], q_end[j]);
        CHECK_MSG(fabs(R.dr.q[6] - s->width) < 1e-6, "step %d gripper at %.6f, not %.6f", steps, R.dr.q[6],
                  s->width);
    }
    CHECK_MSG(closed, "the plan never closed the gripper");
    CHECK_MSG(R.lost_sync == 0, "%d cycles without the SYNC arriving", R.lost_sync);
    CHECK_MSG(robot_can_rx_rejected_total(&R.loop.rx) == 0 && robot_can_rx_rejected_total(&R.dr.rx) == 0,
              "rejected: controller %u, drives %u", robot_can_rx_rejected_total(&R.loop.rx),
              robot_can_rx_rejected_total(&R.dr.rx));
    CHECK_MSG(R.dr.watchdog_faults == 0 && atomic_load(&R.loop.faults_seen) == 0, "watchdog faults %u, seen by the controller %llu",
              R.dr.watchdog_faults, (unsigned long long)atomic_load(&R.loop.faults_seen));
    printf("pick-steps %d cycles %llu\n", steps, (unsigned long long)R.loop.cycles);
    printf("pick-frames controller %llu drives %llu\n", (unsigned long long)R.loop.frames_sent,
           (unsigned long long)R.drv_sent);
    robot_can_close(&R.ctl_bus);
    robot_can_close(&R.drv_bus);
}

static uint32_t rejected_by(const robot_can_rx *rx, robot_can_status *why)
{
    for (int s = 0; s < ROBOT_CAN_STATUS_COUNT; s++)
        if (rx->rejected[s]) {
            *why = (robot_can_status)s;
            return rx->rejected[s];
        }
    return 0;
}

/* Judges n frames (or until s seconds pass) with the drives' receiver. */
static int drives(int n, double seconds)
{
    robot_can_bus bus;
    robot_can_status os = robot_can_open(&bus, bus_name, ROBOT_CAN_SIDE_DRIVES);
    if (os != ROBOT_CAN_OK) {
        printf("FAIL drives_open: %s: %s\n", bus_name, robot_can_status_str(os));
        return 1;
    }
    const double home[6] = ROBOT_WC_HOME_Q;
    double pos[7] = {home[0], home[1], home[2], home[3], home[4], home[5], 0.08};
    sim_drives dr;
    sim_drives_init(&dr, &cell_keys, pos);
    printf("drives-ready\n");
    fflush(stdout);
    struct canfd_frame f;
    for (int k = 0; k < n && robot_can_recv(&bus, &f, (int64_t)(seconds * 1e9)) == ROBOT_CAN_OK; k++) {
        robot_can_rx before = dr.rx;
        uint8_t had[ROBOT_CAN_NODES];
        memcpy(had, dr.pend_have, sizeof had);
        int sync = sim_drives_on_frame(&dr, &f, 0);
        robot_can_msg m;
        if (dr.rx.accepted > before.accepted) {
            robot_can_decode(&f, &m);
            printf("accepted %s %u\n", kind_name[m.kind], m.node);
        } else {
            robot_can_rx delta = dr.rx;
            for (int s = 0; s < ROBOT_CAN_STATUS_COUNT; s++)
                delta.rejected[s] -= before.rejected[s];
            robot_can_status reason = ROBOT_CAN_OK;
            rejected_by(&delta, &reason);
            printf("refused %s\n", robot_can_status_str(reason));
        }
        for (int i = 0; sync && i < (int)ROBOT_CAN_NODES; i++)
            if (had[i])
                printf("latched %d %.6f\n", i + 1, dr.q[i]);
        fflush(stdout);
    }
    robot_can_close(&bus);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3)
        snprintf(bus_name, sizeof bus_name, "socketcan:%s", argv[2]);
    if (argc == 4 && strcmp(argv[1], "pick") == 0) {
        if (load_keys(argv[3]) != 0)
            return 1;
        RUN(pick_over_socketcan);
        CHECK_EXIT();
    }
    if (argc == 6 && strcmp(argv[1], "drives") == 0)
        return load_keys(argv[5]) != 0 ? 1 : drives(atoi(argv[3]), atof(argv[4]));
    fprintf(stderr, "usage: can_field pick IF KEYRING | can_field drives IF N SECONDS KEYRING\n");
    return 2;
}
