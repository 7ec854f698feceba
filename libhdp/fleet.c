/* What a person and a fleet do to a model's knowledge, one category at a
 * time: the model's identity and clock, provenance, forget, undo, rename,
 * and what a decoded snapshot was taught with (docs/core.md "Fleet").
 * Category blobs are encoded and decoded in snapshot.c, with the snapshot's
 * own reader and writer. */
#include "internal.h"

#include <string.h>

bool hdpi_portable(const hdp_config *cfg)
{
    return cfg->method != HDP_METHOD_SHARED_LDA && cfg->method != HDP_METHOD_SHARED_HDP;
}

hdp_status hdp_set_origin(hdp_model *m, const char *origin)
{
    if (!m || !origin)
        return HDP_ERR_NULL;
    const char *end = memchr(origin, '\0', HDP_ORIGIN_MAX);
    if (!end)
        return HDP_ERR_LABEL_TOO_LONG;
    const size_t n = (size_t)(end - origin);
    memset(m->origin, 0, HDP_ORIGIN_MAX);
    memcpy(m->origin, origin, n);
    return HDP_OK;
}

hdp_status hdp_set_clock(hdp_model *m, uint64_t unix_ms)
{
    if (!m)
        return HDP_ERR_NULL;
    m->clock_ms = unix_ms;
    return HDP_OK;
}

hdp_status hdp_set_dictionary(hdp_model *m, uint64_t dictionary_id)
{
    if (!m)
        return HDP_ERR_NULL;
    if (m->n_categories > 0 && m->dictionary != 0 && dictionary_id != m->dictionary)
        return HDP_ERR_SNAP_DICTIONARY;
    m->dictionary = dictionary_id;
    return HDP_OK;
}

uint64_t hdp_dictionary(const hdp_model *m)
{
    return m ? m->dictionary : 0;
}

hdp_status hdp_category_provenance(const hdp_model *m, uint32_t index, hdp_provenance *out)
{
    if (!m || !out)
        return HDP_ERR_NULL;
    if (index >= m->n_categories)
        return HDP_ERR_CATEGORY_INDEX;
    *out = m->cat[index].prov;
    return HDP_OK;
}

void hdpi_note_merged(hdpi_category *c, uint64_t id)
{
    hdp_provenance *p = &c->prov;
    if (p->n_merged == HDP_MERGED_MAX) {
        memmove(p->merged, p->merged + 1, sizeof(uint64_t) * (HDP_MERGED_MAX - 1));
        p->n_merged--;
    }
    p->merged[p->n_merged++] = id;
}

void hdpi_remove_category(hdp_model *m, uint32_t index)
{
    const hdpi_category gone = m->cat[index]; /* its slot's arrays become the free slot's */
    for (uint32_t i = index; i + 1 < m->n_categories; i++)
        m->cat[i] = m->cat[i + 1];
    m->cat[--m->n_categories] = gone;
    /* the shared model's counts hold the category's views: derived again */
    if (!hdpi_portable(&m->cfg) && hdpi_ops(m)->rebuild)
        hdpi_ops(m)->rebuild(m);
}

/* The label's index, or the status of a bad or unknown label. */
static hdp_status known(const hdp_model *m, const char *label, uint32_t *index)
{
    if (!m)
        return HDP_ERR_NULL;
    const hdp_status st = hdpi_check_label(label);
    if (st != HDP_OK)
        return st;
    *index = hdpi_find_label(m, label);
    return *index == UINT32_MAX ? HDP_ERR_UNKNOWN_LABEL : HDP_OK;
}

static bool undo_is(const hdp_model *m, const char *label)
{
    return m->undo_valid && strncmp(m->undo_label, label, HDP_LABEL_MAX) == 0;
}

hdp_status hdp_category_forget(hdp_model *m, const char *label)
{
    uint32_t index = 0;
    const hdp_status st = known(m, label, &index);
    if (st != HDP_OK)
        return st;
    if (undo_is(m, label))
        m->undo_valid = false;
    hdpi_remove_category(m, index);
    return HDP_OK;
}

hdp_status hdp_category_undo(hdp_model *m, const char *label)
{
    uint32_t index = 0;
    const hdp_status st = known(m, label, &index);
    if (st != HDP_OK)
        return st;
    if (!m->spare)
        return HDP_ERR_NOT_PORTABLE;
    if (!undo_is(m, label))
        return HDP_ERR_NO_UNDO;
    m->undo_valid = false;
    if (m->undo_new) {
        hdpi_remove_category(m, index);
        return HDP_OK;
    }
    hdpi_category *c = &m->cat[index];
    hdpi_slot_copy(&m->cfg, c, &m->spare[m->undo_slot]);
    memcpy(c->label, m->undo_label, HDP_LABEL_MAX); /* renamed since: the name stays */
    c->prov.changed_ms = m->clock_ms;
    return HDP_OK;
}

hdp_status hdp_category_rename(hdp_model *m, const char *from, const char *to)
{
    uint32_t index = 0;
    hdp_status st = known(m, from, &index);
    if (st == HDP_OK)
        st = hdpi_check_label(to);
    if (st != HDP_OK)
        return st;
    if (hdpi_find_label(m, to) != UINT32_MAX)
        return HDP_ERR_LABEL_TAKEN;
    hdpi_category *c = &m->cat[index];
    memset(c->label, 0, HDP_LABEL_MAX);
    memcpy(c->label, to, strlen(to));
    if (undo_is(m, from))
        memcpy(m->undo_label, c->label, HDP_LABEL_MAX);
    return HDP_OK;
}

/* The hdp_config fields a model may differ in from what it was taught
 * with, in hdp_setting_names' order. */
#define SETTINGS(X)                                                                                            \
    X(max_categories) X(max_view_topics) X(max_view_words) X(max_stored_views) X(max_view_tokens) X(alpha0)   \
    X(gamma) X(eta) X(tau0) X(kappa) X(estep_tolerance) X(estep_max_iter) X(estep_prune_weight)              \
    X(replay_views) X(seed) X(gibbs_sweeps) X(replay_order) X(teach_passes) X(rate_step) X(init_mass)

#define NAME(field) #field,
const char *const hdp_setting_names[] = {SETTINGS(NAME) NULL};
#undef NAME

uint32_t hdpi_settings_differ(const hdp_config *a, const hdp_config *b)
{
    uint32_t bits = 0, i = 0;
#define DIFFER(field) bits |= (uint32_t)(a->field != b->field) << i++;
    SETTINGS(DIFFER)
#undef DIFFER
    return bits;
}

hdp_status hdp_model_taught(const hdp_model *m, hdp_config *taught, uint32_t *differs)
{
    if (!m || !taught)
        return HDP_ERR_NULL;
    *taught = m->taught;
    taught->ask = m->cfg.ask;
    if (differs)
        *differs = hdpi_settings_differ(&m->taught, &m->cfg);
    return HDP_OK;
}
