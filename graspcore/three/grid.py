"""The μ* map of the thumb-and-pair gripper over the C-space torus (MATH.md, "Three fingers").

Axis 0 is the thumb's arc length s1, axis 1 the pair's centre s2; the pair's fingers sit at
s2 - d/2 (finger A) and s2 + d/2 (finger B), arc lengths taken mod L. Node ``i`` is at
``s_i = i L / n`` on both axes, as in :mod:`graspcore.cspace`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore import _three_c
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError


def check_spacing(contour: Contour, spacing: float) -> float:
    """The pair's spacing d as a float, refused unless 0 ≤ d < L/2."""
    d = float(spacing)
    if not np.isfinite(d) or d < 0 or d >= 0.5 * contour.perimeter:
        half = 0.5 * contour.perimeter
        raise ContourError(f"the pair's spacing must be >= 0 and below half the perimeter ({half:.6g} m)")
    return d


def check_grid(n: int) -> int:
    """The grid's nodes per side as an int, refused unless 4 ≤ n ≤ 4096."""
    if not 4 <= int(n) <= 4096:
        raise ContourError("the grid must have between 4 and 4096 nodes per side")
    return int(n)


def thumb_pair_contacts(
    contour: Contour, s1: ArrayLike, s2: ArrayLike, spacing: float
) -> tuple[FloatArray, FloatArray]:
    """Contact points and tangents of thumb-and-pair grasps.

    Parameters
    ----------
    s1, s2 : (m,) the thumb's arc length and the pair's centre.
    spacing : the pair's spacing d (arc length).

    Returns
    -------
    points, tangents : (m, 3, 2), rows thumb, s2 - d/2, s2 + d/2.
    """
    d = check_spacing(contour, spacing)
    a = np.atleast_1d(np.asarray(s1, dtype=np.float64))
    b = np.atleast_1d(np.asarray(s2, dtype=np.float64))
    if a.shape != b.shape or not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ContourError("s1 and s2 must be finite arrays of one shape")
    s = np.stack([a, b - 0.5 * d, b + 0.5 * d], axis=-1).reshape(-1)
    fr = contour.frame(contour.u_of_s(s), with_s=False, with_dkappa=False)
    return fr.r.reshape(-1, 3, 2), fr.t.reshape(-1, 3, 2)


def mu_star_at(contour: Contour, s1: ArrayLike, s2: ArrayLike, spacing: float) -> FloatArray:
    """μ* (compiled) of thumb-and-pair grasps at (s1, s2), shape (m,); +inf where none closes."""
    p, t = thumb_pair_contacts(contour, s1, s2, spacing)
    return _three_c.mu_triples(np.ascontiguousarray(p), np.ascontiguousarray(t))


@dataclass(frozen=True, eq=False)
class ThreeMap:
    """μ* of the thumb and pair on an ``n × n`` arc-length grid.

    Attributes
    ----------
    perimeter : L.
    spacing : the pair's spacing d.
    s : (n,) node arc lengths (``s_i = i L / n``), thumb (axis 0) and pair centre (axis 1).
    mu_star : (n, n) μ*(s1_i, s2_j): 0 in frictionless equilibrium, +inf where no μ closes.
    """

    perimeter: float
    spacing: float
    s: FloatArray
    mu_star: FloatArray

    @property
    def n(self) -> int:
        return int(self.s.size)


def three_map(contour: Contour, spacing: float, n: int = 256) -> ThreeMap:
    """The μ* map (compiled, exact per cell; see :class:`ThreeMap`)."""
    d = check_spacing(contour, spacing)
    n = check_grid(n)
    L = contour.perimeter
    s = np.arange(int(n), dtype=np.float64) * np.float64(L / int(n))
    fr = contour.frame(contour.u_of_s(np.concatenate([s, s - 0.5 * d, s + 0.5 * d])), with_s=False, with_dkappa=False)
    r, t = fr.r.reshape(3, -1, 2), fr.t.reshape(3, -1, 2)
    mu = _three_c.mu_grid(*(np.ascontiguousarray(x) for x in (r[0], t[0], r[1], t[1], r[2], t[2])))
    mu.flags.writeable = False
    return ThreeMap(perimeter=L, spacing=d, s=s, mu_star=mu)
