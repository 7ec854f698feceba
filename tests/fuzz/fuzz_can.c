/* libFuzzer target: CAN frames (runtime/include/robot/can.h) as the sim's drive nodes
 * take them. Input: one mode byte, then 72-byte Linux struct canfd_frame
 * images. Mode bit 0 ("reseal"): each frame's CRC-8 is written over its id
 * and data first, so that mutations reach the checks behind it; bit 1
 * ("seal"): each frame is also sealed SecOC style with its sender's key
 * and the FV the drives would rebuild for it (robot_can_rx_fv), so that
 * mutations reach the freshness check and the drives' command logic. Each
 * frame is fed to robot_can_decode, then to the drives (robot_can_rx_accept
 * inside sim_drives_on_frame, whose floor is FV 0) with the clock advancing
 * 1 ms per frame and the watchdog run after each. Checks: every frame is
 * accepted or counted as a reject; a frame accepted had an FV above the
 * last one of its id and the right MAC; no drive target ever leaves the
 * protocol's range. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "robot/can.h"
#include "sim.h"
#include "support/can_keys.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_targets(const sim_drives *dr)
{
    for (unsigned i = 0; i < ROBOT_CAN_JOINTS; i++)
        if (!(fabs(dr->q[i]) <= ROBOT_CAN_JOINT_POS_MAX) || !(fabs(dr->v[i]) <= ROBOT_CAN_VEL_MAX))
            abort();
    double g = dr->q[ROBOT_CAN_NODES - 1];
    if (!(g >= 0 && g <= ROBOT_CAN_GRIPPER_POS_MAX))
        abort();
}

static void prepare(struct canfd_frame *f, int mode, const sim_drives *dr, const robot_can_keys *keys)
{
    if ((mode & 1) && f->len >= 1 && f->len <= CANFD_MAX_DLEN)
        f->data[f->len - 1] = robot_can_crc8(f->can_id, f->data, f->len - 1u);
    robot_can_msg m;
    const uint64_t fv = mode & 2 ? robot_can_rx_fv(&dr->rx, f) : 0;
    if (fv && robot_can_decode(f, &m) != ROBOT_CAN_ERR_ID)
        robot_can_seal(f, robot_can_key_of(keys, m.kind, m.node), fv);
}

/* An accepted frame was fresh for its id and carried the right MAC. */
static void check_accepted(const robot_can_rx *before, const robot_can_rx *after, const struct canfd_frame *f)
{
    robot_can_msg m;
    if (after->accepted == before->accepted)
        return;
    if (robot_can_decode(f, &m) != ROBOT_CAN_OK)
        abort();
    const uint64_t fv = after->last[m.kind][m.node];
    if (fv <= before->last[m.kind][m.node] || !robot_can_mac_ok(f, robot_can_key_of(&after->keys, m.kind, m.node), fv))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const double home[ROBOT_CAN_NODES] = {0, -1.57, 1.57, -1.57, -1.57, 0, 0.08};
    static sim_drives dr;
    const robot_can_keys keys = test_can_keys();
    sim_drives_init(&dr, &keys, home);
    robot_can_rx_init(&dr.rx, ROBOT_CAN_SIDE_DRIVES, &keys, 0); /* FV 0 as the floor: the inputs replay the same way any day */
    int64_t now_ns = 0;
    uint32_t frames = 0;
    const int mode = size > 0 ? data[0] & 3 : 0;
    for (size_t at = 1; at + sizeof(struct canfd_frame) <= size; at += sizeof(struct canfd_frame)) {
        struct canfd_frame f;
        memcpy(&f, data + at, sizeof f);
        prepare(&f, mode, &dr, &keys);
        robot_can_msg m;
        robot_can_status st = robot_can_decode(&f, &m);
        if (st >= ROBOT_CAN_STATUS_COUNT)
            abort();
        const robot_can_rx before = dr.rx;
        (void)sim_drives_on_frame(&dr, &f, now_ns);
        check_accepted(&before, &dr.rx, &f);
        frames++;
        now_ns += 1000000;
        sim_drives_watchdog(&dr, home, now_ns);
        check_targets(&dr);
    }
    if (dr.rx.accepted + robot_can_rx_rejected_total(&dr.rx) != frames)
        abort(); /* a frame neither accepted nor counted as rejected */
    return 0;
}
