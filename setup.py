"""Build hook: compiles the observer's and the daemon's hot path with mypyc, as one group.

The group is ``torque_observer.compiled.GROUP``: the ``torque_observer/observer/`` package,
``torque_observer/model.py`` (``OBSERVER``) and the daemon's per-frame and per-tick modules
``e2e.py``, ``decoding.py``, ``encoding.py``, ``plausibility.py``, ``inputs.py`` and
``runtime.py`` (``DAEMON``).

Everything else about the package is in ``pyproject.toml``. The compiled modules and the pure
Python sources are one and the same files; the extension is only faster (``README.md``,
performance). Set ``TORQUE_OBSERVER_PURE=1`` at install or wheel-build time to skip compiling;
if compiling is impossible (no mypyc, no C compiler, no Python headers) the build warns and
installs the pure-Python module instead of failing.
"""

from __future__ import annotations

import glob
import os
import runpy
import shutil
import sys

from setuptools import setup
from setuptools.command.build_ext import build_ext
from setuptools.command.build_py import build_py

#: Sources compiled with mypyc, one group (default, non-separate mode: calls between them stay
#: native); the list is torque_observer/compiled.py's, which the tests check against.
_HERE = os.path.dirname(os.path.abspath(__file__))
_GROUP = runpy.run_path(os.path.join(_HERE, "src", "torque_observer", "compiled.py"))["GROUP"]
COMPILED = ["src/" + m.replace(".", "/") + ".py" for m in _GROUP]


def _warn(msg: str) -> None:
    print(f"torque-observer: {msg}; installing the pure-Python observer", file=sys.stderr)


class OptionalBuildExt(build_ext):
    """``build_ext`` that falls back to pure Python when the C build fails: all or nothing (each
    compiled module is a shim that needs the group's shared library), so on a failure no
    extension is kept and the ``.py`` sources are what gets imported."""

    def build_extensions(self) -> None:
        try:
            super().build_extensions()
        except Exception as e:  # CompileError, LinkError, PlatformError, ...
            _warn(f"compiling failed ({type(e).__name__}: {e})")
            for ext in self.extensions:
                path = self.get_ext_fullpath(ext.name)
                if os.path.exists(path):
                    os.remove(path)
            self.extensions = []  # nothing to copy into the source tree or the wheel
            _remove_stale_extensions()


def _in_tree_build() -> bool:
    """Does this build install from the source tree (``pip install -e``: setuptools'
    ``editable_wheel``; ``setup.py develop``; ``build_ext --inplace``)? Only then are the
    source tree's extensions this build's. A wheel, sdist or metadata build (``pip wheel .``,
    ``bdist_wheel``, ``egg_info``) leaves them alone: they are the checkout's editable
    install, not the wheel's."""
    argv = sys.argv[1:]
    return ("editable_wheel" in argv or "develop" in argv
            or ("build_ext" in argv and ("--inplace" in argv or "-i" in argv)))


def _remove_stale_extensions() -> None:
    """Delete an earlier build's extensions from the source tree (an editable install puts
    them there), for an in-tree build only (:func:`_in_tree_build`): left beside the ``.py``
    sources they would be imported in their place, an older observer than the source, after a
    build that fell back to pure Python."""
    if not _in_tree_build():
        return
    src = os.path.join(_HERE, "src")
    for module in [*_GROUP, "torque_observer__mypyc"]:
        stem = os.path.join(src, *module.split("."))
        for path in glob.glob(stem + ".*.so") + glob.glob(stem + ".*.pyd"):
            os.remove(path)


#: Data files a wheel carries in torque_observer/_data (torque_observer.resources finds them), so
#: that an installed daemon has its default configuration, DBC, scenarios and unit files.
DATA = ["dbc/*.dbc", "config/*.yaml", "config/scenarios/*.yaml", "config/systemd/*"]


class BuildPyWithData(build_py):
    """``build_py`` that copies :data:`DATA` into the built package (not in editable mode: there
    the checkout's own files are used, and no copy may go stale in the source tree)."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        root = os.path.dirname(os.path.abspath(__file__))
        for pattern in DATA:
            for src in sorted(glob.glob(os.path.join(root, pattern))):
                rel = os.path.relpath(src, root)
                dst = os.path.join(self.build_lib, "torque_observer", "_data", rel)
                os.makedirs(os.path.dirname(dst), exist_ok=True)
                shutil.copyfile(src, dst)


def ext_modules() -> list:
    if os.environ.get("TORQUE_OBSERVER_PURE", "") not in ("", "0"):
        _warn("TORQUE_OBSERVER_PURE is set")
        _remove_stale_extensions()
        return []
    try:
        from mypyc.build import mypycify
    except ImportError as e:
        _warn(f"mypyc is not available ({e})")
        return []
    try:
        # the interpreter that builds is the one that runs the extension
        version = f"{sys.version_info.major}.{sys.version_info.minor}"
        return mypycify(
            ["--python-version", version, *COMPILED], opt_level="3", group_name="torque_observer"
        )
    except BaseException as e:  # mypyc reports type errors with SystemExit
        _warn(f"mypyc could not translate {COMPILED} ({type(e).__name__}: {e})")
        _remove_stale_extensions()  # else the last build's extensions run, older than the source
        return []


setup(
    ext_modules=ext_modules(),
    cmdclass={"build_ext": OptionalBuildExt, "build_py": BuildPyWithData},
)
