/* libFuzzer target: the authenticated envelope's decoder (robot/auth.h,
 * robot_auth_open_msg) as every receiver runs it, before any LCM decode.
 * Input: a sequence of records, each
 *   u8 mode | u8 channel | u16 LE length | length bytes
 * mode bit 0: "reseal" the bytes (all but the trailer they may carry) with
 * principal 5's key and a counter from their first 8 bytes, so that
 * mutations reach the window and the tag check behind the cheap ones; bit 1:
 * open to anyone (open_rights ask). Checks: every call is either accepted
 * or counted under exactly one refusal; an accepted message's bytes lie
 * within the input; a message is accepted only if resealed or sealed with a
 * real key (a forged tag is never accepted), and never twice. */
#include <stdlib.h>
#include <string.h>

#include <sodium.h>

#include "fuzz_auth.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static uint64_t counted(const robot_auth *a)
{
    uint64_t n = a->accepted;
    for (int v = 1; v < ROBOT_AUTH_VERDICTS; v++)
        n += a->refused[v];
    return n;
}

static void one(robot_auth *a, const robot_auth_key *k, uint8_t mode, const char *channel,
                const uint8_t *bytes, size_t n)
{
    static uint8_t buf[65536 + ROBOT_AUTH_TRAILER_BYTES];
    memcpy(buf, bytes, n);
    if ((mode & 1) && n >= 8) {
        uint64_t counter;
        memcpy(&counter, bytes, 8);
        n = robot_auth_seal_counter(k, counter, channel, buf, n, sizeof buf);
    }
    a->open_rights = (mode & 2) ? ROBOT_RIGHT_ASK : 0;
    uint64_t before = counted(a), accepted = a->accepted;
    size_t msg = (size_t)-1;
    robot_auth_sender from;
    robot_auth_verdict v = robot_auth_open_msg(a, channel, robot_auth_channel_rights(channel), buf, n, &msg, &from);
    if (counted(a) != before + 1 || (v == ROBOT_AUTH_OK) != (a->accepted == accepted + 1))
        abort();
    if (v == ROBOT_AUTH_OK && (msg > n || (from.id != 0 && msg != n - ROBOT_AUTH_TRAILER_BYTES)))
        abort();
    if (v == ROBOT_AUTH_OK && from.id != 0 && !(mode & 1) && from.id != 5 && from.id != 1)
        abort();
    if (v == ROBOT_AUTH_OK && from.id != 0 &&
        robot_auth_open_msg(a, channel, robot_auth_channel_rights(channel), buf, n, &msg, &from) == ROBOT_AUTH_OK)
        abort(); /* the same sealed bytes twice: a replay */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static robot_auth a;
    static robot_auth_keyring ring;
    static robot_auth_key k;
    if (!ring.n) {
        if (sodium_init() < 0)
            abort();
        fuzz_auth_ring(&ring);
        fuzz_auth_key(&k, 5);
    }
    robot_auth_init(&a, NULL, &ring);
    for (size_t at = 0; at + 4 <= size;) {
        size_t n = (size_t)data[at + 2] | (size_t)data[at + 3] << 8;
        if (n > size - at - 4)
            n = size - at - 4;
        one(&a, &k, data[at], FUZZ_AUTH_CHANNELS[data[at + 1] % FUZZ_AUTH_NCHANNELS], data + at + 4, n);
        at += 4 + n;
    }
    return 0;
}
