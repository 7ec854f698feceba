/* The ring of stored views every category keeps (the newest max_stored_views
 * views taught), and the chi-squared distances of an asked view's normalised
 * words to them: the nearest-view term of Local-HDP's shipped score and the
 * BoW baselines' whole model. */
#include "internal.h"

#include <string.h>

void hdpi_ring_store(const hdp_model *m, hdpi_category *c, const hdp_bow *view)
{
    const uint32_t S = m->cfg.max_stored_views, W = m->cfg.max_view_words;
    const uint32_t slot = c->ring_next;
    memcpy(&c->ring_ids[(size_t)slot * W], view->ids, sizeof(uint32_t) * view->n);
    memcpy(&c->ring_counts[(size_t)slot * W], view->counts, sizeof(hdp_real) * view->n);
    c->ring_n[slot] = view->n;
    c->ring_next = (slot + 1) % S;
    if (c->ring_count < S)
        c->ring_count++;
    if (c->ring_top)
        hdpi_ring_top(m, c);
}

void hdpi_ring_top(const hdp_model *m, hdpi_category *c)
{
    memset(c->ring_top, 0, sizeof(hdp_real) * m->cfg.vocab_size);
    for (uint32_t slot = 0; slot < c->ring_count; slot++) {
        const hdp_bow v = hdpi_ring_view(m, c, slot);
        double total = 0.0;
        for (uint32_t n = 0; n < v.n; n++)
            total += v.counts[n];
        for (uint32_t n = 0; n < v.n; n++) {
            const hdp_real q = (hdp_real)(v.counts[n] / total);
            c->ring_top[v.ids[n]] = q > c->ring_top[v.ids[n]] ? q : c->ring_top[v.ids[n]];
        }
    }
}

hdp_bow hdpi_ring_view(const hdp_model *m, const hdpi_category *c, uint32_t slot)
{
    const size_t W = m->cfg.max_view_words;
    return (hdp_bow){&c->ring_ids[slot * W], &c->ring_counts[slot * W], c->ring_n[slot]};
}

uint32_t hdpi_ring_slot(const hdp_model *m, const hdpi_category *c, uint32_t j)
{
    const uint32_t S = m->cfg.max_stored_views;
    return ((c->ring_count < S ? 0 : c->ring_next) + j) % S;
}

void hdpi_hist_prepare(hdp_model *m, const hdp_bow *view)
{
    double total = 0.0; /* hist[w] is valid where seen[w] holds the view's stamp */
    for (uint32_t n = 0; n < view->n; n++)
        total += view->counts[n];
    for (uint32_t n = 0; n < view->n; n++)
        m->s.hist[view->ids[n]] = (hdp_real)(view->counts[n] / total);
}

double hdpi_chi2(double p, double q)
{
    return p + q > 0.0 ? (p - q) * (p - q) / (p + q) : 0.0;
}

double hdpi_chi2_to(const hdp_model *m, const hdp_bow *stored)
{
    double total = 0.0, overlap = 0.0, d = 0.0;
    for (uint32_t n = 0; n < stored->n; n++)
        total += stored->counts[n];
    for (uint32_t n = 0; n < stored->n; n++) {
        const uint32_t w = stored->ids[n];
        const double p = m->s.seen[w] == m->s.seen_epoch ? m->s.hist[w] : 0.0;
        d += hdpi_chi2(p, stored->counts[n] / total);
        overlap += p;
    }
    return d + (1.0 - overlap); /* the asked view's words the stored one lacks */
}

double hdpi_nearest_chi2_but(const hdp_model *m, const hdpi_category *c, uint32_t skip, double none)
{
    double best = none;
    for (uint32_t slot = 0; slot < c->ring_count; slot++) {
        if (slot == skip)
            continue;
        const hdp_bow stored = hdpi_ring_view(m, c, slot);
        const double d = hdpi_chi2_to(m, &stored);
        best = d < best ? d : best;
    }
    return best;
}

double hdpi_nearest_chi2(const hdp_model *m, const hdpi_category *c)
{
    return hdpi_nearest_chi2_but(m, c, UINT32_MAX, INFINITY);
}

/* With p the view's and q a stored view's normalised words, chi2 = sum_w
 * (p_w + q_w) - 4 sum_w p_w q_w / (p_w + q_w) = 2 - 4 sum_w p_w q_w / (p_w +
 * q_w), each term increasing in q_w: q_w <= ring_top_w bounds it for every
 * stored view at once. */
double hdpi_nearest_lower(const hdp_model *m, const hdpi_category *c, const hdp_bow *view)
{
    double shared = 0.0;
    for (uint32_t n = 0; n < view->n; n++) {
        const double p = m->s.hist[view->ids[n]], q = c->ring_top[view->ids[n]];
        shared += p * q / (p + q);
    }
    const double lower = 2.0 - 4.0 * shared - HDPI_BOUND_SLACK;
    return lower > 0.0 && c->ring_count > 0 ? lower : 0.0;
}
