"""Compiled evaluation of the seed systems on a blend of two contours.

The blend's piece table is ``(1 - λ) pieces_A + λ pieces_B`` (the curve is linear in its
control points, so in its POLY coefficients), blended per evaluation and evaluated by the
kernels' one frame evaluation; the grasp formulas are those of the kernels (``_geometry.pxd``),
so the signs are the library's. ``ca``, ``cb`` are :attr:`graspcore.contour.Contour.pieces`
of two B-spline contours with the same count and degree. Points are rows ``(u1, u2, λ)``;
field ids are :class:`graspcore._kernels.FieldId`. The loops run without the GIL
(``_morph_c.pyx``).
"""

from __future__ import annotations

from graspcore import _morph_c as _c
from graspcore._kernels import FieldId
from graspcore._types import FloatArray


def system_values(ca: FloatArray, cb: FloatArray, fa: FieldId | int, fb: FieldId | int, pts: FloatArray) -> FloatArray:
    """The two fields of a seed system at points (m, 3), shape (m, 2)."""
    return _c.system_values(ca, cb, int(fa), int(fb), pts)


def system_jacobian(
    ca: FloatArray, cb: FloatArray, fa: FieldId | int, fb: FieldId | int, pts: FloatArray, hu: float, hl: float
) -> tuple[FloatArray, FloatArray]:
    """Fields (m, 2) and the central-difference Jacobian (m, 2, 3) in (u1, u2, λ) at points
    (steps ``hu`` in u, ``hl`` in λ)."""
    return _c.system_jacobian(ca, cb, int(fa), int(fb), pts, hu, hl)


def friction_values(ca: FloatArray, cb: FloatArray, pts: FloatArray) -> FloatArray:
    """S at points (m, 3) (+inf where infeasible), shape (m,)."""
    return _c.friction_values(ca, cb, pts)
