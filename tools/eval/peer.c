#include "peer.h"

#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

/* ---- the pipe learner ---------------------------------------------------- */

int ev_peer_start(ev_peer *p, char *const argv[])
{
    int sv[2];
    memset(p, 0, sizeof *p);
    p->fd = -1;
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
        snprintf(p->err, sizeof p->err, "socketpair: %s", strerror(errno));
        return -1;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, sv[1], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&fa, sv[1], STDOUT_FILENO);
    int rc = posix_spawn(&p->pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(sv[1]);
    if (rc != 0) {
        snprintf(p->err, sizeof p->err, "cannot start %s: %s", argv[0], strerror(rc));
        close(sv[0]);
        p->pid = 0;
        return -1;
    }
    p->fd = sv[0];
    return 0;
}

void ev_peer_stop(ev_peer *p)
{
    if (p->fd >= 0)
        close(p->fd);
    if (p->pid > 0)
        waitpid(p->pid, NULL, 0);
    free(p->in);
    free(p->req);
    p->in = p->req = NULL;
    p->fd = -1;
    p->pid = 0;
}

/* Why the server stopped answering: its exit status (it is waited for). */
static void peer_gone(ev_peer *p, const char *what)
{
    int status = 0;
    pid_t pid = p->pid;
    if (pid > 0 && waitpid(pid, &status, 0) == pid) {
        p->pid = 0;
        if (WIFEXITED(status))
            snprintf(p->err, sizeof p->err, "the peer (pid %d) %s: it exited with status %d", (int)pid, what,
                     WEXITSTATUS(status));
        else
            snprintf(p->err, sizeof p->err, "the peer (pid %d) %s: killed by signal %d", (int)pid, what,
                     WTERMSIG(status));
    } else {
        snprintf(p->err, sizeof p->err, "the peer %s", what);
    }
}

static int req_add(ev_peer *p, const char *s, size_t n)
{
    if (p->req_len + n + 1 > p->req_cap) {
        size_t cap = p->req_cap ? 2 * p->req_cap : 4096;
        while (cap < p->req_len + n + 1)
            cap *= 2;
        char *q = realloc(p->req, cap);
        if (!q)
            return -1;
        p->req = q;
        p->req_cap = cap;
    }
    memcpy(p->req + p->req_len, s, n);
    p->req_len += n;
    return 0;
}

static int req_str(ev_peer *p, const char *s)
{
    return req_add(p, s, strlen(s));
}

/* "\tID:COUNT ID:COUNT ..." (counts exact: %.9g round-trips a float). */
static int req_view(ev_peer *p, const hdp_bow *v)
{
    char pair[64];
    int rc = req_str(p, "\t");
    for (uint32_t k = 0; rc == 0 && k < v->n; k++) {
        int n = snprintf(pair, sizeof pair, "%s%u:%.17g", k ? " " : "", v->ids[k], (double)v->counts[k]);
        rc = req_add(p, pair, (size_t)n);
    }
    return rc;
}

/* A label can travel in a field: no tab, no line break, not empty. */
static int label_ok(ev_peer *p, const char *label)
{
    if (label[0] && !strpbrk(label, "\t\r\n"))
        return 0;
    snprintf(p->err, sizeof p->err, "label '%s' cannot be sent to the peer (empty, or a tab or line break)", label);
    return -1;
}

/* Sends p->req and a newline, reads one reply line into p->reply. */
static int exchange(ev_peer *p)
{
    if (p->fd < 0) {
        snprintf(p->err, sizeof p->err, "the peer is not running");
        return -1;
    }
    if (req_str(p, "\n") != 0) {
        snprintf(p->err, sizeof p->err, "out of memory");
        return -1;
    }
    for (size_t off = 0; off < p->req_len;) {
        ssize_t n = send(p->fd, p->req + off, p->req_len - off, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            peer_gone(p, "stopped reading");
            return -1;
        }
        off += (size_t)n;
    }
    for (;;) {
        char *nl = p->in_len ? memchr(p->in, '\n', p->in_len) : NULL;
        if (nl) {
            size_t n = (size_t)(nl - p->in);
            snprintf(p->reply, sizeof p->reply, "%.*s", (int)n, p->in);
            memmove(p->in, nl + 1, p->in_len - n - 1);
            p->in_len -= n + 1;
            if (n >= sizeof p->reply) {
                snprintf(p->err, sizeof p->err, "the peer's reply is longer than %zu bytes", sizeof p->reply - 1);
                return -1;
            }
            return 0;
        }
        if (p->in_len + 4096 > p->in_cap) {
            char *q = realloc(p->in, p->in_cap + 8192);
            if (!q) {
                snprintf(p->err, sizeof p->err, "out of memory");
                return -1;
            }
            p->in = q;
            p->in_cap += 8192;
        }
        ssize_t n = recv(p->fd, p->in + p->in_len, p->in_cap - p->in_len, 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            peer_gone(p, "closed its output before replying");
            return -1;
        }
        p->in_len += (size_t)n;
    }
}

/* Sends the request, then checks that the reply is `want` or starts with
 * `want` and a tab; the rest (after the tab) in *rest. */
static int call(ev_peer *p, const char *op, const char *want, const char **rest)
{
    if (exchange(p) != 0)
        return -1;
    size_t n = strlen(want);
    if (strncmp(p->reply, "error\t", 6) == 0) {
        snprintf(p->err, sizeof p->err, "the peer refused %s: %s", op, p->reply + 6);
        return -1;
    }
    if (strncmp(p->reply, want, n) != 0 || (rest ? p->reply[n] != '\t' || !p->reply[n + 1] : p->reply[n] != '\0')) {
        snprintf(p->err, sizeof p->err, "malformed reply to %s: '%.200s' (expected '%s%s')", op, p->reply, want,
                 rest ? "\\t..." : "");
        return -1;
    }
    if (rest)
        *rest = p->reply + n + 1;
    return 0;
}

int ev_peer_reset(ev_peer *p, uint64_t seed, uint32_t vocab)
{
    char line[80];
    snprintf(line, sizeof line, "reset\t%llu\t%u", (unsigned long long)seed, vocab);
    p->req_len = 0;
    return req_str(p, line) == 0 ? call(p, "reset", "ok", NULL) : -1;
}

static int teach_like(ev_peer *p, const char *op, const char *label, const hdp_bow *view)
{
    p->req_len = 0;
    if (label_ok(p, label) != 0)
        return -1;
    if (req_str(p, op) || req_str(p, "\t") || req_str(p, label) || req_view(p, view)) {
        snprintf(p->err, sizeof p->err, "out of memory");
        return -1;
    }
    return call(p, op, "ok", NULL);
}

int ev_peer_teach(ev_peer *p, const char *label, const hdp_bow *view)
{
    return teach_like(p, "teach", label, view);
}

int ev_peer_correct(ev_peer *p, const char *label, const hdp_bow *view)
{
    return teach_like(p, "correct", label, view);
}

int ev_peer_ask(ev_peer *p, const hdp_bow *view, char best[HDP_LABEL_MAX])
{
    const char *label;
    p->req_len = 0;
    if (req_str(p, "ask") || req_view(p, view)) {
        snprintf(p->err, sizeof p->err, "out of memory");
        return -1;
    }
    if (call(p, "ask", "best", &label) != 0)
        return -1;
    if (strlen(label) >= HDP_LABEL_MAX || strchr(label, '\t')) {
        snprintf(p->err, sizeof p->err, "malformed reply to ask: label '%.200s' (one field, < %d bytes)", label,
                 HDP_LABEL_MAX);
        return -1;
    }
    strcpy(best, label);
    return 0;
}

int ev_peer_stored(ev_peer *p, double *mean)
{
    const char *text;
    char *end;
    p->req_len = 0;
    if (req_str(p, "stored") != 0 || call(p, "stored", "stored", &text) != 0)
        return -1;
    *mean = strtod(text, &end);
    if (end == text || *end || !(*mean >= 0)) {
        snprintf(p->err, sizeof p->err, "malformed reply to stored: '%.200s' (expected a mean >= 0)", text);
        return -1;
    }
    return 0;
}

/* ---- the peer's options -------------------------------------------------- */

const char ev_peer_usage[] =
    "  method " EV_PEER_KEY " (named in --methods, not in all): the lab's gensim Local-HDP,\n"
    "                   run by tools/eval/gensim_learner.py in the project's venv (tools/pyenv)\n"
    "  --peer-python PATH --peer-server PATH   another python or server for it\n";

int ev_peer_parse_option(ev_peer_options *o, const char *runs_flag, int argc, char **argv, int *i)
{
    if (*i + 1 >= argc)
        return 0;
    const char *a = argv[*i], *v = argv[*i + 1];
    if (!strcmp(a, "--peer-python"))
        o->python = v;
    else if (!strcmp(a, "--peer-server"))
        o->server = v;
    else if (!strcmp(a, runs_flag)) {
        char *end;
        unsigned long n = strtoul(v, &end, 10);
        if (end == v || *end || n == 0 || n > UINT32_MAX)
            return -1;
        o->runs = (uint32_t)n;
    } else
        return 0;
    (*i)++;
    return 1;
}

/* The source tree: the parent of the folder of this program (build/..). */
static void source_root(char *dir, size_t bytes)
{
    ssize_t n = readlink("/proc/self/exe", dir, bytes - 1);
    dir[n > 0 ? n : 0] = '\0';
    for (int up = 0; up < 2; up++) {
        char *slash = strrchr(dir, '/');
        if (slash)
            *slash = '\0';
    }
}

/* The first line that `root/tools/pyenv` prints (the venv's python). */
static int pyenv_python(const char *root, char *out, size_t bytes, char *err, size_t err_bytes)
{
    char cmd[PATH_MAX + 32];
    snprintf(cmd, sizeof cmd, "'%s/tools/pyenv'", root);
    FILE *f = popen(cmd, "r");
    int ok = f && fgets(out, (int)bytes, f) != NULL;
    int status = f ? pclose(f) : -1;
    out[strcspn(out, "\n")] = '\0';
    if (!ok || status != 0 || !out[0]) {
        snprintf(err, err_bytes, "%s failed (status %d): give --peer-python", cmd, status);
        return -1;
    }
    return 0;
}

int ev_peer_prepare(ev_peer_options *o, char *err, size_t err_bytes)
{
    static char python[PATH_MAX], server[PATH_MAX + 64];
    char root[PATH_MAX];
    source_root(root, sizeof root);
    if (!o->server) {
        snprintf(server, sizeof server, "%s/tools/eval/gensim_learner.py", root);
        o->server = server;
    }
    if (access(o->server, R_OK) != 0) {
        snprintf(err, err_bytes, "peer server %s: %s", o->server, strerror(errno));
        return -1;
    }
    if (!o->python) {
        if (pyenv_python(root, python, sizeof python, err, err_bytes) != 0)
            return -1;
        o->python = python;
    }
    ev_learner l;
    hdp_config cfg = {.seed = 1, .vocab_size = 1};
    int rc = ev_learner_open(&l, &cfg, o);
    if (rc != 0)
        snprintf(err, err_bytes, "%s %s: %s", o->python, o->server, l.err);
    ev_learner_close(&l);
    return rc;
}

/* ---- either learner ------------------------------------------------------ */

static int count_view(ev_learner *l, const char *label, int correction)
{
    uint32_t i = 0;
    while (i < l->n_cats && strcmp(l->cats[i].label, label) != 0)
        i++;
    if (i == l->n_cats) {
        struct ev_category_count *c = realloc(l->cats, (l->n_cats + 1) * sizeof *c);
        if (!c)
            return -1;
        l->cats = c;
        memset(&c[i], 0, sizeof c[i]);
        snprintf(c[i].label, HDP_LABEL_MAX, "%s", label);
        l->n_cats++;
    }
    l->cats[i].taught++;
    l->cats[i].corrections += (uint32_t)correction;
    return 0;
}

static int peer_teach(void *user, const char *label, const hdp_bow *view)
{
    ev_learner *l = user;
    return ev_peer_teach(&l->peer, label, view) == 0 ? count_view(l, label, 0) : -1;
}

static int peer_correct(void *user, const char *label, const hdp_bow *view)
{
    ev_learner *l = user;
    return ev_peer_correct(&l->peer, label, view) == 0 ? count_view(l, label, 1) : -1;
}

static int peer_ask(void *user, const hdp_bow *view, char best[HDP_LABEL_MAX])
{
    return ev_peer_ask(&((ev_learner *)user)->peer, view, best);
}

static int peer_stored(void *user, double *mean)
{
    return ev_peer_stored(&((ev_learner *)user)->peer, mean);
}

int ev_learner_open(ev_learner *l, const hdp_config *cfg, const ev_peer_options *peer)
{
    memset(l, 0, sizeof *l);
    l->peer.fd = -1;
    l->is_peer = peer != NULL;
    if (peer) {
        char *argv[] = {(char *)peer->python, (char *)peer->server, NULL};
        l->L = (tp_learner){l, peer_teach, peer_correct, peer_ask, peer_stored};
        int rc = ev_peer_start(&l->peer, argv);
        if (rc == 0)
            rc = ev_peer_reset(&l->peer, cfg->seed, cfg->vocab_size);
        if (rc != 0)
            snprintf(l->err, sizeof l->err, "%s", l->peer.err);
        return rc;
    }
    hdp_status st = ev_model_init(&l->em, cfg);
    if (st == HDP_OK && tp_inproc_init(&l->inproc, l->em.m) != 0)
        st = HDP_ERR_NULL;
    if (st != HDP_OK) {
        snprintf(l->err, sizeof l->err, "%s", hdp_status_str(st));
        return -1;
    }
    l->inproc.aic_taught = 1; /* the paper's stored instances, whatever the core's ring holds */
    tp_inproc_learner(&l->inproc, &l->L);
    return 0;
}

void ev_learner_close(ev_learner *l)
{
    if (l->is_peer) {
        ev_peer_stop(&l->peer);
    } else {
        tp_inproc_free(&l->inproc);
        ev_model_free(&l->em);
    }
    free(l->cats);
    l->cats = NULL;
}

uint32_t ev_learner_categories(const ev_learner *l)
{
    return l->is_peer ? l->n_cats : hdp_num_categories(l->em.m);
}

int ev_learner_category(const ev_learner *l, uint32_t i, char label[HDP_LABEL_MAX], uint32_t *stored,
                        uint32_t *taught, uint32_t *corrections)
{
    if (l->is_peer) {
        if (i >= l->n_cats)
            return -1;
        snprintf(label, HDP_LABEL_MAX, "%s", l->cats[i].label);
        *stored = *taught = l->cats[i].taught;
        *corrections = l->cats[i].corrections;
        return 0;
    }
    hdp_category_info info;
    if (hdp_category(l->em.m, i, &info) != HDP_OK)
        return -1;
    snprintf(label, HDP_LABEL_MAX, "%s", info.label);
    *stored = info.views_stored;
    *taught = info.views_taught;
    *corrections = info.corrections;
    return 0;
}

const char *ev_learner_error(const ev_learner *l)
{
    if (l->is_peer)
        return l->peer.err[0] ? l->peer.err : l->err;
    return l->inproc.last != HDP_OK ? hdp_status_str(l->inproc.last) : l->err;
}
