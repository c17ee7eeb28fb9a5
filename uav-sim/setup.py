"""Compiles the simulator's hot path with Cython (the modules of uav_sim.compiled.COMPILED: the copter's loop,
physics and controllers, the vehicles' common base, the world's wind and battery, the maths). Each module stays plain Python, its .py the one
source; the .pxd beside it types its state and locals, so that the compiled step does the same IEEE operations in
the same order as the interpreted one: the same floats, bit for bit (uav-sim/tests/test_compiled_step.py)."""
import sys

from Cython.Build import cythonize
from setuptools import Extension, setup

sys.path.insert(0, "src")
from uav_sim.compiled import COMPILED  # noqa: E402  (the list the tests check, from the sources being built)

# No contraction of a * b + c into one fused multiply-add (GCC's default where the CPU has one, e.g. arm64):
# CPython rounds the product and the sum separately. The libm functions that the modules cimport are called as
# CPython's math module calls them, one call each: not merged (sin and cos of one angle into sincos) nor folded.
FLOAT_FLAGS = ["-ffp-contract=off", "-fno-fast-math", "-fno-builtin-sin", "-fno-builtin-cos", "-fno-builtin-atan",
               "-fno-builtin-atan2", "-fno-builtin-asin"]
DIRECTIVES = {
    "language_level": 3,
    "annotation_typing": False,  # the .pxd files type what is compiled; the hints in the .py stay hints
    "cpow": True,  # double ** double is C's pow, as CPython's float ** float (not complex)
}

setup(ext_modules=cythonize(
    [Extension(name, ["src/" + name.replace(".", "/") + ".py"], extra_compile_args=FLOAT_FLAGS) for name in COMPILED],
    compiler_directives=DIRECTIVES, quiet=True))
