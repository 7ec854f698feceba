#include "change.h"

#include <string.h>

void rec_dedup_init(rec_dedup *d, rec_dedup_entry *storage, uint32_t capacity)
{
    d->entries = storage;
    d->capacity = capacity;
    rec_dedup_clear(d);
}

void rec_dedup_clear(rec_dedup *d)
{
    d->count = 0;
    d->next = 0;
    d->n_senders = 0;
}

const rec_dedup_entry *rec_dedup_at(const rec_dedup *d, uint32_t i)
{
    uint32_t oldest = d->count < d->capacity ? 0 : d->next;
    return &d->entries[(oldest + i) % d->capacity];
}

/* A linear scan, newest first: teach and correct wait for an fsync anyway,
 * which costs far more than scanning a few thousand entries. */
const rec_dedup_entry *rec_dedup_find(const rec_dedup *d, int64_t client_id, int64_t request_id)
{
    for (uint32_t i = d->count; i-- > 0;) {
        const rec_dedup_entry *e = rec_dedup_at(d, i);
        if (e->client_id == client_id && e->request_id == request_id)
            return e;
    }
    return NULL;
}

void rec_dedup_add(rec_dedup *d, int64_t client_id, int64_t request_id, uint64_t seq)
{
    if (d->capacity == 0)
        return;
    d->entries[d->next] = (rec_dedup_entry){client_id, request_id, seq};
    d->next = (d->next + 1) % d->capacity;
    if (d->count < d->capacity)
        d->count++;
}

void rec_dedup_note_sender(rec_dedup *d, uint32_t principal, uint64_t counter)
{
    if (!principal)
        return;
    for (uint32_t i = 0; i < d->n_senders; i++)
        if (d->senders[i].principal == principal) {
            if (counter > d->senders[i].counter)
                d->senders[i].counter = counter;
            return;
        }
    if (d->n_senders < REC_MAX_SENDERS)
        d->senders[d->n_senders++] = (rec_sender_fresh){principal, counter};
}

uint64_t rec_hash64(const void *bytes, size_t n)
{
    const uint8_t *p = bytes;
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 0x100000001b3ULL;
    return h;
}

hdp_status rec_change_apply(hdp_model *m, rec_dedup *d, const rec_change *c)
{
    hdp_bow view = {c->ids, c->counts, c->n};
    hdp_status st;
    if (c->op == REC_OP_TEACH)
        st = hdp_teach(m, c->label, &view);
    else if (c->op == REC_OP_CORRECT)
        st = hdp_correct(m, c->label, &view);
    else
        return HDP_ERR_NULL; /* not a change: callers never pass one */
    if (st == HDP_OK) {
        rec_dedup_add(d, c->client_id, c->request_id, c->seq);
        rec_dedup_note_sender(d, c->principal, c->counter);
    }
    return st;
}
