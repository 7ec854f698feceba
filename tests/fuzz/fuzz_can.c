/* libFuzzer target: CAN frames (runtime/include/robot/can.h) as the sim's drive nodes
 * take them. Input: one mode byte (bit 0: "reseal", i.e. write each frame's
 * CRC-8 over its id and data first, so that mutations reach the field
 * checks behind it), then 16-byte Linux struct can_frame images, each fed to robot_can_decode, then to the drives (robot_can_rx_accept inside
 * sim_drives_on_frame) with the clock advancing 1 ms per frame and the
 * watchdog run after each. Checks: every frame is accepted or counted as a
 * reject, and no drive target ever leaves the protocol's range. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "robot/can.h"
#include "sim.h"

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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const double home[ROBOT_CAN_NODES] = {0, -1.57, 1.57, -1.57, -1.57, 0, 0.08};
    sim_drives dr;
    sim_drives_init(&dr, home);
    int64_t now_ns = 0;
    uint32_t frames = 0;
    const int reseal = size > 0 && (data[0] & 1);
    for (size_t at = 1; at + sizeof(struct can_frame) <= size; at += sizeof(struct can_frame)) {
        struct can_frame f;
        memcpy(&f, data + at, sizeof f);
        if (reseal && f.len >= 1 && f.len <= CAN_MAX_DLEN)
            f.data[f.len - 1] = robot_can_crc8(f.can_id, f.data, f.len - 1u);
        robot_can_msg m;
        robot_can_status st = robot_can_decode(&f, &m);
        if (st >= ROBOT_CAN_STATUS_COUNT)
            abort();
        (void)sim_drives_on_frame(&dr, &f, now_ns);
        frames++;
        now_ns += 1000000;
        sim_drives_watchdog(&dr, home, now_ns);
        check_targets(&dr);
    }
    if (dr.rx.accepted + robot_can_rx_rejected_total(&dr.rx) != frames)
        abort(); /* a frame neither accepted nor counted as rejected */
    return 0;
}
