#include "server.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fleet.h"
#include "hdp/features.h"
#include "robot/auth.h"
#include "hdp/openset.h"
#include "hdpmsg_bow_t.h"
#include "hdpmsg_category_status_t.h"
#include "hdpmsg_point_cloud_t.h"
#include "hdpmsg_request_header_t.h"
#include "hdpmsg_fleet_request_t.h"
#include "hdpmsg_status_request_t.h"

_Static_assert(HDPMSG_BOW_T_MAX_WORDS == REC_MAX_WORDS, "bow_t.MAX_WORDS is REC_MAX_WORDS");
_Static_assert(HDPMSG_RESULT_T_MAX_RANKED == REC_RANKED_MAX, "result_t.MAX_RANKED is REC_RANKED_MAX");
_Static_assert(HDPMSG_REQUEST_HEADER_T_LABEL_BYTES == HDP_LABEL_MAX, "label bytes");
_Static_assert(HDPMSG_REQUEST_HEADER_T_OP_TEACH == REC_OP_TEACH &&
                   HDPMSG_REQUEST_HEADER_T_OP_ASK == REC_OP_ASK &&
                   HDPMSG_REQUEST_HEADER_T_OP_CORRECT == REC_OP_CORRECT,
               "op values");

int64_t rec_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int64_t rec_utime_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* ---- results ------------------------------------------------------------ */

static void copy_label(int8_t *dst, const char *src)
{
    memset(dst, 0, HDP_LABEL_MAX);
    if (src)
        memcpy(dst, src, strnlen(src, HDP_LABEL_MAX - 1));
}

static void result_begin(hdpmsg_result_t *r, int64_t client_id, int64_t request_id, int8_t op)
{
    memset(r, 0, sizeof *r);
    r->client_id = client_id;
    r->request_id = request_id;
    r->op = op;
    r->core_status = -1;
    r->confidence = NAN; /* ask fills them */
    r->novelty = NAN;
}

static void result_set(hdpmsg_result_t *r, int8_t status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void result_set(hdpmsg_result_t *r, int8_t status, const char *fmt, ...)
{
    va_list ap;
    r->status = status;
    va_start(ap, fmt);
    vsnprintf((char *)r->reason, sizeof r->reason, fmt, ap);
    va_end(ap);
}

/* Errors in the view or label are the sender's: rejected. The rest are
 * the model's answer to a well-formed request: failed. */
static int8_t core_verdict(hdp_status hs)
{
    switch (hs) {
    case HDP_ERR_VIEW_EMPTY:
    case HDP_ERR_VIEW_TOO_MANY_WORDS:
    case HDP_ERR_WORD_ID:
    case HDP_ERR_WORD_DUPLICATE:
    case HDP_ERR_COUNT:
    case HDP_ERR_LABEL_EMPTY:
    case HDP_ERR_LABEL_TOO_LONG:
        return HDPMSG_RESULT_T_STATUS_REJECTED;
    default:
        return HDPMSG_RESULT_T_STATUS_FAILED;
    }
}

static void result_core(hdpmsg_result_t *r, hdp_status hs)
{
    r->core_status = (int32_t)hs;
    result_set(r, hs == HDP_OK ? HDPMSG_RESULT_T_STATUS_OK : core_verdict(hs), "%s",
               hs == HDP_OK ? "ok" : hdp_status_str(hs));
}

/* ---- framing ------------------------------------------------------------ */

static int64_t get_be64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v = (v << 8) | p[i];
    return (int64_t)v;
}

typedef struct known_type {
    int64_t (*hash)(void);
    const char *name;
} known_type;

static const known_type known_types[] = {
    {__hdpmsg_bow_t_get_hash, "hdpmsg_bow_t"},
    {__hdpmsg_point_cloud_t_get_hash, "hdpmsg_point_cloud_t"},
    {__hdpmsg_request_header_t_get_hash, "hdpmsg_request_header_t"},
    {__hdpmsg_request_bow_t_get_hash, "hdpmsg_request_bow_t"},
    {__hdpmsg_request_cloud_t_get_hash, "hdpmsg_request_cloud_t"},
    {__hdpmsg_result_t_get_hash, "hdpmsg_result_t"},
    {__hdpmsg_status_request_t_get_hash, "hdpmsg_status_request_t"},
    {__hdpmsg_category_status_t_get_hash, "hdpmsg_category_status_t"},
    {__hdpmsg_model_status_t_get_hash, "hdpmsg_model_status_t"},
};

/* Checks fingerprint then size (want) of a request; 0 when the bytes can
 * be decoded, else -1 with r filled. When the fingerprint matches, the ids
 * are read from the header's fixed offsets even if the rest is broken. */
static int check_frame(const uint8_t *b, size_t bytes, int64_t hash, size_t want,
                       const char *type, hdpmsg_result_t *r)
{
    if (bytes < 8) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "malformed: %zu bytes, not an LCM message",
                   bytes);
        return -1;
    }
    if (get_be64(b) != hash) {
        const char *got = "an unknown type";
        for (size_t i = 0; i < sizeof known_types / sizeof known_types[0]; i++)
            if (get_be64(b) == known_types[i].hash())
                got = known_types[i].name;
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "wrong type: %s on the %s channel", got,
                   type);
        return -1;
    }
    if (bytes >= 32) {
        r->client_id = get_be64(b + 16);
        r->request_id = get_be64(b + 24);
    }
    if (bytes != want) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "%s: %zu bytes, %s is exactly %zu",
                   bytes > want ? "oversize" : "malformed (truncated)", bytes, type, want);
        return -1;
    }
    return 0;
}

/* Header checks common to both payloads; 0 or -1 with r filled. */
static int check_header(const hdpmsg_request_header_t *h, rec_change *c, hdpmsg_result_t *r)
{
    r->op = h->op;
    if (h->client_id == 0) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "out of range: client_id 0 is reserved");
        return -1;
    }
    if (h->op != REC_OP_TEACH && h->op != REC_OP_ASK && h->op != REC_OP_CORRECT) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED,
                   "out of range: op %d is not teach (1), ask (2) or correct (3)", h->op);
        return -1;
    }
    if (memchr(h->label, 0, HDP_LABEL_MAX) == NULL) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED,
                   "out of range: label is not NUL-terminated within %u bytes", HDP_LABEL_MAX);
        return -1;
    }
    c->client_id = h->client_id;
    c->request_id = h->request_id;
    c->op = (uint8_t)h->op;
    memcpy(c->label, h->label, HDP_LABEL_MAX);
    return 0;
}

/* The access list's word on the request; 0 or -1 with r filled. */
static int check_sender(rec_server *s, const rec_sender *from, rec_change *c, hdpmsg_result_t *r)
{
    if (c->op != REC_OP_ASK && !from->may_teach) {
        s->forbidden++;
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED,
                   "forbidden: %.40s may not teach or correct (the cell's access list)",
                   from->name ? from->name : "this sender");
        return -1;
    }
    c->principal = from->principal;
    c->counter = from->counter;
    return 0;
}

/* A request_bow_t's view of n words (view_words) decoded in place, after its
 * header (the header's own decoder allocates nothing): ids[n] and counts[n]
 * straight into the server's arrays, where LCM's generated decoder would
 * allocate both. The size was checked against n (bow_request_bytes). 0, or
 * -1 with r filled. */
static int decode_view(rec_server *s, const uint8_t *b, size_t bytes, int32_t n, hdpmsg_result_t *r)
{
    hdpmsg_bow_t *v = &s->bow_msg.view;
    const int max = (int)bytes;
    v->n = n;
    if (v->n < 1 || v->n > HDPMSG_BOW_T_MAX_WORDS) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "out of range: view.n = %d, want 1..%d",
                   v->n, HDPMSG_BOW_T_MAX_WORDS);
        return -1;
    }
    v->ids = s->bow_ids;
    v->counts = s->bow_counts;
    const int ids_at = (int)s->bow_fixed_bytes, counts_at = ids_at + 4 * v->n;
    if (__int32_t_decode_array(b, ids_at, max - ids_at, v->ids, v->n) < 0 ||
        __double_decode_array(b, counts_at, max - counts_at, v->counts, v->n) < 0) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "malformed: LCM decode failed");
        return -1;
    }
    return 0;
}

static int check_bow(const hdpmsg_bow_t *v, rec_change *c, hdpmsg_result_t *r)
{
    for (int32_t i = 0; i < v->n; i++) {
        if (v->ids[i] < 0) {
            result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED,
                       "out of range: view.ids[%d] = %d is negative", i, v->ids[i]);
            return -1;
        }
        c->ids[i] = (uint32_t)v->ids[i];
        c->counts[i] = (hdp_real)v->counts[i];
    }
    c->n = (uint32_t)v->n;
    return 0;
}

/* ---- serving ------------------------------------------------------------ */

/* Asks the core for the configured top N only (recognizer.ask_ranked): the
 * pruned ask scores the categories that can enter it, the exhaustive one
 * every category (docs/core.md, "The pruned ask"). */
static void serve_ask(rec_server *s, hdpmsg_result_t *r)
{
    hdp_bow view = {s->change.ids, s->change.counts, s->change.n};
    const uint32_t max = s->cfg.core.max_categories;
    hdp_answer a = {s->ranked, s->scores, s->cfg.ask_ranked < max ? s->cfg.ask_ranked : max, 0, 0};
    hdp_status hs = hdp_ask(s->model, &view, &a);
    result_core(r, hs);
    if (hs != HDP_OK)
        return;
    r->n_ranked = (int32_t)a.n;
    for (int32_t i = 0; i < r->n_ranked; i++) {
        hdp_category_info info;
        hdp_category(s->model, a.ranked[i], &info);
        copy_label(r->ranked_labels[i], info.label);
        r->scores[i] = (double)a.scores[i];
    }
    memcpy(r->label, r->ranked_labels[0], HDP_LABEL_MAX);
    hdp_open_answer o;
    hs = hdp_open_set(s->model, &a, &o);
    if (hs != HDP_OK) {
        result_core(r, hs);
        return;
    }
    r->unknown_score = (double)o.unknown_z;
    r->confidence = (double)o.confidence;
    r->novelty = (double)o.novelty;
    r->unknown = s->cfg.unknown_on && r->unknown_score > s->cfg.unknown_threshold;
    if (r->unknown)
        result_set(r, HDPMSG_RESULT_T_STATUS_OK, "unknown: %.2f standard deviations below %s's own views (threshold %.2f)",
                   r->unknown_score, (const char *)r->label, s->cfg.unknown_threshold);
}

/* After a failed journal write the model holds a change the disk does not:
 * rebuild it from the disk. */
void rec_server_reload(rec_server *s)
{
    rec_why why;
    rec_store_close(&s->store);
    rec_dedup_clear(&s->dedup);
    s->state.seq = 0;
    if (s->fleet)
        s->fleet->n = 0;
    hdp_status hs = hdp_init(&s->cfg.core, s->arena, hdp_arena_bytes(&s->cfg.core), &s->model);
    s->state.model = s->model;
    if (hs == HDP_OK && s->fleet && s->cfg.fleet_robot[0])
        hdp_set_origin(s->model, s->cfg.fleet_robot); /* before the replay, as at start */
    rec_status rs = hs == HDP_OK ? rec_store_open(&s->store, s->cfg.model_dir, &s->state, s->log,
                                                  s->log_user, &why)
                                 : REC_ERR_CORE;
    if (rs == REC_OK && s->fleet && s->dict)
        hdp_set_dictionary(s->model, hdp_dict_checksum(s->dict));
    s->store_broken = rs != REC_OK;
    s->since_snapshot = 0;
    if (s->store_broken)
        rec_say(s->log, s->log_user, "reload after a journal failure failed (%s); refusing changes",
                rs == REC_ERR_CORE ? hdp_status_str(hs) : why.text);
}

static void serve_change(rec_server *s, hdpmsg_result_t *r)
{
    rec_change *c = &s->change;
    copy_label(r->label, c->label);
    const rec_dedup_entry *dup = rec_dedup_find(&s->dedup, c->client_id, c->request_id);
    if (dup) {
        result_core(r, HDP_OK);
        r->duplicate = 1;
        r->journal_seq = (int64_t)dup->seq;
        return;
    }
    if (s->store_broken) {
        result_set(r, HDPMSG_RESULT_T_STATUS_UNAVAILABLE, "model directory unusable: see the log");
        return;
    }
    c->seq = s->state.seq + 1;
    rec_fleet_stamp(s, c);
    hdp_status hs = rec_change_apply_fleet(s->model, &s->dedup, s->fleet, c);
    result_core(r, hs);
    if (hs != HDP_OK)
        return;
    rec_why why;
    if (rec_store_append(&s->store, c, &why) != REC_OK) {
        rec_say(s->log, s->log_user, "change %" PRIu64 " not applied: %s", c->seq, why.text);
        rec_server_reload(s);
        result_set(r, HDPMSG_RESULT_T_STATUS_UNAVAILABLE, "journal write failed: %.100s", why.text);
        return;
    }
    s->state.seq = c->seq;
    rec_fleet_changed(s, c);
    r->journal_seq = (int64_t)c->seq;
    if (++s->since_snapshot >= s->cfg.snapshot_every && rec_server_snapshot(s, &why) != REC_OK)
        rec_say(s->log, s->log_user,
                "snapshot at change %" PRIu64 " failed (the journal still holds it): %s", c->seq,
                why.text);
}

static void serve(rec_server *s, hdpmsg_result_t *r)
{
    if (s->change.op == REC_OP_ASK)
        serve_ask(s, r);
    else
        serve_change(s, r);
}

static void finish(rec_server *s, hdpmsg_result_t *r, int64_t recv_ns)
{
    r->n_categories = (int32_t)hdp_num_categories(s->model);
    if (r->journal_seq == 0)
        r->journal_seq = (int64_t)s->state.seq;
    s->requests++;
    if (r->status != HDPMSG_RESULT_T_STATUS_OK) {
        s->rejected++;
        snprintf(s->last_refusal, sizeof s->last_refusal, "client %" PRId64 " request %" PRId64 ": %s",
                 r->client_id, r->request_id, (const char *)r->reason);
    }
    r->unknown_threshold = s->cfg.unknown_on ? s->cfg.unknown_threshold : NAN;
    r->utime = rec_utime_now();
    r->elapsed_us = (rec_now_ns() - recv_ns) / 1000;
}

/* The view.n a request_bow_t carries at its fixed offset (the last field
 * before the arrays); 0 when it is too short to carry one. */
static int32_t view_words(const rec_server *s, const uint8_t *b, size_t bytes)
{
    int32_t n = 0;
    if (bytes >= s->bow_fixed_bytes)
        __int32_t_decode_array(b, (int)s->bow_fixed_bytes - 4, 4, &n, 1);
    return n;
}

/* The size a request_bow_t of n words must have; its own size when n is out
 * of range, which decode_view then refuses by name. */
static size_t bow_request_bytes(const rec_server *s, int32_t n, size_t bytes)
{
    return n >= 0 && n <= HDPMSG_BOW_T_MAX_WORDS ? s->bow_fixed_bytes + 12u * (size_t)n : bytes;
}

void rec_server_handle_bow(rec_server *s, const void *data, size_t bytes, const rec_sender *from,
                           int64_t recv_ns, hdpmsg_result_t *out)
{
    hdpmsg_request_bow_t *m = &s->bow_msg;
    const int32_t n = view_words(s, data, bytes);
    result_begin(out, 0, 0, 0);
    if (check_frame(data, bytes, __hdpmsg_request_bow_t_get_hash(), bow_request_bytes(s, n, bytes),
                    "hdpmsg_request_bow_t", out) == 0) {
        if (__hdpmsg_request_header_t_decode_array(data, 8, (int)bytes - 8, &m->header, 1) < 0)
            result_set(out, HDPMSG_RESULT_T_STATUS_REJECTED, "malformed: LCM decode failed");
        else if (check_header(&m->header, &s->change, out) == 0 &&
                 check_sender(s, from, &s->change, out) == 0 &&
                 decode_view(s, data, bytes, n, out) == 0 && check_bow(&m->view, &s->change, out) == 0)
            serve(s, out);
    }
    finish(s, out, recv_ns);
}

/* The points of v scaled by k about its viewpoint, in place. */
static void scale_cloud(hdpmsg_point_cloud_t *v, double k)
{
    for (int32_t i = 0; i < v->n; i++)
        for (int a = 0; a < 3; a++)
            v->xyz[i][a] = (float)(v->viewpoint[a] + k * (v->xyz[i][a] - v->viewpoint[a]));
}

/* The cloud's bag of words into s->change (v scaled by recognizer.cloud_scale
 * first, in place); 0 or -1 with r filled. */
static int cloud_words(rec_server *s, hdpmsg_point_cloud_t *v, hdpmsg_result_t *r)
{
    if (!s->dict) {
        result_set(r, HDPMSG_RESULT_T_STATUS_UNAVAILABLE,
                   "no dictionary configured: clouds cannot be turned into words");
        return -1;
    }
    if (v->n < 1 || v->n > HDPMSG_POINT_CLOUD_T_MAX_POINTS) {
        result_set(r, HDPMSG_RESULT_T_STATUS_REJECTED, "out of range: view.n = %d, want 1..%d",
                   v->n, HDPMSG_POINT_CLOUD_T_MAX_POINTS);
        return -1;
    }
    if (s->cfg.cloud_scale != 1.0)
        scale_cloud(v, s->cfg.cloud_scale);
    uint32_t n = 0;
    hdp_feat_status fs = hdp_feat_cloud_bow(s->dict, &v->xyz[0][0], (size_t)v->n, v->viewpoint,
                                            s->change.ids, s->change.counts, REC_MAX_WORDS, &n,
                                            NULL);
    if (fs != HDP_FEAT_OK) {
        int sender = fs == HDP_FEAT_ERR_CLOUD_EMPTY || fs == HDP_FEAT_ERR_CLOUD_NONFINITE ||
                     fs == HDP_FEAT_ERR_VOXEL_RANGE;
        result_set(r, sender ? HDPMSG_RESULT_T_STATUS_REJECTED : HDPMSG_RESULT_T_STATUS_FAILED,
                   "feature pipeline: %s", hdp_feat_status_str(fs));
        return -1;
    }
    s->change.n = n;
    return 0;
}

void rec_server_handle_cloud(rec_server *s, const void *data, size_t bytes,
                             const rec_sender *from, int64_t recv_ns, hdpmsg_result_t *out)
{
    hdpmsg_request_cloud_t *m = &s->cloud_msg;
    result_begin(out, 0, 0, 0);
    if (check_frame(data, bytes, __hdpmsg_request_cloud_t_get_hash(), s->cloud_bytes,
                    "hdpmsg_request_cloud_t", out) == 0) {
        if (hdpmsg_request_cloud_t_decode(data, 0, (int)bytes, m) < 0)
            result_set(out, HDPMSG_RESULT_T_STATUS_REJECTED, "malformed: LCM decode failed");
        else if (check_header(&m->header, &s->change, out) == 0 &&
                 check_sender(s, from, &s->change, out) == 0 &&
                 cloud_words(s, &m->view, out) == 0)
            serve(s, out);
    }
    finish(s, out, recv_ns);
}

/* ---- status ------------------------------------------------------------- */

static uint64_t model_hash(rec_server *s, size_t *bytes)
{
    *bytes = hdp_encoded_bytes(s->model);
    if (*bytes > s->model_cap) {
        uint8_t *nb = realloc(s->model_buf, *bytes);
        if (!nb)
            return 0;
        s->model_buf = nb;
        s->model_cap = *bytes;
    }
    size_t written = 0;
    if (hdp_encode(s->model, s->model_buf, s->model_cap, &written) != HDP_OK)
        return 0;
    return rec_hash64(s->model_buf, written);
}

int rec_server_status(rec_server *s, const void *data, size_t bytes, hdpmsg_model_status_t *out)
{
    hdpmsg_status_request_t q;
    hdpmsg_result_t scratch;
    if (check_frame(data, bytes, __hdpmsg_status_request_t_get_hash(), s->status_req_bytes,
                    "hdpmsg_status_request_t", &scratch) != 0 ||
        hdpmsg_status_request_t_decode(data, 0, (int)bytes, &q) < 0)
        return -1;
    memset(out, 0, sizeof *out);
    out->utime = rec_utime_now();
    out->client_id = q.client_id;
    out->request_id = q.request_id;
    out->max_categories = (int32_t)s->cfg.core.max_categories;
    out->vocab_size = (int32_t)s->cfg.core.vocab_size;
    out->arena_bytes = (int64_t)hdp_arena_bytes(&s->cfg.core);
    size_t model_bytes = 0;
    out->model_hash = (int64_t)model_hash(s, &model_bytes);
    out->model_bytes = (int64_t)model_bytes;
    out->journal_seq = (int64_t)s->state.seq;
    out->snapshot_seq = (int64_t)s->store.snapshot_seq;
    out->requests = s->requests;
    out->rejected = s->rejected;
    out->dedup_entries = (int32_t)s->dedup.count;
    out->features = s->dict != NULL;
    out->n_categories = (int32_t)hdp_num_categories(s->model);
    out->categories = s->cat_status;
    for (int32_t i = 0; i < out->n_categories; i++) {
        hdp_category_info info;
        hdpmsg_category_status_t *c = &s->cat_status[i];
        hdp_category(s->model, (uint32_t)i, &info);
        copy_label(c->label, info.label);
        c->views_taught = (int32_t)info.views_taught;
        c->corrections = (int32_t)info.corrections;
        c->views_stored = (int32_t)info.views_stored;
        c->updates = (int32_t)info.updates;
        c->topics_used = (int32_t)info.topics_used;
    }
    return 0;
}

/* ---- life cycle --------------------------------------------------------- */

rec_status rec_server_snapshot(rec_server *s, rec_why *why)
{
    if (s->store_broken)
        return rec_fail(why, REC_ERR_IO, "model directory unusable");
    rec_status rs = rec_store_snapshot(&s->store, &s->state, why);
    if (rs == REC_OK)
        s->since_snapshot = 0;
    return rs;
}

static rec_status load_dictionary(rec_server *s, rec_why *why)
{
    if (!s->cfg.dictionary[0]) {
        rec_config_resolve(&s->cfg.core, 0);
        return REC_OK;
    }
    hdp_feat_status fs = hdp_dict_load(s->cfg.dictionary, &s->dict);
    if (fs != HDP_FEAT_OK)
        return rec_fail(why, REC_ERR_FEATURES, "dictionary %s: %s", s->cfg.dictionary,
                        hdp_feat_status_str(fs));
    rec_config_resolve(&s->cfg.core, hdp_dict_vocab(s->dict));
    if (hdp_dict_vocab(s->dict) != s->cfg.core.vocab_size)
        return rec_fail(why, REC_ERR_CONFIG,
                        "dictionary %s has %u words (%u spin-image + %u shape) but core.vocab_size is %u",
                        s->cfg.dictionary, hdp_dict_vocab(s->dict), hdp_dict_words(s->dict),
                        hdp_dict_vocab(s->dict) - hdp_dict_words(s->dict), s->cfg.core.vocab_size);
    return REC_OK;
}

static rec_status allocate(rec_server *s, rec_why *why)
{
    const hdp_config *core = &s->cfg.core;
    size_t arena_bytes = hdp_arena_bytes(core);
    size_t rounded = (arena_bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN;
    s->arena = aligned_alloc(HDP_ARENA_ALIGN, rounded);
    s->dedup_storage = calloc(s->cfg.dedup_entries, sizeof *s->dedup_storage);
    s->ranked = calloc(core->max_categories, sizeof *s->ranked);
    s->scores = calloc(core->max_categories, sizeof *s->scores);
    s->cat_status = calloc(core->max_categories, sizeof *s->cat_status);
    s->list_cap = core->max_categories + REC_FLEET_MAX;
    s->list_entries = calloc(s->list_cap, sizeof *s->list_entries);
    if (!s->arena || !s->dedup_storage || !s->ranked || !s->scores || !s->cat_status || !s->list_entries)
        return rec_fail(why, REC_ERR_NO_MEMORY, "arena of %zu bytes and tables", arena_bytes);
    hdp_status hs = hdp_init(core, s->arena, arena_bytes, &s->model);
    if (hs != HDP_OK)
        return rec_fail(why, REC_ERR_CORE, "hdp_init: %s", hdp_status_str(hs));
    rec_dedup_init(&s->dedup, s->dedup_storage, s->cfg.dedup_entries);
    s->state = (rec_state){s->model, &s->dedup, 0, NULL};
    if (!s->cfg.fleet_name[0])
        return rec_fleet_open(s, why);
    if (!s->cfg.fleet_robot[0]) { /* the key's principal: set before the journal replays */
        const char *key;
        char ring[512];
        robot_auth_key k;
        robot_auth_why aw;
        robot_auth_paths(s->cfg.key, s->cfg.keyring, &key, ring, sizeof ring);
        if (key && robot_auth_key_load(key, &k, &aw) == ROBOT_AUTH_E_OK)
            snprintf(s->cfg.fleet_robot, sizeof s->cfg.fleet_robot, "%s", k.name);
        memset(&k, 0, sizeof k);
    }
    if (s->cfg.fleet_robot[0] && hdp_set_origin(s->model, s->cfg.fleet_robot) != HDP_OK)
        return rec_fail(why, REC_ERR_CONFIG, "fleet.robot: not a valid origin id");
    return rec_fleet_open(s, why);
}

static void measure_types(rec_server *s)
{
    memset(&s->bow_msg, 0, sizeof s->bow_msg);
    memset(&s->cloud_msg, 0, sizeof s->cloud_msg);
    hdpmsg_status_request_t q = {0, 0, 0};
    s->bow_fixed_bytes = (size_t)hdpmsg_request_bow_t_encoded_size(&s->bow_msg); /* view.n = 0 */
    s->cloud_bytes = (size_t)hdpmsg_request_cloud_t_encoded_size(&s->cloud_msg);
    s->status_req_bytes = (size_t)hdpmsg_status_request_t_encoded_size(&q);
    hdpmsg_fleet_request_t fq;
    memset(&fq, 0, sizeof fq);
    s->fleet_req_bytes = (size_t)hdpmsg_fleet_request_t_encoded_size(&fq);
}

rec_status rec_server_open(rec_server *s, const rec_config *cfg, rec_log_fn log, void *log_user,
                           rec_why *why)
{
    memset(s, 0, sizeof *s);
    s->store.dirfd = -1;
    s->store.lockfd = -1;
    s->store.journal.fd = -1;
    s->cfg = *cfg;
    s->log = log;
    s->log_user = log_user;
    measure_types(s);
    rec_status rs = rec_config_check(cfg, why);
    if (rs == REC_OK)
        rs = load_dictionary(s, why); /* first: the core may take its vocabulary */
    if (rs == REC_OK)
        rs = allocate(s, why);
    if (rs == REC_OK)
        rs = rec_store_open(&s->store, cfg->model_dir, &s->state, log, log_user, why);
    if (rs == REC_OK && s->fleet && s->dict && hdp_set_dictionary(s->model, hdp_dict_checksum(s->dict)) != HDP_OK)
        rs = rec_fail(why, REC_ERR_CONFIG, "the model directory's categories are of another dictionary than %s",
                      cfg->dictionary); /* in a fleet, blobs of another dictionary are then refused */
    if (rs != REC_OK)
        rec_server_close(s);
    return rs;
}

void rec_server_close(rec_server *s)
{
    rec_store_close(&s->store);
    hdp_dict_free(s->dict);
    free(s->arena);
    free(s->dedup_storage);
    free(s->ranked);
    free(s->scores);
    free(s->cat_status);
    free(s->model_buf);
    free(s->list_entries);
    rec_fleet_close(s);
    memset(s, 0, sizeof *s);
    s->store.dirfd = -1;
    s->store.lockfd = -1;
    s->store.journal.fd = -1;
}
