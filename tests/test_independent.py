"""Independent high-precision cross-check of the seeds returned by ``graspcore.analysis.analyze``.

Nothing of graspcore's evaluation or solver code is used for the reference: graspcore only
builds the :class:`Contour` (so that both sides share the CCW control polygon and hence the
parametrisation) and produces the seeds under test. Everything else is re-derived here from
``docs/MATH.md``:

* the uniform periodic B-spline (segment ``j`` uses ``P_j .. P_{j+k}``, ``u = j/n`` at its
  start), evaluated from the control polygon by the Cox–de Boor recursion on integer knots,
  ``r(u) = sum_i P_(i mod n) N_k(n u + k - i)``, in float64 (numpy, for grids) and in mpmath;
* tangent ``t``, outward normal ``n = (t_y, -t_x)``, curvature (> 0 convex), the angles
  ``β1`` (CCW from -n1 to d), ``β2`` (CCW from -n2 to -d), ``α1 = β1``, ``α2 = -β2`` and
  ``S = max(|tan α1|, |tan α2|)``;
* ``J = ∂(α1, α2)/∂(s1, s2)`` by numerical differentiation of the angle functions
  (``mpmath.diff``, ``ds = |r'(u)| du``), not by the closed form of MATH.md (which is only used
  as a self-check of the reference);
* the spring Hessian of ``P = |r1 - r2|²/2`` in arc length, again by ``mpmath.diff``.

Roots are bracketed on a float64 grid over the whole torus (sign changes, plus cells where a
zero set may pass without a sign change on the corners), narrowed by a quadtree near
candidates so that close root pairs get starts of their own, polished by a vectorised float64
Newton, deduplicated as unordered pairs and finally refined with ``mpmath.findroot`` at 30
digits. A reference that does not depend on the grid was checked by hand: 256 nodes and 6
quadtree levels give the same roots as 640 nodes and 8 levels on every test contour.

Compared: every reference type 1 seed with a graspcore seed and back (points, S, det J,
dynamic class); every reference type 2s/2a point with the fingers at least ``BAND`` of the
perimeter apart and S within graspcore's reporting cap with a graspcore point of that type
(points, S, det J = 0), and every graspcore type 2 point away from the reference's own
cut-offs with a reference point.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any, TypeAlias

import mpmath
import numpy as np
import pytest

import graspcore.seeds
from graspcore.analysis import analyze
from graspcore.contour import Contour

# mpmath.matrix is a class built per context at run time (mpmath has no type information), so
# the reference's 2 x 2 mpmath matrices are typed like its other mpmath values
MpMatrix: TypeAlias = Any

DPS = 30
GRID_ANALYZE = 128  # grid handed to graspcore
GRID_REF = 256  # nodes per side of the reference sign-change grid (uniform in u)
REFINE_LEVELS = 6  # quadtree levels below the grid near candidate roots (cells down to 6e-5 in u)
BAND = 0.02  # reference type 2 points with fingers closer than this fraction of L need no match
REF_BAND = 0.01  # the reference itself looks for type 2 points down to this finger gap
S_MAX = 50.0  # the reference looks for type 2 points up to this S
# graspcore reports type 2 points only up to its own cap (a setting, not evaluation code)
GC_S_MAX = min(S_MAX, float(getattr(graspcore.seeds, "S_MAX", S_MAX)))
POS_TOL = 1e-6  # × size
S_TOL = 1e-6
DETJ_RTOL = 1e-5
TYPE1_S_MAX = 1e-9

# ----------------------------------------------------------------------------- test contours


def _smooth_noise(rng: np.random.Generator, theta: np.ndarray, harmonics: int = 4) -> np.ndarray:
    """Random Fourier series in θ with decaying amplitudes, scaled to max |noise| = 1."""
    fine = np.linspace(0.0, 2.0 * np.pi, 2048, endpoint=False)
    a = rng.normal(size=harmonics) / np.arange(1, harmonics + 1)
    b = rng.normal(size=harmonics) / np.arange(1, harmonics + 1)

    def series(x: np.ndarray) -> np.ndarray:
        m = np.arange(1, harmonics + 1)[:, None]
        return a @ np.cos(m * x[None, :]) + b @ np.sin(m * x[None, :])

    return series(theta) / np.max(np.abs(series(fine)))


def _star(radii: np.ndarray) -> np.ndarray:
    theta = 2.0 * np.pi * np.arange(radii.size) / radii.size
    return np.column_stack([radii * np.cos(theta), radii * np.sin(theta)])


def _test_polygons() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20240611)
    polys: dict[str, np.ndarray] = {}
    for i in range(4):
        n = int(rng.integers(10, 25))
        theta = 2.0 * np.pi * np.arange(n) / n
        polys[f"random{i}_n{n}"] = _star(0.05 * (1.0 + 0.25 * _smooth_noise(rng, theta)))
    # kidney: a deep dent on one side gives a non-convex contour (two inflections); the
    # dent is off the axes of the cos 2θ term and a sin 3θ term is added, so that the shape has
    # no exact mirror symmetry (MATH.md: the 2s sets of mirror-symmetric shapes are degenerate)
    n = 20
    theta = 2.0 * np.pi * np.arange(n) / n
    dent = 0.45 * np.exp(-((((theta - 1.7 + np.pi) % (2 * np.pi) - np.pi) / 0.45) ** 2))
    polys["kidney_n20"] = _star(0.05 * (1.0 + 0.15 * np.cos(2 * theta) + 0.03 * np.sin(3 * theta + 0.9) - dent))
    # strong 2-fold symmetry (peanut-like, mirror and rotational, four inflections) broken slightly
    n = 16
    theta = 2.0 * np.pi * np.arange(n) / n
    polys["near_2fold_n16"] = _star(
        0.05 * (1.0 + 0.3 * np.cos(2 * theta) + 0.02 * np.cos(3 * theta + 0.7) + 0.012 * np.sin(theta + 0.3))
    )
    return polys


POLYGONS = _test_polygons()

# ----------------------------------------------------------------------------- reference geometry


def _basis_triangle(t: Any, k: int) -> list[list[Any]]:
    """Cox–de Boor on integer knots: ``tri[d][m] = N_d(d + t - m)`` for m = 0..d, t in [0, 1).

    These are the d + 1 cardinal B-splines of degree d that are non-zero on the unit interval
    where the local parameter is t. Uses only arithmetic, so it runs on numpy arrays and on
    mpmath scalars alike. Recursion: N_d(y) = (y N_(d-1)(y) + (d + 1 - y) N_(d-1)(y - 1)) / d.
    """
    zero = t * 0
    tri = [[zero + 1]]
    for d in range(1, k + 1):
        prev = tri[-1]
        row = []
        for m in range(d + 1):
            y = d + t - m
            left = prev[m - 1] if m >= 1 else zero  # N_(d-1)(y) = prev[m - 1]
            right = prev[m] if m <= d - 1 else zero  # N_(d-1)(y - 1) = prev[m]
            row.append((y * left + (d + 1 - y) * right) / d)
        tri.append(row)
    return tri


def _derivative_weights(t: Any, k: int, order: int, n: int) -> list[list[Any]]:
    """``w[o][m]``: weight of P_(j+m) in d^o r / du^o on segment j at local parameter t.

    d^o/du^o N_k(n u + k - i) = n^o sum_q (-1)^q C(o, q) N_(k-o)(n u + k - i - q).
    """
    tri = _basis_triangle(t, k)
    zero = t * 0
    out = []
    for o in range(order + 1):
        low = tri[k - o]
        row = []
        for m in range(k + 1):
            w = zero
            for q in range(o + 1):
                idx = m + q - o  # N_(k-o)(k + t - m - q) = tri[k - o][m + q - o]
                if 0 <= idx <= k - o:
                    w = w + (-1) ** q * math.comb(o, q) * low[idx]
            row.append(w * n**o)
        out.append(row)
    return out


def _pair_angles(
    x1: Any, y1: Any, tx1: Any, ty1: Any, x2: Any, y2: Any, tx2: Any, ty2: Any, sqrt: Callable[[Any], Any]
) -> tuple[Any, Any, Any, Any, Any, Any, Any]:
    """cos β1, sin β1, cos β2, sin β2, l, d·t1, d·t2 straight from the MATH.md definitions.

    Works on numpy arrays (``sqrt = np.sqrt``) and on mpmath scalars (``sqrt = mpmath.sqrt``).
    """
    dx, dy = x2 - x1, y2 - y1
    ell = sqrt(dx * dx + dy * dy)
    dx, dy = dx / ell, dy / ell
    n1x, n1y = ty1, -tx1  # outward normals n = (t_y, -t_x)
    n2x, n2y = ty2, -tx2
    # β1: CCW angle from a = -n1 to b = d: cos = a·b, sin = a × b
    cb1 = (-n1x) * dx + (-n1y) * dy
    sb1 = (-n1x) * dy - (-n1y) * dx
    # β2: CCW angle from a = -n2 to b = -d
    cb2 = (-n2x) * (-dx) + (-n2y) * (-dy)
    sb2 = (-n2x) * (-dy) - (-n2y) * (-dx)
    return cb1, sb1, cb2, sb2, ell, dx * tx1 + dy * ty1, dx * tx2 + dy * ty2


def _angle_diff_np(cp: np.ndarray, sp: np.ndarray, cm: np.ndarray, sm: np.ndarray) -> np.ndarray:
    """Angle (p) - angle (m), without branch cuts."""
    return np.arctan2(sp * cm - cp * sm, cp * cm + sp * sm)


class Reference:
    """Own evaluation of a contour's spline (float64 + mpmath) and of grasp quantities."""

    def __init__(self, control_points: np.ndarray, degree: int) -> None:
        self.P = np.array(control_points, dtype=np.float64)
        self.k = int(degree)
        self.n = self.P.shape[0]
        # float -> mpf is exact, so both evaluations use the very same control polygon
        self.Pmp = [(mpmath.mpf(float(x)), mpmath.mpf(float(y))) for x, y in self.P]
        self._mp_cache: dict[tuple[Any, int], tuple[Any, Any, Any, Any, Any]] = {}
        dense = np.arange(64 * self.n) / (64 * self.n)
        pts = self.derivs_np(dense, 0)[0]
        self.size = float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))
        self._build_arc_table()

    # ------------------------------------------------------------------ float64 spline
    def derivs_np(self, u: np.ndarray, order: int) -> list[np.ndarray]:
        """r and its u-derivatives up to ``order`` at ``u`` (m,), each (m, 2)."""
        x = np.mod(np.asarray(u, dtype=np.float64), 1.0) * self.n
        j = np.minimum(np.floor(x).astype(np.intp), self.n - 1)
        weights = _derivative_weights(x - j, self.k, order, self.n)
        windows = [self.P[(j + m) % self.n] for m in range(self.k + 1)]
        return [
            np.asarray(sum(w[:, None] * p for w, p in zip(row, windows, strict=True)), dtype=np.float64)
            for row in weights
        ]

    def frame_np(self, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """x, y, t_x, t_y, speed, κ at ``u``."""
        r, r1, r2 = self.derivs_np(u, 2)
        sp = np.hypot(r1[:, 0], r1[:, 1])
        kappa = (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / sp**3
        return r[:, 0], r[:, 1], r1[:, 0] / sp, r1[:, 1] / sp, sp, kappa

    def _build_arc_table(self) -> None:
        self._gl = np.polynomial.legendre.leggauss(20)
        self._q = 8 * self.n
        lengths = self._gl_length(np.arange(self._q) / self._q, np.full(self._q, 1.0 / self._q))
        self.cum = np.concatenate([[0.0], np.cumsum(lengths)])
        self.perimeter = float(self.cum[-1])

    def _gl_length(self, start: np.ndarray, width: np.ndarray) -> np.ndarray:
        nodes, weights = self._gl
        uu = start[:, None] + 0.5 * width[:, None] * (nodes[None, :] + 1.0)
        r1 = self.derivs_np(uu.ravel(), 1)[1]
        sp = np.hypot(r1[:, 0], r1[:, 1]).reshape(uu.shape)
        return 0.5 * width * (sp @ weights)

    def s_np(self, u: np.ndarray) -> np.ndarray:
        """Arc length from u = 0 (Gauss–Legendre), u taken mod 1."""
        uu = np.mod(np.asarray(u, dtype=np.float64), 1.0)
        idx = np.minimum(np.floor(uu * self._q).astype(np.intp), self._q - 1)
        start = idx / self._q
        return self.cum[idx] + self._gl_length(start, uu - start)

    def gap_fraction(self, u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
        """Shorter arc between the fingers as a fraction of the perimeter."""
        g = np.abs(self.s_np(u1) - self.s_np(u2)) / self.perimeter
        return np.minimum(g, 1.0 - g)

    # ------------------------------------------------------------------ float64 grasp fields
    def pair_np(self, fa: tuple[np.ndarray, ...], fb: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
        with np.errstate(divide="ignore", invalid="ignore"):  # l = 0 on the diagonal
            return _pair_angles(*fa[:4], *fb[:4], sqrt=np.sqrt)

    def system_np(self, typ: str, u1: np.ndarray, u2: np.ndarray, h: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
        """The reference system F(u1, u2) in float64 (for bracketing and first polishing)."""
        if typ == "1":
            return self.system_frames(typ, (self.frame_np(u1),), (self.frame_np(u2),), h)
        f1 = tuple(self.frame_np(u1 + e) for e in (0.0, h, -h))
        f2 = tuple(self.frame_np(u2 + e) for e in (0.0, h, -h))
        return self.system_frames(typ, f1, f2, h)

    def system_frames(
        self, typ: str, f1: tuple[tuple[np.ndarray, ...], ...], f2: tuple[tuple[np.ndarray, ...], ...], h: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The system from finger frames at (u, u + h, u - h); frames broadcast against each other."""
        cb1, sb1, cb2, sb2, _, dt1, dt2 = self.pair_np(f1[0], f2[0])
        if typ == "1":
            return dt1, dt2
        b1 = np.arctan2(sb1, cb1)
        b2 = np.arctan2(sb2, cb2)
        ang = np.sin(b1 + b2) if typ == "2s" else np.sin(b1 - b2)  # α1 - α2 = β1 + β2, α1 + α2 = β1 - β2
        jac = self.jacobian_frames(f1, f2, h)
        det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0]
        return ang, det * self.size**2

    def jacobian_frames(
        self, f1: tuple[tuple[np.ndarray, ...], ...], f2: tuple[tuple[np.ndarray, ...], ...], h: float
    ) -> list[list[np.ndarray]]:
        """J = ∂(α1, α2)/∂(s1, s2) by central differences of the angles in u (float64)."""
        (g1, g1p, g1m), (g2, g2p, g2m) = f1, f2
        cols = []
        for (pa, pb), (ma, mb), sp in (((g1p, g2), (g1m, g2), g1[4]), ((g1, g2p), (g1, g2m), g2[4])):
            p = self.pair_np(pa, pb)
            m = self.pair_np(ma, mb)
            da1 = _angle_diff_np(p[0], p[1], m[0], m[1]) / (2 * h * sp)  # α1 = β1
            da2 = -_angle_diff_np(p[2], p[3], m[2], m[3]) / (2 * h * sp)  # α2 = -β2
            cols.append((da1, da2))
        return [[cols[0][0], cols[1][0]], [cols[0][1], cols[1][1]]]

    # ------------------------------------------------------------------ mpmath spline
    def frame_mp(self, u: Any) -> tuple[Any, Any, Any, Any, Any]:
        """x, y, t_x, t_y, speed at ``u`` (mpmath, current precision)."""
        key = (u, mpmath.mp.prec)
        hit = self._mp_cache.get(key)
        if hit is not None:
            return hit
        r, r1 = self.derivs_mp(u, 1)
        sp = mpmath.sqrt(r1[0] ** 2 + r1[1] ** 2)
        out = (r[0], r[1], r1[0] / sp, r1[1] / sp, sp)
        if len(self._mp_cache) > 200_000:
            self._mp_cache.clear()
        self._mp_cache[key] = out
        return out

    def derivs_mp(self, u: Any, order: int) -> list[tuple[Any, Any]]:
        x = (u - mpmath.floor(u)) * self.n
        j = min(int(mpmath.floor(x)), self.n - 1)
        weights = _derivative_weights(x - j, self.k, order, self.n)
        out = []
        for row in weights:
            ax, ay = mpmath.mpf(0), mpmath.mpf(0)
            for m, w in enumerate(row):
                px, py = self.Pmp[(j + m) % self.n]
                ax += w * px
                ay += w * py
            out.append((ax, ay))
        return out

    def kappa_mp(self, u: Any) -> Any:
        _, r1, r2 = self.derivs_mp(u, 2)
        return (r1[0] * r2[1] - r1[1] * r2[0]) / (r1[0] ** 2 + r1[1] ** 2) ** mpmath.mpf(1.5)

    # ------------------------------------------------------------------ mpmath grasp quantities
    def pair_mp(self, u1: Any, u2: Any) -> tuple[Any, ...]:
        return _pair_angles(*self.frame_mp(u1)[:4], *self.frame_mp(u2)[:4], sqrt=mpmath.sqrt)

    def alphas_mp(self, u1: Any, u2: Any) -> tuple[Any, Any]:
        cb1, sb1, cb2, sb2 = self.pair_mp(u1, u2)[:4]
        return mpmath.atan2(sb1, cb1), -mpmath.atan2(sb2, cb2)

    def jacobian_mp(self, u1: Any, u2: Any) -> MpMatrix:
        """J = ∂(α1, α2)/∂(s1, s2) by mpmath.diff in u and ds = |r'(u)| du."""
        sp1, sp2 = self.frame_mp(u1)[4], self.frame_mp(u2)[4]
        jac = mpmath.matrix(2, 2)
        for i in range(2):
            jac[i, 0] = mpmath.diff(lambda a, i=i: self.alphas_mp(a, u2)[i], u1) / sp1
            jac[i, 1] = mpmath.diff(lambda b, i=i: self.alphas_mp(u1, b)[i], u2) / sp2
        return jac

    def det_j_mp(self, u1: Any, u2: Any) -> Any:
        jac = self.jacobian_mp(u1, u2)
        return jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]

    def system_mp(self, typ: str, u1: Any, u2: Any) -> list[Any]:
        if typ == "1":
            return list(self.pair_mp(u1, u2)[5:7])
        a1, a2 = self.alphas_mp(u1, u2)
        ang = a1 - a2 if typ == "2s" else a1 + a2
        return [ang, self.det_j_mp(u1, u2) * self.size**2]

    def friction_mp(self, u1: Any, u2: Any) -> tuple[Any, bool]:
        cb1, sb1, cb2, sb2 = self.pair_mp(u1, u2)[:4]
        feasible = cb1 > 0 and cb2 > 0
        return max(abs(sb1 / cb1), abs(sb2 / cb2)), feasible

    def spring_hessian_mp(self, u1: Any, u2: Any) -> MpMatrix:
        """Hessian of P = |r1 - r2|²/2 with respect to (s1, s2), by mpmath.diff and the chain rule."""

        def pot(a: Any, b: Any) -> Any:
            x1, y1 = self.derivs_mp(a, 0)[0]
            x2, y2 = self.derivs_mp(b, 0)[0]
            return ((x1 - x2) ** 2 + (y1 - y2) ** 2) / 2

        def speed(a: Any) -> Any:
            r1 = self.derivs_mp(a, 1)[1]
            return mpmath.sqrt(r1[0] ** 2 + r1[1] ** 2)

        sp = [speed(u1), speed(u2)]
        dsp = [mpmath.diff(speed, u1), mpmath.diff(speed, u2)]
        x = (u1, u2)
        hess = mpmath.matrix(2, 2)
        for i in range(2):
            first = mpmath.diff(pot, x, (1, 0) if i == 0 else (0, 1))
            second = mpmath.diff(pot, x, (2, 0) if i == 0 else (0, 2))
            # d/ds = (1/sp) d/du  =>  d²/ds² = (P_uu - P_u sp'/sp) / sp²
            hess[i, i] = (second - first * dsp[i] / sp[i]) / sp[i] ** 2
        hess[0, 1] = hess[1, 0] = mpmath.diff(pot, x, (1, 1)) / (sp[0] * sp[1])
        return hess


# ----------------------------------------------------------------------------- reference roots


@dataclass(frozen=True)
class RefPoint:
    type: str
    u: tuple[float, float]
    points: np.ndarray  # (2, 2)
    friction: float
    det_j: float
    gap: float  # shorter arc between fingers / L
    residual: float
    stability: str | None = None
    hess_eig: tuple[float, float] | None = None
    det_j_closed_form: float = math.nan
    det_hess: float = math.nan
    l2_det_j: float = math.nan


def _sign_change_cells(f: np.ndarray) -> np.ndarray:
    """Cells (i, j) of a periodic grid whose four corners do not all have one sign."""
    c = [f, np.roll(f, -1, 0), np.roll(f, -1, 1), np.roll(np.roll(f, -1, 0), -1, 1)]
    lo = np.minimum.reduce(c)
    hi = np.maximum.reduce(c)
    return (lo <= 0) & (hi >= 0)


def _near_zero_cells(f: np.ndarray) -> np.ndarray:
    """Cells whose centre value is small against the variation across them (|f| <= 2 |∇f| r).

    Catches zero sets smaller than a cell (tiny ovals), which leave no sign change on the corners.
    """
    c = [f, np.roll(f, -1, 0), np.roll(f, -1, 1), np.roll(np.roll(f, -1, 0), -1, 1)]
    centre = 0.25 * (c[0] + c[1] + c[2] + c[3])
    dx = 0.5 * (c[1] + c[3] - c[0] - c[2])
    dy = 0.5 * (c[2] + c[3] - c[0] - c[1])
    with np.errstate(invalid="ignore"):
        return np.abs(centre) <= 2.0 * np.hypot(dx, dy) / math.sqrt(2.0)


def _dilate(mask: np.ndarray) -> np.ndarray:
    out = mask.copy()
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            out |= np.roll(np.roll(mask, di, 0), dj, 1)
    return out


def _newton_np(
    ref: Reference, typ: str, u1: np.ndarray, u2: np.ndarray, max_step: np.ndarray, iterations: int = 30
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised float64 Newton on the reference system (central-difference Jacobian, steps capped)."""
    h = 1e-7 if typ == "1" else 2e-5
    tol = 1e-13 if typ == "1" else 1e-9
    x1, x2 = u1.copy(), u2.copy()
    active = np.ones(x1.size, dtype=bool)
    for _ in range(iterations):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        a, b = x1[idx], x2[idx]
        m = idx.size
        f1, f2 = ref.system_np(typ, np.concatenate([a, a + h, a - h, a, a]), np.concatenate([b, b, b, b + h, b - h]))
        f1, f2 = f1.reshape(5, m), f2.reshape(5, m)
        j11, j21 = (f1[1] - f1[2]) / (2 * h), (f2[1] - f2[2]) / (2 * h)
        j12, j22 = (f1[3] - f1[4]) / (2 * h), (f2[3] - f2[4]) / (2 * h)
        det = j11 * j22 - j12 * j21
        det = np.where(np.abs(det) > 1e-300, det, 1e-300)
        d1 = np.nan_to_num(-(j22 * f1[0] - j12 * f2[0]) / det)
        d2 = np.nan_to_num(-(-j21 * f1[0] + j11 * f2[0]) / det)
        norm = np.hypot(d1, d2)
        cap = max_step[idx]
        scale = np.where(norm > cap, cap / np.maximum(norm, 1e-300), 1.0)
        x1[idx] = a + d1 * scale
        x2[idx] = b + d2 * scale
        done = (np.maximum(np.abs(f1[0]), np.abs(f2[0])) < tol) | (norm < 1e-14) | ~np.isfinite(f1[0] + f2[0])
        active[idx[done]] = False
    f = ref.system_np(typ, x1, x2)
    res = np.nan_to_num(np.maximum(np.abs(f[0]), np.abs(f[1])), nan=np.inf)
    return np.mod(x1, 1.0), np.mod(x2, 1.0), res


def _torus_close(a: float, b: float, tol: float) -> bool:
    d = abs(a - b) % 1.0
    return min(d, 1.0 - d) < tol


def _same_pair(p: tuple[float, float], q: tuple[float, float], tol: float) -> bool:
    same = _torus_close(p[0], q[0], tol) and _torus_close(p[1], q[1], tol)
    swapped = _torus_close(p[0], q[1], tol) and _torus_close(p[1], q[0], tol)
    return same or swapped


def _dedupe(pairs: list[tuple[float, float]], tol: float) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for p in pairs:
        if not any(_same_pair(p, q, tol) for q in out):
            out.append(p)
    return out


def _grid_candidates(ref: Reference, typ: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton starts (u1, u2) and their cell sizes.

    Level 0: centres of the GRID_REF² cells near which both equations change sign or are small
    against their variation (3 × 3 neighbourhoods, so that roots on cell edges and zero sets
    smaller than a cell are not lost), near feasible pairs. Each such cell is then split
    into four, recursively, keeping the children that both zero sets may cross (|f| <= 2 |∇f| r
    at the centre, r the half-diagonal), down to REFINE_LEVELS levels: close pairs of roots
    (near folds, near-symmetric shapes) get starts of their own.
    """
    m = GRID_REF
    u = (np.arange(m) + 0.37) / m  # offset: nodes off the knots and off u = 0
    h = 1e-5
    frames = [ref.frame_np(u + e) for e in (0.0, h, -h)]
    rows = tuple(tuple(a[:, None] for a in fr) for fr in frames)  # finger 1 along axis 0
    cols = tuple(tuple(a[None, :] for a in fr) for fr in frames)  # finger 2 along axis 1
    f, g = ref.system_frames(typ, rows, cols, h)
    cb1, _, cb2, _, *_ = ref.pair_np(rows[0], cols[0])
    feasible = (cb1 > 0) & (cb2 > 0)
    cells = _dilate(_sign_change_cells(f) | _near_zero_cells(f)) & _dilate(_sign_change_cells(g) | _near_zero_cells(g))
    cells &= _dilate(feasible)
    s = ref.s_np(u) / ref.perimeter
    gap = np.abs(s[:, None] - s[None, :])
    gap = np.minimum(gap, 1.0 - gap)
    # near the diagonal the chord direction flips: no roots there (type 1: see the self-check)
    cells &= gap > (0.5 * REF_BAND if typ != "1" else 0.005)
    i, j = np.nonzero(cells)
    c1, c2 = (u[i] + 0.5 / m) % 1.0, (u[j] + 0.5 / m) % 1.0
    starts = [(c1, c2, np.full(c1.size, 1.0 / m))]
    size = 1.0 / m
    for _ in range(REFINE_LEVELS):
        size /= 2
        off = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]]) * (size / 2)
        c1 = (c1[:, None] + off[None, :, 0]).ravel()
        c2 = (c2[:, None] + off[None, :, 1]).ravel()
        hh = size / 4
        n = c1.size
        fa, fb = ref.system_np(
            typ, np.concatenate([c1, c1 + hh, c1 - hh, c1, c1]), np.concatenate([c2, c2, c2, c2 + hh, c2 - hh])
        )
        keep = np.ones(n, dtype=bool)
        for val in (fa.reshape(5, n), fb.reshape(5, n)):
            grad = np.hypot(val[1] - val[2], val[3] - val[4]) / (2 * hh)
            keep &= np.abs(val[0]) <= 2.0 * grad * size / math.sqrt(2.0)
        c1, c2 = c1[keep], c2[keep]
        assert c1.size < 20_000, "adaptive refinement does not narrow down"
    starts.append((c1, c2, np.full(c1.size, size)))
    return tuple(np.concatenate(x) for x in zip(*starts, strict=True))  # type: ignore[return-value]


def _refine_mp(ref: Reference, typ: str, u1: float, u2: float) -> tuple[Any, Any, float] | None:
    try:
        x = mpmath.findroot(
            lambda a, b: ref.system_mp(typ, a, b),
            (mpmath.mpf(u1), mpmath.mpf(u2)),
            tol=mpmath.mpf(10) ** -30,
            maxsteps=60,
            verify=False,
        )
    except (ZeroDivisionError, ValueError):
        return None
    a, b = x[0] % 1, x[1] % 1
    res = max(abs(v) for v in ref.system_mp(typ, a, b))
    return a, b, float(res)


def reference_points(ref: Reference, typ: str) -> tuple[list[RefPoint], list[tuple[float, float, float]]]:
    """All feasible solutions of the type's system, refined at DPS digits.

    Also returns the float64 near-roots at which the refinement did not converge (u1, u2,
    final residual): places where the zero sets come close without meeting.
    """
    u1, u2, cell = _grid_candidates(ref, typ)
    x1, x2, res = _newton_np(ref, typ, u1, u2, max_step=1.5 * cell)
    ok = res < (1e-10 if typ == "1" else 1e-7)
    cands = _dedupe([(float(a), float(b)) for a, b in zip(x1[ok], x2[ok], strict=True)], tol=1e-7)
    out: list[RefPoint] = []
    unresolved: list[tuple[float, float, float]] = []
    seen: list[tuple[float, float]] = []
    with mpmath.workdps(DPS):
        for a0, b0 in cands:
            cb1, sb1, cb2, sb2, *_ = ref.pair_np(ref.frame_np(np.array([a0])), ref.frame_np(np.array([b0])))
            gap0 = float(ref.gap_fraction(np.array([a0]), np.array([b0]))[0])
            if cb1[0] < -1e-6 or cb2[0] < -1e-6:
                continue
            if typ != "1" and gap0 < 0.9 * REF_BAND:
                continue
            s0 = np.max(np.abs(np.array([sb1[0] / cb1[0], sb2[0] / cb2[0]])))
            if typ != "1" and s0 > 1.2 * S_MAX:
                continue
            refined = _refine_mp(ref, typ, a0, b0)
            if refined is None:
                continue
            a, b, resid = refined
            if resid > 1e-24:
                unresolved.append((float(a), float(b), resid))
                continue
            s_val, feasible = ref.friction_mp(a, b)
            gap = float(ref.gap_fraction(np.array([float(a)]), np.array([float(b)]))[0])
            if not feasible:
                continue
            if typ != "1" and (gap < REF_BAND or s_val > S_MAX or s_val < 1e-9):
                continue
            key = (float(a), float(b))
            if any(_same_pair(key, q, 1e-12) for q in seen):
                continue
            seen.append(key)
            out.append(_describe(ref, typ, a, b, float(s_val), gap, resid))
    return out, unresolved


def _describe(ref: Reference, typ: str, a: Any, b: Any, s_val: float, gap: float, resid: float) -> RefPoint:
    det = ref.det_j_mp(a, b)
    fa, fb = ref.frame_mp(a), ref.frame_mp(b)
    pts = np.array([[float(fa[0]), float(fa[1])], [float(fb[0]), float(fb[1])]])
    # closed form of MATH.md, only as a self-check of the numerical J
    ell = ref.pair_mp(a, b)[4]
    k1, k2 = ref.kappa_mp(a), ref.kappa_mp(b)
    dx, dy = (fb[0] - fa[0]) / ell, (fb[1] - fa[1]) / ell
    a1 = fa[2] * (-dy) + fa[3] * dx  # t_i · d⊥, d⊥ = (-d_y, d_x)
    a2 = fb[2] * (-dy) + fb[3] * dx
    closed = -(k1 * k2 * ell**2 + ell * (a1 * k2 - a2 * k1)) / ell**2
    kw: dict[str, Any] = {"det_j_closed_form": float(closed), "l2_det_j": float(ell**2 * det)}
    if typ == "1":
        hess = ref.spring_hessian_mp(a, b)
        tr = hess[0, 0] + hess[1, 1]
        dh = hess[0, 0] * hess[1, 1] - hess[0, 1] ** 2
        disc = mpmath.sqrt((hess[0, 0] - hess[1, 1]) ** 2 / 4 + hess[0, 1] ** 2)
        eig = (float(tr / 2 - disc), float(tr / 2 + disc))
        stability = "stable" if eig[0] > 0 else "unstable" if eig[1] < 0 else "conditional"
        kw.update(stability=stability, hess_eig=eig, det_hess=float(dh))
    return RefPoint(
        type=typ,
        u=(float(a), float(b)),
        points=pts,
        friction=s_val,
        det_j=float(det),
        gap=gap,
        residual=resid,
        **kw,
    )


# ----------------------------------------------------------------------------- per-contour cache


@dataclass(frozen=True)
class Case:
    name: str
    contour: Contour
    ref: Reference
    seeds: tuple[Any, ...]
    points: dict[str, list[RefPoint]]
    unresolved: dict[str, list[tuple[float, float, float]]]
    max_abs_kappa: float


@cache
def _case(name: str) -> Case:
    contour = Contour.from_control_points(POLYGONS[name])
    result = analyze(contour, grid=GRID_ANALYZE)
    ref = Reference(np.asarray(contour.control_points), contour.degree)
    kappa = ref.frame_np(np.arange(64 * ref.n) / (64 * ref.n))[5]
    found = {typ: reference_points(ref, typ) for typ in ("1", "2s", "2a")}
    pts = {typ: v[0] for typ, v in found.items()}
    unresolved = {typ: v[1] for typ, v in found.items()}
    return Case(name, contour, ref, result.seeds, pts, unresolved, float(np.max(np.abs(kappa))))


def _point_error(p: np.ndarray, q: np.ndarray) -> float:
    """Max finger-point distance between two unordered pairs."""
    direct = float(np.max(np.hypot(*(p - q).T)))
    swapped = float(np.max(np.hypot(*(p[::-1] - q).T)))
    return min(direct, swapped)


def _matches(ref_pt: RefPoint, seeds: list[Any], size: float) -> list[Any]:
    return [sd for sd in seeds if _point_error(ref_pt.points, np.asarray(sd.grasp.points)) < POS_TOL * size]


def _gc_gap(case: Case, sd: Any) -> float:
    return float(case.ref.gap_fraction(np.array([sd.grasp.u[0]]), np.array([sd.grasp.u[1]]))[0])


NAMES = list(POLYGONS)


def _fmt_ref(p: RefPoint) -> str:
    return (
        f"type {p.type} u = ({p.u[0]:.10f}, {p.u[1]:.10f}), points = {p.points.round(9).tolist()}, "
        f"S = {p.friction:.10g}, det J = {p.det_j:.6g}, gap = {100 * p.gap:.3f}% of L"
    )


def _fmt_gc(case: Case, sd: Any) -> str:
    g = sd.grasp
    return (
        f"type {sd.type} ({sd.kind}) u = ({g.u[0]:.10f}, {g.u[1]:.10f}), points = {np.round(g.points, 9).tolist()}, "
        f"S = {g.friction:.10g}, det J = {g.det_j:.6g}, residual = {sd.residual:.2e}, "
        f"gap = {100 * _gc_gap(case, sd):.3f}% of L"
    )


def _nearest(points: np.ndarray, others: list[np.ndarray]) -> tuple[int, float]:
    if not others:
        return -1, math.inf
    errs = [_point_error(points, q) for q in others]
    k = int(np.argmin(errs))
    return k, errs[k]


# ----------------------------------------------------------------------------- tests


@pytest.mark.parametrize("name", NAMES)
def test_reference_self_consistency(name: str) -> None:
    """The reference agrees with MATH.md's closed forms and with the topology it promises."""
    case = _case(name)
    ref = case.ref
    # the own spline agrees with graspcore's point evaluation (same parametrisation)
    u = np.linspace(0.0, 1.0, 97, endpoint=False)
    assert np.max(np.abs(ref.derivs_np(u, 0)[0] - case.contour.point(u))) < 1e-12 * ref.size
    assert ref.perimeter == pytest.approx(case.contour.perimeter, rel=1e-10)
    # a type 1 seed needs the tangent to turn by π between the fingers: none hides in the band
    assert case.max_abs_kappa * 0.005 * ref.perimeter < math.pi
    type1 = case.points["1"]
    assert type1, "every smooth contour has a type 1 seed"
    if np.all(ref.frame_np(np.arange(64 * ref.n) / (64 * ref.n))[5] > 0):
        assert len(type1) >= 2, "a convex contour has at least two type 1 seeds"
    for p in type1 + case.points["2s"] + case.points["2a"]:
        # numerical J (mpmath.diff of the angles) against the closed form of MATH.md
        assert abs(p.det_j - p.det_j_closed_form) < 1e-12 / ref.size**2 + 1e-9 * abs(p.det_j), _fmt_ref(p)
    for p in type1:
        # MATH.md: at a type 1 grasp det Hess P = -l² det J
        assert p.det_hess == pytest.approx(-p.l2_det_j, rel=1e-9, abs=1e-15), _fmt_ref(p)
    for typ in ("1", "2s", "2a"):
        assert not case.unresolved[typ], f"{name}: type {typ} near-roots that did not refine: {case.unresolved[typ]}"


@pytest.mark.parametrize("name", NAMES)
def test_type1_seeds(name: str) -> None:
    case = _case(name)
    size = case.ref.size
    gc = [sd for sd in case.seeds if sd.type == "1"]
    gc_pts = [np.asarray(sd.grasp.points) for sd in gc]
    refs = case.points["1"]
    for p in refs:
        hits = _matches(p, gc, size)
        k, err = _nearest(p.points, gc_pts)
        near = f"nearest graspcore seed {_fmt_gc(case, gc[k])} at {err / size:.2e} × size" if k >= 0 else "none"
        assert len(hits) == 1, f"{name}: reference {_fmt_ref(p)} matches {len(hits)} graspcore seeds; {near}"
        sd = hits[0]
        assert sd.grasp.friction < TYPE1_S_MAX, f"{name}: {_fmt_gc(case, sd)}"
        assert sd.grasp.det_j == pytest.approx(p.det_j, rel=DETJ_RTOL), f"{name}: {_fmt_gc(case, sd)} vs {_fmt_ref(p)}"
        assert sd.stability == p.stability, (
            f"{name}: {_fmt_gc(case, sd)} is {sd.stability!r}, reference {p.stability!r} "
            f"(spring Hessian eigenvalues {p.hess_eig})"
        )
    for sd in gc:
        k, err = _nearest(np.asarray(sd.grasp.points), [p.points for p in refs])
        assert err < POS_TOL * size, f"{name}: graspcore {_fmt_gc(case, sd)} has no reference counterpart"


@pytest.mark.parametrize("typ", ["2s", "2a"])
@pytest.mark.parametrize("name", NAMES)
def test_type2_points(name: str, typ: str) -> None:
    case = _case(name)
    size = case.ref.size
    gc = [sd for sd in case.seeds if sd.type == typ]
    gc_pts = [np.asarray(sd.grasp.points) for sd in gc]
    refs = case.points[typ]
    for p in refs:
        hits = _matches(p, gc, size)
        required = p.gap >= BAND and p.friction <= GC_S_MAX * (1 - 1e-6)
        if not required and not hits:
            continue  # near the cut-offs: may be legitimately missing
        k, err = _nearest(p.points, gc_pts)
        near = f"nearest graspcore point {_fmt_gc(case, gc[k])} at {err / size:.2e} × size" if k >= 0 else "none"
        assert len(hits) == 1, f"{name}: reference {_fmt_ref(p)} matches {len(hits)} graspcore points; {near}"
        sd = hits[0]
        assert abs(sd.grasp.friction - p.friction) < S_TOL, f"{name}: {_fmt_gc(case, sd)} vs {_fmt_ref(p)}"
        # det J vanishes there: compare on the contour's own scale
        assert abs(sd.grasp.det_j) * size**2 < DETJ_RTOL, f"{name}: {_fmt_gc(case, sd)}"
    # converse, away from the reference's own cut-offs
    for sd in gc:
        if _gc_gap(case, sd) < 1.1 * REF_BAND or sd.grasp.friction > 0.9 * S_MAX:
            continue
        k, err = _nearest(np.asarray(sd.grasp.points), [p.points for p in refs])
        if err >= POS_TOL * size:
            near = [q for q in case.unresolved[typ] if _same_pair((q[0], q[1]), tuple(sd.grasp.u), 1e-3)]
            pytest.fail(
                f"{name}: graspcore {_fmt_gc(case, sd)} has no reference counterpart; nearest reference "
                f"{_fmt_ref(refs[k]) if k >= 0 else None} at {err / size:.2e} × size; reference near-roots that "
                f"did not converge there: {near}"
            )
