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
        {.id = 1, .center = {0.1, 0.2, 0.03}, .half_extent = {0.03, 0.02, 0.03}, .yaw = 0.3,
         .label = "mug", .source = 1, .score = -2.5, .points = 800},
        {.id = 2, .center = {0.3, -0.1, 0.04}, .half_extent = {0.04, 0.04, 0.04}, .label = "", .points = 500}};
    hdpmsg_robot_object_list_t list = {.utime = 123456, .frame = 7, .n = 2, .objects = objs};
    SEED(robot_object_list_t, 0, &list);
    hdpmsg_robot_task_cmd_t task = {.id = 5, .verb = "clear", .label = "mug", .target = "bin"};
    SEED(robot_task_cmd_t, 1, &task);
    hdpmsg_robot_sim_cmd_t cmd = {.seq = 9, .op = HDPMSG_ROBOT_SIM_CMD_T_OP_PLACE, .name = "yogurt_bottle",
                                  .pos = {0.2, 0.1}, .yaw = 0.5, .path = ""};
    SEED(robot_sim_cmd_t, 2, &cmd);
    hdpmsg_robot_teach_t teach = {.seq = 3, .object_id = 1, .frame = 7, .label = "mug"};
    SEED(robot_teach_t, 3, &teach);
    float rows[3][3] = {{0.1f, 0.2f, 0.9f}, {0.11f, 0.2f, 0.9f}, {0.1f, 0.21f, 0.92f}};
    float *xyz[3] = {rows[0], rows[1], rows[2]};
    hdpmsg_robot_scene_cloud_t cloud = {.frame = 2, .width_px = 64, .height_px = 48, .camera_pos = {0, 0, 1.5},
                                        .camera_rot = {1, 0, 0, 0, 1, 0, 0, 0, 1}, .n = 3, .xyz = xyz};
    SEED(robot_scene_cloud_t, 4, &cloud);
    hdpmsg_result_t result;
    memset(&result, 0, sizeof result);
    result.client_id = 4;
    result.request_id = 8;
    result.n_ranked = 1;
    memcpy(result.label, "mug", 4);
    memcpy(result.reason, "ok", 3);
    SEED(result_t, 5, &result);
    hdpmsg_category_status_t cats[1] = {{.label = "mug", .views_taught = 3, .views_stored = 3, .updates = 4}};
    hdpmsg_model_status_t status = {.client_id = 4, .request_id = 9, .max_categories = 51, .vocab_size = 90,
                                    .journal_seq = 3, .n_categories = 1, .categories = cats};
    SEED(model_status_t, 6, &status);
    hdpmsg_robot_task_status_t ts = {.id = 5, .state = 2, .moved = 1, .message = "done"};
    SEED(robot_task_status_t, 7, &ts);
    hdpmsg_robot_sim_object_t so[1] = {{.name = "yogurt_bottle", .label = "bottle", .pos = {0.2, 0.1, 0.1},
                                        .quat = {1, 0, 0, 0}, .size = {0.05, 0.05, 0.2}}};
    hdpmsg_robot_sim_state_t ss;
    memset(&ss, 0, sizeof ss);
    ss.n = 1;
    ss.objects = so;
    SEED(robot_sim_state_t, 8, &ss);
    return 0;
}
