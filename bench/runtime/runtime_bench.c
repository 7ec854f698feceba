/* The runtime benchmark (issue 4): the recognizer as a process over LCM, in
 * a private network namespace, with 51 categories learned (synthetic bags of
 * words, 3 views each, V = 90) and the paper's core settings (K 100, T 10),
 * every message sealed (robot/auth.h). Its asks are for the best label
 * (recognizer.ask_ranked 1: the core's pruned ask; HDP_BENCH_ASK_RANKED=N
 * asks for N ranked labels instead). Measures, client side, wall clock, from
 * request published to result received:
 *   ask_rtt_p50_ms, ask_rtt_p99_ms   ask with a bag of words (budget p99 <= 0.25 ms, issue 29)
 *   ask_in_recognizer_p99_ms         of which spent in the recognizer (result_t.elapsed_us)
 *   ask_cloud_rtt_p99_ms             ask with a rendered object cloud (~3000 points)
 *   asks_per_s                       sustained asks per second, 8 in flight, each answered
 *                                    once (budget >= 10 000)
 *   teach_rtt_p99_ms                 teach with durability on (journal fsync before the ack)
 *   rss_mb                           the recognizer's peak resident set (VmHWM)
 * Writes bench/out/runtime.json; exits 1 when a budget is missed. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "hdp/features.h"
#include "hdpmsg_channels.h"
#include "hdpmsg_request_header_t.h"
#include "support.h"

#define CATEGORIES 51
#define BUDGET_ASK_P99_MS 0.25 /* issue 29 */
#define BUDGET_ASKS_PER_S 10000.0
#define WINDOW 8 /* asks in flight in the throughput run */

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double quantile(double *v, int n, double q)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    int i = (int)(q * (n - 1) + 0.5);
    return v[i];
}

/* Round trips of n calls of op over the views of d, and the time the
 * recognizer says it spent on each (server_ms, may be NULL); -1 on a lost reply. */
static int rtt_bow(tc_client *c, int8_t op, const tp_owned_dataset *d, int n, double *ms,
                   double *server_ms)
{
    for (int i = 0; i < n; i++) {
        const tp_category *cat = &d->categories[i % d->data.n_categories];
        const hdp_bow *v = &cat->views[3 + (i / d->data.n_categories) % (cat->n_views - 3)];
        hdpmsg_result_t r;
        double t0 = now_ms();
        if (tc_call_bow(c, op, cat->label, v, 0, &r) != 0 || r.status != 0)
            return -1;
        ms[i] = now_ms() - t0;
        if (server_ms)
            server_ms[i] = (double)r.elapsed_us / 1e3;
    }
    return 0;
}

static int rtt_cloud(tc_client *c, const char *dir, int n, double *ms, double *points)
{
    char cmd[512], path[512];
    snprintf(cmd, sizeof cmd, "cut -f2 %s/manifest.tsv | grep pcd", dir);
    FILE *f = popen(cmd, "r");
    int done = 0;
    *points = 0;
    while (f && done < n && fgets(path, sizeof path, f)) {
        char full[1024];
        hdp_cloud cloud;
        path[strcspn(path, "\n")] = '\0';
        snprintf(full, sizeof full, "%s/%s", dir, path);
        if (hdp_pcd_read(full, &cloud) != HDP_FEAT_OK)
            continue;
        hdpmsg_result_t r;
        double t0 = now_ms();
        int rc = tc_call_cloud(c, HDPMSG_REQUEST_HEADER_T_OP_ASK, "", cloud.xyz, cloud.n,
                               cloud.viewpoint, 0, &r);
        double dt = now_ms() - t0;
        *points += (double)cloud.n;
        hdp_cloud_free(&cloud);
        if (rc != 0 || r.status != 0) {
            printf("# cloud ask: %s\n", rc ? "no reply" : (char *)r.reason);
            break;
        }
        ms[done++] = dt;
    }
    if (f)
        pclose(f);
    *points /= done ? done : 1;
    return done;
}

/* ---- throughput --------------------------------------------------------- */

#define MAX_ASKS 200000 /* a bound on the asks of one throughput run */

typedef struct counter {
    int64_t first_id;       /* request id of the first ask sent */
    int sent, received, ok; /* received: distinct asks answered; ok: of which STATUS_OK */
    int repeated;           /* answers to an ask already answered */
    uint8_t seen[MAX_ASKS];
} counter;

static void on_answer(const hdpmsg_result_t *r, void *user)
{
    counter *k = user;
    int64_t i = r->request_id - k->first_id;
    if (i < 0 || i >= k->sent)
        return;
    if (k->seen[i]++) {
        k->repeated++;
        return;
    }
    k->received++;
    k->ok += r->status == 0;
}

/* CPU seconds a process has used (user + system), from /proc. */
static double process_cpu_s(pid_t pid)
{
    char path[64];
    unsigned long utime = 0, stime = 0;
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    FILE *f = fopen(path, "r");
    if (!f || fscanf(f, "%*d %*s %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) != 2)
        utime = stime = 0;
    if (f)
        fclose(f);
    return (double)(utime + stime) / (double)sysconf(_SC_CLK_TCK);
}

static double self_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

/* Keeps `window` asks in flight for seconds, each answered once; asks/s, or -1
 * when an ask was lost, refused or answered twice. Prints the CPU time each
 * ask cost the recognizer (rec) and this client. */
static double throughput(tc_client *c, pid_t rec, const tp_owned_dataset *d, int window, double seconds)
{
    static counter k;
    memset(&k, 0, sizeof k);
    k.first_id = c->next_request;
    c->on_any = on_answer;
    c->on_any_user = &k;
    double t0 = now_ms(), end = t0 + seconds * 1e3, rec_cpu0 = process_cpu_s(rec), cpu0 = self_cpu_s();
    while (now_ms() < end && k.sent < MAX_ASKS) {
        while (k.sent - k.received < window && k.sent < MAX_ASKS) {
            const hdp_bow *v = &d->categories[k.sent % CATEGORIES].views[4];
            if (tc_send_bow(c, HDPMSG_REQUEST_HEADER_T_OP_ASK, "", v) != k.first_id + k.sent)
                return -1;
            k.sent++;
        }
        if (lcm_handle_timeout(c->lcm, 1000) <= 0)
            break; /* a reply was lost: the window never drains */
    }
    double elapsed_s = (now_ms() - t0) / 1e3;
    double rec_cpu = process_cpu_s(rec) - rec_cpu0, cpu = self_cpu_s() - cpu0;
    while (k.received < k.sent && lcm_handle_timeout(c->lcm, 500) > 0)
        ;
    c->on_any = NULL;
    printf("# throughput: %d in flight, %d sent, %d answered (%d ok, %d twice) in %.2f s; CPU per ask "
           "%.1f us in the recognizer, %.1f us in this client\n",
           window, k.sent, k.received, k.ok, k.repeated, elapsed_s, rec_cpu / k.sent * 1e6,
           cpu / k.sent * 1e6);
    return k.received == k.sent && k.ok == k.sent && k.repeated == 0 ? k.sent / elapsed_s : -1;
}

static double peak_rss_mb(pid_t pid)
{
    char path[64], line[256];
    double kb = 0;
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmHWM:", 6) == 0)
            kb = atof(line + 6);
    if (f)
        fclose(f);
    return kb / 1024;
}

/* ---- set-up ------------------------------------------------------------- */

static int build_views(const char *dir)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "(%s --out %s --only chair,table,lamp,sofa,bed --max-instances 4 --views 3 --seed 1 "
             "--jobs 2 && %s --manifest %s/manifest.tsv --words 90 --out %s/dict-90.bin) "
             ">%s/build.log 2>&1",
             DATASET_BIN, dir, DICT_BIN, dir, dir, dir);
    return system(cmd) == 0 ? 0 : -1;
}

static void paper_config(rec_config *cfg, const char *dir)
{
    test_config(cfg, "", 1000000);
    snprintf(cfg->model_dir, sizeof cfg->model_dir, "%s/model", dir);
    snprintf(cfg->dictionary, sizeof cfg->dictionary, "%s/dict-90.bin", dir);
    hdp_config_default(&cfg->core);
    cfg->core.max_categories = 64;
    cfg->core.vocab_size = 0; /* the dictionary's: 90 spin-image words and the shape words */
    cfg->core.max_view_words = 0;
}

/* recognizer.ask_ranked, which write_config leaves at its default. */
static int append_ranked(const char *path, int ranked)
{
    FILE *f = fopen(path, "a");
    if (!f)
        return -1;
    fprintf(f, "[recognizer]\nask_ranked = %d\n", ranked);
    return fclose(f);
}

int main(int argc, char **argv)
{
    static double ask[2000], ask_server[2000], cloud[100], teach[300];
    char dir[64], cfg_path[128], log_path[128];
    rec_config cfg;
    tp_owned_dataset d;
    tc_client c;
    const char *env_ranked = getenv("HDP_BENCH_ASK_RANKED");
    int ask_ranked = env_ranked ? atoi(env_ranked) : 1;
    if (netns_enter(argc, argv) != 0) {
        printf("runtime_bench: cannot make a private network namespace (needs unshare -n)\n");
        return 1;
    }
    if (tmp_dir(dir, sizeof dir) != 0 || build_views(dir) != 0) {
        printf("runtime_bench: building the views failed (%s/build.log)\n", dir);
        return 1;
    }
    paper_config(&cfg, dir);
    snprintf(cfg_path, sizeof cfg_path, "%s/recognizer.ini", dir);
    snprintf(log_path, sizeof log_path, "%s/recognizer.log", dir);
    if (write_config(cfg_path, &cfg) != 0 || append_ranked(cfg_path, ask_ranked) != 0 ||
        syn_make(&d, 5, CATEGORIES, 12, 90, 60) != 0 || tc_open(&c, "", 0, test_key("teacher"), NULL) != 0)
        return 1;
    pid_t pid = rec_start(cfg_path, log_path);
    int ok = pid > 0 && rec_wait_ready(&c, 5000) == 0;
    for (uint32_t k = 0; ok && k < CATEGORIES; k++)
        for (uint32_t v = 0; ok && v < 3; v++) {
            hdpmsg_result_t r;
            ok = tc_call_bow(&c, HDPMSG_REQUEST_HEADER_T_OP_TEACH, d.categories[k].label,
                             &d.categories[k].views[v], 0, &r) == 0 && r.status == 0;
        }
    ok = ok && rtt_bow(&c, HDPMSG_REQUEST_HEADER_T_OP_ASK, &d, 2000, ask, ask_server) == 0;
    double points = 0;
    int n_cloud = ok ? rtt_cloud(&c, dir, 100, cloud, &points) : 0;
    ok = ok && rtt_bow(&c, HDPMSG_REQUEST_HEADER_T_OP_TEACH, &d, 300, teach, NULL) == 0;
    double per_s = ok ? throughput(&c, pid, &d, WINDOW, 3.0) : -1;
    double rss = peak_rss_mb(pid);
    rec_stop(pid, SIGTERM);
    if (!ok || n_cloud < 10) {
        printf("runtime_bench: a request failed (log %s)\n", log_path);
        return 1;
    }
    double p50 = quantile(ask, 2000, 0.5), p99 = quantile(ask, 2000, 0.99);
    double cloud_p99 = quantile(cloud, n_cloud, 0.99), teach_p99 = quantile(teach, 300, 0.99);
    double server_p99 = quantile(ask_server, 2000, 0.99), server_p50 = quantile(ask_server, 2000, 0.5);
    mkdir("bench/out", 0755);
    FILE *f = fopen("bench/out/runtime.json", "w");
    if (!f)
        return 1;
    fprintf(f, "{\n  \"categories\": %d,\n  \"vocab_size\": 90,\n  \"ask_rtt_p50_ms\": %.3f,\n"
               "  \"ask_rtt_p99_ms\": %.3f,\n  \"budget_ask_rtt_p99_ms\": %.2f,\n"
               "  \"ask_in_recognizer_p99_ms\": %.3f,\n"
               "  \"ask_cloud_rtt_p99_ms\": %.3f,\n  \"cloud_points_mean\": %.0f,\n"
               "  \"asks_per_s\": %.0f,\n  \"teach_rtt_p99_ms\": %.3f,\n  \"rss_mb\": %.1f\n}\n",
            CATEGORIES, p50, p99, BUDGET_ASK_P99_MS, server_p99, cloud_p99, points, per_s, teach_p99, rss);
    fclose(f);
    printf("runtime_bench: ask (%d ranked) p50 %.3f ms p99 %.3f ms (budget %.2f; in the recognizer p50 %.3f "
           "p99 %.3f), cloud ask p99 %.3f ms (%.0f points), %.0f asks/s (budget %.0f), teach p99 %.3f ms, "
           "rss %.1f MB -> bench/out/runtime.json\n",
           ask_ranked, p50, p99, BUDGET_ASK_P99_MS, server_p50, server_p99, cloud_p99, points, per_s,
           BUDGET_ASKS_PER_S, teach_p99, rss);
    tc_close(&c);
    tp_free_dataset(&d);
    tmp_remove(dir);
    return p99 <= BUDGET_ASK_P99_MS && per_s >= BUDGET_ASKS_PER_S ? 0 : 1;
}
