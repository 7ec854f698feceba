/* The commands of hdp-teacher (part of the program, not of libteacher):
 * each prints its answer on stdout, its errors through rt_log, and returns
 * the exit status. */
#ifndef TT_COMMANDS_H
#define TT_COMMANDS_H

typedef struct tt_options {
    const char *lcm_url; /* "" = LCM's default */
    int timeout_ms;      /* per reply */
    const char *key;     /* the user's key file; NULL = $HDP_KEY (robot/auth.h) */
    const char *keyring; /* NULL = $HDP_KEYRING, else the keyring beside the key */
} tt_options;

int tt_change(const tt_options *o, int op, const char *label, const char *view_path);
int tt_ask(const tt_options *o, const char *view_path);
int tt_status(const tt_options *o);
/* op: hdpmsg_fleet_request_t.OP_FORGET, OP_UNDO, OP_RENAME (new_label, else NULL). */
int tt_fleet(const tt_options *o, int op, const char *label, const char *new_label);
int tt_list(const tt_options *o);
int tt_simulate(const tt_options *o, int argc, char **argv);

#endif
