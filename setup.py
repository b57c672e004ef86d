"""Build of the compiled kernels (Cython); the rest of the configuration is in pyproject.toml.

``pip install -e .`` (or ``pip install .``) cythonizes and compiles them at install; the build
requirements (Cython, numpy) come from ``[build-system]``.
"""

import os

import numpy as np
from Cython.Build import cythonize
from setuptools import Extension, setup

_COMMON = {
    "include_dirs": [np.get_include()],
    "define_macros": [("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
    # -O3: the frame evaluation is inlined into every loop (as numba's LLVM -O3 did);
    # -fno-math-errno, -fno-trapping-math: sqrt without the errno side effect and divisions
    # that may be evaluated ahead of their branch (nothing reads errno or enables FP traps),
    # so that the grid rows vectorize; no -ffast-math: results stay IEEE (inf, nan included);
    # -march=native: the install builds for the machine it runs on, as numba compiled for it
    # (analysis 9.4 ms CPU at grid 256 against 11.4 ms for baseline x86-64); -ffp-contract=off
    # keeps FMA out, so results do not depend on the CPU. GRASPCORE_PORTABLE_BUILD=1 drops
    # -march=native (for wheels meant for other machines).
    "extra_compile_args": ["-O3", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off"]
    + ([] if os.environ.get("GRASPCORE_PORTABLE_BUILD") else ["-march=native"]),
}

extensions = [
    Extension("graspcore._kernels_c", ["graspcore/_kernels_c.pyx"], language="c++", **_COMMON),
    Extension("graspcore._morph_c", ["graspcore/_morph_c.pyx"], **_COMMON),
    Extension("graspcore._stability_c", ["graspcore/_stability_c.pyx"], **_COMMON),
    Extension("graspcore._three_c", ["graspcore/_three_c.pyx"], **_COMMON),  # three fingers: μ*
    Extension("graspcore._polygon_c", ["graspcore/_polygon_c.pyx"], language="c++", **_COMMON),
    Extension("graspcore._offset_c", ["graspcore/_offset_c.pyx"], **_COMMON),  # the disc offset's crossings, distances
    Extension("graspcore._smooth_c", ["graspcore/_smooth_c.pyx"], language="c++", **_COMMON),  # smooth fixed costs
    Extension("graspcore._nearest_c", ["graspcore/_nearest_c.pyx"], **_COMMON),  # Newton to the nearest point
    Extension("graspcore._fit_c", ["graspcore/_fit_c.pyx"], **_COMMON),  # B-spline fits of sampled points
    Extension("graspcore._quality_c", ["graspcore/_quality_c.pyx"], language="c++", **_COMMON),  # p_hold, ICR: S
]

setup(ext_modules=cythonize(extensions, compiler_directives={"language_level": "3"}))
