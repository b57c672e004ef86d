"""Seeds followed through a blend of two contours: births, deaths and the bifurcation diagram.

Two contours A and B with the same number of control points (and degree) blend as
``P(λ) = (1 - λ) A + λ B``. The curve is linear in its control points, so
``r(u; λ) = (1 - λ) r_A(u) + λ r_B(u)`` and likewise every u-derivative: the seed systems are
evaluated at any λ exactly, without building a contour.

Every seed solves a system ``F(u1, u2; λ) = 0`` of two fields (:data:`SYSTEMS`, the same
fields as :mod:`graspcore.seeds`: type "1" (sin β1, sin β2), "2s" (symmetry, critical), "2a"
(anti-symmetry, critical)). A *branch* is a curve of solutions in ``x = (u1, u2, λ)``,
followed by pseudo-arclength continuation (tangent predictor, Newton corrector on the spline,
adaptive step), so a seed keeps its identity along the blend and a fold does not stop it: the
branch turns round in λ and comes back as the partner (a minimum and a saddle are the two
halves of one branch).

New branches come from the ordinary seed search (:func:`graspcore.seeds.find_seeds`) at
sampled λ: a seed that no known branch passes through starts a new one, traced both ways.

Events are the zeros of ``det ∂F/∂(u1, u2)`` along a branch, located exactly:

- **fold** (λ turns round there): two seeds are born together (λ at a local minimum along the
  branch) or die together (a local maximum). Located by regula falsi on det J along the
  branch, then Newton on the extended system ``{F = 0, det J = 0}`` in ``(u1, u2, λ)``, once
  from each side of the fold; both results are kept (``Event.lam_sides``).
- **corner fold**: the critical field contains κ, whose derivative jumps at the knots, so a
  type 2 branch has a corner on each knot line u_i = j/n it crosses, and λ may turn round
  exactly there (det J jumps sign instead of vanishing). Every crossing is solved exactly from
  ``{F = 0, u_i = j/n}``; where λ reverses it is a fold, located from each side the same way.
- **degenerate** (λ passes through): the branch crosses a non-generic configuration, such as
  a continuum of roots (fig. 9a's straight-sided wedge: every mirror pair on the sides is a
  root). Inside the blend range it is a "transition"; at its ends (λ = 0 or 1) the isolated
  seed is born from (dies into) the continuum, reported as a birth (death). Located by
  regula falsi, then a secant iteration on det J along the branch from each side.

The λ range is traced with a small margin on either side so that events at its ends are
bracketed; events outside the range are dropped and the samples outside it are kept (the
diagram clips them).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from graspcore import _morph_kernels as _mk
from graspcore._kernels import SYSTEM_FIELDS, SystemId
from graspcore._types import FloatArray
from graspcore.analysis import seed_fields
from graspcore.contour import Contour, Frame, fit_points
from graspcore.errors import ContourError
from graspcore.grasp import PairFields, pair_fields
from graspcore.jaws import jaw_profile
from graspcore.seeds import DIAGONAL_BAND, S_MAX, SEED_SYSTEMS, Seed, classify_type2_batch, find_seeds_with_notes

ProgressFn = Callable[[float, str], None]

SYSTEMS = SEED_SYSTEMS
EVENT_TYPES = ("birth", "death", "transition")
MECHANISMS = ("fold", "degenerate")

_H_U = 2e-7  # central-difference step in u for ∂F/∂u
_H_LAM = 1e-6  # ... in λ for ∂F/∂λ
_H_EXT = 1e-5  # ... for the gradient of det J (extended system)
_DIAG_U = 0.5 * DIAGONAL_BAND  # a branch ends this close to the diagonal u1 = u2 (in u)


# ---------------------------------------------------------------------------- the blend
@dataclass(frozen=True, eq=False)
class Blend:
    """The linear blend ``P(λ) = (1 - λ) A + λ B`` of two contours' control points.

    Attributes
    ----------
    a, b : the end contours (same number of control points and degree).
    resampled : True if ``b`` was refitted to ``a``'s control-point count (:func:`make_blend`).
    """

    a: Contour
    b: Contour
    resampled: bool = False

    def __post_init__(self) -> None:
        if self.a.n_control != self.b.n_control or self.a.degree != self.b.degree:
            raise ContourError(
                f"a blend needs the same number of control points and degree: {self.a.n_control} "
                f"(degree {self.a.degree}) and {self.b.n_control} (degree {self.b.degree}); use make_blend to resample"
            )

    def control_points(self, lam: float) -> FloatArray:
        """``(1 - λ) A + λ B``, shape (n, 2)."""
        pa = np.asarray(self.a.control_points)
        pb = np.asarray(self.b.control_points)
        return (1.0 - lam) * pa + lam * pb

    def contour(self, lam: float, validate: bool = True) -> Contour:
        """The blended contour at λ.

        ``validate=False`` skips the simplicity and regularity checks (for evaluation only;
        the blend of two valid contours can self-intersect in between).
        """
        pts = self.control_points(lam)
        if validate:
            return Contour.from_control_points(pts, self.a.degree)
        return Contour(control_points=pts, degree=self.a.degree)

    def frames(self, u: ArrayLike, lam: ArrayLike) -> Frame:
        """Geometry at parameters ``u`` of the blends at ``lam`` (both (m,), broadcast).

        Arc length and dκ/ds are not computed (NaN).
        """
        uu = np.atleast_1d(np.asarray(u, dtype=np.float64))
        ll = np.broadcast_to(np.asarray(lam, dtype=np.float64), uu.shape)[:, None]
        da = self.a.derivatives(uu, order=2)
        db = self.b.derivatives(uu, order=2)
        r, r1, r2 = (x + ll * (y - x) for x, y in zip(da, db, strict=True))
        speed = np.hypot(r1[:, 0], r1[:, 1])
        t = r1 / speed[:, None]
        nrm = np.stack([t[:, 1], -t[:, 0]], axis=1)
        kappa = (r1[:, 0] * r2[:, 1] - r1[:, 1] * r2[:, 0]) / speed**3
        nan = np.full(uu.shape, np.nan)
        return Frame(u=np.mod(uu, 1.0), s=nan, r=r, t=t, n=nrm, kappa=kappa, dkappa=nan, speed=speed)

    def pair_fields(self, u1: ArrayLike, u2: ArrayLike, lam: ArrayLike) -> PairFields:
        """Grasp fields (:class:`graspcore.grasp.PairFields`) at ``(u1, u2)`` on the blend at λ."""
        a = np.atleast_1d(np.asarray(u1, dtype=np.float64))
        b = np.atleast_1d(np.asarray(u2, dtype=np.float64))
        ll = np.broadcast_to(np.asarray(lam, dtype=np.float64), a.shape)
        fr = self.frames(np.concatenate([a, b]), np.concatenate([ll, ll]))
        m = a.size
        return pair_fields(fr, fr, np.arange(m), np.arange(m, 2 * m))


def resample(contour: Contour, n_control: int, like: Contour | None = None) -> Contour:
    """Refit ``contour`` with ``n_control`` control points (:func:`graspcore.contour.fit_points`
    on dense samples of it).

    With ``like``, the control polygon is shifted cyclically to match ``like``'s best (least
    squares over the shifts), so that a blend between them does not twist.
    """
    m = max(2000, 40 * max(n_control, contour.n_control))
    dense = contour.point(np.arange(m) / m)
    fitted = fit_points(dense, n_control=n_control, degree=contour.degree).contour
    if like is None or like.n_control != n_control:
        return fitted
    pts = np.asarray(fitted.control_points)
    ref = np.asarray(like.control_points)
    cost = [float(np.sum((np.roll(pts, -k, axis=0) - ref) ** 2)) for k in range(n_control)]
    k = int(np.argmin(cost))
    return Contour.from_control_points(np.roll(pts, -k, axis=0), contour.degree)


def make_blend(a: Contour, b: Contour) -> Blend:
    """A blend of ``a`` and ``b``; if their control-point counts (or degrees) differ, ``b`` is
    refitted to ``a``'s count and aligned with it (:func:`resample`)."""
    if a.is_piecewise or b.is_piecewise:
        # a blend interpolates the tables row by row: two outlines of one kind, piece for piece
        same = a.is_piecewise and b.is_piecewise and a.pieces.shape == b.pieces.shape
        if not (same and np.all(a.pieces[:, 0] == 0) and np.all(b.pieces[:, 0] == 0)):
            raise ContourError(
                "the morph needs two shapes of one kind: two B-splines, or two piecewise outlines "
                "with the same number of polynomial pieces (no arcs)"
            )
        return Blend(a, b)
    if a.n_control == b.n_control and a.degree == b.degree:
        return Blend(a, b)
    if a.degree != b.degree:
        raise ContourError(f"cannot blend splines of degree {a.degree} and {b.degree}")
    return Blend(a, resample(b, a.n_control, like=a), resampled=True)


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class Branch:
    """One continuous curve of solutions of a seed system along the blend.

    Attributes
    ----------
    id : index in :attr:`MorphResult.branches`.
    type : seed type "1", "2s" or "2a".
    lam : (m,) blend parameter at the samples, in the order along the curve (not sorted: a
        branch through a fold runs back in λ).
    u : (m, 2) spline parameters of the fingers, in [0, 1).
    friction : (m,) S at the samples.
    kind : per sample "min", "saddle" or "regular" (type 1: "min").
    det_j : (m,) det ∂F/∂(u1, u2) of the seed system (its zeros are the events).
    ends : why the curve stops at its first and last sample: "range" (left the λ range),
        "closed" (a loop), "diagonal", "S" (S > S_MAX or infeasible), "stalled" (the step
        size collapsed), "steps" (step budget).
    """

    id: int
    type: str
    lam: FloatArray
    u: FloatArray
    friction: FloatArray
    kind: tuple[str, ...]
    det_j: FloatArray
    ends: tuple[str, str]

    @property
    def closed(self) -> bool:
        return "closed" in self.ends

    def at(self, lam: float) -> list[tuple[FloatArray, float, str]]:
        """Points of the branch at λ (linear interpolation between samples): (u, S, kind)."""
        out: list[tuple[FloatArray, float, str]] = []
        x = self.lam
        for i in range(x.size - 1):
            lo, hi = x[i], x[i + 1]
            if min(lo, hi) <= lam <= max(lo, hi) and lo != hi:
                f = (lam - lo) / (hi - lo)
                du = np.remainder(self.u[i + 1] - self.u[i] + 0.5, 1.0) - 0.5
                u = np.mod(self.u[i] + f * du, 1.0)
                s = float(self.friction[i] + f * (self.friction[i + 1] - self.friction[i]))
                out.append((u, s, self.kind[i] if f < 0.5 else self.kind[i + 1]))
        return _unique_points(out)


@dataclass(frozen=True)
class Event:
    """A birth, death or transition on a branch, located exactly.

    Attributes
    ----------
    lam : blend parameter of the event.
    type : "birth" (seeds exist for λ above it), "death" (below it) or "transition" (the
        branch passes through a degenerate point, possibly changing kind).
    seed_type : "1", "2s" or "2a".
    friction : S at the event.
    u : (2,) spline parameters of the fingers at the event.
    branch : id of the branch it lies on.
    kinds : the kinds on the two sides, in the branch's order.
    mechanism : "fold" or "degenerate" (see the module docstring).
    lam_sides : λ located from each side of the event independently (extended-system Newton
        from the last sample before and the first after a fold; a secant on det J along the
        branch from below and from above a degenerate point).
    residual : max |F| and |det J| at the event.
    below, above : kinds of the branch's points just below and just above λ (a birth at a
        fold: ``()`` and ``("min", "saddle")``; at a degenerate point one kind each side).
    """

    lam: float
    type: str
    seed_type: str
    friction: float
    u: FloatArray
    branch: int
    kinds: tuple[str, str]
    mechanism: str
    lam_sides: tuple[float, float]
    residual: float
    below: tuple[str, ...] = ()
    above: tuple[str, ...] = ()

    @property
    def spread(self) -> float:
        """|difference| of the two one-sided locations."""
        return abs(self.lam_sides[0] - self.lam_sides[1])

    def to_dict(self) -> dict[str, object]:
        return {
            "lam": self.lam,
            "type": self.type,
            "seed_type": self.seed_type,
            "S": self.friction,
            "u": [float(x) for x in self.u],
            "branch": self.branch,
            "kinds": list(self.kinds),
            "mechanism": self.mechanism,
            "lam_sides": list(self.lam_sides),
            "residual": self.residual,
            "below": list(self.below),
            "above": list(self.above),
        }


@dataclass(frozen=True, eq=False)
class MorphResult:
    """Branches and events of a blend (see :func:`trace_morph`).

    Attributes
    ----------
    blend : the blend.
    lam_range : (lo, hi) the traced range of λ.
    samples : λ values where the seed search looked for new branches.
    branches, events : see :class:`Branch` and :class:`Event` (events sorted by λ).
    notes : sentences on what was left out (continua at the samples, step failures).
    timings : milliseconds per stage.
    """

    blend: Blend
    lam_range: tuple[float, float]
    samples: FloatArray
    branches: tuple[Branch, ...]
    events: tuple[Event, ...]
    notes: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)

    def seeds_at(self, lam: float) -> list[tuple[Branch, FloatArray, float, str]]:
        """Every branch point at λ: (branch, u, S, kind)."""
        return [(br, u, s, k) for br in self.branches for u, s, k in br.at(lam)]

    def to_dict(self) -> dict[str, object]:
        return {
            "lam_range": list(self.lam_range),
            "samples": self.samples.tolist(),
            "branches": [
                {
                    "id": br.id,
                    "type": br.type,
                    "lam": br.lam.tolist(),
                    "u": br.u.tolist(),
                    "S": [float(x) if np.isfinite(x) else None for x in br.friction],
                    "kind": list(br.kind),
                    "ends": list(br.ends),
                }
                for br in self.branches
            ],
            "events": [ev.to_dict() for ev in self.events],
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class ContinuationSettings:
    """Step control of the continuation (steps are Euclidean in ``(u1, u2, λ)``).

    Attributes
    ----------
    step, min_step, max_step : initial, smallest and largest step.
    max_steps : steps per direction of one branch.
    tol : Newton tolerance on max |F|.
    max_turn_deg : largest angle between successive tangents (larger: the step is retried
        at half the size).
    corner_step : steps this small pass any turn: dκ/ds jumps at the knots, so a branch
        has a corner where it crosses a knot line u_i = j/n.
    margin : λ traced beyond each end of the range (so that events at the ends are
        bracketed).
    """

    step: float = 0.01
    min_step: float = 1e-7
    max_step: float = 0.04
    max_steps: int = 600
    tol: float = 1e-11
    max_turn_deg: float = 12.0
    corner_step: float = 2e-5
    margin: float = 0.02


# ---------------------------------------------------------------------------- the system
class _System:
    """F(u1, u2; λ) of one seed type on a blend, with finite-difference derivatives (compiled:
    :mod:`graspcore._morph_kernels`)."""

    def __init__(self, blend: Blend, typ: str) -> None:
        self.blend = blend
        self.typ = typ
        self.fn = SYSTEMS[typ]
        self._fa, self._fb = SYSTEM_FIELDS[SystemId(("1", "2s", "2a").index(typ))]
        a, b = blend.a, blend.b
        self._args = (a.pieces, b.pieces)

    def fields(self, x: FloatArray) -> PairFields:
        """All grasp fields at points x (m, 3) (numpy; for readouts)."""
        x = np.atleast_2d(x)
        return self.blend.pair_fields(x[:, 0], x[:, 1], x[:, 2])

    def friction(self, x: FloatArray) -> FloatArray:
        """S at points x (m, 3), shape (m,)."""
        return _mk.friction_values(*self._args, np.ascontiguousarray(np.atleast_2d(x), dtype=np.float64))

    def value(self, x: FloatArray) -> FloatArray:
        """F at points x (m, 3), shape (m, 2)."""
        pts = np.ascontiguousarray(np.atleast_2d(x), dtype=np.float64)
        return _mk.system_values(*self._args, self._fa, self._fb, pts)

    def jacobian(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """F (m, 2), ∂F/∂u (m, 2, 2) and ∂F/∂λ (m, 2) at points x (m, 3)."""
        pts = np.ascontiguousarray(np.atleast_2d(x), dtype=np.float64)
        f, jac = _mk.system_jacobian(*self._args, self._fa, self._fb, pts, _H_U, _H_LAM)
        return f, jac[:, :, :2], jac[:, :, 2]

    def det(self, x: FloatArray) -> FloatArray:
        """det ∂F/∂u at points x (m, 3), shape (m,)."""
        _, fu, _ = self.jacobian(x)
        return fu[:, 0, 0] * fu[:, 1, 1] - fu[:, 0, 1] * fu[:, 1, 0]

    def tangent(self, x: FloatArray) -> FloatArray | None:
        """Unit null vector of [∂F/∂u | ∂F/∂λ] at one point (None if the rank drops)."""
        _, fu, fl = self.jacobian(x)
        row1 = np.array([fu[0, 0, 0], fu[0, 0, 1], fl[0, 0]])
        row2 = np.array([fu[0, 1, 0], fu[0, 1, 1], fl[0, 1]])
        t = np.cross(row1, row2)
        nrm = float(np.linalg.norm(t))
        scale = float(np.linalg.norm(row1) * np.linalg.norm(row2))
        if not nrm > 1e-12 * scale or not math.isfinite(nrm):
            return None
        return t / nrm

    def correct(
        self, xp: FloatArray, t: FloatArray, tol: float, iterations: int = 8, max_move: float = np.inf
    ) -> tuple[FloatArray | None, int]:
        """Newton on {F = 0, t · (x - xp) = 0} from xp; (x or None, iterations used)."""
        x = xp.copy()
        for it in range(1, iterations + 1):
            f, fu, fl = self.jacobian(x)
            res = float(np.max(np.abs(f[0])))
            if res < tol:
                return x, it - 1
            mat = np.array([[fu[0, 0, 0], fu[0, 0, 1], fl[0, 0]], [fu[0, 1, 0], fu[0, 1, 1], fl[0, 1]], t])
            rhs = -np.array([f[0, 0], f[0, 1], float(t @ (x - xp))])
            try:
                dx = np.linalg.solve(mat, rhs)
            except np.linalg.LinAlgError:
                return None, it
            if not np.all(np.isfinite(dx)):
                return None, it
            x = x + dx
            if float(np.linalg.norm(x - xp)) > max_move:
                return None, it
            if float(np.max(np.abs(dx))) < 1e-14:
                f = self.value(x)
                return (x, it) if float(np.max(np.abs(f))) < tol else (None, it)
        f = self.value(x)
        return (x, iterations) if float(np.max(np.abs(f))) < tol else (None, iterations)

    def correct_at_lam(self, x0: FloatArray, tol: float = 1e-12, iterations: int = 12) -> FloatArray | None:
        """Newton in (u1, u2) at fixed λ = x0[2]."""
        x = x0.copy()
        for _ in range(iterations):
            f, fu, _ = self.jacobian(x)
            if float(np.max(np.abs(f[0]))) < tol:
                return x
            try:
                du = np.linalg.solve(fu[0], -f[0])
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(du)) or float(np.max(np.abs(du))) > 0.05:
                return None
            x = x + np.array([du[0], du[1], 0.0])
        return x if float(np.max(np.abs(self.value(x)))) < 1e3 * tol else None

    def on_knot(self, x0: FloatArray, axis: int, knot: float, tol: float = 1e-13) -> FloatArray | None:
        """Newton on {F = 0, u_axis = knot} in the other u and λ (smooth along the line)."""
        x = x0.copy()
        x[axis] = knot
        j = 1 - axis
        for _ in range(30):
            f, fu, fl = self.jacobian(x)
            if float(np.max(np.abs(f[0]))) < tol:
                return x
            mat = np.array([[fu[0, 0, j], fl[0, 0]], [fu[0, 1, j], fl[0, 1]]])
            try:
                d = np.linalg.solve(mat, -f[0])
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(d)) or float(np.max(np.abs(d))) > 0.05:
                return None
            x[j] += d[0]
            x[2] += d[1]
            if float(np.max(np.abs(d))) < 1e-16:
                break
        return x if float(np.max(np.abs(self.value(x)))) < 1e3 * tol else None

    def extended(self, x: FloatArray) -> FloatArray:
        """G = (F1, F2, det ∂F/∂u) at points x (m, 3), shape (m, 3)."""
        x = np.atleast_2d(x)
        return np.concatenate([self.value(x), self.det(x)[:, None]], axis=1)

    def extended_newton(self, x0: FloatArray, iterations: int = 30) -> tuple[FloatArray | None, float]:
        """Newton on the extended system {F = 0, det J = 0} in (u1, u2, λ) from x0.

        The Jacobian is a central difference of G; returns (x or None, max |G|).
        """
        x = x0.copy()
        eye = np.eye(3) * _H_EXT
        res = math.inf
        for _ in range(iterations):
            pts = np.vstack([x, x + eye, x - eye])
            g = self.extended(pts)
            res = float(np.max(np.abs(g[0])))
            jac = ((g[1:4] - g[4:7]) / (2 * _H_EXT)).T
            try:
                dx = np.linalg.solve(jac, -g[0])
            except np.linalg.LinAlgError:
                return None, res
            if not np.all(np.isfinite(dx)) or float(np.linalg.norm(dx)) > 0.05:
                return None, res
            x = x + dx
            if float(np.max(np.abs(dx))) < 1e-15:
                break
        g0 = self.extended(x)[0]
        res = float(np.max(np.abs(g0)))
        return (x if res < 1e-8 else None), res


# ---------------------------------------------------------------------------- continuation
@dataclass
class _Trace:
    """One direction of a branch: samples, oriented tangents, where det J is probed for each
    sample (the sample itself, or just off a knot line on the sample's side), the knot
    crossings and why it stopped."""

    x: list[FloatArray]
    t: list[FloatArray]
    probe: list[FloatArray]
    corners: list[int]  # index of the incoming copy of each knot-crossing point (the outgoing copy follows)
    end: str


def _canon(u1: float, u2: float) -> tuple[float, float]:
    a, b = u1 % 1.0, u2 % 1.0
    return (a, b) if a <= b else (b, a)


def _u_dist(p: tuple[float, float], q: tuple[float, float]) -> float:
    d = [abs(p[0] - q[0]) % 1.0, abs(p[1] - q[1]) % 1.0]
    return max(min(d[0], 1 - d[0]), min(d[1], 1 - d[1]))


_KNOT_SIDE = 3e-7  # offset from a knot line at which one-sided derivatives are taken (> _H_U)


_KNOT_TOL = 1e-9  # points this close (in u) to a knot line are on it: a branch running along one is not crossing it


def _next_knot(x: FloatArray, t: FloatArray, n: int) -> tuple[float, int, float]:
    """Distance along t to the next knot line u_i = j/n ahead: (distance, axis i, knot value)."""
    best = (math.inf, -1, 0.0)
    for i in (0, 1):
        if abs(t[i]) < 1e-14:
            continue
        v = x[i] * n
        tol = _KNOT_TOL * n
        k = math.floor(v + tol) + 1 if t[i] > 0 else math.ceil(v - tol) - 1
        d = (k / n - x[i]) / t[i]
        if d < best[0]:
            best = (d, i, k / n)
    return best


def _crossed_knot(xa: FloatArray, xb: FloatArray, n: int) -> tuple[int, float] | None:
    """A knot line strictly between two points (axis, value), if any."""
    for i in (0, 1):
        ka, kb = math.floor(xa[i] * n), math.floor(xb[i] * n)
        if ka != kb:
            knot = max(ka, kb) / n
            if min(abs(xa[i] - knot), abs(xb[i] - knot)) > _KNOT_TOL:
                return i, knot
    return None


def _trace_direction(
    sys: _System, x0: FloatArray, t0: FloatArray, lam_lo: float, lam_hi: float, cfg: ContinuationSettings
) -> _Trace:
    """Follow the branch from x0 along +t0 until it leaves the range or stops.

    Type 2 systems contain κ, whose derivative jumps at the knots: there the branch has a
    corner. Each crossing of a knot line is solved exactly ({F = 0, u_i = knot}) and the
    branch restarts from it along the tangent of the far side; if λ reverses there, the
    crossing is a (corner) fold.
    """
    tr = _Trace([x0], [t0], [x0], [], "steps")
    x, t = x0, t0
    h = cfg.step
    cos_max = math.cos(math.radians(cfg.max_turn_deg))
    travelled = 0.0
    n = sys.blend.a.n_control
    kinked = sys.typ != "1"
    seen: set[tuple[int, int, int, float]] = set()  # knot crossings passed (a second pass is a loop)
    for _ in range(cfg.max_steps):
        if h < cfg.min_step:
            tr.end = "stalled"
            return tr
        crossing: tuple[int, float] | None = None
        if kinked:
            dk, ik, knot = _next_knot(x, t, n)
            if dk <= h:
                crossing = (ik, knot)
        xn: FloatArray | None = None
        tn: FloatArray | None = None
        iters = 0
        if crossing is None:
            xp = x + h * t
            xn, iters = sys.correct(xp, t, cfg.tol, max_move=0.5 * h + 1e-9)
            if xn is not None and kinked:
                crossing = _crossed_knot(x, xn, n)
                if crossing is not None:
                    xn = None
            if crossing is None:
                tt = None if xn is None else sys.tangent(xn)
                if tt is None:
                    h *= 0.5
                    continue
                tn = tt if float(tt @ t) >= 0 else -1.0 * tt
                if float(tn @ t) < cos_max and h > cfg.corner_step:
                    h *= 0.5
                    continue
        if crossing is not None:
            got = _cross_knot(sys, x, t, crossing[0], crossing[1], h)
            if got is None:
                h *= 0.5
                continue
            xk, t_in, t_out, side = got
            key = (crossing[0], round(float(xk[1 - crossing[0]]) * 1e9), round(float(xk[2]) * 1e9), side)
            if key in seen:  # round a loop again (e.g. a small one about the corner of four cells)
                tr.end = "closed"
                return tr
            seen.add(key)
            e = np.zeros(3)
            e[crossing[0]] = _KNOT_SIDE * side
            tr.x.extend([xk, xk.copy()])
            tr.t.extend([t_in, t_out])
            tr.probe.extend([xk - e, xk + e])
            tr.corners.append(len(tr.x) - 2)
            travelled += float(np.linalg.norm(xk - x))
            x, t = xk, t_out
        else:
            assert xn is not None and tn is not None
            travelled += float(np.linalg.norm(xn - x))
            x, t = xn, tn
            tr.x.append(x)
            tr.t.append(t)
            tr.probe.append(x)
            h = min(h * 1.6, cfg.max_step) if iters <= 2 else (h * 0.6 if iters >= 5 else h)
        if not lam_lo <= x[2] <= lam_hi:
            tr.end = "range"
            return tr
        gap = abs(((x[0] - x[1]) + 0.5) % 1.0 - 0.5)
        if gap < _DIAG_U:
            tr.end = "diagonal"
            return tr
        s = float(sys.friction(x)[0])
        if not np.isfinite(s) or (sys.typ != "1" and s > S_MAX):
            tr.end = "S"
            return tr
        if travelled > 4 * h and _passes(tr.x[-2], x, x0) < 1e-6 + 1e-3 * h:
            tr.end = "closed"
            return tr
    return tr


def _passes(xa: FloatArray, xb: FloatArray, p: FloatArray) -> float:
    """Distance from the point p (or its swap / periodic copies) to the segment [xa, xb]."""
    best = math.inf
    ab = xb - xa
    den = float(ab @ ab)
    for v in ((p[0], p[1]), (p[1], p[0])):
        q = np.array([v[0], v[1], p[2]])
        q[:2] += np.round(xa[:2] - q[:2])
        f = 0.0 if den == 0 else min(max(float((q - xa) @ ab) / den, 0.0), 1.0)
        best = min(best, float(np.linalg.norm(xa + f * ab - q)))
    return best


def _cross_knot(
    sys: _System, x: FloatArray, t: FloatArray, axis: int, knot: float, h: float
) -> tuple[FloatArray, FloatArray, FloatArray, float] | None:
    """The branch's crossing of the knot line u_axis = knot ahead of x: (point, tangents on the
    near and the far side, crossing direction ±1), or None."""
    if abs(t[axis]) < 1e-14:
        return None
    d = (knot - x[axis]) / t[axis]
    xk = sys.on_knot(x + max(d, 0.0) * t, axis, knot)
    if xk is None or float(np.linalg.norm(xk - x)) > 1.5 * max(d, 0.0) + h:
        return None
    side = 1.0 if xk[axis] > x[axis] or (xk[axis] == x[axis] and t[axis] > 0) else -1.0
    e = np.zeros(3)
    e[axis] = _KNOT_SIDE * side
    t_in, t_out = sys.tangent(xk - e), sys.tangent(xk + e)
    if t_in is None or t_out is None:
        return None
    # both one-sided tangents point across the line, in the direction of travel
    if abs(t_in[axis]) > 1e-9 and abs(t_out[axis]) > 1e-9:
        t_in = t_in if t_in[axis] * side > 0 else -t_in
        t_out = t_out if t_out[axis] * side > 0 else -t_out
    else:
        t_in = t_in if float(t_in @ t) > 0 else -t_in
        t_out = t_out if float(t_out @ t_in) > 0 else -t_out
    return xk, t_in, t_out, side


def _trace_branch(
    sys: _System, x0: FloatArray, lam_lo: float, lam_hi: float, cfg: ContinuationSettings
) -> tuple[FloatArray, FloatArray, FloatArray, list[int], tuple[str, str]] | None:
    """Both directions from a root x0: samples (m, 3), oriented tangents (m, 3), det-J probe
    points (m, 3), knot crossings (index of the incoming copy) and end reasons."""
    t0 = sys.tangent(x0)
    if t0 is None:
        return None
    if t0[2] < 0:
        t0 = -t0
    fwd = _trace_direction(sys, x0, t0, lam_lo, lam_hi, cfg)
    if fwd.end == "closed":
        return np.array(fwd.x), np.array(fwd.t), np.array(fwd.probe), fwd.corners, ("closed", "closed")
    bwd = _trace_direction(sys, x0, -t0, lam_lo, lam_hi, cfg)
    m = len(bwd.x)
    xs = [*bwd.x[:0:-1], *fwd.x]
    ts = [*(-tt for tt in bwd.t[:0:-1]), *fwd.t]
    probes = [*bwd.probe[:0:-1], *fwd.probe]
    # reversed: the backward trace's copy pair (j, j + 1) lands at (m - 2 - j, m - 1 - j)
    corners = sorted([m - 2 - j for j in bwd.corners] + [m - 1 + j for j in fwd.corners])
    return np.array(xs), np.array(ts), np.array(probes), corners, (bwd.end, fwd.end)


# ---------------------------------------------------------------------------- events
def _regula_falsi(sys: _System, xa: FloatArray, xb: FloatArray, da: float, db: float, tol: float) -> FloatArray:
    """The zero of det J on the branch between samples a and b (Illinois on the chord
    parameter, each point corrected onto the branch across the chord)."""
    chord = xb - xa
    length = float(np.linalg.norm(chord))
    t = chord / length
    lo, hi, flo, fhi = 0.0, 1.0, da, db
    best = xa if abs(da) <= abs(db) else xb
    side = 0
    for _ in range(80):
        th = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not lo < th < hi:
            th = 0.5 * (lo + hi)
        xp = xa + th * chord
        x, _ = sys.correct(xp, t, tol, iterations=10)
        if x is None:
            th = 0.5 * (lo + hi)
            x, _ = sys.correct(xa + th * chord, t, tol, iterations=10)
            if x is None:
                break
        g = float(sys.det(x)[0])
        best = x
        if g == 0.0:
            break
        if (g > 0) == (flo > 0):
            lo, flo = th, g
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = th, g
            if side == 1:
                flo *= 0.5
            side = 1
        if (hi - lo) * length < 1e-14:
            break
    return best


def _secant_along(sys: _System, x_near: FloatArray, x_far: FloatArray, lam_stop: tuple[float, float]) -> float | None:
    """Secant iteration on g(λ) = det J(u(λ), λ) along a branch through which λ is monotone,
    started from two samples on one side (x_near closer to the zero).

    Each iterate is corrected onto the branch at fixed λ. Near a degenerate point the
    corrector loses accuracy (the Jacobian vanishes there); the iteration then stops at its
    last good iterate. None if not even one step succeeded.
    """
    pts = [x_far.copy(), x_near.copy()]
    gs = [float(sys.det(p)[0]) for p in pts]
    lo, hi = min(lam_stop), max(lam_stop)
    last_step = math.inf
    for _ in range(40):
        (x0, x1), (g0, g1) = pts[-2:], gs[-2:]
        if g1 == g0 or x1[2] == x0[2]:
            break
        lam = x1[2] - g1 * (x1[2] - x0[2]) / (g1 - g0)
        step = lam - x1[2]
        if not lo <= lam <= hi or (abs(step) < 1e-7 and abs(step) > 0.5 * last_step):
            break  # outside the range, or no longer converging (round-off)
        guess = x1 + (x1 - x0) * (step / (x1[2] - x0[2]))
        guess[2] = lam
        x = sys.correct_at_lam(guess)
        if x is None:
            break
        pts.append(x)
        gs.append(float(sys.det(x)[0]))
        last_step = abs(step)
        if abs(step) < 1e-13 or gs[-1] == 0.0:
            break
    return float(pts[-1][2]) if len(pts) > 2 else None


def _locate_events(
    sys: _System, branch_id: int, xs: FloatArray, ts: FloatArray, dets: FloatArray, corners: Sequence[int],
    kinds: Sequence[str], lam_range: tuple[float, float], cfg: ContinuationSettings,
) -> list[tuple[int | None, Event]]:  # fmt: skip
    """Events between consecutive samples whose det J changes sign, and knot crossings where λ
    reverses: (index of the sample before the event, or None if the event is a sample, event)."""
    out: list[tuple[int | None, Event]] = []
    lo, hi = lam_range
    edge = 1e-6
    corner_set = set(corners)
    n = sys.blend.a.n_control
    for i in corners:
        if float(ts[i][2]) * float(ts[i + 1][2]) >= 0:
            continue  # the branch goes on through the knot line
        x_k = xs[i]
        axis = int(np.argmin(np.abs(x_k[:2] * n - np.round(x_k[:2] * n))))
        knot = float(x_k[axis])
        lam = float(x_k[2])
        if not lo - edge <= lam <= hi + edge:
            continue
        sides = []
        for j in (max(i - 1, 0), min(i + 2, xs.shape[0] - 1)):
            got = sys.on_knot(xs[j], axis, knot)
            sides.append(float(got[2]) if got is not None and float(np.linalg.norm(got - x_k)) < 1e-6 else lam)
        turn_min = float(ts[i][2]) < 0 < float(ts[i + 1][2])
        s_k = float(sys.friction(x_k)[0])
        before, after = kinds[max(i - 1, 0)], kinds[min(i + 2, len(kinds) - 1)]
        out.append(
            (
                None,
                Event(
                    lam=lam,
                    type="birth" if turn_min else "death",
                    seed_type=sys.typ,
                    friction=s_k,
                    u=np.mod(x_k[:2], 1.0),
                    branch=branch_id,
                    kinds=(before, after),
                    mechanism="fold",
                    lam_sides=(sides[0], sides[1]),
                    residual=float(np.max(np.abs(sys.value(x_k)))),
                    below=() if turn_min else (before, after),
                    above=(before, after) if turn_min else (),
                ),
            )
        )
    for i in range(xs.shape[0] - 1):
        if i in corner_set or not float(np.linalg.norm(xs[i + 1] - xs[i])) > 0:
            continue
        da, db = float(dets[i]), float(dets[i + 1])
        if not (np.isfinite(da) and np.isfinite(db)) or (da > 0) == (db > 0) or da == 0.0:
            continue
        x_star = _regula_falsi(sys, xs[i], xs[i + 1], da, db, cfg.tol)
        lam = float(x_star[2])
        if not lo - edge <= lam <= hi + edge:
            continue
        if abs(float(sys.det(x_star)[0])) > 1e-3 * max(abs(da), abs(db)):
            continue  # det J jumps here (a corner the trace did not resolve), it does not vanish
        fold = (float(xs[i][2]) - lam) * (float(xs[i + 1][2]) - lam) > 0
        sides: list[float] = []
        if fold:
            solved: list[FloatArray] = []
            for xs0 in (xs[i], xs[i + 1]):
                xe, _ = sys.extended_newton(xs0)
                if xe is not None and float(np.linalg.norm(xe - x_star)) < 1e-4:
                    solved.append(xe)
                    sides.append(float(xe[2]))
                else:
                    sides.append(lam)
            if solved:  # the extended system is exact; regula falsi only bracketed it
                x_star = solved[0]
                lam = float(np.mean([x[2] for x in solved]))
            # λ has a local extremum at a fold: a minimum (seeds for λ above) is a birth
            turn_min = float(xs[i][2]) > lam and float(xs[i + 1][2]) > lam
            typ = "birth" if turn_min else "death"
            mech = "fold"
            pair = (kinds[i], kinds[i + 1])
            below, above = ((), pair) if turn_min else (pair, ())
        else:
            for near, far in ((i, i - 1), (i + 1, i + 2)):
                far = min(max(far, 0), xs.shape[0] - 1)
                if far == near:
                    far = i + 1 if near == i else i
                got = _secant_along(sys, xs[near], xs[far], (lo - cfg.margin, hi + cfg.margin))
                sides.append(lam if got is None else got)
            mech = "degenerate"
            up = float(xs[i + 1][2]) > float(xs[i][2])
            below, above = ((kinds[i],), (kinds[i + 1],)) if up else ((kinds[i + 1],), (kinds[i],))
            # the corrector slides along a continuum there: take u from the branch samples
            f = (lam - xs[i][2]) / (xs[i + 1][2] - xs[i][2])
            x_star = xs[i] + f * (xs[i + 1] - xs[i])
            if abs(lam - lo) <= edge:
                typ = "birth"
            elif abs(lam - hi) <= edge:
                typ = "death"
            else:
                typ = "transition"
        s_star = float(sys.friction(x_star)[0])
        res = float(np.max(np.abs(sys.extended(x_star)[0])))
        out.append(
            (
                i,
                Event(
                    lam=lam,
                    type=typ,
                    seed_type=sys.typ,
                    friction=s_star,
                    u=np.mod(x_star[:2], 1.0),
                    branch=branch_id,
                    kinds=(kinds[i], kinds[i + 1]),
                    mechanism=mech,
                    lam_sides=(sides[0], sides[1]),
                    residual=res,
                    below=below,
                    above=above,
                ),
            )
        )
    return out


def _kinds(blend: Blend, typ: str, xs: FloatArray, keep: set[int], every: int = 6) -> tuple[str, ...]:
    """Kind of each sample (the ridge test of :func:`graspcore.seeds.classify_type2_batch`).

    Kinds change only at events (a minimum turns into a saddle at a fold) and, rarely, where a
    row of J vanishes: they are computed at every ``every``-th sample and at the samples in
    ``keep`` (next to events), and between two equal ones taken as constant; where two
    computed kinds differ, the run is bisected.
    """
    m = xs.shape[0]
    if typ == "1" or m == 0:
        return tuple("min" for _ in range(m))
    known: dict[int, str] = {}

    def kind(i: int) -> str:
        if i not in known:
            x = xs[i]
            c = blend.contour(float(x[2]), validate=False)
            known[i] = classify_type2_batch(c, [typ], np.array([x[0] % 1.0]), np.array([x[1] % 1.0]))[0]
        return known[i]

    out = [""] * m

    def fill(a: int, b: int) -> None:
        ka, kb = kind(a), kind(b)
        out[a], out[b] = ka, kb
        if b - a <= 1:
            return
        if ka == kb:
            out[a + 1 : b] = [ka] * (b - a - 1)
            return
        mid = (a + b) // 2
        fill(a, mid)
        fill(mid, b)

    marks = sorted({*range(0, m, max(1, every)), m - 1, *(i for i in keep if 0 <= i < m)})
    if len(marks) == 1:
        out[0] = kind(0)
    for a, b in itertools.pairwise(marks):
        fill(a, b)
    return tuple(out)


# ---------------------------------------------------------------------------- the morph
def seeds_on_blend(blend: Blend, lam: float, mu_static: float = 0.05) -> tuple[tuple[Seed, ...], tuple[str, ...]]:
    """The ordinary seed search (with the parallel-jaw starts, as in :func:`analyze`) on the
    blend at λ."""
    c = blend.contour(lam, validate=False)
    fields = seed_fields(c)  # refined at tight bends, as in analyze
    return find_seeds_with_notes(fields, mu_static=mu_static, hull_starts=jaw_profile(c, 180).type1_starts())


def trace_morph(
    a: Contour | Blend,
    b: Contour | None = None,
    samples: int = 11,
    lam_range: tuple[float, float] = (0.0, 1.0),
    settings: ContinuationSettings | None = None,
    progress: ProgressFn | None = None,
    cancelled: Callable[[], bool] | None = None,
    types: Sequence[str] = ("1", "2s", "2a"),
) -> MorphResult:
    """Follow every seed (type 1, 2s, 2a) through the blend of ``a`` into ``b``.

    Parameters
    ----------
    a, b : the two contours (``b`` is refitted to ``a``'s control-point count if needed), or a
        :class:`Blend` as ``a`` and no ``b``.
    samples : number of evenly spaced λ where the seed search looks for new branches (a
        pair born and dead between two samples is missed unless an older branch leads to it).
    lam_range : the traced range of λ.
    settings : continuation step control.
    progress : called with (fraction done, message).
    cancelled : polled before each λ sample's seed search; True stops the trace (the result
        holds what was found until then).
    types : seed types to follow.

    Returns
    -------
    MorphResult
    """
    t_start = time.perf_counter()
    cfg = settings or ContinuationSettings()
    if isinstance(a, Blend):
        blend = a
    else:
        if b is None:
            raise ValueError("trace_morph needs two contours or one Blend")
        blend = make_blend(a, b)
    lo, hi = float(lam_range[0]), float(lam_range[1])
    if not hi > lo:
        raise ValueError("lam_range must be increasing")
    lam_samples = np.linspace(lo, hi, max(2, int(samples)))
    systems = {typ: _System(blend, typ) for typ in types}
    traced: list[tuple[str, FloatArray, FloatArray, FloatArray, list[int], tuple[str, str]]] = []
    notes: list[str] = []
    t_search = 0.0
    n_continua = 0
    stalled = 0
    for k, lam in enumerate(lam_samples):
        if cancelled is not None and cancelled():
            notes.append("the trace was cancelled")
            break
        if progress is not None:
            progress(k / lam_samples.size, f"seed search at λ = {lam:.3f}")
        t0 = time.perf_counter()
        seeds, _ = seeds_on_blend(blend, float(lam))
        t_search += time.perf_counter() - t0
        for sd in seeds:
            if sd.type not in systems:
                continue
            if not sd.isolated:
                n_continua += 1
                continue
            root = np.array([float(sd.grasp.u[0]), float(sd.grasp.u[1]), float(lam)])
            if _on_known_branch(systems[sd.type], root, [tr for tr in traced if tr[0] == sd.type]):
                continue
            got = _trace_branch(systems[sd.type], root, lo - cfg.margin, hi + cfg.margin, cfg)
            if got is None:
                notes.append(f"a type {sd.type} seed at λ = {lam:.3f} could not be followed (singular system)")
                continue
            stalled += got[-1].count("stalled")
            traced.append((sd.type, *got))
    if n_continua:
        notes.append(
            f"{n_continua} seed-search roots lay on continua (non-isolated, e.g. the straight sides of a wedge) "
            "and start no branch"
        )
    if stalled:
        notes.append(f"{stalled} branch end(s) stopped where the step size collapsed")
    if progress is not None:
        progress(0.95, "locating events")
    t1 = time.perf_counter()
    branches: list[Branch] = []
    events: list[Event] = []
    for typ, xs, ts, probes, corners, ends in traced:
        sys = systems[typ]
        bid = len(branches)
        dets = sys.det(probes)
        flips = np.flatnonzero(np.sign(dets[:-1]) != np.sign(dets[1:]))
        near = {int(i) + d for i in [*flips, *corners] for d in (-1, 0, 1, 2)}
        kinds = _kinds(blend, typ, xs, near)
        found = _locate_events(sys, bid, xs, ts, dets, corners, kinds, (lo, hi), cfg)
        # put each event's exact point into the samples, so the diagram turns at the fold
        xs_l, dets_l, kinds_l = list(xs), list(dets), list(kinds)
        for i, ev in sorted(((i, ev) for i, ev in found if i is not None), key=lambda p: -p[0]):
            xs_l.insert(i + 1, np.array([ev.u[0], ev.u[1], ev.lam]))
            dets_l.insert(i + 1, 0.0)
            kinds_l.insert(i + 1, kinds_l[i])
        arr = np.array(xs_l)
        fr = sys.friction(arr)
        branches.append(
            Branch(
                id=bid,
                type=typ,
                lam=arr[:, 2].copy(),
                u=np.mod(arr[:, :2], 1.0),
                friction=np.asarray(fr, dtype=np.float64),
                kind=tuple(kinds_l),
                det_j=np.array(dets_l),
                ends=ends,
            )
        )
        events.extend(ev for _, ev in found)
    events.sort(key=lambda ev: ev.lam)
    t2 = time.perf_counter()
    if progress is not None:
        progress(1.0, "done")
    timings = {
        "search": t_search * 1e3,
        "continuation": (t1 - t_start - t_search) * 1e3,
        "events": (t2 - t1) * 1e3,
        "total": (t2 - t_start) * 1e3,
    }
    return MorphResult(
        blend=blend,
        lam_range=(lo, hi),
        samples=lam_samples,
        branches=tuple(branches),
        events=tuple(events),
        notes=tuple(notes),
        timings=timings,
    )


def _canon_dist(u: FloatArray, key: tuple[float, float]) -> FloatArray:
    """Distance in u (max norm, periodic, either finger order) from points (m, 2) to a pair."""

    def wrap(d: FloatArray) -> FloatArray:
        return np.abs(np.remainder(d + 0.5, 1.0) - 0.5)

    same = np.maximum(wrap(u[:, 0] - key[0]), wrap(u[:, 1] - key[1]))
    swap = np.maximum(wrap(u[:, 0] - key[1]), wrap(u[:, 1] - key[0]))
    return np.minimum(same, swap)


def _on_known_branch(sys: _System, root: FloatArray, traced: Sequence[tuple[object, ...]]) -> bool:
    """Whether a root (u1, u2, λ) lies on one of the traced branches of its type."""
    lam = float(root[2])
    key = _canon(float(root[0]), float(root[1]))
    for tr in traced:
        xs = np.asarray(tr[1], dtype=np.float64)
        lam_s = xs[:, 2]
        if bool(np.any((np.abs(lam_s - lam) < 1e-12) & (_canon_dist(xs[:, :2], key) < 1e-6))):
            return True  # a sample landing on the root itself
        seg = np.flatnonzero((np.minimum(lam_s[:-1], lam_s[1:]) <= lam) & (np.maximum(lam_s[:-1], lam_s[1:]) >= lam))
        if seg.size == 0:
            continue
        xa, xb = xs[seg], xs[seg + 1]
        dl = xb[:, 2] - xa[:, 2]
        f = np.where(dl == 0, 0.0, (lam - xa[:, 2]) / np.where(dl == 0, 1.0, dl))
        guesses = xa + f[:, None] * (xb - xa)
        guesses[:, 2] = lam
        dist = _canon_dist(guesses[:, :2], key)
        for g, d in zip(guesses[dist < 0.05], dist[dist < 0.05], strict=True):
            x = sys.correct_at_lam(g)
            if x is not None and _u_dist(_canon(float(x[0]), float(x[1])), key) < 1e-6:
                return True
            if x is None and d < 2e-3:
                return True
    return False


def _unique_points(points: list[tuple[FloatArray, float, str]]) -> list[tuple[FloatArray, float, str]]:
    out: list[tuple[FloatArray, float, str]] = []
    for p in points:
        key = _canon(float(p[0][0]), float(p[0][1]))
        if all(_u_dist(key, _canon(float(q[0][0]), float(q[0][1]))) > 1e-9 for q in out):
            out.append(p)
    return out
