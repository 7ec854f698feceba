/* The CAN drive nodes of the sim: joints 1..6 and the gripper (node 7).
 * Commands received between two SYNCs are latched at the SYNC (CiA 402
 * synchronous mode); a node without a valid command for SIM_WATCHDOG_NS holds
 * its measured position and reports a fault until a fault reset. A frame the
 * receiver refuses (forged, replayed, tampered) is no command: it neither
 * moves a node nor feeds its watchdog. */
#include "sim.h"

#include <math.h>
#include <string.h>

void sim_drives_init(sim_drives *dr, const robot_can_keys *keys, const double pos[ROBOT_CAN_NODES])
{
    memset(dr, 0, sizeof *dr);
    robot_can_rx_init(&dr->rx, ROBOT_CAN_SIDE_DRIVES, keys, robot_can_now_us() - ROBOT_CAN_FV_SKEW_US);
    dr->key = keys->nodes;
    memcpy(dr->q, pos, sizeof dr->q);
}

static void on_command(sim_drives *dr, const robot_can_msg *m, int64_t now_ns)
{
    int i = m->node - 1;
    if (dr->fault[i] && !(m->flags & ROBOT_CAN_CTL_FAULT_RESET))
        return; /* a faulted node needs a fault reset */
    dr->pend_q[i] = m->position;
    dr->pend_v[i] = m->velocity;
    dr->pend_flags[i] = m->flags;
    dr->pend_have[i] = 1;
    dr->last_cmd_ns[i] = now_ns;
}

static void latch(sim_drives *dr)
{
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        if (!dr->pend_have[i])
            continue;
        dr->pend_have[i] = 0;
        dr->enabled[i] = dr->pend_flags[i] & ROBOT_CAN_CTL_ENABLE;
        dr->fault[i] = 0;
        if (dr->enabled[i]) {
            dr->q[i] = dr->pend_q[i];
            dr->v[i] = dr->pend_v[i];
        } else {
            dr->v[i] = 0;
        }
    }
}

int sim_drives_on_frame(sim_drives *dr, const struct canfd_frame *f, int64_t now_ns)
{
    robot_can_msg m;
    if (robot_can_rx_accept(&dr->rx, f, &m) != ROBOT_CAN_OK)
        return 0;
    if (m.kind == ROBOT_CAN_COMMAND) {
        on_command(dr, &m, now_ns);
    } else if (m.kind == ROBOT_CAN_SYNC) {
        latch(dr);
        return 1;
    }
    return 0;
}

void sim_drives_watchdog(sim_drives *dr, const double pos[ROBOT_CAN_NODES], int64_t now_ns)
{
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        if (!dr->enabled[i] || dr->fault[i] || now_ns - dr->last_cmd_ns[i] <= SIM_WATCHDOG_NS)
            continue;
        dr->fault[i] = 1;
        dr->enabled[i] = 0;
        dr->emcy_due[i] = 1;
        dr->q[i] = pos[i];
        dr->v[i] = 0;
        dr->pend_have[i] = 0;
        dr->watchdog_faults++;
    }
}

/* A node's frame of kind, its other fields zero, with the drives' next FV. */
static robot_can_msg node_msg(sim_drives *dr, robot_can_kind kind, int i, uint64_t now_us)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.node = (uint8_t)(i + 1);
    m.fv = robot_can_fv_next(&dr->fv, now_us);
    return m;
}

/* m sealed into out[n]; the count of frames in out after it. */
static int put(const sim_drives *dr, const robot_can_msg *m, struct canfd_frame *out, int n)
{
    return robot_can_encode(m, &dr->key, &out[n]) == ROBOT_CAN_OK ? n + 1 : n;
}

int sim_drives_state_frames(sim_drives *dr, const double pos[ROBOT_CAN_NODES],
                            const double vel[ROBOT_CAN_NODES], int grasped, struct canfd_frame *out)
{
    int n = 0;
    const uint64_t now_us = robot_can_now_us();
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        robot_can_msg m = node_msg(dr, ROBOT_CAN_STATE, i, now_us);
        double lim = i + 1 == (int)ROBOT_CAN_GRIPPER_NODE ? ROBOT_CAN_GRIPPER_POS_MAX : ROBOT_CAN_JOINT_POS_MAX;
        double lo = i + 1 == (int)ROBOT_CAN_GRIPPER_NODE ? 0.0 : -lim;
        m.position = fmax(lo, fmin(lim, pos[i]));
        m.velocity = fmax(-ROBOT_CAN_VEL_MAX, fmin(ROBOT_CAN_VEL_MAX, vel[i]));
        m.flags = (uint8_t)((dr->enabled[i] ? ROBOT_CAN_ST_ENABLED : 0) |
                            (dr->fault[i] ? ROBOT_CAN_ST_FAULT | ROBOT_CAN_ST_HOLDING : 0) |
                            (!dr->enabled[i] ? ROBOT_CAN_ST_HOLDING : 0) |
                            (i + 1 == (int)ROBOT_CAN_GRIPPER_NODE && grasped ? ROBOT_CAN_ST_GRASPED : 0));
        n = put(dr, &m, out, n);
    }
    return n;
}

int sim_drives_emcy_frames(sim_drives *dr, struct canfd_frame *out)
{
    int n = 0;
    const uint64_t now_us = robot_can_now_us();
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        if (!dr->emcy_due[i])
            continue;
        dr->emcy_due[i] = 0;
        robot_can_msg m = node_msg(dr, ROBOT_CAN_EMCY, i, now_us);
        m.emcy = ROBOT_CAN_EMCY_HEARTBEAT;
        n = put(dr, &m, out, n);
    }
    return n;
}

int sim_drives_heartbeat_frames(sim_drives *dr, struct canfd_frame *out)
{
    int n = 0;
    const uint64_t now_us = robot_can_now_us();
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++) {
        robot_can_msg m = node_msg(dr, ROBOT_CAN_HEARTBEAT, i, now_us);
        m.nmt = dr->enabled[i] ? ROBOT_CAN_NMT_OPERATIONAL : ROBOT_CAN_NMT_PREOP;
        n = put(dr, &m, out, n);
    }
    return n;
}

int sim_drives_any_fault(const sim_drives *dr)
{
    for (int i = 0; i < (int)ROBOT_CAN_NODES; i++)
        if (dr->fault[i])
            return 1;
    return 0;
}
