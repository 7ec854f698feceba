/* libFuzzer target: every LCM message type a robot-side process or the
 * teacher subscribes to, through its lcm-gen C decoder exactly as the
 * generated subscription stub calls it (zeroed struct, decode, the handler,
 * decode_cleanup), with a handler that reads what the processes' handlers
 * read (strings with %s, the n-element arrays, the teacher's copy).
 * Input: one byte choosing the type (index into `types` mod its count),
 * then the message bytes as they arrive on the channel. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdpmsg_model_status_t.h"
#include "hdpmsg_result_t.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_task_status_t.h"
#include "hdpmsg_robot_teach_t.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static volatile size_t sink; /* keeps the reads */

static void read_str(const char *s)
{
    char out[64];
    sink += (size_t)snprintf(out, sizeof out, "%s", s);
}

static void use_object_list(const hdpmsg_robot_object_list_t *m) /* controller, demo */
{
    for (int i = 0; i < m->n && i < 32; i++)
        read_str(m->objects[i].label);
}

static void use_task_cmd(const hdpmsg_robot_task_cmd_t *m) /* controller */
{
    read_str(m->verb);
    read_str(m->label);
    read_str(m->target);
}

static void use_sim_cmd(const hdpmsg_robot_sim_cmd_t *m) /* sim */
{
    read_str(m->name);
    read_str(m->path);
}

static void use_teach(const hdpmsg_robot_teach_t *m) /* scene */
{
    read_str(m->label);
}

static void use_scene_cloud(const hdpmsg_robot_scene_cloud_t *m) /* scene */
{
    for (int i = 0; i < m->n; i++)
        sink += (size_t)(m->xyz[i][0] + m->xyz[i][1] + m->xyz[i][2] > 0);
}

static void use_result(const hdpmsg_result_t *m) /* scene, teacher */
{
    char label[32];
    sink += (size_t)snprintf(label, sizeof label, "%.31s", (const char *)m->label);
}

static void use_model_status(const hdpmsg_model_status_t *m) /* teacher */
{
    hdpmsg_model_status_t *copy = hdpmsg_model_status_t_copy(m);
    if (copy)
        hdpmsg_model_status_t_destroy(copy);
}

static void use_task_status(const hdpmsg_robot_task_status_t *m) /* demo */
{
    read_str(m->message);
}

static void use_sim_state(const hdpmsg_robot_sim_state_t *m) /* demo */
{
    for (int i = 0; i < m->n; i++) {
        read_str(m->objects[i].name);
        read_str(m->objects[i].label);
    }
}

/* What hdpmsg_<T>_handler_stub does with the bytes. */
#define STUB(T, use)                                                     \
    static void stub_##T(const uint8_t *b, int n)                        \
    {                                                                    \
        hdpmsg_##T p;                                                    \
        memset(&p, 0, sizeof p);                                         \
        if (hdpmsg_##T##_decode(b, 0, n, &p) < 0)                        \
            return;                                                      \
        use(&p);                                                         \
        hdpmsg_##T##_decode_cleanup(&p);                                 \
    }

STUB(robot_object_list_t, use_object_list)
STUB(robot_task_cmd_t, use_task_cmd)
STUB(robot_sim_cmd_t, use_sim_cmd)
STUB(robot_teach_t, use_teach)
STUB(robot_scene_cloud_t, use_scene_cloud)
STUB(result_t, use_result)
STUB(model_status_t, use_model_status)
STUB(robot_task_status_t, use_task_status)
STUB(robot_sim_state_t, use_sim_state)

static void (*const types[])(const uint8_t *, int) = {
    stub_robot_object_list_t, stub_robot_task_cmd_t, stub_robot_sim_cmd_t,
    stub_robot_teach_t,       stub_robot_scene_cloud_t, stub_result_t,
    stub_model_status_t,      stub_robot_task_status_t, stub_robot_sim_state_t,
};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 20))
        return 0;
    types[data[0] % (sizeof types / sizeof types[0])](data + 1, (int)(size - 1));
    return 0;
}
