/* What the two extension modules of localhdp share: typed buffer access and
 * raising the exceptions of localhdp.errors. Header-only, static: each
 * module is one translation unit. */
#ifndef LOCALHDP_PYHDP_H
#define LOCALHDP_PYHDP_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

/* Raises factory(status, detail), an exception instance of localhdp.errors
 * for a library status; returns NULL for the caller to return. */
static PyObject *pyhdp_raise(PyObject *factory, int status, const char *detail)
{
    PyObject *exc = PyObject_CallFunction(factory, "is", status, detail ? detail : "");
    if (exc) {
        PyErr_SetObject((PyObject *)Py_TYPE(exc), exc);
        Py_DECREF(exc);
    }
    return NULL;
}

/* A C-contiguous buffer of obj whose items are `format` (struct module
 * code, native) of itemsize bytes; 0, or -1 with TypeError set. */
static int pyhdp_buffer(PyObject *obj, Py_buffer *view, char format, Py_ssize_t itemsize, int writable,
                        const char *what)
{
    const int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0)
        return -1;
    const char *f = view->format ? view->format : "B";
    if (*f == '=' || *f == '<' || *f == '@')
        f++;
    if (f[0] != format || f[1] != '\0' || view->itemsize != itemsize) {
        PyErr_Format(PyExc_TypeError, "%s: want a contiguous buffer of format '%c', got '%s'", what, format,
                     view->format ? view->format : "B");
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

#endif
