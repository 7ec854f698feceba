"""The perception pipeline of libhdp (include/hdp/features.h): an object's
point cloud -> voxel key-points -> spin images -> the nearest words of a
dictionary -> a bag of words for localhdp.Model.

    from localhdp import features
    d = features.Dictionary.load("dict.hdpd")    # or Dictionary.build(descriptors, words=90)
    bow = d.bow(xyz)                              # xyz: N x 3 float array, metres
    model.teach(bow, "mug")

Parameters go by hdp_feat_params' names (image_width, voxel_size_m,
support_length_m, support_angle_cos, normal_radius_m, and the shape channel's
shape_bins, extent_bins, shape_tokens, shape_max_m); a dictionary records
the ones it was built with and uses them. A bag of words holds the spin-image
words (ids < Dictionary.words) then the shape words (ids < Dictionary.vocab). Only present when the extension
was built with PCL (localhdp.HAVE_FEATURES).
"""
import collections

import numpy as np

from . import Bow, _features

__all__ = ["Dictionary", "View", "Cloud", "default_params", "describe", "read_pcd", "write_pcd"]

View = collections.namedtuple("View", "keypoint_index normals descriptors")
View.__doc__ = "A described cloud: key-point indices [K], unit normals [K, 3], spin images [K, dim]."
Cloud = collections.namedtuple("Cloud", "xyz rgb viewpoint")
Cloud.__doc__ = "A PCD file's points [n, 3] float32 (metres), colours [n, 3] uint8 or None, viewpoint (3,)."


def default_params():
    """IW 8, VS 0.025 m (the paper's 0.03 m, denser: docs/core.md), SL 0.1 m, all angles, normals over 0.03 m;
    the shape channel on (16 D2 bins, 8 extent bins, 30 tokens, 0.45 m)."""
    return _features.params_default()


def _points(xyz):
    xyz = np.asarray(xyz)
    if xyz.dtype.kind not in "iuf":
        raise TypeError("points must be real numbers, not %s" % xyz.dtype)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise ValueError("points must be an N x 3 array, not of shape %s" % (xyz.shape,))
    return np.ascontiguousarray(xyz, dtype=np.float32)


def _descriptors(descriptors):
    desc = np.asarray(descriptors)
    if desc.dtype.kind != "f":
        raise TypeError("descriptors must be floats, not %s" % desc.dtype)
    if desc.ndim != 2:
        raise ValueError("descriptors must be an n x dim array, not of shape %s" % (desc.shape,))
    return np.ascontiguousarray(desc, dtype=np.float32)


def _viewpoint(viewpoint):
    if viewpoint is None:
        return None
    vp = np.asarray(viewpoint, dtype=np.float64).ravel()
    if vp.size != 3:
        raise ValueError("a viewpoint is 3 coordinates")
    return tuple(float(v) for v in vp)


def describe(xyz, viewpoint=None, **params):
    """Key-points, normals and spin images of one cloud (viewpoint: the
    sensor's position in the cloud's frame; None = the origin)."""
    index, normals, desc, dim = _features.describe(_points(xyz), _viewpoint(viewpoint), params or None)
    return View(np.frombuffer(index, np.uint32).copy(), np.frombuffer(normals, np.float32).reshape(-1, 3).copy(),
                np.frombuffer(desc, np.float32).reshape(-1, dim).copy())


def read_pcd(path):
    """A PCD file (VERSION 0.7, ascii or binary) as a Cloud."""
    xyz, rgb, vp = _features.read_pcd(path)
    rgb = None if rgb is None else np.frombuffer(rgb, np.uint8).reshape(-1, 3).copy()
    return Cloud(np.frombuffer(xyz, np.float32).reshape(-1, 3).copy(), rgb, np.array(vp, np.float32))


def write_pcd(path, xyz, rgb=None, binary=True):
    """Writes fields x y z (and rgb when given) as DATA binary, or ascii."""
    if rgb is not None:
        rgb = np.asarray(rgb)
        if rgb.dtype != np.uint8 or rgb.ndim != 2 or rgb.shape[1] != 3:
            raise TypeError("rgb must be an N x 3 uint8 array")
        rgb = np.ascontiguousarray(rgb)
    _features.write_pcd(path, _points(xyz), rgb, bool(binary))


class Dictionary:
    """A dictionary of visual words: read-only once made, usable from many threads at once."""

    def __init__(self, handle):
        self._d = handle
        info = handle.info()
        self.words, self.dim, self.checksum, self.params = info["words"], info["dim"], info["checksum"], info["params"]
        self.vocab = info["vocab"]  # words + shape words: a Model's vocab_size
        self.centres = np.frombuffer(info["centres"], np.float32).reshape(self.words, self.dim).copy()

    @classmethod
    def load(cls, path):
        """A dictionary file written by save() or hdp-dict."""
        return cls(_features.dict_load(path))

    @classmethod
    def build(cls, descriptors, words, seed=1, max_iter=100, **params):
        """k-means++ and Lloyd over descriptors [n, dim] (dim of the parameters'
        image width); deterministic for (descriptors, words, seed)."""
        desc = _descriptors(descriptors)
        return cls(_features.dict_build(desc, desc.shape[1], params or None, int(words), int(seed), int(max_iter)))

    def save(self, path):
        self._d.save(path)

    def nearest(self, descriptors):
        """The nearest word of each descriptor [n, dim], as uint32 ids."""
        return np.frombuffer(self._d.nearest(_descriptors(descriptors)), np.uint32).copy()

    def bow(self, xyz, viewpoint=None):
        """The whole pipeline with this dictionary's parameters: cloud -> Bow."""
        ids, counts, _ = self._d.cloud_bow(_points(xyz), _viewpoint(viewpoint))
        return Bow(np.frombuffer(ids, np.uint32).copy(), np.frombuffer(counts, np.float64).copy())

    def __repr__(self):
        return "<localhdp.features.Dictionary %d words of %d (vocab %d), checksum %016x>" % (
            self.words, self.dim, self.vocab, self.checksum)
