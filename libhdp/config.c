/* Configuration defaults and validation. */
#include "internal.h"

void hdp_config_default(hdp_config *cfg)
{
    if (!cfg)
        return;
    *cfg = (hdp_config){
        .max_categories = 64,
        .max_topics = 100,
        .max_view_topics = 10,
        .vocab_size = 90,
        .max_view_words = 90,
        .max_stored_views = 50,
        .alpha0 = 1.0,
        .gamma = 1.0,
        .eta = 0.01,
        .tau0 = 64.0,
        .kappa = 1.0,
        .estep_tolerance = 3e-4, /* gensim: 1e-4; same accuracy, teach 4x faster (docs/core.md) */
        .estep_max_iter = 100,
        .estep_prune_weight = 1e-5,
        .replay_views = 2,
        .seed = 1,
        .method = HDP_METHOD_LOCAL_HDP,
        .gibbs_sweeps = 20,
        .max_view_tokens = 1024,
        .replay_order = HDP_REPLAY_NEWEST,
        .teach_passes = 1,
        .rate_step = HDP_RATE_PER_UPDATE,
        .init_mass = 100.0,
        .ask = {
            .score = HDP_SCORE_LDA_NEAREST,
            .nearest_weight = 3.0,
            .tolerance = 1e-5,
            .max_iter = 100,
            .score_tolerance = 1e-6,
            .prune_weight = 3e-2,
            .topic_threshold = 1e-3,
        },
    };
}

const char *const hdp_method_names[HDP_METHOD_COUNT + 1] = {
    "local_hdp", "local_lda", "shared_lda", "shared_hdp", "bow", "bow_category", NULL};
const char *const hdp_score_names[HDP_SCORE_COUNT + 1] = {"lda", "hdp_bound", "lda_nearest", NULL};
const char *const hdp_replay_names[HDP_REPLAY_COUNT + 1] = {"newest", "new_last", "random", NULL};
const char *const hdp_rate_names[HDP_RATE_COUNT + 1] = {"per_update", "per_view", NULL};

/* a and b equal, '-' in b read as '_' */
static bool same_name(const char *a, const char *b)
{
    for (; *a && (*a == *b || (*a == '_' && *b == '-')); a++, b++)
        ;
    return *a == '\0' && *b == '\0';
}

int hdp_name_find(const char *const *names, const char *name)
{
    for (int i = 0; names && name && names[i]; i++)
        if (same_name(names[i], name))
            return i;
    return -1;
}

static bool positive(double x) { return isfinite(x) && x > 0.0; }
static bool unit_interval(double x) { return isfinite(x) && x >= 0.0 && x < 1.0; }
static bool iter_cap(uint32_t n) { return n >= 1 && n <= 10000; }

void hdp_config_method_default(hdp_config *cfg, hdp_method method)
{
    if (!cfg)
        return;
    hdp_config_default(cfg);
    cfg->method = method;
    if (method == HDP_METHOD_BOW_CATEGORY)
        cfg->eta = 1.0; /* Laplace smoothing of the word counts */
    /* gensim's E-step tolerance: 3e-4 was chosen for Local-HDP's category
     * models; the shared model's views lose 3 points by it (docs/core.md) */
    if (method == HDP_METHOD_SHARED_HDP)
        cfg->estep_tolerance = 1e-4;
}

hdp_status hdp_config_check(const hdp_config *c)
{
    if (!c)
        return HDP_ERR_NULL;
    if (c->max_categories < 1 || c->max_categories > 4096)
        return HDP_ERR_CFG_MAX_CATEGORIES;
    if (c->max_topics < 2 || c->max_topics > 1000)
        return HDP_ERR_CFG_MAX_TOPICS;
    if (c->max_view_topics < 2 || c->max_view_topics > c->max_topics)
        return HDP_ERR_CFG_MAX_VIEW_TOPICS;
    if (c->vocab_size < 2 || c->vocab_size > 1000000)
        return HDP_ERR_CFG_VOCAB;
    if (c->max_view_words < 1 || c->max_view_words > c->vocab_size)
        return HDP_ERR_CFG_MAX_VIEW_WORDS;
    if (c->max_stored_views < 1 || c->max_stored_views > 1000)
        return HDP_ERR_CFG_MAX_STORED_VIEWS;
    if (!positive(c->alpha0))
        return HDP_ERR_CFG_ALPHA0;
    if (!positive(c->gamma))
        return HDP_ERR_CFG_GAMMA;
    if (!positive(c->eta))
        return HDP_ERR_CFG_ETA;
    if (!positive(c->tau0))
        return HDP_ERR_CFG_TAU0;
    if (!(isfinite(c->kappa) && c->kappa > 0.5 && c->kappa <= 1.0))
        return HDP_ERR_CFG_KAPPA;
    if (!positive(c->estep_tolerance))
        return HDP_ERR_CFG_TOLERANCE;
    if (!iter_cap(c->estep_max_iter))
        return HDP_ERR_CFG_MAX_ITER;
    if (c->replay_views > c->max_stored_views)
        return HDP_ERR_CFG_REPLAY;
    if (!unit_interval(c->estep_prune_weight))
        return HDP_ERR_CFG_THRESHOLD;
    const hdp_status ask = hdp_ask_check(&c->ask);
    if (ask != HDP_OK)
        return ask;
    if ((unsigned)c->method >= HDP_METHOD_COUNT)
        return HDP_ERR_CFG_METHOD;
    if (!iter_cap(c->gibbs_sweeps) || c->max_view_tokens < 1 || c->max_view_tokens > 65535)
        return HDP_ERR_CFG_GIBBS;
    if ((unsigned)c->replay_order >= HDP_REPLAY_COUNT || (unsigned)c->rate_step >= HDP_RATE_COUNT ||
        c->teach_passes < 1 || c->teach_passes > 100)
        return HDP_ERR_CFG_TEACH;
    if (!positive(c->init_mass))
        return HDP_ERR_CFG_INIT;
    return HDP_OK;
}

hdp_status hdp_ask_check(const hdp_ask_options *a)
{
    if (!a)
        return HDP_ERR_NULL;
    if (!positive(a->tolerance) || !(isfinite(a->score_tolerance) && a->score_tolerance >= 0.0))
        return HDP_ERR_CFG_TOLERANCE;
    if (!iter_cap(a->max_iter))
        return HDP_ERR_CFG_MAX_ITER;
    if (!unit_interval(a->topic_threshold) || !unit_interval(a->prune_weight))
        return HDP_ERR_CFG_THRESHOLD;
    if ((unsigned)a->score >= HDP_SCORE_COUNT || !(isfinite(a->nearest_weight) && a->nearest_weight >= 0.0))
        return HDP_ERR_CFG_SCORE;
    return HDP_OK;
}
