/* The fleet benchmark (issue 31): recognizers as processes over LCM and a
 * real mosquitto broker (TLS, tools/fleet/broker), in a private network
 * namespace. Robots R1 and R2 share a cell's fleet group; R3 is at another
 * site, joined by two hdp-fleet-bridge processes and the broker; S is one
 * robot outside the fleet. All run the shipped defaults (no configuration
 * file: rec_config_default) with the data's dictionary (data/views/dict-90.bin:
 * V = its 90 spin-image and 40 shape words).
 *   single_accuracy       S taught every class of the default data
 *                         (data/views/bow-90.tsv: 2 views of each of up to 5
 *                         instances a class), asked held-out views of the
 *                         other instances (2 each, at most 10 a class)
 *   fleet_accuracy        R1, R2, R3 each taught a third of the classes
 *                         (class i to R(i mod 3 + 1)), sharing; the lowest of
 *                         the three robots' accuracies on the same views
 *   fleet_accuracy_shortfall  single_accuracy - fleet_accuracy
 *   share_latency_p99_ms_lcm / _mqtt  a teach acknowledged by R1 to R2 (same
 *                         cell) / R3 (other site) naming that view right, wall
 *                         clock, 40 teaches of a new label each
 *   categories_lost, categories_doubled  after 20 kill -9 of R1 or R2 during
 *                         an exchange (a kill 0-60 ms after a teach's
 *                         acknowledgement, the victim started again at once):
 *                         labels R1 knows that R2 or R3 lacks or holds with
 *                         fewer views; labels held with more views than R1's,
 *                         or twice
 *   bytes_per_category    the mean sealed HDP_FLEET message of a class's
 *                         category (its blob, the state's fields, the seal)
 *   forged_category_accepted  of 30 states with real blobs sealed by a
 *                         principal outside the fleet's keyring (LCM and
 *                         MQTT) or in it without the share right (LCM): those
 *                         any robot took
 * Writes bench/out/fleet.json; exits 1 when a budget is missed
 * (bench/budgets.py holds the same budgets). */
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "bowfile.h"
#include "hdp/features.h"
#include "client.h"
#include "config.h"
#include "hdpmsg_channels.h"
#include "hdpmsg_fleet_category_t.h"
#include "hdpmsg_request_header_t.h"
#include "robot/auth_lcm.h"
#include "support.h"

#define TEACH HDPMSG_REQUEST_HEADER_T_OP_TEACH
#define ASK HDPMSG_REQUEST_HEADER_T_OP_ASK
#define N_ROBOTS 4 /* R1, R2, R3, S */
#define LAT_TRIALS 40
#define KILLS 20
#define FORGED 10 /* of each kind */
#define MAX_CLASSES 64
#define BROKER_PORT 18890
#define U "udpm://239.255.76.67:"
#define OPTS "?ttl=0&recv_buf_size=2097152"

typedef struct robot {
    const char *key;     /* principal */
    int req_port, fleet_port;
    char cfg[160], log[160], model[160];
    pid_t pid;
    tc_client c;
} robot;

static robot R[N_ROBOTS] = {
    {"recognizer", 7701, 7700, "", "", "", 0, {0}},
    {"r2", 7702, 7700, "", "", "", 0, {0}},
    {"r3", 7703, 7800, "", "", "", 0, {0}},
    {"recognizer", 7704, 0, "", "", "", 0, {0}},
};
static char dir[64];
static char dict_path[512]; /* the data's dictionary: V is its vocabulary, as on the robot */
static uint32_t dict_vocab;
static pid_t bridges[2];
static double lat_p50[2];

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double p99(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return v[(int)(0.99 * (n - 1) + 0.5)];
}

static int run(const char *cmd)
{
    int rc = system(cmd);
    if (rc != 0)
        fprintf(stderr, "fleet_bench: failed (%d): %s\n", rc, cmd);
    return rc;
}

/* ---- processes ------------------------------------------------------------ */

static int robot_config(robot *r, int i)
{
    snprintf(r->cfg, sizeof r->cfg, "%s/r%d.ini", dir, i);
    snprintf(r->log, sizeof r->log, "%s/r%d.log", dir, i);
    snprintf(r->model, sizeof r->model, "%s/model-%d", dir, i);
    FILE *f = fopen(r->cfg, "w");
    if (!f)
        return -1;
    fprintf(f, "[recognizer]\nmodel_dir = %s\nlcm_url = " U "%d" OPTS "\nkey = %s/cell/%s.key\ndictionary = %s\n",
            r->model, r->req_port, dir, r->key, dict_path);
    if (r->fleet_port)
        fprintf(f, "[fleet]\nname = f1\nrobot = r%d\nlcm_url = " U "%d" OPTS "\n", i + 1, r->fleet_port);
    return fclose(f);
}

static int robot_start(robot *r)
{
    char url[96];
    r->pid = rec_start(r->cfg, r->log);
    snprintf(url, sizeof url, U "%d" OPTS, r->req_port);
    if (!r->c.lcm) {
        char key[160];
        snprintf(key, sizeof key, "%s/cell/teacher.key", dir);
        if (tc_open(&r->c, url, 0, key, NULL) != 0)
            return -1;
        r->c.timeout_ms = 5000; /* an fsync takes 70-100 ms on the shared VM, seconds at its worst */
    }
    return r->pid > 0 && rec_wait_ready(&r->c, 30000) == 0 ? 0 : -1;
}

static pid_t spawn_bridge(const char *user, const char *local1, const char *local2, int fleet_port)
{
    pid_t pid = fork();
    if (pid != 0)
        return pid;
    char key[160], ca[160], pass[160], broker[64], url[96], log[160];
    snprintf(key, sizeof key, "%s/cell/bridge.key", dir);
    snprintf(ca, sizeof ca, "%s/broker/ca.crt", dir);
    snprintf(pass, sizeof pass, "%s/broker/%s.pass", dir, user);
    snprintf(broker, sizeof broker, "127.0.0.1:%d", BROKER_PORT);
    snprintf(url, sizeof url, U "%d" OPTS, fleet_port);
    snprintf(log, sizeof log, "%s/bridge-%s.log", dir, user);
    int fd = open(log, O_WRONLY | O_CREAT | O_APPEND, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (local2)
        execl(FLEET_BRIDGE_BIN, FLEET_BRIDGE_BIN, "--key", key, "--fleet", "f1", "--broker", broker, "--cafile", ca,
              "--mqtt-user", user, "--mqtt-password-file", pass, "--lcm-url", url, "--local", local1, "--local",
              local2, (char *)NULL);
    else
        execl(FLEET_BRIDGE_BIN, FLEET_BRIDGE_BIN, "--key", key, "--fleet", "f1", "--broker", broker, "--cafile", ca,
              "--mqtt-user", user, "--mqtt-password-file", pass, "--lcm-url", url, "--local", local1, (char *)NULL);
    _exit(127);
}

static int setup(void)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "%s init %s/cell >/dev/null && %s add %s/cell r2 result,share && %s add %s/cell r3 result,share && "
             "%s add %s/cell bridge ask && %s add %s/cell no-share result && %s init %s/stranger >/dev/null && "
             "tools/fleet/broker start %s/broker %d f1 site1 site2",
             KEYS_BIN, dir, KEYS_BIN, dir, KEYS_BIN, dir, KEYS_BIN, dir, KEYS_BIN, dir, KEYS_BIN, dir, dir,
             BROKER_PORT);
    if (run(cmd) != 0)
        return -1;
    bridges[0] = spawn_bridge("site1", "recognizer", "r2", 7700);
    bridges[1] = spawn_bridge("site2", "r3", NULL, 7800);
    for (int i = 0; i < N_ROBOTS; i++)
        if (robot_config(&R[i], i) != 0 || robot_start(&R[i]) != 0) {
            fprintf(stderr, "fleet_bench: robot %d did not start (%s)\n", i, R[i].log);
            return -1;
        }
    return 0;
}

static void teardown(void)
{
    char cmd[256];
    for (int i = 0; i < N_ROBOTS; i++) {
        if (R[i].pid > 0)
            rec_stop(R[i].pid, SIGTERM);
        tc_close(&R[i].c);
    }
    for (int i = 0; i < 2; i++)
        if (bridges[i] > 0) {
            kill(bridges[i], SIGTERM);
            waitpid(bridges[i], NULL, 0);
        }
    snprintf(cmd, sizeof cmd, "tools/fleet/broker stop %s/broker", dir);
    run(cmd);
}

/* ---- the data ----------------------------------------------------------- */

typedef struct split {
    const hdp_bow *teach[MAX_CLASSES][10], *held[MAX_CLASSES][10];
    int n_teach[MAX_CLASSES], n_held[MAX_CLASSES];
} split;

/* Two views of each of a class's first min(5, instances - 1) instances are
 * taught; two of each other instance are held out (at most 10). */
static void make_split(const tp_owned_dataset *d, split *s)
{
    memset(s, 0, sizeof *s);
    const hdp_bow *base = d->views;
    for (uint32_t c = 0; c < d->data.n_categories && c < MAX_CLASSES; c++) {
        const tp_category *k = &d->data.categories[c];
        const char *inst[64];
        int n_inst = 0, per[64] = {0};
        for (uint32_t v = 0; v < k->n_views; v++) { /* its instances, in order of appearance */
            const char *in = d->instances[&k->views[v] - base];
            int found = 0;
            for (int i = 0; i < n_inst && !found; i++)
                found = !strcmp(inst[i], in);
            if (!found && n_inst < 64)
                inst[n_inst++] = in;
        }
        int n_taught = n_inst - 1 < 5 ? n_inst - 1 : 5;
        for (uint32_t v = 0; v < k->n_views; v++) {
            const char *in = d->instances[&k->views[v] - base];
            int i = 0;
            while (i < n_inst && strcmp(inst[i], in))
                i++;
            if (i == n_inst || per[i] >= 2)
                continue;
            per[i]++;
            if (i < n_taught)
                s->teach[c][s->n_teach[c]++] = &k->views[v];
            else if (s->n_held[c] < 10)
                s->held[c][s->n_held[c]++] = &k->views[v];
        }
    }
}

static int teach_view(robot *r, const char *label, const hdp_bow *v)
{
    hdpmsg_result_t res;
    if (tc_call_bow(&r->c, TEACH, label, v, 0, &res) != 0) {
        fprintf(stderr, "fleet_bench: no answer to a teach of %s (%s)\n", label, r->log);
        return -1;
    }
    if (res.status != 0)
        fprintf(stderr, "fleet_bench: teach of %s refused: %s\n", label, (const char *)res.reason);
    return res.status == 0 ? 0 : -1;
}

/* The label r names v as; "" when no answer. */
static const char *ask(robot *r, const hdp_bow *v)
{
    static hdpmsg_result_t res;
    if (tc_call_bow(&r->c, ASK, "", v, 0, &res) != 0 || res.status != 0)
        return "";
    return (const char *)res.label;
}

/* Known labels of r with their views taught; -1 on no answer. */
static int known(robot *r, char labels[][32], int *views, int cap)
{
    const hdpmsg_fleet_list_t *l;
    if (tc_fleet_list(&r->c, &l) != 0)
        return -1;
    int n = 0;
    for (int32_t i = 0; i < l->n && n < cap; i++)
        if (l->entries[i].state == HDPMSG_FLEET_CATEGORY_T_STATE_KNOWN) {
            memcpy(labels[n], l->entries[i].label, 32);
            views[n++] = l->entries[i].views_taught;
        }
    return n;
}

static int views_of(char labels[][32], const int *views, int n, const char *label, int *count)
{
    int found = 0;
    for (int i = 0; i < n; i++)
        if (!strcmp(labels[i], label)) {
            *count = views[i];
            found++;
        }
    return found;
}

/* 0 when R2 and R3 hold every label of R1 with as many views, within timeout. */
static int converged(int timeout_ms)
{
    static char l1[256][32], lx[256][32];
    static int v1[256], vx[256];
    for (double end = now_ms() + timeout_ms; now_ms() < end; sleep_ms(100)) {
        int n1 = known(&R[0], l1, v1, 256), ok = n1 > 0;
        for (int r = 1; r < 3 && ok; r++) {
            int nx = known(&R[r], lx, vx, 256);
            ok = nx == n1;
            for (int i = 0; i < n1 && ok; i++) {
                int c = 0;
                ok = views_of(lx, vx, nx, l1[i], &c) == 1 && c == v1[i];
            }
        }
        if (ok)
            return 0;
    }
    return -1;
}

/* ---- the figures ------------------------------------------------------------ */

static double accuracy(robot *r, const tp_owned_dataset *d, const split *s)
{
    int right = 0, total = 0;
    for (uint32_t c = 0; c < d->data.n_categories; c++)
        for (int v = 0; v < s->n_held[c]; v++, total++)
            right += !strcmp(ask(r, s->held[c][v]), d->data.categories[c].label);
    return total ? (double)right / total : 0;
}

/* Polls r until it names v as label; ms from t0, or -1 after 10 s. */
static double named_after(robot *r, const hdp_bow *v, const char *label, double t0)
{
    while (now_ms() - t0 < 10000)
        if (!strcmp(ask(r, v), label))
            return now_ms() - t0;
    return -1;
}

static int latency(const tp_owned_dataset *d, const split *s, double *p99_lcm, double *p99_mqtt)
{
    static double lcm[LAT_TRIALS], mqtt[LAT_TRIALS];
    for (int t = 0; t < LAT_TRIALS; t++) {
        uint32_t c = (uint32_t)t % d->data.n_categories;
        const hdp_bow *v = s->held[c][t / (int)d->data.n_categories % s->n_held[c]];
        char label[32];
        hdpmsg_result_t res;
        snprintf(label, sizeof label, "new-%d", t);
        if (teach_view(&R[0], label, v) != 0)
            return -1;
        double t0 = now_ms();
        lcm[t] = named_after(&R[1], v, label, t0);
        mqtt[t] = named_after(&R[2], v, label, t0); /* from the same acknowledgement */
        if (lcm[t] < 0 || mqtt[t] < 0) {
            fprintf(stderr, "fleet_bench: %s never named right (lcm %.0f, mqtt %.0f)\n", label, lcm[t], mqtt[t]);
            lcm[t] = lcm[t] < 0 ? 1e9 : lcm[t];
            mqtt[t] = mqtt[t] < 0 ? 1e9 : mqtt[t];
        }
        tc_fleet(&R[0].c, 1, label, NULL, &res); /* forgotten: the table stays the data's */
    }
    *p99_lcm = p99(lcm, LAT_TRIALS);
    *p99_mqtt = p99(mqtt, LAT_TRIALS);
    lat_p50[0] = lcm[LAT_TRIALS / 2]; /* sorted by p99 */
    lat_p50[1] = mqtt[LAT_TRIALS / 2];
    for (int t = 0; t < LAT_TRIALS; t++)
        fprintf(stderr, "%s%.0f/%.0f", t ? " " : "# latency ms, sorted, lcm/mqtt: ", lcm[t], mqtt[t]);
    fprintf(stderr, "\n");
    return 0;
}

/* KILLS teaches of a new label each on R1, each followed 0-60 ms later by a
 * kill -9 of R2 (even) or R1 (odd), started again at once. */
static int kills(const tp_owned_dataset *d, const split *s, unsigned *rng)
{
    for (int k = 0; k < KILLS; k++) {
        uint32_t c = (uint32_t)k % d->data.n_categories;
        char label[32];
        snprintf(label, sizeof label, "kill-%d", k);
        if (teach_view(&R[0], label, s->teach[c][0]) != 0 || teach_view(&R[0], label, s->teach[c][1]) != 0)
            return -1;
        *rng = *rng * 1103515245u + 12345u;
        sleep_ms((int)((*rng >> 8) % 61));
        robot *victim = &R[k % 2 ? 0 : 1];
        rec_stop(victim->pid, SIGKILL);
        if (robot_start(victim) != 0) {
            fprintf(stderr, "fleet_bench: %s did not start again after kill %d\n", victim->log, k);
            return -1;
        }
    }
    return 0;
}

static void lost_doubled(int *lost, int *doubled)
{
    static char l1[256][32], lx[256][32];
    static int v1[256], vx[256];
    *lost = *doubled = 0;
    int n1 = known(&R[0], l1, v1, 256);
    for (int r = 1; r < 3; r++) {
        int nx = known(&R[r], lx, vx, 256);
        for (int i = 0; i < n1; i++) {
            int c = 0, found = views_of(lx, vx, nx, l1[i], &c);
            *lost += found == 0 || c < v1[i];
            *doubled += found > 1 || (found == 1 && c > v1[i]);
        }
        for (int i = 0; i < nx; i++) { /* labels only the receiver has: a forgotten one back, or a stray */
            int c = 0;
            *doubled += views_of(l1, v1, n1, lx[i], &c) == 0;
        }
    }
}

/* The mean sealed state of each class's category, in a model of the shipped
 * defaults taught as R1..R3 are. */
static double state_bytes(const tp_owned_dataset *d, const split *s, uint8_t **blobs, size_t *lens)
{
    rec_config cfg;
    ref_model m;
    rec_config_default(&cfg);
    rec_config_resolve(&cfg.core, dict_vocab);
    if (ref_init(&m, &cfg.core) != 0)
        return -1;
    size_t cap = hdp_category_export_bytes_max(&cfg.core);
    double sum = 0;
    for (uint32_t c = 0; c < d->data.n_categories; c++) {
        for (int v = 0; v < s->n_teach[c]; v++)
            hdp_teach(m.m, d->data.categories[c].label, s->teach[c][v]);
        blobs[c] = malloc(cap);
        if (!blobs[c] || hdp_category_export(m.m, d->data.categories[c].label, blobs[c], cap, &lens[c]) != HDP_OK)
            return -1;
        hdpmsg_fleet_category_t st;
        memset(&st, 0, sizeof st);
        st.blob_bytes = (int32_t)lens[c];
        st.blob = blobs[c];
        sum += (double)hdpmsg_fleet_category_t_encoded_size(&st) + ROBOT_AUTH_TRAILER_BYTES;
    }
    ref_free(&m);
    return sum / d->data.n_categories;
}

/* A state of a real blob relabelled "forged-N", sealed with key_path. */
static size_t forge(const char *key_path, int n, const uint8_t *blob, size_t len, uint8_t *out, size_t cap)
{
    robot_auth_key k;
    robot_auth_why why;
    hdpmsg_fleet_category_t st;
    if (robot_auth_key_load(key_path, &k, &why) != ROBOT_AUTH_E_OK)
        return 0;
    memset(&st, 0, sizeof st);
    snprintf((char *)st.fleet, sizeof st.fleet, "f1");
    snprintf((char *)st.label, sizeof st.label, "forged-%d", n);
    st.state = HDPMSG_FLEET_CATEGORY_T_STATE_KNOWN;
    st.version = 1000000;
    st.origin = (int32_t)k.id;
    st.blob_bytes = (int32_t)len;
    st.blob = (uint8_t *)blob; /* its own label inside: the receiver must refuse it anyway */
    int m = hdpmsg_fleet_category_t_encode(out, 0, (int)(cap - ROBOT_AUTH_TRAILER_BYTES), &st);
    return m < 0 ? 0 : robot_auth_seal_counter(&k, robot_auth_clock_us() + (uint64_t)n, HDPMSG_CH_FLEET, out,
                                               (size_t)m, cap);
}

static int forged_accepted(uint8_t **blobs, const size_t *lens)
{
    size_t cap = lens[0] + 1024;
    uint8_t *buf = malloc(cap);
    char stranger[160], noshare[160], path[200], cmd[768];
    lcm_t *lcm = lcm_create(U "7700" OPTS);
    snprintf(stranger, sizeof stranger, "%s/stranger/recognizer.key", dir);
    snprintf(noshare, sizeof noshare, "%s/cell/no-share.key", dir);
    if (!buf || !lcm)
        return -1;
    for (int i = 0; i < FORGED; i++) {
        size_t n = forge(stranger, i, blobs[0], lens[0], buf, cap);
        lcm_publish(lcm, HDPMSG_CH_FLEET, buf, (unsigned)n);
        n = forge(noshare, FORGED + i, blobs[0], lens[0], buf, cap);
        lcm_publish(lcm, HDPMSG_CH_FLEET, buf, (unsigned)n);
        n = forge(stranger, 2 * FORGED + i, blobs[0], lens[0], buf, cap);
        snprintf(path, sizeof path, "%s/forged", dir);
        FILE *f = fopen(path, "wb");
        if (!f || fwrite(buf, 1, n, f) != n || fclose(f) != 0)
            return -1;
        snprintf(cmd, sizeof cmd,
                 "mosquitto_pub -h 127.0.0.1 -p %d --cafile %s/broker/ca.crt -u site1 -P $(cat %s/broker/site1.pass) "
                 "-t fleet/f1/category/forged-%d -f %s -r",
                 BROKER_PORT, dir, dir, 2 * FORGED + i, path);
        run(cmd);
        sleep_ms(20);
    }
    sleep_ms(1500);
    lcm_destroy(lcm);
    free(buf);
    static char l[256][32];
    static int v[256];
    int accepted = 0;
    for (int r = 0; r < 3; r++) {
        int n = known(&R[r], l, v, 256);
        for (int i = 0; i < n; i++)
            accepted += !strncmp(l[i], "forged-", 7);
    }
    return accepted;
}

int main(int argc, char **argv)
{
    static tp_owned_dataset d;
    static split s;
    static uint8_t *blobs[MAX_CLASSES];
    static size_t lens[MAX_CLASSES];
    const char *data = argc > 1 ? argv[1] : "data/views/bow-90.tsv";
    char err[200];
    if (netns_enter(argc, argv) != 0) {
        fprintf(stderr, "fleet_bench: cannot make a private network namespace\n");
        return 1;
    }
    if (tp_read_dataset(data, &d, err, sizeof err) != 0) {
        fprintf(stderr, "fleet_bench: %s (make dataset)\n", err);
        return 1;
    }
    make_split(&d, &s);
    struct hdp_dict *dict = NULL;
    snprintf(dict_path, sizeof dict_path, "%s", argc > 2 ? argv[2] : "data/views/dict-90.bin");
    if (dict_path[0] != '/' && getcwd(err, sizeof err)) {
        char rel[512];
        snprintf(rel, sizeof rel, "%s", dict_path);
        snprintf(dict_path, sizeof dict_path, "%.200s/%.300s", err, rel);
    }
    if (hdp_dict_load(dict_path, &dict) != HDP_FEAT_OK) {
        fprintf(stderr, "fleet_bench: cannot load %s (make dataset)\n", dict_path);
        return 1;
    }
    dict_vocab = hdp_dict_vocab(dict);
    hdp_dict_free(dict);
    signal(SIGPIPE, SIG_IGN);
    if (tmp_dir(dir, sizeof dir) != 0 || setup() != 0) {
        teardown();
        return 1;
    }
    int rc = 1, lost = -1, doubled = -1, forged = -1;
    double single = -1, fleet = 2, acc[3] = {0}, lat_lcm = -1, lat_mqtt = -1, bytes = -1;
    unsigned rng = 12345;
    for (uint32_t c = 0; c < d.data.n_categories; c++)
        for (int v = 0; v < s.n_teach[c]; v++)
            if (teach_view(&R[3], d.data.categories[c].label, s.teach[c][v]) != 0 ||
                teach_view(&R[c % 3], d.data.categories[c].label, s.teach[c][v]) != 0)
                goto out;
    if (converged(60000) != 0) {
        fprintf(stderr, "fleet_bench: the robots did not converge on the data's categories\n");
        goto out;
    }
    single = accuracy(&R[3], &d, &s);
    for (int r = 0; r < 3; r++) {
        acc[r] = accuracy(&R[r], &d, &s);
        fleet = acc[r] < fleet ? acc[r] : fleet;
    }
    if (latency(&d, &s, &lat_lcm, &lat_mqtt) != 0 || kills(&d, &s, &rng) != 0)
        goto out;
    if (converged(30000) != 0)
        fprintf(stderr, "fleet_bench: not converged 30 s after the kills (counted below)\n");
    lost_doubled(&lost, &doubled);
    bytes = state_bytes(&d, &s, blobs, lens);
    forged = forged_accepted(blobs, lens);
    rc = 0;
out:
    teardown();
    if (rc == 0) {
        FILE *f = fopen("bench/out/fleet.json", "w");
        if (!f && system("mkdir -p bench/out") == 0)
            f = fopen("bench/out/fleet.json", "w");
        if (!f)
            return 1;
        fprintf(f,
                "{\n  \"fleet_accuracy\": %.4f,\n  \"single_accuracy\": %.4f,\n  \"fleet_accuracy_shortfall\": %.4f,\n"
                "  \"fleet_accuracy_per_robot\": [%.4f, %.4f, %.4f],\n  \"share_latency_p99_ms_lcm\": %.1f,\n"
                "  \"share_latency_p99_ms_mqtt\": %.1f,\n  \"share_latency_p50_ms_lcm\": %.1f,\n  \"share_latency_p50_ms_mqtt\": %.1f,\n  \"categories_lost\": %d,\n  \"categories_doubled\": %d,\n"
                "  \"kills\": %d,\n  \"bytes_per_category\": %.0f,\n  \"forged_category_accepted\": %d,\n"
                "  \"forged_category_sent\": %d,\n  \"classes\": %u,\n  \"latency_trials\": %d,\n"
                "  \"latency_clock\": \"wall, CLOCK_MONOTONIC\"\n}\n",
                fleet, single, single - fleet, acc[0], acc[1], acc[2], lat_lcm, lat_mqtt, lat_p50[0], lat_p50[1], lost, doubled, KILLS,
                bytes, forged, 3 * FORGED, d.data.n_categories, LAT_TRIALS);
        fclose(f);
        printf("fleet: accuracy %.4f (robots %.4f %.4f %.4f) vs one robot %.4f; share p99 %.1f ms LCM, %.1f ms MQTT; "
               "lost %d doubled %d over %d kills; %.0f bytes a category; forged accepted %d of %d\n",
               fleet, acc[0], acc[1], acc[2], single, lat_lcm, lat_mqtt, lost, doubled, KILLS, bytes, forged,
               3 * FORGED);
        rc = (single - fleet <= 0.01 && lost == 0 && doubled == 0 && forged == 0) ? 0 : 1;
    } else {
        printf("# kept %s\n", dir);
    }
    for (uint32_t c = 0; c < MAX_CLASSES; c++)
        free(blobs[c]);
    tp_free_dataset(&d);
    return rc;
}
