/* The arena: one caller buffer holding the model struct, every category's
 * learned state and derived caches, and the per-view scratch. The same walk
 * measures (base == NULL) and places, so hdp_arena_bytes() is exact. */
#include "internal.h"

#include <string.h>

typedef struct cursor {
    unsigned char *base; /* NULL: measure only */
    size_t used;
} cursor;

static void *take(cursor *c, size_t bytes)
{
    c->used = (c->used + HDP_ARENA_ALIGN - 1) & ~(size_t)(HDP_ARENA_ALIGN - 1);
    void *p = c->base ? c->base + c->used : NULL;
    c->used += bytes;
    return p;
}

#define TAKE(c, type, count) ((type *)take((c), sizeof(type) * (size_t)(count)))

static bool is_hdp(hdp_method method, bool shared_slot)
{
    return shared_slot ? method == HDP_METHOD_SHARED_HDP : method == HDP_METHOD_LOCAL_HDP;
}

static bool is_lda(hdp_method method, bool shared_slot)
{
    return shared_slot ? method == HDP_METHOD_SHARED_LDA
                       : method == HDP_METHOD_LOCAL_LDA || method == HDP_METHOD_SHARED_LDA;
}

/* A category slot, or the shared model's slot: only the arrays its method uses. */
static void layout_category(cursor *c, const hdp_config *cfg, hdpi_category *cat, bool shared_slot)
{
    const size_t K = cfg->max_topics, V = cfg->vocab_size;
    const size_t S = cfg->max_stored_views, W = cfg->max_view_words, Z = cfg->max_view_tokens;
    hdpi_category tmp;
    hdpi_category *d = cat ? cat : &tmp;
    *d = (hdpi_category){0};
    if (!shared_slot) {
        d->ring_n = TAKE(c, uint32_t, S);
        d->ring_ids = TAKE(c, uint32_t, S * W);
        d->ring_counts = TAKE(c, hdp_real, S * W);
    }
    if (is_hdp(cfg->method, shared_slot)) {
        d->lambda = TAKE(c, hdp_real, K * V);
        d->lambda_sum = TAKE(c, hdp_real, K);
        d->stick_ss = TAKE(c, hdp_real, K);
        d->lda_alpha = TAKE(c, hdp_real, K);
        d->active = TAKE(c, uint32_t, K);
        d->lda_beta_t = TAKE(c, hdp_real, V * K);
        d->lda_log_top = TAKE(c, double, V);
        if (!shared_slot) {
            d->ring_top = TAKE(c, hdp_real, V);
            d->self_scores = TAKE(c, hdp_real, S);
        }
    }
    if (is_lda(cfg->method, shared_slot) && !(cfg->method == HDP_METHOD_SHARED_LDA && !shared_slot)) {
        d->nkw = TAKE(c, uint32_t, K * V);
        d->nk = TAKE(c, uint32_t, K);
    }
    if (is_lda(cfg->method, false) && !shared_slot)
        d->z = TAKE(c, uint16_t, S * Z);
    if (cfg->method == HDP_METHOD_BOW_CATEGORY && !shared_slot)
        d->word_total = TAKE(c, hdp_real, V + 1);
    if (cfg->method == HDP_METHOD_SHARED_HDP && !shared_slot)
        d->theta = TAKE(c, hdp_real, S * K);
}

static void layout_scratch(cursor *c, const hdp_config *cfg, hdp_scratch *s)
{
    const size_t K = cfg->max_topics, T = cfg->max_view_topics, N = cfg->max_view_words;
    const size_t V = cfg->vocab_size, C = cfg->max_categories;
    hdp_scratch tmp;
    hdp_scratch *d = s ? s : &tmp;
    d->elogbeta = TAKE(c, hdp_real, N * K);
    d->elog_top = TAKE(c, hdp_real, K);
    d->elog_view = TAKE(c, hdp_real, T);
    d->varphi = TAKE(c, hdp_real, T * K);
    d->varphi_t = TAKE(c, hdp_real, K * T);
    d->log_varphi = TAKE(c, hdp_real, T * K);
    d->zeta = TAKE(c, hdp_real, N * T);
    d->zeta_w = TAKE(c, hdp_real, T * N);
    d->log_zeta = TAKE(c, hdp_real, N * T);
    d->data = TAKE(c, hdp_real, N * T);
    d->a = TAKE(c, hdp_real, T);
    d->b = TAKE(c, hdp_real, T);
    d->ss_lambda = TAKE(c, hdp_real, K * N);
    d->ss_sticks = TAKE(c, hdp_real, K);
    d->gamma = TAKE(c, hdp_real, K);
    d->last_gamma = TAKE(c, hdp_real, K);
    d->exp_theta = TAKE(c, hdp_real, K);
    d->elog_theta = TAKE(c, hdp_real, K);
    d->phinorm = TAKE(c, hdp_real, N);
    d->scores = TAKE(c, hdp_real, C);
    d->order = TAKE(c, uint32_t, C);
    d->bounds = TAKE(c, double, C);
    d->top = TAKE(c, uint32_t, C);
    d->perm = TAKE(c, uint32_t, K);
    d->row = TAKE(c, hdp_real, K > V ? K : V);
    d->seen = TAKE(c, uint32_t, V);
    d->label_at = TAKE(c, size_t, C);
    d->view_theta = TAKE(c, hdp_real, K);
    d->hist = TAKE(c, hdp_real, V);
    d->zq = TAKE(c, uint16_t, cfg->max_view_tokens);
    d->words = TAKE(c, uint32_t, cfg->max_view_tokens);
    d->import_ids = TAKE(c, uint32_t, N);
    d->import_counts = TAKE(c, hdp_real, N);
    d->ndk = TAKE(c, uint32_t, K);
    d->prob = TAKE(c, hdp_real, K);
    if (cfg->method == HDP_METHOD_LOCAL_HDP) {
        d->plan = TAKE(c, uint32_t, cfg->max_stored_views + 1);
        d->keep_lambda = TAKE(c, hdp_real, K * V);
        d->keep_sums = TAKE(c, hdp_real, 2 * K);
    }
}

size_t hdpi_layout(const hdp_config *cfg, unsigned char *base, hdp_model *m)
{
    cursor c = {base, 0};
    take(&c, sizeof(hdp_model));
    hdpi_category *cats = TAKE(&c, hdpi_category, cfg->max_categories);
    if (m)
        m->cat = cats;
    for (uint32_t i = 0; i < cfg->max_categories; i++)
        layout_category(&c, cfg, m ? &cats[i] : NULL, false);
    const bool shared = cfg->method == HDP_METHOD_SHARED_LDA || cfg->method == HDP_METHOD_SHARED_HDP;
    hdpi_category *shared_slot = shared ? TAKE(&c, hdpi_category, 1) : NULL;
    if (shared)
        layout_category(&c, cfg, m ? shared_slot : NULL, true);
    if (m)
        m->shared = shared_slot;
    hdpi_category *spare = shared ? NULL : TAKE(&c, hdpi_category, 2);
    for (uint32_t i = 0; !shared && i < 2; i++)
        layout_category(&c, cfg, m ? &spare[i] : NULL, false);
    if (m)
        m->spare = spare;
    layout_scratch(&c, cfg, m ? &m->s : NULL);
    return c.used;
}

#define COPY(field, count)                                                          \
    do {                                                                            \
        if (src->field)                                                             \
            memcpy(dst->field, src->field, sizeof *src->field * (size_t)(count));    \
    } while (0)

void hdpi_slot_copy(const hdp_config *cfg, hdpi_category *dst, const hdpi_category *src)
{
    const size_t K = cfg->max_topics, V = cfg->vocab_size;
    const size_t S = cfg->max_stored_views, W = cfg->max_view_words, Z = cfg->max_view_tokens;
    COPY(ring_n, S);
    COPY(ring_ids, S * W);
    COPY(ring_counts, S * W);
    COPY(lambda, K * V);
    COPY(lambda_sum, K);
    COPY(stick_ss, K);
    COPY(lda_alpha, K);
    COPY(active, K);
    COPY(lda_beta_t, V * K);
    COPY(lda_log_top, V);
    COPY(ring_top, V);
    COPY(self_scores, S);
    COPY(nkw, K * V);
    COPY(nk, K);
    COPY(z, S * Z);
    COPY(word_total, V + 1);
    COPY(theta, S * K);
    memcpy(dst->label, src->label, HDP_LABEL_MAX);
    dst->views_taught = src->views_taught;
    dst->corrections = src->corrections;
    dst->updates = src->updates;
    dst->ring_count = src->ring_count;
    dst->ring_next = src->ring_next;
    dst->n_active = src->n_active;
    dst->topics_used = src->topics_used;
    dst->self_fresh = src->self_fresh;
    dst->rng = src->rng;
    dst->prov = src->prov;
}

#undef COPY

size_t hdp_arena_bytes(const hdp_config *cfg)
{
    if (hdp_config_check(cfg) != HDP_OK)
        return 0;
    return hdpi_layout(cfg, NULL, NULL);
}

uint32_t hdp_abi(void)
{
    return HDP_ABI;
}

hdp_status hdp_init_abi(const hdp_config *cfg, void *arena, size_t arena_bytes, hdp_model **out, uint32_t abi)
{
    if (abi != HDP_ABI) /* before reading cfg, whose layout may be another build's */
        return HDP_ERR_ABI;
    if (!cfg || !arena || !out)
        return HDP_ERR_NULL;
    const hdp_status st = hdp_config_check(cfg);
    if (st != HDP_OK)
        return st;
    if ((uintptr_t)arena % HDP_ARENA_ALIGN)
        return HDP_ERR_ARENA_ALIGN;
    if (arena_bytes < hdpi_layout(cfg, NULL, NULL))
        return HDP_ERR_ARENA_SMALL;
    hdp_model *m = arena;
    *m = (hdp_model){.cfg = *cfg, .taught = *cfg};
    hdpi_layout(cfg, arena, m);
    m->s.seen_epoch = 0;
    for (uint32_t v = 0; v < cfg->vocab_size; v++)
        m->s.seen[v] = 0;
    if (hdpi_ops(m)->init)
        hdpi_ops(m)->init(m);
    *out = m;
    return HDP_OK;
}
