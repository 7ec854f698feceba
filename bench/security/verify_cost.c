/* verify_cost: what one verification costs a receiver (thread CPU time), by
 * verdict, on the largest request the recognizer takes by bag of words
 * (hdpmsg_request_bow_t, 12 kB) and on a small one (64 bytes). Prints JSON:
 *   verify_us_{ok,wrong_key,unsigned,forbidden,replayed}_{12k,64}
 * medians of 7 rounds of 2000 verifications. */
#define _GNU_SOURCE
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "robot/auth.h"

#define ROUNDS 7
#define PER_ROUND 2000

static double cpu_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

enum { OK, WRONG_KEY, UNSIGNED, FORBIDDEN, REPLAYED, CASES };
static const char *const NAMES[CASES] = {"ok", "wrong_key", "unsigned", "forbidden", "replayed"};

/* Median microseconds of one verification of case k on an n-byte message. */
static double cost(int k, size_t n)
{
    static uint8_t buf[16384 + ROBOT_AUTH_TRAILER_BYTES];
    static robot_auth a;
    robot_auth_key good = {"teacher", 5, {0}}, bad = good, other = {"sim", 4, {0}};
    robot_auth_keyring ring = {.n = 2};
    crypto_auth_keygen(good.key);
    crypto_auth_keygen(bad.key);
    crypto_auth_keygen(other.key);
    ring.p[0] = (robot_auth_principal){"teacher", 5, ROBOT_RIGHT_TEACH, 0, {0}};
    ring.p[1] = (robot_auth_principal){"sim", 4, ROBOT_RIGHT_SENSE, 0, {0}};
    memcpy(ring.p[0].key, good.key, 32);
    memcpy(ring.p[1].key, other.key, 32);
    robot_auth_init(&a, NULL, &ring);
    double med[ROUNDS];
    uint64_t counter = 1;
    for (int r = 0; r < ROUNDS; r++) {
        double spent = 0;
        for (int i = 0; i < PER_ROUND; i++) {
            memset(buf, i, n);
            const robot_auth_key *k_ = k == WRONG_KEY ? &bad : k == FORBIDDEN ? &other : &good;
            size_t m = k == UNSIGNED ? n
                                     : robot_auth_seal_counter(k_, k == REPLAYED ? 1 : counter++, "ROBOT_TASK",
                                                               buf, n, sizeof buf);
            size_t out;
            robot_auth_sender from;
            double t0 = cpu_us();
            robot_auth_open_msg(&a, "ROBOT_TASK", ROBOT_RIGHT_TEACH, buf, m, &out, &from);
            spent += cpu_us() - t0;
        }
        med[r] = spent / PER_ROUND;
    }
    qsort(med, ROUNDS, sizeof med[0], cmp);
    return med[ROUNDS / 2];
}

int main(void)
{
    if (sodium_init() < 0)
        return 1;
    printf("{");
    const size_t sizes[2] = {12336, 64};
    const char *tags[2] = {"12k", "64"};
    for (int s = 0; s < 2; s++)
        for (int k = 0; k < CASES; k++)
            printf("%s\"verify_us_%s_%s\": %.3f", s || k ? ", " : "", NAMES[k], tags[s], cost(k, sizes[s]));
    printf("}\n");
    return 0;
}
