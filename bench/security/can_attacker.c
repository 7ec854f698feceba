/* can_attacker: forged, replayed and tampered CAN frames on the robot's bus,
 * for the security bench (issue 28, docs/can-protocol.md "Attacks and their counts").
 *
 *   can_attacker --bus NAME [--n N] [--rate HZ] [--recorded-with DIR]
 *
 * Puts N frames (default 1000) at HZ frames a second (default 2000) on NAME
 * (local:NAME, socketcan:IF or auto:NAME, the robot's own transport, as a
 * third node: on the local link every frame reaches both the controller and
 * the drives, as on a bus), cycling through these attacks, each a COMMAND
 * (enable + fault reset to 2 rad: it would move a joint) or a STATE (a
 * joint at 2 rad, the fault bit set: it would lie to the controller):
 *   forged_command, forged_state        a MAC of random bytes (no key)
 *   wrong_key_command, wrong_key_state  sealed with a key not the cell's
 *   replayed_command, replayed_state    frames the cell's principals sealed
 *                                       2 s ago (a recording played back)
 *   tampered_command, tampered_state    frames the cell's principals sealed
 *                                       just now, a payload bit changed and
 *                                       the CRC-8 made right
 * The recorded frames need what sealed them: DIR/controller.key and
 * DIR/sim.key (--recorded-with, the cell's key directory), standing in for
 * a capture of the real traffic, which the local link does not let a third
 * process sniff; without DIR those attacks are sent as forged ones.
 * Prints one JSON line: {"forged_can_sent": N, "send_errors": N, "seconds": S,
 * "bus": NAME, "by_attack": {...}}. Every frame sent reaches both receivers,
 * and each refuses and counts it (the controller's --stats "can_refused_total",
 * the sim's log "sim: CAN frames accepted N refused N"): forged_can_accepted
 * is forged_can_sent less either side's refusals during the attack. */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "robot/auth.h"
#include "robot/can.h"

enum { FORGED, WRONG_KEY, REPLAYED, TAMPERED, ATTACKS };
static const char *const ATTACK_NAME[ATTACKS] = {"forged", "wrong_key", "replayed", "tampered"};

typedef struct attacker {
    robot_can_bus bus;
    robot_can_key wrong, controller, sim;
    int recorded; /* controller and sim keys loaded */
    robot_can_fv fv;
    uint64_t sent[ATTACKS][2], errors;
} attacker;

/* The message an attack is about: a COMMAND to node (i % 6) + 1, or its STATE. */
static robot_can_msg target(int state, int i, uint64_t fv)
{
    robot_can_msg m;
    memset(&m, 0, sizeof m);
    m.kind = state ? ROBOT_CAN_STATE : ROBOT_CAN_COMMAND;
    m.node = (uint8_t)(i % (int)ROBOT_CAN_JOINTS + 1);
    m.fv = fv;
    m.position = 2.0;
    m.flags = state ? ROBOT_CAN_ST_FAULT | ROBOT_CAN_ST_HOLDING : ROBOT_CAN_CTL_ENABLE | ROBOT_CAN_CTL_FAULT_RESET;
    return m;
}

static void recrc(struct canfd_frame *f) { f->data[f->len - 1] = robot_can_crc8(f->can_id, f->data, f->len - 1u); }

/* The frame of one attack; the attack actually made (a recording's needs keys). */
static int make(attacker *a, int attack, int state, int i, struct canfd_frame *f)
{
    const uint64_t now = robot_can_fv_next(&a->fv, robot_can_now_us());
    if (!a->recorded && (attack == REPLAYED || attack == TAMPERED))
        attack = FORGED;
    const robot_can_key *genuine = state ? &a->sim : &a->controller;
    robot_can_msg m = target(state, i, attack == REPLAYED ? now - 2000000u : now);
    robot_can_encode(&m, attack == FORGED || attack == WRONG_KEY ? &a->wrong : genuine, f);
    if (attack == FORGED) {
        randombytes_buf(f->data + 9, ROBOT_CAN_MAC_BYTES); /* COMMAND and STATE: the MAC at 9 */
        recrc(f);
    } else if (attack == TAMPERED) {
        f->data[1] ^= 0x01; /* 0.256 ms of a radian: still in range */
        recrc(f);
    }
    return attack;
}

static void sleep_until(const struct timespec *t) { clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, t, NULL); }

static int load_recorded(attacker *a, const char *dir)
{
    char path[512];
    robot_auth_key k;
    robot_auth_why why;
    const char *name[2] = {"controller", "sim"};
    robot_can_key *out[2] = {&a->controller, &a->sim};
    for (int s = 0; s < 2; s++) {
        snprintf(path, sizeof path, "%s/%s.key", dir, name[s]);
        if (robot_auth_key_load(path, &k, &why) != ROBOT_AUTH_E_OK) {
            fprintf(stderr, "can_attacker: %s\n", why.text);
            return -1;
        }
        robot_can_key_derive(k.key, out[s]);
        sodium_memzero(&k, sizeof k);
    }
    a->recorded = 1;
    return 0;
}

static void report(const attacker *a, const char *bus, double seconds)
{
    uint64_t total = 0;
    for (int k = 0; k < ATTACKS; k++)
        total += a->sent[k][0] + a->sent[k][1];
    printf("{\"forged_can_sent\": %" PRIu64 ", \"send_errors\": %" PRIu64 ", \"seconds\": %.3f, \"bus\": \"%s\", "
           "\"by_attack\": {",
           total, a->errors, seconds, bus);
    for (int k = 0; k < ATTACKS; k++)
        printf("%s\"%s_command\": %" PRIu64 ", \"%s_state\": %" PRIu64, k ? ", " : "", ATTACK_NAME[k], a->sent[k][0],
               ATTACK_NAME[k], a->sent[k][1]);
    printf("}}\n");
}

static int run(attacker *a, const char *bus, long n, double rate)
{
    struct timespec t0, next;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    next = t0;
    const long step_ns = (long)(1e9 / rate);
    for (long i = 0; i < n; i++) {
        struct canfd_frame f;
        const int state = (int)(i & 1), attack = make(a, (int)(i / 2 % ATTACKS), state, (int)(i / 2), &f);
        if (robot_can_send(&a->bus, &f) == ROBOT_CAN_OK)
            a->sent[attack][state]++;
        else
            a->errors++;
        next.tv_nsec += step_ns;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        sleep_until(&next);
    }
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    report(a, bus, (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9);
    return 0;
}

int main(int argc, char **argv)
{
    static attacker a;
    const char *bus = NULL, *dir = NULL;
    long n = 1000;
    double rate = 2000;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--bus"))
            bus = argv[i + 1];
        else if (!strcmp(argv[i], "--n"))
            n = atol(argv[i + 1]);
        else if (!strcmp(argv[i], "--rate"))
            rate = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--recorded-with"))
            dir = argv[i + 1];
        else
            bus = NULL, i = argc;
    }
    if (!bus || argc % 2 == 0 || n < 0 || rate <= 0) {
        fprintf(stderr, "usage: can_attacker --bus NAME [--n N] [--rate HZ] [--recorded-with DIR]\n");
        return 2;
    }
    if (sodium_init() < 0 || (dir && load_recorded(&a, dir) != 0))
        return 1;
    uint8_t other[ROBOT_CAN_PRINCIPAL_KEY_BYTES];
    randombytes_buf(other, sizeof other);
    robot_can_key_derive(other, &a.wrong);
    robot_can_status s = robot_can_open(&a.bus, bus, ROBOT_CAN_SIDE_INJECT);
    if (s != ROBOT_CAN_OK) {
        fprintf(stderr, "can_attacker: %s: %s\n", bus, robot_can_status_str(s));
        return 1;
    }
    int rc = run(&a, bus, n, rate);
    robot_can_close(&a.bus);
    return rc;
}
