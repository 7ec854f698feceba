/* hdp-recognizer: serves teach / ask / correct / status over LCM.
 * Usage: hdp-recognizer [--config FILE] [--core-config FILE] [--lcm-url URL]
 *        [--model-dir DIR] [--dictionary FILE] [--key FILE] [--keyring FILE]
 *        [--set SECTION.KEY=VALUE]...
 *        hdp-recognizer --replay-log LOG [the same flags]
 * SIGTERM or SIGINT: write a snapshot and exit 0. SIGHUP: reload the keyring.
 * --replay-log: rebuild the model directory from an lcm-logger log of its
 * requests, each verified with the cell's keyring from an empty counter
 * state (replay.h), write a snapshot and exit, without LCM. */
#include <signal.h>
#include <string.h>
#include <time.h>

#include "log.h"
#include "rec_lcm.h"
#include "replay.h"

static volatile sig_atomic_t stop_requested, reload_requested;

static void on_signal(int sig)
{
    if (sig == SIGHUP)
        reload_requested = 1;
    else
        stop_requested = 1;
}

static void catch_stop_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: the LCM wait returns at once */
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
}

static void reload_keys(rec_lcm *lcm)
{
    rec_why why;
    reload_requested = 0;
    if (rec_lcm_reload_keys(lcm, &why) == REC_OK)
        rt_log("keyring reloaded: %u principals", lcm->auth.ring.n);
    else
        rt_log("keyring not reloaded, the old one stays in force: %s", why.text);
}

/* At most one line a second about refused requests, whatever their rate. */
static void report_refusals(const rec_server *s)
{
    static int64_t reported;
    static time_t last;
    time_t now = time(NULL);
    if (s->rejected == reported || now == last)
        return;
    rt_log("%lld requests refused since the last report; the last: %s",
           (long long)(s->rejected - reported), s->last_refusal);
    reported = s->rejected;
    last = now;
}

/* Takes "--replay-log LOG" out of argv; LOG or NULL. */
static const char *take_replay_flag(int *argc, char **argv)
{
    for (int i = 1; i + 1 < *argc; i++)
        if (strcmp(argv[i], "--replay-log") == 0) {
            const char *log = argv[i + 1];
            memmove(argv + i, argv + i + 2, (size_t)(*argc - i - 1) * sizeof *argv);
            *argc -= 2;
            return log;
        }
    return NULL;
}

static int replay(rec_server *server, const char *log)
{
    static robot_auth auth; /* large: the keyring */
    const char *key;
    char ring[512];
    robot_auth_why aw;
    rec_why why;
    rec_replay_counts k;
    robot_auth_paths(server->cfg.key, server->cfg.keyring, &key, ring, sizeof ring);
    if (robot_auth_open(&auth, NULL, ring, &aw) != ROBOT_AUTH_E_OK) {
        rt_log("cannot replay: %s", aw.text);
        return 1;
    }
    if (rec_replay_log(server, &auth, log, &k, &why) != REC_OK || rec_server_snapshot(server, &why) != REC_OK) {
        rt_log("cannot replay: %s", why.text);
        return 1;
    }
    rt_log("replayed %s: %llu requests, %llu applied, %llu refused by the envelope; model at change %llu", log,
           (unsigned long long)k.requests, (unsigned long long)k.applied, (unsigned long long)k.refused,
           (unsigned long long)server->state.seq);
    return 0;
}

int main(int argc, char **argv)
{
    static rec_server server; /* large: scratch buffers for the biggest messages */
    rec_config cfg;
    static rec_lcm lcm; /* large: the keyring and each sender's freshness */
    rec_why why;
    rt_log_init("recognizer");
    const char *replay_log = take_replay_flag(&argc, argv);
    rec_config_default(&cfg);
    if (rec_config_args(&cfg, argc, argv, 1, &why) != REC_OK) {
        rt_log("%s", why.text);
        rt_log("usage: hdp-recognizer [--config FILE] [--core-config FILE] [--lcm-url URL] "
               "[--model-dir DIR] [--dictionary FILE] [--key FILE] [--keyring FILE] "
               "[--set SECTION.KEY=VALUE]...");
        return 2;
    }
    catch_stop_signals();
    if (rec_server_open(&server, &cfg, rt_log_sink, NULL, &why) != REC_OK) {
        rt_log("cannot start: %s", why.text);
        return 1;
    }
    if (replay_log) {
        int rc = replay(&server, replay_log);
        rec_server_close(&server);
        return rc;
    }
    if (rec_lcm_open(&lcm, &server, cfg.lcm_url, &why) != REC_OK) {
        rt_log("cannot start: %s", why.text);
        rec_server_close(&server);
        return 1;
    }
    rt_log("serving: model %s, %u categories, change %llu, V %u", cfg.model_dir,
           hdp_num_categories(server.model), (unsigned long long)server.state.seq,
           server.cfg.core.vocab_size);
    while (!stop_requested) {
        rec_lcm_serve(&lcm, 200);
        report_refusals(&server);
        if (reload_requested)
            reload_keys(&lcm);
    }
    int rc = rec_server_snapshot(&server, &why) == REC_OK ? 0 : 1;
    if (rc)
        rt_log("stopping: snapshot failed: %s", why.text);
    else
        rt_log("stopping: snapshot at change %llu written", (unsigned long long)server.state.seq);
    char summary[300];
    robot_auth_summary(&lcm.auth, summary, sizeof summary);
    rt_log("messages %s", summary);
    if (lcm.publish_errors)
        rt_log("%d results or statuses could not be published", lcm.publish_errors);
    rec_lcm_close(&lcm);
    rec_server_close(&server);
    return rc;
}
