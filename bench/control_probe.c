/* Listens to the scene process's object lists and writes, for every object
 * the recognizer named, the time from the camera's capture of the cloud to
 * the published label (milliseconds), one a line, to the file given, until
 * SIGTERM.   control_probe OUT_FILE */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>

#include "robot/robot_lcm.h"
#include "hdpmsg_robot_object_list_t.h"

#define MAX_IDS 4096
static volatile sig_atomic_t stop;
static unsigned char named[MAX_IDS];
static FILE *out;

static void on_signal(int s)
{
    (void)s;
    stop = 1;
}

static void on_list(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_object_list_t *l, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    for (int i = 0; i < l->n; i++) {
        const hdpmsg_robot_object_t *o = &l->objects[i];
        if (o->id < 0 || o->id >= MAX_IDS || named[o->id] || o->source != HDPMSG_ROBOT_OBJECT_T_SOURCE_RECOGNIZER)
            continue;
        named[o->id] = 1;
        fprintf(out, "%.3f\n", (double)(l->published_us - l->capture_us) / 1000.0);
        fflush(out);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2 || !(out = fopen(argv[1], "w"))) {
        fprintf(stderr, "usage: %s OUT_FILE\n", argv[0]);
        return 2;
    }
    lcm_t *lcm = lcm_create(ROBOT_LCM_URL);
    if (!lcm)
        return 1;
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    hdpmsg_robot_object_list_t_subscribe(lcm, "ROBOT_OBJECTS", on_list, NULL);
    while (!stop)
        lcm_handle_timeout(lcm, 100);
    lcm_destroy(lcm);
    fclose(out);
    return 0;
}
