/* hdp-can: the project's codec at the command line, for the standard CAN tools.
 *   hdp-can frames    prints example frames of every kind and node, made by the
 *                     codec and sealed with the example keys (below): "ID##0HEX
 *                     <TAB>kind node fv position velocity flags nmt emcy"
 *                     (fv: the full FV sealed with, of which the frame may
 *                     carry the low 24 bits; positions in rad or m,
 *                     velocities in rad/s or m/s), for the DBC test
 *                     (runtime/can/ur5e.dbc)
 *   hdp-can decode [--keyring FILE | --example]
 *                     reads frames, one a line, in candump's formats
 *                     ("  vcan0  181  [16]  01 02 ..", "(1.5) vcan0 181##0102..")
 *                     or cansend's ("181##00102.."), and prints for each
 *                     "ok <kind> <node> <fv> <position> <velocity> <flags>
 *                     <nmt> <emcy>" or "refused <reason>"; then a summary line
 *                     "frames N ok N refused N". With the cell's keyring (or
 *                     the example keys) every frame is judged as a receiver
 *                     would, one started at the capture's first timestamp
 *                     (candump -L): its FV rebuilt and fresh, its MAC right; without,
 *                     only its shape (id, length, CRC-8, ranges) and fv is the
 *                     field as carried. Exit status 0, or 2 on a line that is
 *                     no frame at all.
 *   hdp-can seal (--key FILE | --example) [--fv N] ID#HEX
 *                     the frame of id ID with payload HEX sealed with the
 *                     principal's key (FV: N, else the clock in microseconds)
 *                     and CRC-8, for cansend:
 *                     `cansend vcan0 $(hdp-can seal --key DIR/controller.key 202#40420F000003)`.
 * The example keys: the principal keys 32 x 0x11 (the controller's frames)
 * and 32 x 0x22 (the drives'), through robot_can_key_derive. */
#include "robot/auth.h"
#include "robot/can.h"

#include <ctype.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const kind_name[ROBOT_CAN_KINDS] = {"sync", "command", "state", "heartbeat", "emcy"};

static robot_can_keys example_keys(void)
{
    uint8_t master[ROBOT_CAN_PRINCIPAL_KEY_BYTES], nodes[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    robot_can_keys k;
    memset(master, 0x11, sizeof master);
    memset(nodes, 0x22, sizeof nodes);
    robot_can_keys_derive(&k, master, nodes);
    return k;
}

static void print_msg(const robot_can_msg *m)
{
    printf("%s %u %" PRIu64 " %.6f %.3f %u %u %u", kind_name[m->kind], m->node, m->fv, m->position, m->velocity,
           m->flags, m->nmt, m->emcy);
}

static void print_frame(const struct canfd_frame *f)
{
    printf(f->len > CAN_MAX_DLEN || (f->flags & CANFD_FDF) ? "%03X##0" : "%03X#", f->can_id);
    for (int i = 0; i < f->len; i++)
        printf("%02X", f->data[i]);
}

static int emit(const robot_can_keys *keys, const robot_can_msg *m)
{
    struct canfd_frame f;
    robot_can_status s = robot_can_encode(m, robot_can_key_of(keys, m->kind, m->node), &f);
    if (s != ROBOT_CAN_OK) {
        fprintf(stderr, "hdp-can: encode %s node %u: %s\n", kind_name[m->kind], m->node, robot_can_status_str(s));
        return 1;
    }
    print_frame(&f);
    putchar('\t');
    print_msg(m);
    putchar('\n');
    return 0;
}

static robot_can_msg msg_of(robot_can_kind kind, uint8_t node, uint64_t fv)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.node = node;
    m.fv = fv;
    return m;
}

/* Every kind: first the frames with the whole FV (SYNC, every heartbeat),
 * from which a receiver rebuilds the others' (all within 4.2 s after them,
 * crossing a multiple of 2^24 us); positions and velocities at both ends of
 * their ranges and in between. */
static int frames(void)
{
    static const double joint_pos[] = {0.0, 1.234567, -2.5, 7.0, -7.0, 0.000001};
    static const double grip_pos[] = {0.0, 0.08, 0.2, 0.034567, 0.000001, 0.15};
    static const double vel[] = {0.0, -0.5, 3.2, 32.0, -32.0, 0.001};
    const robot_can_keys keys = example_keys();
    int bad = 0;
    const uint64_t span = 1ull << ROBOT_CAN_FV_TRUNC_BITS;
    uint64_t fv = (1798070400000000u & ~(span - 1)) + span - 2000000u; /* 2026-12-24, in microseconds */
    for (int k = 0; k < 3; k++) {
        robot_can_msg m = msg_of(ROBOT_CAN_SYNC, 0, fv += 1999);
        bad |= emit(&keys, &m);
    }
    const uint8_t hb_nodes[] = {1, 2, 3, 4, 5, 6, 7, ROBOT_CAN_MASTER_NODE};
    for (size_t i = 0; i < sizeof hb_nodes; i++) {
        robot_can_msg m = msg_of(ROBOT_CAN_HEARTBEAT, hb_nodes[i], fv += 12345);
        m.nmt = i % 2 ? ROBOT_CAN_NMT_PREOP : ROBOT_CAN_NMT_OPERATIONAL;
        bad |= emit(&keys, &m);
    }
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++)
        for (int k = 0; k < 6; k++) {
            robot_can_msg m = msg_of(ROBOT_CAN_COMMAND, node, fv += 99991);
            m.position = node == ROBOT_CAN_GRIPPER_NODE ? grip_pos[k] : joint_pos[k];
            m.velocity = vel[k];
            m.flags = (uint8_t)(k & 3);
            bad |= emit(&keys, &m);
            m.kind = ROBOT_CAN_STATE;
            m.flags = (uint8_t)(k * 3 & 15);
            bad |= emit(&keys, &m);
        }
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        robot_can_msg m = msg_of(ROBOT_CAN_EMCY, node, fv += 777);
        m.emcy = node % 2 ? ROBOT_CAN_EMCY_HEARTBEAT : ROBOT_CAN_EMCY_NONE;
        bad |= emit(&keys, &m);
    }
    return bad;
}

static int hexval(int c)
{
    return isdigit(c) ? c - '0' : (isxdigit(c) ? tolower(c) - 'a' + 10 : -1);
}

/* Hex bytes (cansend allows a '.' between them) into f; the rest of s. */
static const char *parse_bytes(const char *p, struct canfd_frame *f, unsigned max)
{
    for (; hexval(p[0]) >= 0 && hexval(p[1]) >= 0; p += 2) {
        if (f->len == max)
            return NULL;
        f->data[f->len++] = (uint8_t)(hexval(p[0]) << 4 | hexval(p[1]));
        if (*(p + 2) == '.')
            p++;
    }
    return p;
}

/* "ID#HEX" (classic) or "ID##FHEX" (CAN FD, F the flags nibble), as cansend
 * and candump -L write them: 0 or -1. */
static int parse_compact(const char *s, struct canfd_frame *f)
{
    char *end;
    unsigned long id = strtoul(s, &end, 16);
    if (end == s || *end != '#' || end - s > 8)
        return -1;
    f->can_id = (canid_t)id | (end - s > 3 ? CAN_EFF_FLAG : 0);
    const char *p = end + 1;
    unsigned max = CAN_MAX_DLEN;
    if (*p == '#') {
        if (hexval(p[1]) < 0)
            return -1;
        f->flags = (uint8_t)(hexval(p[1]) | CANFD_FDF);
        max = CANFD_MAX_DLEN;
        p += 2;
    } else if (*p == 'R' || *p == 'r') {
        f->can_id |= CAN_RTR_FLAG;
        return 0;
    }
    p = parse_bytes(p, f, max);
    return p && (*p == '\0' || isspace((unsigned char)*p)) ? 0 : -1;
}

/* "IF  ID  [N]  B0 B1 .." (candump's default format, N up to 64): 0 or -1. */
static int parse_spaced(const char *s, struct canfd_frame *f)
{
    char ifname[32], idtext[16];
    unsigned n;
    int used = 0;
    if (sscanf(s, "%31s %15s [%u]%n", ifname, idtext, &n, &used) != 3 || n > CANFD_MAX_DLEN)
        return -1;
    char *end;
    unsigned long id = strtoul(idtext, &end, 16);
    if (*end != '\0')
        return -1;
    f->can_id = (canid_t)id | (strlen(idtext) > 3 ? CAN_EFF_FLAG : 0);
    f->flags = n > CAN_MAX_DLEN ? CANFD_FDF : 0;
    const char *p = s + used;
    for (unsigned i = 0; i < n; i++) {
        unsigned b;
        int k = 0;
        if (sscanf(p, " %2x%n", &b, &k) != 1)
            return -1;
        f->data[f->len++] = (uint8_t)b;
        p += k;
    }
    return 0;
}

/* One line into f; *time_us: candump -L's timestamp, else 0. */
static int parse_line(const char *line, struct canfd_frame *f, uint64_t *time_us)
{
    memset(f, 0, sizeof *f);
    *time_us = 0;
    while (isspace((unsigned char)*line))
        line++;
    if (*line == '(') { /* candump -l / -L: "(time) IF ID#DATA" */
        *time_us = (uint64_t)(strtod(line + 1, NULL) * 1e6);
        const char *p = strchr(line, ')');
        if (!p || !(p = strchr(p + 2, ' ')))
            return -1;
        return parse_compact(p + 1, f);
    }
    return strchr(line, '#') ? parse_compact(line, f) : parse_spaced(line, f);
}

/* With keys, as a receiver that has accepted nothing yet, started when the
 * capture's first timestamp says (candump -L), else at FV 0; without, the
 * shape alone. */
static int decode(const robot_can_keys *keys)
{
    static robot_can_rx rx;
    robot_can_rx_init(&rx, ROBOT_CAN_SIDE_INJECT, keys, 0);
    char line[512];
    unsigned long frames_n = 0, ok = 0;
    while (fgets(line, sizeof line, stdin)) {
        if (line[strspn(line, " \t\r\n")] == '\0')
            continue;
        struct canfd_frame f;
        uint64_t time_us;
        if (parse_line(line, &f, &time_us) != 0) {
            fprintf(stderr, "hdp-can: not a CAN frame: %s", line);
            return 2;
        }
        if (frames_n == 0 && keys && time_us > ROBOT_CAN_FV_SKEW_US)
            robot_can_rx_init(&rx, ROBOT_CAN_SIDE_INJECT, keys, time_us - ROBOT_CAN_FV_SKEW_US);
        robot_can_msg m;
        robot_can_status s = keys ? robot_can_rx_accept(&rx, &f, &m) : robot_can_decode(&f, &m);
        frames_n++;
        if (s == ROBOT_CAN_OK) {
            ok++;
            printf("ok ");
            print_msg(&m);
            putchar('\n');
        } else {
            printf("refused %s\n", robot_can_status_str(s));
        }
    }
    printf("frames %lu ok %lu refused %lu\n", frames_n, ok, frames_n - ok);
    return 0;
}

static int seal(const robot_can_keys *keys, const char *fv_text, const char *text)
{
    struct canfd_frame f;
    uint8_t payload, len;
    int kind;
    memset(&f, 0, sizeof f);
    if (parse_compact(text, &f) != 0 || (kind = robot_can_layout(f.can_id, &payload, &len)) < 0 ||
        f.len != payload) {
        fprintf(stderr, "hdp-can: %s: not ID#HEX with an id of the protocol and its payload's bytes\n", text);
        return 2;
    }
    f.len = len;
    f.flags = CANFD_FDF;
    const robot_can_key *key = robot_can_key_of(keys, (robot_can_kind)kind, (uint8_t)(f.can_id & 0x7Fu));
    robot_can_seal(&f, key, fv_text ? strtoull(fv_text, NULL, 10) : robot_can_now_us());
    print_frame(&f);
    putchar('\n');
    return 0;
}

/* The CAN key of a key file's principal (the direction follows the frame's id). */
static int key_from_file(const char *path, robot_can_key *out)
{
    robot_auth_key k;
    robot_auth_why why;
    if (robot_auth_key_load(path, &k, &why) != ROBOT_AUTH_E_OK) {
        fprintf(stderr, "hdp-can: %s\n", why.text);
        return -1;
    }
    robot_can_key_derive(k.key, out);
    memset(&k, 0, sizeof k);
    return 0;
}

/* seal (--key FILE | --example) [--fv N] ID#HEX: a key file's principal
 * seals either direction with its one CAN key. */
static int seal_main(int argc, char **argv)
{
    const char *fv = NULL, *key_path = NULL;
    int example = 0, i = 2;
    for (; i + 1 < argc; i++) {
        if (!strcmp(argv[i], "--key"))
            key_path = argv[++i];
        else if (!strcmp(argv[i], "--fv"))
            fv = argv[++i];
        else if (!strcmp(argv[i], "--example"))
            example = 1;
        else
            break;
    }
    robot_can_keys keys = example_keys();
    if (i + 1 != argc || example == !!key_path)
        return -1;
    if (key_path && key_from_file(key_path, &keys.master) != 0)
        return 2;
    if (key_path)
        keys.nodes = keys.master;
    return seal(&keys, fv, argv[i]);
}

static int decode_main(int argc, char **argv)
{
    if (argc == 2)
        return decode(NULL);
    robot_can_keys keys = example_keys();
    char why[240];
    if (argc == 3 && !strcmp(argv[2], "--example"))
        return decode(&keys);
    if (argc == 4 && !strcmp(argv[2], "--keyring")) {
        if (robot_can_keys_load(&keys, NULL, argv[3], 0, why, sizeof why) != ROBOT_CAN_OK) {
            fprintf(stderr, "hdp-can: %s\n", why);
            return 2;
        }
        return decode(&keys);
    }
    return -1;
}

int main(int argc, char **argv)
{
    int rc = -1;
    if (argc >= 3 && strcmp(argv[1], "seal") == 0)
        rc = seal_main(argc, argv);
    else if (argc == 2 && strcmp(argv[1], "frames") == 0)
        rc = frames();
    else if (argc >= 2 && strcmp(argv[1], "decode") == 0)
        rc = decode_main(argc, argv);
    if (rc >= 0)
        return rc;
    fprintf(stderr, "usage: hdp-can frames | hdp-can decode [--keyring FILE | --example] < candump-output\n"
                    "       | hdp-can seal (--key FILE | --example) [--fv N] ID#HEX\n");
    return 2;
}
