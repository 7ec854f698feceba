/* hdp_sim: the MuJoCo work cell driven over CAN, publishing over LCM.
 *   hdp_sim [--inventory F] [--can NAME] [--lcm URL] [--cloud-lcm URL] [--camera-hz F]
 *           [--size WxH] [--duration S] [--side-camera 0|1] [--key FILE] [--keyring FILE]
 * --key: the sim (drives) principal's key file (default $HDP_KEY); --keyring:
 * the cell's keyring (default $HDP_KEYRING, else "keyring" beside the key).
 * --camera-hz 0: no camera (no clouds published), for a machine too slow to
 * ray-cast, as the emulated test guest (tests/field/test_guest.sh). */
#include "sim_proc.h"
#include "robot/auth.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static sim_proc proc;

static void on_signal(int sig)
{
    (void)sig;
    proc.stop = 1;
}

/* MuJoCo's warnings go to stderr, not to a MUJOCO_LOG.TXT in the working folder. */
static void on_mujoco_warning(const char *msg)
{
    fprintf(stderr, "hdp_sim: MuJoCo: %s\n", msg);
}

static int parse(int argc, char **argv, sim_proc_config *c, const char **key, const char **keyring)
{
    for (int i = 1; i + 1 < argc; i += 2) {
        const char *k = argv[i], *v = argv[i + 1];
        if (!strcmp(k, "--inventory"))
            c->inventory = v;
        else if (!strcmp(k, "--can"))
            c->can_bus = v;
        else if (!strcmp(k, "--lcm"))
            c->lcm_url = v;
        else if (!strcmp(k, "--cloud-lcm"))
            c->cloud_url = v;
        else if (!strcmp(k, "--camera-hz"))
            c->camera_hz = atof(v);
        else if (!strcmp(k, "--size"))
            sscanf(v, "%ux%u", &c->width_px, &c->height_px);
        else if (!strcmp(k, "--duration"))
            c->duration_s = atof(v);
        else if (!strcmp(k, "--side-camera"))
            c->side_camera = atoi(v);
        else if (!strcmp(k, "--key"))
            *key = v;
        else if (!strcmp(k, "--keyring"))
            *keyring = v;
        else
            return -1;
    }
    return argc % 2 == 1 && c->camera_hz >= 0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    sim_proc_config cfg;
    sim_proc_config_default(&cfg);
    const char *key = NULL, *keyring = NULL;
    static char keyring_path[512];
    if (parse(argc, argv, &cfg, &key, &keyring) != 0) {
        fprintf(stderr, "usage: %s [--inventory F] [--can NAME] [--lcm URL] [--cloud-lcm URL] "
                        "[--camera-hz F] [--size WxH] [--duration S] [--side-camera 0|1] [--key FILE] "
                        "[--keyring FILE]\n", argv[0]);
        return 2;
    }
    robot_auth_paths(key, keyring, &cfg.key_path, keyring_path, sizeof keyring_path);
    cfg.keyring_path = keyring_path;
    mju_user_warning = on_mujoco_warning;
    char err[512] = "";
    if (sim_proc_open(&proc, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hdp_sim: %s\n", err);
        sim_proc_close(&proc);
        return 1;
    }
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    sim_proc_run(&proc);
    sim_proc_close(&proc);
    return 0;
}
