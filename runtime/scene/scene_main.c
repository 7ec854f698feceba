/* hdp_scene: scene clouds -> objects -> recognizer, over LCM.
 *   hdp_scene [--lcm URL] [--cloud-lcm URL] [--timeout S] [--look-margin NATS] [--look-timeout S]
 *             [--teach-side 0|1] [--commit-margin NATS] [--commit-confidence P] [--key FILE] [--keyring FILE]
 * --look-margin: a first view whose best category leads the second by less
 * is ambiguous and gets a second look from the side camera (0: never);
 * --look-timeout: a look not answered by then is named from the first view;
 * --teach-side 1: a view the user teaches or corrects is taught from the side
 * camera too (0: the main camera's only);
 * --commit-margin: a fused answer leading the second category by less is not
 * given: the object is unknown and the robot asks (0: always named);
 * --commit-confidence: the rule that replaces it (default 0.6461): an answer no
 * view was this sure of (result_t.confidence, a calibrated probability) is
 * not given, and a first view less sure gets a second look (0: the margin
 * rule). */
#include "scene_proc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static scene_proc proc;

static void on_signal(int sig)
{
    (void)sig;
    proc.stop = 1;
}

int main(int argc, char **argv)
{
    scene_proc_config cfg;
    scene_proc_config_default(&cfg);
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--lcm"))
            cfg.lcm_url = argv[i + 1];
        else if (!strcmp(argv[i], "--cloud-lcm"))
            cfg.cloud_url = argv[i + 1];
        else if (!strcmp(argv[i], "--timeout"))
            cfg.result_timeout_s = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--look-margin"))
            cfg.look_margin_nats = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--look-timeout"))
            cfg.look_timeout_s = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--commit-margin"))
            cfg.commit_margin_nats = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--commit-confidence"))
            cfg.commit_confidence = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--teach-side"))
            cfg.teach_side_view = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--key"))
            cfg.key = argv[i + 1];
        else if (!strcmp(argv[i], "--keyring"))
            cfg.keyring = argv[i + 1];
        else
            argc = 0;
    }
    if (argc % 2 != 1 || !(cfg.look_margin_nats >= 0) || !(cfg.look_timeout_s > 0) ||
        !(cfg.commit_margin_nats >= 0) || !(cfg.commit_confidence >= 0 && cfg.commit_confidence < 1)) {
        fprintf(stderr, "usage: %s [--lcm URL] [--cloud-lcm URL] [--timeout S] [--look-margin NATS >= 0] "
                        "[--look-timeout S > 0] [--teach-side 0|1] [--commit-margin NATS >= 0] [--commit-confidence 0..1) "
                        "[--key FILE] [--keyring FILE]\n", argv[0]);
        return 2;
    }
    char err[256] = "";
    if (scene_proc_open(&proc, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "hdp_scene: %s\n", err);
        scene_proc_close(&proc);
        return 1;
    }
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    scene_proc_run(&proc);
    scene_proc_close(&proc);
    return 0;
}
