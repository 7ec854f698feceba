#include "bridge.h"

#include <errno.h>
#include <fcntl.h>
#include <mosquitto.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hdpmsg_channels.h"
#include "hdpmsg_fleet_category_t.h"

static int fail(char *why, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(char *why, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, 200, fmt, ap);
    va_end(ap);
    return -1;
}

static int name_ok(const char *s)
{
    return s[0] && strpbrk(s, "+#/") == NULL;
}

int fleet_topic(char *out, size_t cap, const char *fleet, const char *label)
{
    if (!name_ok(fleet) || !name_ok(label))
        return -1;
    int n = snprintf(out, cap, "fleet/%s/category/%s", fleet, label);
    return n > 0 && (size_t)n < cap ? 0 : -1;
}

/* Keeps a copy of the sealed bytes of label in table (replacing its last). */
static void keep(fleet_kept *table, uint32_t *n, const char *label, const uint8_t *bytes, size_t len)
{
    fleet_kept *k = NULL;
    for (uint32_t i = 0; i < *n && !k; i++)
        if (strcmp(table[i].label, label) == 0)
            k = &table[i];
    if (!k && *n == FLEET_BRIDGE_MAX_LABELS)
        return; /* the broker still retains it; only a sync misses it */
    uint8_t *copy = malloc(len);
    if (!copy)
        return;
    memcpy(copy, bytes, len);
    if (!k) {
        k = &table[(*n)++];
        snprintf(k->label, sizeof k->label, "%s", label);
    } else {
        free(k->bytes);
    }
    k->bytes = copy;
    k->n = len;
}

/* The fleet and label of a verified state; 0, or -1 when it does not decode
 * or belongs to another fleet. */
static int state_names(const fleet_bridge *b, const uint8_t *data, size_t n, char label[32])
{
    hdpmsg_fleet_category_t m;
    if (hdpmsg_fleet_category_t_decode(data, 0, (int)n, &m) < 0)
        return -1;
    int ok = memchr(m.fleet, 0, sizeof m.fleet) && memchr(m.label, 0, sizeof m.label) &&
             strcmp((const char *)m.fleet, b->o.fleet) == 0;
    if (ok)
        memcpy(label, m.label, 32);
    hdpmsg_fleet_category_t_decode_cleanup(&m);
    return ok ? 0 : -1;
}

static int is_local(const fleet_bridge *b, const char *name)
{
    for (uint32_t i = 0; i < b->o.n_local; i++)
        if (strcmp(b->o.local[i], name) == 0)
            return 1;
    return 0;
}

static void publish_up(fleet_bridge *b, const char *label, const uint8_t *bytes, size_t n)
{
    char topic[160];
    if (fleet_topic(topic, sizeof topic, b->o.fleet, label) != 0)
        return;
    if (b->connected &&
        mosquitto_publish(b->mq, NULL, topic, (int)n, bytes, 1, true) == MOSQ_ERR_SUCCESS)
        b->up++;
}

/* LCM -> MQTT: a state sealed by a local recognizer. */
static void on_lcm_state(const robot_auth_msg *m, void *user)
{
    fleet_bridge *b = user;
    char label[32];
    if (!is_local(b, m->from.name) || state_names(b, m->data, m->bytes, label) != 0)
        return;
    size_t sealed = m->bytes + ROBOT_AUTH_TRAILER_BYTES; /* verified: the trailer follows */
    keep(b->local, &b->n_local, label, m->data, sealed);
    publish_up(b, label, m->data, sealed);
}

/* A recognizer of the cell (re)started: every remote state again. */
static void on_lcm_sync(const robot_auth_msg *m, void *user)
{
    fleet_bridge *b = user;
    (void)m;
    for (uint32_t i = 0; i < b->n_remote; i++)
        if (lcm_publish(b->lcm, HDPMSG_CH_FLEET, b->remote[i].bytes, (unsigned)b->remote[i].n) == 0)
            b->resent++;
}

/* MQTT -> LCM: verified against the keyring before it enters the cell. */
static void on_mqtt_message(struct mosquitto *mq, void *user, const struct mosquitto_message *msg)
{
    fleet_bridge *b = user;
    size_t plen = strlen(b->topic_prefix), n = 0;
    robot_auth_sender from;
    char label[32];
    (void)mq;
    if (msg->payloadlen <= 0 || (size_t)msg->payloadlen > FLEET_MSG_MAX ||
        strncmp(msg->topic, b->topic_prefix, plen) != 0)
        return;
    const uint8_t *data = msg->payload;
    if (robot_auth_open_unordered(&b->auth, HDPMSG_CH_FLEET, ROBOT_RIGHT_SHARE, data,
                                  (size_t)msg->payloadlen, &n, &from) != ROBOT_AUTH_OK ||
        state_names(b, data, n, label) != 0 || strcmp(label, msg->topic + plen) != 0) {
        b->refused++;
        return;
    }
    if (is_local(b, from.name))
        return; /* our own, back from the broker */
    keep(b->remote, &b->n_remote, label, data, (size_t)msg->payloadlen);
    if (lcm_publish(b->lcm, HDPMSG_CH_FLEET, data, (unsigned)msg->payloadlen) == 0)
        b->down++;
}

static void on_connect(struct mosquitto *mq, void *user, int rc)
{
    fleet_bridge *b = user;
    char pattern[128];
    if (rc != 0) {
        snprintf(b->last_error, sizeof b->last_error, "broker refused the connection: %s",
                 mosquitto_connack_string(rc));
        return;
    }
    b->connected = 1;
    snprintf(pattern, sizeof pattern, "%s#", b->topic_prefix);
    mosquitto_subscribe(mq, NULL, pattern, 1);
    for (uint32_t i = 0; i < b->n_local; i++) /* what went up while the broker was away */
        publish_up(b, b->local[i].label, b->local[i].bytes, b->local[i].n);
}

static void on_disconnect(struct mosquitto *mq, void *user, int rc)
{
    fleet_bridge *b = user;
    (void)mq;
    (void)rc;
    b->connected = 0;
}

/* The first line of a mode-0600 file. */
static int read_password(const char *path, char *out, size_t cap, char *why)
{
    struct stat st;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return fail(why, "%s: %s", path, strerror(errno));
    if (fstat(fd, &st) != 0 || (st.st_mode & 077)) {
        close(fd);
        return fail(why, "%s: readable by group or others; chmod 600 it", path);
    }
    ssize_t n = read(fd, out, cap - 1);
    close(fd);
    if (n <= 0)
        return fail(why, "%s: empty", path);
    out[n] = '\0';
    out[strcspn(out, "\r\n")] = '\0';
    return 0;
}

static int open_mqtt(fleet_bridge *b, char *why)
{
    char password[256], client_id[96];
    if (read_password(b->o.password_file, password, sizeof password, why) != 0)
        return -1;
    snprintf(client_id, sizeof client_id, "hdp-bridge-%s-%s", b->o.fleet, b->o.user);
    mosquitto_lib_init();
    b->mq = mosquitto_new(client_id, true, b);
    if (!b->mq)
        return fail(why, "mosquitto_new: %s", strerror(errno));
    mosquitto_connect_callback_set(b->mq, on_connect);
    mosquitto_disconnect_callback_set(b->mq, on_disconnect);
    mosquitto_message_callback_set(b->mq, on_mqtt_message);
    int rc = mosquitto_username_pw_set(b->mq, b->o.user, password);
    memset(password, 0, sizeof password);
    if (rc == MOSQ_ERR_SUCCESS)
        rc = mosquitto_tls_set(b->mq, b->o.cafile, NULL, NULL, NULL, NULL);
    if (rc == MOSQ_ERR_SUCCESS)
        rc = mosquitto_tls_opts_set(b->mq, 1 /* SSL_VERIFY_PEER */, "tlsv1.2", NULL);
    if (rc != MOSQ_ERR_SUCCESS)
        return fail(why, "TLS or credentials: %s", mosquitto_strerror(rc));
    mosquitto_reconnect_delay_set(b->mq, 1, 5, false);
    rc = mosquitto_connect(b->mq, b->o.host, b->o.port, 10);
    if (rc != MOSQ_ERR_SUCCESS) /* not fatal: the loop reconnects */
        snprintf(b->last_error, sizeof b->last_error, "connect to %s:%d: %s", b->o.host, b->o.port,
                 rc == MOSQ_ERR_ERRNO ? strerror(errno) : mosquitto_strerror(rc));
    return 0;
}

int fleet_bridge_open(fleet_bridge *b, const fleet_bridge_opts *o, char *why)
{
    robot_auth_why aw;
    memset(b, 0, sizeof *b);
    b->o = *o;
    if (!o->fleet || !name_ok(o->fleet) || strlen(o->fleet) >= FLEET_NAME_MAX)
        return fail(why, "--fleet: a name of 1..31 bytes without + # /");
    if (!o->host || !o->cafile || !o->user || !o->password_file || o->n_local == 0)
        return fail(why, "needs --broker, --cafile, --mqtt-user, --mqtt-password-file and --local");
    if (robot_auth_start(&b->auth, o->key, o->keyring, &aw) != ROBOT_AUTH_E_OK)
        return fail(why, "authentication: %s", aw.text);
    snprintf(b->topic_prefix, sizeof b->topic_prefix, "fleet/%s/category/", o->fleet);
    b->lcm = lcm_create(o->lcm_url && o->lcm_url[0] ? o->lcm_url : NULL);
    if (!b->lcm)
        return fail(why, "lcm_create failed");
    b->sub_fleet = robot_auth_subscribe_unordered(&b->auth, b->lcm, HDPMSG_CH_FLEET, 0, on_lcm_state, b);
    b->sub_sync = robot_auth_subscribe(&b->auth, b->lcm, HDPMSG_CH_FLEET_SYNC, 0, on_lcm_sync, b);
    if (!b->sub_fleet || !b->sub_sync)
        return fail(why, "lcm_subscribe failed");
    lcm_subscription_set_queue_capacity(b->sub_fleet->sub, 1024);
    return open_mqtt(b, why);
}

int fleet_bridge_serve(fleet_bridge *b, int timeout_ms)
{
    struct pollfd p[2] = {{lcm_get_fileno(b->lcm), POLLIN, 0}, {mosquitto_socket(b->mq), POLLIN, 0}};
    nfds_t n = p[1].fd >= 0 ? 2 : 1;
    if (n == 2 && mosquitto_want_write(b->mq))
        p[1].events |= POLLOUT;
    if (poll(p, n, timeout_ms) < 0 && errno != EINTR)
        return -1;
    if (p[0].revents & POLLIN && lcm_handle(b->lcm) != 0)
        return -1;
    int rc = mosquitto_loop(b->mq, 0, 1);
    time_t now = time(NULL);
    if ((rc == MOSQ_ERR_NO_CONN || rc == MOSQ_ERR_CONN_LOST || rc == MOSQ_ERR_ERRNO) &&
        now != b->last_reconnect) { /* at most one attempt a second */
        b->connected = 0;
        b->last_reconnect = now;
        if (mosquitto_reconnect(b->mq) != MOSQ_ERR_SUCCESS)
            snprintf(b->last_error, sizeof b->last_error, "reconnect to %s:%d failed", b->o.host,
                     b->o.port);
    }
    return 0;
}

void fleet_bridge_close(fleet_bridge *b)
{
    if (b->mq) {
        mosquitto_disconnect(b->mq);
        mosquitto_destroy(b->mq);
        mosquitto_lib_cleanup();
    }
    if (b->lcm) {
        robot_auth_unsubscribe(b->lcm, b->sub_fleet);
        robot_auth_unsubscribe(b->lcm, b->sub_sync);
        lcm_destroy(b->lcm);
    }
    for (uint32_t i = 0; i < b->n_remote; i++)
        free(b->remote[i].bytes);
    for (uint32_t i = 0; i < b->n_local; i++)
        free(b->local[i].bytes);
    memset(b, 0, sizeof *b);
}
