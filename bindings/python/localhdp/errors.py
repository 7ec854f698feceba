"""The exceptions of localhdp: one class per kind of libhdp status, each
carrying the library's status number, its enumerator name and its reason.

    try:
        model.teach(bow, "mug")
    except localhdp.InputError as e:
        print(e.name, e.reason)      # HDP_ERR_COUNT word count is zero, negative, NaN or infinite

Input and configuration errors are also ValueErrors, an unknown label also a
KeyError, a file that cannot be opened also an OSError, so generic handlers
work. A call that raises has changed nothing.
"""

__all__ = ["HdpError", "ConfigError", "InputError", "UnknownLabelError", "CapacityError", "StateError",
           "SnapshotError", "FeatureError", "FeatureInputError", "FeatureFileError", "error_for",
           "feature_error_for"]


class HdpError(Exception):
    """A libhdp status other than OK: .status (int), .name ("HDP_ERR_COUNT"),
    .reason (the library's text) and .detail (what the bindings add, or "")."""

    def __init__(self, status, name, reason, detail=""):
        self.status, self.name, self.reason, self.detail = status, name, reason, detail
        super().__init__(self.__str__())

    def __str__(self):
        return "%s: %s%s" % (self.name, self.reason, " (%s)" % self.detail if self.detail else "")


class ConfigError(HdpError, ValueError):
    """An invalid configuration field (HDP_ERR_CFG_*)."""


class InputError(HdpError, ValueError):
    """A bad view or label (HDP_ERR_VIEW_*, WORD_*, COUNT, LABEL_*)."""


class UnknownLabelError(HdpError, KeyError):
    """A label never taught, or a category or stored-view index out of range."""


class CapacityError(HdpError):
    """A full category table, or an arena or buffer too small."""


class StateError(HdpError, RuntimeError):
    """Nothing learned yet, a non-finite result, or a method without topics."""


class SnapshotError(HdpError, ValueError):
    """A snapshot that is truncated, corrupt, of another version or configuration."""


class FeatureError(HdpError):
    """A status of the feature pipeline (HDP_FEAT_*)."""


class FeatureInputError(FeatureError, ValueError):
    """Bad parameters, clouds, descriptors, or a damaged PCD or dictionary file."""


class FeatureFileError(FeatureError, OSError):
    """A file that cannot be opened, read or written."""


def _core_class(name):
    if name.startswith("HDP_ERR_CFG_"):
        return ConfigError
    if name.startswith("HDP_ERR_SNAP_"):
        return SnapshotError
    kinds = {"HDP_ERR_UNKNOWN_LABEL": UnknownLabelError, "HDP_ERR_CATEGORY_INDEX": UnknownLabelError,
             "HDP_ERR_VIEW_INDEX": UnknownLabelError, "HDP_ERR_TABLE_FULL": CapacityError,
             "HDP_ERR_ARENA_SMALL": CapacityError, "HDP_ERR_ARENA_ALIGN": CapacityError,
             "HDP_ERR_BUFFER_SMALL": CapacityError, "HDP_ERR_NO_CATEGORIES": StateError,
             "HDP_ERR_NUMERIC": StateError, "HDP_ERR_NO_TOPICS": StateError, "HDP_ERR_NOT_PORTABLE": StateError,
             "HDP_ERR_NO_UNDO": StateError}
    return kinds.get(name, InputError)


def error_for(status, detail=""):
    """The exception for a core status (include/hdp/hdp.h)."""
    from . import _core
    name = _core.status_name(status)
    return _core_class(name)(status, name, _core.status_reason(status), detail)


def feature_error_for(status, detail=""):
    """The exception for a feature-pipeline status (include/hdp/features.h)."""
    from . import _features
    name = _features.status_name(status)
    io = name.startswith("HDP_FEAT_ERR_IO_")
    kind = FeatureFileError if io else FeatureInputError if name != "HDP_FEAT_ERR_INTERNAL" else FeatureError
    return kind(status, name, _features.status_reason(status), detail)
