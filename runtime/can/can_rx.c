/* The receiving side of the SecOC-style freshness: a truncated FV rebuilt
 * from the sender's highest accepted one, refused unless above the last one
 * of its id, then the MAC; and a sender's rising FV. */
#define _POSIX_C_SOURCE 200809L
#include "robot/can.h"

#include <string.h>
#include <time.h>

uint64_t robot_can_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

uint64_t robot_can_fv_next(robot_can_fv *fv, uint64_t now_us)
{
    fv->last = now_us > fv->last ? now_us : fv->last + 1;
    return fv->last;
}

void robot_can_rx_init(robot_can_rx *rx, robot_can_side side, const robot_can_keys *keys, uint64_t floor_fv)
{
    memset(rx, 0, sizeof *rx);
    rx->side = side;
    if (keys)
        rx->keys = *keys;
    for (unsigned i = 0; i < ROBOT_CAN_SENDERS; i++)
        rx->ref[i] = floor_fv;
    for (unsigned k = 0; k < ROBOT_CAN_KINDS; k++)
        for (unsigned n = 0; n <= ROBOT_CAN_MASTER_NODE; n++)
            rx->last[k][n] = floor_fv;
}

/* Who sealed a frame: 0 the controller, 1..7 a node. */
static unsigned sender_of(const robot_can_msg *m)
{
    if (m->kind == ROBOT_CAN_SYNC || m->kind == ROBOT_CAN_COMMAND || m->node == ROBOT_CAN_MASTER_NODE)
        return 0;
    return m->node;
}

/* The value with the low ROBOT_CAN_FV_TRUNC_BITS of low nearest ref: in
 * (ref - half the span, ref + half the span]. */
static uint64_t rebuild(uint64_t ref, uint64_t low)
{
    const uint64_t span = 1ull << ROBOT_CAN_FV_TRUNC_BITS, half = span >> 1;
    const uint64_t base = ref >= half ? ref - half + 1 : 0;
    return base + ((low - base) & (span - 1));
}

static uint64_t full_fv(const robot_can_rx *rx, const robot_can_msg *m)
{
    return robot_can_fv_is_full(m->kind) ? m->fv : rebuild(rx->ref[sender_of(m)], m->fv);
}

uint64_t robot_can_rx_fv(const robot_can_rx *rx, const struct canfd_frame *f)
{
    robot_can_msg m;
    const robot_can_status s = robot_can_decode(f, &m);
    return s == ROBOT_CAN_OK || s == ROBOT_CAN_ERR_RANGE ? full_fv(rx, &m) : 0;
}

/* The direction, then freshness before the MAC: a replay costs no MAC. */
static robot_can_status authenticate(robot_can_rx *rx, const struct canfd_frame *f, robot_can_msg *m)
{
    const int from_master = sender_of(m) == 0;
    if ((rx->side == ROBOT_CAN_SIDE_CONTROLLER && from_master) || (rx->side == ROBOT_CAN_SIDE_DRIVES && !from_master))
        return ROBOT_CAN_ERR_DIRECTION;
    const uint64_t fv = full_fv(rx, m);
    uint64_t *last = &rx->last[m->kind][m->node];
    if (fv <= *last)
        return ROBOT_CAN_ERR_STALE;
    if (!robot_can_mac_ok(f, robot_can_key_of(&rx->keys, m->kind, m->node), fv))
        return ROBOT_CAN_ERR_MAC;
    *last = fv;
    uint64_t *ref = &rx->ref[sender_of(m)];
    *ref = fv > *ref ? fv : *ref;
    m->fv = fv;
    return ROBOT_CAN_OK;
}

robot_can_status robot_can_rx_accept(robot_can_rx *rx, const struct canfd_frame *f, robot_can_msg *m)
{
    if (!rx)
        return ROBOT_CAN_ERR_NULL;
    robot_can_status s = robot_can_decode(f, m);
    if (s == ROBOT_CAN_OK)
        s = authenticate(rx, f, m);
    if (s == ROBOT_CAN_OK)
        rx->accepted++;
    else
        rx->rejected[s]++;
    return s;
}

uint32_t robot_can_rx_rejected_total(const robot_can_rx *rx)
{
    uint32_t n = 0;
    for (int i = 0; i < ROBOT_CAN_STATUS_COUNT; i++)
        n += rx->rejected[i];
    return n;
}
