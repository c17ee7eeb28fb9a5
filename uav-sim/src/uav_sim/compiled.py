"""The simulator's compiled hot path: which modules setup.py compiles with Cython, whether the loaded ones are
compiled and current, running them interpreted instead, and a digest of a copter's whole state to compare both.

Each compiled module is plain Python: its .py is the one source, run interpreted where no build exists, and the
.pxd beside it only types its state and locals for the compiled build. The compiled step does the same IEEE
operations in the same order and calls the same mathematics: the C library's sqrt, sin, cos, atan, atan2 and asin,
and its M_PI (``from cython.cimports.libc.math import ...``, which is CPython's ``math`` module when interpreted,
whose functions call those same ones and whose ``pi`` is that same double) and ``math.hypot`` itself (CPython's own algorithm, not the C library's). Both give
the same floats, bit for bit: uav-sim/tests/test_compiled_step.py flies every mode both ways.
"""
from __future__ import annotations

import importlib.machinery
import sys
import types
from pathlib import Path

COMPILED = ("uav_sim.maths", "uav_sim.world", "uav_sim.vehicles.base", "uav_sim.vehicles.copter.physics",
            "uav_sim.vehicles.copter.control", "uav_sim.vehicles.copter.vehicle")
SOURCE_ROOT = Path(__file__).resolve().parent.parent
"""The directory that holds the uav_sim package (src/)."""


def source_of(module: str) -> Path:
    return SOURCE_ROOT / (module.replace(".", "/") + ".py")


def not_current() -> list[str]:
    """The compiled modules whose loaded version is not a build of their current .py and .pxd: interpreted (not
    built) or built before the last change of a source. ``./build.sh build`` rebuilds them."""
    stale = []
    for name in COMPILED:
        module = sys.modules.get(name) or importlib.import_module(name)
        loader = getattr(module.__spec__, "loader", None)
        if not isinstance(loader, importlib.machinery.ExtensionFileLoader):
            stale.append(f"{name} (interpreted)")
            continue
        built = Path(module.__file__).stat().st_mtime
        source = source_of(name)
        if any(p.exists() and p.stat().st_mtime > built for p in (source, source.with_suffix(".pxd"))):
            stale.append(f"{name} (built before its source changed)")
    return stale


def run_interpreted() -> None:
    """From now on, load the uav_sim modules from their .py even where a compiled build sits beside them. Call it
    before the first import of uav_sim's compiled modules (a process of its own: the comparison's reference)."""
    loaded = [name for name in COMPILED if name in sys.modules]
    if loaded:
        raise RuntimeError(f"already imported: {', '.join(loaded)}")
    root = str(SOURCE_ROOT)
    source_only = importlib.machinery.FileFinder.path_hook(
        (importlib.machinery.SourceFileLoader, importlib.machinery.SOURCE_SUFFIXES))

    def hook(path: str):
        if not path.startswith(root):
            raise ImportError(path)  # the other path hooks serve every other directory
        return source_only(path)

    sys.path_hooks.insert(0, hook)
    sys.path_importer_cache.clear()


DERIVED = {"_euler"}
"""Attributes computed from others (caches): left out of the digest."""


def fields(obj) -> dict:
    """An object's state: its instance dict and (compiled classes) its C fields, the attribute descriptors of its
    class and of the classes it derives from. Cython makes a property a descriptor too, with its docstring:
    every property of a compiled class has one, and a descriptor that has none is a field."""
    typed = {k: getattr(obj, k) for cls in type(obj).__mro__ for k, d in vars(cls).items()
             if isinstance(d, (types.MemberDescriptorType, types.GetSetDescriptorType)) and not k.startswith("__")
             and d.__doc__ is None}
    return {**typed, **getattr(obj, "__dict__", {})}


def state(vehicle) -> bytes:
    """The copter's whole state (its loop's, the airframe's, the controllers', the battery's and the wind's), as
    the repr of every scalar, string, tuple and list attribute: equal bytes mean equal floats, bit for bit."""
    parts = []
    for obj in (vehicle, vehicle.air, vehicle.att, vehicle.pos, vehicle.battery, vehicle.wind,
                vehicle.att.roll_pid, vehicle.att.pitch_pid, vehicle.att.yaw_pid):
        parts += [(k, v) for k, v in sorted(fields(obj).items())
                  if k not in DERIVED and (v is None or isinstance(v, (int, float, str, bool, tuple, list)))]
    return repr(parts).encode()
