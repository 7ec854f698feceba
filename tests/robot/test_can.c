/* CAN codec round trips, malformed-frame rejection, the SecOC-style
 * authentication (every refusal, the FV's rebuild and resync), the drives'
 * watchdog under refused frames, and both transports. */
#include "robot/can.h"
#include "check.h"
#include "sim.h"
#include "support/can_keys.h"

#include <math.h>
#include <net/if.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define T0_US 1798070400000000ull /* an FV: 2026-12-24 in microseconds */

static robot_can_keys K;

static robot_can_msg msg(robot_can_kind k, uint8_t node, uint64_t fv, double pos, double vel)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = k;
    m.node = node;
    m.fv = fv;
    m.position = pos;
    m.velocity = vel;
    return m;
}

/* m sealed with its sender's key. */
static struct canfd_frame sealed(const robot_can_msg *m)
{
    struct canfd_frame f;
    memset(&f, 0, sizeof f);
    robot_can_encode(m, robot_can_key_of(&K, m->kind, m->node), &f);
    return f;
}

/* A receiver of every frame, nothing accepted before FV floor. */
static robot_can_rx rx_at(uint64_t floor_fv)
{
    robot_can_rx rx;
    robot_can_rx_init(&rx, ROBOT_CAN_SIDE_INJECT, &K, floor_fv);
    return rx;
}

static void round_trip_pdo(robot_can_kind kind, uint32_t base)
{
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        double pos = node == ROBOT_CAN_GRIPPER_NODE ? 0.0425 : -3.0 + 0.9 * node;
        robot_can_msg m = msg(kind, node, T0_US + node, pos, -1.234);
        m.flags = (uint8_t)(ROBOT_CAN_ST_FAULT | node);
        struct canfd_frame f;
        robot_can_msg d;
        CHECK(robot_can_encode(&m, robot_can_key_of(&K, kind, node), &f) == ROBOT_CAN_OK);
        CHECK(f.can_id == base + node && f.len == 16 && (f.flags & CANFD_FDF));
        CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK);
        CHECK(d.kind == kind && d.node == node && d.flags == m.flags);
        CHECK(d.fv == (m.fv & 0xFFFFFFu)); /* decode alone: the 24 bits carried */
        CHECK_MSG(fabs(d.position - pos) <= 0.5 / ROBOT_CAN_POS_SCALE, "pos %g vs %g", d.position, pos);
        CHECK(fabs(d.velocity - m.velocity) <= 0.5 / ROBOT_CAN_VEL_SCALE);
        robot_can_rx rx = rx_at(T0_US - 1);
        CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK && d.fv == m.fv); /* rebuilt whole */
    }
}

static void command_round_trip_every_node(void) { round_trip_pdo(ROBOT_CAN_COMMAND, ROBOT_CAN_ID_COMMAND); }
static void state_round_trip_every_node(void) { round_trip_pdo(ROBOT_CAN_STATE, ROBOT_CAN_ID_STATE); }

static void sync_heartbeat_emcy_round_trip(void)
{
    robot_can_msg d, m = msg(ROBOT_CAN_SYNC, 0, T0_US + 77, 0, 0);
    struct canfd_frame f = sealed(&m);
    CHECK(f.can_id == ROBOT_CAN_ID_SYNC && f.len == 16);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_SYNC && d.fv == T0_US + 77);

    m = msg(ROBOT_CAN_HEARTBEAT, ROBOT_CAN_MASTER_NODE, T0_US + 78, 0, 0);
    m.nmt = ROBOT_CAN_NMT_OPERATIONAL;
    f = sealed(&m);
    CHECK(f.can_id == 0x700u + ROBOT_CAN_MASTER_NODE && f.len == 16);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_HEARTBEAT && d.fv == T0_US + 78);
    CHECK(d.node == ROBOT_CAN_MASTER_NODE && d.nmt == ROBOT_CAN_NMT_OPERATIONAL);

    m = msg(ROBOT_CAN_EMCY, 3, T0_US + 79, 0, 0);
    m.emcy = ROBOT_CAN_EMCY_HEARTBEAT;
    f = sealed(&m);
    CHECK(f.can_id == 0x083u && f.len == 12);
    CHECK(robot_can_decode(&f, &d) == ROBOT_CAN_OK && d.kind == ROBOT_CAN_EMCY);
    CHECK(d.node == 3 && d.emcy == ROBOT_CAN_EMCY_HEARTBEAT && d.fv == ((T0_US + 79) & 0xFFFFFFu));
}

/* The layout of docs/can-protocol.md, the MAC recomputed here with libsodium. */
static void command_layout_and_mac_on_the_wire(void)
{
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 2, T0_US + 0x123456, -1.5, 0.25);
    struct canfd_frame f = sealed(&m);
    const uint32_t raw = (uint32_t)f.data[0] | (uint32_t)f.data[1] << 8 | (uint32_t)f.data[2] << 16;
    int32_t micro = (int32_t)(raw ^ 0x800000u) - 0x800000;
    int16_t milli = (int16_t)(f.data[3] | f.data[4] << 8);
    CHECK_MSG(micro == -1500000 && milli == 250, "micro %d milli %d", micro, milli);
    const uint64_t fv = m.fv;
    CHECK(f.data[5] == m.flags && f.data[6] == (uint8_t)fv && f.data[7] == (uint8_t)(fv >> 8) &&
          f.data[8] == (uint8_t)(fv >> 16));
    uint8_t in[16], tag[8];
    in[0] = 0x02;
    in[1] = 0x02;
    memcpy(in + 2, f.data, 6);
    for (int i = 0; i < 8; i++)
        in[8 + i] = (uint8_t)(fv >> (8 * i));
    crypto_shorthash(tag, in, sizeof in, K.master.k);
    CHECK(memcmp(f.data + 9, tag, ROBOT_CAN_MAC_BYTES) == 0);
    CHECK(f.data[15] == robot_can_crc8(f.can_id, f.data, 15));
    /* CRC-8/SAE-J1850's check value: "123456789" -> 0x4B (id bytes '1' '2') */
    const uint8_t tail[7] = {'3', '4', '5', '6', '7', '8', '9'};
    CHECK(robot_can_crc8('1' | '2' << 8, tail, 7) == 0x4B);
}

/* Every frame of the protocol, each kind once. */
static int every_kind(struct canfd_frame *f)
{
    robot_can_msg ms[] = {msg(ROBOT_CAN_COMMAND, 2, T0_US, 1.5, 0.25), msg(ROBOT_CAN_STATE, 7, T0_US, 0.05, -0.1),
                          msg(ROBOT_CAN_SYNC, 0, T0_US, 0, 0), msg(ROBOT_CAN_HEARTBEAT, 4, T0_US, 0, 0),
                          msg(ROBOT_CAN_EMCY, 6, T0_US, 0, 0)};
    ms[3].nmt = ROBOT_CAN_NMT_OPERATIONAL;
    ms[4].emcy = ROBOT_CAN_EMCY_HEARTBEAT;
    for (int i = 0; i < 5; i++)
        f[i] = sealed(&ms[i]);
    return 5;
}

static void flip(struct canfd_frame *f, int bit)
{
    if (bit < 11)
        f->can_id ^= 1u << bit;
    else
        f->data[(bit - 11) / 8] ^= (uint8_t)(1u << ((bit - 11) % 8));
}

/* No corruption of one or two bits of a frame's id or data is decoded: the
 * CRC-8 (Hamming distance 4 at these lengths) catches what a range check
 * cannot, before any MAC is computed. */
static void one_and_two_bit_errors_are_rejected(void)
{
    struct canfd_frame frames[5];
    const int n = every_kind(frames);
    for (int k = 0; k < n; k++) {
        const int bits = 11 + 8 * frames[k].len;
        for (int a = 0; a < bits; a++)
            for (int b = a; b < bits; b++) {
                struct canfd_frame f = frames[k];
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
    struct canfd_frame f;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 1, 0, 7.5, 0);
    CHECK(robot_can_encode(&m, &K.master, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 1, 0, NAN, 0);
    CHECK(robot_can_encode(&m, &K.master, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 1, 0, 0, 40.0);
    CHECK(robot_can_encode(&m, &K.master, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, ROBOT_CAN_GRIPPER_NODE, 0, -0.01, 0);
    CHECK(robot_can_encode(&m, &K.master, &f) == ROBOT_CAN_ERR_RANGE);
    m = msg(ROBOT_CAN_COMMAND, 9, 0, 0, 0);
    CHECK(robot_can_encode(&m, &K.master, &f) == ROBOT_CAN_ERR_NODE);
}

/* What an attacker without the key can do to a frame: anything, and then
 * write the CRC-8 (it is no secret). */
static void recrc(struct canfd_frame *f) { f->data[f->len - 1] = robot_can_crc8(f->can_id, f->data, f->len - 1u); }

static void malformed_frames_rejected_and_counted(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 4, T0_US + 10, 0.5, 0);
    const struct canfd_frame f = sealed(&m);
    struct canfd_frame bad = f;
    bad.len = 12;
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_LENGTH);
    bad = f;
    bad.len = 8; /* a classic frame's most */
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
    bad.data[2] = 0x7F; /* ~8.3 rad, sealed with the key: the range check's */
    robot_can_seal(&bad, &K.master, m.fv);
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_RANGE);
    bad.data[15] ^= 0x10;
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_CRC);
    robot_can_msg s = msg(ROBOT_CAN_SYNC, 0, T0_US + 11, 0, 0);
    bad = sealed(&s);
    bad.data[14] = 1; /* SYNC's reserved byte */
    recrc(&bad);
    CHECK(robot_can_rx_accept(&rx, &bad, &d) == ROBOT_CAN_ERR_RANGE);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    CHECK(rx.accepted == 1 && robot_can_rx_rejected_total(&rx) == 8);
    CHECK(rx.rejected[ROBOT_CAN_ERR_LENGTH] == 2 && rx.rejected[ROBOT_CAN_ERR_ID] == 3);
    CHECK(rx.rejected[ROBOT_CAN_ERR_RANGE] == 2 && rx.rejected[ROBOT_CAN_ERR_CRC] == 1);
}

/* Injected: no MAC (its bytes zero), a MAC under another key (a principal
 * without the right, or the drives' key on a controller frame). */
static void injected_frames_without_the_key_refused(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 1, T0_US + 5, 1.0, 0);
    m.flags = ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET;
    struct canfd_frame f = sealed(&m);
    memset(f.data + 9, 0, ROBOT_CAN_MAC_BYTES);
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    uint8_t other[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    memset(other, 0x33, sizeof other);
    robot_can_key wrong;
    robot_can_key_derive(other, &wrong);
    CHECK(robot_can_encode(&m, &wrong, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    CHECK(robot_can_encode(&m, &K.nodes, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    robot_can_msg st = msg(ROBOT_CAN_STATE, 3, T0_US + 6, 0.2, 0); /* a STATE under the controller's key */
    CHECK(robot_can_encode(&st, &K.master, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    CHECK(rx.accepted == 0 && rx.rejected[ROBOT_CAN_ERR_MAC] == 4);
    f = sealed(&m); /* the genuine frame still is */
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK && d.position == 1.0);
}

static void replayed_frames_refused(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 5, T0_US + 100, 0.4, 0), s = msg(ROBOT_CAN_SYNC, 0, T0_US + 101, 0, 0);
    const struct canfd_frame f = sealed(&m), sync = sealed(&s);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &sync, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    CHECK(robot_can_rx_accept(&rx, &sync, &d) == ROBOT_CAN_ERR_STALE);
    m.fv = T0_US + 102;
    const struct canfd_frame next = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &next, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE); /* older still */
    CHECK(rx.accepted == 3 && rx.rejected[ROBOT_CAN_ERR_STALE] == 3);
}

static void tampered_payload_refused(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 2, T0_US + 7, 0.5, 0);
    struct canfd_frame f = sealed(&m);
    f.data[1] ^= 0x40; /* 0.5 rad -> 0.516 rad, still in range */
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    f = sealed(&m);
    f.data[5] ^= ROBOT_CAN_CTL_FAULT_RESET; /* the control word */
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    f = sealed(&m);
    f.data[6] ^= 0x01; /* the FV carried */
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    robot_can_msg st = msg(ROBOT_CAN_STATE, 4, T0_US + 8, -0.3, 0);
    f = sealed(&st); /* a STATE lying about where the arm is */
    f.data[0] ^= 0x10;
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    CHECK(rx.accepted == 0 && rx.rejected[ROBOT_CAN_ERR_MAC] == 4);
}

/* The id is the SecOC data id, inside the MAC: another node's command, or a
 * command read as a state, is refused even with a good CRC-8. */
static void tampered_id_refused(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 2, T0_US + 9, 0.5, 0);
    struct canfd_frame f = sealed(&m);
    f.can_id = ROBOT_CAN_ID_COMMAND + 3;
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    f = sealed(&m);
    f.can_id = ROBOT_CAN_ID_STATE + 2;
    recrc(&f);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    CHECK(rx.rejected[ROBOT_CAN_ERR_MAC] == 2);
}

/* Stale: a genuine frame with an FV at or below the last accepted of its
 * id, and one sealed before the receiver's floor (recorded before it
 * started: what replaces forgetting the counter after a fault). */
static void stale_fv_refused(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 6, T0_US + 500, 0.1, 0);
    struct canfd_frame f = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    m.fv = T0_US + 499;
    f = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    m.fv = T0_US + 500;
    m.position = 0.2;
    f = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    robot_can_msg old = msg(ROBOT_CAN_SYNC, 0, T0_US - 1, 0, 0);
    f = sealed(&old);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    robot_can_msg s = msg(ROBOT_CAN_SYNC, 0, T0_US, 0, 0); /* at the floor itself */
    f = sealed(&s);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_STALE);
    CHECK(rx.accepted == 1 && rx.rejected[ROBOT_CAN_ERR_STALE] == 4);
    /* ids are fresh apart: node 5's first command is not stale after node 6's */
    robot_can_msg other = msg(ROBOT_CAN_COMMAND, 5, T0_US + 400, 0.1, 0);
    f = sealed(&other);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
}

/* The 24 bits carried are rebuilt across their wrap; after a silence longer
 * than half their span they cannot be (a MAC mismatch, counted), until a
 * frame with the whole FV (SYNC from the controller, a node's heartbeat)
 * resyncs the receiver. */
static void truncated_fv_rebuilt_and_resynced(void)
{
    const uint64_t span = 1ull << ROBOT_CAN_FV_TRUNC_BITS;
    const uint64_t t = (T0_US & ~(span - 1)) + span - 3000; /* 3 ms before a wrap of the low bits */
    robot_can_rx rx = rx_at(t - 1000000);
    robot_can_msg d;
    for (uint64_t fv = t; fv < t + 10000; fv += 2000) { /* across the wrap, 2 ms apart */
        robot_can_msg m = msg(ROBOT_CAN_COMMAND, 1, fv, 0.1, 0), s = msg(ROBOT_CAN_SYNC, 0, fv + 1, 0, 0);
        struct canfd_frame f = sealed(&m), sync = sealed(&s);
        CHECK_MSG(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK && d.fv == fv, "fv %llu", (unsigned long long)fv);
        CHECK(robot_can_rx_accept(&rx, &sync, &d) == ROBOT_CAN_OK);
    }
    /* the controller silent for 20 s (a restart): its commands rebuild wrong */
    const uint64_t later = t + 20000000;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 1, later, 0.2, 0), s = msg(ROBOT_CAN_SYNC, 0, later + 1, 0, 0);
    struct canfd_frame f = sealed(&m), sync = sealed(&s);
    CHECK(robot_can_rx_fv(&rx, &f) != later);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    CHECK(robot_can_rx_accept(&rx, &sync, &d) == ROBOT_CAN_OK && d.fv == later + 1);
    m.fv = later + 2;
    f = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK && d.fv == later + 2 && d.position == 0.2);
    /* a node's heartbeat resyncs its STATEs the same way */
    robot_can_msg st = msg(ROBOT_CAN_STATE, 3, later + 3, 0.3, 0), hb = msg(ROBOT_CAN_HEARTBEAT, 3, later + 4, 0, 0);
    f = sealed(&st);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_ERR_MAC);
    f = sealed(&hb);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    st.fv = later + 5;
    f = sealed(&st);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK && d.position == 0.3);
}

/* A side takes only the other side's frames: a genuine STATE sent to the
 * drives, or a genuine COMMAND to the controller, is refused and counted. */
static void frames_of_the_receivers_own_direction_refused(void)
{
    robot_can_rx drives, controller;
    robot_can_rx_init(&drives, ROBOT_CAN_SIDE_DRIVES, &K, T0_US);
    robot_can_rx_init(&controller, ROBOT_CAN_SIDE_CONTROLLER, &K, T0_US);
    robot_can_msg d, c = msg(ROBOT_CAN_COMMAND, 1, T0_US + 1, 0.1, 0), st = msg(ROBOT_CAN_STATE, 1, T0_US + 2, 0.1, 0);
    const struct canfd_frame cmd = sealed(&c), state = sealed(&st);
    CHECK(robot_can_rx_accept(&drives, &state, &d) == ROBOT_CAN_ERR_DIRECTION);
    CHECK(robot_can_rx_accept(&controller, &cmd, &d) == ROBOT_CAN_ERR_DIRECTION);
    CHECK(robot_can_rx_accept(&drives, &cmd, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&controller, &state, &d) == ROBOT_CAN_OK);
    CHECK(drives.rejected[ROBOT_CAN_ERR_DIRECTION] == 1 && controller.rejected[ROBOT_CAN_ERR_DIRECTION] == 1);
}

/* A sender's FV follows the clock and only rises: a restarted sender is
 * accepted at once, an old frame replayed after the restart is not. */
static void restarted_sender_accepted_old_frames_not(void)
{
    robot_can_rx rx = rx_at(T0_US);
    robot_can_fv first = {0}, restarted = {0};
    robot_can_msg d, m = msg(ROBOT_CAN_COMMAND, 2, robot_can_fv_next(&first, T0_US + 10), 0.1, 0);
    const struct canfd_frame recorded = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &recorded, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_fv_next(&first, T0_US + 10) == T0_US + 11); /* the clock not past it: one above */
    m.fv = robot_can_fv_next(&restarted, T0_US + 2000000); /* 2 s later, a fresh process */
    struct canfd_frame f = sealed(&m);
    CHECK(robot_can_rx_accept(&rx, &f, &d) == ROBOT_CAN_OK);
    CHECK(robot_can_rx_accept(&rx, &recorded, &d) == ROBOT_CAN_ERR_STALE);
}

static void drive_cycle(sim_drives *dr, uint64_t fv, double pos, uint8_t flags, int64_t now_ns)
{
    for (uint8_t n = 1; n <= ROBOT_CAN_NODES; n++) {
        robot_can_msg m = msg(ROBOT_CAN_COMMAND, n, fv + n, n == 7 ? 0.05 : pos, 0);
        m.flags = flags;
        struct canfd_frame f = sealed(&m);
        sim_drives_on_frame(dr, &f, now_ns);
    }
    robot_can_msg s = msg(ROBOT_CAN_SYNC, 0, fv + 8, 0, 0);
    struct canfd_frame f = sealed(&s);
    sim_drives_on_frame(dr, &f, now_ns);
}

/* Refused frames are no commands: under a stream of forged, tampered and
 * replayed frames alone the drives' watchdog expires at 100 ms as it does
 * under silence, they hold the measured position, a forged fault reset does
 * not clear the fault, and the genuine controller's does. */
static void watchdog_and_safe_stop_unchanged_under_refused_frames(void)
{
    static sim_drives dr;
    const double pos[7] = {0.1, -1.0, 1.0, -1.0, -1.5, 0.0, 0.05}, held[7] = {0.3, -0.9, 0.9, -1.1, -1.4, 0.1, 0.05};
    sim_drives_init(&dr, &K, pos);
    const uint64_t now = robot_can_now_us();
    int64_t t = 1000000000;
    drive_cycle(&dr, now, 0.3, ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET, t);
    CHECK(!sim_drives_any_fault(&dr) && dr.q[0] == 0.3);
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 1, now + 1, 0.3, 0); /* a copy of the last command, to replay */
    m.flags = ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET;
    const struct canfd_frame replay = sealed(&m);
    for (int k = 1; k <= 60; k++) { /* 120 ms of frames, none genuine */
        t += 2000000;
        m = msg(ROBOT_CAN_COMMAND, 1, now + 100 + (uint64_t)k, 2.0, 0);
        m.flags = ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET;
        struct canfd_frame forged = sealed(&m), tampered = sealed(&m);
        memset(forged.data + 9, 0xAB, ROBOT_CAN_MAC_BYTES);
        recrc(&forged);
        tampered.data[0] ^= 1;
        recrc(&tampered);
        robot_can_msg s = msg(ROBOT_CAN_SYNC, 0, now + 200 + (uint64_t)k, 0, 0);
        struct canfd_frame sync = sealed(&s);
        memset(sync.data + 8, 0, ROBOT_CAN_MAC_BYTES);
        recrc(&sync);
        CHECK(sim_drives_on_frame(&dr, &forged, t) == 0 && sim_drives_on_frame(&dr, &tampered, t) == 0);
        CHECK(sim_drives_on_frame(&dr, &replay, t) == 0 && sim_drives_on_frame(&dr, &sync, t) == 0);
        sim_drives_watchdog(&dr, held, t);
        CHECK_MSG(k > 50 || !sim_drives_any_fault(&dr), "fault after %d ms", 2 * k);
    }
    CHECK(sim_drives_any_fault(&dr) && dr.watchdog_faults == 7);
    for (int n = 0; n < 7; n++)
        CHECK(dr.q[n] == held[n] && dr.v[n] == 0 && !dr.enabled[n]);
    struct canfd_frame out[8];
    CHECK(sim_drives_emcy_frames(&dr, out) == 7);
    CHECK(dr.rx.accepted == 8 && dr.rx.rejected[ROBOT_CAN_ERR_MAC] == 180 && dr.rx.rejected[ROBOT_CAN_ERR_STALE] == 60);
    drive_cycle(&dr, robot_can_now_us() + 1000, held[0], ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET, t);
    CHECK(!sim_drives_any_fault(&dr) && dr.q[0] == held[0]);
}

static void bus_round_trip(robot_can_bus *a, robot_can_bus *b)
{
    struct canfd_frame out, in;
    robot_can_msg m = msg(ROBOT_CAN_COMMAND, 2, T0_US, 0.75, -0.5);
    out = sealed(&m);
    CHECK(robot_can_send(a, &out) == ROBOT_CAN_OK);
    memset(&in, 0xAA, sizeof in);
    CHECK(robot_can_recv(b, &in, 1000000000) == ROBOT_CAN_OK);
    CHECK(memcmp(&in, &out, sizeof in) == 0);
    struct can_frame classic = {.can_id = 0x202, .len = 8, .data = {1, 2, 3, 4, 5, 6, 7, 8}};
    memcpy(&out, &classic, sizeof classic);
    out.flags = 0;
    CHECK(robot_can_send(a, &out) == ROBOT_CAN_OK);
    CHECK(robot_can_recv(b, &in, 1000000000) == ROBOT_CAN_OK);
    CHECK(in.can_id == 0x202 && in.len == 8 && in.flags == 0 && memcmp(in.data, classic.data, 8) == 0);
    CHECK(robot_can_recv(b, &in, 1000000) == ROBOT_CAN_ERR_TIMEOUT);
}

static void local_transport_carries_canfd_frame_bytes(void)
{
    robot_can_bus ctl, drv, inj;
    char name[64];
    snprintf(name, sizeof name, "local:test-%d", (int)getpid());
    CHECK(robot_can_open(&ctl, name, ROBOT_CAN_SIDE_CONTROLLER) == ROBOT_CAN_OK);
    CHECK(robot_can_open(&drv, name, ROBOT_CAN_SIDE_DRIVES) == ROBOT_CAN_OK);
    CHECK(ctl.link == ROBOT_CAN_LINK_LOCAL);
    bus_round_trip(&ctl, &drv);
    bus_round_trip(&drv, &ctl);
    /* a third node's frame reaches both sides, as on a bus */
    CHECK(robot_can_open(&inj, name, ROBOT_CAN_SIDE_INJECT) == ROBOT_CAN_OK);
    robot_can_msg m = msg(ROBOT_CAN_SYNC, 0, T0_US, 0, 0);
    struct canfd_frame f = sealed(&m), in;
    CHECK(robot_can_send(&inj, &f) == ROBOT_CAN_OK);
    CHECK(robot_can_recv(&ctl, &in, 1000000000) == ROBOT_CAN_OK && memcmp(&in, &f, sizeof f) == 0);
    CHECK(robot_can_recv(&drv, &in, 1000000000) == ROBOT_CAN_OK && memcmp(&in, &f, sizeof f) == 0);
    robot_can_close(&inj);
    robot_can_close(&drv);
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
        *why = "no vcan0 interface (modprobe vcan; ip link add vcan0 type vcan; ip link set vcan0 mtu 72 up)";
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
    K = test_can_keys();
    RUN(command_round_trip_every_node);
    RUN(state_round_trip_every_node);
    RUN(sync_heartbeat_emcy_round_trip);
    RUN(command_layout_and_mac_on_the_wire);
    RUN(one_and_two_bit_errors_are_rejected);
    RUN(encode_rejects_out_of_range);
    RUN(malformed_frames_rejected_and_counted);
    RUN(injected_frames_without_the_key_refused);
    RUN(replayed_frames_refused);
    RUN(tampered_payload_refused);
    RUN(tampered_id_refused);
    RUN(stale_fv_refused);
    RUN(truncated_fv_rebuilt_and_resynced);
    RUN(frames_of_the_receivers_own_direction_refused);
    RUN(restarted_sender_accepted_old_frames_not);
    RUN(watchdog_and_safe_stop_unchanged_under_refused_frames);
    RUN(local_transport_carries_canfd_frame_bytes);
    RUN(auto_falls_back_without_interface);
    const char *why = "";
    if (socketcan_available(&why))
        RUN(socketcan_transport_on_vcan0);
    else
        printf("SKIP socketcan_transport_on_vcan0: %s (tests/field/test_guest.sh runs it in a guest kernel)\n", why);
    CHECK_EXIT();
}
