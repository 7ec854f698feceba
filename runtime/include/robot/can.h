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

typedef enum hdp_can_status {
    HDP_CAN_OK = 0,
    HDP_CAN_ERR_NULL,     /* a required pointer is NULL */
    HDP_CAN_ERR_ID,       /* unknown or extended/RTR/error frame id */
    HDP_CAN_ERR_LENGTH,   /* data length does not match the frame type */
    HDP_CAN_ERR_RANGE,    /* a value outside the protocol's range */
    HDP_CAN_ERR_STALE,    /* sequence counter repeated or older than the last one */
    HDP_CAN_ERR_NODE,     /* node id not 1..HDP_CAN_NODES */
    HDP_CAN_ERR_IO,       /* the socket failed (see errno) */
    HDP_CAN_ERR_TIMEOUT,  /* nothing received in the time given */
    HDP_CAN_ERR_NO_PEER,  /* local transport: the other side is not listening */
    HDP_CAN_ERR_NO_SOCKETCAN, /* the kernel or the interface has no SocketCAN */
    HDP_CAN_ERR_CRC,      /* the frame's CRC-8 does not match its id and data */
    HDP_CAN_STATUS_COUNT
} hdp_can_status;

const char *hdp_can_status_str(hdp_can_status s);

/* Node ids. */
#define HDP_CAN_JOINTS       6u
#define HDP_CAN_GRIPPER_NODE 7u
#define HDP_CAN_NODES        7u
#define HDP_CAN_MASTER_NODE  0x10u /* the controller's own node id (heartbeat) */

/* Function codes (CANopen predefined connection set). */
#define HDP_CAN_ID_SYNC      0x080u /* DLC 2 */
#define HDP_CAN_ID_EMCY      0x080u /* + node, DLC 4 */
#define HDP_CAN_ID_STATE     0x180u /* + node, DLC 8 (TPDO1) */
#define HDP_CAN_ID_COMMAND   0x200u /* + node, DLC 8 (RPDO1) */
#define HDP_CAN_ID_HEARTBEAT 0x700u /* + node, DLC 2 */

/* Command control word bits. */
#define HDP_CAN_CTL_ENABLE      0x01u
#define HDP_CAN_CTL_FAULT_RESET 0x02u
/* State status word bits. */
#define HDP_CAN_ST_ENABLED   0x01u
#define HDP_CAN_ST_FAULT     0x02u /* watchdog expired: holding position */
#define HDP_CAN_ST_HOLDING   0x04u
#define HDP_CAN_ST_GRASPED   0x08u /* gripper: an object is held */
/* Heartbeat NMT states. */
#define HDP_CAN_NMT_PREOP       0x7Fu
#define HDP_CAN_NMT_OPERATIONAL 0x05u
/* Emergency codes (CiA 301). */
#define HDP_CAN_EMCY_NONE       0x0000u
#define HDP_CAN_EMCY_HEARTBEAT  0x8130u /* life guard / heartbeat error: watchdog */

/* Value ranges (checked by encode and decode). */
#define HDP_CAN_JOINT_POS_MAX   7.0      /* radians, |position| (joint range is +-2 pi) */
#define HDP_CAN_GRIPPER_POS_MAX 0.2      /* metres, opening width 0..this */
#define HDP_CAN_VEL_MAX         32.0     /* rad/s or m/s, |velocity| */
#define HDP_CAN_POS_SCALE       1e6      /* joints: micro-radians; gripper: micrometres */
#define HDP_CAN_VEL_SCALE       1e3      /* joints: milli-rad/s; gripper: mm/s */

typedef enum hdp_can_kind {
    HDP_CAN_SYNC = 0,
    HDP_CAN_COMMAND,
    HDP_CAN_STATE,
    HDP_CAN_HEARTBEAT,
    HDP_CAN_EMCY,
    HDP_CAN_KINDS
} hdp_can_kind;

/* One decoded frame. */
typedef struct hdp_can_msg {
    hdp_can_kind kind;
    uint8_t node;      /* 1..7; 0 for SYNC; HDP_CAN_MASTER_NODE for the controller heartbeat */
    uint8_t seq;       /* sequence counter (SYNC, COMMAND, STATE, EMCY) */
    double position;   /* radians (joints) or metres of opening (gripper) */
    double velocity;   /* rad/s (joints) or m/s (gripper) */
    uint8_t flags;     /* control word (COMMAND) or status word (STATE) */
    uint8_t nmt;       /* HEARTBEAT state */
    uint16_t emcy;     /* EMCY error code */
} hdp_can_msg;

/* CRC-8/SAE-J1850 (polynomial 0x1D, initial value and final XOR 0xFF) of
 * the 11-bit id (two bytes, little-endian) followed by n data bytes: what
 * the last data byte of every frame holds, over the bytes before it. */
uint8_t hdp_can_crc8(uint32_t id, const uint8_t *data, size_t n);

/* Frame from message; range-checked; the CRC-8 appended. */
hdp_can_status hdp_can_encode(const hdp_can_msg *msg, struct can_frame *out);
/* Message from frame; id, length, CRC-8 and range checked (no sequence check). */
hdp_can_status hdp_can_decode(const struct can_frame *frame, hdp_can_msg *out);

/* A receiver: decode plus per-(kind, node) sequence check, counting rejects.
 * A frame is fresh when (seq - last) mod 256 is 1..127. */
typedef struct hdp_can_rx {
    uint8_t last_seq[HDP_CAN_KINDS][HDP_CAN_MASTER_NODE + 1];
    uint8_t seen[HDP_CAN_KINDS][HDP_CAN_MASTER_NODE + 1];
    uint32_t accepted;
    uint32_t rejected[HDP_CAN_STATUS_COUNT]; /* by status */
} hdp_can_rx;

void hdp_can_rx_init(hdp_can_rx *rx);
/* Forget the last sequence of (kind, node): the next frame is accepted (peer restart). */
void hdp_can_rx_resync(hdp_can_rx *rx, hdp_can_kind kind, uint8_t node);
hdp_can_status hdp_can_rx_accept(hdp_can_rx *rx, const struct can_frame *frame, hdp_can_msg *out);
uint32_t hdp_can_rx_rejected_total(const hdp_can_rx *rx);

/* ---- transport ---- */
typedef enum hdp_can_side { HDP_CAN_SIDE_CONTROLLER = 0, HDP_CAN_SIDE_DRIVES = 1 } hdp_can_side;
typedef enum hdp_can_link { HDP_CAN_LINK_SOCKETCAN = 0, HDP_CAN_LINK_LOCAL = 1 } hdp_can_link;

typedef struct hdp_can_bus {
    int fd;
    hdp_can_link link;
    unsigned char peer[110]; /* struct sockaddr_un of the other side (local link) */
    uint32_t peer_len;
    uint64_t sent, received;
} hdp_can_bus;

/* Opens the bus named `name` for one side.
 *   "socketcan:IF"  PF_CAN/CAN_RAW on interface IF (HDP_CAN_ERR_NO_SOCKETCAN if absent)
 *   "local:NAME"    AF_UNIX datagram pair in the abstract namespace (per network namespace)
 *   "auto:NAME"     SocketCAN when interface NAME exists, else local:NAME */
hdp_can_status hdp_can_open(hdp_can_bus *bus, const char *name, hdp_can_side side);
void hdp_can_close(hdp_can_bus *bus);
/* Sends one frame without blocking. */
hdp_can_status hdp_can_send(hdp_can_bus *bus, const struct can_frame *frame);
/* Receives one frame, waiting up to timeout_ns nanoseconds (0: poll). */
hdp_can_status hdp_can_recv(hdp_can_bus *bus, struct can_frame *frame, int64_t timeout_ns);

#ifdef __cplusplus
}
#endif
#endif
