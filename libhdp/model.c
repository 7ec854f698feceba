/* The core's calls, whatever the method: teach / correct / ask and the
 * category table. What a method does is its ops (methods.c). */
#include "internal.h"

#include <string.h>

uint64_t hdpi_label_key(const hdp_model *m, const char *label)
{
    uint64_t h = 0xcbf29ce484222325ull; /* FNV-1a, 64 bits */
    for (uint32_t i = 0; i < HDP_LABEL_MAX && label[i] != '\0'; i++)
        h = (h ^ (unsigned char)label[i]) * 0x100000001b3ull;
    return m->cfg.seed ^ h;
}

void hdpi_category_init(const hdp_model *m, uint32_t index, const char *label)
{
    hdpi_category *c = &m->cat[index];
    memset(c->label, 0, sizeof c->label);
    c->views_taught = c->corrections = c->updates = 0;
    c->ring_count = c->ring_next = 0;
    c->prov = (hdp_provenance){0};
    hdpi_ops(m)->slot_init(m, c, hdpi_label_key(m, label));
}

hdp_status hdpi_check_label(const char *label)
{
    if (!label)
        return HDP_ERR_NULL;
    if (label[0] == '\0')
        return HDP_ERR_LABEL_EMPTY;
    for (uint32_t i = 0; i < HDP_LABEL_MAX; i++)
        if (label[i] == '\0')
            return HDP_OK;
    return HDP_ERR_LABEL_TOO_LONG;
}

uint32_t hdpi_next_epoch(hdp_model *m)
{
    hdp_scratch *s = &m->s;
    if (++s->seen_epoch == 0) {
        memset(s->seen, 0, sizeof(uint32_t) * m->cfg.vocab_size);
        s->seen_epoch = 1;
    }
    return s->seen_epoch;
}

hdp_status hdpi_check_view(hdp_model *m, const hdp_bow *view)
{
    if (!view)
        return HDP_ERR_NULL;
    if (view->n == 0)
        return HDP_ERR_VIEW_EMPTY;
    if (!view->ids || !view->counts)
        return HDP_ERR_NULL;
    if (view->n > m->cfg.max_view_words)
        return HDP_ERR_VIEW_TOO_MANY_WORDS;
    const uint32_t V = m->cfg.vocab_size;
    for (uint32_t n = 0; n < view->n; n++) {
        if (view->ids[n] >= V)
            return HDP_ERR_WORD_ID;
        const double count = view->counts[n];
        if (!(isfinite(count) && count > 0.0))
            return HDP_ERR_COUNT;
    }
    const uint32_t epoch = hdpi_next_epoch(m);
    for (uint32_t n = 0; n < view->n; n++) {
        if (m->s.seen[view->ids[n]] == epoch)
            return HDP_ERR_WORD_DUPLICATE;
        m->s.seen[view->ids[n]] = epoch;
    }
    if (hdpi_ops(m)->tokens && hdpi_view_tokens(view) > m->cfg.max_view_tokens)
        return HDP_ERR_VIEW_TOO_MANY_TOKENS;
    return HDP_OK;
}

uint32_t hdpi_find_label(const hdp_model *m, const char *label)
{
    for (uint32_t i = 0; i < m->n_categories; i++)
        if (strncmp(m->cat[i].label, label, HDP_LABEL_MAX) == 0)
            return i;
    return UINT32_MAX;
}

/* What a teach or correct of c records: its provenance, and (per-category
 * methods) the undo record, the state before it kept in the spare that
 * backed it up. */
static void note_learned(hdp_model *m, hdpi_category *c, bool is_new)
{
    if (is_new) {
        memcpy(c->prov.origin, m->origin, HDP_ORIGIN_MAX);
        c->prov.created_ms = m->clock_ms;
    }
    c->prov.changed_ms = m->clock_ms;
    if (!m->spare)
        return;
    m->undo_slot = 1u - m->undo_slot;
    m->undo_valid = true;
    m->undo_new = is_new;
    memcpy(m->undo_label, c->label, HDP_LABEL_MAX);
}

static hdp_status learn(hdp_model *m, const char *label, const hdp_bow *view, bool correction)
{
    if (!m)
        return HDP_ERR_NULL;
    hdp_status st = hdpi_check_label(label);
    if (st == HDP_OK)
        st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    uint32_t index = hdpi_find_label(m, label);
    const bool is_new = index == UINT32_MAX;
    if (is_new) {
        if (correction)
            return HDP_ERR_UNKNOWN_LABEL;
        if (m->n_categories == m->cfg.max_categories)
            return HDP_ERR_TABLE_FULL;
        index = m->n_categories;
        hdpi_category_init(m, index, label); /* a free slot: not part of the model until committed */
    }
    hdpi_category *c = &m->cat[index];
    if (m->spare && !is_new) /* the other spare: the undo record stays until this succeeds */
        hdpi_slot_copy(&m->cfg, &m->spare[1u - m->undo_slot], c);
    const double scale = c->views_taught + 1.0;
    st = hdpi_ops(m)->teach(m, c, view, scale);
    if (st != HDP_OK)
        return st;
    if (is_new) {
        memcpy(c->label, label, strlen(label) + 1);
        m->n_categories++;
    }
    c->views_taught++;
    c->corrections += correction;
    note_learned(m, c, is_new);
    return HDP_OK;
}

hdp_status hdp_teach(hdp_model *m, const char *label, const hdp_bow *view)
{
    return learn(m, label, view, false);
}

hdp_status hdp_correct(hdp_model *m, const char *true_label, const hdp_bow *view)
{
    return learn(m, true_label, view, true);
}

void hdpi_ask_prepare(hdp_model *m, const hdp_bow *view)
{
    if (hdpi_ops(m)->prepare)
        hdpi_ops(m)->prepare(m, view);
}

hdp_real hdpi_ask_score(hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    return hdpi_ops(m)->score(m, c, view);
}

/* Category a ranks before b: a higher score, or the same and a lower index
 * (hdpi_rank's stable order). */
static bool ranks_before(const hdp_real *scores, uint32_t a, uint32_t b)
{
    return scores[a] > scores[b] || (scores[a] == scores[b] && a < b);
}

/* Category i into the best `want` scored so far (s->top, n of them). */
static uint32_t keep_best(hdp_scratch *s, uint32_t n, uint32_t want, uint32_t i)
{
    if (n == want && !ranks_before(s->scores, i, s->top[want - 1]))
        return n;
    uint32_t j = n < want ? n++ : want - 1; /* a new last entry, or in place of the last */
    for (; j > 0 && ranks_before(s->scores, i, s->top[j - 1]); j--)
        s->top[j] = s->top[j - 1];
    s->top[j] = i;
    return n;
}

/* The categories in the order of their bounds, highest first (a bound that
 * is not finite first: it prunes nothing). */
static void order_by_bound(hdp_model *m, const hdpi_method_ops *ops, const hdp_bow *view)
{
    hdp_scratch *s = &m->s;
    for (uint32_t i = 0; i < m->n_categories; i++) {
        const double b = ops->bound(m, &m->cat[i], view);
        s->bounds[i] = isfinite(b) ? b : INFINITY;
        uint32_t j = i;
        for (; j > 0 && s->bounds[s->order[j - 1]] < s->bounds[i]; j--)
            s->order[j] = s->order[j - 1];
        s->order[j] = i;
    }
}

/* The exact best `want` categories: scored in bound order until the
 * want-th best score so far beats every bound left. */
static hdp_status ask_pruned(hdp_model *m, const hdp_bow *view, uint32_t want, hdp_answer *ans)
{
    const hdpi_method_ops *ops = hdpi_ops(m);
    hdp_scratch *s = &m->s;
    order_by_bound(m, ops, view);
    uint32_t kept = 0, scored = 0;
    for (uint32_t j = 0; j < m->n_categories; j++) {
        const uint32_t i = s->order[j];
        if (kept == want && s->scores[s->top[want - 1]] > s->bounds[i])
            break;
        if (kept == want && ops->refine && s->scores[s->top[want - 1]] > ops->refine(m, &m->cat[i], view))
            continue;
        s->scores[i] = ops->score(m, &m->cat[i], view);
        scored++;
        if (!isfinite(s->scores[i]))
            return HDP_ERR_NUMERIC;
        kept = keep_best(s, kept, want, i);
    }
    s->evaluated = scored;
    for (uint32_t r = 0; r < want; r++) {
        ans->ranked[r] = s->top[r];
        ans->scores[r] = s->scores[s->top[r]];
    }
    ans->n = want;
    ans->best = s->top[0];
    return HDP_OK;
}

hdp_status hdp_ask(hdp_model *m, const hdp_bow *view, hdp_answer *ans)
{
    if (!m || !ans || !ans->ranked || !ans->scores)
        return HDP_ERR_NULL;
    const hdp_status st = hdpi_check_view(m, view);
    if (st != HDP_OK)
        return st;
    const uint32_t C = m->n_categories;
    if (C == 0)
        return HDP_ERR_NO_CATEGORIES;
    if (ans->capacity == 0)
        return HDP_ERR_BUFFER_SMALL;
    hdpi_ask_prepare(m, view);
    if (ans->capacity < C && hdpi_ops(m)->bound)
        return ask_pruned(m, view, ans->capacity, ans);
    hdp_real *scores = m->s.scores;
    for (uint32_t i = 0; i < C; i++) {
        scores[i] = hdpi_ask_score(m, &m->cat[i], view);
        if (!isfinite(scores[i]))
            return HDP_ERR_NUMERIC;
    }
    m->s.evaluated = C;
    hdpi_rank(m, ans);
    return HDP_OK;
}

void hdpi_rank(hdp_model *m, hdp_answer *ans)
{
    const uint32_t C = m->n_categories, n = ans->capacity < C ? ans->capacity : C;
    const hdp_real *scores = m->s.scores;
    uint32_t *order = m->s.order;
    for (uint32_t i = 0; i < C; i++) { /* stable insertion, best first */
        uint32_t j = i;
        for (; j > 0 && scores[order[j - 1]] < scores[i]; j--)
            order[j] = order[j - 1];
        order[j] = i;
    }
    for (uint32_t i = 0; i < n; i++) {
        ans->ranked[i] = order[i];
        ans->scores[i] = scores[order[i]];
    }
    ans->n = n;
    ans->best = order[0];
}

uint32_t hdp_num_categories(const hdp_model *m)
{
    return m ? m->n_categories : 0;
}

hdp_status hdp_category(const hdp_model *m, uint32_t index, hdp_category_info *info)
{
    if (!m || !info)
        return HDP_ERR_NULL;
    if (index >= m->n_categories)
        return HDP_ERR_CATEGORY_INDEX;
    const hdpi_category *c = &m->cat[index];
    *info = (hdp_category_info){
        .label = c->label,
        .views_taught = c->views_taught,
        .corrections = c->corrections,
        .views_stored = c->ring_count,
        .updates = c->updates,
        .topics_used = c->topics_used,
    };
    return HDP_OK;
}

hdp_status hdp_find(const hdp_model *m, const char *label, uint32_t *index)
{
    if (!m || !label || !index)
        return HDP_ERR_NULL;
    const uint32_t i = hdpi_find_label(m, label);
    if (i == UINT32_MAX)
        return HDP_ERR_UNKNOWN_LABEL;
    *index = i;
    return HDP_OK;
}

const hdp_config *hdp_model_config(const hdp_model *m)
{
    return m ? &m->cfg : NULL;
}

hdp_status hdp_set_ask(hdp_model *m, const hdp_ask_options *ask)
{
    if (!m || !ask)
        return HDP_ERR_NULL;
    const hdp_status st = hdp_ask_check(ask);
    if (st != HDP_OK)
        return st;
    m->cfg.ask = *ask;
    if (hdpi_ops(m)->rebuild)
        hdpi_ops(m)->rebuild(m);
    return HDP_OK;
}
