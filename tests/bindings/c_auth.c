/* The C side of localhdp.auth's byte-compatibility tests (tests/bindings/test_auth.py).
 *
 *   c_auth seal KEY CHANNEL COUNTER IN OUT   IN sealed by KEY into OUT, with COUNTER
 *                                            (0: robot_auth_seal's own counter)
 *   c_auth open KEYRING CHANNEL FILE...      one line per file, in order, through one
 *                                            verifier: "ok NAME COUNTER HEX" or the verdict */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot/auth.h"

#define MSG_MAX 65536

static size_t read_file(const char *path, uint8_t *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf, 1, cap, f) : 0;
    if (f)
        fclose(f);
    return n;
}

static int seal(const char *key_path, const char *channel, const char *counter, const char *in,
                const char *out)
{
    static uint8_t buf[MSG_MAX + ROBOT_AUTH_TRAILER_BYTES];
    static robot_auth a;
    static robot_auth_keyring none;
    robot_auth_key k;
    robot_auth_why why;
    if (robot_auth_key_load(key_path, &k, &why) != ROBOT_AUTH_E_OK ||
        robot_auth_init(&a, &k, &none) != ROBOT_AUTH_E_OK) {
        fprintf(stderr, "c_auth: %s: cannot seal with it\n", key_path);
        return 1;
    }
    size_t n = read_file(in, buf, MSG_MAX);
    uint64_t c = strtoull(counter, NULL, 10);
    size_t s = c ? robot_auth_seal_counter(&a.self, c, channel, buf, n, sizeof buf)
                 : robot_auth_seal(&a, channel, buf, n, sizeof buf);
    FILE *f = fopen(out, "wb");
    int ok = s && f && fwrite(buf, 1, s, f) == s;
    if (f)
        ok = fclose(f) == 0 && ok;
    return ok ? 0 : 1;
}

static int open_all(const char *ring_path, const char *channel, char **files, int n_files)
{
    static uint8_t buf[MSG_MAX + ROBOT_AUTH_TRAILER_BYTES];
    static robot_auth a;
    robot_auth_why why;
    if (robot_auth_open(&a, NULL, ring_path, &why) != ROBOT_AUTH_E_OK) {
        fprintf(stderr, "c_auth: %s\n", why.text);
        return 1;
    }
    for (int i = 0; i < n_files; i++) {
        size_t n = read_file(files[i], buf, sizeof buf), msg_bytes;
        robot_auth_sender from;
        robot_auth_verdict v = robot_auth_open_msg(&a, channel, robot_auth_channel_rights(channel), buf, n,
                                                   &msg_bytes, &from);
        if (v != ROBOT_AUTH_OK) {
            printf("%s\n", robot_auth_verdict_str(v));
            continue;
        }
        printf("ok %s %llu ", from.name, (unsigned long long)from.counter);
        for (size_t j = 0; j < msg_bytes; j++)
            printf("%02x", buf[j]);
        printf("\n");
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 7 && strcmp(argv[1], "seal") == 0)
        return seal(argv[2], argv[3], argv[4], argv[5], argv[6]);
    if (argc >= 5 && strcmp(argv[1], "open") == 0)
        return open_all(argv[2], argv[3], argv + 4, argc - 4);
    fprintf(stderr, "usage: c_auth seal KEY CHANNEL COUNTER IN OUT | c_auth open KEYRING CHANNEL FILE...\n");
    return 2;
}
