/* The 500 Hz CAN master loop: reads the drives' state frames, follows the
 * current trajectory, and sends one command per node and a SYNC each cycle.
 * Nothing in ctl_loop_cycle allocates, locks or blocks. */
#define _GNU_SOURCE
#include "ctl.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "robot/workcell.h"

void ctl_loop_init(ctl_loop *l, robot_can_bus *bus, const robot_can_keys *keys, double width_m)
{
    memset(l, 0, sizeof *l);
    l->bus = bus;
    l->off.prev_run_delay_ns = -1;
    l->off.prev_cpu = -1;
    robot_can_rx_init(&l->rx, ROBOT_CAN_SIDE_CONTROLLER, keys, robot_can_now_us() - ROBOT_CAN_FV_SKEW_US);
    if (keys)
        l->key = keys->master;
    atomic_store(&l->width_um, lround(width_m * 1e6));
}

static void publish_begin(ctl_state *s) { atomic_fetch_add(&s->seq, 1); }
static void publish_end(ctl_state *s) { atomic_fetch_add(&s->seq, 1); }

void ctl_loop_read_state(ctl_loop *l, ctl_state *out)
{
    unsigned a, b;
    do {
        a = atomic_load(&l->state.seq);
        memcpy((char *)out + sizeof out->seq, (const char *)&l->state + sizeof out->seq,
               sizeof *out - sizeof out->seq);
        b = atomic_load(&l->state.seq);
    } while (a != b || (a & 1u));
}

static void on_state(ctl_loop *l, const robot_can_msg *m)
{
    int i = m->node - 1;
    publish_begin(&l->state);
    if (m->node == ROBOT_CAN_GRIPPER_NODE) {
        l->state.width = m->position;
    } else {
        l->state.q[i] = m->position;
        l->state.qd[i] = m->velocity;
    }
    l->state.status[i] = m->flags;
    l->seen[i] = 1;
    int all = 1;
    for (int k = 0; k < (int)ROBOT_CAN_NODES; k++)
        all &= l->seen[k];
    l->state.valid = all;
    publish_end(&l->state);
}

static int any_fault(const ctl_loop *l)
{
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++)
        if (l->state.status[i] & ROBOT_CAN_ST_FAULT)
            return 1;
    return 0;
}

static void receive(ctl_loop *l)
{
    struct canfd_frame f;
    robot_can_msg m;
    while (robot_can_recv(l->bus, &f, 0) == ROBOT_CAN_OK) {
        l->frames_received++;
        if (robot_can_rx_accept(&l->rx, &f, &m) == ROBOT_CAN_OK && m.kind == ROBOT_CAN_STATE)
            on_state(l, &m);
    }
}

/* Seals m with the next FV and sends it. */
static void send_msg(ctl_loop *l, robot_can_msg *m)
{
    struct canfd_frame f;
    m->fv = robot_can_fv_next(&l->fv, l->now_us);
    if (robot_can_encode(m, &l->key, &f) == ROBOT_CAN_OK && robot_can_send(l->bus, &f) == ROBOT_CAN_OK)
        l->frames_sent++;
}

/* The command of this cycle: the trajectory, or holding the last target. The
 * trajectory's clock advances by at most two periods a cycle, so a late cycle
 * slows the motion down instead of making the target jump. */
static void follow(ctl_loop *l, int64_t now_ns)
{
    int p = atomic_exchange(&l->pending, 0);
    double dt = l->last_ns ? (double)(now_ns - l->last_ns) * 1e-9 : 0;
    if (p) {
        l->active = p - 1;
        l->traj_t = 0;
        dt = 0;
        atomic_store(&l->busy, 1);
    }
    if (atomic_load(&l->busy)) {
        const robot_traj *t = &l->traj[l->active];
        l->traj_t += fmin(fmax(dt, 0), 2 * CTL_PERIOD_NS * 1e-9);
        robot_traj_eval(t, l->traj_t, l->q_cmd, l->qd_cmd);
        if (l->traj_t >= t->duration)
            atomic_store(&l->busy, 0);
    } else {
        memset(l->qd_cmd, 0, sizeof l->qd_cmd);
    }
}

static void command(ctl_loop *l, uint8_t flags)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = ROBOT_CAN_COMMAND;
    m.flags = flags;
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        m.node = (uint8_t)(i + 1);
        if (m.node == ROBOT_CAN_GRIPPER_NODE) {
            m.position = (double)atomic_load(&l->width_um) * 1e-6;
            m.velocity = 0;
        } else {
            m.position = l->q_cmd[i];
            m.velocity = l->qd_cmd[i];
        }
        send_msg(l, &m);
    }
}

static void heartbeat(ctl_loop *l, int64_t now_ns)
{
    if (now_ns - l->last_heartbeat_ns < 100000000LL)
        return;
    l->last_heartbeat_ns = now_ns;
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = ROBOT_CAN_HEARTBEAT;
    m.node = ROBOT_CAN_MASTER_NODE;
    m.nmt = ROBOT_CAN_NMT_OPERATIONAL;
    send_msg(l, &m);
}

void ctl_loop_cycle(ctl_loop *l, int64_t now_ns)
{
    l->cycles++;
    l->now_us = robot_can_now_us();
    receive(l);
    if (l->state.valid) {
        uint8_t flags = ROBOT_CAN_CTL_ENABLE;
        if (!l->holding_init || any_fault(l)) {
            /* start, or a drive holds after a watchdog fault: take over from
             * where the arm is, without a jump, and reset the fault */
            if (l->holding_init && atomic_exchange(&l->busy, 0)) {
                atomic_store(&l->aborted, 1);
            }
            if (l->holding_init)
                atomic_fetch_add(&l->faults_seen, (uint_fast64_t)any_fault(l));
            memcpy(l->q_cmd, l->state.q, sizeof l->q_cmd);
            memset(l->qd_cmd, 0, sizeof l->qd_cmd);
            l->holding_init = 1;
            flags |= ROBOT_CAN_CTL_FAULT_RESET;
        } else {
            follow(l, now_ns);
        }
        command(l, flags);
    }
    l->last_ns = now_ns;
    robot_can_msg sync;
    memset(&sync, 0, sizeof sync);
    sync.kind = ROBOT_CAN_SYNC;
    send_msg(l, &sync);
    heartbeat(l, now_ns);
}

/* The lateness into the histogram; 1 when the cycle was missed. */
static int record(ctl_loop *l, int64_t late_ns)
{
    int64_t us = late_ns < 0 ? 0 : late_ns / 1000;
    l->jitter_hist[us < CTL_JITTER_BINS ? us : CTL_JITTER_BINS - 1]++;
    if (late_ns <= CTL_PERIOD_NS)
        return 0;
    l->missed++;
    return 1;
}

void ctl_loop_record_lateness(ctl_loop *l, int64_t late_ns)
{
    l->off.missed_own += (uint64_t)record(l, late_ns);
}

static uint64_t cpu_bit(int cpu)
{
    return cpu >= 0 && cpu < CTL_STEAL_CPUS ? 1ull << cpu : 0;
}

/* A miss at now_ns, late_ns late, waits for the steal reading a tick after
 * it; the window starts at the newest reading a tick before the previous
 * wake (the oldest kept when none is that old). */
static void pend(ctl_offcpu_track *o, int64_t now_ns, int64_t late_ns, int cpu)
{
    if (!o->pending) {
        int64_t from = now_ns - late_ns - CTL_PERIOD_NS - o->tick_ns; /* the previous due time: at or before its wake */
        int k = 0;
        while (k + 1 < o->nsnap && o->snap[k + 1].t_ns <= from)
            k++;
        o->pending_base = o->snap[k];
        o->pending_cpus = 0;
    }
    o->pending++;
    o->pending_cpus |= cpu_bit(o->prev_cpu) | cpu_bit(cpu);
    o->pending_until_ns = now_ns + o->tick_ns;
}

/* A missed wake is judged by the lateness it adds to the one carried over
 * from the previous wake (a period less than that wake's): the wakes that
 * catch up after a stall add almost none, and are the stall's. */
void ctl_loop_record_wake(ctl_loop *l, int64_t now_ns, int64_t late_ns, int64_t run_delay_ns, int cpu)
{
    ctl_offcpu_track *o = &l->off;
    if (record(l, late_ns)) {
        int64_t carried = o->prev_late_ns - CTL_PERIOD_NS, added = late_ns - (carried > 0 ? carried : 0);
        ctl_miss_cause c = added <= CTL_PERIOD_NS ? o->prev_cause : CTL_MISS_NONE; /* the previous miss's, or judged anew */
        if (c == CTL_MISS_PENDING && !o->pending)
            c = CTL_MISS_NONE;
        if (c == CTL_MISS_NONE)
            c = o->prev_run_delay_ns >= 0 && run_delay_ns >= 0 && 2 * (run_delay_ns - o->prev_run_delay_ns) >= added
                    ? CTL_MISS_GUEST
                : o->tick_ns > 0 && o->nsnap > 0 ? CTL_MISS_PENDING
                                                 : CTL_MISS_OWN;
        if (c == CTL_MISS_GUEST)
            o->missed_guest++;
        else if (c == CTL_MISS_PENDING)
            pend(o, now_ns, late_ns, cpu);
        else
            o->missed_own++;
        o->prev_cause = c;
    }
    o->prev_late_ns = late_ns;
    o->prev_run_delay_ns = run_delay_ns;
    o->prev_cpu = cpu;
}

void ctl_loop_set_steal_tick(ctl_loop *l, int64_t tick_ns)
{
    l->off.tick_ns = tick_ns > 0 ? tick_ns : 0;
}

/* 1 when a CPU of the pending window's advanced from its base to s. */
static int stolen(const ctl_offcpu_track *o, const ctl_steal_snap *s)
{
    const ctl_steal_snap *b = &o->pending_base;
    for (int k = 0; k < s->n && k < b->n; k++)
        if ((o->pending_cpus & cpu_bit(k)) && b->steal_ns[k] >= 0 && s->steal_ns[k] > b->steal_ns[k])
            return 1;
    return 0;
}

void ctl_loop_record_steal(ctl_loop *l, int64_t t_ns, const int64_t *steal_ns, int n)
{
    ctl_offcpu_track *o = &l->off;
    if (o->tick_ns <= 0 || n <= 0)
        return;
    if (o->nsnap == CTL_STEAL_SNAPS)
        memmove(o->snap, o->snap + 1, (CTL_STEAL_SNAPS - 1) * sizeof *o->snap);
    else
        o->nsnap++;
    ctl_steal_snap *s = &o->snap[o->nsnap - 1];
    s->t_ns = t_ns;
    s->n = n < CTL_STEAL_CPUS ? n : CTL_STEAL_CPUS;
    memcpy(s->steal_ns, steal_ns, (size_t)s->n * sizeof *steal_ns);
    if (o->pending && t_ns >= o->pending_until_ns) {
        if (stolen(o, s))
            o->missed_host += o->pending;
        else
            o->missed_own += o->pending;
        o->pending = 0;
    }
}

void ctl_loop_offcpu_flush(ctl_loop *l)
{
    l->off.missed_own += l->off.pending;
    l->off.pending = 0;
}

double ctl_loop_jitter_us(const ctl_loop *l, double p)
{
    uint64_t total = 0, acc = 0;
    for (int i = 0; i < CTL_JITTER_BINS; i++)
        total += l->jitter_hist[i];
    if (!total)
        return 0;
    for (int i = 0; i < CTL_JITTER_BINS; i++) {
        acc += l->jitter_hist[i];
        if ((double)acc >= p * (double)total)
            return i + 1; /* upper edge of the bin */
    }
    return CTL_JITTER_BINS;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* Waits while a trajectory is queued or running; 0 when the loop has ended. */
static int wait_idle(ctl_loop *l)
{
    while (atomic_load(&l->pending) || atomic_load(&l->busy)) {
        if (atomic_load(&l->stopped))
            return 0;
        sleep_ms(2);
    }
    return 1;
}

int ctl_loop_run_traj(ctl_loop *l, const robot_traj *t)
{
    if (!wait_idle(l) || atomic_load(&l->stopped))
        return -1;
    int k = 1 - l->active;
    l->traj[k] = *t;
    atomic_store(&l->aborted, 0);
    atomic_store(&l->pending, k + 1);
    if (!wait_idle(l))
        return -1; /* stopped (SIGTERM) mid-motion: the caller unwinds instead of waiting forever */
    return atomic_load(&l->aborted) ? -1 : 0;
}

void ctl_loop_set_gripper(ctl_loop *l, double width_m)
{
    atomic_store(&l->width_um, lround(width_m * 1e6));
}
