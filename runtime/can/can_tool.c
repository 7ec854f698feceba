/* hdp-can: the project's codec at the command line, for the standard CAN tools.
 *   hdp-can frames    prints example frames of every kind and node, made by the
 *                     codec: "ID#HEXDATA<TAB>kind node seq position velocity
 *                     flags nmt emcy" (positions in rad or m, velocities in
 *                     rad/s or m/s), for the DBC test (runtime/can/ur5e.dbc)
 *   hdp-can decode    reads frames, one a line, in candump's formats
 *                     ("  vcan0  181   [8]  01 02 ..", "(1.5) vcan0 181#0102..")
 *                     or cansend's ("181#0102.."), and prints for each
 *                     "ok <kind> <node> <seq> <position> <velocity> <flags>
 *                     <nmt> <emcy>" or "refused <reason>"; then a summary line
 *                     "frames N ok N refused N". Exit status 0, or 2 on a line
 *                     that is no frame at all.
 *   hdp-can seal ID#HEX  prints the frame with its CRC-8 appended, for cansend:
 *                     `cansend vcan0 $(hdp-can seal 202#40420F00000003)`. */
#include "robot/can.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const kind_name[ROBOT_CAN_KINDS] = {"sync", "command", "state", "heartbeat", "emcy"};

static void print_msg(const robot_can_msg *m)
{
    printf("%s %u %u %.6f %.3f %u %u %u", kind_name[m->kind], m->node, m->seq, m->position,
           m->velocity, m->flags, m->nmt, m->emcy);
}

static void print_frame(const struct can_frame *f)
{
    printf("%03X#", f->can_id);
    for (int i = 0; i < f->len; i++)
        printf("%02X", f->data[i]);
}

static int emit(const robot_can_msg *m)
{
    struct can_frame f;
    robot_can_status s = robot_can_encode(m, &f);
    if (s != ROBOT_CAN_OK) {
        fprintf(stderr, "hdp-can: encode %s node %u: %s\n", kind_name[m->kind], m->node,
                robot_can_status_str(s));
        return 1;
    }
    print_frame(&f);
    putchar('\t');
    print_msg(m);
    putchar('\n');
    return 0;
}

/* Positions and velocities at both ends of their ranges and in between. */
static int frames(void)
{
    static const double joint_pos[] = {0.0, 1.234567, -2.5, 7.0, -7.0, 0.000001};
    static const double grip_pos[] = {0.0, 0.08, 0.2, 0.034567, 0.000001, 0.15};
    static const double vel[] = {0.0, -0.5, 3.2, 32.0, -32.0, 0.001};
    int bad = 0;
    robot_can_msg m;
    for (int seq = 0; seq < 256; seq += 85) {
        memset(&m, 0, sizeof m);
        m.kind = ROBOT_CAN_SYNC;
        m.seq = (uint8_t)seq;
        bad |= emit(&m);
    }
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++)
        for (int k = 0; k < 6; k++) {
            memset(&m, 0, sizeof m);
            m.node = node;
            m.seq = (uint8_t)(node * 37 + k * 51);
            m.position = node == ROBOT_CAN_GRIPPER_NODE ? grip_pos[k] : joint_pos[k];
            m.velocity = vel[k];
            m.kind = ROBOT_CAN_COMMAND;
            m.flags = (uint8_t)(k & 3);
            bad |= emit(&m);
            m.kind = ROBOT_CAN_STATE;
            m.flags = (uint8_t)(k * 3 & 15);
            bad |= emit(&m);
        }
    const uint8_t hb_nodes[] = {1, 2, 3, 4, 5, 6, 7, ROBOT_CAN_MASTER_NODE};
    for (size_t i = 0; i < sizeof hb_nodes; i++) {
        memset(&m, 0, sizeof m);
        m.kind = ROBOT_CAN_HEARTBEAT;
        m.node = hb_nodes[i];
        m.nmt = i % 2 ? ROBOT_CAN_NMT_PREOP : ROBOT_CAN_NMT_OPERATIONAL;
        bad |= emit(&m);
    }
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        memset(&m, 0, sizeof m);
        m.kind = ROBOT_CAN_EMCY;
        m.node = node;
        m.seq = (uint8_t)(255 - node);
        m.emcy = node % 2 ? ROBOT_CAN_EMCY_HEARTBEAT : ROBOT_CAN_EMCY_NONE;
        bad |= emit(&m);
    }
    return bad;
}

static int hexval(int c)
{
    return isdigit(c) ? c - '0' : (isxdigit(c) ? tolower(c) - 'a' + 10 : -1);
}

/* "ID#HEX" (cansend, candump -L): 0 or -1. */
static int parse_compact(const char *s, struct can_frame *f)
{
    char *end;
    unsigned long id = strtoul(s, &end, 16);
    if (end == s || *end != '#' || end - s > 8)
        return -1;
    f->can_id = (canid_t)id | (end - s > 3 ? CAN_EFF_FLAG : 0);
    const char *p = end + 1;
    if (*p == 'R' || *p == 'r') {
        f->can_id |= CAN_RTR_FLAG;
        return 0;
    }
    for (; hexval(p[0]) >= 0 && hexval(p[1]) >= 0; p += 2) {
        if (f->len == CAN_MAX_DLEN)
            return -1;
        f->data[f->len++] = (uint8_t)(hexval(p[0]) << 4 | hexval(p[1]));
        if (*(p + 2) == '.')
            p++;
    }
    return *p == '\0' || isspace((unsigned char)*p) ? 0 : -1;
}

/* "IF  ID   [N]  B0 B1 .." (candump's default format): 0 or -1. */
static int parse_spaced(const char *s, struct can_frame *f)
{
    char ifname[32], idtext[16];
    unsigned n;
    int used = 0;
    if (sscanf(s, "%31s %15s [%u]%n", ifname, idtext, &n, &used) != 3 || n > CAN_MAX_DLEN)
        return -1;
    char *end;
    unsigned long id = strtoul(idtext, &end, 16);
    if (*end != '\0')
        return -1;
    f->can_id = (canid_t)id | (strlen(idtext) > 3 ? CAN_EFF_FLAG : 0);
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

static int parse_line(const char *line, struct can_frame *f)
{
    memset(f, 0, sizeof *f);
    while (isspace((unsigned char)*line))
        line++;
    if (*line == '(') { /* candump -l / -L: "(time) IF ID#DATA" */
        const char *p = strchr(line, ')');
        if (!p || !(p = strchr(p + 2, ' ')))
            return -1;
        return parse_compact(p + 1, f);
    }
    return strchr(line, '#') ? parse_compact(line, f) : parse_spaced(line, f);
}

static int decode(void)
{
    char line[512];
    unsigned long frames_n = 0, ok = 0;
    while (fgets(line, sizeof line, stdin)) {
        if (line[strspn(line, " \t\r\n")] == '\0')
            continue;
        struct can_frame f;
        if (parse_line(line, &f) != 0) {
            fprintf(stderr, "hdp-can: not a CAN frame: %s", line);
            return 2;
        }
        robot_can_msg m;
        robot_can_status s = robot_can_decode(&f, &m);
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

static int seal(const char *text)
{
    struct can_frame f;
    if (parse_compact(text, &f) != 0 || f.len >= CAN_MAX_DLEN || f.can_id & ~CAN_SFF_MASK) {
        fprintf(stderr, "hdp-can: %s: not ID#HEX with an 11-bit id and at most 7 bytes\n", text);
        return 2;
    }
    f.data[f.len] = robot_can_crc8(f.can_id, f.data, f.len);
    f.len++;
    print_frame(&f);
    putchar('\n');
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "seal") == 0)
        return seal(argv[2]);
    if (argc == 2 && strcmp(argv[1], "frames") == 0)
        return frames();
    if (argc == 2 && strcmp(argv[1], "decode") == 0)
        return decode();
    fprintf(stderr, "usage: hdp-can frames | hdp-can decode < candump-output | hdp-can seal ID#HEX\n");
    return 2;
}
