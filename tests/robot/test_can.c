/* CAN codec round trips, malformed-frame rejection, and both transports. */
#include "robot/can.h"
#include "check.h"

#include <math.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static robot_can_msg msg(robot_can_kind k, uint8_t node, uint8_t seq, double pos, double vel)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = k;
    m.node = node;
    m.seq = seq;
    m.position = pos;
    m.velocity = vel;
    return m;
}

static void round_trip_pdo(robot_can_kind kind, uint32_t base)
{
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        double pos = node == ROBOT_CAN_GRIPPER_NODE ? 0.0425 : -3.0 + 0.9 * node;
        robot_can_msg m = msg(kind, node, (uint8_t)(200 + node), pos, -1.234);
        m.flags = (uint8_t)(ROBOT_CAN_ST_FAULT | node);
        struct can_frame f;
        robot_can_msg d;
        CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
        CHECK(f.can_id == base + node && f.len == 8);
        CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK);
        CHECK(d.kind == kind && d.node == node && d.seq == m.seq && d.flags == m.flags);
        CHECK_MSG(fabs(d.position - pos) <= 0.5 / ROBOT_CAN_POS_SCALE, "pos %g vs %g", d.position, pos);
        CHECK(fabs(d.velocity - m.velocity) <= 0.5 / ROBOT_CAN_VEL_SCALE);
    }
}

static void command_round_trip_every_node(void) { round_trip_pdo(ROBOT_CAN_COMMAND, ROBOT_CAN_ID_COMMAND); }
static void state_round_trip_every_node(void) { round_trip_pdo(ROBOT_CAN_STATE, ROBOT_CAN_ID_STATE); }

static void sync_heartbeat_emcy_round_trip(void)
{
    struct can_frame f;
    robot_can_msg d, m = msg(ROBOT_CAN_SYNC, 0, 77, 0, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK && f.can_id == ROBOT_CAN_ID_SYNC && f.len == 2);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_SYNC && d.seq == 77);

    m = msg(ROBOT_CAN_HEARTBEAT, ROBOT_CAN_MASTER_NODE, 0, 0, 0);
    m.nmt = ROBOT_CAN_NMT_OPERATIONAL;
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK && f.can_id == 0x700u + ROBOT_CAN_MASTER_NODE);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_HEARTBEAT);
    CHECK(d.node == ROBOT_CAN_MASTER_NODE && d.nmt == ROBOT_CAN_NMT_OPERATIONAL);

    m = msg(ROBOT_CAN_EMCY, 3, 9, 0, 0);
    m.emcy = ROBOT_CAN_EMCY_HEARTBEAT;
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK && f.can_id == 0x083u && f.len == 4);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_EMCY);
    CHECK(d.node == 3 && d.emcy == ROBOT_CAN_EMCY_HEARTBEAT && d.seq == 9);
}

static void little_endian_micro_radians_on_the_wire(void)
{
    struct can_frame f;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 2, 5, -1.5, 0.25);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
    const uint32_t raw = (uint32_t)f.data[0] | (uint32_t)f.data[1] << 8 | (uint32_t)f.data[2] << 16;
    int32_t micro = (int32_t)(raw ^ 0x800000u) - 0x800000;
    int16_t milli = (int16_t)(f.data[3] | f.data[4] << 8);
    CHECK_MSG(micro == -1500000 && milli == 250, "micro %d milli %d", micro, milli);
    CHECK(f.data[5] == m.flags && f.data[6] == 5 && f.data[7] == robot_can_crc8(f.can_id, f.data, 7));
    /* CRC-8/SAE-J1850's check value: "123456789" -> 0x4B (id bytes '1' '2') */
    const uint8_t tail[7] = {'3', '4', '5', '6', '7', '8', '9'};
    CHECK(robot_can_crc8('1' | '2' << 8, tail, 7) == 0x4B);
}

/* Every frame of the protocol, each kind once. */
static int every_kind(struct can_frame *f)
{
    robot_can_msg ms[] = {msg(ROBOT_CAN_COMMAND, 2, 5, 1.5, 0.25), msg(ROBOT_CAN_STATE, 7, 9, 0.05, -0.1),
                        msg(ROBOT_CAN_SYNC, 0, 3, 0, 0), msg(ROBOT_CAN_HEARTBEAT, 4, 0, 0, 0),
                        msg(ROBOT_CAN_EMCY, 6, 1, 0, 0)};
    ms[3].nmt = ROBOT_CAN_NMT_OPERATIONAL;
    ms[4].emcy = ROBOT_CAN_EMCY_HEARTBEAT;
    for (int i = 0; i < 5; i++)
        if (robot_can_encode(&ms[i], &f[i]) != ROBOT_CAN_OK)
            return 0;
    return 5;
}

static void flip(struct can_frame *f, int bit)
{
    if (bit < 11)
        f->can_id ^= 1u << bit;
    else
        f->data[(bit - 11) / 8] ^= (uint8_t)(1u << ((bit - 11) % 8));
}

/* No corruption of one or two bits of a frame's id or data is decoded: the
 * CRC-8 (Hamming distance 4 at these lengths) catches what a range check
 * cannot, e.g. a position bit that keeps the target in range. */
static void one_and_two_bit_errors_are_rejected(void)
{
    struct can_frame frames[5];
    const int n = every_kind(frames);
    CHECK(n == 5);
    for (int k = 0; k < n; k++) {
        const int bits = 11 + 8 * frames[k].len;
        for (int a = 0; a < bits; a++)
            for (int b = a; b < bits; b++) {
                struct can_frame f = frames[k];
                robot_can_msg d;
                flip(&f, a);
                if (b != a)
                    flip(&f, b);
                CHECK_MSG(robot_can_decode(&f, &d) != ROBOT_CAN_OK, "frame %d with bits %d and %d flipped decoded", k,
                          a, b);
            }
    }
}

static void encode_rejects_out_of_range(void)
{
    struct can_frame f;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 1, 0, 7.5, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 1, 0, NAN, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 1, 0, 0, 40.0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, ROBOT_CAN_GRIPPER_NODE, 0, -0.01, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 9, 0, 0, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_ERR_NODE);
}

static void malformed_frames_rejected_and_counted(void)
{
    robot_can_rx rx;
    robot_can_rx_init(&rx);
    struct can_frame f;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 4, 10, 0.5, 0), d;
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);

    struct can_frame bad = f;
    bad.len = 6;
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_LENGTH);
    bad = f;
    bad.can_id = 0x300 + 4; /* RPDO2: not in this protocol */
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_ID);
    bad = f;
    bad.can_id = ROBOT_CAN_ID_COMMAND + 12; /* no such node */
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_ID);
    bad = f;
    bad.can_id |= CAN_EFF_FLAG;
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_ID);
    bad = f;
    bad.data[2] = 0x7F; /* ~8.3 rad, resealed: the range check's */
    bad.data[7] = robot_can_crc8(bad.can_id, bad.data, 7);
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_RANGE);
    bad.data[7] ^= 0x10;
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_CRC);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE); /* same seq again */
    m.seq = 5;
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE); /* older */
    m.seq = 11;
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    CHECK(rx.accepted == 2);
    CHECK(rx.rejected[ROBOT_CAN_ERR_LENGTH] == 1 && rx.rejected[ROBOT_CAN_ERR_ID] == 3);
    CHECK(rx.rejected[ROBOT_CAN_ERR_RANGE] == 1 && rx.rejected[ROBOT_CAN_ERR_STALE] == 2);
    CHECK(rx.rejected[ROBOT_CAN_ERR_CRC] == 1 && robot_can_rx_rejected_total(&rx) == 8);
}

static void sequence_wraps_and_resyncs(void)
{
    robot_can_rx rx;
    robot_can_rx_init(&rx);
    struct can_frame f;
    robot_can_msg d;
    for (int i = 0; i < 600; i++) {
        robot_can_msg m = msg(ROBOT_CAN_STATE, 6, (uint8_t)i, 0, 0);
        CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
        CHECK_MSG(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK, "seq %d", i);
    }
    robot_can_msg restart = msg(ROBOT_CAN_STATE, 6, 0, 0, 0); /* 600 mod 256 = 88: 0 is stale */
    CHECK(robot_can_encode(&restart, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    robot_can_rx_resync(&rx, ROBOT_CAN_STATE, 6);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
}

static void bus_round_trip(robot_can_bus *a, robot_can_bus *b)
{
    struct can_frame out, in;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 2, 3, 0.75, -0.5);
    CHECK(robot_can_encode(&m, &out) == ROBOT_CAN_OK);
    CHECK(robot_can_send(a, &out) == ROBOT_CAN_OK);
    memset(&in, 0xAA, sizeof in);
    CHECK(robot_can_recv(b, &in, 1000000000) == ROBOT_CAN_OK);
    CHECK(memcmp(&in, &out, sizeof in) == 0);
    CHECK(robot_can_recv(b, &in, 1000000) == ROBOT_CAN_ERR_TIMEOUT);
}

static void local_transport_carries_can_frame_bytes(void)
{
    robot_can_bus ctl, drv;
    char name[64];
    snprintf(name, sizeof name, "local:test-%d", (int)getpid());
    CHECK(robot_can_open(&ctl, name, ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_OK);
    CHECK(robot_can_open(&drv, name, ROBOT_CAN_SIDE_DRIVES) == ROBOT_CAN_OK);
    CHECK(ctl.link == ROBOT_CAN_LINK_LOCAL);
    bus_round_trip(&ctl, &drv);
    bus_round_trip(&drv, &ctl);
    robot_can_close(&drv);
    struct can_frame f;
    robot_can_msg m = msg(ROBOT_CAN_SYNC, 0, 1, 0, 0);
    CHECK(robot_can_encode(&m, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_send(&ctl, &f) == ROBOT_CAN_ERR_NO_PEER);
    robot_can_close(&ctl);
}

static int socketcan_available(const char **why)
{
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        *why = "kernel has no PF_CAN sockets (no SocketCAN)";
        return 0;
    }
    close(fd);
    if (if_nametoindex("vcan0") == 0) {
        *why = "no vcan0 interface (modprobe vcan; ip link add vcan0 type vcan; ip link set vcan0 up)";
        return 0;
    }
    return 1;
}

static void socketcan_transport_on_vcan0(void)
{
    robot_can_bus ctl, drv;
    CHECK(robot_can_open(&ctl, "socketcan:vcan0", ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_OK);
    CHECK(robot_can_open(&drv, "socketcan:vcan0", ROBOT_CAN_SIDE_DRIVES) == ROBOT_CAN_OK);
    CHECK(ctl.link == ROBOT_CAN_LINK_SOCKETCAN);
    bus_round_trip(&ctl, &drv);
    bus_round_trip(&drv, &ctl);
    robot_can_close(&ctl);
    robot_can_close(&drv);
}

static void auto_falls_back_without_interface(void)
{
    robot_can_bus a;
    CHECK(robot_can_open(&a, "socketcan:nonexistent9", ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_ERR_NO_SOCKETCAN);
    CHECK(robot_can_open(&a, "auto:nonexistent9", ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_OK);
    CHECK(a.link == ROBOT_CAN_LINK_LOCAL);
    robot_can_close(&a);
}

int main(void)
{
    RUN(command_round_trip_every_node);
    RUN(state_round_trip_every_node);
    RUN(sync_heartbeat_emcy_round_trip);
    RUN(little_endian_micro_radians_on_the_wire);
    RUN(one_and_two_bit_errors_are_rejected);
    RUN(encode_rejects_out_of_range);
    RUN(malformed_frames_rejected_and_counted);
    RUN(sequence_wraps_and_resyncs);
    RUN(local_transport_carries_can_frame_bytes);
    RUN(auto_falls_back_without_interface);
    const char *why = "";
    if (socketcan_available(&why))
        RUN(socketcan_transport_on_vcan0);
    else
        printf("SKIP socketcan_transport_on_vcan0: %s (tests/field/test_guest.sh runs it in a guest kernel)\n", why);
    CHECK_EXIT();
}
