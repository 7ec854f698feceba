/* hdp-teacher: the command-line and simulated user of the recognizer.
 *
 *   hdp-teacher [--lcm-url URL] [--timeout-ms MS] [--key FILE] [--keyring FILE] COMMAND
 *     teach LABEL VIEW        VIEW: a .pcd cloud or a bag-of-words file
 *     correct LABEL VIEW
 *     ask VIEW
 *     status
 *     forget LABEL | undo LABEL | rename LABEL NEW | list     what the robot knows (issue 31)
 *     simulate BOW.tsv [--seed N] [--trace] [--inproc CONFIG-FLAGS...]
 *
 * simulate runs the open-ended simulated teacher (runtime/teacher/protocol.h)
 * over LCM against a running recognizer, or with --inproc against a model in
 * this process configured by the recognizer's flags (--config, --core-config,
 * --set core.KEY=VALUE). Requests are sealed with the key file (--key, else
 * $HDP_KEY; the keyring beside it names the recognizer: docs/security.md).
 * Exit status: 0 ok, 1 refused, 2 usage, 3 no reply. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "log.h"

static int usage(void)
{
    rt_log("usage: hdp-teacher [--lcm-url URL] [--timeout-ms MS] [--key FILE] [--keyring FILE] "
           "teach LABEL VIEW | correct LABEL VIEW | ask VIEW | status | forget LABEL | undo LABEL | "
           "rename LABEL NEW | list | "
           "simulate BOW.tsv [--seed N] [--trace] [--inproc FLAGS...]");
    return 2;
}

int main(int argc, char **argv)
{
    tt_options o = {"", 2000, NULL, NULL};
    int i = 1;
    rt_log_init("teacher");
    for (; i + 1 < argc && strncmp(argv[i], "--", 2) == 0; i += 2) {
        if (strcmp(argv[i], "--lcm-url") == 0)
            o.lcm_url = argv[i + 1];
        else if (strcmp(argv[i], "--timeout-ms") == 0)
            o.timeout_ms = atoi(argv[i + 1]);
        else if (strcmp(argv[i], "--key") == 0)
            o.key = argv[i + 1];
        else if (strcmp(argv[i], "--keyring") == 0)
            o.keyring = argv[i + 1];
        else
            return usage();
    }
    if (i >= argc)
        return usage();
    const char *cmd = argv[i];
    int rest = argc - i - 1;
    char **args = argv + i + 1;
    if (strcmp(cmd, "teach") == 0 && rest == 2)
        return tt_change(&o, 1, args[0], args[1]);
    if (strcmp(cmd, "correct") == 0 && rest == 2)
        return tt_change(&o, 3, args[0], args[1]);
    if (strcmp(cmd, "ask") == 0 && rest == 1)
        return tt_ask(&o, args[0]);
    if (strcmp(cmd, "status") == 0 && rest == 0)
        return tt_status(&o);
    if (strcmp(cmd, "forget") == 0 && rest == 1)
        return tt_fleet(&o, 1, args[0], NULL);
    if (strcmp(cmd, "undo") == 0 && rest == 1)
        return tt_fleet(&o, 2, args[0], NULL);
    if (strcmp(cmd, "rename") == 0 && rest == 2)
        return tt_fleet(&o, 3, args[0], args[1]);
    if (strcmp(cmd, "list") == 0 && rest == 0)
        return tt_list(&o);
    if (strcmp(cmd, "simulate") == 0 && rest >= 1)
        return tt_simulate(&o, rest, args);
    return usage();
}
