"""Piece tables: the one representation of a contour that every kernel evaluates.

A contour is a closed, counter-clockwise chain of ``m`` pieces. Row ``i`` of the table covers
the global parameter ``u`` in ``[i/m, (i+1)/m)``, with local parameter ``t = u m - i`` in
``[0, 1)``. A row is 14 float64 columns:

- ``POLY`` (column 0 = 0): columns 1..6 are the power-basis coefficients ``a0 .. a5`` of
  ``x(t) = sum_j a_j t^j``, columns 7..12 those of ``y(t)``, column 13 is 0. A line is a
  degree-1 POLY, a uniform B-spline segment of degree <= 5 and a cubic Bézier are POLY exactly.
- ``ARC`` (column 0 = 1): centre ``(c_x, c_y)`` in columns 1, 2, radius ``r > 0`` in column 3,
  start angle ``theta0`` (rad) in column 4 and the signed sweep ``dtheta`` in column 5:
  ``r(t) = c + r (cos(theta0 + t dtheta), sin(theta0 + t dtheta))``; ``dtheta > 0`` is convex
  on a CCW contour, ``< 0`` concave. Columns 6..13 are 0.

Consecutive pieces join (C0); a joint where the tangent direction jumps is a corner. B-splines
of degree 6 and 7 need more coefficients than the 14 columns hold: their tables are wider,
``2 + 2 (k + 1)`` columns with ``x`` coefficients in columns ``1 .. k+1`` and ``y`` in
``k+2 .. 2k+2`` (the 14-column layout is the case ``k + 1 = 6``); ARC rows are the same in any
width. The kernels read the coefficient count from the table's width.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray, IntArray
from graspcore.errors import ContourError


class PieceKind(IntEnum):
    """Kind of a piece (column :data:`KIND` of a table row)."""

    POLY = 0
    ARC = 1


WIDTH = 14
"""Columns of a standard table row."""
KIND = 0
POLY_X = 1
"""First x coefficient (a0) of a POLY row; the standard row has 6 per coordinate."""
POLY_Y = 7
"""First y coefficient of a standard POLY row."""
POLY_TERMS = 6
ARC_CX, ARC_CY, ARC_R, ARC_THETA0, ARC_DTHETA = 1, 2, 3, 4, 5


def poly_terms(pieces: FloatArray) -> int:
    """Coefficients per coordinate of the POLY rows of a table of this width."""
    return (pieces.shape[1] - 2) // 2


def _used_terms(pieces: FloatArray) -> int:
    """Coefficients per coordinate up to the last one that is non-zero in some POLY row (>= 1)."""
    nc = poly_terms(pieces)
    poly = pieces[pieces[:, KIND] == PieceKind.POLY]
    if poly.size == 0:
        return 1
    used = np.any(poly[:, 1 : 1 + nc] != 0, axis=0) | np.any(poly[:, 1 + nc : 1 + 2 * nc] != 0, axis=0)
    nz = np.flatnonzero(used)
    return int(nz[-1]) + 1 if nz.size else 1


@lru_cache(maxsize=8)
def _piece_matrix(k: int) -> FloatArray:
    """Power-basis weights of a uniform B-spline segment (cached per degree, read-only).

    Returns ``M`` of shape ``(k + 1, k + 1)``: the weight of control point ``P_{j+m}`` on
    segment ``j`` at local parameter ``t`` is ``sum_e M[m, e] * t**e``.
    """
    m_out = np.zeros((k + 1, k + 1))
    for m in range(k + 1):
        p = k - m  # piece of the cardinal B-spline N_k on [p, p + 1]
        for i in range(p + 1):
            c = (-1) ** i * math.comb(k + 1, i) / math.factorial(k)
            shift = p - i  # (shift + t) ** k expanded in powers of t
            for e in range(k + 1):
                m_out[m, e] += c * math.comb(k, e) * shift ** (k - e)
    m_out.flags.writeable = False
    return m_out


def bspline_to_pieces(control_points: ArrayLike, degree: int) -> FloatArray:
    """The exact POLY table of a uniform periodic B-spline, one row per segment.

    Parameters
    ----------
    control_points : (n, 2) control points; segment ``j`` uses ``P_j .. P_{j+k}`` (mod n).
    degree : spline degree ``k`` (the table has ``max(14, 2 k + 4)`` columns).

    Returns
    -------
    (n, W) table, read-only.
    """
    pts = np.asarray(control_points, dtype=np.float64)
    n, k = pts.shape[0], int(degree)
    nc = max(POLY_TERMS, k + 1)
    mat = _piece_matrix(k)
    idx = (np.arange(n)[:, None] + np.arange(k + 1)[None, :]) % n
    c0 = np.einsum("me,jmd->jed", mat, pts[idx])  # (n, k+1, 2): segment, power, coordinate
    table = np.zeros((n, 2 + 2 * nc))
    table[:, 1 : 2 + k] = c0[:, :, 0]
    table[:, 1 + nc : 2 + nc + k] = c0[:, :, 1]
    table.flags.writeable = False
    return table


def line_piece(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """A POLY row (14,) for the segment from ``a`` to ``b``."""
    p, q = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    row = np.zeros(WIDTH)
    row[POLY_X], row[POLY_X + 1] = p[0], q[0] - p[0]
    row[POLY_Y], row[POLY_Y + 1] = p[1], q[1] - p[1]
    return row


def arc_piece(centre: ArrayLike, radius: float, theta0: float, dtheta: float) -> FloatArray:
    """An ARC row (14,); ``dtheta > 0`` turns counter-clockwise."""
    c = np.asarray(centre, dtype=np.float64)
    row = np.zeros(WIDTH)
    row[KIND] = PieceKind.ARC
    row[ARC_CX], row[ARC_CY], row[ARC_R], row[ARC_THETA0], row[ARC_DTHETA] = c[0], c[1], radius, theta0, dtheta
    return row


# ---------------------------------------------------------------------------- evaluation (numpy)
def _poly_coefficients(pieces: FloatArray, j: IntArray) -> tuple[FloatArray, FloatArray]:
    """x and y coefficients (m, nc) of rows ``j``."""
    nc = poly_terms(pieces)
    rows = pieces[j]
    return rows[:, 1 : 1 + nc], rows[:, 1 + nc : 1 + 2 * nc]


def locate(m: int, u: FloatArray) -> tuple[IntArray, FloatArray]:
    """Piece index and local parameter of global parameters ``u`` (taken mod 1) on ``m`` pieces."""
    x = (u - np.floor(u)) * m
    j = np.minimum(x.astype(np.intp), m - 1)
    return j, x - j


def evaluate(pieces: FloatArray, u: ArrayLike, order: int = 2) -> list[FloatArray]:
    """Point and u-derivatives up to ``order`` (at most 3) of a table, in numpy.

    The reference of the compiled frame evaluation (``_kernels``), and the evaluation behind
    :meth:`graspcore.contour.Contour.derivatives`.

    Parameters
    ----------
    pieces : (m, W) piece table.
    u : (k,) global parameters (taken mod 1).

    Returns
    -------
    list of ``order + 1`` arrays (k, 2): ``r, dr/du, d²r/du², ...``.
    """
    uu = np.atleast_1d(np.asarray(u, dtype=np.float64))
    m = pieces.shape[0]
    j, t = locate(m, uu)
    out = [np.empty((uu.size, 2)) for _ in range(order + 1)]
    kind = pieces[j, KIND]
    poly = np.flatnonzero(kind == PieceKind.POLY)
    if poly.size:
        rows = pieces[j[poly]]
        nc = poly_terms(pieces)
        top = _used_terms(pieces)
        coef = np.stack([rows[:, 1 : 1 + nc], rows[:, 1 + nc : 1 + 2 * nc]], axis=2)  # (k, nc, 2)
        tp = t[poly][:, None]
        # Horner with derivative accumulators: acc[d] = p^(d) / d!
        acc = [coef[:, top - 1].copy()] + [np.zeros((poly.size, 2)) for _ in range(order)]
        for e in range(top - 2, -1, -1):
            for d in range(order, 0, -1):
                acc[d] = acc[d] * tp + acc[d - 1]
            acc[0] = acc[0] * tp + coef[:, e]
        for d in range(order + 1):
            out[d][poly] = acc[d] * (math.factorial(d) * float(m) ** d)
    arc = np.flatnonzero(kind == PieceKind.ARC)
    if arc.size:
        rows = pieces[j[arc]]
        rad, dth = rows[:, ARC_R], rows[:, ARC_DTHETA]
        th = rows[:, ARC_THETA0] + t[arc] * dth
        cos, sin = np.cos(th), np.sin(th)
        w = dth * m  # dθ/du
        out[0][arc, 0] = rows[:, ARC_CX] + rad * cos
        out[0][arc, 1] = rows[:, ARC_CY] + rad * sin
        # d^d/du^d of (cos θ, sin θ) = w^d (cos, sin) rotated by d quarter turns
        for d in range(1, order + 1):
            scale = rad * w**d
            cd, sd = [(cos, sin), (-sin, cos), (-cos, -sin), (sin, -cos)][d % 4]
            out[d][arc, 0] = scale * cd
            out[d][arc, 1] = scale * sd
    return out


def _end_tangents(pieces: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tangents (m, 2) at the start (t = 0) and end (t = 1) of every piece."""
    m = pieces.shape[0]
    start = evaluate(pieces, np.arange(m) / m, order=1)[1]
    # the end of piece i in its own parametrisation (u = (i + 1) / m would land on piece i + 1)
    end = np.empty((m, 2))
    poly = pieces[:, KIND] == PieceKind.POLY
    nc = poly_terms(pieces)
    powers = np.arange(nc)
    end[:, 0] = pieces[:, 1 : 1 + nc] @ powers
    end[:, 1] = pieces[:, 1 + nc : 1 + 2 * nc] @ powers
    arc = ~poly
    if np.any(arc):
        th = pieces[arc, ARC_THETA0] + pieces[arc, ARC_DTHETA]
        g = pieces[arc, ARC_R] * pieces[arc, ARC_DTHETA]
        end[arc, 0] = -g * np.sin(th)
        end[arc, 1] = g * np.cos(th)
    with np.errstate(invalid="ignore", divide="ignore"):
        start = start / np.hypot(start[:, 0], start[:, 1])[:, None]
        end = end / np.hypot(end[:, 0], end[:, 1])[:, None]
    return start, end


def end_points(pieces: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Start and end points (m, 2) of every piece (t = 0 and t = 1)."""
    m = pieces.shape[0]
    start = evaluate(pieces, np.arange(m) / m, order=0)[0]
    end = np.empty((m, 2))
    nc = poly_terms(pieces)
    poly = pieces[:, KIND] == PieceKind.POLY
    end[:, 0] = pieces[:, 1 : 1 + nc].sum(axis=1)
    end[:, 1] = pieces[:, 1 + nc : 1 + 2 * nc].sum(axis=1)
    arc = ~poly
    if np.any(arc):
        th = pieces[arc, ARC_THETA0] + pieces[arc, ARC_DTHETA]
        end[arc, 0] = pieces[arc, ARC_CX] + pieces[arc, ARC_R] * np.cos(th)
        end[arc, 1] = pieces[arc, ARC_CY] + pieces[arc, ARC_R] * np.sin(th)
    return start, end


def signed_area(pieces: FloatArray) -> float:
    """Enclosed signed area, exact (positive counter-clockwise): ``1/2 ∮ x dy - y dx``."""
    total = 0.0
    nc = poly_terms(pieces)
    poly = pieces[pieces[:, KIND] == PieceKind.POLY]
    if poly.size:
        cx, cy = poly[:, 1 : 1 + nc], poly[:, 1 + nc : 1 + 2 * nc]
        e = np.arange(nc)
        dx, dy = cx * e, cy * e  # coefficient of t^(e-1) in the derivative
        # ∫0^1 t^a t^(b-1) dt = 1 / (a + b) for b >= 1
        inv = np.where(e[None, :] > 0, 1.0 / (e[:, None] + e[None, :] + (e[None, :] == 0)), 0.0)
        total += float(np.einsum("ja,jb,ab->", cx, dy, inv) - np.einsum("ja,jb,ab->", cy, dx, inv))
    arc = pieces[pieces[:, KIND] == PieceKind.ARC]
    if arc.size:
        cx, cy, r, th0, dth = (arc[:, c] for c in (ARC_CX, ARC_CY, ARC_R, ARC_THETA0, ARC_DTHETA))
        th1 = th0 + dth
        # x dy - y dx = (r² + r cx cos θ + r cy sin θ) dθ on c + r (cos θ, sin θ)
        total += float(np.sum(r * (r * dth + cx * (np.sin(th1) - np.sin(th0)) + cy * (np.cos(th0) - np.cos(th1)))))
    return 0.5 * total


@lru_cache(maxsize=4)
def gauss_legendre(points: int) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights on [-1, 1] (cached: numpy recomputes them by eigenvalues each call)."""
    x, w = np.polynomial.legendre.leggauss(points)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


_GL_POINTS, _GL_SUB = 24, 16  # piece_lengths' rule: 24-point Gauss-Legendre on 16 sub-intervals


@lru_cache(maxsize=1)
def _length_nodes() -> FloatArray:
    """The local parameters (16 x 24,) of :func:`piece_lengths`' quadrature nodes on a piece."""
    x, _ = gauss_legendre(_GL_POINTS)
    t = ((np.arange(_GL_SUB)[:, None] + 0.5 * (x[None, :] + 1.0)) / _GL_SUB).ravel()
    t.flags.writeable = False
    return t


def piece_lengths(pieces: FloatArray) -> FloatArray:
    """Arc length of every piece (m,): exact for ARC and degree-1 POLY rows, 24-point
    Gauss-Legendre on 16 sub-intervals otherwise (for validation, not for the arc table).

    The POLY rows' speeds are :func:`evaluate`'s at the nodes, the same floats: the node's
    global parameter ``u = (i + t) / m`` is located back to ``(j, t')`` as :func:`locate` does
    (``t'`` is not always ``t`` to the last bit), and the derivative is its Horner scheme run
    on the piece's own coefficients for all its nodes at once, instead of on one gathered row
    per node (the gather, 384 rows a piece, was most of the cost). A node that :func:`locate`
    puts on another piece (none does: the nodes are 1.5e-4 inside each piece) takes the
    row-per-node evaluation. A read-only table's lengths are kept (:func:`_kept_lengths`): the
    analysis asks for them three times (validation, the tracing grid, the critical band).
    """
    tab = np.asarray(pieces)
    if not tab.flags.writeable:
        return _kept_lengths(tab)
    return _piece_lengths(tab)


_KEPT: OrderedDict[bytes, FloatArray] = OrderedDict()
_KEPT_LOCK = threading.Lock()
_KEPT_SIZE = 8


def _kept_lengths(tab: FloatArray) -> FloatArray:
    """:func:`_piece_lengths` of a read-only table, kept for the last few tables by content
    (every column but the last, which the rows do not use and which carries a contour's contact
    radius: the validated table and the contour's own are two arrays of the same rows)."""
    key = np.ascontiguousarray(tab[:, :-1]).tobytes() + tab.shape[1].to_bytes(2, "little")
    with _KEPT_LOCK:
        hit = _KEPT.get(key)
        if hit is not None:
            _KEPT.move_to_end(key)
            return hit.copy()
    out = _piece_lengths(tab)
    out.flags.writeable = False
    with _KEPT_LOCK:
        _KEPT[key] = out
        while len(_KEPT) > _KEPT_SIZE:
            _KEPT.popitem(last=False)
    return out.copy()


def _piece_lengths(
    tab: FloatArray, speeds: Callable[[FloatArray, IntArray, FloatArray], FloatArray] | None = None
) -> FloatArray:
    """:func:`piece_lengths`, computed; ``speeds`` the POLY rows' speeds at the nodes
    (:func:`_poly_speeds` unless given)."""
    m = tab.shape[0]
    out = np.empty(m)
    nc = poly_terms(tab)
    arc = tab[:, KIND] == PieceKind.ARC
    out[arc] = tab[arc, ARC_R] * np.abs(tab[arc, ARC_DTHETA])
    poly = np.flatnonzero(~arc)
    if poly.size:
        _, w = gauss_legendre(_GL_POINTS)
        sp = (speeds or _poly_speeds)(tab, poly, _length_nodes()).reshape(poly.size, _GL_SUB, _GL_POINTS)
        out[poly] = np.einsum("psg,g->p", sp, w) * 0.5 / _GL_SUB
        rows = tab[poly]
        linear = np.all(rows[:, 3 : 1 + nc] == 0, axis=1) & np.all(rows[:, 3 + nc : 1 + 2 * nc] == 0, axis=1)
        lin = poly[linear]
        out[lin] = np.hypot(tab[lin, 2], tab[lin, 2 + nc])
    return out


def _poly_speeds(tab: FloatArray, poly: IntArray, t: FloatArray) -> FloatArray:
    """``|dr/du| / m`` (P, T) of the POLY rows ``poly`` at local parameters ``t`` (T,): the
    floats of :func:`_row_speeds`, each piece's Horner scheme run for all its nodes at once."""
    m = tab.shape[0]
    u = (poly[:, None] + t[None, :]) / m
    j, tl = locate(m, u)
    if np.any(j != poly[:, None]):  # a node located on another piece: the reference evaluation
        return _row_speeds(tab, poly, t)
    nc = poly_terms(tab)
    top = _used_terms(tab)
    rows = tab[poly]
    # evaluate's Horner with a derivative accumulator, per coordinate, broadcast over the nodes
    dxy = []
    for c0 in (1, 1 + nc):
        coef = rows[:, c0 : c0 + nc]
        acc0 = np.repeat(coef[:, top - 1 : top], t.size, axis=1)
        acc1 = np.zeros(u.shape)
        for e in range(top - 2, -1, -1):
            acc1 = acc1 * tl + acc0
            acc0 = acc0 * tl + coef[:, e : e + 1]
        dxy.append(acc1 * (1 * float(m) ** 1) / m)
    return np.hypot(dxy[0], dxy[1])


def _row_speeds(tab: FloatArray, poly: IntArray, t: FloatArray) -> FloatArray:
    """:func:`_poly_speeds` by :func:`evaluate`, a gathered row per node (the reference)."""
    m = tab.shape[0]
    u = (poly[:, None] + t[None, :]) / m
    d = evaluate(tab, u.ravel(), order=1)[1] / m
    return np.hypot(d[:, 0], d[:, 1]).reshape(u.shape)


def _piece_lengths_reference(pieces: FloatArray) -> FloatArray:
    """The row-per-node :func:`piece_lengths` (the computation before it was broadcast; the
    reference of the tests)."""
    return _piece_lengths(np.asarray(pieces), _row_speeds)


# ---------------------------------------------------------------------------- validation
def check_pieces(pieces: ArrayLike) -> FloatArray:
    """Validate a piece table and return it as a read-only float64 array.

    Checks: shape (m, W) with m >= 1 and W = 14 (or the wider B-spline layout), finite
    values, known kinds, ARC radius > 0 and sweep != 0, no zero-length piece, and
    consecutive pieces joined (C0) within ``1e-9`` of the contour's size, the last to the
    first. Raises :class:`ContourError` with a one-line reason.
    """
    try:
        tab = np.array(pieces, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ContourError("a piece table must be an (m, 14) array of numbers") from exc
    if tab.ndim != 2 or tab.shape[0] < 1 or tab.shape[1] < WIDTH or tab.shape[1] % 2:
        raise ContourError(f"a piece table must be an (m, 14) array, got shape {tab.shape}")
    if not np.all(np.isfinite(tab)):
        bad = int(np.argwhere(~np.isfinite(tab))[0, 0])
        raise ContourError(f"piece {bad} holds a value that is not a finite number (NaN or infinity)")
    kinds = tab[:, KIND]
    known = (kinds == PieceKind.POLY) | (kinds == PieceKind.ARC)
    if not np.all(known):
        bad = int(np.argmin(known))
        raise ContourError(f"piece {bad} has an unknown kind {kinds[bad]:g} (0 = polynomial, 1 = arc)")
    arc = kinds == PieceKind.ARC
    if np.any(arc & ~(tab[:, ARC_R] > 0)):
        bad = int(np.argmax(arc & ~(tab[:, ARC_R] > 0)))
        raise ContourError(f"arc piece {bad} has radius {tab[bad, ARC_R]:g}: it must be > 0")
    start, end = end_points(tab)
    pts = np.vstack([start, end])
    span = pts.max(axis=0) - pts.min(axis=0)
    size = float(np.hypot(span[0], span[1]))
    if arc.any():
        size = max(size, float(np.max(tab[arc, ARC_R])))
    if not 1e-9 < size < 1e9:
        raise ContourError(f"contour size {size:.3g} m is outside the supported range 1e-9 .. 1e9 m")
    tab.flags.writeable = False  # read-only from here: its lengths are kept for the contour's analysis
    lengths = piece_lengths(tab)
    if np.any(lengths <= 1e-12 * size):
        bad = int(np.argmax(lengths <= 1e-12 * size))
        raise ContourError(f"piece {bad} has zero length")
    gap = np.hypot(*(np.roll(start, -1, axis=0) - end).T)
    if np.any(gap > 1e-9 * size):
        bad = int(np.argmax(gap > 1e-9 * size))
        raise ContourError(
            f"pieces {bad} and {(bad + 1) % tab.shape[0]} do not join: a gap of {gap[bad]:.3g} m "
            "(the contour must be closed)"
        )
    return tab


def reversed_pieces(pieces: FloatArray) -> FloatArray:
    """The same curve traversed the other way: rows in reverse order, each with ``t -> 1 - t``."""
    tab = np.array(pieces[::-1], dtype=np.float64)
    nc = poly_terms(tab)
    poly = tab[:, KIND] == PieceKind.POLY
    if np.any(poly):
        # p(1 - t) = sum_j a_j (1 - t)^j: coefficient of t^e is sum_j a_j C(j, e) (-1)^e
        e = np.arange(nc)
        mat = np.array([[math.comb(j, q) * (-1) ** q for q in e] for j in e], dtype=np.float64)
        for lo in (1, 1 + nc):
            tab[poly, lo : lo + nc] = tab[poly, lo : lo + nc] @ mat
    arc = ~poly
    tab[arc, ARC_THETA0] += tab[arc, ARC_DTHETA]
    tab[arc, ARC_DTHETA] *= -1.0
    tab.flags.writeable = False
    return tab


def transformed_pieces(pieces: FloatArray, rotation: float, translation: ArrayLike, scale: float) -> FloatArray:
    """The table of ``x -> scale R(rotation) x + translation`` applied to the curve (scale > 0)."""
    tab = np.array(pieces, dtype=np.float64)
    c, s = math.cos(rotation), math.sin(rotation)
    tx, ty = np.asarray(translation, dtype=np.float64)
    nc = poly_terms(tab)
    poly = tab[:, KIND] == PieceKind.POLY
    x, y = tab[poly, 1 : 1 + nc].copy(), tab[poly, 1 + nc : 1 + 2 * nc].copy()
    tab[poly, 1 : 1 + nc] = scale * (c * x - s * y)
    tab[poly, 1 + nc : 1 + 2 * nc] = scale * (s * x + c * y)
    tab[poly, 1] += tx
    tab[poly, 1 + nc] += ty
    arc = ~poly
    cx, cy = tab[arc, ARC_CX].copy(), tab[arc, ARC_CY].copy()
    tab[arc, ARC_CX] = scale * (c * cx - s * cy) + tx
    tab[arc, ARC_CY] = scale * (s * cx + c * cy) + ty
    tab[arc, ARC_R] *= scale
    tab[arc, ARC_THETA0] += rotation
    tab.flags.writeable = False
    return tab


# ---------------------------------------------------------------------------- corners
@dataclass(frozen=True)
class Corners:
    """Joints of a piece table where the tangent direction jumps.

    Attributes
    ----------
    index : (c,) piece whose start is the corner (the joint at ``u = index / m``).
    u : (c,) global parameter of the corner.
    point : (c, 2) corner points.
    angle : (c,) turning angle from the incoming to the outgoing tangent, in (-π, π]:
        positive at a convex corner of a CCW contour, negative at a concave one.
    normals : (c, 2, 2) the outward normals ``(t_y, -t_x)`` of the incoming edge ([:, 0]) and
        of the outgoing edge ([:, 1]) at the corner: the edges of its normal cone.
    """

    index: IntArray
    u: FloatArray
    point: FloatArray
    angle: FloatArray
    normals: FloatArray

    def __len__(self) -> int:
        return int(self.index.size)


def corners(pieces: FloatArray, tol: float = 1e-9) -> Corners:
    """The joints where the tangent turns by more than ``tol`` radians (see :class:`Corners`)."""
    tab = np.asarray(pieces, dtype=np.float64)
    m = tab.shape[0]
    t_start, t_end = _end_tangents(tab)
    t_in = np.roll(t_end, 1, axis=0)  # the tangent arriving at the start of piece i
    cross = t_in[:, 0] * t_start[:, 1] - t_in[:, 1] * t_start[:, 0]
    dot = np.einsum("ij,ij->i", t_in, t_start)
    angle = np.arctan2(cross, dot)
    idx = np.flatnonzero(np.abs(angle) > tol)
    start, _ = end_points(tab)
    n_in = np.stack([t_in[idx, 1], -t_in[idx, 0]], axis=1)
    n_out = np.stack([t_start[idx, 1], -t_start[idx, 0]], axis=1)
    return Corners(
        index=idx.astype(np.intp),
        u=idx / m,
        point=start[idx],
        angle=angle[idx],
        normals=np.stack([n_in, n_out], axis=1),
    )
