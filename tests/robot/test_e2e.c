/* Multi-process tests in a private network namespace made here (unshare):
 *  - the watchdog: a silenced controller makes the sim hold with a fault, and
 *    a restarted controller resumes without a jump;
 *  - a short demo, with the objects' final places checked from the sim's own
 *    state: every object of the cleared category in the bin, none other.
 * Processes are started with fork/exec and ended by their pids. */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "check.h"
#include "robot/robot_lcm.h"
#include "robot/workcell.h"
#include "hdpmsg_robot_sim_state_t.h"

static const char *B = "build";
static hdpmsg_robot_sim_state_t *state;
static long states, states_seen;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_sim_state_t *s, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    if (state)
        hdpmsg_robot_sim_state_t_destroy(state);
    state = hdpmsg_robot_sim_state_t_copy(s);
    states++;
}

static pid_t start(const char *log, char *const argv[])
{
    pid_t pid = fork();
    if (pid == 0) {
        FILE *f = freopen(log, "w", stdout);
        if (f)
            dup2(fileno(stdout), 2);
        execv(argv[0], argv);
        _exit(127);
    }
    return pid;
}

static void stop(pid_t pid)
{
    if (pid > 0) {
        kill(pid, SIGCONT);
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
}

/* Handles LCM until pred holds (1) or timeout_s passes (0). */
static int wait_state(lcm_t *lcm, int (*pred)(void), double timeout_s)
{
    double end = now_s() + timeout_s;
    while (now_s() < end) {
        lcm_handle_timeout(lcm, 20);
        if (state && pred())
            return 1;
    }
    return 0;
}

static int fault_on(void) { return state->fault == 1; }
static int fault_off(void) { return state->fault == 0; }
static int frames_flowing(void) { return state->can_frames_ok > 1000 && state->fault == 0; }

static double q_dist(const double *a, const double *b)
{
    double d = 0;
    for (int j = 0; j < 6; j++)
        d = fmax(d, fabs(a[j] - b[j]));
    return d;
}

static lcm_t *lcm;
static char logdir[256];
static char cell[64] = "/tmp/hdp-e2e-cell.XXXXXX"; /* a fresh cell's keys (hdp-keys init) */

static pid_t start_sim(void)
{
    char log[300];
    snprintf(log, sizeof log, "%s/sim.log", logdir);
    char bin[128], key[128];
    snprintf(bin, sizeof bin, "%s/sim/hdp_sim", B);
    snprintf(key, sizeof key, "%s/keys/sim.key", cell);
    char *argv[] = {bin, "--camera-hz", "2", "--key", key, NULL};
    return start(log, argv);
}

static pid_t start_controller(int k)
{
    char log[300], bin[128], key[128];
    snprintf(log, sizeof log, "%s/controller%d.log", logdir, k);
    snprintf(bin, sizeof bin, "%s/runtime/hdp_controller", B);
    snprintf(key, sizeof key, "%s/keys/controller.key", cell);
    char *argv[] = {bin, "--key", key, NULL};
    return start(log, argv);
}

static void watchdog_holds_and_a_restarted_controller_resumes(void)
{
    /* every step runs, then the processes are ended, then the checks */
    pid_t sim = start_sim(), ctl = start_controller(1);
    double before[6] = {0}, hold[6] = {0}, held_later[6] = {0}, after[6] = {0};
    int flowing = wait_state(lcm, frames_flowing, 20), held = 0, still_faulted = 0, resumed = 0;
    if (flowing) {
        memcpy(before, state->q, sizeof before);
        kill(ctl, SIGSTOP); /* silence, as a hung controller */
        held = wait_state(lcm, fault_on, 5.0);
    }
    if (held) {
        memcpy(hold, state->q, sizeof hold);
        double until = now_s() + 0.5;
        while (now_s() < until)
            lcm_handle_timeout(lcm, 20);
        memcpy(held_later, state->q, sizeof held_later);
        still_faulted = state->fault == 1 && state->watchdog_faults >= 7;
        kill(ctl, SIGKILL);
        waitpid(ctl, NULL, 0);
        ctl = start_controller(2);
        resumed = wait_state(lcm, fault_off, 10);
        memcpy(after, state->q, sizeof after);
    }
    stop(ctl);
    stop(sim);
    CHECK_MSG(flowing, "no CAN traffic between controller and sim");
    CHECK_MSG(held, "no fault after the controller went silent");
    CHECK(still_faulted);
    CHECK_MSG(q_dist(held_later, hold) < 2e-3, "moved by %g rad while holding", q_dist(held_later, hold));
    CHECK(q_dist(hold, before) < 2e-3);
    CHECK_MSG(resumed, "the restarted controller did not clear the fault");
    CHECK_MSG(q_dist(after, hold) < 2e-3, "jumped by %g rad on restart", q_dist(after, hold));
}

static int three_new_states(void) { return states >= states_seen + 3; }

/* One stall of the simulator by 1.5 watchdog times while the controller runs:
 * 1 when the drives counted no fault for it. */
static int stall_once(int *flowing, int *after_states, int *faults_before, int *faults_after, int *fault)
{
    if (state) /* the last run's */
        hdpmsg_robot_sim_state_t_destroy(state);
    state = NULL;
    pid_t sim = start_sim(), ctl = start_controller(3);
    *flowing = wait_state(lcm, frames_flowing, 20);
    *faults_before = *faults_after = *fault = -1;
    if (*flowing) {
        *faults_before = state->watchdog_faults;
        kill(sim, SIGSTOP);
        /* within the 128 periods the sequence counters span
         * (docs/can-protocol.md): the commands sent meanwhile stay valid */
        struct timespec stall = {0, 150000000L};
        nanosleep(&stall, NULL);
        kill(sim, SIGCONT);
        states_seen = states;
        /* a caught-up sim faults on its first cycle back: three states (0.3 s
         * of sim time) show it */
        wait_state(lcm, three_new_states, 5.0);
        *faults_after = state->watchdog_faults;
        *fault = state->fault;
    }
    *after_states = states > states_seen;
    stop(ctl);
    stop(sim);
    return *flowing && *after_states && *faults_after == *faults_before && *fault == 0;
}

/* The host can stop the simulator itself (a VM's vCPU taken away); its
 * simulated time leaves that out, so its drives must not count the gap as
 * the controller's silence. A loaded host can also stop the controller for a
 * watchdog time, which is a true fault: so the stall is tried up to three
 * times, and a sim whose drives count its own stall fails all three. */
static void a_stalled_sim_does_not_fault_its_drives(void)
{
    int flowing = 0, after_states = 0, faults_before = -1, faults_after = -1, fault = -1, ok = 0;
    for (int attempt = 0; attempt < 3 && !ok; attempt++)
        ok = stall_once(&flowing, &after_states, &faults_before, &faults_after, &fault);
    CHECK_MSG(flowing, "no CAN traffic between controller and sim");
    CHECK_MSG(after_states, "no sim state after the stall");
    CHECK_MSG(ok, "watchdog faults %d -> %d, fault %d (3 tries)", faults_before, faults_after, fault);
}

static int in_bin(const double *p)
{
    return fabs(p[0] - ROBOT_WC_BIN_CX) < ROBOT_WC_BIN_HALF && fabs(p[1] - ROBOT_WC_BIN_CY) < ROBOT_WC_BIN_HALF &&
           p[2] < ROBOT_WC_BIN_HEIGHT;
}

static int new_state(void) { return states > states_seen; }

static void short_demo_clears_one_category_into_the_bin(void)
{
    char dict[512] = "", cmd[600], log[300], bin[4][128], model[] = "/tmp/hdp-e2e-model.XXXXXX";
    snprintf(cmd, sizeof cmd, "BUILD=%s tools/demo/make_dict", B);
    FILE *f = popen(cmd, "r");
    CHECK(f && fgets(dict, sizeof dict, f));
    pclose(f);
    dict[strcspn(dict, "\n")] = 0;
    CHECK(mkdtemp(model));
    char url[] = ROBOT_LCM_URL;
    snprintf(bin[0], sizeof bin[0], "%s/runtime/hdp-recognizer", B);
    snprintf(bin[1], sizeof bin[1], "%s/runtime/hdp_scene", B);
    snprintf(bin[2], sizeof bin[2], "%s/tools/demo/hdp_demo", B);
    char key[3][128];
    snprintf(key[0], sizeof key[0], "%s/keys/recognizer.key", cell);
    snprintf(key[1], sizeof key[1], "%s/keys/scene.key", cell);
    snprintf(key[2], sizeof key[2], "%s/keys/user.key", cell);
    char *rec_argv[] = {bin[0], "--lcm-url", url, "--model-dir", model, "--dictionary", dict, "--key", key[0], NULL};
    char *scene_argv[] = {bin[1], "--key", key[1], NULL};
    pid_t sim = start_sim(), ctl = start_controller(3);
    snprintf(log, sizeof log, "%s/recognizer.log", logdir);
    pid_t rec = start(log, rec_argv);
    snprintf(log, sizeof log, "%s/scene.log", logdir);
    pid_t scene = start(log, scene_argv);
    snprintf(log, sizeof log, "%s/demo.log", logdir);
    char *demo_argv[] = {bin[2], "--seed", "3", "--new", "2", "--label", "bottle", "--out", logdir,
                         "--key", key[2], NULL};
    pid_t demo = start(log, demo_argv);
    int status = -1;
    waitpid(demo, &status, 0);
    while (lcm_handle_timeout(lcm, 0) > 0) /* states queued during the demo are old */
        ;
    states_seen = states;
    int have = wait_state(lcm, new_state, 5);
    int binned = 0, placed = 0, wrong = 0, n_objects = have ? state->n : -1;
    for (int i = 0; have && i < state->n; i++) {
        const hdpmsg_robot_sim_object_t *o = &state->objects[i];
        if (hypot(o->pos[0], o->pos[1]) > 1.5)
            continue; /* never placed: parked off the table */
        placed++;
        int target = !strcmp(o->label, "bottle");
        binned += target && in_bin(o->pos);
        wrong += target != in_bin(o->pos);
    }
    stop(scene);
    stop(rec);
    stop(ctl);
    stop(sim);
    snprintf(cmd, sizeof cmd, "rm -rf %s", model);
    CHECK(system(cmd) == 0);
    CHECK_MSG(have, "no sim state after the demo");
    CHECK_MSG(WIFEXITED(status) && WEXITSTATUS(status) == 0, "the demo failed (see %s/demo.log)", logdir);
    CHECK_MSG(placed >= 4 && binned >= 1 && wrong == 0, "%d placed, %d bottles in the bin, %d misplaced (of %d)",
              placed, binned, wrong, n_objects);
}

static int private_network(const char **why)
{
    if (unshare(CLONE_NEWNET) != 0) {
        *why = "unshare(CLONE_NEWNET) refused (needs root or user namespaces)";
        return 0;
    }
    if (system("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo") != 0) {
        *why = "cannot bring up lo with multicast in the namespace";
        return 0;
    }
    return 1;
}

/* A fresh cell's keys in a temporary directory: cell/keys. */
static int make_cell(void)
{
    char cmd[300];
    if (!mkdtemp(cell))
        return -1;
    snprintf(cmd, sizeof cmd, "%s/runtime/hdp-keys init %s/keys", B, cell);
    return system(cmd) == 0 ? 0 : -1;
}

int main(void)
{
    const char *env = getenv("BUILD");
    if (env && *env)
        B = env;
    snprintf(logdir, sizeof logdir, "%s/test-logs/robot-e2e", B);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "mkdir -p %s", logdir);
    const char *why = "";
    if (make_cell() != 0) {
        printf("FAIL e2e_setup: cannot make a cell's keys in %s\n", cell);
        return 1;
    }
    if (system(cmd) != 0 || !private_network(&why)) {
        printf("SKIP watchdog_holds_and_a_restarted_controller_resumes: %s\n", why);
        printf("SKIP short_demo_clears_one_category_into_the_bin: %s\n", why);
        return 0;
    }
    lcm = lcm_create(ROBOT_LCM_URL);
    if (!lcm) {
        printf("FAIL e2e_setup: cannot open LCM in the namespace\n");
        return 1;
    }
    hdpmsg_robot_sim_state_t_subscribe(lcm, "ROBOT_SIM_STATE", on_state, NULL);
    RUN(watchdog_holds_and_a_restarted_controller_resumes);
    RUN(a_stalled_sim_does_not_fault_its_drives);
    RUN(short_demo_clears_one_category_into_the_bin);
    lcm_destroy(lcm);
    snprintf(cmd, sizeof cmd, "rm -rf %s", cell);
    if (system(cmd) != 0)
        printf("# could not remove %s\n", cell);
    CHECK_EXIT();
}
