"""Fixtures of the localhdp tests: the checkout, the C side of the identity
tests (build/tests/bindings/c_calls) and a few real views rendered by the
dataset builder from Debian's sweethome3d-furniture meshes."""
import os
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", os.path.join(ROOT, "build"))


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def c_calls():
    path = os.path.join(BUILD, "tests", "bindings", "c_calls")
    assert os.access(path, os.X_OK), "%s is not built (make test builds it)" % path
    return path


@pytest.fixture(scope="session")
def real_views(tmp_path_factory):
    """PCD paths of 3 views each of 2 instances of 3 real classes."""
    tool = os.path.join(BUILD, "hdp-dataset")
    if not os.path.isdir("/usr/share/sweethome3d/furniture"):
        pytest.skip("sweethome3d-furniture is not installed (make deps)")
    out = tmp_path_factory.mktemp("views")
    run = subprocess.run([tool, "--out", str(out), "--views", "3", "--only", "chair,table,lamp",
                          "--max-instances", "2", "--min-instances", "1", "--jobs", "1",
                          "--classes-tsv", os.path.join(ROOT, "tools", "dataset", "classes.tsv")],
                         capture_output=True, text=True)
    assert run.returncode == 0, "hdp-dataset: %s" % run.stderr
    views = sorted(os.path.join(d, f) for d, _, files in os.walk(out) for f in files if f.endswith(".pcd"))
    assert len(views) >= 12, "the dataset builder rendered %d views" % len(views)
    return views
