#include "support.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* ---- synthetic data ----------------------------------------------------- */

static uint64_t rnd(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static void syn_view(uint64_t *s, const uint32_t topics[2][10], uint32_t vocab, uint32_t draws,
                     hdp_real *hist)
{
    for (uint32_t k = 0; k < draws; k++) {
        uint32_t w = rnd(s) % 100 < 70 ? topics[rnd(s) % 2][rnd(s) % 10]
                                       : (uint32_t)(rnd(s) % vocab);
        hist[w] += 1;
    }
}

int syn_make(tp_owned_dataset *out, uint64_t seed, uint32_t categories, uint32_t views,
             uint32_t vocab, uint32_t draws)
{
    size_t nv = (size_t)categories * views;
    memset(out, 0, sizeof *out);
    out->categories = calloc(categories, sizeof *out->categories);
    out->views = calloc(nv, sizeof *out->views);
    out->ids = calloc(nv * vocab, sizeof *out->ids);
    out->counts = calloc(nv * vocab, sizeof *out->counts);
    hdp_real *hist = calloc(vocab, sizeof *hist);
    if (!out->categories || !out->views || !out->ids || !out->counts || !hist) {
        free(hist);
        tp_free_dataset(out);
        return -1;
    }
    uint64_t s = seed;
    for (uint32_t c = 0; c < categories; c++) {
        uint32_t topics[2][10];
        for (int t = 0; t < 2; t++)
            for (int i = 0; i < 10; i++)
                topics[t][i] = (uint32_t)(rnd(&s) % vocab);
        tp_category *cat = &out->categories[c];
        snprintf(cat->label, sizeof cat->label, "syn%02u", c);
        cat->n_views = views;
        cat->views = out->views + (size_t)c * views;
        for (uint32_t v = 0; v < views; v++) {
            size_t at = ((size_t)c * views + v) * vocab;
            hdp_bow *b = &out->views[(size_t)c * views + v];
            memset(hist, 0, vocab * sizeof *hist);
            syn_view(&s, (const uint32_t(*)[10])topics, vocab, draws, hist);
            b->ids = out->ids + at;
            b->counts = out->counts + at;
            b->n = 0;
            for (uint32_t w = 0; w < vocab; w++)
                if (hist[w] > 0) {
                    out->ids[at + b->n] = w;
                    out->counts[at + b->n] = hist[w];
                    b->n++;
                }
        }
    }
    free(hist);
    out->data = (tp_dataset){categories, out->categories};
    return 0;
}

/* ---- directories and configuration -------------------------------------- */

int tmp_dir(char *out, size_t bytes)
{
    snprintf(out, bytes, "/tmp/hdp-rt-XXXXXX");
    return mkdtemp(out) ? 0 : -1;
}

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

void tmp_remove(const char *dir)
{
    nftw(dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

static char cell_dir[64];

static void remove_cell(void)
{
    tmp_remove(cell_dir);
}

const char *test_key(const char *name)
{
    static char path[128];
    if (!cell_dir[0]) {
        char cmd[256];
        if (tmp_dir(cell_dir, sizeof cell_dir) != 0)
            return NULL;
        snprintf(cmd, sizeof cmd, "%s init %s && %s add %s asker ask", KEYS_BIN, cell_dir, KEYS_BIN,
                 cell_dir);
        if (system(cmd) != 0)
            return NULL;
        atexit(remove_cell);
    }
    snprintf(path, sizeof path, "%s/%s.key", cell_dir, name);
    return path;
}

void test_config(rec_config *c, const char *model_dir, uint32_t snapshot_every)
{
    rec_config_default(c);
    const char *key = test_key("recognizer");
    snprintf(c->key, sizeof c->key, "%s", key ? key : "");
    snprintf(c->model_dir, sizeof c->model_dir, "%s", model_dir);
    c->snapshot_every = snapshot_every;
    c->dedup_entries = 512;
    c->core.max_categories = 16;
    c->core.max_topics = 20;
    c->core.max_view_topics = 5;
    c->core.vocab_size = 90;
    c->core.max_view_words = 90;
    c->core.max_stored_views = 20;
    c->core.seed = 7;
}

int write_config(const char *path, const rec_config *c)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    const hdp_config *k = &c->core;
    fprintf(f, "[recognizer]\nlcm_url = %s\nmodel_dir = %s\ndictionary = %s\n", c->lcm_url,
            c->model_dir, c->dictionary);
    fprintf(f, "snapshot_every = %u\ndedup_entries = %u\n", c->snapshot_every, c->dedup_entries);
    if (c->unknown_on)
        fprintf(f, "unknown_threshold = %.17g\n", c->unknown_threshold);
    else
        fprintf(f, "unknown_threshold = off\n");
    fprintf(f, "cloud_scale = %.17g\n", c->cloud_scale);
    fprintf(f, "key = %s\nopen_asks = %d\n", c->key, c->open_asks);
    fprintf(f, "[core]\nmax_categories = %u\nmax_topics = %u\nmax_view_topics = %u\n",
            k->max_categories, k->max_topics, k->max_view_topics);
    fprintf(f, "vocab_size = %u\nmax_view_words = %u\nmax_stored_views = %u\nseed = %llu\n",
            k->vocab_size, k->max_view_words, k->max_stored_views, (unsigned long long)k->seed);
    return fclose(f);
}

/* ---- models ------------------------------------------------------------- */

int ref_init(ref_model *r, const hdp_config *cfg)
{
    size_t bytes = hdp_arena_bytes(cfg);
    size_t rounded = (bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN;
    r->arena = aligned_alloc(HDP_ARENA_ALIGN, rounded ? rounded : HDP_ARENA_ALIGN);
    r->m = NULL;
    return r->arena && hdp_init(cfg, r->arena, bytes, &r->m) == HDP_OK ? 0 : -1;
}

void ref_free(ref_model *r)
{
    free(r->arena);
    r->arena = NULL;
    r->m = NULL;
}

uint8_t *encode_model(const hdp_model *m, size_t *bytes)
{
    *bytes = hdp_encoded_bytes(m);
    uint8_t *b = malloc(*bytes ? *bytes : 1);
    size_t written = 0;
    if (b && hdp_encode(m, b, *bytes, &written) == HDP_OK && written == *bytes)
        return b;
    free(b);
    return NULL;
}

int same_model(const hdp_model *a, const hdp_model *b)
{
    size_t na, nb;
    uint8_t *ea = encode_model(a, &na), *eb = encode_model(b, &nb);
    int same = ea && eb && na == nb && memcmp(ea, eb, na) == 0;
    free(ea);
    free(eb);
    return same;
}

void make_change(rec_change *c, uint8_t op, const char *label, const hdp_bow *view,
                 int64_t client_id, int64_t request_id)
{
    memset(c, 0, sizeof *c);
    c->op = op;
    c->client_id = client_id;
    c->request_id = request_id;
    snprintf(c->label, sizeof c->label, "%s", label);
    c->n = view->n;
    memcpy(c->ids, view->ids, view->n * sizeof *c->ids);
    memcpy(c->counts, view->counts, view->n * sizeof *c->counts);
}

/* ---- processes ---------------------------------------------------------- */

int netns_enter(int argc, char **argv)
{
    if (getenv("HDP_TEST_NETNS"))
        return 0;
    /* Probe first, so a machine without namespaces gets a SKIP, not a
     * failure; without root, a user namespace may still allow one (-r). */
    const char *flags = system("unshare -n true >/dev/null 2>&1") == 0    ? "-n"
                        : system("unshare -rn true >/dev/null 2>&1") == 0 ? "-rn"
                                                                          : NULL;
    if (!flags)
        return -1;
    char **args = calloc((size_t)argc + 8, sizeof *args);
    int n = 0;
    args[n++] = "unshare";
    args[n++] = (char *)flags;
    args[n++] = "--";
    args[n++] = "sh";
    args[n++] = "-c";
    args[n++] = "ip link set lo up && ip link set lo multicast on && "
                "ip route add 224.0.0.0/4 dev lo && HDP_TEST_NETNS=1 exec \"$0\" \"$@\"";
    for (int i = 0; i < argc; i++)
        args[n++] = argv[i];
    args[n] = NULL;
    fflush(stdout);
    execvp("unshare", args);
    return -1;
}

#define MAX_STARTED 64
static pid_t started[MAX_STARTED]; /* recognizers started and not yet reaped */

static void forget(pid_t pid)
{
    for (int i = 0; i < MAX_STARTED; i++)
        if (started[i] == pid)
            started[i] = 0;
}

void rec_kill_started(void)
{
    for (int i = 0; i < MAX_STARTED; i++)
        if (started[i] > 0)
            rec_stop(started[i], SIGKILL);
}

void rec_reaped(pid_t pid)
{
    forget(pid);
}

pid_t rec_start(const char *cfg_path, const char *log_path)
{
    pid_t pid = fork();
    if (pid > 0) {
        for (int i = 0; i < MAX_STARTED; i++)
            if (started[i] == 0) {
                started[i] = pid;
                break;
            }
    }
    if (pid != 0)
        return pid;
    int fd = open(log_path, O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
    }
    execl(REC_BIN, REC_BIN, "--config", cfg_path, (char *)NULL);
    _exit(127);
}

int rec_wait_ready(tc_client *c, int timeout_ms)
{
    int saved_timeout = c->timeout_ms, saved_tries = c->tries;
    const hdpmsg_model_status_t *st;
    c->timeout_ms = 50;
    c->tries = timeout_ms / 50 + 1;
    int rc = tc_status(c, &st);
    c->timeout_ms = saved_timeout;
    c->tries = saved_tries;
    return rc;
}

int rec_stop(pid_t pid, int sig)
{
    int status = 0;
    kill(pid, sig);
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
        ;
    forget(pid);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
