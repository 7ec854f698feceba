/* Seeds for fuzz_can: one cycle of controller traffic (a command to each
 * node, then a SYNC) encoded with robot_can_encode, a few cycles in a row,
 * and single frames of every kind; each once as is and once in reseal
 * mode (the mode byte that starts every input). */
#include <stdio.h>
#include <string.h>

#include "fuzz_file.h"
#include "robot/can.h"

static size_t put(struct can_frame *out, size_t n, const robot_can_msg *m)
{
    if (robot_can_encode(m, &out[n]) != ROBOT_CAN_OK) {
        fprintf(stderr, "gen_can: encode failed\n");
        exit(1);
    }
    return n + 1;
}

static size_t cycle(struct can_frame *out, size_t n, uint8_t seq)
{
    for (uint8_t node = 1; node <= ROBOT_CAN_NODES; node++) {
        robot_can_msg m = {ROBOT_CAN_COMMAND, node, seq, node == 7 ? 0.05 : 0.1 * node, 0.2, ROBOT_CAN_CTL_ENABLE, 0, 0};
        n = put(out, n, &m);
    }
    robot_can_msg sync = {ROBOT_CAN_SYNC, 0, seq, 0, 0, 0, 0, 0};
    return put(out, n, &sync);
}

/* Writes NAME (mode 0) and NAME-resealed (mode 1) with n frames. */
static void seed_frames(const char *dir, const char *name, const struct can_frame *f, size_t n)
{
    static unsigned char buf[1 + 64 * sizeof(struct can_frame)];
    for (unsigned char mode = 0; mode < 2; mode++) {
        char file[64];
        snprintf(file, sizeof file, "%s%s", name, mode ? "-resealed" : "");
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
    struct can_frame f[64];
    memset(f, 0, sizeof f);
    seed_frames(argv[1], "empty", f, 0);
    size_t n = 0;
    for (uint8_t seq = 1; seq <= 4; seq++)
        n = cycle(f, n, seq);
    seed_frames(argv[1], "cycles", f, n);
    n = cycle(f, 0, 1);
    seed_frames(argv[1], "one-cycle", f, n);
    robot_can_msg others[] = {
        {ROBOT_CAN_STATE, 3, 9, -1.0, 0.5, ROBOT_CAN_ST_ENABLED, 0, 0},
        {ROBOT_CAN_HEARTBEAT, ROBOT_CAN_MASTER_NODE, 0, 0, 0, 0, ROBOT_CAN_NMT_OPERATIONAL, 0},
        {ROBOT_CAN_EMCY, 2, 1, 0, 0, 0, 0, ROBOT_CAN_EMCY_HEARTBEAT},
        {ROBOT_CAN_COMMAND, 1, 1, 0.3, 0, ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET, 0, 0},
    };
    for (size_t i = 0; i < sizeof others / sizeof others[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "kind%d", (int)others[i].kind);
        put(f, 0, &others[i]);
        seed_frames(argv[1], name, f, 1);
    }
    return 0;
}
