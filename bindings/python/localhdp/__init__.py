"""localhdp: open-ended object category learning with Local-HDP (libhdp).

    import numpy as np, localhdp
    model = localhdp.Model(max_categories=51, vocab_size=90)  # any hdp_config field by name
    model.teach(bow, "mug")               # bow: dense counts [V], or a tuple (ids, counts)
    label, ranking = model.ask(bow)       # ranking: [(label, score), ...] best first
    model.correct(bow, "cup")             # corrective feedback to a known label
    blob = model.to_bytes()               # the library's snapshot, bit for bit
    again = localhdp.Model.from_bytes(blob)

The model is libhdp's own (the C core compiled into this extension): the
same calls give bit-identical results to the C library's. Every library
status raises an exception of localhdp.errors carrying the status's name and
the library's reason, and a call that raises has changed nothing. The GIL is
released while the library computes; calls on one model are serialised by a
lock of its own, distinct models run in parallel.

With PCL at build time localhdp.features holds the perception pipeline
(point cloud -> spin images -> bag of words); localhdp.HAVE_FEATURES says
whether it is there.
"""
import collections

import numpy as np

from . import _core
from .errors import (CapacityError, ConfigError, FeatureError, FeatureFileError, FeatureInputError, HdpError,
                     InputError, SnapshotError, StateError, UnknownLabelError, error_for)

__all__ = ["Model", "Bow", "CategoryInfo", "METHODS", "SCORES", "LABEL_MAX", "HAVE_FEATURES", "default_config",
           "arena_bytes", "as_bow", "snapshot_config", "blob_info", "status_names", "SETTING_NAMES", "HdpError", "ConfigError", "InputError",
           "UnknownLabelError", "CapacityError", "StateError", "SnapshotError", "FeatureError",
           "FeatureInputError", "FeatureFileError"]

# The core's one spelling of each name (hdp_method_names, ...): "local_hdp",
# "hdp_bound". The older spelling with '-' ("local-hdp") is still accepted.
METHODS = {name: i for i, name in enumerate(_core.METHOD_NAMES)}
SCORES = {name: i for i, name in enumerate(_core.SCORE_NAMES)}
_ENUMS = {"method": METHODS, "score": SCORES,
          "replay_order": {name: i for i, name in enumerate(_core.REPLAY_NAMES)},
          "rate_step": {name: i for i, name in enumerate(_core.RATE_NAMES)}}
LABEL_MAX = _core.LABEL_MAX  # bytes of a label with its terminating NUL
# hdp_setting_names: the config fields Model.taught() reports, bit i = name i
SETTING_NAMES = _core.SETTING_NAMES


def _value(key, name):
    """The number of an enum field given by name (either spelling) or number; None when unknown."""
    if isinstance(name, int):
        return name
    return _ENUMS[key].get(name.replace("-", "_")) if isinstance(name, str) else None

Bow = collections.namedtuple("Bow", "ids counts")
Bow.__doc__ = "A view: distinct word ids (uint32) and their counts (float64), two 1-D arrays of one length."
CategoryInfo = collections.namedtuple(
    "CategoryInfo", "label views_taught corrections views_stored updates topics_used")

try:
    from . import features  # noqa: F401  (needs the _features extension, built with PCL)
    HAVE_FEATURES = True
except ImportError:
    HAVE_FEATURES = False


def status_names():
    """{status number: enumerator name} of every core status (include/hdp/hdp.h)."""
    return {s: _core.status_name(s) for s in range(_core.STATUS_COUNT)}


_STATUS = {name: s for s, name in status_names().items()}


def _named(cfg):
    out = dict(cfg)
    for key, names in _ENUMS.items():
        out[key] = next((n for n, v in names.items() if v == cfg[key]), cfg[key])
    return out


def _c_config(method, fields):
    """The dict _core takes: method and score as numbers, everything else as given."""
    cfg = dict(fields)
    cfg["method"] = _value("method", method)
    if cfg["method"] is None:
        raise ValueError("unknown method %r (one of %s)" % (method, ", ".join(METHODS)))
    for key in ("score", "replay_order", "rate_step"):
        if key in cfg and _value(key, cfg[key]) is not None:
            cfg[key] = _value(key, cfg[key])
    return cfg


def default_config(method="local_hdp"):
    """The library's defaults for a method (hdp_config_method_default), as a dict."""
    return _named(_core.config_default(_c_config(method, {})["method"]))


def arena_bytes(method="local_hdp", **fields):
    """The exact arena a model of this configuration takes, in bytes."""
    return _core.arena_bytes(_c_config(method, fields))


def snapshot_config(blob):
    """The configuration a snapshot was taken with (its checksum verified)."""
    return _named(_core.snapshot_config(blob))


def blob_info(blob):
    """What a category blob holds (label, blob_id, counts, provenance,
    exporter, exported_ms) without importing it; its checksum verified."""
    return _core.blob_info(blob)


def _settings(bits):
    return [name for i, name in enumerate(SETTING_NAMES) if bits >> i & 1]


def _word_error(detail):
    return error_for(_STATUS["HDP_ERR_WORD_ID"], detail)


def _ids(ids):
    ids = np.asarray(ids)
    if ids.size == 0:
        return np.zeros(0, np.uint32)
    if ids.dtype.kind not in "iu":
        raise TypeError("word ids must be integers, not %s" % ids.dtype)
    if ids.ndim != 1:
        raise ValueError("word ids must be a 1-D array, not of shape %s" % (ids.shape,))
    if ids.min() < 0:
        raise _word_error("word id %d is negative" % ids.min())
    if ids.max() > np.iinfo(np.uint32).max:
        raise _word_error("word id %d does not fit 32 bits" % ids.max())
    return np.ascontiguousarray(ids, dtype=np.uint32)


def _counts(counts, what="counts"):
    counts = np.asarray(counts)
    if counts.size and counts.dtype.kind not in "iuf":
        raise TypeError("%s must be real numbers, not %s" % (what, counts.dtype))
    if counts.ndim != 1:
        raise ValueError("%s must be a 1-D array, not of shape %s" % (what, (counts.shape,)))
    return np.ascontiguousarray(counts, dtype=np.float64)


def as_bow(bow, vocab_size=None):
    """A Bow from a tuple (ids, counts) or a dense 1-D array of vocab_size
    counts. Raises TypeError for wrong dtypes, ValueError for wrong shapes;
    values (ranges, NaN, signs) are the library's to judge."""
    if isinstance(bow, tuple):
        if len(bow) != 2:
            raise ValueError("a sparse bag of words is a pair (ids, counts)")
        ids, counts = _ids(bow[0]), _counts(bow[1])
        if ids.shape != counts.shape:
            raise ValueError("ids and counts differ in length (%d, %d)" % (ids.size, counts.size))
        return Bow(ids, counts)
    dense = _counts(bow, "a dense bag of words")
    if vocab_size is not None and dense.size != vocab_size:
        raise ValueError("a dense bag of words has vocab_size (%d) entries, not %d" % (vocab_size, dense.size))
    ids = np.flatnonzero(dense).astype(np.uint32)
    return Bow(ids, dense[ids])


def _label(label):
    if not isinstance(label, str):
        raise TypeError("a label is a str, not %s" % type(label).__name__)
    return label


class Model:
    """One libhdp model in an arena of its own, allocated once here.

    Model(method="local_hdp", **fields): the method's defaults
    (default_config) with any hdp_config field overridden by its C name;
    method and score by name ("local_lda", "hdp_bound", ...; the older "local-lda" still reads)."""

    def __init__(self, method="local_hdp", **fields):
        self._m = _core.Model(_c_config(method, fields))
        self._labels = []

    @classmethod
    def from_bytes(cls, blob):
        """A new model of the snapshot's configuration holding its state."""
        model = cls.__new__(cls)
        model._m = _core.Model(_core.snapshot_config(blob))
        model._m.decode(blob)
        model._labels = []
        return model

    # ---- configuration -------------------------------------------------------
    @property
    def config(self):
        """The model's hdp_config as a dict (method and score by name)."""
        return _named(self._m.config)

    @property
    def arena_bytes(self):
        """Bytes of the model's arena: all the memory it will ever use."""
        return self._m.arena_bytes

    @property
    def vocab_size(self):
        return self._m.config["vocab_size"]

    # ---- learning and recognition ----------------------------------------------
    def teach(self, bow, label):
        """Teach a view of the category `label`, creating it when new."""
        b = as_bow(bow, self.vocab_size)
        self._m.teach(_label(label), b.ids, b.counts)

    def correct(self, bow, label):
        """Corrective feedback: the view belongs to the known category `label`."""
        b = as_bow(bow, self.vocab_size)
        self._m.correct(_label(label), b.ids, b.counts)

    def ask(self, bow):
        """(best label, [(label, score), ...] best first); scores are log-likelihood bounds."""
        b = as_bow(bow, self.vocab_size)
        ranked = self._m.ask(b.ids, b.counts)
        labels = self.labels
        ranking = [(labels[i], score) for i, score in ranked]
        return ranking[0][0], ranking

    # ---- what has been learned ---------------------------------------------------
    @property
    def labels(self):
        """The categories' labels, in the order they were first taught."""
        n = self._m.num_categories()
        if len(self._labels) != n:
            self._labels = [self._m.category(i)["label"] for i in range(n)]
        return list(self._labels)

    def __len__(self):
        return self._m.num_categories()

    def _index(self, label):
        try:
            return self.labels.index(_label(label))
        except ValueError:
            raise error_for(_STATUS["HDP_ERR_UNKNOWN_LABEL"], repr(label)) from None

    def category(self, label):
        """CategoryInfo of one category."""
        return CategoryInfo(**self._m.category(self._index(label)))

    def categories(self):
        """CategoryInfo of every category."""
        return [CategoryInfo(**self._m.category(i)) for i in range(len(self))]

    def topics(self, label):
        """(weight [K], word [K, V]) of the category (hdp_category_topics):
        Local-HDP: expected stick weights and Dirichlet parameters lambda;
        Local-LDA: token shares and counts; shared methods: the shared model's."""
        cfg = self._m.config
        weight = np.empty(cfg["max_topics"], np.float64)
        word = np.empty((cfg["max_topics"], cfg["vocab_size"]), np.float64)
        self._m.topics(self._index(label), weight, word)
        return weight, word

    def stored_views(self, label):
        """The category's stored views (its ring), oldest first, as Bows (copies)."""
        index = self._index(label)
        out = []
        for j in range(self._m.category(index)["views_stored"]):
            ids, counts = self._m.view(index, j)
            out.append(Bow(np.frombuffer(ids, np.uint32).copy(), np.frombuffer(counts, np.float64).copy()))
        return out

    # ---- fleet: a category as a portable unit, a person's operations -------------
    def set_origin(self, origin):
        """The origin id (a robot's name) what is taught from now on records."""
        self._m.set_origin(_label(origin))

    def set_clock(self, unix_ms):
        """The time (ms since the Unix epoch) provenance records from now on."""
        self._m.set_clock(int(unix_ms))

    @property
    def dictionary(self):
        """The dictionary id the model's words are of (0: unknown)."""
        return self._m.dictionary()

    @dictionary.setter
    def dictionary(self, dictionary_id):
        self._m.set_dictionary(int(dictionary_id))

    def export_category(self, label):
        """One category as a blob (versioned, CRC-32): model, stored views, counts, provenance."""
        return self._m.export_category(_label(label))

    def import_category(self, blob):
        """Import a blob: a new label is added, a known one merged, the same blob
        again changes nothing. Returns the report (action "added", "merged" or
        "unchanged", label, blob_id, views_added, provenance, taught_differs as
        a list of setting names, ...); a refused blob raises and changes nothing."""
        report = self._m.import_category(blob)
        self._labels = []
        report["taught_differs"] = _settings(report["taught_differs"])
        return report

    def forget(self, label):
        """Remove the category; the later ones move down one index."""
        self._m.forget(_label(label))
        self._labels = []

    def undo(self, label):
        """Revert the model's last teach or correct, when it was of this label."""
        self._m.undo(_label(label))
        self._labels = []

    def rename(self, old, new):
        """Rename a category; InputError when the new label is taken or invalid."""
        self._m.rename(_label(old), _label(new))
        self._labels = []

    def provenance(self, label):
        """Where the category came from: origin, created_ms, changed_ms,
        views_imported, imports, merged (blob ids)."""
        return self._m.provenance(self._index(label))

    def taught(self):
        """(config, differing): the configuration the model's knowledge was
        taught with (a decoded snapshot's), and the names of its fields that
        differ from the model's own."""
        cfg, bits = self._m.taught()
        return _named(cfg), _settings(bits)

    # ---- snapshots -------------------------------------------------------------------
    def to_bytes(self):
        """The whole learned state: the library's snapshot (versioned, CRC-32)."""
        return self._m.encode()

    def load_bytes(self, blob):
        """Replace the learned state with a snapshot's: one of another layout
        loads where it fits, one taught under other learning settings too
        (taught() says which); another V, K or dictionary raises SnapshotError.
        On error nothing changes."""
        self._m.decode(blob)
        self._labels = []

    def __repr__(self):
        cfg = self._m.config
        return "<localhdp.Model %s: %d categories, K=%d, T=%d, V=%d, %d arena bytes>" % (
            _core.METHOD_NAMES[cfg["method"]], len(self), cfg["max_topics"], cfg["max_view_topics"],
            cfg["vocab_size"], self.arena_bytes)
