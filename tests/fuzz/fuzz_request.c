/* libFuzzer target: the recognizer's request handling (server.c: fingerprint
 * and size framing, the generated decoders, header and view checks, then
 * teach / ask / correct with the journal) on a real model directory.
 * Input: one byte choosing the channel (0 HDP_REQUEST_BOW, 1
 * HDP_REQUEST_CLOUD, 2 HDP_STATUS_REQUEST, mod 3), then the message bytes.
 * Checks: every request gets exactly one result with a known status and,
 * when refused, a reason; an acknowledged change advanced the journal. */
#include <stdlib.h>
#include <string.h>

#include "fuzz_file.h"
#include "fuzz_model.h"
#include "server.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const rec_sender LOCAL = {0, 0, 1, "fuzz"}; /* may teach: every path is reached */
static rec_server server;
static int opened;

static void open_server(void)
{
    rec_config cfg;
    rec_config_default(&cfg);
    fuzz_core_config(&cfg.core, HDP_METHOD_LOCAL_HDP);
    snprintf(cfg.model_dir, sizeof cfg.model_dir, "%s/model", fuzz_dir());
    cfg.snapshot_every = 64;
    cfg.dedup_entries = 64;
    rec_why why;
    if (rec_server_open(&server, &cfg, NULL, NULL, &why) != REC_OK)
        abort();
    opened = 1;
}

static void check_result(const hdpmsg_result_t *r, int64_t seq_before)
{
    if (r->status < HDPMSG_RESULT_T_STATUS_OK || r->status > HDPMSG_RESULT_T_STATUS_UNAVAILABLE)
        abort();
    if (memchr(r->reason, 0, sizeof r->reason) == NULL || !r->reason[0])
        abort(); /* every answer carries its reason */
    int change = r->op == REC_OP_TEACH || r->op == REC_OP_CORRECT;
    if (r->status == HDPMSG_RESULT_T_STATUS_OK && change && !r->duplicate &&
        r->journal_seq != seq_before + 1)
        abort(); /* acknowledged without being journaled */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1u << 20))
        return 0;
    if (!opened)
        open_server();
    int64_t seq_before = (int64_t)server.state.seq;
    hdpmsg_result_t r;
    hdpmsg_model_status_t st;
    switch (data[0] % 3) {
    case 0:
        rec_server_handle_bow(&server, data + 1, size - 1, &LOCAL, rec_now_ns(), &r);
        check_result(&r, seq_before);
        break;
    case 1:
        rec_server_handle_cloud(&server, data + 1, size - 1, &LOCAL, rec_now_ns(), &r);
        check_result(&r, seq_before);
        break;
    default:
        (void)rec_server_status(&server, data + 1, size - 1, &st);
        break;
    }
    return 0;
}
