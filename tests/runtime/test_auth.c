/* The authenticated envelope (robot/auth.h): one test per refusal reason,
 * each of which fails if that check is taken out, and the key files'
 * rules. No network: messages are sealed and opened in this process. */
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "hdpmsg_robot_object_list_t.h"
#include "robot/auth.h"
#include "robot/auth_lcm.h"

#define CH "ROBOT_TASK" /* needs ROBOT_RIGHT_TASK */

static robot_auth_key teacher, scene;
static robot_auth_keyring ring;

static void make_key(robot_auth_key *k, const char *name, uint32_t id)
{
    memset(k, 0, sizeof *k);
    snprintf(k->name, sizeof k->name, "%s", name);
    k->id = id;
    crypto_auth_keygen(k->key);
}

static void add(robot_auth_keyring *r, const robot_auth_key *k, uint32_t rights)
{
    robot_auth_principal *p = &r->p[r->n++];
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", k->name);
    p->id = k->id;
    p->rights = rights;
    memcpy(p->key, k->key, sizeof p->key);
}

static void setup(void)
{
    make_key(&teacher, "teacher", 5);
    make_key(&scene, "scene", 2);
    memset(&ring, 0, sizeof ring);
    add(&ring, &teacher, ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH | ROBOT_RIGHT_TASK);
    add(&ring, &scene, ROBOT_RIGHT_ASK | ROBOT_RIGHT_OBJECTS);
}

/* A message of n bytes sealed by k with counter c on channel ch. */
static size_t sealed(uint8_t *buf, size_t n, const robot_auth_key *k, uint64_t c, const char *ch)
{
    for (size_t i = 0; i < n; i++)
        buf[i] = (uint8_t)(i * 7 + 1);
    return robot_auth_seal_counter(k, c, ch, buf, n, n + ROBOT_AUTH_TRAILER_BYTES);
}

static robot_auth_verdict open_on(robot_auth *a, const char *ch, const uint8_t *buf, size_t n)
{
    size_t msg;
    robot_auth_sender from;
    return robot_auth_open_msg(a, ch, robot_auth_channel_rights(ch), buf, n, &msg, &from);
}

static void a_sealed_message_opens_with_its_sender_and_bytes(void)
{
    robot_auth a;
    uint8_t buf[100 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    size_t n = sealed(buf, 100, &teacher, 1000, CH), msg = 0;
    robot_auth_sender from;
    CHECK(n == 100 + ROBOT_AUTH_TRAILER_BYTES);
    CHECK(robot_auth_open_msg(&a, CH, ROBOT_RIGHT_TASK, buf, n, &msg, &from) == ROBOT_AUTH_OK);
    CHECK(msg == 100 && from.id == 5 && from.counter == 1000 && strcmp(from.name, "teacher") == 0);
    CHECK(a.accepted == 1 && robot_auth_last(&a, 5) == 1000);
}

static void unsigned_is_refused_unless_opened_to_anyone(void)
{
    robot_auth a;
    uint8_t buf[100];
    memset(buf, 3, sizeof buf);
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, "HDP_REQUEST_BOW", buf, sizeof buf) == ROBOT_AUTH_UNSIGNED);
    CHECK(open_on(&a, "HDP_REQUEST_BOW", buf, 10) == ROBOT_AUTH_UNSIGNED); /* shorter than a trailer */
    CHECK(a.refused[ROBOT_AUTH_UNSIGNED] == 2 && a.accepted == 0);
    a.open_rights = ROBOT_RIGHT_ASK;
    size_t msg;
    robot_auth_sender from;
    CHECK(robot_auth_open_msg(&a, "HDP_REQUEST_BOW", ROBOT_RIGHT_ASK | ROBOT_RIGHT_TEACH, buf,
                              sizeof buf, &msg, &from) == ROBOT_AUTH_OK);
    CHECK(from.id == 0 && from.rights == ROBOT_RIGHT_ASK && msg == sizeof buf);
    CHECK(open_on(&a, CH, buf, sizeof buf) == ROBOT_AUTH_UNSIGNED); /* tasks stay closed */
}

static void an_unknown_key_is_refused(void)
{
    robot_auth a;
    robot_auth_key stranger;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    make_key(&stranger, "stranger", 99);
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &stranger, 1, CH)) == ROBOT_AUTH_UNKNOWN_KEY);
    CHECK(a.refused[ROBOT_AUTH_UNKNOWN_KEY] == 1);
}

static void a_wrong_key_under_a_known_id_is_tampered(void)
{
    robot_auth a;
    robot_auth_key forger = teacher;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    crypto_auth_keygen(forger.key);
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &forger, 1, CH)) == ROBOT_AUTH_TAMPERED);
    CHECK(robot_auth_last(&a, 5) == 0); /* a refusal records no counter */
}

static void a_revoked_principal_is_refused(void)
{
    robot_auth a;
    robot_auth_keyring r = ring;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    r.p[0].revoked = 1;
    CHECK(robot_auth_init(&a, NULL, &r) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 1, CH)) == ROBOT_AUTH_REVOKED);
}

static void a_message_sealed_for_another_channel_is_refused(void)
{
    robot_auth a;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    size_t n = sealed(buf, 64, &teacher, 1, "ROBOT_TEACH");
    CHECK(open_on(&a, CH, buf, n) == ROBOT_AUTH_WRONG_CHANNEL);
    CHECK(open_on(&a, "ROBOT_TEACH", buf, n) == ROBOT_AUTH_OK);
}

static void every_flipped_byte_is_tampered(void)
{
    robot_auth a;
    uint8_t buf[40 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    size_t n = sealed(buf, 40, &teacher, 7, CH);
    for (size_t i = 0; i < n; i++) {
        if (i >= 40 && i < 40 + 24)
            continue; /* magic, id, counter, channel: refused for their own reasons below */
        buf[i] ^= 0x10;
        robot_auth_verdict v = open_on(&a, CH, buf, n);
        buf[i] ^= 0x10;
        CHECK_MSG(v == ROBOT_AUTH_TAMPERED, "byte %zu flipped: %s", i, robot_auth_verdict_str(v));
    }
    buf[40 + 8] ^= 1; /* the counter: still covered by the tag */
    CHECK(open_on(&a, CH, buf, n) == ROBOT_AUTH_TAMPERED);
    buf[40 + 8] ^= 1;
    CHECK(open_on(&a, CH, buf, n - 1) != ROBOT_AUTH_OK); /* cut short */
    CHECK(open_on(&a, CH, buf, n) == ROBOT_AUTH_OK);
}

static void a_replay_is_refused_and_crossed_messages_are_not(void)
{
    robot_auth a;
    uint8_t m1[64 + ROBOT_AUTH_TRAILER_BYTES], m2[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    size_t n1 = sealed(m1, 64, &teacher, 100, CH), n2 = sealed(m2, 64, &teacher, 101, CH);
    CHECK(open_on(&a, CH, m2, n2) == ROBOT_AUTH_OK);
    CHECK(open_on(&a, CH, m1, n1) == ROBOT_AUTH_OK); /* overtaken in flight: still fresh */
    CHECK(open_on(&a, CH, m1, n1) == ROBOT_AUTH_REPLAYED);
    CHECK(open_on(&a, CH, m2, n2) == ROBOT_AUTH_REPLAYED);
    CHECK(a.refused[ROBOT_AUTH_REPLAYED] == 2);
}

static void the_window_never_takes_a_counter_twice(void)
{
    robot_auth_fresh f;
    uint64_t taken[4 * ROBOT_AUTH_WINDOW];
    uint32_t n = 0;
    memset(&f, 0, sizeof f);
    for (int i = 0; i < 2000; i++) {
        uint64_t c = 1 + (uint64_t)(i / 2) + randombytes_uniform(3 * ROBOT_AUTH_WINDOW);
        int fresh = 1;
        for (uint32_t k = 0; k < n; k++)
            fresh &= taken[k] != c;
        int took = robot_auth_fresh_take(&f, c);
        CHECK_MSG(!took || fresh, "counter %llu taken twice", (unsigned long long)c);
        if (took) {
            if (n == 4 * ROBOT_AUTH_WINDOW)
                memmove(taken, taken + 1, --n * sizeof *taken);
            taken[n++] = c;
        }
    }
    CHECK(robot_auth_fresh_take(&f, f.floor) == 0);
}

static void a_principal_without_the_right_is_forbidden(void)
{
    robot_auth a;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &scene, 1, CH)) == ROBOT_AUTH_FORBIDDEN);
    CHECK(open_on(&a, "NOT_A_CELL_CHANNEL", buf, sealed(buf, 64, &teacher, 2, "NOT_A_CELL_CHANNEL")) ==
          ROBOT_AUTH_FORBIDDEN); /* nobody may publish on a channel the cell does not know */
    CHECK(a.refused[ROBOT_AUTH_FORBIDDEN] == 2 && a.accepted == 0);
}

static void a_restored_counter_refuses_older_messages(void)
{
    robot_auth a;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    robot_auth_restore_last(&a, 5, 5000);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 5000, CH)) == ROBOT_AUTH_REPLAYED);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 4999, CH)) == ROBOT_AUTH_REPLAYED);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 5001, CH)) == ROBOT_AUTH_OK);
}

static void a_rotated_key_keeps_the_counters_and_drops_the_old_key(void)
{
    robot_auth a;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 10, CH)) == ROBOT_AUTH_OK);
    robot_auth_key rotated = teacher;
    robot_auth_keyring r = ring;
    crypto_auth_keygen(rotated.key);
    memcpy(r.p[0].key, rotated.key, sizeof rotated.key);
    robot_auth_set_keyring(&a, &r);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &teacher, 11, CH)) == ROBOT_AUTH_TAMPERED);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &rotated, 10, CH)) == ROBOT_AUTH_REPLAYED);
    CHECK(open_on(&a, CH, buf, sealed(buf, 64, &rotated, 12, CH)) == ROBOT_AUTH_OK);
}

static int log_lines;
static void count_log(void *user, const char *line)
{
    (void)user;
    (void)line;
    log_lines++;
}

static void refusals_are_counted_always_and_logged_once_per_sender(void)
{
    robot_auth a;
    uint8_t buf[64 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, NULL, &ring) == ROBOT_AUTH_E_OK);
    a.log = count_log;
    log_lines = 0;
    for (int i = 0; i < 50; i++)
        open_on(&a, CH, buf, sealed(buf, 64, &scene, 1 + (uint64_t)i, CH)); /* forbidden */
    for (int i = 0; i < 50; i++)
        open_on(&a, CH, buf, 30); /* unsigned */
    CHECK(a.refused[ROBOT_AUTH_FORBIDDEN] == 50 && a.refused[ROBOT_AUTH_UNSIGNED] == 50);
    CHECK_MSG(log_lines == 2, "%d log lines for 2 senders", log_lines);
}

static void sealing_rises_even_when_the_clock_does_not(void)
{
    robot_auth a;
    uint8_t buf[8 + ROBOT_AUTH_TRAILER_BYTES];
    CHECK(robot_auth_init(&a, &teacher, &ring) == ROBOT_AUTH_E_OK);
    a.last_counter = UINT64_MAX / 2; /* a clock far behind what was sent */
    uint64_t before = a.last_counter;
    CHECK(robot_auth_seal(&a, CH, buf, 8, sizeof buf) == sizeof buf);
    CHECK(a.last_counter == before + 1);
    robot_auth v;
    CHECK(robot_auth_init(&v, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(open_on(&v, CH, buf, sizeof buf) == ROBOT_AUTH_OK);
    robot_auth none;
    CHECK(robot_auth_init(&none, NULL, &ring) == ROBOT_AUTH_E_OK);
    CHECK(robot_auth_seal(&none, CH, buf, 8, sizeof buf) == 0); /* no key: nothing sealed */
}

static void key_files_readable_by_others_are_refused(void)
{
    char dir[] = "/tmp/hdp-auth-test.XXXXXX", path[128];
    robot_auth_key k;
    robot_auth_why why;
    CHECK(mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/teacher.key", dir);
    CHECK(robot_auth_key_save(path, &teacher, &why) == ROBOT_AUTH_E_OK);
    CHECK(robot_auth_key_load(path, &k, &why) == ROBOT_AUTH_E_OK);
    CHECK(k.id == teacher.id && memcmp(k.key, teacher.key, sizeof k.key) == 0);
    CHECK(chmod(path, 0640) == 0);
    CHECK(robot_auth_key_load(path, &k, &why) == ROBOT_AUTH_E_MODE);
    CHECK_MSG(strstr(why.text, "chmod 600") != NULL, "reason: %s", why.text);
    snprintf(path, sizeof path, "%s/keyring", dir);
    CHECK(robot_auth_keyring_save(path, &ring, &why) == ROBOT_AUTH_E_OK);
    robot_auth_keyring r;
    CHECK(robot_auth_keyring_load(path, &r, &why) == ROBOT_AUTH_E_OK);
    CHECK(r.n == 2 && r.p[1].rights == ring.p[1].rights && memcmp(r.p[1].key, scene.key, 32) == 0);
    CHECK(chmod(path, 0604) == 0);
    CHECK(robot_auth_keyring_load(path, &r, &why) == ROBOT_AUTH_E_MODE);
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    CHECK(system(cmd) == 0);
}

static void malformed_keyrings_name_the_line_and_change_nothing(void)
{
    char dir[] = "/tmp/hdp-auth-test.XXXXXX", path[128];
    robot_auth_why why;
    robot_auth_keyring r = ring;
    CHECK(mkdtemp(dir) != NULL);
    snprintf(path, sizeof path, "%s/keyring", dir);
    const char *bad[] = {
        "teacher 5 ask,fly 0011\n",                           /* unknown right, short key */
        "teacher 0 ask 00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff\n", /* id 0 */
        "a 1 ask 00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff\n"
        "a 2 ask 00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff\n",       /* twice */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        FILE *f = fopen(path, "w");
        CHECK(f && fputs(bad[i], f) >= 0 && fclose(f) == 0 && chmod(path, 0600) == 0);
        CHECK_MSG(robot_auth_keyring_load(path, &r, &why) == ROBOT_AUTH_E_FORMAT, "case %zu", i);
        CHECK_MSG(strstr(why.text, ":1:") || strstr(why.text, ":2:"), "no line in: %s", why.text);
        CHECK(r.n == ring.n && memcmp(&r, &ring, sizeof r) == 0);
    }
    CHECK(robot_auth_keyring_load("/nonexistent/keyring", &r, &why) == ROBOT_AUTH_E_IO);
    char cmd[200];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    CHECK(system(cmd) == 0);
}

static int objects_seen;
static void on_list(const robot_auth_msg *m, const hdpmsg_robot_object_list_t *l, void *user)
{
    (void)m;
    (void)user;
    objects_seen += l->n;
}
ROBOT_AUTH_DECODED(list_handler, hdpmsg_robot_object_list_t, on_list)

/* A verified message that fails to decode after a good one, in the same
 * handler: its cleanup frees only what it allocated. With the message left
 * as the stack had it, a list cut before its objects freed the previous
 * list's objects a second time (the controller crashed in the fault test;
 * glibc aborts here). */
static void a_cut_message_after_a_good_one_frees_nothing_twice(void)
{
    hdpmsg_robot_object_t objs[2] = {{.label = "cup"}, {.label = "mug"}};
    hdpmsg_robot_object_list_t l = {.n = 2, .objects = objs};
    uint8_t buf[1024];
    int n = hdpmsg_robot_object_list_t_encode(buf, 0, sizeof buf, &l);
    CHECK(n > 56);
    for (int k = 0; k < 50; k++) {
        robot_auth_msg good = {.data = buf, .bytes = (size_t)n, .channel = "ROBOT_OBJECTS"}, cut = good;
        cut.bytes = 16 + (size_t)(k % 40); /* cut before or inside the objects */
        list_handler(&good, NULL);
        list_handler(&cut, NULL);
    }
    CHECK_MSG(objects_seen == 100, "%d objects handled", objects_seen);
}

int main(void)
{
    if (sodium_init() < 0)
        return 1;
    setup();
    RUN(a_sealed_message_opens_with_its_sender_and_bytes);
    RUN(unsigned_is_refused_unless_opened_to_anyone);
    RUN(an_unknown_key_is_refused);
    RUN(a_wrong_key_under_a_known_id_is_tampered);
    RUN(a_revoked_principal_is_refused);
    RUN(a_message_sealed_for_another_channel_is_refused);
    RUN(every_flipped_byte_is_tampered);
    RUN(a_replay_is_refused_and_crossed_messages_are_not);
    RUN(the_window_never_takes_a_counter_twice);
    RUN(a_principal_without_the_right_is_forbidden);
    RUN(a_restored_counter_refuses_older_messages);
    RUN(a_rotated_key_keeps_the_counters_and_drops_the_old_key);
    RUN(refusals_are_counted_always_and_logged_once_per_sender);
    RUN(sealing_rises_even_when_the_clock_does_not);
    RUN(key_files_readable_by_others_are_refused);
    RUN(malformed_keyrings_name_the_line_and_change_nothing);
    RUN(a_cut_message_after_a_good_one_frees_nothing_twice);
    CHECK_EXIT();
}
