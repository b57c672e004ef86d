"""Finger models of a two-finger parallel gripper and which grasps they can reach.

Two finger types (``docs/MATH.md``, "Gripper reachability"):

- **thin**: vertical cylinders of radius ρ. A finger touching the contour at r (outward normal
  n) has its axis at c = r + ρ n. It fits there iff the concave curvature is gentler than
  1/ρ (κ > -1/ρ) and the finger disc about c does not overlap the body anywhere else
  (distance from c to the curve ≥ ρ). The jaw axis runs through the two finger axes; for a
  type 1 or 2s grasp it is parallel to the chord.
- **plates**: parallel flat plates. Both contacts must lie on the convex hull (the plate line
  is a supporting line, so it cannot cut the body), the contour normals there must be
  antiparallel (the plates are parallel: only the anti-symmetry set is reachable) and both
  contacts must fit on the plate faces.

For both, the jaw width at contact must lie between the smallest opening
(``max_opening - 2 stroke``) and the largest opening less the approach clearance, and the
fingers must move from the open position to contact without passing through the body.

Everything here is planar geometry in the contour's own frame (metres); the arm and the
table are the app's business.
"""

from __future__ import annotations

import itertools
import math
import threading
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray
from graspcore.contour import Contour, refine_nearest
from graspcore.cspace import CSpaceMap
from graspcore.errors import ContourError
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.jaws import jaw_profile
from graspcore.seeds import Seed

if TYPE_CHECKING:
    from scipy.spatial import KDTree

    from graspcore.families import FamilySeed

BoolArray = NDArray[np.bool_]
FingerKind = Literal["thin", "plates"]
FINGER_KINDS: tuple[FingerKind, ...] = ("thin", "plates")

# Plates are parallel: the contour normals at the two contacts must be antiparallel to this.
PARALLEL_TOL_DEG = 0.5
# Fraction of the plate width kept free at each edge of a plate face.
PLATE_EDGE_MARGIN = 0.1
# Penetration accepted as touching, relative to the finger radius (plus the polyline's sagitta).
REL_TOL = 1e-3

# Reach codes, most fundamental first (the mask stores their index).
CODES = ("ok", "infeasible", "concave", "collision", "hull", "parallel", "offset", "wide", "narrow", "push", "sweep")
CODE_INDEX = {c: i for i, c in enumerate(CODES)}
SHORT = {
    "ok": "reachable",
    "infeasible": "a finger would pull",
    "concave": "concave bend too tight for the finger",
    "collision": "finger would overlap the body",
    "hull": "contact inside the convex hull",
    "parallel": "normals not antiparallel",
    "offset": "contacts do not fit on the plates",
    "wide": "wider than the opening",
    "narrow": "narrower than the stroke allows",
    "push": "jaw would not push into the body",
    "sweep": "finger would hit the body while closing",
}


@dataclass(frozen=True)
class GripperModel:
    """A two-finger parallel gripper.

    Attributes
    ----------
    finger : "thin" (cylinders) or "plates" (parallel flat plates).
    radius : thin finger radius ρ (m).
    plate_width : width of a plate face along the contour tangent (m).
    plate_thickness : plate thickness along the jaw axis (m).
    max_opening : distance between the two contact faces when fully open (m).
    stroke : travel of each finger (m); the smallest opening is ``max_opening - 2 stroke``.
    clearance : extra opening beyond the jaw width at contact while approaching (m, total).
    """

    finger: FingerKind = "thin"
    radius: float = 0.004
    plate_width: float = 0.03
    plate_thickness: float = 0.006
    max_opening: float = 0.10
    stroke: float = 0.045
    clearance: float = 0.01

    def __post_init__(self) -> None:
        if self.finger not in FINGER_KINDS:
            raise ValueError(f"finger must be one of {FINGER_KINDS}, got {self.finger!r}")
        for name in ("radius", "plate_width", "plate_thickness", "max_opening", "stroke"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive length, got {v!r}")
        if not (math.isfinite(self.clearance) and self.clearance >= 0):
            raise ValueError(f"clearance must be a non-negative length, got {self.clearance!r}")
        if 2 * self.stroke > self.max_opening:
            raise ValueError(
                f"a stroke of {self.stroke * 1e3:.3g} mm per finger closes beyond zero from an opening of "
                f"{self.max_opening * 1e3:.3g} mm"
            )

    @property
    def min_opening(self) -> float:
        """Smallest distance between the contact faces (fully closed)."""
        return self.max_opening - 2.0 * self.stroke

    @property
    def thin(self) -> bool:
        return self.finger == "thin"

    def describe(self) -> str:
        """One line: finger type and size, opening range."""
        size = f"radius {self.radius * 1e3:.3g} mm" if self.thin else f"plates {self.plate_width * 1e3:.3g} mm wide"
        return (
            f"{'thin fingers' if self.thin else 'parallel plates'} ({size}), opening "
            f"{self.min_opening * 1e3:.3g}–{self.max_opening * 1e3:.3g} mm"
        )


def thin(radius: float = 0.004, **kw: float) -> GripperModel:
    """Thin cylindrical fingers of radius ``radius`` (other fields as :class:`GripperModel`)."""
    return GripperModel(finger="thin", radius=radius, **kw)  # type: ignore[arg-type]


def plates(width: float = 0.03, thickness: float = 0.006, **kw: float) -> GripperModel:
    """Parallel plates ``width`` wide (other fields as :class:`GripperModel`)."""
    return GripperModel(finger="plates", plate_width=width, plate_thickness=thickness, **kw)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class JawPlacement:
    """Where the closed fingers sit on a grasp, in the contour's frame.

    Attributes
    ----------
    contacts : (2, 2) the grasp points r1, r2.
    axis : (2,) unit jaw axis e, from finger 1 towards finger 2 (finger 1 closes along +e).
    centre : (2,) palm centre on the jaw line, midway between the contact faces.
    width : distance between the two contact faces along e (the jaw opening at contact).
    faces : (2, 2) the contact-face points of the fingers on the jaw line, ``centre ∓ width/2 e``.
    offsets : (2, 2) each contact relative to its face point, in jaw coordinates (along e,
        along e⊥ = e rotated +90°): where on the finger the contact lies.
    finger_centres : (2, 2) thin: the finger axes r + ρ n; plates: the face points.
    tilt : angle (rad) between the jaw axis and the chord direction d.
    """

    contacts: FloatArray
    axis: FloatArray
    centre: FloatArray
    width: float
    faces: FloatArray
    offsets: FloatArray
    finger_centres: FloatArray
    tilt: float

    @property
    def normal(self) -> FloatArray:
        """e⊥: the jaw axis rotated +90°."""
        return np.array([-self.axis[1], self.axis[0]])


@dataclass(frozen=True, eq=False)
class Reach:
    """Whether a gripper can take a grasp.

    Attributes
    ----------
    reachable : True if every check passes.
    reason : empty if reachable, else every failed check as sentences.
    code : the first failed check (see :data:`CODES`), "ok" if reachable.
    opening : jaw opening needed on approach (width at contact + clearance), m.
    placement : the finger placement (None if the grasp is degenerate).
    codes : every failed check.
    """

    reachable: bool
    reason: str
    code: str
    opening: float
    placement: JawPlacement | None
    codes: tuple[str, ...] = field(default=())

    @property
    def short(self) -> str:
        """A few words for a table row."""
        return SHORT.get(self.code, self.code)


@dataclass(frozen=True, eq=False)
class ReachMask:
    """Reachability on the C-space grid (axis 0 = s1, axis 1 = s2, node i at s_i = i L / n).

    Attributes
    ----------
    reachable : (n, n) bool.
    code : (n, n) int8 index into :data:`CODES` of the first failed check (0 where reachable).
    contact_ok : (n,) whether a finger fits at each node on its own.
    width : (n, n) jaw width at contact (NaN for plates off the jaw curve).
    centre : (n, n, 2) palm centre in the contour frame (NaN for plates off the jaw curve).
    axis_angle : (n, n) jaw axis angle atan2(e_y, e_x) (NaN for plates off the jaw curve).
    """

    reachable: BoolArray
    code: NDArray[np.int8]
    contact_ok: BoolArray
    width: FloatArray
    centre: FloatArray
    axis_angle: FloatArray

    @property
    def n(self) -> int:
        return int(self.reachable.shape[0])

    def fraction(self) -> float:
        """Fraction of grid pairs that are reachable."""
        return float(np.mean(self.reachable))


# ---------------------------------------------------------------------- body geometry
@dataclass(frozen=True, eq=False)
class _Body:
    """The contour as a closed polyline with a k-d tree over its vertices (cached per contour)."""

    points: FloatArray  # (m, 2)
    tree: KDTree
    h_max: float  # longest polyline edge
    sagitta: float  # largest distance between the polyline and the curve (bound)
    polygon: Any  # prepared shapely Polygon of the polyline


_BODIES: weakref.WeakKeyDictionary[Contour, _Body] = weakref.WeakKeyDictionary()
_BODIES_LOCK = threading.Lock()


def _body(contour: Contour) -> _Body:
    with _BODIES_LOCK:
        got = _BODIES.get(contour)
    if got is not None:
        return got
    pts = np.asarray(contour.dense_points, dtype=np.float64)
    edges = np.hypot(*(np.roll(pts, -1, axis=0) - pts).T)
    kappa = np.abs(contour.frame(contour.dense_u, with_s=False, with_dkappa=False).kappa)
    import shapely

    poly = shapely.Polygon(pts)
    shapely.prepare(poly)
    body = _Body(
        points=pts,
        tree=_kdtree(pts),
        h_max=float(edges.max()),
        sagitta=float(np.max(edges**2 * np.maximum(kappa, np.roll(kappa, -1))) / 8.0),
        polygon=poly,
    )
    with _BODIES_LOCK:
        _BODIES[contour] = body
    return body


def _cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _point_segment_distance(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    den = np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-300)
    t = np.clip(np.einsum("...i,...i->...", p - a, ab) / den, 0.0, 1.0)
    q = a + t[..., None] * ab
    return np.hypot(*(p - q).T) if p.ndim == 2 else np.linalg.norm(p - q, axis=-1)


def segment_segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> FloatArray:
    """Distance between 2-D segments [p0, p1] and [q0, q1] (arrays (k, 2), row-wise)."""
    d1 = p1 - p0
    d2 = q1 - q0
    o1 = _cross2(d1, q0 - p0)
    o2 = _cross2(d1, q1 - p0)
    o3 = _cross2(d2, p0 - q0)
    o4 = _cross2(d2, p1 - q0)
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    dist = np.minimum(
        np.minimum(_point_segment_distance(p0, q0, q1), _point_segment_distance(p1, q0, q1)),
        np.minimum(_point_segment_distance(q0, p0, p1), _point_segment_distance(q1, p0, p1)),
    )
    return np.where(crossing, 0.0, dist)


# above this many possible keys, the sort of np.unique; below, a mask over all of them
_MASK_KEYS = 1 << 25


def _sorted_unique(key: NDArray[np.intp], bound: int) -> NDArray[np.intp]:
    """``np.unique(key)`` of keys in [0, bound): a mask and its nonzero indices (O(bound + k),
    no sort; 5-10x faster for the body's near edges) unless ``bound`` is large."""
    if bound > _MASK_KEYS:
        return np.unique(key)
    seen = np.zeros(bound, dtype=bool)
    seen[key] = True
    return np.flatnonzero(seen)


def body_distance(
    contour: Contour, a: ArrayLike, b: ArrayLike | None = None, search: float | None = None
) -> FloatArray:
    """Distance from points (or segments [a, b]) to the contour curve.

    Parameters
    ----------
    contour : the body.
    a : (k, 2) points (or segment starts).
    b : (k, 2) segment ends; None for points.
    search : only distances up to about this are exact; farther ones are reported as
        ``inf`` (bounded work: only polyline edges near each query are examined). None: the
        contour size (everything exact).

    Returns
    -------
    (k,) distances (the curve is its dense polyline, within :attr:`_Body.sagitta`).
    """
    body = _body(contour)
    pa = np.atleast_2d(np.asarray(a, dtype=np.float64))
    pb = pa if b is None else np.atleast_2d(np.asarray(b, dtype=np.float64))
    k = pa.shape[0]
    out = np.full(k, np.inf)
    if k == 0:
        return out
    reach = float(contour.size if search is None else search)
    mid = 0.5 * (pa + pb)
    half = 0.5 * np.hypot(*(pb - pa).T)
    radii = half + reach + body.h_max
    m = body.points.shape[0]
    hits = body.tree.query_ball_point(mid, radii)
    sizes = np.fromiter((len(h) for h in hits), dtype=np.intp, count=k)
    total = int(sizes.sum())
    if total == 0:
        return out
    v = np.fromiter(itertools.chain.from_iterable(hits), dtype=np.intp, count=total)
    i = np.repeat(np.arange(k, dtype=np.intp), sizes)
    # the edges (j, j + 1) touching a near vertex, once per query, ordered by query then edge
    key = _sorted_unique(np.concatenate([i * m + v, i * m + (v - 1) % m]), k * m)
    r, c = key // m, key % m
    q0 = body.points[c]
    q1 = body.points[(c + 1) % m]
    d = segment_segment_distance(pa[r], pb[r], q0, q1)
    np.minimum.at(out, r, d)
    return out


def curve_distance(contour: Contour, points: ArrayLike, search: float | None = None) -> FloatArray:
    """Distance from points (k, 2) to the spline itself (not its polyline).

    The nearest polyline edge (within ``search``; farther points give ``inf``) gives a start
    for Newton's method on ``|r(u) - p|²``, so the result is exact to round-off for points
    closer to the curve than its radius of curvature.
    """
    body = _body(contour)
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    k = p.shape[0]
    out = np.full(k, np.inf)
    if k == 0:
        return out
    reach = float(contour.size if search is None else search)
    m = body.points.shape[0]
    dist, idx = body.tree.query(p, k=1, distance_upper_bound=reach + body.h_max)
    found = np.isfinite(dist)
    if not found.any():
        return out
    pf = p[found]
    v = idx[found].astype(np.intp)
    # the better of the two edges at the nearest vertex, and the foot's fraction along it
    best_u = np.empty(v.size)
    best_d = np.full(v.size, np.inf)
    for j0 in (v - 1, v):
        a = body.points[j0 % m]
        b = body.points[(j0 + 1) % m]
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", pf - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
        d = np.hypot(*(a + t[:, None] * ab - pf).T)
        better = d < best_d
        best_d = np.where(better, d, best_d)
        best_u = np.where(better, ((j0 % m) + t) / m, best_u)
    u = refine_nearest(contour, pf, best_u, 1.0 / m, 8)
    exact = np.hypot(*(contour.point(u) - pf).T)
    res = np.minimum(exact, best_d + body.sagitta)
    res = np.where(res <= reach, res, np.inf)
    out[found] = res
    return out


def inside_body(contour: Contour, points: ArrayLike) -> BoolArray:
    """Whether points (k, 2) lie strictly inside the contour (its dense polyline)."""
    import shapely

    body = _body(contour)
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    return np.asarray(shapely.contains_xy(body.polygon, p[:, 0], p[:, 1]), dtype=bool)


def touch_tolerance(contour: Contour, gripper: GripperModel) -> float:
    """Overlap accepted as touching (m): REL_TOL ρ plus twice the polyline's sagitta."""
    return REL_TOL * gripper.radius + 2.0 * _body(contour).sagitta


# ---------------------------------------------------------------------- single contacts
@dataclass(frozen=True, eq=False)
class ContactFit:
    """Whether a finger fits at contact points on their own (arrays of shape (k,)).

    Attributes
    ----------
    ok : the finger fits.
    code : "ok", "concave", "collision" (thin) or "hull" (plates) per point.
    kappa : curvature at the point.
    clearance : thin: distance from the finger axis to the body minus ρ (≈ 0 where the finger
        only touches at the contact, negative where it overlaps the body); plates: NaN.
    """

    ok: BoolArray
    code: tuple[str, ...]
    kappa: FloatArray
    clearance: FloatArray


def contact_fit(contour: Contour, u: ArrayLike, gripper: GripperModel) -> ContactFit:
    """Check each contact parameter ``u`` (k,) for a finger of ``gripper`` on its own."""
    uu = np.atleast_1d(np.asarray(u, dtype=np.float64))
    fr = contour.frame(uu, with_s=False, with_dkappa=False)
    k = uu.size
    if not gripper.thin:
        hull = contour.on_hull(uu)
        return ContactFit(
            ok=hull, code=tuple("ok" if h else "hull" for h in hull), kappa=fr.kappa, clearance=np.full(k, np.nan)
        )
    rho = gripper.radius
    tol = touch_tolerance(contour, gripper)
    centres = fr.r + rho * fr.n
    dist = curve_distance(contour, centres, search=2.0 * rho)
    clearance = np.where(np.isfinite(dist), dist - rho, rho)
    concave = fr.kappa <= -1.0 / rho
    collide = (clearance < -tol) | inside_body(contour, centres)
    # per point, vectorised (a Python loop over numpy booleans cost ~0.3 µs a point)
    codes = tuple(np.where(concave, "concave", np.where(collide, "collision", "ok")).tolist())
    return ContactFit(ok=~concave & ~collide, code=codes, kappa=fr.kappa, clearance=clearance)


# ---------------------------------------------------------------------- grasps
def _unit(v: FloatArray) -> FloatArray:
    n = float(np.hypot(v[0], v[1]))
    return v / n if n > 0 else v * np.nan


def placement(contour: Contour, grasp: Grasp, gripper: GripperModel) -> JawPlacement:
    """Where the closed fingers sit on ``grasp`` (see :class:`JawPlacement`)."""
    r = np.asarray(grasp.points, dtype=np.float64)
    nrm = np.asarray(grasp.normals, dtype=np.float64)
    d = _unit(r[1] - r[0])
    if gripper.thin:
        rho = gripper.radius
        c = r + rho * nrm
        e = _unit(c[1] - c[0])
        faces = np.stack([c[0] + rho * e, c[1] - rho * e])
        width = float(np.hypot(*(c[1] - c[0]))) - 2.0 * rho
        centres = c
    else:
        e = _unit(nrm[1] - nrm[0])
        mid = 0.5 * (r[0] + r[1])
        faces = mid + np.outer((r - mid) @ e, e)
        width = float((r[1] - r[0]) @ e)
        centres = faces
    centre = 0.5 * (faces[0] + faces[1])
    perp = np.array([-e[1], e[0]])
    rel = r - faces
    offsets = np.stack([rel @ e, rel @ perp], axis=1)
    tilt = float(abs(math.atan2(float(_cross2(d, e)), float(d @ e))))
    return JawPlacement(
        contacts=r, axis=e, centre=centre, width=width, faces=faces, offsets=offsets, finger_centres=centres, tilt=tilt
    )


def _mm(x: float) -> str:
    """A length for a sentence: mm with one decimal, µm below a millimetre."""
    return f"{x * 1e6:.0f} µm" if abs(x) < 1e-3 else f"{x * 1e3:.1f} mm"


def _grasp_of(contour: Contour, g: Grasp | Seed) -> Grasp:
    if isinstance(g, Seed):
        return g.grasp
    if isinstance(g, Grasp):
        return g
    u = np.asarray(g, dtype=np.float64).ravel()
    return evaluate_grasp(contour, float(u[0]), float(u[1]))


@overload
def reachability(contour: Contour, grasps: Grasp | Seed, gripper: GripperModel) -> Reach: ...
@overload
def reachability(contour: Contour, grasps: Sequence[Grasp | Seed], gripper: GripperModel) -> list[Reach]: ...
def reachability(
    contour: Contour, grasps: Grasp | Seed | Sequence[Grasp | Seed], gripper: GripperModel
) -> Reach | list[Reach]:
    """Whether ``gripper`` can take each grasp, with the reason if not.

    Parameters
    ----------
    contour : the object.
    grasps : one grasp or seed, or a sequence of them.
    gripper : the finger model and its opening range.

    Returns
    -------
    A :class:`Reach` (one grasp) or a list of them (a sequence).
    """
    if isinstance(grasps, (Grasp, Seed)):
        return _reach_many(contour, [_grasp_of(contour, grasps)], gripper)[0]
    return _reach_many(contour, [_grasp_of(contour, g) for g in grasps], gripper)


def reachable_many(contour: Contour, grasps: Sequence[Grasp | Seed], gripper: GripperModel) -> BoolArray:
    """``[r.reachable for r in reachability(contour, grasps, gripper)]`` as one array (k,),
    without the reasons: for thin fingers every check runs on arrays over all the grasps at
    once, and the closing sweep only for the grasps that pass every other check (a grasp
    that fails one is unreachable whatever its sweep). Each grasp's checks are the same
    arithmetic as :func:`reachability`'s; plates go through :func:`reachability` itself.
    """
    gs = [_grasp_of(contour, g) for g in grasps]
    if not gs:
        return np.zeros(0, dtype=bool)
    if not gripper.thin:
        return np.array([r.reachable for r in _reach_many(contour, gs, gripper)], dtype=bool)
    fit = contact_fit(contour, np.concatenate([g.u for g in gs]), gripper)
    r = np.stack([np.asarray(g.points, dtype=np.float64) for g in gs])  # (k, 2, 2)
    nrm = np.stack([np.asarray(g.normals, dtype=np.float64) for g in gs])
    ok = np.array([bool(g.feasible) for g in gs]) & fit.ok[0::2] & fit.ok[1::2]
    rho = gripper.radius
    c = r + rho * nrm  # the finger axes, as in placement()
    dc = c[:, 1] - c[:, 0]
    clen = np.hypot(dc[:, 0], dc[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where((clen > 0)[:, None], dc / clen[:, None], dc * np.nan)
    width = clen - 2.0 * rho
    ok &= np.all(np.isfinite(e), axis=1) & (width > 0)
    ok &= ~(width + gripper.clearance > gripper.max_opening * (1.0 + 1e-9)) & ~(width < gripper.min_opening)
    push0 = -(nrm[:, 0, 0] * e[:, 0] + nrm[:, 0, 1] * e[:, 1])
    push1 = nrm[:, 1, 0] * e[:, 0] + nrm[:, 1, 1] * e[:, 1]
    ok &= (push0 > 0) & (push1 > 0)
    todo = np.flatnonzero(ok)
    if todo.size:
        sweep = _sweep_arrays(contour, e[todo], c[todo], r[todo], gripper)
        ok[todo] = ~np.any(sweep < -touch_tolerance(contour, gripper), axis=1)
    return ok


def _reach_many(contour: Contour, gs: list[Grasp], gripper: GripperModel) -> list[Reach]:
    """All checks for many grasps; the contact fits and the closing sweeps are batched."""
    if not gs:
        return []
    fit = contact_fit(contour, np.concatenate([g.u for g in gs]), gripper)
    staged = [_checks(contour, g, gripper, fit, 2 * k) for k, g in enumerate(gs)]
    if gripper.thin:
        todo = [k for k, (fails, pl, _) in enumerate(staged) if pl is not None and not _contact_failed(fails)]
        if todo:
            sweeps = sweep_clearances(contour, [staged[k][1] for k in todo], gripper)  # type: ignore[misc]
            tol = touch_tolerance(contour, gripper)
            for k, sweep in zip(todo, sweeps, strict=True):
                for i in range(2):
                    if sweep[i] < -tol:
                        staged[k][0].append(
                            (
                                "sweep",
                                f"finger {i + 1} would pass through the object between the open position and "
                                f"contact (overlap {_mm(-float(sweep[i]))})",
                            )
                        )
    return [_result(fails, opening, pl) for fails, pl, opening in staged]


# ---------------------------------------------------------------------- families
_MEMBER_SAMPLES = 64  # members of a family on which the gripper is tried before refining
_EXTENT_TOL = 1e-9  # the reachable sub-extent's ends, relative to the contour's size


def best_reachable_member(
    contour: Contour, seed: FamilySeed, gripper: GripperModel, mu: float | None = None,
    samples: int = _MEMBER_SAMPLES, part: Contour | None = None, on_part: Callable[[Grasp], Grasp] | None = None,
    on_parts: Callable[[list[Grasp]], list[Grasp]] | None = None,
) -> tuple[FamilySeed, FloatArray]:  # fmt: skip
    """A family judged over its whole extent for ``gripper``: reachable if any member is.

    The family is a 1-parameter set, member λ in [0, 1] (``FamilySeed.u_ends``): a segment of
    double normals between parallel lines, or an arc of diameters of concentric arcs. The
    gripper is tried on ``samples`` equally spaced members; the ends of every run of reachable
    samples are refined by bisection on the reach predicate to 1e-9 of the contour's size (the
    larger finger displacement), not read off the samples.

    Parameters
    ----------
    contour : the piecewise contour the family lies on.
    seed : the family (from the analysis).
    gripper : the finger model.
    mu : friction for the members' safe intervals (default: the seed's ``mu_static``).
    samples : members tried before refining (>= 2).
    part, on_part : for disc fingers (``contour`` the offset their centres follow): the part, and
        the map of an analysed grasp to its contacts on it
        (:meth:`graspcore.analysis.Analysis.on_part`); the reach is checked there.
    on_parts : ``on_part`` of a list of grasps at once, used instead of it when given
        (:meth:`graspcore.analysis.Analysis.on_parts`: the same grasps, a fraction of the time).

    Returns
    -------
    member : the family seed whose representative is its best reachable member, the one with
        the largest safe range (``Seed.safe_range``'s smaller finger half-range at ``mu``;
        of equal ones, the one farthest inside its reachable run), with
        ``reachable_extent`` set. If no member is reachable: ``seed`` itself with an empty
        ``reachable_extent``.
    reachable_extent : (k, 2, 2) the reachable sub-extents ``[[s1a, s2a], [s1b, s2b]]``
        (arc lengths, rows as in ``FamilySeed.extent``; k = 0 if none), in order along λ.

    Raises
    ------
    ValueError : the seed carries no ``u_ends`` or ``samples`` < 2.
    """
    return best_reachable_members(contour, [seed], gripper, mu, samples, part, on_part, on_parts)[0]


def best_reachable_members(
    contour: Contour, seeds: Sequence[FamilySeed], gripper: GripperModel, mu: float | None = None,
    samples: int = _MEMBER_SAMPLES, part: Contour | None = None, on_part: Callable[[Grasp], Grasp] | None = None,
    on_parts: Callable[[list[Grasp]], list[Grasp]] | None = None,
) -> list[tuple[FamilySeed, FloatArray]]:  # fmt: skip
    """:func:`best_reachable_member` of each of ``seeds`` (same arguments, same arithmetic per
    family); the reach checks of all the families' samples, of each bisection round and of the
    runs' middles are made in one :func:`reachable_many` call each (a part's families share the
    per-call cost). A grasp's reach does not depend on the grasps checked with it, up to the
    round-off of :func:`curve_distance`'s Newton steps, which stop together for a call.

    Returns
    -------
    One (member, reachable_extent) per seed, in order, as :func:`best_reachable_member`.
    """
    from graspcore.families import _as_family_seed
    from graspcore.grasp import evaluate_grasps
    from graspcore.seeds import _make_seeds
    from graspcore.stability import safe_intervals, stability_scores

    if samples < 2:
        raise ValueError(f"best_reachable_member: samples must be >= 2, got {samples}")
    m = contour.n_pieces
    ues: list[FloatArray] = []
    bounds: list[tuple[FloatArray, FloatArray]] = []
    for seed in seeds:
        ue = np.asarray(seed.u_ends, dtype=np.float64)
        if ue.shape != (2, 2) or not np.all(np.isfinite(ue)):
            raise ValueError("best_reachable_member: the family seed has no u_ends (build it with the analysis)")
        # each finger stays on its piece; the ends are kept off the joints (one-sided frames)
        piece = np.minimum(np.floor(0.5 * (ue[0] + ue[1]) * m), m - 1)
        ues.append(ue)
        bounds.append(((piece + 1e-12) / m, (piece + 1 - 1e-12) / m))

    def members(f: int, lam: FloatArray) -> FloatArray:
        ue = ues[f]
        u = (1.0 - lam)[:, None] * ue[0] + lam[:, None] * ue[1]
        return np.clip(u, bounds[f][0], bounds[f][1])

    body = contour if part is None else part

    def reach(asked: list[tuple[int, FloatArray]]) -> list[NDArray[np.bool_]]:
        """The reach of members ``lam`` of family ``f`` for each (f, lam), in one batch."""
        sizes = [lam.size for _, lam in asked]
        if sum(sizes) == 0:
            return [np.zeros(0, dtype=bool) for _ in asked]
        u = np.concatenate([members(f, lam) for f, lam in asked])
        grasps = evaluate_grasps(contour, u[:, 0].copy(), u[:, 1].copy())
        if on_parts is not None:
            grasps = on_parts(list(grasps))
        elif on_part is not None:
            grasps = [on_part(g) for g in grasps]
        ok = reachable_many(body, grasps, gripper)
        return np.split(ok, np.cumsum(sizes)[:-1])

    lam = np.linspace(0.0, 1.0, samples)
    oks = reach([(f, lam) for f in range(len(seeds))])
    out: list[tuple[FamilySeed, FloatArray] | None] = [None] * len(seeds)
    live = []
    step = 1.0 / (samples - 1)
    tol = _EXTENT_TOL * contour.size
    rounds: dict[int, int] = {}
    ab: dict[int, tuple[FloatArray, FloatArray]] = {}
    changes: dict[int, NDArray[np.intp]] = {}
    for f, seed in enumerate(seeds):
        ok = oks[f]
        if not np.any(ok):
            empty = np.zeros((0, 2, 2))
            out[f] = (replace(seed, reachable_extent=empty), empty)
            continue
        live.append(f)
        # each change between neighbouring samples: bisect (a reachable, b not) to the tolerance
        ext = np.asarray(seed.extent, dtype=np.float64)
        span = float(np.max(np.abs(ext[1] - ext[0])))
        rounds[f] = max(1, math.ceil(math.log2(max(span * step / tol, 1.0))))
        change = np.flatnonzero(ok[1:] != ok[:-1])
        changes[f] = change
        ab[f] = (np.where(ok[change], lam[change], lam[change + 1]), np.where(ok[change], lam[change + 1], lam[change]))
    for it in range(max(rounds.values(), default=0)):
        going = [f for f in live if it < rounds[f]]
        mids = [0.5 * (ab[f][0] + ab[f][1]) for f in going]
        for f, mid, r in zip(going, mids, reach(list(zip(going, mids, strict=True))), strict=True):
            a, b = ab[f]
            ab[f] = (np.where(r, mid, a), np.where(r, b, mid))
    runs_of: dict[int, FloatArray] = {}
    for f in live:
        ok, change = oks[f], changes[f]
        starts = [0.0] if ok[0] else []
        stops = []
        for c, edge in zip(change, ab[f][0], strict=True):
            (stops if ok[c] else starts).append(float(edge))
        if ok[-1]:
            stops.append(1.0)
        runs_of[f] = np.array(list(zip(starts, stops, strict=True)))
    # the best member: the largest safe range among the reachable samples, the runs' ends and
    # their middles; of equal ones (a family's ranges are often equal along it), the one
    # farthest inside its run, which leaves the most room to place the fingers
    middles_of = {f: runs_of[f].mean(axis=1) for f in live}
    for f, r in zip(live, reach([(f, middles_of[f]) for f in live]), strict=True):
        middles_of[f] = middles_of[f][r]
    for f in live:
        seed, ue, ok, runs = seeds[f], ues[f], oks[f], runs_of[f]
        mu_f = float(seed.mu_static if mu is None else mu)
        ext = np.asarray(seed.extent, dtype=np.float64)
        reachable = (1.0 - runs)[:, :, None] * ext[0][None, None, :] + runs[:, :, None] * ext[1][None, None, :]
        cand = np.unique(np.concatenate([lam[ok], runs.ravel(), middles_of[f]]))
        u = members(f, cand)
        score = stability_scores(safe_intervals(contour, u[:, 0].copy(), u[:, 1].copy(), mu_f))
        run_of = np.clip(np.searchsorted(runs[:, 0], cand, side="right") - 1, 0, len(runs) - 1)
        room = np.minimum(cand - runs[run_of, 0], runs[run_of, 1] - cand)
        near_best = np.flatnonzero(score >= float(np.max(score)) - tol)
        pick = int(near_best[np.argmax(room[near_best])])
        rep = _make_seeds(contour, [("1", float(u[pick, 0]), float(u[pick, 1]), 0.0)], mu_f, [False])[0]
        member = _as_family_seed(rep, ext, seed.family_kind, ue.copy(), reachable)
        out[f] = (replace(member, rank=seed.rank, on_hull=member.on_hull or seed.on_hull), reachable)
    return [o for o in out if o is not None]


def _contact_failed(fails: list[tuple[str, str]]) -> bool:
    return any(c in ("concave", "collision") for c, _ in fails)


def _checks(
    contour: Contour, g: Grasp, gripper: GripperModel, fit: ContactFit, at: int
) -> tuple[list[tuple[str, str]], JawPlacement | None, float]:
    """Every check but the closing sweep: (failures, placement, opening needed)."""
    fails: list[tuple[str, str]] = []
    if not g.feasible:
        cos_b = [-(g.normals[0] @ _unit(g.points[1] - g.points[0])), g.normals[1] @ _unit(g.points[1] - g.points[0])]
        which = [str(i + 1) for i in range(2) if not cos_b[i] > 0] or ["1"]
        fails.append(("infeasible", f"finger {' and '.join(which)} would pull: the chord leaves the body there"))
    for i in range(2):
        code = fit.code[at + i]
        if code == "concave":
            fails.append(
                (
                    "concave",
                    f"finger {i + 1}: the contour is concave there with radius "
                    f"{_mm(1.0 / abs(float(fit.kappa[at + i])))}, tighter than the finger radius {_mm(gripper.radius)}",
                )
            )
        elif code == "collision":
            fails.append(
                (
                    "collision",
                    f"finger {i + 1}: a {_mm(gripper.radius)} finger touching there would overlap the object "
                    f"elsewhere (by {_mm(-float(fit.clearance[at + i]))})",
                )
            )
        elif code == "hull":
            fails.append(("hull", f"finger {i + 1}'s contact lies inside the convex hull: a plate cannot reach it"))
    pl = placement(contour, g, gripper)
    if not np.all(np.isfinite(pl.axis)) or not pl.width > 0:
        fails.append(("narrow", "the fingers would overlap each other"))
        return fails, None, math.nan
    e = pl.axis
    if not gripper.thin:
        anti = float(np.degrees(math.acos(float(np.clip(-(g.normals[0] @ g.normals[1]), -1.0, 1.0)))))
        if anti > PARALLEL_TOL_DEG:
            fails.append(
                (
                    "parallel",
                    f"the contour normals are {anti:.3g}° from antiparallel; parallel plates touch only where the "
                    "tangents are parallel (the anti-symmetry set)",
                )
            )
        lateral = abs(float(pl.offsets[1, 1] - pl.offsets[0, 1]))
        room = gripper.plate_width * (1.0 - 2.0 * PLATE_EDGE_MARGIN)
        if lateral > room:
            fails.append(
                (
                    "offset",
                    f"the contacts are {_mm(lateral)} apart sideways, more than the {_mm(gripper.plate_width)} plates "
                    "hold",
                )
            )
    opening = pl.width + gripper.clearance
    if opening > gripper.max_opening * (1.0 + 1e-9):
        fails.append(
            (
                "wide",
                f"needs an opening of {_mm(opening)} (jaw width {_mm(pl.width)} + {_mm(gripper.clearance)} "
                f"clearance), more than the gripper's {_mm(gripper.max_opening)}",
            )
        )
    if pl.width < gripper.min_opening:
        fails.append(
            (
                "narrow",
                f"the jaw width {_mm(pl.width)} is below the smallest opening {_mm(gripper.min_opening)} "
                f"({_mm(gripper.max_opening)} − 2 × {_mm(gripper.stroke)} stroke)",
            )
        )
    push = [float(-(g.normals[0] @ e)), float(g.normals[1] @ e)]
    for i in range(2):
        if not push[i] > 0:
            fails.append(("push", f"finger {i + 1} would not push into the body along the jaw axis"))
    return fails, pl, opening


def _result(fails: list[tuple[str, str]], opening: float, pl: JawPlacement | None) -> Reach:
    if not fails:
        return Reach(True, "", "ok", opening, pl)
    order = sorted(fails, key=lambda f: CODE_INDEX[f[0]])
    text = "; ".join(f[1] for f in order)
    text = text[0].upper() + text[1:] + "."
    return Reach(False, text, order[0][0], opening, pl, tuple(f[0] for f in order))


def sweep_clearance(contour: Contour, pl: JawPlacement, gripper: GripperModel) -> FloatArray:
    """Thin fingers: clearance (distance to the body minus ρ, m) of each finger's axis along its
    closing path, from the open position (``clearance / 2`` out along the jaw axis) to contact.

    The path ends touching the body, so a value near zero is a touch; below ``-tol`` the finger
    passes through the body before contact. Shape (2,).
    """
    return sweep_clearances(contour, [pl], gripper)[0]


def sweep_clearances(contour: Contour, pls: Sequence[JawPlacement], gripper: GripperModel) -> FloatArray:
    """:func:`sweep_clearance` for many placements at once, shape (k, 2)."""
    e = np.stack([pl.axis for pl in pls])  # (k, 2)
    c = np.stack([pl.finger_centres for pl in pls])  # (k, 2, 2)
    contacts = np.stack([pl.contacts for pl in pls])
    return _sweep_arrays(contour, e, c, contacts, gripper)


def _sweep_arrays(
    contour: Contour, e: FloatArray, c: FloatArray, contacts: FloatArray, gripper: GripperModel
) -> FloatArray:
    """:func:`sweep_clearances` of jaw axes ``e`` (k, 2), finger axes ``c`` and contacts (k, 2, 2)."""
    rho = gripper.radius
    back = 0.5 * gripper.clearance + rho
    n_c = np.stack([-e, e], axis=1)  # outward along the jaw axis for each finger, (k, 2, 2)
    far = c + back * n_c
    # the closing path minus its last bit (where the finger is within touching distance anyway):
    # start where the straight-line distance already exceeds the tolerance
    tol = touch_tolerance(contour, gripper)
    nrm = (c - contacts) / rho
    cosang = np.clip(np.einsum("kij,kij->ki", n_c, nrm), 1e-3, 1.0)
    step = np.minimum(4.0 * tol / cosang, 0.5 * back)
    near = c + step[..., None] * n_c
    dist = body_distance(contour, near.reshape(-1, 2), far.reshape(-1, 2), search=2.0 * rho + back)
    return np.where(np.isfinite(dist), dist - rho, rho).reshape(-1, 2)


# ---------------------------------------------------------------------- C-space mask
def reach_mask(contour: Contour, gripper: GripperModel, grid: int | CSpaceMap) -> ReachMask:
    """Reachability of every grid pair (s1_i, s2_j) by ``gripper`` (see :class:`ReachMask`).

    Thin fingers: both contacts fit, the grasp is feasible, the jaw pushes into the body and the
    width is within the opening range. The closing sweep is checked per grasp by
    :func:`reachability` only (it is a path test, too costly for every pair). Plates: the grid
    cells that the parallel-jaw curve (the anti-symmetry set on the hull) passes through, where
    the width and the contacts' sideways offset fit the gripper.
    """
    n = grid if isinstance(grid, int) else grid.n
    L = contour.perimeter
    s = np.arange(n) * (L / n)
    u = contour.u_of_s(s) if isinstance(grid, int) else np.asarray(grid.u, dtype=np.float64)
    if gripper.thin:
        return _thin_mask(contour, gripper, u)
    return _plates_mask(contour, gripper, n)


def thin_pairs_reachable(contour: Contour, gripper: GripperModel, u1: ArrayLike, u2: ArrayLike) -> BoolArray:
    """Whether thin fingers reach each pair (u1[i], u2[i]) (k,), by :func:`reach_mask`'s checks
    (the same kernel): both contacts fit, feasible, the jaw pushes in, the width fits."""
    if not gripper.thin:
        raise ContourError("thin_pairs_reachable is for thin fingers; plates reach only the parallel-jaw curve")
    a = np.atleast_1d(np.asarray(u1, dtype=np.float64))
    b = np.atleast_1d(np.asarray(u2, dtype=np.float64))
    uu, inv = np.unique(np.concatenate([a, b]), return_inverse=True)
    fr = contour.frame(uu, with_s=False, with_dkappa=False)
    ok = contact_fit(contour, uu, gripper).ok
    i, j = inv[: a.size], inv[a.size :]
    code, _, _, _ = _thin_codes(gripper, fr.r[i], fr.n[i], ok[i], fr.r[j], fr.n[j], ok[j])
    return code == 0


def thin_node_pairs_reachable(
    contour: Contour, gripper: GripperModel, u: ArrayLike, i: ArrayLike, j: ArrayLike
) -> BoolArray:
    """``reach_mask(contour, gripper, grid).reachable[i, j]`` (k,) of a grid whose node
    parameters are ``u`` (n,), for thin fingers, computed at the asked pairs only: the nodes'
    frames and contact fits are :func:`reach_mask`'s (the same call on all of ``u``), and the
    pair checks are elementwise, so the values are the mask's."""
    if not gripper.thin:
        raise ContourError("thin_node_pairs_reachable is for thin fingers; plates reach only the parallel-jaw curve")
    uu = np.asarray(u, dtype=np.float64)
    a, b = np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp)
    fr = contour.frame(uu, with_s=False, with_dkappa=False)
    ok = contact_fit(contour, uu, gripper).ok
    code, _, _, _ = _thin_codes(gripper, fr.r[a], fr.n[a], ok[a], fr.r[b], fr.n[b], ok[b])
    return code == 0


def _thin_codes(
    gripper: GripperModel,
    r1: FloatArray,
    n1: FloatArray,
    ok1: BoolArray,
    r2: FloatArray,
    n2: FloatArray,
    ok2: BoolArray,
) -> tuple[NDArray[np.int8], FloatArray, FloatArray, FloatArray]:
    """First failed check (index into :data:`CODES`, 0 = reachable), width, centre and jaw axis
    of thin fingers at r1 (outward normals n1) and r2, broadcast arrays (..., 2)."""
    rho = gripper.radius
    c1, c2 = r1 + rho * n1, r2 + rho * n2
    # per coordinate (x, y): a dot product of two is then x + y, as .sum(-1) adds them, with
    # no (..., 2) temporaries and no reductions over a length-2 axis (4x faster on a grid)
    dx, dy = r2[..., 0] - r1[..., 0], r2[..., 1] - r1[..., 1]
    ell = np.hypot(dx, dy)
    cx, cy = c2[..., 0] - c1[..., 0], c2[..., 1] - c1[..., 1]
    clen = np.hypot(cx, cy)
    n1x, n1y, n2x, n2y = n1[..., 0], n1[..., 1], n2[..., 0], n2[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        dx, dy = dx / ell, dy / ell
        ex, ey = cx / clen, cy / clen
    feasible = (-(n1x * dx + n1y * dy) > 0) & (n2x * dx + n2y * dy > 0) & (ell > 0)
    push = (-(n1x * ex + n1y * ey) > 0) & (n2x * ex + n2y * ey > 0)
    width = clen - 2 * rho
    wide = width + gripper.clearance > gripper.max_opening * (1.0 + 1e-9)
    narrow = width < gripper.min_opening
    contact = ok1 & ok2
    code = np.zeros(np.shape(ell), dtype=np.int8)
    for name, bad in (("push", ~push), ("narrow", narrow), ("wide", wide), ("concave", ~contact)):
        code[bad] = CODE_INDEX[name]
    code[~feasible] = CODE_INDEX["infeasible"]
    return code, width, 0.5 * (c1 + c2), np.arctan2(ey, ex)


def _thin_mask(contour: Contour, gripper: GripperModel, u: FloatArray) -> ReachMask:
    fr = contour.frame(u, with_s=False, with_dkappa=False)
    fit = contact_fit(contour, u, gripper)
    r, nr = fr.r, fr.n
    code, width, centre, axis = _thin_codes(
        gripper, r[:, None, :], nr[:, None, :], fit.ok[:, None], r[None, :, :], nr[None, :, :], fit.ok[None, :]
    )
    return ReachMask(reachable=code == 0, code=code, contact_ok=fit.ok, width=width, centre=centre, axis_angle=axis)


def _plates_mask(contour: Contour, gripper: GripperModel, n: int) -> ReachMask:
    L = contour.perimeter
    m = max(720, 4 * n)
    jaw = jaw_profile(contour, m)
    s = contour.s_of_u(jaw.u.ravel()).reshape(-1, 2)
    # finger 1 on argmax e·r (normal e), finger 2 on argmin: the jaw axis from 1 to 2 is -e
    e = -np.stack([np.cos(jaw.theta), np.sin(jaw.theta)], axis=1)
    perp = np.stack([-e[:, 1], e[:, 0]], axis=1)
    lateral = np.abs(np.einsum("ij,ij->i", jaw.points[:, 1] - jaw.points[:, 0], perp))
    width = jaw.width
    ok_w = (width + gripper.clearance <= gripper.max_opening * (1.0 + 1e-9)) & (width >= gripper.min_opening)
    ok_l = lateral <= gripper.plate_width * (1.0 - 2.0 * PLATE_EDGE_MARGIN)
    mid = 0.5 * (jaw.points[:, 0] + jaw.points[:, 1])
    code = np.full((n, n), CODE_INDEX["parallel"], dtype=np.int8)
    wid = np.full((n, n), np.nan)
    cen = np.full((n, n, 2), np.nan)
    ang = np.full((n, n), np.nan)
    i = np.rint(s[:, 0] / (L / n)).astype(np.intp) % n
    j = np.rint(s[:, 1] / (L / n)).astype(np.intp) % n
    narrow_or_wide = np.where(width < gripper.min_opening, CODE_INDEX["narrow"], CODE_INDEX["wide"])
    cell_code = np.where(ok_l, np.where(ok_w, 0, narrow_or_wide), CODE_INDEX["offset"]).astype(np.int8)
    for a, b, sign in ((i, j, 1.0), (j, i, -1.0)):
        # a reachable sample wins over an unreachable one in the same cell
        order = np.argsort(-cell_code, kind="stable")
        code[a[order], b[order]] = cell_code[order]
        wid[a, b] = width
        cen[a, b] = mid
        ang[a, b] = np.arctan2(sign * e[:, 1], sign * e[:, 0])
    contact_ok = np.zeros(n, dtype=bool)
    contact_ok[np.concatenate([i, j])] = True
    return ReachMask(reachable=code == 0, code=code, contact_ok=contact_ok, width=wid, centre=cen, axis_angle=ang)


def _kdtree(pts: FloatArray) -> KDTree:
    """A KD-tree of ``pts`` (scipy.spatial loads here, not with the module: it costs 0.35 s)."""
    from scipy.spatial import KDTree

    return KDTree(pts)
