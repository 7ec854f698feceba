#include "fleet.h"

#include <inttypes.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hdpmsg_fleet_request_t.h"

_Static_assert(HDPMSG_FLEET_CATEGORY_T_STATE_KNOWN == REC_FLEET_KNOWN &&
                   HDPMSG_FLEET_CATEGORY_T_STATE_FORGOTTEN == REC_FLEET_FORGOTTEN,
               "fleet states");

#define RESULT_OP_BASE 16 /* result_t.op of a fleet request: 16 + fleet_request_t.op */

rec_status rec_fleet_open(rec_server *s, rec_why *why)
{
    s->blob_cap = hdp_category_export_bytes_max(&s->cfg.core);
    s->blob_buf = s->blob_cap ? malloc(s->blob_cap) : NULL;
    if (!s->blob_buf)
        return rec_fail(why, REC_ERR_NO_MEMORY, "a category blob of %zu bytes", s->blob_cap);
    if (!s->cfg.fleet_name[0])
        return REC_OK; /* a person's forget, undo and rename still work, unshared */
    s->fleet = calloc(1, sizeof *s->fleet);
    if (!s->fleet)
        return rec_fail(why, REC_ERR_NO_MEMORY, "fleet table");
    s->state.fleet = s->fleet;
    return REC_OK;
}

void rec_fleet_close(rec_server *s)
{
    free(s->fleet);
    free(s->blob_buf);
    s->fleet = NULL;
    s->blob_buf = NULL;
}

void rec_fleet_set_self(rec_server *s, uint32_t principal, const char *name)
{
    s->fleet_self = principal;
    if (s->fleet && name)
        hdp_set_origin(s->model, name);
}

static uint64_t next_version(rec_server *s, const char *label)
{
    const rec_fleet_entry *e = rec_fleet_find(s->fleet, label);
    return e ? e->version + 1 : 1;
}

void rec_fleet_stamp(rec_server *s, rec_change *c)
{
    memset(c->label2, 0, sizeof c->label2);
    c->flags = 0;
    c->blob = NULL;
    c->blob_bytes = 0;
    c->version = c->origin = 0;
    c->clock_ms = 0;
    if (!s->fleet)
        return;
    c->version = next_version(s, c->label);
    c->origin = s->fleet_self;
    /* the sender's clock (its counter, realtime microseconds): the same when
     * the change is rebuilt from a log of its requests */
    c->clock_ms = c->counter ? c->counter / 1000 : (uint64_t)rec_utime_now() / 1000;
}

void rec_fleet_changed(rec_server *s, const rec_change *c)
{
    rec_fleet_entry *e;
    if (!s->fleet)
        return;
    if ((e = rec_fleet_find(s->fleet, c->label)) != NULL)
        e->dirty = 1;
    if (c->op == REC_OP_RENAME && (e = rec_fleet_find(s->fleet, c->label2)) != NULL)
        e->dirty = 1;
}

/* Applies c (stamped) and journals it, as serve_change does for a teach; the
 * core's status, or HDP_ERR_NULL with *why_text set when the journal failed. */
static hdp_status commit(rec_server *s, rec_change *c, const char **why_text)
{
    static char text[200];
    rec_why why;
    c->seq = s->state.seq + 1;
    hdp_status hs = rec_change_apply_fleet(s->model, &s->dedup, s->fleet, c);
    if (hs != HDP_OK) {
        if (c->op == REC_OP_UNDO) /* the model was undone before: back to what the disk holds */
            rec_server_reload(s);
        return hs;
    }
    if (rec_store_append(&s->store, c, &why) != REC_OK) {
        snprintf(text, sizeof text, "journal write failed: %.100s", why.text);
        *why_text = text;
        rec_server_reload(s);
        return HDP_ERR_NULL;
    }
    s->state.seq = c->seq;
    rec_fleet_changed(s, c);
    if (++s->since_snapshot >= s->cfg.snapshot_every && rec_server_snapshot(s, &why) != REC_OK)
        rec_say(s->log, s->log_user, "snapshot at change %" PRIu64 " failed (the journal still holds it): %s",
                c->seq, why.text);
    return HDP_OK;
}

/* ---- a person's requests ------------------------------------------------- */

/* Undoes c->label in the model now and makes c its result, as journaled:
 * the category's blob after the undo, or none when the undo removed it. */
static hdp_status undo_result(rec_server *s, rec_change *c)
{
    hdp_status hs = hdp_category_undo(s->model, c->label);
    if (hs != HDP_OK)
        return hs;
    size_t len = 0;
    if (hdp_category_export(s->model, c->label, s->blob_buf, s->blob_cap, &len) == HDP_OK) {
        c->blob = s->blob_buf;
        c->blob_bytes = len;
        c->flags = REC_CHANGE_BLOB | REC_CHANGE_REPLACE;
    }
    return HDP_OK;
}

static int label_ok(const int8_t *l)
{
    return memchr(l, 0, HDP_LABEL_MAX) != NULL;
}

static void fill_entry(rec_server *s, hdpmsg_fleet_entry_t *o, const char *label, const rec_fleet_entry *e)
{
    memset(o, 0, sizeof *o);
    memcpy(o->label, label, strnlen(label, HDP_LABEL_MAX - 1));
    o->state = e ? (int8_t)e->state : REC_FLEET_KNOWN;
    o->version = e ? (int64_t)e->version : 0;
    o->origin = e ? (int32_t)e->origin : 0;
    if (e)
        memcpy(o->renamed_to, e->renamed_to, HDP_LABEL_MAX);
    for (uint32_t i = 0; i < hdp_num_categories(s->model); i++) {
        hdp_category_info info;
        hdp_provenance p;
        if (hdp_category(s->model, i, &info) != HDP_OK || strcmp(info.label, label) != 0)
            continue;
        o->views_taught = (int32_t)info.views_taught;
        o->corrections = (int32_t)info.corrections;
        o->views_stored = (int32_t)info.views_stored;
        if (hdp_category_provenance(s->model, i, &p) == HDP_OK) {
            memcpy(o->first_taught_by, p.origin, strnlen(p.origin, sizeof o->first_taught_by - 1));
            o->views_imported = (int32_t)p.views_imported;
            o->imports = (int32_t)p.imports;
            o->changed_ms = (int64_t)p.changed_ms;
        }
    }
}

static void fill_list(rec_server *s, const hdpmsg_fleet_request_t *q, hdpmsg_fleet_list_t *list)
{
    memset(list, 0, sizeof *list);
    list->utime = rec_utime_now();
    list->client_id = q->client_id;
    list->request_id = q->request_id;
    memcpy(list->fleet, s->cfg.fleet_name, strnlen(s->cfg.fleet_name, sizeof list->fleet - 1));
    list->self = (int32_t)s->fleet_self;
    list->journal_seq = (int64_t)s->state.seq;
    list->entries = s->list_entries;
    uint32_t n = 0;
    for (uint32_t i = 0; i < hdp_num_categories(s->model) && n < s->list_cap; i++) {
        hdp_category_info info;
        if (hdp_category(s->model, i, &info) == HDP_OK)
            fill_entry(s, &s->list_entries[n++], info.label,
                       s->fleet ? rec_fleet_find(s->fleet, info.label) : NULL);
    }
    for (uint32_t i = 0; s->fleet && i < s->fleet->n && n < s->list_cap; i++)
        if (s->fleet->e[i].state == REC_FLEET_FORGOTTEN)
            fill_entry(s, &s->list_entries[n++], s->fleet->e[i].label, &s->fleet->e[i]);
    list->n = (int32_t)n;
}

static void result_of(hdpmsg_result_t *r, const hdpmsg_fleet_request_t *q)
{
    memset(r, 0, sizeof *r);
    r->client_id = q->client_id;
    r->request_id = q->request_id;
    r->op = (int8_t)(RESULT_OP_BASE + q->op);
    r->core_status = -1;
    memcpy(r->label, q->label, HDP_LABEL_MAX);
}

static void say(hdpmsg_result_t *r, int8_t status, const char *text)
{
    r->status = status;
    snprintf((char *)r->reason, sizeof r->reason, "%s", text);
}

/* Forget, undo or rename, checked, applied, journaled. */
static void serve_person(rec_server *s, const hdpmsg_fleet_request_t *q, const rec_sender *from,
                         hdpmsg_result_t *r)
{
    static const uint8_t ops[4] = {0, REC_OP_FORGET, REC_OP_UNDO, REC_OP_RENAME};
    rec_change *c = &s->change;
    const rec_dedup_entry *dup = rec_dedup_find(&s->dedup, q->client_id, q->request_id);
    if (dup) {
        say(r, HDPMSG_RESULT_T_STATUS_OK, "ok");
        r->duplicate = 1;
        r->journal_seq = (int64_t)dup->seq;
        return;
    }
    if (!from->may_teach) {
        s->forbidden++;
        say(r, HDPMSG_RESULT_T_STATUS_REJECTED,
            "forbidden: this sender may not forget, undo or rename (the cell's access list)");
        return;
    }
    if (s->store_broken) {
        say(r, HDPMSG_RESULT_T_STATUS_UNAVAILABLE, "model directory unusable: see the log");
        return;
    }
    memset(c->label, 0, sizeof c->label);
    memcpy(c->label, q->label, HDP_LABEL_MAX);
    c->client_id = q->client_id;
    c->request_id = q->request_id;
    c->principal = from->principal;
    c->counter = from->counter;
    c->op = ops[q->op];
    c->n = 0;
    rec_fleet_stamp(s, c);
    if (c->op == REC_OP_RENAME) {
        memcpy(c->label2, q->new_label, HDP_LABEL_MAX);
        uint64_t v2 = s->fleet ? next_version(s, c->label2) : 0; /* above any tombstone of it */
        c->version = v2 > c->version ? v2 : c->version;
    }
    const char *jt = NULL;
    hdp_status hs = c->op == REC_OP_UNDO ? undo_result(s, c) : HDP_OK;
    if (hs == HDP_OK)
        hs = commit(s, c, &jt);
    r->core_status = (int32_t)hs;
    if (jt) {
        say(r, HDPMSG_RESULT_T_STATUS_UNAVAILABLE, jt);
        return;
    }
    int sender_fault = hs == HDP_ERR_UNKNOWN_LABEL || hs == HDP_ERR_NO_UNDO || hs == HDP_ERR_LABEL_TAKEN ||
                       hs == HDP_ERR_LABEL_EMPTY || hs == HDP_ERR_LABEL_TOO_LONG;
    say(r, hs == HDP_OK ? HDPMSG_RESULT_T_STATUS_OK
           : sender_fault ? HDPMSG_RESULT_T_STATUS_REJECTED
                          : HDPMSG_RESULT_T_STATUS_FAILED,
        hs == HDP_OK ? "ok" : hdp_status_str(hs));
    if (hs == HDP_OK)
        r->journal_seq = (int64_t)c->seq;
}

int rec_fleet_handle_request(rec_server *s, const void *data, size_t bytes, const rec_sender *from,
                             int64_t recv_ns, hdpmsg_result_t *out, hdpmsg_fleet_list_t *list)
{
    hdpmsg_fleet_request_t q;
    (void)recv_ns;
    if (bytes != s->fleet_req_bytes || hdpmsg_fleet_request_t_decode(data, 0, (int)bytes, &q) < 0)
        return -1;
    if (q.op == HDPMSG_FLEET_REQUEST_T_OP_LIST) {
        fill_list(s, &q, list);
        return 1;
    }
    result_of(out, &q);
    if (q.client_id == 0 || q.op < HDPMSG_FLEET_REQUEST_T_OP_FORGET ||
        q.op > HDPMSG_FLEET_REQUEST_T_OP_RENAME || !label_ok(q.label) || !label_ok(q.new_label))
        say(out, HDPMSG_RESULT_T_STATUS_REJECTED,
            "out of range: client_id 0, an op not forget (1), undo (2), rename (3) or list (4), or a label not NUL-terminated");
    else
        serve_person(s, &q, from, out);
    out->n_categories = (int32_t)hdp_num_categories(s->model);
    if (out->journal_seq == 0)
        out->journal_seq = (int64_t)s->state.seq;
    out->utime = rec_utime_now();
    s->requests++;
    if (out->status != HDPMSG_RESULT_T_STATUS_OK) {
        s->rejected++;
        snprintf(s->last_refusal, sizeof s->last_refusal, "client %" PRId64 " request %" PRId64 ": %s",
                 out->client_id, out->request_id, (const char *)out->reason);
    }
    return 0;
}

/* ---- other robots' states ------------------------------------------------ */

static int above(uint64_t v, uint32_t o, const rec_fleet_entry *e)
{
    return !e || v > e->version || (v == e->version && o > e->origin);
}

static int has_label(rec_server *s, const char *label)
{
    for (uint32_t i = 0; i < hdp_num_categories(s->model); i++) {
        hdp_category_info info;
        if (hdp_category(s->model, i, &info) == HDP_OK && strcmp(info.label, label) == 0)
            return 1;
    }
    return 0;
}

static int refuse(rec_server *s, const char *label, const char *what)
{
    s->fleet_counts.refused++;
    rec_say(s->log, s->log_user, "fleet: refused the state of %.32s: %s", label, what);
    return -1;
}

/* A category from another robot, its version above ours. */
static int take_known(rec_server *s, const hdpmsg_fleet_category_t *m, rec_fleet_entry *e)
{
    rec_change *c = &s->change;
    hdp_import_report rep;
    hdp_status hs = hdp_category_blob_info(m->blob, (size_t)m->blob_bytes, &rep);
    if (hs != HDP_OK)
        return refuse(s, (const char *)m->label, hdp_status_str(hs));
    if (strcmp(rep.label, (const char *)m->label) != 0)
        return refuse(s, (const char *)m->label, "the blob is of another label");
    int mine = e && e->state == REC_FLEET_KNOWN && e->origin == s->fleet_self && has_label(s, rep.label);
    c->op = REC_OP_IMPORT;
    c->flags = (uint8_t)(REC_CHANGE_BLOB | (mine ? 0 : REC_CHANGE_REPLACE));
    c->version = (uint64_t)m->version;
    c->origin = (uint32_t)m->origin;
    c->blob = m->blob;
    c->blob_bytes = (size_t)m->blob_bytes;
    c->clock_ms = (uint64_t)rec_utime_now() / 1000;
    if (mine) { /* merged: a version of our own, shared when it added views */
        c->version = (uint64_t)m->version > e->version ? (uint64_t)m->version + 1 : e->version + 1;
        c->origin = s->fleet_self;
    }
    const char *jt = NULL;
    hs = commit(s, c, &jt);
    if (hs != HDP_OK)
        return refuse(s, rep.label, jt ? jt : hdp_status_str(hs));
    s->fleet_counts.taken++;
    int added = mine && s->fleet->last_import == HDP_IMPORT_MERGED;
    s->fleet_counts.merged += (uint64_t)added;
    if (!added && (e = rec_fleet_find(s->fleet, rep.label)) != NULL)
        e->dirty = 0; /* theirs as it is, or nothing new: nothing of ours to share */
    return 1;
}

int rec_fleet_take(rec_server *s, const void *data, size_t bytes, uint32_t sender)
{
    hdpmsg_fleet_category_t m;
    if (!s->fleet || s->store_broken)
        return -1;
    if (bytes > s->blob_cap + 512 || hdpmsg_fleet_category_t_decode(data, 0, (int)bytes, &m) < 0) {
        s->fleet_counts.refused++;
        return -1;
    }
    int rc = 0;
    rec_change *c = &s->change;
    rec_fleet_entry *e = NULL;
    const char *label = (const char *)m.label;
    if (!label_ok(m.fleet) || !label_ok(m.label) || !label_ok(m.renamed_to) || !label[0] ||
        strcmp((const char *)m.fleet, s->cfg.fleet_name) != 0 || m.origin == 0)
        rc = refuse(s, label_ok(m.label) ? label : "?", "malformed, or of another fleet");
    else if (sender == s->fleet_self || (uint32_t)m.origin == s->fleet_self)
        rc = 0; /* our own, back from the network */
    else if (!above((uint64_t)m.version, (uint32_t)m.origin, e = rec_fleet_find(s->fleet, label)))
        s->fleet_counts.stale++;
    else {
        memset(c, 0, offsetof(rec_change, ids));
        memcpy(c->label, label, HDP_LABEL_MAX);
        if (m.state == HDPMSG_FLEET_CATEGORY_T_STATE_KNOWN) {
            rc = take_known(s, &m, e);
        } else if (m.state == HDPMSG_FLEET_CATEGORY_T_STATE_FORGOTTEN) {
            const char *jt = NULL;
            c->op = REC_OP_FORGET;
            c->version = (uint64_t)m.version;
            c->origin = (uint32_t)m.origin;
            memcpy(c->label2, m.renamed_to, HDP_LABEL_MAX);
            hdp_status hs = commit(s, c, &jt);
            rc = hs == HDP_OK ? 1 : refuse(s, label, jt ? jt : hdp_status_str(hs));
            if (rc == 1 && (e = rec_fleet_find(s->fleet, label)) != NULL) {
                e->dirty = 0;
                s->fleet_counts.taken++;
            }
        } else {
            rc = refuse(s, label, "state is neither known nor forgotten");
        }
    }
    hdpmsg_fleet_category_t_decode_cleanup(&m);
    return rc;
}

/* ---- sharing ------------------------------------------------------------- */

int rec_fleet_next(rec_server *s, hdpmsg_fleet_category_t *out, int all)
{
    if (!s->fleet)
        return -1;
    for (; s->share_cursor < s->fleet->n; s->share_cursor++) {
        rec_fleet_entry *e = &s->fleet->e[s->share_cursor];
        if (!e->dirty && !(all && e->origin == s->fleet_self))
            continue;
        e->dirty = 0;
        memset(out, 0, sizeof *out);
        out->utime = rec_utime_now();
        memcpy(out->fleet, s->cfg.fleet_name, strnlen(s->cfg.fleet_name, sizeof out->fleet - 1));
        memcpy(out->label, e->label, HDP_LABEL_MAX);
        out->state = (int8_t)e->state;
        out->version = (int64_t)e->version;
        out->origin = (int32_t)e->origin;
        memcpy(out->renamed_to, e->renamed_to, HDP_LABEL_MAX);
        out->blob = s->blob_buf;
        size_t len = 0;
        if (e->state == REC_FLEET_KNOWN &&
            hdp_category_export(s->model, e->label, s->blob_buf, s->blob_cap, &len) != HDP_OK)
            continue; /* a label the model lost (a failed reload): nothing to say */
        out->blob_bytes = (int32_t)len;
        s->share_cursor++;
        return 0;
    }
    s->share_cursor = 0;
    return -1;
}
