/*
 * CAN protocol of the robot: codec and transport (docs/can-protocol.md).
 *
 * Classic CAN 2.0A frames (11-bit ids, up to 8 data bytes), little-endian
 * payloads, in the spirit of CANopen CiA 301/402: the controller sends one
 * command frame per node and then a SYNC each cycle; every node answers the
 * SYNC with one state frame. Nodes 1..6 are the UR5e joints (base to wrist 3),
 * node 7 the parallel gripper. The last data byte of every frame is a
 * CRC-8 (SAE J1850) over the frame's id and its other data bytes, as in
 * AUTOSAR's E2E profile 1: a corrupted frame is rejected, not latched.
 *
 * The transport carries Linux `struct can_frame` either over a real PF_CAN /
 * CAN_RAW socket (SocketCAN, e.g. vcan0) or, where the kernel has no CAN,
 * over a local AF_UNIX datagram socket carrying the identical 16 bytes.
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
    ROBOT_CAN_ERR_STALE,    /* sequence counter repeated or older than the last one */
    ROBOT_CAN_ERR_NODE,     /* node id not 1..ROBOT_CAN_NODES */
    ROBOT_CAN_ERR_IO,       /* the socket failed (see errno) */
    ROBOT_CAN_ERR_TIMEOUT,  /* nothing received in the time given */
    ROBOT_CAN_ERR_NO_PEER,  /* local transport: the other side is not listening */
    ROBOT_CAN_ERR_NO_SOCKETCAN, /* the kernel or the interface has no SocketCAN */
    ROBOT_CAN_ERR_CRC,      /* the frame's CRC-8 does not match its id and data */
    ROBOT_CAN_STATUS_COUNT
} robot_can_status;

const char *robot_can_status_str(robot_can_status s);

/* Node ids. */
#define ROBOT_CAN_JOINTS       6u
#define ROBOT_CAN_GRIPPER_NODE 7u
#define ROBOT_CAN_NODES        7u
#define ROBOT_CAN_MASTER_NODE  0x10u /* the controller's own node id (heartbeat) */

/* Function codes (CANopen predefined connection set). */
#define ROBOT_CAN_ID_SYNC      0x080u /* DLC 2 */
#define ROBOT_CAN_ID_EMCY      0x080u /* + node, DLC 4 */
#define ROBOT_CAN_ID_STATE     0x180u /* + node, DLC 8 (TPDO1) */
#define ROBOT_CAN_ID_COMMAND   0x200u /* + node, DLC 8 (RPDO1) */
#define ROBOT_CAN_ID_HEARTBEAT 0x700u /* + node, DLC 2 */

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
    uint8_t seq;       /* sequence counter (SYNC, COMMAND, STATE, EMCY) */
    double position;   /* radians (joints) or metres of opening (gripper) */
    double velocity;   /* rad/s (joints) or m/s (gripper) */
    uint8_t flags;     /* control word (COMMAND) or status word (STATE) */
    uint8_t nmt;       /* HEARTBEAT state */
    uint16_t emcy;     /* EMCY error code */
} robot_can_msg;

/* CRC-8/SAE-J1850 (polynomial 0x1D, initial value and final XOR 0xFF) of
 * the 11-bit id (two bytes, little-endian) followed by n data bytes: what
 * the last data byte of every frame holds, over the bytes before it. */
uint8_t robot_can_crc8(uint32_t id, const uint8_t *data, size_t n);

/* Frame from message; range-checked; the CRC-8 appended. */
robot_can_status robot_can_encode(const robot_can_msg *msg, struct can_frame *out);
/* Message from frame; id, length, CRC-8 and range checked (no sequence check). */
robot_can_status robot_can_decode(const struct can_frame *frame, robot_can_msg *out);

/* A receiver: decode plus per-(kind, node) sequence check, counting rejects.
 * A frame is fresh when (seq - last) mod 256 is 1..127. */
typedef struct robot_can_rx {
    uint8_t last_seq[ROBOT_CAN_KINDS][ROBOT_CAN_MASTER_NODE + 1];
    uint8_t seen[ROBOT_CAN_KINDS][ROBOT_CAN_MASTER_NODE + 1];
    uint32_t accepted;
    uint32_t rejected[ROBOT_CAN_STATUS_COUNT]; /* by status */
} robot_can_rx;

void robot_can_rx_init(robot_can_rx *rx);
/* Forget the last sequence of (kind, node): the next frame is accepted (peer restart). */
void robot_can_rx_resync(robot_can_rx *rx, robot_can_kind kind, uint8_t node);
robot_can_status robot_can_rx_accept(robot_can_rx *rx, const struct can_frame *frame, robot_can_msg *out);
uint32_t robot_can_rx_rejected_total(const robot_can_rx *rx);

/* ---- transport ---- */
typedef enum robot_can_side { ROBOT_CAN_SIDE_CONTROLLER = 0, ROBOT_CAN_SIDE_DRIVES = 1 } robot_can_side;
typedef enum robot_can_link { ROBOT_CAN_LINK_SOCKETCAN = 0, ROBOT_CAN_LINK_LOCAL = 1 } robot_can_link;

typedef struct robot_can_bus {
    int fd;
    robot_can_link link;
    unsigned char peer[110]; /* struct sockaddr_un of the other side (local link) */
    uint32_t peer_len;
    uint64_t sent, received;
} robot_can_bus;

/* Opens the bus named `name` for one side.
 *   "socketcan:IF"  PF_CAN/CAN_RAW on interface IF (ROBOT_CAN_ERR_NO_SOCKETCAN if absent)
 *   "local:NAME"    AF_UNIX datagram pair in the abstract namespace (per network namespace)
 *   "auto:NAME"     SocketCAN when interface NAME exists, else local:NAME */
robot_can_status robot_can_open(robot_can_bus *bus, const char *name, robot_can_side side);
void robot_can_close(robot_can_bus *bus);
/* Sends one frame without blocking. */
robot_can_status robot_can_send(robot_can_bus *bus, const struct can_frame *frame);
/* Receives one frame, waiting up to timeout_ns nanoseconds (0: poll). */
robot_can_status robot_can_recv(robot_can_bus *bus, struct can_frame *frame, int64_t timeout_ns);

#ifdef __cplusplus
}
#endif
#endif
