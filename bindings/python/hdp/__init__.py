"""Python bindings of libhdp (numpy in, numpy out), over the C API in
include/hdp/hdp.h through ctypes and the shared library build/libhdp.so.

    import numpy as np, hdp
    model = hdp.Model(max_categories=51, vocab_size=90)
    model.teach("mug", ids=np.array([3, 17, 42]), counts=np.array([5.0, 2.0, 9.0]))
    label, ranking = model.ask(ids, counts)      # ranking: [(label, score), ...] best first
    blob = model.encode(); model.decode(blob)

Every C status other than HDP_OK raises HdpError(status, reason); a call that
fails changes nothing. The library must be the double build (REAL=double, the
default); Model() checks it.
"""
import ctypes
import os

import numpy as np

__all__ = ["Model", "HdpError", "METHODS", "bow_from_histogram", "load_library"]

METHODS = {"local-hdp": 0, "local-lda": 1, "shared-lda": 2, "shared-hdp": 3, "bow": 4}
SCORES = {"lda": 0, "hdp-bound": 1}
LABEL_MAX = 32
ARENA_ALIGN = 64
SNAPSHOT_REAL_BYTES_AT = 16  # the snapshot's config block starts with sizeof(hdp_real)


class Config(ctypes.Structure):
    """struct hdp_config, field for field (include/hdp/hdp.h)."""
    _fields_ = [
        ("max_categories", ctypes.c_uint32), ("max_topics", ctypes.c_uint32),
        ("max_view_topics", ctypes.c_uint32), ("vocab_size", ctypes.c_uint32),
        ("max_view_words", ctypes.c_uint32), ("max_stored_views", ctypes.c_uint32),
        ("alpha0", ctypes.c_double), ("gamma", ctypes.c_double), ("eta", ctypes.c_double),
        ("tau0", ctypes.c_double), ("kappa", ctypes.c_double), ("estep_tolerance", ctypes.c_double),
        ("estep_max_iter", ctypes.c_uint32), ("estep_prune_weight", ctypes.c_double),
        ("replay_views", ctypes.c_uint32), ("topic_threshold", ctypes.c_double),
        ("score", ctypes.c_int), ("ask_tolerance", ctypes.c_double), ("ask_max_iter", ctypes.c_uint32),
        ("ask_score_tolerance", ctypes.c_double), ("ask_prune_weight", ctypes.c_double),
        ("seed", ctypes.c_uint64), ("method", ctypes.c_int), ("gibbs_sweeps", ctypes.c_uint32),
        ("max_view_tokens", ctypes.c_uint32),
    ]


class Bow(ctypes.Structure):
    _fields_ = [("ids", ctypes.POINTER(ctypes.c_uint32)), ("counts", ctypes.POINTER(ctypes.c_double)),
                ("n", ctypes.c_uint32)]


class Answer(ctypes.Structure):
    _fields_ = [("ranked", ctypes.POINTER(ctypes.c_uint32)), ("scores", ctypes.POINTER(ctypes.c_double)),
                ("capacity", ctypes.c_uint32), ("n", ctypes.c_uint32), ("best", ctypes.c_uint32)]


class CategoryInfo(ctypes.Structure):
    _fields_ = [("label", ctypes.c_char_p), ("views_taught", ctypes.c_uint32), ("corrections", ctypes.c_uint32),
                ("views_stored", ctypes.c_uint32), ("updates", ctypes.c_uint32), ("topics_used", ctypes.c_uint32)]


class HdpError(Exception):
    """A libhdp status other than HDP_OK: .status (int) and .reason (the library's text)."""

    def __init__(self, status, reason):
        super().__init__("%s (status %d)" % (reason, status))
        self.status, self.reason = status, reason


def load_library(path=None):
    """The shared core library: `path`, $HDP_LIBRARY, or build/libhdp.so of this checkout."""
    here = os.path.dirname(os.path.abspath(__file__))
    path = path or os.environ.get("HDP_LIBRARY") or os.path.join(here, "..", "..", "..", "build", "libhdp.so")
    lib = ctypes.CDLL(os.path.abspath(path))
    size, vp, u32 = ctypes.c_size_t, ctypes.c_void_p, ctypes.c_uint32
    lib.hdp_status_str.restype = ctypes.c_char_p
    lib.hdp_arena_bytes.restype = size
    lib.hdp_encoded_bytes.restype = size
    lib.hdp_num_categories.restype = u32
    for name, args in [("hdp_config_default", [vp]), ("hdp_config_method_default", [vp, ctypes.c_int]),
                       ("hdp_config_check", [vp]), ("hdp_arena_bytes", [vp]),
                       ("hdp_init", [vp, vp, size, vp]), ("hdp_teach", [vp, ctypes.c_char_p, vp]),
                       ("hdp_correct", [vp, ctypes.c_char_p, vp]), ("hdp_ask", [vp, vp, vp]),
                       ("hdp_num_categories", [vp]), ("hdp_category", [vp, u32, vp]),
                       ("hdp_encoded_bytes", [vp]), ("hdp_encode", [vp, vp, size, vp]),
                       ("hdp_decode", [vp, vp, size]), ("hdp_status_str", [ctypes.c_int])]:
        getattr(lib, name).argtypes = args
    return lib


def bow_from_histogram(hist):
    """(ids, counts) of the non-zero entries of a dense histogram."""
    hist = np.asarray(hist, dtype=np.float64)
    ids = np.flatnonzero(hist).astype(np.uint32)
    return ids, hist[ids]


class Model:
    """One libhdp model in an arena owned by this object. Keyword arguments
    set hdp_config fields by their C names over the method's defaults
    (hdp_config_method_default); method and score also take the names in
    METHODS and SCORES."""

    def __init__(self, library=None, **config):
        self._lib = load_library(library)
        cfg = Config()
        config = dict(config)
        config["method"] = METHODS.get(config.get("method"), config.get("method", 0))
        self._lib.hdp_config_method_default(ctypes.byref(cfg), int(config["method"]))
        config["score"] = SCORES.get(config.get("score"), config.get("score", 0))
        for key, value in config.items():
            if key not in dict(Config._fields_):
                raise TypeError("unknown hdp_config field %r" % key)
            setattr(cfg, key, value)
        self._check(self._lib.hdp_config_check(ctypes.byref(cfg)))
        self.config = cfg
        nbytes = self._lib.hdp_arena_bytes(ctypes.byref(cfg))
        self._buffer = ctypes.create_string_buffer(nbytes + ARENA_ALIGN)
        address = ctypes.addressof(self._buffer)
        self._arena = address + (-address) % ARENA_ALIGN
        self._model = ctypes.c_void_p()
        self._check(self._lib.hdp_init(ctypes.byref(cfg), ctypes.c_void_p(self._arena), nbytes,
                                       ctypes.byref(self._model)))
        if self.encode()[SNAPSHOT_REAL_BYTES_AT] != 8:
            raise HdpError(-1, "these bindings need the double build of libhdp (REAL=double)")
        self._ranked = (ctypes.c_uint32 * cfg.max_categories)()
        self._scores = (ctypes.c_double * cfg.max_categories)()

    def _check(self, status):
        if status != 0:
            raise HdpError(status, self._lib.hdp_status_str(status).decode())

    @staticmethod
    def _bow(ids, counts):
        ids = np.ascontiguousarray(ids, dtype=np.uint32)
        counts = np.ascontiguousarray(counts, dtype=np.float64)
        if ids.shape != counts.shape or ids.ndim != 1:
            raise ValueError("ids and counts must be 1-D arrays of one length")
        bow = Bow(ids.ctypes.data_as(ctypes.POINTER(ctypes.c_uint32)),
                  counts.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), ids.size)
        return bow, (ids, counts)  # the arrays must outlive the call

    @staticmethod
    def _label(label):
        raw = label.encode()
        if b"\0" in raw:
            raise ValueError("a label cannot hold a NUL byte")
        return raw

    def teach(self, label, ids, counts):
        bow, keep = self._bow(ids, counts)
        self._check(self._lib.hdp_teach(self._model, self._label(label), ctypes.byref(bow)))

    def correct(self, true_label, ids, counts):
        bow, keep = self._bow(ids, counts)
        self._check(self._lib.hdp_correct(self._model, self._label(true_label), ctypes.byref(bow)))

    def ask(self, ids, counts):
        """(best label, [(label, score), ...] best first)."""
        bow, keep = self._bow(ids, counts)
        ans = Answer(self._ranked, self._scores, self.config.max_categories, 0, 0)
        self._check(self._lib.hdp_ask(self._model, ctypes.byref(bow), ctypes.byref(ans)))
        labels = self.labels()
        ranking = [(labels[self._ranked[i]], float(self._scores[i])) for i in range(ans.n)]
        return ranking[0][0], ranking

    def categories(self):
        """One dict per category: label, views_taught, corrections, views_stored, updates, topics_used."""
        out = []
        for i in range(self._lib.hdp_num_categories(self._model)):
            info = CategoryInfo()
            self._check(self._lib.hdp_category(self._model, i, ctypes.byref(info)))
            out.append({name: (getattr(info, name).decode() if name == "label" else getattr(info, name))
                        for name, _ in CategoryInfo._fields_})
        return out

    def labels(self):
        return [c["label"] for c in self.categories()]

    def encode(self):
        """The whole learned state as bytes (the library's snapshot format)."""
        n = self._lib.hdp_encoded_bytes(self._model)
        buf = ctypes.create_string_buffer(n)
        written = ctypes.c_size_t()
        self._check(self._lib.hdp_encode(self._model, buf, n, ctypes.byref(written)))
        return buf.raw[:written.value]

    def decode(self, blob):
        """Replaces the learned state with a snapshot's; on error nothing changes."""
        self._check(self._lib.hdp_decode(self._model, blob, len(blob)))
