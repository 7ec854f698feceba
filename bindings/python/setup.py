"""Builds localhdp's extensions from the libhdp checkout this directory sits
in (or $HDP_ROOT): `make` compiles the core, and with PCL the feature
pipeline, as position-independent static archives (build/pic/), which are
linked into the extensions whole, so the module needs no libhdp at run time.

    pip install ./bindings/python          # from the top of a checkout
    HDP_FEATURES=0 pip install ...         # the core only, even where PCL is
"""
import os
import shlex
import subprocess

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.environ.get("HDP_ROOT") or os.path.join(HERE, "..", ".."))
BUILD = os.path.join(ROOT, "build")
PCL_PKGS = ["pcl_common", "pcl_features", "eigen3"]


def checkout_or_die():
    if not os.path.exists(os.path.join(ROOT, "include", "hdp", "hdp.h")):
        raise SystemExit("localhdp builds from a libhdp checkout: run `pip install ./bindings/python` from its "
                         "top, or set HDP_ROOT to one (looked in %s)" % ROOT)


def have_pcl():
    if os.environ.get("HDP_FEATURES", "").strip() == "0":
        return False
    return subprocess.call(["pkg-config", "--exists"] + PCL_PKGS, stderr=subprocess.DEVNULL) == 0


def pkg_config(*args):
    return shlex.split(subprocess.check_output(["pkg-config"] + list(args) + PCL_PKGS, text=True))


class BuildWithMake(build_ext):
    """Runs the checkout's make for the archives, then builds the extensions."""

    def run(self):
        targets = ["build/pic/libhdp.a"] + (["build/pic/libhdp_features.a"] if FEATURES else [])
        subprocess.check_call(["make", "-C", ROOT, "--no-print-directory", "REAL=double"] + targets)
        super().run()


checkout_or_die()
FEATURES = have_pcl()
CORE_A = os.path.join(BUILD, "pic", "libhdp.a")
FEATURES_A = os.path.join(BUILD, "pic", "libhdp_features.a")
HEADERS = [os.path.join(ROOT, "include", "hdp", h) for h in ("hdp.h", "openset.h", "features.h")] + ["localhdp/pyhdp.h"]
COMMON = dict(include_dirs=[os.path.join(ROOT, "include"), os.path.join(HERE, "localhdp")],
              extra_compile_args=["-std=c11", "-Wall", "-Wextra"])
# depends: relink when make has rebuilt an archive
extensions = [Extension("localhdp._core", ["localhdp/_core.c"], extra_objects=[CORE_A], libraries=["m"],
                        depends=HEADERS + [CORE_A], **COMMON)]
if FEATURES:
    extensions.append(Extension(
        "localhdp._features", ["localhdp/_features.c"], extra_objects=[FEATURES_A, CORE_A],
        extra_link_args=pkg_config("--libs") + ["-lstdc++", "-lm"], depends=HEADERS + [FEATURES_A, CORE_A],
        **COMMON))

setup(ext_modules=extensions, cmdclass={"build_ext": BuildWithMake})
