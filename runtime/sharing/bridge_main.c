/* hdp-fleet-bridge: a cell's fleet channel to and from an MQTT broker over
 * TLS (bridge.h, docs/fleet.md).
 * Usage: hdp-fleet-bridge --key FILE [--keyring FILE] --fleet NAME
 *        --broker HOST:PORT --cafile FILE --mqtt-user NAME
 *        --mqtt-password-file FILE --local PRINCIPAL [--local ...] [--lcm-url URL]
 * SIGTERM or SIGINT: disconnect and exit 0. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bridge.h"
#include "log.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static int usage(void)
{
    rt_log("usage: hdp-fleet-bridge --key FILE [--keyring FILE] --fleet NAME --broker HOST:PORT "
           "--cafile FILE --mqtt-user NAME --mqtt-password-file FILE --local PRINCIPAL... "
           "[--lcm-url URL]");
    return 2;
}

/* One flag and its value into o; 0, or -1 for an unknown flag. */
static int take(fleet_bridge_opts *o, const char *flag, char *value)
{
    if (strcmp(flag, "--key") == 0)
        o->key = value;
    else if (strcmp(flag, "--keyring") == 0)
        o->keyring = value;
    else if (strcmp(flag, "--fleet") == 0)
        o->fleet = value;
    else if (strcmp(flag, "--cafile") == 0)
        o->cafile = value;
    else if (strcmp(flag, "--mqtt-user") == 0)
        o->user = value;
    else if (strcmp(flag, "--mqtt-password-file") == 0)
        o->password_file = value;
    else if (strcmp(flag, "--lcm-url") == 0)
        o->lcm_url = value;
    else if (strcmp(flag, "--local") == 0 && o->n_local < FLEET_BRIDGE_MAX_LOCAL)
        o->local[o->n_local++] = value;
    else if (strcmp(flag, "--broker") == 0) {
        char *colon = strrchr(value, ':');
        if (!colon)
            return -1;
        *colon = '\0';
        o->host = value;
        o->port = atoi(colon + 1);
    } else
        return -1;
    return 0;
}

int main(int argc, char **argv)
{
    static fleet_bridge b; /* large: the kept states */
    fleet_bridge_opts o;
    char why[200];
    memset(&o, 0, sizeof o);
    rt_log_init("fleet-bridge");
    for (int i = 1; i < argc; i += 2)
        if (i + 1 >= argc || take(&o, argv[i], argv[i + 1]) != 0)
            return usage();
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    if (fleet_bridge_open(&b, &o, why) != 0) {
        rt_log("cannot start: %s", why);
        fleet_bridge_close(&b);
        return 1;
    }
    rt_log("bridging fleet %s: LCM <-> mqtts://%s:%d as %s", o.fleet, o.host, o.port, o.user);
    char said[200] = "";
    while (!stop_requested) {
        if (fleet_bridge_serve(&b, 100) != 0) {
            rt_log("LCM failed; stopping");
            break;
        }
        if (strcmp(said, b.last_error) != 0) { /* each new trouble once */
            rt_log("%s", b.last_error);
            snprintf(said, sizeof said, "%s", b.last_error);
        }
    }
    rt_log("stopping: %llu states up, %llu down, %llu refused, %llu sent again for syncs",
           (unsigned long long)b.up, (unsigned long long)b.down, (unsigned long long)b.refused,
           (unsigned long long)b.resent);
    fleet_bridge_close(&b);
    return 0;
}
