/* CAN frame codec: bounds-checked encode/decode, a CRC-8 in the last data
 * byte of every frame, and a sequence-checking receiver. */
#include "robot/can.h"

#include <math.h>
#include <string.h>

static const char *const status_str[ROBOT_CAN_STATUS_COUNT] = {
    "ok", "null pointer", "unknown frame id", "wrong data length",
    "value out of range", "stale sequence counter", "node id out of range",
    "socket error", "timeout", "peer not listening", "no SocketCAN",
    "CRC-8 mismatch",
};

const char *robot_can_status_str(robot_can_status s)
{
    return (unsigned)s < ROBOT_CAN_STATUS_COUNT ? status_str[s] : "unknown status";
}

uint8_t robot_can_crc8(uint32_t id, const uint8_t *data, size_t n)
{
    const uint8_t head[2] = {(uint8_t)id, (uint8_t)(id >> 8)};
    uint8_t crc = 0xFF;
    for (size_t i = 0; i < n + 2; i++) {
        crc ^= i < 2 ? head[i] : data[i - 2];
        for (int bit = 0; bit < 8; bit++)
            crc = (uint8_t)(crc & 0x80 ? (crc << 1) ^ 0x1D : crc << 1);
    }
    return (uint8_t)(crc ^ 0xFF);
}

/* 24-bit two's complement: positions (|x| <= 8 388 607 micro-units). */
static void put_i24(uint8_t *p, int32_t v)
{
    const uint32_t u = (uint32_t)v;
    for (int i = 0; i < 3; i++)
        p[i] = (uint8_t)(u >> (8 * i));
}

static int32_t get_i24(const uint8_t *p)
{
    const uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16;
    return (int32_t)(u ^ 0x800000u) - 0x800000;
}

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static uint16_t get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

static int is_node(uint8_t node) { return node >= 1 && node <= ROBOT_CAN_NODES; }

static double pos_max(uint8_t node)
{
    return node == ROBOT_CAN_GRIPPER_NODE ? ROBOT_CAN_GRIPPER_POS_MAX : ROBOT_CAN_JOINT_POS_MAX;
}

static int pos_ok(uint8_t node, double pos)
{
    if (!isfinite(pos))
        return 0;
    if (node == ROBOT_CAN_GRIPPER_NODE)
        return pos >= 0.0 && pos <= ROBOT_CAN_GRIPPER_POS_MAX;
    return fabs(pos) <= pos_max(node);
}

static int vel_ok(double vel) { return isfinite(vel) && fabs(vel) <= ROBOT_CAN_VEL_MAX; }

/* A frame of `payload` data bytes plus the CRC-8 byte. */
static void frame_init(struct can_frame *f, uint32_t id, uint8_t payload)
{
    memset(f, 0, sizeof *f);
    f->can_id = id;
    f->len = (uint8_t)(payload + 1);
}

static robot_can_status seal(struct can_frame *f)
{
    f->data[f->len - 1] = robot_can_crc8(f->can_id, f->data, f->len - 1u);
    return ROBOT_CAN_OK;
}

static robot_can_status encode_pdo(const robot_can_msg *m, uint32_t base, struct can_frame *f)
{
    if (!is_node(m->node))
        return ROBOT_CAN_ERR_NODE;
    if (!pos_ok(m->node, m->position) || !vel_ok(m->velocity))
        return ROBOT_CAN_ERR_RANGE;
    frame_init(f, base + m->node, 7);
    put_i24(f->data, (int32_t)lround(m->position * ROBOT_CAN_POS_SCALE));
    put_u16(f->data + 3, (uint16_t)(int16_t)lround(m->velocity * ROBOT_CAN_VEL_SCALE));
    f->data[5] = m->flags;
    f->data[6] = m->seq;
    return seal(f);
}

robot_can_status robot_can_encode(const robot_can_msg *m, struct can_frame *f)
{
    if (!m || !f)
        return ROBOT_CAN_ERR_NULL;
    switch (m->kind) {
    case ROBOT_CAN_SYNC:
        frame_init(f, ROBOT_CAN_ID_SYNC, 1);
        f->data[0] = m->seq;
        return seal(f);
    case ROBOT_CAN_COMMAND:
        return encode_pdo(m, ROBOT_CAN_ID_COMMAND, f);
    case ROBOT_CAN_STATE:
        return encode_pdo(m, ROBOT_CAN_ID_STATE, f);
    case ROBOT_CAN_HEARTBEAT:
        if (!is_node(m->node) && m->node != ROBOT_CAN_MASTER_NODE)
            return ROBOT_CAN_ERR_NODE;
        frame_init(f, ROBOT_CAN_ID_HEARTBEAT + m->node, 1);
        f->data[0] = m->nmt;
        return seal(f);
    case ROBOT_CAN_EMCY:
        if (!is_node(m->node))
            return ROBOT_CAN_ERR_NODE;
        frame_init(f, ROBOT_CAN_ID_EMCY + m->node, 3);
        put_u16(f->data, m->emcy);
        f->data[2] = m->seq;
        return seal(f);
    default:
        return ROBOT_CAN_ERR_ID;
    }
}

static robot_can_status decode_pdo(const struct can_frame *f, robot_can_kind kind, uint8_t node,
                                 robot_can_msg *m)
{
    m->kind = kind;
    m->node = node;
    m->position = get_i24(f->data) / ROBOT_CAN_POS_SCALE;
    m->velocity = (int16_t)get_u16(f->data + 3) / ROBOT_CAN_VEL_SCALE;
    m->flags = f->data[5];
    m->seq = f->data[6];
    return pos_ok(node, m->position) && vel_ok(m->velocity) ? ROBOT_CAN_OK : ROBOT_CAN_ERR_RANGE;
}

/* SYNC, EMCY or HEARTBEAT, the id already checked by check_shape. */
static robot_can_status decode_small(const struct can_frame *f, uint32_t fn, uint8_t node, robot_can_msg *m)
{
    m->node = node;
    if (fn == ROBOT_CAN_ID_HEARTBEAT) {
        m->kind = ROBOT_CAN_HEARTBEAT;
        m->nmt = f->data[0];
    } else if (node == 0) {
        m->kind = ROBOT_CAN_SYNC;
        m->seq = f->data[0];
    } else {
        m->kind = ROBOT_CAN_EMCY;
        m->emcy = get_u16(f->data);
        m->seq = f->data[2];
    }
    return ROBOT_CAN_OK;
}

/* The frame's expected length for its id (0: no such frame). */
static uint8_t frame_len(uint32_t fn, uint8_t node)
{
    if ((fn == ROBOT_CAN_ID_STATE || fn == ROBOT_CAN_ID_COMMAND) && is_node(node))
        return 8;
    if (fn == ROBOT_CAN_ID_SYNC && node == 0)
        return 2;
    if (fn == ROBOT_CAN_ID_EMCY && is_node(node))
        return 4;
    if (fn == ROBOT_CAN_ID_HEARTBEAT && (is_node(node) || node == ROBOT_CAN_MASTER_NODE))
        return 2;
    return 0;
}

/* Id, then length, then the CRC-8: the checks before any field is read. */
static robot_can_status check_shape(const struct can_frame *f, uint32_t fn, uint8_t node)
{
    const uint8_t len = frame_len(fn, node);
    if (len == 0)
        return ROBOT_CAN_ERR_ID;
    if (f->len != len)
        return ROBOT_CAN_ERR_LENGTH;
    return f->data[len - 1] == robot_can_crc8(f->can_id, f->data, len - 1u) ? ROBOT_CAN_OK : ROBOT_CAN_ERR_CRC;
}

robot_can_status robot_can_decode(const struct can_frame *f, robot_can_msg *m)
{
    if (!f || !m)
        return ROBOT_CAN_ERR_NULL;
    if (f->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG) || f->can_id > CAN_SFF_MASK)
        return ROBOT_CAN_ERR_ID;
    memset(m, 0, sizeof *m);
    uint32_t fn = f->can_id & 0x780u;
    uint8_t node = (uint8_t)(f->can_id & 0x7Fu);
    const robot_can_status shape = check_shape(f, fn, node);
    if (shape != ROBOT_CAN_OK)
        return shape;
    if (fn == ROBOT_CAN_ID_STATE || fn == ROBOT_CAN_ID_COMMAND)
        return decode_pdo(f, fn == ROBOT_CAN_ID_STATE ? ROBOT_CAN_STATE : ROBOT_CAN_COMMAND, node, m);
    return decode_small(f, fn, node, m);
}

void robot_can_rx_init(robot_can_rx *rx) { memset(rx, 0, sizeof *rx); }

void robot_can_rx_resync(robot_can_rx *rx, robot_can_kind kind, uint8_t node)
{
    if ((unsigned)kind < ROBOT_CAN_KINDS && node <= ROBOT_CAN_MASTER_NODE)
        rx->seen[kind][node] = 0;
}

static int has_seq(robot_can_kind k) { return k != ROBOT_CAN_HEARTBEAT; }

robot_can_status robot_can_rx_accept(robot_can_rx *rx, const struct can_frame *f, robot_can_msg *m)
{
    if (!rx)
        return ROBOT_CAN_ERR_NULL;
    robot_can_status s = robot_can_decode(f, m);
    if (s == ROBOT_CAN_OK && has_seq(m->kind)) {
        uint8_t *last = &rx->last_seq[m->kind][m->node];
        uint8_t *seen = &rx->seen[m->kind][m->node];
        uint8_t delta = (uint8_t)(m->seq - *last);
        if (*seen && (delta == 0 || delta >= 128))
            s = ROBOT_CAN_ERR_STALE;
        else {
            *last = m->seq;
            *seen = 1;
        }
    }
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
