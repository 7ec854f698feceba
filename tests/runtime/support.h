/* Helpers of the runtime tests: synthetic bags of words, temporary model
 * directories, in-process reference models, recognizer processes and the
 * private network namespace. */
#ifndef RT_TEST_SUPPORT_H
#define RT_TEST_SUPPORT_H

#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "bowfile.h"
#include "change.h"
#include "client.h"
#include "config.h"

/* Synthetic views, documented as such: category c draws `draws` key-points,
 * each from one of its two topics (10 random words of V each) with
 * probability 0.7, else a uniform word; counts are the draws per word. The
 * topic mixtures are known, so categories are learnable but overlap. */
int syn_make(tp_owned_dataset *out, uint64_t seed, uint32_t categories, uint32_t views,
             uint32_t vocab, uint32_t draws);

/* A fresh directory under /tmp; removed (recursively) by tmp_remove. */
int tmp_dir(char *out, size_t bytes);
void tmp_remove(const char *dir);

/* The tests' cell of principals (hdp-keys init, and "asker", who may only
 * ask), made on first use in a temporary directory removed at exit: the
 * path of name's key file in it (the keyring is beside it). */
const char *test_key(const char *name);

/* The test configuration: small and quick, written as an INI file at path
 * so the recognizer and the in-process reference read the same settings. */
void test_config(rec_config *c, const char *model_dir, uint32_t snapshot_every);
int write_config(const char *path, const rec_config *c);

/* A model with its arena. */
typedef struct ref_model {
    void *arena;
    hdp_model *m;
} ref_model;
int ref_init(ref_model *r, const hdp_config *cfg);
void ref_free(ref_model *r);
/* hdp_encode of m into a malloc'ed buffer (*bytes); NULL on failure. */
uint8_t *encode_model(const hdp_model *m, size_t *bytes);
/* 1 when both models encode to the same bytes. */
int same_model(const hdp_model *a, const hdp_model *b);

/* Fills c as a change of the given op from view. */
void make_change(rec_change *c, uint8_t op, const char *label, const hdp_bow *view,
                 int64_t client_id, int64_t request_id);

/* ---- processes (multi-process tests) ------------------------------------ */

/* Re-executes the test under `unshare -n` with loopback multicast set up,
 * unless it already runs there. 0 inside the namespace; -1 when one cannot
 * be made (the caller SKIPs). */
int netns_enter(int argc, char **argv);

/* Starts the recognizer with --config cfg_path (log to log_path); its pid. */
pid_t rec_start(const char *cfg_path, const char *log_path);
/* Polls status until the recognizer answers (up to timeout_ms); 0 or -1. */
int rec_wait_ready(tc_client *c, int timeout_ms);
/* Sends sig to pid and waits for it; its exit status (128 + signal when killed). */
int rec_stop(pid_t pid, int sig);
/* A started pid the caller reaped itself (waitpid). */
void rec_reaped(pid_t pid);
/* SIGKILLs and reaps every recognizer started and not stopped: run after each
 * test, so a failed test leaves no process behind to answer the next one. */
void rec_kill_started(void);

#endif
