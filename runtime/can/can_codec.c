/* CAN frame codec: bounds-checked encode/decode of the CAN FD frames, each
 * sealed SecOC style (a freshness value and a truncated SipHash-2-4 MAC)
 * with a CRC-8 in its last byte. */
#include "robot/can.h"
#include "robot/bytes.h"

#include <math.h>
#include <sodium.h>
#include <string.h>

static const char *const status_str[ROBOT_CAN_STATUS_COUNT] = {
    "ok", "null pointer", "unknown frame id", "wrong data length",
    "value out of range", "stale freshness value", "node id out of range",
    "socket error", "timeout", "peer not listening", "no SocketCAN",
    "CRC-8 mismatch", "MAC mismatch", "no key", "no CAN FD on the interface",
    "a frame of this side's own direction",
};

const char *robot_can_status_str(robot_can_status s)
{
    return (unsigned)s < ROBOT_CAN_STATUS_COUNT ? status_str[s] : "unknown status";
}

/* Where a frame's fields are: payload [0, payload), the FV field (fv_bytes),
 * the MAC, zero padding, and the CRC-8 in the last of len bytes. */
typedef struct layout {
    uint8_t payload, fv_bytes, len;
} layout;

static const layout LAYOUT[ROBOT_CAN_KINDS] = {
    [ROBOT_CAN_SYNC] = {0, 8, 16},
    [ROBOT_CAN_COMMAND] = {6, 3, 16},
    [ROBOT_CAN_STATE] = {6, 3, 16},
    [ROBOT_CAN_HEARTBEAT] = {1, 8, 16},
    [ROBOT_CAN_EMCY] = {2, 3, 12},
};

#define CAN_KDF_CONTEXT "hdp-can1" /* crypto_kdf_CONTEXTBYTES */
#define CAN_KDF_SUBKEY 1u

void robot_can_key_derive(const uint8_t principal_key[ROBOT_CAN_PRINCIPAL_KEY_BYTES], robot_can_key *out)
{
    crypto_kdf_derive_from_key(out->k, sizeof out->k, CAN_KDF_SUBKEY, CAN_KDF_CONTEXT, principal_key);
}

void robot_can_keys_derive(robot_can_keys *out, const uint8_t master_principal[ROBOT_CAN_PRINCIPAL_KEY_BYTES],
                           const uint8_t nodes_principal[ROBOT_CAN_PRINCIPAL_KEY_BYTES])
{
    robot_can_key_derive(master_principal, &out->master);
    robot_can_key_derive(nodes_principal, &out->nodes);
}

const robot_can_key *robot_can_key_of(const robot_can_keys *keys, robot_can_kind kind, uint8_t node)
{
    const int master = kind == ROBOT_CAN_SYNC || kind == ROBOT_CAN_COMMAND || node == ROBOT_CAN_MASTER_NODE;
    return master ? &keys->master : &keys->nodes;
}

int robot_can_fv_is_full(robot_can_kind kind) { return kind == ROBOT_CAN_SYNC || kind == ROBOT_CAN_HEARTBEAT; }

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
static int32_t get_i24(const uint8_t *p)
{
    return (int32_t)((uint32_t)robot_get_le(p, 3) ^ 0x800000u) - 0x800000;
}

static int is_node(uint8_t node) { return node >= 1 && node <= ROBOT_CAN_NODES; }

static int pos_ok(uint8_t node, double pos)
{
    if (!isfinite(pos))
        return 0;
    if (node == ROBOT_CAN_GRIPPER_NODE)
        return pos >= 0.0 && pos <= ROBOT_CAN_GRIPPER_POS_MAX;
    return fabs(pos) <= ROBOT_CAN_JOINT_POS_MAX;
}

static int vel_ok(double vel) { return isfinite(vel) && fabs(vel) <= ROBOT_CAN_VEL_MAX; }

/* The kind of a standard id of the protocol (-1: none). */
static int kind_of(uint32_t id)
{
    const uint32_t fn = id & 0x780u;
    const uint8_t node = (uint8_t)(id & 0x7Fu);
    if (fn == ROBOT_CAN_ID_COMMAND && is_node(node))
        return ROBOT_CAN_COMMAND;
    if (fn == ROBOT_CAN_ID_STATE && is_node(node))
        return ROBOT_CAN_STATE;
    if (fn == ROBOT_CAN_ID_SYNC && node == 0)
        return ROBOT_CAN_SYNC;
    if (fn == ROBOT_CAN_ID_EMCY && is_node(node))
        return ROBOT_CAN_EMCY;
    if (fn == ROBOT_CAN_ID_HEARTBEAT && (is_node(node) || node == ROBOT_CAN_MASTER_NODE))
        return ROBOT_CAN_HEARTBEAT;
    return -1;
}

int robot_can_layout(uint32_t id, uint8_t *payload_bytes, uint8_t *len)
{
    const int kind = id & ~CAN_SFF_MASK ? -1 : kind_of(id);
    if (kind >= 0) {
        *payload_bytes = LAYOUT[kind].payload;
        *len = LAYOUT[kind].len;
    }
    return kind;
}

/* The MAC SecOC puts in the frame: over the data id (the CAN id, two bytes
 * little-endian), the payload and the full FV (eight bytes little-endian). */
static void mac_of(const struct canfd_frame *f, const layout *l, const robot_can_key *key, uint64_t fv,
                   uint8_t mac[ROBOT_CAN_MAC_BYTES])
{
    uint8_t in[2 + 8 + 8], tag[crypto_shorthash_BYTES];
    robot_put_le(in, f->can_id, 2);
    memcpy(in + 2, f->data, l->payload);
    robot_put_le(in + 2 + l->payload, fv, 8);
    crypto_shorthash(tag, in, 2u + l->payload + 8u, key->k);
    memcpy(mac, tag, ROBOT_CAN_MAC_BYTES);
}

robot_can_status robot_can_seal(struct canfd_frame *f, const robot_can_key *key, uint64_t fv)
{
    if (!f || !key)
        return ROBOT_CAN_ERR_NULL;
    const int kind = f->can_id & ~CAN_SFF_MASK ? -1 : kind_of(f->can_id);
    if (kind < 0)
        return ROBOT_CAN_ERR_ID;
    const layout *l = &LAYOUT[kind];
    if (f->len != l->len)
        return ROBOT_CAN_ERR_LENGTH;
    uint8_t *at = f->data + l->payload;
    robot_put_le(at, fv, l->fv_bytes);
    mac_of(f, l, key, fv, at + l->fv_bytes);
    memset(at + l->fv_bytes + ROBOT_CAN_MAC_BYTES, 0, (size_t)(l->len - 1 - l->payload - l->fv_bytes - ROBOT_CAN_MAC_BYTES));
    f->data[l->len - 1] = robot_can_crc8(f->can_id, f->data, l->len - 1u);
    return ROBOT_CAN_OK;
}

int robot_can_mac_ok(const struct canfd_frame *f, const robot_can_key *key, uint64_t fv)
{
    const int kind = kind_of(f->can_id);
    if (kind < 0 || f->len != LAYOUT[kind].len)
        return 0;
    const layout *l = &LAYOUT[kind];
    uint8_t mac[ROBOT_CAN_MAC_BYTES];
    mac_of(f, l, key, fv, mac);
    return sodium_memcmp(mac, f->data + l->payload + l->fv_bytes, ROBOT_CAN_MAC_BYTES) == 0;
}

static void put_pdo(const robot_can_msg *m, uint8_t *p)
{
    robot_put_le(p, (uint32_t)(int32_t)lround(m->position * ROBOT_CAN_POS_SCALE), 3);
    robot_put_le(p + 3, (uint16_t)(int16_t)lround(m->velocity * ROBOT_CAN_VEL_SCALE), 2);
    p[5] = m->flags;
}

/* The frame's id and payload from m. */
static robot_can_status put_payload(const robot_can_msg *m, struct canfd_frame *f)
{
    switch (m->kind) {
    case ROBOT_CAN_SYNC:
        f->can_id = ROBOT_CAN_ID_SYNC;
        return ROBOT_CAN_OK;
    case ROBOT_CAN_COMMAND:
    case ROBOT_CAN_STATE:
        if (!is_node(m->node))
            return ROBOT_CAN_ERR_NODE;
        if (!pos_ok(m->node, m->position) || !vel_ok(m->velocity))
            return ROBOT_CAN_ERR_RANGE;
        f->can_id = (m->kind == ROBOT_CAN_COMMAND ? ROBOT_CAN_ID_COMMAND : ROBOT_CAN_ID_STATE) + m->node;
        put_pdo(m, f->data);
        return ROBOT_CAN_OK;
    case ROBOT_CAN_HEARTBEAT:
        if (!is_node(m->node) && m->node != ROBOT_CAN_MASTER_NODE)
            return ROBOT_CAN_ERR_NODE;
        f->can_id = ROBOT_CAN_ID_HEARTBEAT + m->node;
        f->data[0] = m->nmt;
        return ROBOT_CAN_OK;
    case ROBOT_CAN_EMCY:
        if (!is_node(m->node))
            return ROBOT_CAN_ERR_NODE;
        f->can_id = ROBOT_CAN_ID_EMCY + m->node;
        robot_put_le(f->data, m->emcy, 2);
        return ROBOT_CAN_OK;
    default:
        return ROBOT_CAN_ERR_ID;
    }
}

robot_can_status robot_can_encode(const robot_can_msg *m, const robot_can_key *key, struct canfd_frame *f)
{
    if (!m || !key || !f)
        return ROBOT_CAN_ERR_NULL;
    memset(f, 0, sizeof *f);
    robot_can_status s = put_payload(m, f);
    if (s != ROBOT_CAN_OK)
        return s;
    f->len = LAYOUT[m->kind].len;
    f->flags = CANFD_FDF;
    return robot_can_seal(f, key, m->fv);
}

static robot_can_status get_payload(const struct canfd_frame *f, robot_can_msg *m)
{
    switch (m->kind) {
    case ROBOT_CAN_COMMAND:
    case ROBOT_CAN_STATE:
        m->position = get_i24(f->data) / ROBOT_CAN_POS_SCALE;
        m->velocity = (int16_t)robot_get_le(f->data + 3, 2) / ROBOT_CAN_VEL_SCALE;
        m->flags = f->data[5];
        return pos_ok(m->node, m->position) && vel_ok(m->velocity) ? ROBOT_CAN_OK : ROBOT_CAN_ERR_RANGE;
    case ROBOT_CAN_HEARTBEAT:
        m->nmt = f->data[0];
        return ROBOT_CAN_OK;
    case ROBOT_CAN_EMCY:
        m->emcy = (uint16_t)robot_get_le(f->data, 2);
        return ROBOT_CAN_OK;
    default:
        return ROBOT_CAN_OK;
    }
}

/* Length, zero padding, then the CRC-8: the checks before any field is read. */
static robot_can_status check_shape(const struct canfd_frame *f, const layout *l)
{
    if (f->len != l->len)
        return ROBOT_CAN_ERR_LENGTH;
    for (int i = l->payload + l->fv_bytes + ROBOT_CAN_MAC_BYTES; i < l->len - 1; i++)
        if (f->data[i])
            return ROBOT_CAN_ERR_RANGE; /* a reserved byte is 0 */
    return f->data[l->len - 1] == robot_can_crc8(f->can_id, f->data, l->len - 1u) ? ROBOT_CAN_OK
                                                                                 : ROBOT_CAN_ERR_CRC;
}

robot_can_status robot_can_decode(const struct canfd_frame *f, robot_can_msg *m)
{
    if (!f || !m)
        return ROBOT_CAN_ERR_NULL;
    memset(m, 0, sizeof *m);
    const int kind = f->can_id & ~CAN_SFF_MASK ? -1 : kind_of(f->can_id);
    if (kind < 0)
        return ROBOT_CAN_ERR_ID;
    const layout *l = &LAYOUT[kind];
    const robot_can_status shape = check_shape(f, l);
    if (shape != ROBOT_CAN_OK)
        return shape;
    m->kind = (robot_can_kind)kind;
    m->node = (uint8_t)(f->can_id & 0x7Fu);
    m->fv = robot_get_le(f->data + l->payload, l->fv_bytes);
    return get_payload(f, m);
}
