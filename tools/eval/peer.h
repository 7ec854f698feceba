/* Learners for the evaluation tools: a libhdp model in this process, or an
 * external learner (a subprocess speaking a line protocol over a socket
 * pair; the lab's gensim Local-HDP, tools/eval/gensim_learner.py, whose
 * docstring is the protocol), both behind the open-ended protocol's
 * tp_learner callbacks, which offline cross-validation uses too. */
#ifndef EV_PEER_H
#define EV_PEER_H

#include <stdint.h>
#include <sys/types.h>

#include "evaldata.h"
#include "learners.h"

/* ---- the pipe learner ---------------------------------------------------- */

typedef struct ev_peer {
    pid_t pid;                /* 0 when not running */
    int fd;                   /* our end of the socket pair */
    char *in;                 /* received bytes not yet consumed */
    size_t in_len, in_cap;
    char *req;                /* the request being sent */
    size_t req_len, req_cap;
    char reply[4096];         /* the last reply line */
    char err[512];            /* why the last call failed */
} ev_peer;

/* Starts argv[0] with argv (stdin and stdout on the socket pair, stderr
 * ours); 0, or -1 with p->err filled. */
int ev_peer_start(ev_peer *p, char *const argv[]);
/* Closes our end (the server sees end of input), waits for the process. */
void ev_peer_stop(ev_peer *p);
/* A fresh learner: word ids below vocab, seed for its random starts. */
int ev_peer_reset(ev_peer *p, uint64_t seed, uint32_t vocab);
int ev_peer_teach(ev_peer *p, const char *label, const hdp_bow *view);
int ev_peer_correct(ev_peer *p, const char *label, const hdp_bow *view);
int ev_peer_ask(ev_peer *p, const hdp_bow *view, char best[HDP_LABEL_MAX]);
int ev_peer_stored(ev_peer *p, double *mean);

/* ---- the peer's options -------------------------------------------------- */

#define EV_PEER_KEY "gensim_local_hdp"

typedef struct ev_peer_options {
    const char *python;       /* NULL: the project's venv, from tools/pyenv */
    const char *server;       /* NULL: tools/eval/gensim_learner.py */
    uint32_t runs;            /* permutations or experiments; 0: as many as the C methods */
} ev_peer_options;

/* argv[*i] if it is --peer-python, --peer-server or runs_flag: 1 consumed,
 * 0 not a peer option, -1 bad value. */
int ev_peer_parse_option(ev_peer_options *o, const char *runs_flag, int argc, char **argv, int *i);
extern const char ev_peer_usage[];
/* Resolves the defaults (runs tools/pyenv, which makes the venv once) and
 * starts and stops one server, so a peer that cannot run is refused before
 * any work: 0, or -1 with err filled. */
int ev_peer_prepare(ev_peer_options *o, char *err, size_t err_bytes);

/* ---- either learner ------------------------------------------------------ */

typedef struct ev_learner {
    int is_peer;
    ev_model em;              /* the libhdp model, when not the peer */
    tp_inproc inproc;
    ev_peer peer;
    tp_learner L;             /* the callbacks */
    /* the categories taught, in order of their first teach (the peer's; a
     * libhdp model answers from its own) */
    struct ev_category_count {
        char label[HDP_LABEL_MAX];
        uint32_t taught, corrections;
    } *cats;
    uint32_t n_cats;
    char err[512];            /* why the last call failed */
} ev_learner;

/* Opens the libhdp model of cfg, or (peer != NULL) a peer server reset with
 * (cfg->seed, cfg->vocab_size); 0, or -1 with l->err filled. */
int ev_learner_open(ev_learner *l, const hdp_config *cfg, const ev_peer_options *peer);
void ev_learner_close(ev_learner *l);
/* Categories learned, and category i's counts (views stored = taught for the
 * peer, which keeps every view). */
uint32_t ev_learner_categories(const ev_learner *l);
int ev_learner_category(const ev_learner *l, uint32_t i, char label[HDP_LABEL_MAX], uint32_t *stored,
                        uint32_t *taught, uint32_t *corrections);
/* The last failure's reason (the core's status text, or the peer's). */
const char *ev_learner_error(const ev_learner *l);

#endif
