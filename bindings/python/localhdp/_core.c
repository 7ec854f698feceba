/* localhdp._core: the CPython extension over include/hdp/hdp.h. It holds one
 * model per object (the arena allocated once, at construction), converts
 * nothing itself (localhdp/__init__.py turns numpy arrays into the exact
 * buffers it takes: uint32 ids, float64 counts, C-contiguous, 1-D), raises
 * the exceptions of localhdp.errors with the library's status, and releases
 * the GIL around every call into the library. A per-model lock serialises
 * calls on one model (the library's rule: a model is not thread-safe);
 * distinct models run in parallel. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <pythread.h>
#include <stdalign.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "hdp/hdp.h"
#include "hdp/openset.h"
#include "pyhdp.h"

#if defined(HDP_REAL_FLOAT) && HDP_REAL_FLOAT
#error "the bindings exchange float64 counts and scores: build libhdp with REAL=double"
#endif

static PyObject *error_for; /* localhdp.errors.error_for(status, detail) */

static PyObject *raise_status(hdp_status st)
{
    return pyhdp_raise(error_for, (int)st, NULL);
}

/* ids (uint32) and counts (float64) of one length as an hdp_bow. */
static int get_bow(PyObject *ids, PyObject *counts, Py_buffer *bi, Py_buffer *bc, hdp_bow *bow)
{
    if (pyhdp_buffer(ids, bi, 'I', 4, 0, "ids") != 0)
        return -1;
    if (pyhdp_buffer(counts, bc, 'd', 8, 0, "counts") != 0) {
        PyBuffer_Release(bi);
        return -1;
    }
    const Py_ssize_t n = bi->len / 4;
    if (bc->len / 8 != n || n > UINT32_MAX) {
        PyErr_SetString(PyExc_ValueError, "ids and counts must have one length");
        PyBuffer_Release(bi);
        PyBuffer_Release(bc);
        return -1;
    }
    *bow = (hdp_bow){bi->buf, bc->buf, (uint32_t)n};
    return 0;
}

static void release_bow(Py_buffer *bi, Py_buffer *bc)
{
    PyBuffer_Release(bi);
    PyBuffer_Release(bc);
}

/* ---- configuration <-> dict ------------------------------------------------- */

typedef enum field_type { F_U32, F_F64, F_U64, F_ENUM } field_type;
typedef struct field {
    const char *name;
    size_t offset;
    field_type type;
} field;

#define FIELD(name, type) {#name, offsetof(hdp_config, name), type}
/* the ask options keep their flat keys (score, ask_tolerance, ...) */
#define ASK(key, name, type) {#key, offsetof(hdp_config, ask.name), type}
static const field fields[] = {
    FIELD(max_categories, F_U32), FIELD(max_topics, F_U32), FIELD(max_view_topics, F_U32),
    FIELD(vocab_size, F_U32), FIELD(max_view_words, F_U32), FIELD(max_stored_views, F_U32),
    FIELD(alpha0, F_F64), FIELD(gamma, F_F64), FIELD(eta, F_F64), FIELD(tau0, F_F64), FIELD(kappa, F_F64),
    FIELD(estep_tolerance, F_F64), FIELD(estep_max_iter, F_U32), FIELD(estep_prune_weight, F_F64),
    FIELD(replay_views, F_U32), ASK(topic_threshold, topic_threshold, F_F64), ASK(score, score, F_ENUM),
    ASK(ask_tolerance, tolerance, F_F64), ASK(ask_max_iter, max_iter, F_U32),
    ASK(ask_score_tolerance, score_tolerance, F_F64),
    ASK(ask_prune_weight, prune_weight, F_F64), FIELD(seed, F_U64), FIELD(method, F_ENUM), FIELD(gibbs_sweeps, F_U32),
    FIELD(max_view_tokens, F_U32), FIELD(replay_order, F_ENUM), FIELD(teach_passes, F_U32),
    FIELD(rate_step, F_ENUM), FIELD(init_mass, F_F64), ASK(nearest_weight, nearest_weight, F_F64),
};
#undef FIELD
#undef ASK
#define N_FIELDS (sizeof fields / sizeof fields[0])

static PyObject *config_to_dict(const hdp_config *cfg)
{
    PyObject *d = PyDict_New();
    for (size_t i = 0; d && i < N_FIELDS; i++) {
        const char *at = (const char *)cfg + fields[i].offset;
        PyObject *v = NULL;
        if (fields[i].type == F_U32)
            v = PyLong_FromUnsignedLong(*(const uint32_t *)at);
        else if (fields[i].type == F_F64)
            v = PyFloat_FromDouble(*(const double *)at);
        else if (fields[i].type == F_U64)
            v = PyLong_FromUnsignedLongLong(*(const uint64_t *)at);
        else
            v = PyLong_FromLong(*(const int *)at);
        if (!v || PyDict_SetItemString(d, fields[i].name, v) != 0)
            Py_CLEAR(d);
        Py_XDECREF(v);
    }
    return d;
}

static int set_field(hdp_config *cfg, const field *f, PyObject *v)
{
    char *at = (char *)cfg + f->offset;
    if (f->type == F_F64) {
        const double x = PyFloat_AsDouble(v);
        if (x == -1.0 && PyErr_Occurred())
            return -1;
        *(double *)at = x;
        return 0;
    }
    if (!PyLong_Check(v)) {
        PyErr_Format(PyExc_TypeError, "config field %s takes an int", f->name);
        return -1;
    }
    const unsigned long long x = PyLong_AsUnsignedLongLong(v);
    if (PyErr_Occurred())
        return -1;
    if ((f->type == F_U32 && x > UINT32_MAX) || (f->type == F_ENUM && x > INT32_MAX)) {
        PyErr_Format(PyExc_OverflowError, "config field %s: %llu is out of range", f->name, x);
        return -1;
    }
    if (f->type == F_U64)
        *(uint64_t *)at = x;
    else if (f->type == F_U32)
        *(uint32_t *)at = (uint32_t)x;
    else
        *(int *)at = (int)x;
    return 0;
}

/* cfg = method defaults overridden by the dict's fields; -1 with an exception. */
static int config_from_dict(PyObject *d, hdp_config *cfg)
{
    if (!PyDict_Check(d)) {
        PyErr_SetString(PyExc_TypeError, "a config is a dict of hdp_config fields");
        return -1;
    }
    PyObject *method = PyDict_GetItemString(d, "method");
    long m = method ? PyLong_AsLong(method) : 0;
    if (m == -1 && PyErr_Occurred())
        return -1;
    hdp_config_method_default(cfg, (hdp_method)m);
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (PyDict_Next(d, &pos, &key, &value)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : NULL;
        size_t i = 0;
        while (name && i < N_FIELDS && strcmp(fields[i].name, name) != 0)
            i++;
        if (!name || i == N_FIELDS) {
            PyErr_Format(PyExc_TypeError, "unknown hdp_config field %R", key);
            return -1;
        }
        if (set_field(cfg, &fields[i], value) != 0)
            return -1;
    }
    const hdp_status st = hdp_config_check(cfg);
    return st == HDP_OK ? 0 : (raise_status(st), -1);
}

/* ---- the model object ---------------------------------------------------- */

typedef struct model_object {
    PyObject_HEAD
    hdp_config cfg;
    void *arena;
    size_t arena_bytes;
    hdp_model *m;
    uint32_t *ranked;
    hdp_real *scores;
    PyThread_type_lock lock;
} model_object;

/* Takes the model's lock, waiting without the GIL when another thread has it. */
static void model_lock(model_object *self)
{
    if (!PyThread_acquire_lock(self->lock, NOWAIT_LOCK)) {
        Py_BEGIN_ALLOW_THREADS
        PyThread_acquire_lock(self->lock, WAIT_LOCK);
        Py_END_ALLOW_THREADS
    }
}

static void model_unlock(model_object *self)
{
    PyThread_release_lock(self->lock);
}

static int model_init(model_object *self, PyObject *args, PyObject *kwds)
{
    static char *kw[] = {"config", NULL};
    PyObject *d;
    if (self->m) {
        PyErr_SetString(PyExc_RuntimeError, "a model is initialised once");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O", kw, &d) || config_from_dict(d, &self->cfg) != 0)
        return -1;
    self->arena_bytes = hdp_arena_bytes(&self->cfg);
    const size_t rounded = (self->arena_bytes + HDP_ARENA_ALIGN - 1) / HDP_ARENA_ALIGN * HDP_ARENA_ALIGN;
    self->arena = aligned_alloc(HDP_ARENA_ALIGN, rounded);
    self->ranked = PyMem_RawMalloc(self->cfg.max_categories * sizeof *self->ranked);
    self->scores = PyMem_RawMalloc(self->cfg.max_categories * sizeof *self->scores);
    self->lock = PyThread_allocate_lock();
    if (!self->arena || !self->ranked || !self->scores || !self->lock) {
        PyErr_NoMemory();
        return -1;
    }
    hdp_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_init(&self->cfg, self->arena, self->arena_bytes, &self->m);
    Py_END_ALLOW_THREADS
    return st == HDP_OK ? 0 : (raise_status(st), -1);
}

static void model_dealloc(model_object *self)
{
    free(self->arena);
    PyMem_RawFree(self->ranked);
    PyMem_RawFree(self->scores);
    if (self->lock)
        PyThread_free_lock(self->lock);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int ready(model_object *self)
{
    if (self->m)
        return 1;
    PyErr_SetString(PyExc_RuntimeError, "the model was not initialised");
    return 0;
}

typedef hdp_status (*learn_fn)(hdp_model *, const char *, const hdp_bow *);

/* teach / correct: (label, ids, counts). */
static PyObject *learn(model_object *self, PyObject *args, learn_fn fn)
{
    const char *label;
    Py_ssize_t label_len;
    PyObject *ids, *counts;
    if (!ready(self) || !PyArg_ParseTuple(args, "s#OO", &label, &label_len, &ids, &counts))
        return NULL;
    if ((size_t)label_len != strlen(label)) {
        PyErr_SetString(PyExc_ValueError, "a label cannot hold a NUL character");
        return NULL;
    }
    Py_buffer bi, bc;
    hdp_bow bow;
    if (get_bow(ids, counts, &bi, &bc, &bow) != 0)
        return NULL;
    hdp_status st;
    model_lock(self);
    Py_BEGIN_ALLOW_THREADS
    st = fn(self->m, label, &bow);
    Py_END_ALLOW_THREADS
    model_unlock(self);
    release_bow(&bi, &bc);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}

static PyObject *model_teach(model_object *self, PyObject *args)
{
    return learn(self, args, hdp_teach);
}

static PyObject *model_correct(model_object *self, PyObject *args)
{
    return learn(self, args, hdp_correct);
}

/* [(category index, score), ...] of an answer, best first; NULL with an
 * exception set when Python runs out of memory. */
static PyObject *ranked_list(const hdp_answer *ans)
{
    PyObject *out = PyList_New(ans->n);
    for (uint32_t i = 0; out && i < ans->n; i++) {
        PyObject *pair = Py_BuildValue("(Id)", ans->ranked[i], (double)ans->scores[i]);
        if (!pair) {
            Py_CLEAR(out);
            break;
        }
        PyList_SET_ITEM(out, i, pair);
    }
    return out;
}

/* ask(ids, counts) -> [(category index, score), ...] best first */
static PyObject *model_ask(model_object *self, PyObject *args)
{
    PyObject *ids, *counts;
    if (!ready(self) || !PyArg_ParseTuple(args, "OO", &ids, &counts))
        return NULL;
    Py_buffer bi, bc;
    hdp_bow bow;
    if (get_bow(ids, counts, &bi, &bc, &bow) != 0)
        return NULL;
    hdp_answer ans = {self->ranked, self->scores, self->cfg.max_categories, 0, 0};
    hdp_status st;
    model_lock(self);
    Py_BEGIN_ALLOW_THREADS
    st = hdp_ask(self->m, &bow, &ans);
    Py_END_ALLOW_THREADS
    PyObject *out = st == HDP_OK ? ranked_list(&ans) : NULL;
    model_unlock(self);
    release_bow(&bi, &bc);
    return st == HDP_OK ? out : raise_status(st);
}

/* answer(ids, counts) -> ([(category index, score), ...], novelty, confidence,
 * unknown_z, unknown): an ask and its open-set reading (hdp_open_set) */
static PyObject *model_answer(model_object *self, PyObject *args)
{
    PyObject *ids, *counts;
    if (!ready(self) || !PyArg_ParseTuple(args, "OO", &ids, &counts))
        return NULL;
    Py_buffer bi, bc;
    hdp_bow bow;
    if (get_bow(ids, counts, &bi, &bc, &bow) != 0)
        return NULL;
    hdp_answer ans = {self->ranked, self->scores, self->cfg.max_categories, 0, 0};
    hdp_open_answer o;
    hdp_status st;
    model_lock(self);
    Py_BEGIN_ALLOW_THREADS
    st = hdp_ask(self->m, &bow, &ans);
    if (st == HDP_OK)
        st = hdp_open_set(self->m, &ans, &o);
    Py_END_ALLOW_THREADS
    PyObject *ranked = st == HDP_OK ? ranked_list(&ans) : NULL;
    model_unlock(self);
    release_bow(&bi, &bc);
    if (st != HDP_OK)
        return raise_status(st);
    return ranked ? Py_BuildValue("(Ndddi)", ranked, (double)o.novelty, (double)o.confidence, (double)o.unknown_z,
                                  o.unknown)
                  : NULL;
}

/* confidence(margin, novelty) -> hdp_confidence */
static PyObject *mod_confidence(PyObject *mod, PyObject *args)
{
    (void)mod;
    double margin, novelty;
    if (!PyArg_ParseTuple(args, "dd", &margin, &novelty))
        return NULL;
    hdp_real p;
    const hdp_status st = hdp_confidence((hdp_real)margin, (hdp_real)novelty, &p);
    return st == HDP_OK ? PyFloat_FromDouble((double)p) : raise_status(st);
}

static PyObject *model_num_categories(model_object *self, PyObject *unused)
{
    (void)unused;
    if (!ready(self))
        return NULL;
    model_lock(self);
    const uint32_t n = hdp_num_categories(self->m);
    model_unlock(self);
    return PyLong_FromUnsignedLong(n);
}

/* category(index) -> dict of hdp_category_info */
static PyObject *model_category(model_object *self, PyObject *args)
{
    unsigned int index;
    if (!ready(self) || !PyArg_ParseTuple(args, "I", &index))
        return NULL;
    hdp_category_info info;
    model_lock(self);
    const hdp_status st = hdp_category(self->m, index, &info);
    PyObject *out = st != HDP_OK ? NULL
                                 : Py_BuildValue("{s:s,s:I,s:I,s:I,s:I,s:I}", "label", info.label,
                                                 "views_taught", info.views_taught, "corrections",
                                                 info.corrections, "views_stored", info.views_stored,
                                                 "updates", info.updates, "topics_used", info.topics_used);
    model_unlock(self);
    return st == HDP_OK ? out : raise_status(st);
}

/* topics(index, weight, word): fills writable float64 buffers [K] and [K*V]. */
static PyObject *model_topics(model_object *self, PyObject *args)
{
    unsigned int index;
    PyObject *wo, *vo;
    if (!ready(self) || !PyArg_ParseTuple(args, "IOO", &index, &wo, &vo))
        return NULL;
    Py_buffer bw, bv;
    if (pyhdp_buffer(wo, &bw, 'd', 8, 1, "weight") != 0)
        return NULL;
    if (pyhdp_buffer(vo, &bv, 'd', 8, 1, "word") != 0) {
        PyBuffer_Release(&bw);
        return NULL;
    }
    const size_t K = self->cfg.max_topics, V = self->cfg.vocab_size;
    hdp_status st = HDP_ERR_BUFFER_SMALL;
    if ((size_t)bw.len >= K * 8 && (size_t)bv.len >= K * V * 8) {
        model_lock(self);
        Py_BEGIN_ALLOW_THREADS
        st = hdp_category_topics(self->m, index, bw.buf, bv.buf);
        Py_END_ALLOW_THREADS
        model_unlock(self);
    }
    PyBuffer_Release(&bw);
    PyBuffer_Release(&bv);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}

/* view(index, j) -> (ids bytes, counts bytes): a copy of stored view j */
static PyObject *model_view(model_object *self, PyObject *args)
{
    unsigned int index, j;
    if (!ready(self) || !PyArg_ParseTuple(args, "II", &index, &j))
        return NULL;
    hdp_bow v;
    model_lock(self);
    const hdp_status st = hdp_category_view(self->m, index, j, &v);
    PyObject *out = st != HDP_OK ? NULL
                                 : Py_BuildValue("(y#y#)", (const char *)v.ids, (Py_ssize_t)v.n * 4,
                                                 (const char *)v.counts, (Py_ssize_t)v.n * 8);
    model_unlock(self);
    return st == HDP_OK ? out : raise_status(st);
}

static PyObject *model_encode(model_object *self, PyObject *unused)
{
    (void)unused;
    if (!ready(self))
        return NULL;
    model_lock(self);
    const size_t n = hdp_encoded_bytes(self->m);
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)n);
    hdp_status st = HDP_OK;
    if (out) {
        char *buf = PyBytes_AS_STRING(out);
        Py_BEGIN_ALLOW_THREADS
        st = hdp_encode(self->m, buf, n, NULL);
        Py_END_ALLOW_THREADS
    }
    model_unlock(self);
    if (st != HDP_OK) {
        Py_XDECREF(out);
        return raise_status(st);
    }
    return out;
}

static PyObject *model_decode(model_object *self, PyObject *args)
{
    Py_buffer b;
    if (!ready(self) || !PyArg_ParseTuple(args, "y*", &b))
        return NULL;
    hdp_status st;
    model_lock(self);
    Py_BEGIN_ALLOW_THREADS
    st = hdp_decode(self->m, b.buf, (size_t)b.len);
    Py_END_ALLOW_THREADS
    model_unlock(self);
    PyBuffer_Release(&b);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}


/* ---- fleet: category blobs and a person's operations ------------------------ */

/* One str argument (or two) without NUL characters. */
static int get_names(PyObject *args, const char **a, const char **b)
{
    Py_ssize_t na = 0, nb = 0;
    const int ok = b ? PyArg_ParseTuple(args, "s#s#", a, &na, b, &nb) : PyArg_ParseTuple(args, "s#", a, &na);
    if (!ok)
        return -1;
    if ((size_t)na != strlen(*a) || (b && (size_t)nb != strlen(*b))) {
        PyErr_SetString(PyExc_ValueError, "a label cannot hold a NUL character");
        return -1;
    }
    return 0;
}

static PyObject *provenance_dict(const hdp_provenance *p)
{
    PyObject *merged = PyList_New(p->n_merged);
    for (uint32_t i = 0; merged && i < p->n_merged; i++) {
        PyObject *id = PyLong_FromUnsignedLongLong(p->merged[i]);
        if (!id) {
            Py_CLEAR(merged);
            break;
        }
        PyList_SET_ITEM(merged, i, id);
    }
    if (!merged)
        return NULL;
    return Py_BuildValue("{s:s,s:K,s:K,s:I,s:I,s:N}", "origin", p->origin, "created_ms",
                         (unsigned long long)p->created_ms, "changed_ms", (unsigned long long)p->changed_ms,
                         "views_imported", p->views_imported, "imports", p->imports, "merged", merged);
}

static PyObject *report_dict(const hdp_import_report *r)
{
    static const char *const actions[] = {"added", "merged", "unchanged"};
    PyObject *prov = provenance_dict(&r->provenance);
    if (!prov)
        return NULL;
    return Py_BuildValue("{s:s,s:I,s:s,s:K,s:I,s:I,s:I,s:I,s:N,s:s,s:K,s:I}", "action", actions[r->action], "index",
                         r->index, "label", r->label, "blob_id", (unsigned long long)r->blob_id, "views_added",
                         r->views_added, "views_taught", r->views_taught, "corrections", r->corrections,
                         "views_stored", r->views_stored, "provenance", prov, "exporter", r->exporter, "exported_ms",
                         (unsigned long long)r->exported_ms, "taught_differs", r->taught_differs);
}

/* export_category(label) -> the blob's bytes */
static PyObject *model_export(model_object *self, PyObject *args)
{
    const char *label;
    if (!ready(self) || get_names(args, &label, NULL) != 0)
        return NULL;
    model_lock(self);
    size_t n = 0;
    hdp_status st = hdp_category_export(self->m, label, NULL, 0, &n);
    PyObject *out = st == HDP_OK ? PyBytes_FromStringAndSize(NULL, (Py_ssize_t)n) : NULL;
    if (out)
        st = hdp_category_export(self->m, label, (uint8_t *)PyBytes_AS_STRING(out), n, &n);
    model_unlock(self);
    if (st != HDP_OK) {
        Py_XDECREF(out);
        return raise_status(st);
    }
    return out;
}

/* import_category(bytes) -> dict of hdp_import_report */
static PyObject *model_import(model_object *self, PyObject *args)
{
    Py_buffer b;
    if (!ready(self) || !PyArg_ParseTuple(args, "y*", &b))
        return NULL;
    hdp_import_report rep;
    hdp_status st;
    model_lock(self);
    Py_BEGIN_ALLOW_THREADS
    st = hdp_category_import(self->m, b.buf, (size_t)b.len, &rep);
    Py_END_ALLOW_THREADS
    model_unlock(self);
    PyBuffer_Release(&b);
    return st == HDP_OK ? report_dict(&rep) : raise_status(st);
}

static PyObject *by_label(model_object *self, PyObject *args, hdp_status (*fn)(hdp_model *, const char *))
{
    const char *label;
    if (!ready(self) || get_names(args, &label, NULL) != 0)
        return NULL;
    model_lock(self);
    const hdp_status st = fn(self->m, label);
    model_unlock(self);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}

static PyObject *model_forget(model_object *self, PyObject *args)
{
    return by_label(self, args, hdp_category_forget);
}

static PyObject *model_undo(model_object *self, PyObject *args)
{
    return by_label(self, args, hdp_category_undo);
}

static PyObject *model_set_origin(model_object *self, PyObject *args)
{
    return by_label(self, args, hdp_set_origin);
}

static PyObject *model_rename(model_object *self, PyObject *args)
{
    const char *from, *to;
    if (!ready(self) || get_names(args, &from, &to) != 0)
        return NULL;
    model_lock(self);
    const hdp_status st = hdp_category_rename(self->m, from, to);
    model_unlock(self);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}

static PyObject *model_provenance(model_object *self, PyObject *args)
{
    unsigned int index;
    if (!ready(self) || !PyArg_ParseTuple(args, "I", &index))
        return NULL;
    hdp_provenance p;
    model_lock(self);
    const hdp_status st = hdp_category_provenance(self->m, index, &p);
    model_unlock(self);
    return st == HDP_OK ? provenance_dict(&p) : raise_status(st);
}

static PyObject *by_u64(model_object *self, PyObject *args, hdp_status (*fn)(hdp_model *, uint64_t))
{
    unsigned long long x;
    if (!ready(self) || !PyArg_ParseTuple(args, "K", &x))
        return NULL;
    model_lock(self);
    const hdp_status st = fn(self->m, (uint64_t)x);
    model_unlock(self);
    return st == HDP_OK ? Py_NewRef(Py_None) : raise_status(st);
}

static PyObject *model_set_clock(model_object *self, PyObject *args)
{
    return by_u64(self, args, hdp_set_clock);
}

static PyObject *model_set_dictionary(model_object *self, PyObject *args)
{
    return by_u64(self, args, hdp_set_dictionary);
}

static PyObject *model_dictionary(model_object *self, PyObject *unused)
{
    (void)unused;
    if (!ready(self))
        return NULL;
    model_lock(self);
    const uint64_t id = hdp_dictionary(self->m);
    model_unlock(self);
    return PyLong_FromUnsignedLongLong(id);
}

/* taught() -> (config dict, differs bits) */
static PyObject *model_taught(model_object *self, PyObject *unused)
{
    (void)unused;
    if (!ready(self))
        return NULL;
    hdp_config cfg;
    uint32_t differs = 0;
    model_lock(self);
    const hdp_status st = hdp_model_taught(self->m, &cfg, &differs);
    model_unlock(self);
    if (st != HDP_OK)
        return raise_status(st);
    return Py_BuildValue("(NI)", config_to_dict(&cfg), differs);
}

static PyObject *model_get_config(model_object *self, void *unused)
{
    (void)unused;
    return ready(self) ? config_to_dict(&self->cfg) : NULL;
}

static PyObject *model_get_arena_bytes(model_object *self, void *unused)
{
    (void)unused;
    return ready(self) ? PyLong_FromSize_t(self->arena_bytes) : NULL;
}

static PyMethodDef model_methods[] = {
    {"teach", (PyCFunction)model_teach, METH_VARARGS, "teach(label, ids, counts)"},
    {"correct", (PyCFunction)model_correct, METH_VARARGS, "correct(true_label, ids, counts)"},
    {"ask", (PyCFunction)model_ask, METH_VARARGS, "ask(ids, counts) -> [(index, score), ...] best first"},
    {"answer", (PyCFunction)model_answer, METH_VARARGS,
     "answer(ids, counts) -> ([(index, score), ...], novelty, confidence, unknown_z, unknown)"},
    {"num_categories", (PyCFunction)model_num_categories, METH_NOARGS, "number of categories"},
    {"category", (PyCFunction)model_category, METH_VARARGS, "category(index) -> dict"},
    {"topics", (PyCFunction)model_topics, METH_VARARGS, "topics(index, weight[K], word[K*V])"},
    {"view", (PyCFunction)model_view, METH_VARARGS, "view(index, j) -> (ids bytes, counts bytes)"},
    {"encode", (PyCFunction)model_encode, METH_NOARGS, "the snapshot bytes"},
    {"decode", (PyCFunction)model_decode, METH_VARARGS, "decode(bytes): replace the learned state"},
    {"export_category", (PyCFunction)model_export, METH_VARARGS, "export_category(label) -> blob bytes"},
    {"import_category", (PyCFunction)model_import, METH_VARARGS, "import_category(bytes) -> report dict"},
    {"forget", (PyCFunction)model_forget, METH_VARARGS, "forget(label)"},
    {"undo", (PyCFunction)model_undo, METH_VARARGS, "undo(label): revert the last teach or correct"},
    {"rename", (PyCFunction)model_rename, METH_VARARGS, "rename(from, to)"},
    {"provenance", (PyCFunction)model_provenance, METH_VARARGS, "provenance(index) -> dict"},
    {"set_origin", (PyCFunction)model_set_origin, METH_VARARGS, "set_origin(str)"},
    {"set_clock", (PyCFunction)model_set_clock, METH_VARARGS, "set_clock(unix_ms)"},
    {"set_dictionary", (PyCFunction)model_set_dictionary, METH_VARARGS, "set_dictionary(id)"},
    {"dictionary", (PyCFunction)model_dictionary, METH_NOARGS, "the dictionary id (0 unknown)"},
    {"taught", (PyCFunction)model_taught, METH_NOARGS, "taught() -> (config dict, differs bits)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef model_getset[] = {
    {"config", (getter)model_get_config, NULL, "the hdp_config as a dict", NULL},
    {"arena_bytes", (getter)model_get_arena_bytes, NULL, "bytes of the model's arena", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject model_type = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "localhdp._core.Model",
    .tp_basicsize = sizeof(model_object),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "One libhdp model in an arena of its own (see localhdp.Model).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)model_init,
    .tp_dealloc = (destructor)model_dealloc,
    .tp_methods = model_methods,
    .tp_getset = model_getset,
};

/* ---- module functions ------------------------------------------------------ */

static PyObject *mod_config_default(PyObject *mod, PyObject *args)
{
    (void)mod;
    int method = 0;
    if (!PyArg_ParseTuple(args, "|i", &method))
        return NULL;
    hdp_config cfg;
    hdp_config_method_default(&cfg, (hdp_method)method);
    return config_to_dict(&cfg);
}

static PyObject *mod_config_check(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *d;
    hdp_config cfg;
    if (!PyArg_ParseTuple(args, "O", &d) || config_from_dict(d, &cfg) != 0)
        return NULL;
    return config_to_dict(&cfg);
}

static PyObject *mod_arena_bytes(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *d;
    hdp_config cfg;
    if (!PyArg_ParseTuple(args, "O", &d) || config_from_dict(d, &cfg) != 0)
        return NULL;
    return PyLong_FromSize_t(hdp_arena_bytes(&cfg));
}

static PyObject *mod_snapshot_config(PyObject *mod, PyObject *args)
{
    (void)mod;
    Py_buffer b;
    if (!PyArg_ParseTuple(args, "y*", &b))
        return NULL;
    hdp_config cfg;
    const hdp_status st = hdp_snapshot_config(b.buf, (size_t)b.len, &cfg);
    PyBuffer_Release(&b);
    return st == HDP_OK ? config_to_dict(&cfg) : raise_status(st);
}

static PyObject *mod_blob_info(PyObject *mod, PyObject *args)
{
    (void)mod;
    Py_buffer b;
    if (!PyArg_ParseTuple(args, "y*", &b))
        return NULL;
    hdp_import_report rep;
    const hdp_status st = hdp_category_blob_info(b.buf, (size_t)b.len, &rep);
    PyBuffer_Release(&b);
    return st == HDP_OK ? report_dict(&rep) : raise_status(st);
}

static PyObject *mod_status_name(PyObject *mod, PyObject *args)
{
    (void)mod;
    int st;
    return PyArg_ParseTuple(args, "i", &st) ? PyUnicode_FromString(hdp_status_name((hdp_status)st)) : NULL;
}

static PyObject *mod_status_reason(PyObject *mod, PyObject *args)
{
    (void)mod;
    int st;
    return PyArg_ParseTuple(args, "i", &st) ? PyUnicode_FromString(hdp_status_str((hdp_status)st)) : NULL;
}

static PyMethodDef module_methods[] = {
    {"config_default", mod_config_default, METH_VARARGS, "config_default(method=0) -> dict"},
    {"confidence", mod_confidence, METH_VARARGS, "confidence(margin, novelty) -> probability the label is right"},
    {"config_check", mod_config_check, METH_VARARGS, "config_check(dict) -> the full checked dict"},
    {"arena_bytes", mod_arena_bytes, METH_VARARGS, "arena_bytes(dict) -> bytes of the arena"},
    {"snapshot_config", mod_snapshot_config, METH_VARARGS, "snapshot_config(bytes) -> dict"},
    {"blob_info", mod_blob_info, METH_VARARGS, "blob_info(bytes) -> report dict of a category blob"},
    {"status_name", mod_status_name, METH_VARARGS, "status_name(int) -> 'HDP_ERR_...'"},
    {"status_reason", mod_status_reason, METH_VARARGS, "status_reason(int) -> the library's reason"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "localhdp._core", "libhdp's C API (include/hdp/hdp.h).", -1, module_methods,
    NULL, NULL, NULL, NULL,
};

/* The core's table of names as a tuple (index = enum value). */
static int add_names(PyObject *mod, const char *attr, const char *const *names)
{
    PyObject *t = PyTuple_New(0);
    for (Py_ssize_t i = 0; t && names[i]; i++) {
        PyObject *s = PyUnicode_FromString(names[i]);
        if (!s || _PyTuple_Resize(&t, i + 1) < 0) {
            Py_XDECREF(s);
            Py_XDECREF(t);
            return -1;
        }
        PyTuple_SET_ITEM(t, i, s);
    }
    if (!t)
        return -1;
    const int rc = PyModule_AddObjectRef(mod, attr, t);
    Py_DECREF(t);
    return rc;
}

PyMODINIT_FUNC PyInit__core(void)
{
    PyObject *errors = PyImport_ImportModule("localhdp.errors");
    if (!errors)
        return NULL;
    error_for = PyObject_GetAttrString(errors, "error_for");
    Py_DECREF(errors);
    if (!error_for || PyType_Ready(&model_type) < 0)
        return NULL;
    PyObject *mod = PyModule_Create(&module_def);
    if (!mod)
        return NULL;
    if (PyModule_AddObjectRef(mod, "Model", (PyObject *)&model_type) < 0 ||
        PyModule_AddIntConstant(mod, "STATUS_COUNT", HDP_STATUS_COUNT) < 0 ||
        PyModule_AddIntConstant(mod, "LABEL_MAX", HDP_LABEL_MAX) < 0 ||
        PyModule_AddIntConstant(mod, "REAL_BYTES", sizeof(hdp_real)) < 0 ||
        add_names(mod, "METHOD_NAMES", hdp_method_names) < 0 || add_names(mod, "SCORE_NAMES", hdp_score_names) < 0 ||
        add_names(mod, "REPLAY_NAMES", hdp_replay_names) < 0 || add_names(mod, "RATE_NAMES", hdp_rate_names) < 0 ||
        add_names(mod, "SETTING_NAMES", hdp_setting_names) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
