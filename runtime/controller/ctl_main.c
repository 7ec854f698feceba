/* hdp_controller: task commands over LCM, UR5e motions over CAN at 500 Hz.
 *   hdp_controller [--can NAME] [--lcm URL] [--speed F] [--duration S] [--stats FILE]
 *                  [--key FILE] [--keyring FILE]
 * --key: the controller principal's key file (default $HDP_KEY); --keyring:
 * the cell's keyring (default $HDP_KEYRING, else "keyring" beside the key). */
#include "ctl_proc.h"
#include "robot/auth.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static ctl_proc proc;

static void on_signal(int sig)
{
    (void)sig;
    proc.stop = 1;
}

static int parse(int argc, char **argv, ctl_proc_config *c, const char **key, const char **keyring)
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
            *key = v;
        else if (!strcmp(k, "--keyring"))
            *keyring = v;
        else
            return -1;
    }
    return argc % 2 == 1 && c->speed > 0 && c->speed <= 1 ? 0 : -1;
}

int main(int argc, char **argv)
{
    ctl_proc_config cfg;
    ctl_proc_config_default(&cfg);
    const char *key = NULL, *keyring = NULL;
    static char keyring_path[512];
    if (parse(argc, argv, &cfg, &key, &keyring) != 0) {
        fprintf(stderr, "usage: %s [--can NAME] [--lcm URL] [--speed F] [--duration S] [--stats FILE] "
                        "[--key FILE] [--keyring FILE]\n", argv[0]);
        return 2;
    }
    robot_auth_paths(key, keyring, &cfg.key_path, keyring_path, sizeof keyring_path);
    cfg.keyring_path = keyring_path;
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
