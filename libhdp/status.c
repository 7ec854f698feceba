#include "internal.h"

static const char *const status_text[HDP_STATUS_COUNT] = {
    [HDP_OK] = "ok",
    [HDP_ERR_NULL] = "a required pointer argument is NULL",
    [HDP_ERR_CFG_MAX_CATEGORIES] = "config: max_categories must be 1..4096",
    [HDP_ERR_CFG_MAX_TOPICS] = "config: max_topics (K) must be 2..1000",
    [HDP_ERR_CFG_MAX_VIEW_TOPICS] = "config: max_view_topics (T) must be 2..max_topics",
    [HDP_ERR_CFG_VOCAB] = "config: vocab_size (V) must be 2..1000000",
    [HDP_ERR_CFG_MAX_VIEW_WORDS] = "config: max_view_words must be 1..vocab_size",
    [HDP_ERR_CFG_MAX_STORED_VIEWS] = "config: max_stored_views must be 1..1000",
    [HDP_ERR_CFG_ALPHA0] = "config: alpha0 must be finite and > 0",
    [HDP_ERR_CFG_GAMMA] = "config: gamma must be finite and > 0",
    [HDP_ERR_CFG_ETA] = "config: eta must be finite and > 0",
    [HDP_ERR_CFG_TAU0] = "config: tau0 must be finite and > 0",
    [HDP_ERR_CFG_KAPPA] = "config: kappa must be in (0.5, 1]",
    [HDP_ERR_CFG_TOLERANCE] = "config: estep_tolerance, ask_tolerance must be finite and > 0, ask_score_tolerance >= 0",
    [HDP_ERR_CFG_MAX_ITER] = "config: estep_max_iter and ask_max_iter must be 1..10000",
    [HDP_ERR_CFG_REPLAY] = "config: replay_views must be 0..max_stored_views",
    [HDP_ERR_CFG_THRESHOLD] = "config: topic_threshold, estep_prune_weight and ask_prune_weight must be in [0, 1)",
    [HDP_ERR_CFG_SCORE] = "config: score is not an hdp_score value",
    [HDP_ERR_CFG_METHOD] = "config: method is not an hdp_method value",
    [HDP_ERR_CFG_GIBBS] = "config: gibbs_sweeps must be 1..10000 and max_view_tokens 1..65535",
    [HDP_ERR_ARENA_SMALL] = "arena smaller than hdp_arena_bytes()",
    [HDP_ERR_ARENA_ALIGN] = "arena not aligned to HDP_ARENA_ALIGN bytes",
    [HDP_ERR_VIEW_EMPTY] = "view has no words",
    [HDP_ERR_VIEW_TOO_MANY_WORDS] = "view has more distinct words than max_view_words",
    [HDP_ERR_WORD_ID] = "word id >= vocab_size",
    [HDP_ERR_WORD_DUPLICATE] = "word id appears twice in one view",
    [HDP_ERR_COUNT] = "word count is zero, negative, NaN or infinite",
    [HDP_ERR_VIEW_TOO_MANY_TOKENS] = "view has more tokens (rounded counts) than max_view_tokens",
    [HDP_ERR_LABEL_EMPTY] = "label is empty",
    [HDP_ERR_LABEL_TOO_LONG] = "label is HDP_LABEL_MAX bytes or longer",
    [HDP_ERR_TABLE_FULL] = "category table full: all max_categories slots are taken",
    [HDP_ERR_UNKNOWN_LABEL] = "label was never taught",
    [HDP_ERR_NO_CATEGORIES] = "no category learned yet",
    [HDP_ERR_CATEGORY_INDEX] = "category index out of range",
    [HDP_ERR_NUMERIC] = "result not finite; update not applied",
    [HDP_ERR_BUFFER_SMALL] = "output buffer too small",
    [HDP_ERR_SNAP_TRUNCATED] = "snapshot truncated",
    [HDP_ERR_SNAP_MAGIC] = "not a libhdp snapshot (bad magic)",
    [HDP_ERR_SNAP_VERSION] = "snapshot format version not supported",
    [HDP_ERR_SNAP_CHECKSUM] = "snapshot checksum mismatch (corrupt bytes)",
    [HDP_ERR_SNAP_CONFIG] = "snapshot made with another configuration or real type",
    [HDP_ERR_SNAP_CORRUPT] = "snapshot content inconsistent",
};

const char *hdp_status_str(hdp_status status)
{
    if ((unsigned)status >= HDP_STATUS_COUNT || !status_text[status])
        return "unknown status";
    return status_text[status];
}
