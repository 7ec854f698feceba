/*
 * CAN protocol of the robot: codec, authentication and transport
 * (docs/can-protocol.md).
 *
 * CAN FD frames with 11-bit ids, little-endian payloads, in the spirit of
 * CANopen CiA 301/402: the controller sends one command frame per node and
 * then a SYNC each cycle; every node answers the SYNC with one state frame.
 * Nodes 1..6 are the UR5e joints (base to wrist 3), node 7 the parallel
 * gripper.
 *
 * Every frame is secured in the manner of AUTOSAR SecOC: after its payload
 * it carries a freshness value (FV: the whole 64 bits in SYNC and HEARTBEAT,
 * the low ROBOT_CAN_FV_TRUNC_BITS in the others) and a MAC truncated to
 * ROBOT_CAN_MAC_BYTES: SipHash-2-4 (libsodium crypto_shorthash) under a key
 * derived from the sending principal's key, over the CAN id, the payload
 * and the full FV. Its last byte is a CRC-8 (SAE J1850) over the id and
 * every byte before it, as in AUTOSAR's E2E profile 1. A receiver rebuilds
 * the full FV, checks it is above the last one accepted for that id, then
 * the MAC: an injected, replayed or tampered frame is refused and counted.
 *
 * The transport carries Linux `struct canfd_frame` either over a PF_CAN /
 * CAN_RAW socket with CAN_RAW_FD_FRAMES (SocketCAN, e.g. vcan0 with mtu 72)
 * or, where the kernel has no CAN, over a local AF_UNIX datagram socket
 * carrying the identical bytes (72 for a CAN FD frame, 16 for a classic one).
 * Nothing here allocates, prints or exits.
 */
#ifndef ROBOT_CAN_H
#define ROBOT_CAN_H

#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum robot_can_status {
    ROBOT_CAN_OK = 0,
    ROBOT_CAN_ERR_NULL,     /* a required pointer is NULL */
    ROBOT_CAN_ERR_ID,       /* unknown or extended/RTR/error frame id */
    ROBOT_CAN_ERR_LENGTH,   /* data length does not match the frame type */
    ROBOT_CAN_ERR_RANGE,    /* a value outside the protocol's range */
    ROBOT_CAN_ERR_STALE,    /* freshness value not above the last one accepted: a replay or a late frame */
    ROBOT_CAN_ERR_NODE,     /* node id not 1..ROBOT_CAN_NODES */
    ROBOT_CAN_ERR_IO,       /* the socket failed (see errno) */
    ROBOT_CAN_ERR_TIMEOUT,  /* nothing received in the time given */
    ROBOT_CAN_ERR_NO_PEER,  /* local transport: the other side is not listening */
    ROBOT_CAN_ERR_NO_SOCKETCAN, /* the kernel or the interface has no SocketCAN */
    ROBOT_CAN_ERR_CRC,      /* the frame's CRC-8 does not match its id and data */
    ROBOT_CAN_ERR_MAC,      /* the MAC does not match: forged, tampered, or its FV out of sync */
    ROBOT_CAN_ERR_KEY,      /* no key for this frame's sender, or a key file or keyring refused */
    ROBOT_CAN_ERR_NO_FD,    /* the interface does not carry CAN FD frames (ip link set IF mtu 72) */
    ROBOT_CAN_ERR_DIRECTION, /* a frame this side sends itself (a COMMAND to the controller, a STATE to the drives) */
    ROBOT_CAN_STATUS_COUNT
} robot_can_status;

const char *robot_can_status_str(robot_can_status s);

/* Node ids. */
#define ROBOT_CAN_JOINTS       6u
#define ROBOT_CAN_GRIPPER_NODE 7u
#define ROBOT_CAN_NODES        7u
#define ROBOT_CAN_MASTER_NODE  0x10u /* the controller's own node id (heartbeat) */

/* Function codes (CANopen predefined connection set); every frame is CAN FD. */
#define ROBOT_CAN_ID_SYNC      0x080u /* 16 bytes */
#define ROBOT_CAN_ID_EMCY      0x080u /* + node, 12 bytes */
#define ROBOT_CAN_ID_STATE     0x180u /* + node, 16 bytes (TPDO1) */
#define ROBOT_CAN_ID_COMMAND   0x200u /* + node, 16 bytes (RPDO1) */
#define ROBOT_CAN_ID_HEARTBEAT 0x700u /* + node, 16 bytes */

/* Command control word bits. */
#define ROBOT_CAN_CTL_ENABLE      0x01u
#define ROBOT_CAN_CTL_FAULT_RESET 0x02u
/* State status word bits. */
#define ROBOT_CAN_ST_ENABLED   0x01u
#define ROBOT_CAN_ST_FAULT     0x02u /* watchdog expired: holding position */
#define ROBOT_CAN_ST_HOLDING   0x04u
#define ROBOT_CAN_ST_GRASPED   0x08u /* gripper: an object is held */
/* Heartbeat NMT states. */
#define ROBOT_CAN_NMT_PREOP       0x7Fu
#define ROBOT_CAN_NMT_OPERATIONAL 0x05u
/* Emergency codes (CiA 301). */
#define ROBOT_CAN_EMCY_NONE       0x0000u
#define ROBOT_CAN_EMCY_HEARTBEAT  0x8130u /* life guard / heartbeat error: watchdog */

/* Value ranges (checked by encode and decode). */
#define ROBOT_CAN_JOINT_POS_MAX   7.0      /* radians, |position| (joint range is +-2 pi) */
#define ROBOT_CAN_GRIPPER_POS_MAX 0.2      /* metres, opening width 0..this */
#define ROBOT_CAN_VEL_MAX         32.0     /* rad/s or m/s, |velocity| */
#define ROBOT_CAN_POS_SCALE       1e6      /* joints: micro-radians; gripper: micrometres */
#define ROBOT_CAN_VEL_SCALE       1e3      /* joints: milli-rad/s; gripper: mm/s */

/* Authentication (SecOC style). */
#define ROBOT_CAN_KEY_BYTES     16u      /* a CAN MAC key (crypto_shorthash_KEYBYTES) */
#define ROBOT_CAN_PRINCIPAL_KEY_BYTES 32u /* a principal's key it is derived from (robot/auth.h) */
#define ROBOT_CAN_MAC_BYTES     6u       /* SipHash-2-4's 64-bit tag truncated to 48 bits */
#define ROBOT_CAN_FV_TRUNC_BITS 24u      /* FV bits in COMMAND, STATE and EMCY (16.8 s of microseconds) */
#define ROBOT_CAN_FV_SKEW_US    1000000u /* a receiver refuses FVs sealed before its start minus this */
#define ROBOT_CAN_SENDERS       (ROBOT_CAN_NODES + 1u) /* the controller (0) and nodes 1..7 */

typedef enum robot_can_kind {
    ROBOT_CAN_SYNC = 0,
    ROBOT_CAN_COMMAND,
    ROBOT_CAN_STATE,
    ROBOT_CAN_HEARTBEAT,
    ROBOT_CAN_EMCY,
    ROBOT_CAN_KINDS
} robot_can_kind;

/* One decoded frame. */
typedef struct robot_can_msg {
    robot_can_kind kind;
    uint8_t node;      /* 1..7; 0 for SYNC; ROBOT_CAN_MASTER_NODE for the controller heartbeat */
    uint64_t fv;       /* freshness value: the full one to seal with (encode) or accepted (rx);
                          robot_can_decode gives the bits the frame carries */
    double position;   /* radians (joints) or metres of opening (gripper) */
    double velocity;   /* rad/s (joints) or m/s (gripper) */
    uint8_t flags;     /* control word (COMMAND) or status word (STATE) */
    uint8_t nmt;       /* HEARTBEAT state */
    uint16_t emcy;     /* EMCY error code */
} robot_can_msg;

/* A CAN MAC key, derived from a principal's key. */
typedef struct robot_can_key {
    uint8_t k[ROBOT_CAN_KEY_BYTES];
} robot_can_key;

/* The keys of a bus: the controller's frames (SYNC, COMMAND, its HEARTBEAT)
 * are sealed with `master`, the drives' (STATE, EMCY, their HEARTBEATs)
 * with `nodes`; a side seals with one and verifies with the other. */
typedef struct robot_can_keys {
    robot_can_key master, nodes;
} robot_can_keys;

/* The key of keys that frames of (kind, node) are sealed with. */
const robot_can_key *robot_can_key_of(const robot_can_keys *keys, robot_can_kind kind, uint8_t node);

/* The CAN MAC key of a principal: libsodium crypto_kdf_derive_from_key of
 * its 32-byte key, context "hdp-can1", subkey 1. */
void robot_can_key_derive(const uint8_t principal_key[ROBOT_CAN_PRINCIPAL_KEY_BYTES], robot_can_key *out);

/* A bus's keys from the principal keys of the controller (master) and of the drives (nodes). */
void robot_can_keys_derive(robot_can_keys *out, const uint8_t master_principal[ROBOT_CAN_PRINCIPAL_KEY_BYTES],
                           const uint8_t nodes_principal[ROBOT_CAN_PRINCIPAL_KEY_BYTES]);

/* A bus's keys from the cell: the key file of this process's principal,
 * which must hold right own_right (ROBOT_RIGHT_DRIVE for the controller,
 * ROBOT_RIGHT_FEEDBACK for the drives; 0 and key_path NULL for a tool that
 * only verifies), and the keyring, whose one principal with right drive
 * seals the controller's frames and whose one with right feedback the
 * drives'. On failure why says which file and what. */
robot_can_status robot_can_keys_load(robot_can_keys *out, const char *key_path, const char *keyring_path,
                                     uint32_t own_right, char *why, size_t why_cap);

/* robot_can_keys_load with the paths a process takes (robot_auth_paths: a
 * NULL key_arg is $HDP_KEY, a NULL keyring_arg $HDP_KEYRING or the keyring
 * beside the key). */
robot_can_status robot_can_keys_open(robot_can_keys *out, const char *key_arg, const char *keyring_arg,
                                     uint32_t own_right, char *why, size_t why_cap);

/* The realtime clock in microseconds: what a sender's FV follows. */
uint64_t robot_can_now_us(void);

/* A sender's freshness: the next FV is now_us, or one above the last one
 * when the clock has not passed it, so it only rises, across restarts too. */
typedef struct robot_can_fv {
    uint64_t last;
} robot_can_fv;
uint64_t robot_can_fv_next(robot_can_fv *fv, uint64_t now_us);

/* CRC-8/SAE-J1850 (polynomial 0x1D, initial value and final XOR 0xFF) of
 * the 11-bit id (two bytes, little-endian) followed by n data bytes: what
 * the last data byte of every frame holds, over the bytes before it. */
uint8_t robot_can_crc8(uint32_t id, const uint8_t *data, size_t n);

/* Frame from message: range-checked, sealed with key and msg->fv. */
robot_can_status robot_can_encode(const robot_can_msg *msg, const robot_can_key *key, struct canfd_frame *out);
/* Seals a frame whose id, length and payload are set: writes its FV field
 * (from the full fv), the MAC and the CRC-8. */
robot_can_status robot_can_seal(struct canfd_frame *frame, const robot_can_key *key, uint64_t fv);
/* Message from frame; id, length, padding, CRC-8 and range checked, the MAC
 * not (no key): out->fv is the FV field as carried. */
robot_can_status robot_can_decode(const struct canfd_frame *frame, robot_can_msg *out);
/* The kind of a frame with 11-bit id `id` (-1: none of the protocol's), its
 * payload's bytes (before the FV field) and its length. */
int robot_can_layout(uint32_t id, uint8_t *payload_bytes, uint8_t *len);
/* 1 when the frame carries the whole FV (SYNC, HEARTBEAT), 0 when its low bits. */
int robot_can_fv_is_full(robot_can_kind kind);
/* 1 when the frame's MAC is the one key gives its id, payload and full fv. */
int robot_can_mac_ok(const struct canfd_frame *frame, const robot_can_key *key, uint64_t fv);

/* SIDE_INJECT: a third node on the bus (tools, the attacker bench): on the
 * local link its frames go to both sides, and it receives nothing. */
typedef enum robot_can_side {
    ROBOT_CAN_SIDE_CONTROLLER = 0,
    ROBOT_CAN_SIDE_DRIVES = 1,
    ROBOT_CAN_SIDE_INJECT = 2
} robot_can_side;

/* A receiver: decode, freshness and MAC, counting what it refuses. Per
 * sender (the controller, each node) the highest FV accepted, from which a
 * truncated FV is rebuilt (the nearest value with those low bits); per
 * (kind, node) the last FV accepted, which a frame's must exceed. Both start
 * at the floor: nothing sealed before it is accepted. */
typedef struct robot_can_rx {
    robot_can_keys keys;
    robot_can_side side;      /* the drives take the controller's frames, the controller the drives'; INJECT both */
    uint64_t ref[ROBOT_CAN_SENDERS];
    uint64_t last[ROBOT_CAN_KINDS][ROBOT_CAN_MASTER_NODE + 1];
    uint32_t accepted;
    uint32_t rejected[ROBOT_CAN_STATUS_COUNT]; /* by status */
} robot_can_rx;

/* side: whose frames it takes (the other side's; a tool, SIDE_INJECT: all).
 * floor_fv: robot_can_now_us() - ROBOT_CAN_FV_SKEW_US for a process
 * starting (a frame recorded before it is never accepted), 0 in tests. */
void robot_can_rx_init(robot_can_rx *rx, robot_can_side side, const robot_can_keys *keys, uint64_t floor_fv);
robot_can_status robot_can_rx_accept(robot_can_rx *rx, const struct canfd_frame *frame, robot_can_msg *out);
/* The full FV rx would check the frame's MAC with (0 when the frame does
 * not decode but for a value out of range: its id, length or CRC-8). */
uint64_t robot_can_rx_fv(const robot_can_rx *rx, const struct canfd_frame *frame);
uint32_t robot_can_rx_rejected_total(const robot_can_rx *rx);

/* ---- transport ---- */
typedef enum robot_can_link { ROBOT_CAN_LINK_SOCKETCAN = 0, ROBOT_CAN_LINK_LOCAL = 1 } robot_can_link;

typedef struct robot_can_bus {
    int fd;
    robot_can_link link;
    unsigned char peer[2][110]; /* struct sockaddr_un of the other side(s) (local link) */
    uint32_t peer_len[2];       /* 0: no such peer */
    uint64_t sent, received;
} robot_can_bus;

/* Opens the bus named `name` for one side.
 *   "socketcan:IF"  PF_CAN/CAN_RAW on interface IF with CAN FD frames
 *                   (ROBOT_CAN_ERR_NO_SOCKETCAN if absent, ROBOT_CAN_ERR_NO_FD
 *                   when its mtu is not 72)
 *   "local:NAME"    AF_UNIX datagram pair in the abstract namespace (per network namespace)
 *   "auto:NAME"     SocketCAN when interface NAME exists, else local:NAME */
robot_can_status robot_can_open(robot_can_bus *bus, const char *name, robot_can_side side);
void robot_can_close(robot_can_bus *bus);
/* Sends one frame without blocking: a CAN FD frame (72 bytes on the socket)
 * when it is longer than 8 bytes or flags has CANFD_FDF, else a classic one (16). */
robot_can_status robot_can_send(robot_can_bus *bus, const struct canfd_frame *frame);
/* Receives one frame, waiting up to timeout_ns nanoseconds (0: poll); a
 * CAN FD frame has CANFD_FDF set in flags, a classic one flags 0. */
robot_can_status robot_can_recv(robot_can_bus *bus, struct canfd_frame *frame, int64_t timeout_ns);

#ifdef __cplusplus
}
#endif
#endif
