/* Seeds for fuzz_auth: records (see fuzz_auth.c) of messages sealed by the
 * target's principals on its channels, a replay, one for another channel,
 * an unsigned one, and resealed ones. */
#include <stdio.h>
#include <string.h>

#include <sodium.h>

#include "fuzz_auth.h"
#include "fuzz_file.h"

static size_t record(uint8_t *out, size_t at, uint8_t mode, uint8_t channel, const uint8_t *b, size_t n)
{
    out[at] = mode;
    out[at + 1] = channel;
    out[at + 2] = (uint8_t)n;
    out[at + 3] = (uint8_t)(n >> 8);
    memcpy(out + at + 4, b, n);
    return at + 4 + n;
}

/* A 40-byte message sealed by principal id on channel c with counter. */
static size_t sealed(uint8_t *b, uint32_t id, unsigned c, uint64_t counter)
{
    robot_auth_key k;
    fuzz_auth_key(&k, id);
    for (int i = 0; i < 40; i++)
        b[i] = (uint8_t)(i * 3);
    return robot_auth_seal_counter(&k, counter, FUZZ_AUTH_CHANNELS[c], b, 40, 40 + ROBOT_AUTH_TRAILER_BYTES);
}

int main(int argc, char **argv)
{
    if (argc != 2 || sodium_init() < 0) {
        fprintf(stderr, "usage: gen_auth DIR\n");
        return 2;
    }
    static uint8_t out[4096], m[128];
    size_t at = 0, n = sealed(m, 5, 1, 100);
    at = record(out, at, 0, 1, m, n);
    at = record(out, at, 0, 1, m, n); /* replayed */
    at = record(out, at, 0, 3, m, n); /* another channel */
    n = sealed(m, 1, 2, 7);
    at = record(out, at, 0, 2, m, n);
    seed_write(argv[1], "sealed", out, at);
    memset(m, 9, 64);
    at = record(out, 0, 2, 0, m, 64); /* unsigned, opened to anyone */
    at = record(out, at, 1, 0, m, 64); /* resealed */
    at = record(out, at, 1, 1, m, 64);
    seed_write(argv[1], "resealed", out, at);
    return 0;
}
