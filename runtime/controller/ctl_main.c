/* hdp_controller: task commands over LCM, UR5e motions over CAN at 500 Hz.
 *   hdp_controller [--can NAME] [--lcm URL] [--speed F] [--duration S] [--stats FILE]
 *                  [--key FILE] [--keyring FILE] */
#include "ctl_proc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static ctl_proc proc;

static void on_signal(int sig)
{
    (void)sig;
    proc.stop = 1;
}

static int parse(int argc, char **argv, ctl_proc_config *c)
{
    for (int i = 1; i + 1 < argc; i += 2) {
        const char *k = argv[i], *v = argv[i + 1];
        if (!strcmp(k, "--can"))
            c->can_bus = v;
        else if (!strcmp(k, "--lcm"))
            c->lcm_url = v;
        else if (!strcmp(k, "--speed"))
            c->speed = atof(v);
        else if (!strcmp(k, "--duration"))
            c->duration_s = atof(v);
        else if (!strcmp(k, "--stats"))
            c->stats_path = v;
        else if (!strcmp(k, "--key"))
            c->key = v;
        else if (!strcmp(k, "--keyring"))
            c->keyring = v;
        else
            return -1;
    }
    return argc % 2 == 1 && c->speed > 0 && c->speed <= 1 ? 0 : -1;
}

int main(int argc, char **argv)
{
    ctl_proc_config cfg;
    ctl_proc_config_default(&cfg);
    if (parse(argc, argv, &cfg) != 0) {
        fprintf(stderr, "usage: %s [--can NAME] [--lcm URL] [--speed F] [--duration S] [--stats FILE] "
                        "[--key FILE] [--keyring FILE]\n", argv[0]);
        return 2;
    }
    char err[256] = "";
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    if (ctl_proc_open(&proc, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hdp_controller: %s\n", err);
        ctl_proc_close(&proc);
        return 1;
    }
    ctl_proc_run(&proc);
    ctl_proc_close(&proc);
    return 0;
}
