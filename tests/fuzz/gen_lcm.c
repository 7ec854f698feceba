/* Seeds for fuzz_lcm: one message of each type, encoded by its lcm-gen
 * encoder, behind the byte that selects it (the order of fuzz_lcm.c's table). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_file.h"
#include "hdpmsg_model_status_t.h"
#include "hdpmsg_result_t.h"
#include "hdpmsg_robot_object_list_t.h"
#include "hdpmsg_robot_scene_cloud_t.h"
#include "hdpmsg_robot_sim_cmd_t.h"
#include "hdpmsg_robot_sim_state_t.h"
#include "hdpmsg_robot_task_cmd_t.h"
#include "hdpmsg_robot_task_status_t.h"
#include "hdpmsg_robot_teach_t.h"

static const char *out_dir;

#define SEED(T, index, msg)                                                   \
    do {                                                                      \
        int n_ = hdpmsg_##T##_encoded_size(msg);                              \
        uint8_t *b_ = malloc((size_t)n_ + 1);                                 \
        if (!b_ || hdpmsg_##T##_encode(b_ + 1, 0, n_, msg) != n_)             \
            exit(1);                                                          \
        b_[0] = (uint8_t)(index);                                             \
        seed_write(out_dir, #T, b_, (size_t)n_ + 1);                          \
        free(b_);                                                             \
    } while (0)

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_lcm DIR\n");
        return 2;
    }
    out_dir = argv[1];
    hdpmsg_robot_object_t objs[2] = {
        {1, {0.1, 0.2, 0.8}, {0.1, 0.2, 0.75}, {0.03, 0.02, 0.05}, 0.3, "mug", 1, -2.5, 800},
        {2, {0.3, -0.1, 0.8}, {0.3, -0.1, 0.75}, {0.04, 0.04, 0.08}, 1.1, "", 0, 0, 500}};
    hdpmsg_robot_object_list_t list = {123456, 7, 3, 2, 1, 2, objs};
    SEED(robot_object_list_t, 0, &list);
    hdpmsg_robot_task_cmd_t task = {5, "clear", "mug", "bin"};
    SEED(robot_task_cmd_t, 1, &task);
    hdpmsg_robot_sim_cmd_t cmd = {9, HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, "yogurt_bottle", {0.2, 0.1}, 0.5, ""};
    SEED(robot_sim_cmd_t, 2, &cmd);
    hdpmsg_robot_teach_t teach = {3, 1, 7, "mug", 0};
    SEED(robot_teach_t, 3, &teach);
    float rows[3][3] = {{0.1f, 0.2f, 0.9f}, {0.11f, 0.2f, 0.9f}, {0.1f, 0.21f, 0.92f}};
    float *xyz[3] = {rows[0], rows[1], rows[2]};
    hdpmsg_robot_scene_cloud_t cloud = {1, 2, 64, 48, {0, 0, 1.5}, {1, 0, 0, 0, 1, 0, 0, 0, 1}, 3, 3, xyz};
    SEED(robot_scene_cloud_t, 4, &cloud);
    hdpmsg_result_t result;
    memset(&result, 0, sizeof result);
    result.client_id = 4;
    result.request_id = 8;
    result.n_ranked = 1;
    memcpy(result.label, "mug", 4);
    memcpy(result.reason, "ok", 3);
    SEED(result_t, 5, &result);
    hdpmsg_category_status_t cats[1] = {{"mug", 3, 1, 3, 4, 5}};
    hdpmsg_model_status_t status = {1, 4, 9, 51, 90, 1000, 900, 42, 3, 0, 10, 1, 3, 0, 1, cats};
    SEED(model_status_t, 6, &status);
    hdpmsg_robot_task_status_t ts = {5, 2, 1, 0, 0, "done"};
    SEED(robot_task_status_t, 7, &ts);
    hdpmsg_robot_sim_object_t so[1] = {{"yogurt_bottle", "bottle", {0.2, 0.1, 0.75}, {1, 0, 0, 0}, {0.05, 0.05, 0.2}, 0}};
    hdpmsg_robot_sim_state_t ss;
    memset(&ss, 0, sizeof ss);
    ss.n = 1;
    ss.objects = so;
    SEED(robot_sim_state_t, 8, &ss);
    return 0;
}
