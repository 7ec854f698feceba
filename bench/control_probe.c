/* Listens to the scene process's object lists and writes, for every object
 * the robot answered for (named by the recognizer, or "what is this?"), the
 * product's part (the cloud's publishing to the list's, ms: segmentation,
 * features, the recognizer's answers, a second look when there was one) and
 * the whole (the camera's capture to the list's, ms), two to a line, to
 * OUT_FILE; and for every camera frame listed, the sim camera's render (its
 * capture to its publishing, ms) to RENDER_FILE; until SIGTERM.
 *   control_probe OUT_FILE RENDER_FILE */
#define _GNU_SOURCE
#include <lcm/lcm.h>
#include <signal.h>
#include <stdio.h>

#include "robot/robot_lcm.h"
#include "hdpmsg_robot_object_list_t.h"

#define MAX_IDS 4096
static volatile sig_atomic_t stop;
static unsigned char answered[MAX_IDS];
static FILE *out, *render;
static int32_t last_frame;

static void on_signal(int s)
{
    (void)s;
    stop = 1;
}

static int is_answer(int8_t source)
{
    return source == HDPMSG_ROBOT_OBJECT_T_SOURCE_RECOGNIZER || source == HDPMSG_ROBOT_OBJECT_T_SOURCE_UNKNOWN;
}

static void on_list(const lcm_recv_buf_t *rb, const char *ch, const hdpmsg_robot_object_list_t *l, void *u)
{
    (void)rb;
    (void)ch;
    (void)u;
    if (l->cloud_published_us <= 0)
        return; /* no camera frame behind it */
    if (l->frame != last_frame) {
        last_frame = l->frame;
        fprintf(render, "%.3f\n", (double)(l->cloud_published_us - l->capture_us) / 1000.0);
        fflush(render);
    }
    for (int i = 0; i < l->n; i++) {
        const hdpmsg_robot_object_t *o = &l->objects[i];
        if (o->id < 0 || o->id >= MAX_IDS || answered[o->id] || !is_answer(o->source))
            continue;
        answered[o->id] = 1;
        fprintf(out, "%.3f %.3f\n", (double)(l->published_us - l->cloud_published_us) / 1000.0,
                (double)(l->published_us - l->capture_us) / 1000.0);
        fflush(out);
    }
}

int main(int argc, char **argv)
{
    if (argc != 3 || !(out = fopen(argv[1], "w")) || !(render = fopen(argv[2], "w"))) {
        fprintf(stderr, "usage: %s OUT_FILE RENDER_FILE\n", argv[0]);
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
    fclose(render);
    return 0;
}
