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

rec_fleet_entry *rec_fleet_find(rec_fleet *f, const char *label)
{
    for (uint32_t i = 0; i < f->n; i++)
        if (strncmp(f->e[i].label, label, HDP_LABEL_MAX) == 0)
            return &f->e[i];
    return NULL;
}

/* Frees the slot of the tombstone with the lowest version; 0, or -1 when
 * every entry is a known label. */
static int drop_oldest_tombstone(rec_fleet *f)
{
    int at = -1;
    for (uint32_t i = 0; i < f->n; i++)
        if (f->e[i].state == REC_FLEET_FORGOTTEN && (at < 0 || f->e[i].version < f->e[at].version))
            at = (int)i;
    if (at < 0)
        return -1;
    f->e[at] = f->e[--f->n];
    return 0;
}

rec_fleet_entry *rec_fleet_set(rec_fleet *f, const char *label, uint8_t state, uint64_t version,
                               uint32_t origin)
{
    rec_fleet_entry *e = rec_fleet_find(f, label);
    if (!e) {
        if (f->n == REC_FLEET_MAX && drop_oldest_tombstone(f) != 0)
            return NULL;
        e = &f->e[f->n++];
        memset(e, 0, sizeof *e);
        memcpy(e->label, label, strnlen(label, HDP_LABEL_MAX - 1));
    }
    e->state = state;
    e->version = version;
    e->origin = origin;
    e->renamed_to[0] = '\0';
    return e;
}

static int has_label(const hdp_model *m, const char *label)
{
    for (uint32_t i = 0; i < hdp_num_categories(m); i++) {
        hdp_category_info info;
        if (hdp_category(m, i, &info) == HDP_OK && strcmp(info.label, label) == 0)
            return 1;
    }
    return 0;
}

/* Imports c's blob; with REC_CHANGE_REPLACE, instead of what the model
 * holds of the label: a rename aside, the import, then a forget of the old
 * one, so that a blob the core refuses leaves the model as it was. */
static hdp_status replace_with(hdp_model *m, rec_fleet *f, const rec_change *c)
{
    static const char aside[] = "~fleet-replaced";
    hdp_import_report rep;
    int replace = (c->flags & REC_CHANGE_REPLACE) && has_label(m, c->label);
    hdp_status st = replace ? hdp_category_rename(m, c->label, aside) : HDP_OK;
    if (st != HDP_OK)
        return st;
    st = hdp_category_import(m, c->blob, c->blob_bytes, &rep);
    if (replace)
        (void)(st == HDP_OK ? hdp_category_forget(m, aside) : hdp_category_rename(m, aside, c->label));
    if (st == HDP_OK && f)
        f->last_import = (int)rep.action;
    return st;
}

/* A fleet op on the model; the fleet table is set by the caller on success. */
static hdp_status apply_fleet_op(hdp_model *m, rec_fleet *f, const rec_change *c)
{
    switch (c->op) {
    case REC_OP_FORGET: /* a tombstone of a label this robot never had is still taken */
        return has_label(m, c->label) ? hdp_category_forget(m, c->label) : HDP_OK;
    case REC_OP_UNDO: /* its result: the category as the undo left it, or gone */
        if (!(c->flags & REC_CHANGE_BLOB))
            return has_label(m, c->label) ? hdp_category_forget(m, c->label) : HDP_OK;
        return replace_with(m, f, c);
    case REC_OP_RENAME:
        return hdp_category_rename(m, c->label, c->label2);
    case REC_OP_IMPORT:
        return replace_with(m, f, c);
    default:
        return HDP_ERR_NULL;
    }
}

hdp_status rec_change_apply_fleet(hdp_model *m, rec_dedup *d, rec_fleet *f, const rec_change *c)
{
    if (f && c->clock_ms)
        hdp_set_clock(m, c->clock_ms);
    hdp_status st = c->op == REC_OP_TEACH || c->op == REC_OP_CORRECT ? rec_change_apply(m, d, c)
                                                                    : apply_fleet_op(m, f, c);
    if (st != HDP_OK)
        return st;
    if (c->op != REC_OP_TEACH && c->op != REC_OP_CORRECT && c->client_id) { /* a person's */
        rec_dedup_add(d, c->client_id, c->request_id, c->seq);
        rec_dedup_note_sender(d, c->principal, c->counter);
    }
    if (!f)
        return HDP_OK;
    int gone = c->op == REC_OP_FORGET || c->op == REC_OP_RENAME ||
               (c->op == REC_OP_UNDO && !has_label(m, c->label));
    rec_fleet_entry *e = rec_fleet_set(f, c->label, gone ? REC_FLEET_FORGOTTEN : REC_FLEET_KNOWN,
                                       c->version, c->origin);
    if (e && c->op == REC_OP_FORGET && c->label2[0]) /* a rename's tombstone from the fleet */
        memcpy(e->renamed_to, c->label2, HDP_LABEL_MAX);
    if (e && c->op == REC_OP_RENAME) {
        memcpy(e->renamed_to, c->label2, HDP_LABEL_MAX);
        rec_fleet_set(f, c->label2, REC_FLEET_KNOWN, c->version, c->origin);
    }
    return HDP_OK;
}
