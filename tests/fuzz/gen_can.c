/* Seeds for fuzz_can: one cycle of controller traffic (a command to each
 * node, then a SYNC) encoded with robot_can_encode and sealed with the
 * tests' keys (FVs from 1000 us), a few cycles in a row, and single frames
 * of every kind; each in every mode (the mode byte that starts every input:
 * as is, resealed CRC-8, sealed, both). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_file.h"
#include "robot/can.h"
#include "support/can_keys.h"

static size_t put(struct canfd_frame *out, size_t n, const robot_can_msg *m)
{
    const robot_can_keys keys = test_can_keys();
    if (robot_can_encode(m, robot_can_key_of(&keys, m->kind, m->node), &out[n]) != ROBOT_CAN_OK) {
        fprintf(stderr, "gen_can: encode failed\n");
        exit(1);
    }
    return n + 1;
}

static robot_can_msg msg(robot_can_kind kind, uint8_t node, uint64_t fv, double pos, uint8_t flags)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = kind;
    m.node = node;
    m.fv = fv;
    m.position = pos;
    m.velocity = kind == ROBOT_CAN_COMMAND ? 0.2 : 0;
    m.flags = flags;
    return m;
}

/* A cycle's frames, FVs from *fv on. */
static size_t cycle(struct canfd_frame *out, size_t n, uint64_t *fv)
{
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        robot_can_msg m = msg(ROBOT_CAN_COMMAND, node, (*fv)++, node == 7 ? 0.05 : 0.1 * node,
                              ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET);
        n = put(out, n, &m);
    }
    robot_can_msg sync = msg(ROBOT_CAN_SYNC, 0, (*fv)++, 0, 0);
    return put(out, n, &sync);
}

/* Writes NAME-m<mode> for every mode with n frames. */
static void seed_frames(const char *dir, const char *name, const struct canfd_frame *f, size_t n)
{
    static unsigned char buf[1 + 40 * sizeof(struct canfd_frame)];
    for (unsigned char mode = 0; mode < 4; mode++) {
        char file[64];
        snprintf(file, sizeof file, "%s-m%u", name, mode);
        buf[0] = mode;
        memcpy(buf + 1, f, n * sizeof f[0]);
        seed_write(dir, file, buf, 1 + n * sizeof f[0]);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_can DIR\n");
        return 2;
    }
    static struct canfd_frame f[40];
    seed_frames(argv[1], "empty", f, 0);
    uint64_t fv = 1000;
    size_t n = 0;
    for (int k = 0; k < 4; k++)
        n = cycle(f, n, &fv);
    seed_frames(argv[1], "cycles", f, n);
    n = cycle(f, 0, &fv);
    seed_frames(argv[1], "one-cycle", f, n);
    robot_can_msg others[] = {
        msg(ROBOT_CAN_STATE, 3, 2000, -1.0, ROBOT_CAN_ST_ENABLED),
        msg(ROBOT_CAN_HEARTBEAT, ROBOT_CAN_MASTER_NODE, 2001, 0, 0),
        msg(ROBOT_CAN_EMCY, 2, 2002, 0, 0),
        msg(ROBOT_CAN_COMMAND, 1, 2003, 0.3, ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET),
    };
    others[1].nmt = ROBOT_CAN_NMT_OPERATIONAL;
    others[2].emcy = ROBOT_CAN_EMCY_HEARTBEAT;
    for (size_t i = 0; i < sizeof others / sizeof others[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "kind%d", (int)others[i].kind);
        put(f, 0, &others[i]);
        seed_frames(argv[1], name, f, 1);
    }
    return 0;
}
