/* Seeds for fuzz_request: teach, correct and ask requests (bags of words
 * over the fuzz vocabulary), a cloud request and a status request, encoded
 * by the lcm-gen encoders behind their channel byte (see fuzz_request.c). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_file.h"
#include "fuzz_model.h"
#include "hdpmsg_request_bow_t.h"
#include "hdpmsg_request_cloud_t.h"
#include "hdpmsg_status_request_t.h"

static const char *out_dir;

#define SEED(T, channel, name, msg)                                           \
    do {                                                                      \
        int n_ = hdpmsg_##T##_encoded_size(msg);                              \
        uint8_t *b_ = malloc((size_t)n_ + 1);                                 \
        if (!b_ || hdpmsg_##T##_encode(b_ + 1, 0, n_, msg) != n_)             \
            exit(1);                                                          \
        b_[0] = (uint8_t)(channel);                                           \
        seed_write(out_dir, name, b_, (size_t)n_ + 1);                        \
        free(b_);                                                             \
    } while (0)

static void bow_seed(int8_t op, const char *label, uint32_t k, const char *name)
{
    static hdpmsg_request_bow_t m;
    memset(&m, 0, sizeof m);
    m.header.client_id = 11;
    m.header.request_id = 100 + k;
    m.header.op = op;
    snprintf((char *)m.header.label, sizeof m.header.label, "%s", label);
    uint32_t ids[FUZZ_VOCAB];
    hdp_real counts[FUZZ_VOCAB];
    hdp_bow v;
    fuzz_view(k, 4 + k, ids, counts, &v);
    int32_t wire_ids[FUZZ_VOCAB];
    double wire_counts[FUZZ_VOCAB];
    m.view = (hdpmsg_bow_t){(int32_t)v.n, wire_ids, wire_counts};
    for (uint32_t i = 0; i < v.n; i++) {
        wire_ids[i] = (int32_t)ids[i];
        wire_counts[i] = (double)counts[i];
    }
    SEED(request_bow_t, 0, name, &m);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_request DIR\n");
        return 2;
    }
    out_dir = argv[1];
    bow_seed(HDPMSG_REQUEST_HEADER_T_OP_TEACH, "mug", 1, "teach");
    bow_seed(HDPMSG_REQUEST_HEADER_T_OP_CORRECT, "cup", 2, "correct");
    bow_seed(HDPMSG_REQUEST_HEADER_T_OP_ASK, "", 3, "ask");
    static hdpmsg_request_cloud_t cloud;
    memset(&cloud, 0, sizeof cloud);
    cloud.header.client_id = 11;
    cloud.header.request_id = 200;
    cloud.header.op = HDPMSG_REQUEST_HEADER_T_OP_ASK;
    cloud.view.n = 3;
    SEED(request_cloud_t, 1, "cloud", &cloud);
    hdpmsg_status_request_t q = {1, 11, 300};
    SEED(status_request_t, 2, "status", &q);
    return 0;
}
