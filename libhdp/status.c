#include "internal.h"

/* Each status's enumerator name and reason, from one list. */
typedef struct status_entry {
    const char *name, *text;
} status_entry;
#define STATUS(code, text) [code] = {#code, text}

static const status_entry status_table[HDP_STATUS_COUNT] = {
    STATUS(HDP_OK, "ok"),
    STATUS(HDP_ERR_NULL, "a required pointer argument is NULL"),
    STATUS(HDP_ERR_CFG_MAX_CATEGORIES, "config: max_categories must be 1..4096"),
    STATUS(HDP_ERR_CFG_MAX_TOPICS, "config: max_topics (K) must be 2..1000"),
    STATUS(HDP_ERR_CFG_MAX_VIEW_TOPICS, "config: max_view_topics (T) must be 2..max_topics"),
    STATUS(HDP_ERR_CFG_VOCAB, "config: vocab_size (V) must be 2..1000000"),
    STATUS(HDP_ERR_CFG_MAX_VIEW_WORDS, "config: max_view_words must be 1..vocab_size"),
    STATUS(HDP_ERR_CFG_MAX_STORED_VIEWS, "config: max_stored_views must be 1..1000"),
    STATUS(HDP_ERR_CFG_ALPHA0, "config: alpha0 must be finite and > 0"),
    STATUS(HDP_ERR_CFG_GAMMA, "config: gamma must be finite and > 0"),
    STATUS(HDP_ERR_CFG_ETA, "config: eta must be finite and > 0"),
    STATUS(HDP_ERR_CFG_TAU0, "config: tau0 must be finite and > 0"),
    STATUS(HDP_ERR_CFG_KAPPA, "config: kappa must be in (0.5, 1]"),
    STATUS(HDP_ERR_CFG_TOLERANCE, "config: estep_tolerance, ask_tolerance must be finite and > 0, ask_score_tolerance >= 0"),
    STATUS(HDP_ERR_CFG_MAX_ITER, "config: estep_max_iter and ask_max_iter must be 1..10000"),
    STATUS(HDP_ERR_CFG_REPLAY, "config: replay_views must be 0..max_stored_views"),
    STATUS(HDP_ERR_CFG_THRESHOLD, "config: topic_threshold, estep_prune_weight and ask_prune_weight must be in [0, 1)"),
    STATUS(HDP_ERR_CFG_SCORE, "config: score is not an hdp_score value, or nearest_weight is negative or not finite"),
    STATUS(HDP_ERR_CFG_METHOD, "config: method is not an hdp_method value"),
    STATUS(HDP_ERR_CFG_GIBBS, "config: gibbs_sweeps must be 1..10000 and max_view_tokens 1..65535"),
    STATUS(HDP_ERR_ARENA_SMALL, "arena smaller than hdp_arena_bytes()"),
    STATUS(HDP_ERR_ARENA_ALIGN, "arena not aligned to HDP_ARENA_ALIGN bytes"),
    STATUS(HDP_ERR_VIEW_EMPTY, "view has no words"),
    STATUS(HDP_ERR_VIEW_TOO_MANY_WORDS, "view has more distinct words than max_view_words"),
    STATUS(HDP_ERR_WORD_ID, "word id >= vocab_size"),
    STATUS(HDP_ERR_WORD_DUPLICATE, "word id appears twice in one view"),
    STATUS(HDP_ERR_COUNT, "word count is zero, negative, NaN or infinite"),
    STATUS(HDP_ERR_VIEW_TOO_MANY_TOKENS, "view has more tokens (rounded counts) than max_view_tokens"),
    STATUS(HDP_ERR_LABEL_EMPTY, "label is empty"),
    STATUS(HDP_ERR_LABEL_TOO_LONG, "label is HDP_LABEL_MAX bytes or longer"),
    STATUS(HDP_ERR_TABLE_FULL, "category table full: all max_categories slots are taken"),
    STATUS(HDP_ERR_UNKNOWN_LABEL, "label was never taught"),
    STATUS(HDP_ERR_NO_CATEGORIES, "no category learned yet"),
    STATUS(HDP_ERR_CATEGORY_INDEX, "category index out of range"),
    STATUS(HDP_ERR_NUMERIC, "result not finite; update not applied"),
    STATUS(HDP_ERR_BUFFER_SMALL, "output buffer too small"),
    STATUS(HDP_ERR_SNAP_TRUNCATED, "snapshot truncated"),
    STATUS(HDP_ERR_SNAP_MAGIC, "not a libhdp snapshot (bad magic)"),
    STATUS(HDP_ERR_SNAP_VERSION, "snapshot format version not supported"),
    STATUS(HDP_ERR_SNAP_CHECKSUM, "snapshot checksum mismatch (corrupt bytes)"),
    STATUS(HDP_ERR_SNAP_CONFIG, "snapshot made with another configuration or real type"),
    STATUS(HDP_ERR_SNAP_CORRUPT, "snapshot content inconsistent"),
    STATUS(HDP_ERR_VIEW_INDEX, "stored-view index out of range"),
    STATUS(HDP_ERR_NO_TOPICS, "this method (a BoW) has no topics"),
    STATUS(HDP_ERR_CFG_TEACH, "config: replay_order and rate_step must be enum values, teach_passes 1..100"),
    STATUS(HDP_ERR_CFG_INIT, "config: init_mass must be finite and > 0"),
    STATUS(HDP_ERR_ABI, "the caller was built with another hdp.h version or hdp_real than the library"),
    STATUS(HDP_ERR_SNAP_VOCAB, "snapshot or category blob of another vocabulary size (V)"),
    STATUS(HDP_ERR_SNAP_TOPICS, "snapshot or category blob of another topic count (K)"),
    STATUS(HDP_ERR_SNAP_DICTIONARY, "snapshot or category blob of another dictionary"),
    STATUS(HDP_ERR_SNAP_FIT, "more categories, stored views, words or tokens per view than the model's arena holds"),
    STATUS(HDP_ERR_NOT_PORTABLE, "the method shares topics between categories: no category export, import or undo"),
    STATUS(HDP_ERR_NO_UNDO, "nothing to undo for this label: the model's last teach or correct was of another, or is spent"),
    STATUS(HDP_ERR_LABEL_TAKEN, "the model already has a category of that label"),
};

#undef STATUS

static const status_entry *entry(hdp_status status)
{
    if ((unsigned)status >= HDP_STATUS_COUNT || !status_table[status].name)
        return NULL;
    return &status_table[status];
}

const char *hdp_status_str(hdp_status status)
{
    const status_entry *e = entry(status);
    return e ? e->text : "unknown status";
}

const char *hdp_status_name(hdp_status status)
{
    const status_entry *e = entry(status);
    return e ? e->name : "HDP_STATUS_UNKNOWN";
}
