/* Principals, keyrings and the authenticated envelope (robot/auth.h). The
 * cryptography is libsodium's: crypto_auth (HMAC-SHA-512-256),
 * crypto_generichash (BLAKE2b), sodium_memcmp, randombytes. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "robot/auth.h"
#include "robot/bytes.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <sodium.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static const uint8_t MAGIC[4] = {'H', 'D', 'A', '1'};
#define LINE_MAX_BYTES 256

static robot_auth_status fail(robot_auth_why *why, robot_auth_status s, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static robot_auth_status fail(robot_auth_why *why, robot_auth_status s, const char *fmt, ...)
{
    if (why) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(why->text, sizeof why->text, fmt, ap);
        va_end(ap);
    }
    return s;
}

static const char *const RIGHT_NAMES[ROBOT_RIGHT_COUNT] = {
    "ask", "teach", "task", "sim", "look", "result", "objects", "sense", "status", "drive", "feedback", "share"};

int robot_auth_rights_parse(const char *text, uint32_t *rights)
{
    uint32_t r = 0;
    if (strcmp(text, "-") != 0) {
        for (const char *p = text; *p;) {
            size_t len = strcspn(p, ",");
            uint32_t bit = 0;
            for (uint32_t i = 0; i < ROBOT_RIGHT_COUNT; i++)
                if (strlen(RIGHT_NAMES[i]) == len && strncmp(p, RIGHT_NAMES[i], len) == 0)
                    bit = 1u << i;
            if (!bit)
                return -1;
            r |= bit;
            p += len + (p[len] == ',');
        }
    }
    *rights = r;
    return 0;
}

void robot_auth_rights_format(uint32_t rights, char *buf, size_t cap)
{
    size_t at = 0;
    buf[0] = '\0';
    for (uint32_t i = 0; i < ROBOT_RIGHT_COUNT && at < cap; i++)
        if (rights & (1u << i))
            at += (size_t)snprintf(buf + at, cap - at, "%s%s", at ? "," : "", RIGHT_NAMES[i]);
    if (!rights && cap > 1)
        snprintf(buf, cap, "-");
}

/* The channels of the cell and who may publish on them. */
static const struct {
    const char *channel;
    uint32_t rights;
} CHANNELS[] = {
    {"HDP_REQUEST_BOW", ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH},
    {"HDP_REQUEST_CLOUD", ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH},
    {"HDP_STATUS_REQUEST", ROBOT_RIGHT_ASK},
    {"HDP_RESULT", ROBOT_RIGHT_RESULT},
    {"HDP_STATUS", ROBOT_RIGHT_RESULT},
    {"ROBOT_TEACH", ROBOT_RIGHT_TEACH},
    {"ROBOT_TASK", ROBOT_RIGHT_TASK},
    {"ROBOT_SIM_CMD", ROBOT_RIGHT_SIM},
    {"ROBOT_LOOK", ROBOT_RIGHT_LOOK},
    {"ROBOT_OBJECTS", ROBOT_RIGHT_OBJECTS},
    {"ROBOT_FUSION", ROBOT_RIGHT_OBJECTS},
    {"ROBOT_SIM_STATE", ROBOT_RIGHT_SENSE},
    {"ROBOT_SCENE_CLOUD", ROBOT_RIGHT_SENSE},
    {"ROBOT_SCENE_CLOUD_SIDE", ROBOT_RIGHT_SENSE},
    {"ROBOT_TASK_STATUS", ROBOT_RIGHT_STATUS},
    {"HDP_FLEET", ROBOT_RIGHT_SHARE},
    {"HDP_FLEET_SYNC", ROBOT_RIGHT_SHARE},
    {"HDP_FLEET_REQUEST", ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH},
    {"HDP_FLEET_LIST", ROBOT_RIGHT_RESULT},
};

uint32_t robot_auth_channel_rights(const char *channel)
{
    for (size_t i = 0; i < sizeof CHANNELS / sizeof CHANNELS[0]; i++)
        if (strcmp(CHANNELS[i].channel, channel) == 0)
            return CHANNELS[i].rights;
    return 0;
}

const char *robot_auth_verdict_str(robot_auth_verdict v)
{
    static const char *const s[ROBOT_AUTH_VERDICTS] = {
        "ok", "unsigned", "unknown key", "revoked key", "sealed for another channel",
        "not allowed for this operation", "replayed", "tampered with"};
    return (unsigned)v < ROBOT_AUTH_VERDICTS ? s[v] : "unknown verdict";
}

const char *robot_auth_status_str(robot_auth_status s)
{
    static const char *const t[] = {"ok", "I/O error", "file readable by group or others",
                                    "malformed file", "too many principals",
                                    "libsodium failed to start", "argument out of range"};
    return (unsigned)s < sizeof t / sizeof t[0] ? t[s] : "unknown status";
}

/* --- files ------------------------------------------------------------ */

/* Opens path for reading, refusing it when group or others may read it. */
static robot_auth_status open_private(const char *path, FILE **out, robot_auth_why *why)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return fail(why, ROBOT_AUTH_E_IO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || (st.st_mode & 077)) {
        unsigned mode = (unsigned)(st.st_mode & 0777);
        close(fd);
        return fail(why, ROBOT_AUTH_E_MODE,
                    "%s: mode %03o lets group or others read a secret key; chmod 600 it", path,
                    mode);
    }
    if (!(*out = fdopen(fd, "r"))) {
        close(fd);
        return fail(why, ROBOT_AUTH_E_IO, "%s: %s", path, strerror(errno));
    }
    return ROBOT_AUTH_E_OK;
}

static int parse_hex_key(const char *hex, uint8_t key[ROBOT_AUTH_KEY_BYTES])
{
    size_t got = 0;
    return strlen(hex) == 2 * ROBOT_AUTH_KEY_BYTES &&
                   sodium_hex2bin(key, ROBOT_AUTH_KEY_BYTES, hex, strlen(hex), NULL, &got, NULL) == 0 &&
                   got == ROBOT_AUTH_KEY_BYTES
               ? 0
               : -1;
}

static int parse_id(const char *text, uint32_t *id)
{
    char *end;
    errno = 0;
    unsigned long v = strtoul(text, &end, 10);
    if (errno || *end || end == text || v == 0 || v > UINT32_MAX)
        return -1;
    *id = (uint32_t)v;
    return 0;
}

static int valid_name(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n >= ROBOT_AUTH_NAME_MAX)
        return 0;
    for (size_t i = 0; i < n; i++)
        if (!(s[i] == '-' || s[i] == '_' || s[i] == '.' || (s[i] >= '0' && s[i] <= '9') ||
              (s[i] >= 'a' && s[i] <= 'z') || (s[i] >= 'A' && s[i] <= 'Z')))
            return 0;
    return 1;
}

/* One "word value" line of a key file into k; which bit of *have it set. */
static int key_line(char *line, robot_auth_key *k, unsigned *have)
{
    char word[16], value[2 * ROBOT_AUTH_KEY_BYTES + 2];
    if (sscanf(line, "%15s %65s", word, value) != 2)
        return -1;
    if (strcmp(word, "name") == 0 && valid_name(value)) {
        snprintf(k->name, sizeof k->name, "%s", value);
        *have |= 1u;
    } else if (strcmp(word, "id") == 0 && parse_id(value, &k->id) == 0) {
        *have |= 2u;
    } else if (strcmp(word, "key") == 0 && parse_hex_key(value, k->key) == 0) {
        *have |= 4u;
    } else {
        return -1;
    }
    return 0;
}

robot_auth_status robot_auth_key_load(const char *path, robot_auth_key *out, robot_auth_why *why)
{
    FILE *f;
    robot_auth_status s = open_private(path, &f, why);
    if (s != ROBOT_AUTH_E_OK)
        return s;
    robot_auth_key k;
    memset(&k, 0, sizeof k);
    unsigned have = 0, line_no = 0;
    char line[LINE_MAX_BYTES];
    while (fgets(line, sizeof line, f)) {
        line_no++;
        if (line[0] == '#' || line[strspn(line, " \t\r\n")] == '\0')
            continue;
        if (key_line(line, &k, &have) != 0) {
            fclose(f);
            sodium_memzero(&k, sizeof k);
            return fail(why, ROBOT_AUTH_E_FORMAT, "%s:%u: expected name, id (1..2^32-1) or key (64 hex digits)",
                        path, line_no);
        }
    }
    fclose(f);
    if (have != 7u) {
        sodium_memzero(&k, sizeof k);
        return fail(why, ROBOT_AUTH_E_FORMAT, "%s: a key file needs a name, an id and a key", path);
    }
    *out = k;
    sodium_memzero(&k, sizeof k);
    return ROBOT_AUTH_E_OK;
}

/* Writes text to path mode 0600 through path.tmp, renamed when complete. */
static robot_auth_status write_private(const char *path, const char *text, robot_auth_why *why)
{
    char tmp[512];
    if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp", path) >= sizeof tmp)
        return fail(why, ROBOT_AUTH_E_ARG, "%s: path too long", path);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0)
        return fail(why, ROBOT_AUTH_E_IO, "%s: %s", tmp, strerror(errno));
    size_t n = strlen(text);
    int ok = fchmod(fd, 0600) == 0 && write(fd, text, n) == (ssize_t)n && fsync(fd) == 0;
    ok = close(fd) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return fail(why, ROBOT_AUTH_E_IO, "%s: %s", path, strerror(e));
    }
    return ROBOT_AUTH_E_OK;
}

robot_auth_status robot_auth_key_save(const char *path, const robot_auth_key *k,
                                      robot_auth_why *why)
{
    char hex[2 * ROBOT_AUTH_KEY_BYTES + 1], text[LINE_MAX_BYTES];
    sodium_bin2hex(hex, sizeof hex, k->key, sizeof k->key);
    snprintf(text, sizeof text,
             "# libhdp principal key: keep private (mode 0600). docs/security.md\nname %s\nid %" PRIu32
             "\nkey %s\n",
             k->name, k->id, hex);
    robot_auth_status s = write_private(path, text, why);
    sodium_memzero(hex, sizeof hex);
    sodium_memzero(text, sizeof text);
    return s;
}

/* One "name id rights key" line of a keyring into p. */
static int ring_line(const char *line, robot_auth_principal *p)
{
    char name[ROBOT_AUTH_NAME_MAX + 1], id[16], rights[160], key[2 * ROBOT_AUTH_KEY_BYTES + 2];
    if (sscanf(line, "%32s %15s %159s %65s", name, id, rights, key) != 4 || !valid_name(name) ||
        parse_id(id, &p->id) != 0 || parse_hex_key(key, p->key) != 0)
        return -1;
    snprintf(p->name, sizeof p->name, "%s", name);
    p->revoked = strcmp(rights, "revoked") == 0;
    p->rights = 0;
    return p->revoked ? 0 : robot_auth_rights_parse(rights, &p->rights);
}

static int ring_add(robot_auth_keyring *r, const robot_auth_principal *p)
{
    for (uint32_t i = 0; i < r->n; i++)
        if (r->p[i].id == p->id || strcmp(r->p[i].name, p->name) == 0)
            return -1;
    r->p[r->n++] = *p;
    return 0;
}

robot_auth_status robot_auth_keyring_load(const char *path, robot_auth_keyring *out,
                                          robot_auth_why *why)
{
    FILE *f;
    robot_auth_status s = open_private(path, &f, why);
    if (s != ROBOT_AUTH_E_OK)
        return s;
    robot_auth_keyring *r = calloc(1, sizeof *r);
    if (!r) {
        fclose(f);
        return fail(why, ROBOT_AUTH_E_IO, "%s: out of memory", path);
    }
    unsigned line_no = 0;
    char line[LINE_MAX_BYTES];
    s = ROBOT_AUTH_E_OK;
    while (s == ROBOT_AUTH_E_OK && fgets(line, sizeof line, f)) {
        line_no++;
        robot_auth_principal p;
        if (line[0] == '#' || line[strspn(line, " \t\r\n")] == '\0')
            continue;
        if (r->n == ROBOT_AUTH_MAX_PRINCIPALS)
            s = fail(why, ROBOT_AUTH_E_FULL, "%s:%u: more than %u principals", path, line_no,
                     ROBOT_AUTH_MAX_PRINCIPALS);
        else if (ring_line(line, &p) != 0)
            s = fail(why, ROBOT_AUTH_E_FORMAT,
                     "%s:%u: expected \"name id rights key\" (rights: ask,teach,... or revoked)",
                     path, line_no);
        else if (ring_add(r, &p) != 0)
            s = fail(why, ROBOT_AUTH_E_FORMAT, "%s:%u: %s or id %" PRIu32 " listed twice", path,
                     line_no, p.name, p.id);
        sodium_memzero(&p, sizeof p);
    }
    fclose(f);
    if (s == ROBOT_AUTH_E_OK)
        *out = *r;
    sodium_memzero(r, sizeof *r);
    free(r);
    return s;
}

robot_auth_status robot_auth_keyring_save(const char *path, const robot_auth_keyring *r,
                                          robot_auth_why *why)
{
    size_t cap = 256 + (size_t)r->n * LINE_MAX_BYTES, at = 0;
    char *text = malloc(cap);
    if (!text)
        return fail(why, ROBOT_AUTH_E_IO, "%s: out of memory", path);
    at += (size_t)snprintf(text, cap,
                           "# libhdp cell keyring: name id rights key. Keep private (mode 0600); "
                           "docs/security.md\n");
    for (uint32_t i = 0; i < r->n; i++) {
        char hex[2 * ROBOT_AUTH_KEY_BYTES + 1], rights[160];
        sodium_bin2hex(hex, sizeof hex, r->p[i].key, sizeof r->p[i].key);
        if (r->p[i].revoked)
            snprintf(rights, sizeof rights, "revoked");
        else
            robot_auth_rights_format(r->p[i].rights, rights, sizeof rights);
        at += (size_t)snprintf(text + at, cap - at, "%s %" PRIu32 " %s %s\n", r->p[i].name,
                               r->p[i].id, rights, hex);
        sodium_memzero(hex, sizeof hex);
    }
    robot_auth_status s = write_private(path, text, why);
    sodium_memzero(text, cap);
    free(text);
    return s;
}

robot_auth_principal *robot_auth_find_name(robot_auth_keyring *r, const char *name)
{
    for (uint32_t i = 0; i < r->n; i++)
        if (strcmp(r->p[i].name, name) == 0)
            return &r->p[i];
    return NULL;
}

const robot_auth_principal *robot_auth_find_id(const robot_auth_keyring *r, uint32_t id)
{
    for (uint32_t i = 0; i < r->n; i++)
        if (r->p[i].id == id)
            return &r->p[i];
    return NULL;
}

void robot_auth_paths(const char *key_arg, const char *keyring_arg, const char **key_path,
                      char *keyring_path, size_t cap)
{
    const char *key = key_arg && key_arg[0] ? key_arg : getenv("HDP_KEY");
    const char *ring = keyring_arg && keyring_arg[0] ? keyring_arg : getenv("HDP_KEYRING");
    *key_path = key && key[0] ? key : NULL;
    if (ring && ring[0]) {
        snprintf(keyring_path, cap, "%s", ring);
    } else if (*key_path) {
        const char *slash = strrchr(*key_path, '/');
        int dir = slash ? (int)(slash - *key_path) + 1 : 0;
        snprintf(keyring_path, cap, "%.*skeyring", dir, *key_path);
    } else {
        keyring_path[0] = '\0';
    }
}

/* --- the view of a process ------------------------------------------- */

robot_auth_status robot_auth_init(robot_auth *a, const robot_auth_key *self,
                                  const robot_auth_keyring *ring)
{
    if (sodium_init() < 0)
        return ROBOT_AUTH_E_CRYPTO;
    memset(a, 0, sizeof *a);
    if (self)
        a->self = *self;
    a->ring = *ring;
    return ROBOT_AUTH_E_OK;
}

robot_auth_status robot_auth_open(robot_auth *a, const char *key_path, const char *keyring_path,
                                  robot_auth_why *why)
{
    robot_auth_key *k = calloc(1, sizeof *k);
    robot_auth_keyring *r = calloc(1, sizeof *r);
    robot_auth_status s = k && r ? ROBOT_AUTH_E_OK : fail(why, ROBOT_AUTH_E_IO, "out of memory");
    if (s == ROBOT_AUTH_E_OK && key_path)
        s = robot_auth_key_load(key_path, k, why);
    if (s == ROBOT_AUTH_E_OK)
        s = robot_auth_keyring_load(keyring_path, r, why);
    if (s == ROBOT_AUTH_E_OK && (s = robot_auth_init(a, key_path ? k : NULL, r)) != ROBOT_AUTH_E_OK)
        fail(why, s, "sodium_init failed");
    if (k)
        sodium_memzero(k, sizeof *k);
    if (r)
        sodium_memzero(r, sizeof *r);
    free(k);
    free(r);
    return s;
}

void robot_auth_set_keyring(robot_auth *a, const robot_auth_keyring *ring)
{
    robot_auth_fresh old[ROBOT_AUTH_MAX_PRINCIPALS];
    uint32_t old_id[ROBOT_AUTH_MAX_PRINCIPALS], n = a->ring.n;
    for (uint32_t i = 0; i < n; i++) {
        old[i] = a->fresh[i];
        old_id[i] = a->ring.p[i].id;
    }
    a->ring = *ring;
    memset(a->fresh, 0, sizeof a->fresh);
    memset(a->logged, 0, sizeof a->logged);
    for (uint32_t i = 0; i < a->ring.n; i++)
        for (uint32_t j = 0; j < n; j++)
            if (old_id[j] == a->ring.p[i].id)
                a->fresh[i] = old[j];
}

/* --- the envelope ----------------------------------------------------- */

static void channel_id(const char *channel, uint8_t out[8])
{
    crypto_generichash(out, 8, (const uint8_t *)channel, strlen(channel), NULL, 0);
}

/* The tag over u8 len | channel | msg | head (the trailer's first 24 bytes). */
static void tag_of(const uint8_t key[ROBOT_AUTH_KEY_BYTES], const char *channel,
                   const uint8_t *msg, size_t n, const uint8_t *head, uint8_t tag[ROBOT_AUTH_TAG_BYTES])
{
    crypto_auth_hmacsha512256_state st;
    uint8_t len = (uint8_t)strlen(channel);
    crypto_auth_hmacsha512256_init(&st, key, ROBOT_AUTH_KEY_BYTES);
    crypto_auth_hmacsha512256_update(&st, &len, 1);
    crypto_auth_hmacsha512256_update(&st, (const uint8_t *)channel, len);
    crypto_auth_hmacsha512256_update(&st, msg, n);
    crypto_auth_hmacsha512256_update(&st, head, 24);
    crypto_auth_hmacsha512256_final(&st, tag);
    sodium_memzero(&st, sizeof st);
}

size_t robot_auth_seal_counter(const robot_auth_key *k, uint64_t counter, const char *channel,
                               uint8_t *buf, size_t n, size_t cap)
{
    if (!k->id || strlen(channel) >= ROBOT_AUTH_CHANNEL_MAX || cap < ROBOT_AUTH_TRAILER_BYTES ||
        n > cap - ROBOT_AUTH_TRAILER_BYTES)
        return 0;
    uint8_t *t = buf + n;
    memcpy(t, MAGIC, 4);
    robot_put_le(t + 4, k->id, 4);
    robot_put_le(t + 8, counter, 8);
    channel_id(channel, t + 16);
    tag_of(k->key, channel, buf, n, t, t + 24);
    return n + ROBOT_AUTH_TRAILER_BYTES;
}

uint64_t robot_auth_clock_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

/* The next counter: the realtime clock, or one more than the last when the
 * clock has not moved on (or went back). Atomic: threads may seal at once. */
static uint64_t next_counter(robot_auth *a)
{
    uint64_t now = robot_auth_clock_us(), prev = __atomic_load_n(&a->last_counter, __ATOMIC_RELAXED), c;
    do
        c = now > prev ? now : prev + 1;
    while (!__atomic_compare_exchange_n(&a->last_counter, &prev, c, 1, __ATOMIC_RELAXED,
                                        __ATOMIC_RELAXED));
    return c;
}

size_t robot_auth_seal(robot_auth *a, const char *channel, uint8_t *buf, size_t n, size_t cap)
{
    return robot_auth_seal_counter(&a->self, next_counter(a), channel, buf, n, cap);
}

int robot_auth_fresh_take(robot_auth_fresh *f, uint64_t counter)
{
    if (counter <= f->floor)
        return 0;
    uint32_t lo = 0;
    for (uint32_t i = 0; i < f->n_seen; i++) {
        if (f->seen[i] == counter)
            return 0;
        if (f->seen[i] < f->seen[lo])
            lo = i;
    }
    if (f->n_seen < ROBOT_AUTH_WINDOW) {
        f->seen[f->n_seen++] = counter;
    } else if (counter < f->seen[lo]) {
        f->floor = counter; /* older than the whole window: taken, and the window's new floor */
    } else {
        f->floor = f->seen[lo];
        f->seen[lo] = counter;
    }
    return 1;
}

/* 1 when counter would be taken by f (nothing recorded). */
static int fresh_peek(const robot_auth_fresh *f, uint64_t counter)
{
    if (counter <= f->floor)
        return 0;
    for (uint32_t i = 0; i < f->n_seen; i++)
        if (f->seen[i] == counter)
            return 0;
    return 1;
}

static robot_auth_verdict refuse(robot_auth *a, int slot, const char *channel,
                                 robot_auth_verdict v, const char *who)
{
    a->refused[v]++;
    uint32_t at = slot < 0 ? ROBOT_AUTH_MAX_PRINCIPALS : (uint32_t)slot;
    if (!a->logged[at] && a->log) {
        char line[200];
        snprintf(line, sizeof line, "refused a message on %s from %s: %s (further refusals of this sender are counted, not logged)",
                 channel, who, robot_auth_verdict_str(v));
        a->log(a->log_user, line);
        a->logged[at] = 1;
    }
    return v;
}

static int slot_of(const robot_auth *a, uint32_t id)
{
    for (uint32_t i = 0; i < a->ring.n; i++)
        if (a->ring.p[i].id == id)
            return (int)i;
    return -1;
}

static robot_auth_verdict open_unsigned(robot_auth *a, const char *channel, uint32_t need,
                                        size_t bytes, size_t *msg_bytes, robot_auth_sender *from)
{
    if (!(a->open_rights & need))
        return refuse(a, -1, channel, ROBOT_AUTH_UNSIGNED, "an unsigned sender");
    *msg_bytes = bytes;
    *from = (robot_auth_sender){0, a->open_rights, 0, "anyone"};
    a->accepted++;
    return ROBOT_AUTH_OK;
}

/* robot_auth_open_msg, with the freshness window checked and taken when ordered. */
static robot_auth_verdict open_msg(robot_auth *a, const char *channel, uint32_t need,
                                   const uint8_t *data, size_t bytes, size_t *msg_bytes,
                                   robot_auth_sender *from, int ordered)
{
    if (bytes < ROBOT_AUTH_TRAILER_BYTES ||
        memcmp(data + bytes - ROBOT_AUTH_TRAILER_BYTES, MAGIC, 4) != 0)
        return open_unsigned(a, channel, need, bytes, msg_bytes, from);
    const uint8_t *t = data + bytes - ROBOT_AUTH_TRAILER_BYTES;
    int slot = slot_of(a, (uint32_t)robot_get_le(t + 4, 4));
    if (slot < 0)
        return refuse(a, -1, channel, ROBOT_AUTH_UNKNOWN_KEY, "an unknown principal");
    const robot_auth_principal *p = &a->ring.p[slot];
    uint8_t want[8], tag[ROBOT_AUTH_TAG_BYTES];
    uint64_t counter = robot_get_le(t + 8, 8);
    size_t n = bytes - ROBOT_AUTH_TRAILER_BYTES;
    if (p->revoked)
        return refuse(a, slot, channel, ROBOT_AUTH_REVOKED, p->name);
    channel_id(channel, want);
    if (sodium_memcmp(want, t + 16, 8) != 0)
        return refuse(a, slot, channel, ROBOT_AUTH_WRONG_CHANNEL, p->name);
    if (!(p->rights & need))
        return refuse(a, slot, channel, ROBOT_AUTH_FORBIDDEN, p->name);
    if (ordered && !fresh_peek(&a->fresh[slot], counter))
        return refuse(a, slot, channel, ROBOT_AUTH_REPLAYED, p->name);
    tag_of(p->key, channel, data, n, t, tag);
    if (sodium_memcmp(tag, t + 24, ROBOT_AUTH_TAG_BYTES) != 0)
        return refuse(a, slot, channel, ROBOT_AUTH_TAMPERED, p->name);
    if (ordered)
        robot_auth_fresh_take(&a->fresh[slot], counter);
    *msg_bytes = n;
    *from = (robot_auth_sender){p->id, p->rights, counter, p->name};
    a->accepted++;
    return ROBOT_AUTH_OK;
}

robot_auth_verdict robot_auth_open_msg(robot_auth *a, const char *channel, uint32_t need,
                                       const uint8_t *data, size_t bytes, size_t *msg_bytes,
                                       robot_auth_sender *from)
{
    return open_msg(a, channel, need, data, bytes, msg_bytes, from, 1);
}

robot_auth_verdict robot_auth_open_unordered(robot_auth *a, const char *channel, uint32_t need,
                                             const uint8_t *data, size_t bytes, size_t *msg_bytes,
                                             robot_auth_sender *from)
{
    return open_msg(a, channel, need, data, bytes, msg_bytes, from, 0);
}

void robot_auth_refuse(robot_auth *a, const robot_auth_sender *from, robot_auth_verdict v,
                       const char *what)
{
    a->accepted--;
    refuse(a, from->id ? slot_of(a, from->id) : -1, what, v, from->name);
}

uint64_t robot_auth_refused_total(const robot_auth *a)
{
    uint64_t n = 0;
    for (int v = 1; v < ROBOT_AUTH_VERDICTS; v++)
        n += a->refused[v];
    return n;
}

void robot_auth_summary(const robot_auth *a, char *buf, size_t cap)
{
    size_t at = (size_t)snprintf(buf, cap, "accepted %" PRIu64 ", refused %" PRIu64, a->accepted,
                                 robot_auth_refused_total(a));
    for (int v = 1; v < ROBOT_AUTH_VERDICTS && at < cap; v++)
        at += (size_t)snprintf(buf + at, cap - at, "%s%s %" PRIu64, v == 1 ? " (" : ", ",
                               robot_auth_verdict_str((robot_auth_verdict)v), a->refused[v]);
    if (at < cap)
        snprintf(buf + at, cap - at, ")");
}

uint64_t robot_auth_last(const robot_auth *a, uint32_t id)
{
    int slot = slot_of(a, id);
    if (slot < 0)
        return 0;
    const robot_auth_fresh *f = &a->fresh[slot];
    uint64_t m = f->floor;
    for (uint32_t i = 0; i < f->n_seen; i++)
        if (f->seen[i] > m)
            m = f->seen[i];
    return m;
}

void robot_auth_restore_last(robot_auth *a, uint32_t id, uint64_t counter)
{
    int slot = slot_of(a, id);
    if (slot >= 0 && counter > robot_auth_last(a, id)) {
        a->fresh[slot].floor = counter;
        a->fresh[slot].n_seen = 0;
    }
}
