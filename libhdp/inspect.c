/* Read-only views of what a category has learned (hdp_category_topics,
 * hdp_category_view): for tools, bindings and debugging, never used by
 * teach or ask. */
#include "internal.h"

static void hdp_topics(const hdp_model *m, const hdpi_category *c, hdp_real *weight, hdp_real *word)
{
    const size_t KV = (size_t)m->cfg.max_topics * m->cfg.vocab_size;
    if (weight)
        hdpi_stick_weights(m, c, weight);
    for (size_t i = 0; word && i < KV; i++)
        word[i] = c->lambda[i] + (hdp_real)m->cfg.eta;
}

static void lda_topics(const hdp_model *m, const hdpi_category *c, hdp_real *weight, hdp_real *word)
{
    const uint32_t K = m->cfg.max_topics;
    const size_t KV = (size_t)K * m->cfg.vocab_size;
    double total = 0.0;
    for (uint32_t k = 0; k < K; k++)
        total += c->nk[k];
    for (uint32_t k = 0; weight && k < K; k++)
        weight[k] = total > 0.0 ? (hdp_real)(c->nk[k] / total) : 0;
    for (size_t i = 0; word && i < KV; i++)
        word[i] = (hdp_real)c->nkw[i];
}

hdp_status hdp_category_topics(const hdp_model *m, uint32_t index, hdp_real *weight, hdp_real *word)
{
    if (!m)
        return HDP_ERR_NULL;
    if (index >= m->n_categories)
        return HDP_ERR_CATEGORY_INDEX;
    const hdpi_category *c = m->shared ? m->shared : &m->cat[index];
    if (c->lambda)
        hdp_topics(m, c, weight, word);
    else if (c->nkw)
        lda_topics(m, c, weight, word);
    else
        return HDP_ERR_NO_TOPICS;
    return HDP_OK;
}

hdp_status hdp_category_view(const hdp_model *m, uint32_t index, uint32_t j, hdp_bow *view)
{
    if (!m || !view)
        return HDP_ERR_NULL;
    if (index >= m->n_categories)
        return HDP_ERR_CATEGORY_INDEX;
    const hdpi_category *c = &m->cat[index];
    if (j >= c->ring_count)
        return HDP_ERR_VIEW_INDEX;
    *view = hdpi_ring_view(m, c, hdpi_ring_slot(m, c, j));
    return HDP_OK;
}
