"""Vectorised bracketed root finding shared by the curve refinement and the safe ranges."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from graspcore._types import FloatArray


def illinois(
    f: Callable[[FloatArray], FloatArray],
    a: FloatArray,
    b: FloatArray,
    fa: FloatArray,
    fb: FloatArray,
    iterations: int = 40,
    xtol: float = 1e-15,
    ftol: float = 1e-14,
) -> FloatArray:
    """Illinois regula falsi on brackets ``[a, b]`` with ``fa * fb <= 0`` (all shape (m,)).

    ``f`` is evaluated on the whole array each iteration (converged entries stay put); an
    entry without a sign change returns the end with the smaller ``|f|``. Iterations are
    bounded.
    """
    a, b, fa, fb = a.copy(), b.copy(), fa.copy(), fb.copy()
    x = np.where(np.abs(fa) <= np.abs(fb), a, b)
    active = (fa != 0) & (fb != 0) & (np.sign(fa) != np.sign(fb))
    for _ in range(iterations):
        if not np.any(active):
            break
        denom = fb - fa
        c = np.where(denom != 0, b - fb * (b - a) / np.where(denom != 0, denom, 1.0), 0.5 * (a + b))
        c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
        c = np.where(active, c, x)
        fc = f(c)
        x = c
        keep_a = np.sign(fc) == np.sign(fb)
        # the end kept twice in a row is down-weighted (Illinois); otherwise the old b becomes a
        a = np.where(active, np.where(keep_a, a, b), a)
        fa = np.where(active, np.where(keep_a, 0.5 * fa, fb), fa)
        b = np.where(active, c, b)
        fb = np.where(active, fc, fb)
        active &= (np.abs(fc) > ftol) & (np.abs(b - a) > xtol)
    return x
