/* localhdp._features: the CPython extension over include/hdp/features.h
 * (built only where PCL is). Like _core it takes exact buffers (float32
 * points [n][3], float32 descriptors [n][dim]) prepared by
 * localhdp/features.py, releases the GIL around every library call and
 * raises localhdp.errors' exceptions with the library's status. A dictionary
 * is read-only once built or loaded, so any thread may use it at once. */
#include "pyhdp.h"

#include <string.h>

#include "hdp/features.h"

#if defined(HDP_REAL_FLOAT) && HDP_REAL_FLOAT
#error "the bindings exchange float64 counts: build libhdp with REAL=double"
#endif

static PyObject *error_for; /* localhdp.errors.feature_error_for(status, detail) */

static PyObject *raise_status(hdp_feat_status st, const char *detail)
{
    return pyhdp_raise(error_for, (int)st, detail);
}

/* ---- parameters <-> dict ------------------------------------------------- */

static PyObject *params_to_dict(const hdp_feat_params *p)
{
    return Py_BuildValue("{s:I,s:d,s:d,s:d,s:d,s:I,s:I,s:d,s:d}", "image_width", p->image_width,
                         "voxel_size_m", p->voxel_size_m, "support_length_m", p->support_length_m,
                         "support_angle_cos", p->support_angle_cos, "normal_radius_m", p->normal_radius_m,
                         "shape_bins", p->shape_bins, "extent_bins", p->extent_bins, "shape_tokens",
                         p->shape_tokens, "shape_max_m", p->shape_max_m);
}

/* p = the defaults overridden by the dict's keys, checked; -1 with an exception. */
static int params_from_dict(PyObject *d, hdp_feat_params *p)
{
    hdp_feat_params_default(p);
    if (d == Py_None)
        return 0;
    static const char *const reals[] = {"voxel_size_m", "support_length_m", "support_angle_cos",
                                        "normal_radius_m", "shape_tokens", "shape_max_m"};
    double *const slots[] = {&p->voxel_size_m, &p->support_length_m, &p->support_angle_cos, &p->normal_radius_m,
                             &p->shape_tokens, &p->shape_max_m};
    static const char *const ints[] = {"image_width", "shape_bins", "extent_bins"};
    uint32_t *const int_slots[] = {&p->image_width, &p->shape_bins, &p->extent_bins};
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    if (!PyDict_Check(d)) {
        PyErr_SetString(PyExc_TypeError, "feature parameters are a dict");
        return -1;
    }
    while (PyDict_Next(d, &pos, &key, &value)) {
        const char *name = PyUnicode_Check(key) ? PyUnicode_AsUTF8(key) : "";
        size_t k = 0;
        while (name && k < 3 && strcmp(ints[k], name) != 0)
            k++;
        if (name && k < 3) {
            const unsigned long w = PyLong_Check(value) ? PyLong_AsUnsignedLong(value) : (unsigned long)-1;
            if (PyErr_Occurred() || w > UINT32_MAX) {
                PyErr_Clear();
                PyErr_Format(PyExc_TypeError, "%s takes a non-negative int", name);
                return -1;
            }
            *int_slots[k] = (uint32_t)w;
            continue;
        }
        size_t i = 0;
        while (name && i < 6 && strcmp(reals[i], name) != 0)
            i++;
        if (!name || i == 6) {
            PyErr_Format(PyExc_TypeError, "unknown feature parameter %R", key);
            return -1;
        }
        *slots[i] = PyFloat_AsDouble(value);
        if (PyErr_Occurred())
            return -1;
    }
    const hdp_feat_status st = hdp_feat_params_check(p);
    return st == HDP_FEAT_OK ? 0 : (raise_status(st, NULL), -1);
}

/* A float32 cloud buffer of n points ([n][3]) and the optional viewpoint. */
static int get_cloud(PyObject *xyz, PyObject *vp, Py_buffer *b, float viewpoint[3], const float **vp_out)
{
    if (pyhdp_buffer(xyz, b, 'f', 4, 0, "points") != 0)
        return -1;
    if (b->len % 12 != 0) {
        PyErr_SetString(PyExc_ValueError, "points must be an [n][3] array");
        PyBuffer_Release(b);
        return -1;
    }
    *vp_out = NULL;
    if (vp != Py_None) {
        if (!PyArg_ParseTuple(vp, "fff", &viewpoint[0], &viewpoint[1], &viewpoint[2])) {
            PyBuffer_Release(b);
            return -1;
        }
        *vp_out = viewpoint;
    }
    return 0;
}

static PyObject *bytes_of(const void *p, size_t n)
{
    return PyBytes_FromStringAndSize(p ? (const char *)p : "", (Py_ssize_t)n);
}

/* ---- describe --------------------------------------------------------------- */

/* describe(xyz, viewpoint, params) -> (keypoint_index, normals, descriptors, dim) as bytes */
static PyObject *mod_describe(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *xyz, *vp, *pd;
    hdp_feat_params p;
    if (!PyArg_ParseTuple(args, "OOO", &xyz, &vp, &pd) || params_from_dict(pd, &p) != 0)
        return NULL;
    Py_buffer b;
    float viewpoint[3];
    const float *vpp;
    if (get_cloud(xyz, vp, &b, viewpoint, &vpp) != 0)
        return NULL;
    hdp_feat_view *v = NULL;
    hdp_feat_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_feat_describe(b.buf, (size_t)b.len / 12, vpp, &p, &v);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&b);
    if (st != HDP_FEAT_OK)
        return raise_status(st, NULL);
    const size_t K = hdp_feat_view_keypoints(v), dim = hdp_feat_descriptor_len(&p);
    PyObject *out = Py_BuildValue("(NNNI)", bytes_of(hdp_feat_view_keypoint_index(v), K * 4),
                                  bytes_of(hdp_feat_view_normals(v), K * 12),
                                  bytes_of(hdp_feat_view_descriptors(v), K * dim * 4), (unsigned)dim);
    hdp_feat_view_free(v);
    return out;
}

/* ---- dictionary --------------------------------------------------------------- */

typedef struct dict_object {
    PyObject_HEAD
    hdp_dict *d;
} dict_object;

static PyTypeObject dict_type;

static PyObject *wrap_dict(hdp_dict *d)
{
    dict_object *o = PyObject_New(dict_object, &dict_type);
    if (!o) {
        hdp_dict_free(d);
        return NULL;
    }
    o->d = d;
    return (PyObject *)o;
}

static void dict_dealloc(dict_object *self)
{
    hdp_dict_free(self->d);
    PyObject_Free(self);
}

/* dict_load(path) -> Dictionary */
static PyObject *mod_dict_load(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *path;
    if (!PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path))
        return NULL;
    hdp_dict *d = NULL;
    hdp_feat_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_dict_load(PyBytes_AS_STRING(path), &d);
    Py_END_ALLOW_THREADS
    PyObject *out = st == HDP_FEAT_OK ? wrap_dict(d) : raise_status(st, PyBytes_AS_STRING(path));
    Py_DECREF(path);
    return out;
}

/* dict_build(descriptors [n][dim] float32, dim, params, words, seed, max_iter) -> Dictionary */
static PyObject *mod_dict_build(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *desc, *pd;
    unsigned int dim, words, max_iter;
    unsigned long long seed;
    hdp_feat_params p;
    if (!PyArg_ParseTuple(args, "OIOIKI", &desc, &dim, &pd, &words, &seed, &max_iter) ||
        params_from_dict(pd, &p) != 0)
        return NULL;
    Py_buffer b;
    if (pyhdp_buffer(desc, &b, 'f', 4, 0, "descriptors") != 0)
        return NULL;
    if (dim == 0 || (size_t)b.len % ((size_t)dim * 4) != 0) {
        PyBuffer_Release(&b);
        PyErr_SetString(PyExc_ValueError, "descriptors must be an [n][dim] array");
        return NULL;
    }
    hdp_dict *d = NULL;
    hdp_feat_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_dict_build(b.buf, (size_t)b.len / ((size_t)dim * 4), dim, &p, words, seed, max_iter, &d);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&b);
    return st == HDP_FEAT_OK ? wrap_dict(d) : raise_status(st, NULL);
}

static PyObject *dict_save(dict_object *self, PyObject *args)
{
    PyObject *path;
    if (!PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path))
        return NULL;
    hdp_feat_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_dict_save(self->d, PyBytes_AS_STRING(path));
    Py_END_ALLOW_THREADS
    PyObject *out = st == HDP_FEAT_OK ? Py_NewRef(Py_None) : raise_status(st, PyBytes_AS_STRING(path));
    Py_DECREF(path);
    return out;
}

static PyObject *dict_info(dict_object *self, PyObject *unused)
{
    (void)unused;
    hdp_feat_params p;
    hdp_dict_params(self->d, &p);
    const size_t V = hdp_dict_words(self->d), dim = hdp_dict_dim(self->d);
    return Py_BuildValue("{s:I,s:I,s:I,s:K,s:N,s:N}", "words", (unsigned)V, "vocab",
                         (unsigned)hdp_dict_vocab(self->d), "dim", (unsigned)dim, "checksum",
                         (unsigned long long)hdp_dict_checksum(self->d), "params", params_to_dict(&p),
                         "centres", bytes_of(hdp_dict_centres(self->d), V * dim * 4));
}

/* nearest(descriptors [n][dim] float32) -> word ids as bytes (uint32) */
static PyObject *dict_nearest(dict_object *self, PyObject *args)
{
    PyObject *desc;
    if (!PyArg_ParseTuple(args, "O", &desc))
        return NULL;
    Py_buffer b;
    if (pyhdp_buffer(desc, &b, 'f', 4, 0, "descriptors") != 0)
        return NULL;
    const size_t row = (size_t)hdp_dict_dim(self->d) * 4;
    if ((size_t)b.len % row != 0) {
        PyBuffer_Release(&b);
        return raise_status(HDP_FEAT_ERR_DIM, NULL);
    }
    const size_t n = (size_t)b.len / row;
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(n * 4));
    hdp_feat_status st = HDP_FEAT_ERR_NO_MEMORY;
    if (out) {
        uint32_t *word = (uint32_t *)PyBytes_AS_STRING(out);
        Py_BEGIN_ALLOW_THREADS
        st = hdp_dict_nearest(self->d, b.buf, n, word);
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&b);
    if (!out || st == HDP_FEAT_OK)
        return out;
    Py_DECREF(out);
    return raise_status(st, NULL);
}

/* cloud_bow(xyz, viewpoint) -> (ids bytes uint32, counts bytes float64, n_keypoints) */
static PyObject *dict_cloud_bow(dict_object *self, PyObject *args)
{
    PyObject *xyz, *vp;
    if (!PyArg_ParseTuple(args, "OO", &xyz, &vp))
        return NULL;
    Py_buffer b;
    float viewpoint[3];
    const float *vpp;
    if (get_cloud(xyz, vp, &b, viewpoint, &vpp) != 0)
        return NULL;
    const uint32_t cap = hdp_dict_vocab(self->d);
    uint32_t *ids = PyMem_RawMalloc(cap * sizeof *ids);
    hdp_real *counts = PyMem_RawMalloc(cap * sizeof *counts);
    uint32_t n = 0, keypoints = 0;
    hdp_feat_status st = HDP_FEAT_ERR_NO_MEMORY;
    if (ids && counts) {
        Py_BEGIN_ALLOW_THREADS
        st = hdp_feat_cloud_bow(self->d, b.buf, (size_t)b.len / 12, vpp, ids, counts, cap, &n, &keypoints);
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&b);
    PyObject *out = st == HDP_FEAT_OK ? Py_BuildValue("(NNI)", bytes_of(ids, n * 4ul),
                                                      bytes_of(counts, n * sizeof(hdp_real)), keypoints)
                                      : raise_status(st, NULL);
    PyMem_RawFree(ids);
    PyMem_RawFree(counts);
    return out;
}

static PyMethodDef dict_methods[] = {
    {"save", (PyCFunction)dict_save, METH_VARARGS, "save(path)"},
    {"info", (PyCFunction)dict_info, METH_NOARGS, "words, vocab, dim, checksum, params, centres"},
    {"nearest", (PyCFunction)dict_nearest, METH_VARARGS, "nearest(descriptors) -> uint32 ids as bytes"},
    {"cloud_bow", (PyCFunction)dict_cloud_bow, METH_VARARGS, "cloud_bow(xyz, viewpoint) -> (ids, counts, K)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject dict_type = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "localhdp._features.Dictionary",
    .tp_basicsize = sizeof(dict_object),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A dictionary of visual words (see localhdp.features.Dictionary).",
    .tp_dealloc = (destructor)dict_dealloc,
    .tp_methods = dict_methods,
};

/* ---- PCD files ---------------------------------------------------------------- */

/* read_pcd(path) -> (xyz bytes float32 [n][3], rgb bytes or None, viewpoint tuple) */
static PyObject *mod_read_pcd(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *path;
    if (!PyArg_ParseTuple(args, "O&", PyUnicode_FSConverter, &path))
        return NULL;
    hdp_cloud c = {0};
    hdp_feat_status st;
    Py_BEGIN_ALLOW_THREADS
    st = hdp_pcd_read(PyBytes_AS_STRING(path), &c);
    Py_END_ALLOW_THREADS
    PyObject *out = NULL;
    if (st == HDP_FEAT_OK) {
        PyObject *rgb = c.rgb ? bytes_of(c.rgb, c.n * 3) : Py_NewRef(Py_None);
        out = Py_BuildValue("(NN(fff))", bytes_of(c.xyz, c.n * 12), rgb, c.viewpoint[0], c.viewpoint[1],
                            c.viewpoint[2]);
    } else {
        raise_status(st, PyBytes_AS_STRING(path));
    }
    hdp_cloud_free(&c);
    Py_DECREF(path);
    return out;
}

/* write_pcd(path, xyz float32 [n][3], rgb uint8 [n][3] or None, binary) */
static PyObject *mod_write_pcd(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *path, *xyz, *rgb;
    int binary;
    if (!PyArg_ParseTuple(args, "O&OOp", PyUnicode_FSConverter, &path, &xyz, &rgb, &binary))
        return NULL;
    Py_buffer bx, bc = {0};
    float vp[3];
    const float *vpp;
    if (get_cloud(xyz, Py_None, &bx, vp, &vpp) != 0) {
        Py_DECREF(path);
        return NULL;
    }
    if (rgb != Py_None && pyhdp_buffer(rgb, &bc, 'B', 1, 0, "rgb") != 0) {
        PyBuffer_Release(&bx);
        Py_DECREF(path);
        return NULL;
    }
    const size_t n = (size_t)bx.len / 12;
    PyObject *out = NULL;
    if (rgb != Py_None && (size_t)bc.len != n * 3) {
        PyErr_SetString(PyExc_ValueError, "rgb must be an [n][3] array of the points' n");
    } else {
        hdp_cloud c = {bx.buf, rgb != Py_None ? bc.buf : NULL, n, {0, 0, 0}};
        hdp_feat_status st;
        Py_BEGIN_ALLOW_THREADS
        st = hdp_pcd_write(PyBytes_AS_STRING(path), &c, binary);
        Py_END_ALLOW_THREADS
        out = st == HDP_FEAT_OK ? Py_NewRef(Py_None) : raise_status(st, PyBytes_AS_STRING(path));
    }
    PyBuffer_Release(&bx);
    if (rgb != Py_None)
        PyBuffer_Release(&bc);
    Py_DECREF(path);
    return out;
}

/* ---- module -------------------------------------------------------------------- */

static PyObject *mod_params_default(PyObject *mod, PyObject *unused)
{
    (void)mod;
    (void)unused;
    hdp_feat_params p;
    hdp_feat_params_default(&p);
    return params_to_dict(&p);
}

static PyObject *mod_params_check(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *d;
    hdp_feat_params p;
    if (!PyArg_ParseTuple(args, "O", &d) || params_from_dict(d, &p) != 0)
        return NULL;
    return Py_BuildValue("(NI)", params_to_dict(&p), hdp_feat_descriptor_len(&p));
}

static PyObject *mod_status_name(PyObject *mod, PyObject *args)
{
    (void)mod;
    int st;
    return PyArg_ParseTuple(args, "i", &st) ? PyUnicode_FromString(hdp_feat_status_name((hdp_feat_status)st))
                                            : NULL;
}

static PyObject *mod_status_reason(PyObject *mod, PyObject *args)
{
    (void)mod;
    int st;
    return PyArg_ParseTuple(args, "i", &st) ? PyUnicode_FromString(hdp_feat_status_str((hdp_feat_status)st))
                                            : NULL;
}

static PyMethodDef module_methods[] = {
    {"params_default", mod_params_default, METH_NOARGS, "the paper's parameters as a dict"},
    {"params_check", mod_params_check, METH_VARARGS, "params_check(dict) -> (full dict, descriptor length)"},
    {"describe", mod_describe, METH_VARARGS, "describe(xyz, viewpoint, params)"},
    {"dict_load", mod_dict_load, METH_VARARGS, "dict_load(path) -> Dictionary"},
    {"dict_build", mod_dict_build, METH_VARARGS, "dict_build(descriptors, dim, params, words, seed, max_iter)"},
    {"read_pcd", mod_read_pcd, METH_VARARGS, "read_pcd(path) -> (xyz, rgb, viewpoint)"},
    {"write_pcd", mod_write_pcd, METH_VARARGS, "write_pcd(path, xyz, rgb, binary)"},
    {"status_name", mod_status_name, METH_VARARGS, "status_name(int) -> 'HDP_FEAT_...'"},
    {"status_reason", mod_status_reason, METH_VARARGS, "status_reason(int) -> the library's reason"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "localhdp._features", "libhdp's feature pipeline (include/hdp/features.h).", -1,
    module_methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__features(void)
{
    PyObject *errors = PyImport_ImportModule("localhdp.errors");
    if (!errors)
        return NULL;
    error_for = PyObject_GetAttrString(errors, "feature_error_for");
    Py_DECREF(errors);
    if (!error_for || PyType_Ready(&dict_type) < 0)
        return NULL;
    PyObject *mod = PyModule_Create(&module_def);
    if (!mod)
        return NULL;
    if (PyModule_AddObjectRef(mod, "Dictionary", (PyObject *)&dict_type) < 0 ||
        PyModule_AddIntConstant(mod, "STATUS_COUNT", HDP_FEAT_STATUS_COUNT) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
