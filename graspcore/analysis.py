"""One call from a contour to everything the views draw: ``analyze(contour) -> Analysis``."""

from __future__ import annotations

import functools
import gc
import math
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, ParamSpec, TypeVar

import numpy as np
from numpy.typing import NDArray

from graspcore import _smooth_c
from graspcore._types import FloatArray
from graspcore.contour import Contour, refine_nearest
from graspcore.cspace import CSpaceMap, GridFields, friction_map, grid_fields, grid_fields_at
from graspcore.curves import CurveSets, curve_sets
from graspcore.errors import ContourError
from graspcore.grasp import Grasp
from graspcore.jaws import JawProfile, jaw_profile
from graspcore.regions import MergeTree, merge_tree
from graspcore.seeds import Seed, find_seeds_with_notes

if TYPE_CHECKING:
    from graspcore.certify import Certificate

DEFAULT_GRID = 256
# Seed candidates come from their own grid, whatever the display grid: at least this fine,
# finer (uniformly) for sharply bent contours up to the maximum, and beyond it refined only
# where the tangent turns fast (:func:`seed_nodes`).
SEED_GRID_MIN = 256
SEED_GRID_MAX = 1024
# cells per (perimeter x curvature): a bend of radius ρ spans ~πρ of arc and needs a few cells
_CELLS_PER_BEND = 0.8
# the uniform grid's guarantee: no cell turns the tangent by more than this (radians)
_MAX_TURN = 1.0 / _CELLS_PER_BEND
# ... and no cell changes log(|κ| + 4 / size) by more than this: the critical field is linear
# in each κ, so a cell must also resolve the steep rise of κ on the flanks of a tight bend
# (the eight samples' uniform grids change it by at most 0.92 per cell)
_MAX_LOG_KAPPA = 1.0
_KAPPA_REF = 4.0
# the refinement splits parameter intervals to this fraction of either limit before merging
_SPLIT = 0.25
_MAX_SPLIT_LEVELS = 64
# a bend the seed Newton (difference step 1.5e-8 in u) can still refine on
_MIN_U_PER_RADIAN = 1e-6


def seed_grid_size(contour: Contour) -> int:
    """Uniform part of the seed grid: ``max(256, 0.8 L κ_max)`` rounded up to 64, at most 1024.

    A bend tighter than the 1024 grid resolves (radius below L / 1280) is not refused: the
    nodes of :func:`seed_nodes` add cells there by the tangent's turn.

    Raises
    ------
    ContourError
        Only if a bend is beyond double precision, whatever its radius: the tangent turns a
        radian within less than 1e-6 of the parameter u (where the seed Newton's difference
        step, 1.5e-8, no longer resolves it).
    """
    if contour.is_piecewise:
        # lines, arcs and corners are solved in closed form: only polynomial pieces need cells
        from graspcore.families import polynomial_curvature

        need = _CELLS_PER_BEND * contour.perimeter * polynomial_curvature(contour)
    else:
        need = _CELLS_PER_BEND * contour.perimeter * max_curvature(contour)
        _check_resolvable(contour)
    return int(max(SEED_GRID_MIN, 64 * math.ceil(min(need, SEED_GRID_MAX) / 64)))


def _check_resolvable(contour: Contour) -> None:
    # the dense samples' frames are the contour's cached rows (rx, ry, tx, ty, κ, speed): only
    # the speed dips need evaluating (the same compiled kernel, so the same values bitwise)
    dense = contour.dense_frames
    dips = _speed_dip_minima(contour)
    fr = contour.frame(dips, with_s=False, with_dkappa=False)
    rate = np.concatenate([np.abs(dense[:, 4]) * dense[:, 5], np.abs(fr.kappa) * fr.speed])  # |dθ/du|
    r = np.concatenate([dense[:, 0:2], fr.r])
    i = int(np.argmax(rate))
    if rate[i] * _MIN_U_PER_RADIAN > 1.0:
        x, y = r[i]
        raise ContourError(
            f"the contour bends too sharply for double precision near ({x:.6g}, {y:.6g}): its tangent turns a "
            f"radian within {1.0 / rate[i]:.2g} of the spline parameter (at least {_MIN_U_PER_RADIAN:g} is needed); "
            "smooth it or use fewer control points",
            where=(float(x), float(y)),
        )


def seed_nodes(contour: Contour, n: int | None = None) -> FloatArray:
    """Parameters u of the seed grid's nodes, sorted in [0, 1), shape (m,) with m ≥ n.

    The ``n`` nodes ``s_i = i L / n`` (``n`` defaults to :func:`seed_grid_size`), and between
    two of them as many more as keep every cell's tangent turn ``∫ |κ| ds`` at most
    1 / 0.8 rad (the guarantee the uniform grid gives up to its maximum) and its change of
    ``log(|κ| + 4 / size)`` at most 1 (MATH.md, "Tight bends"). Both are measured on
    parameter intervals split in two until each is below a quarter of its limit (from the
    values at its ends and middle), starting from the dense samples, the uniform nodes and
    the bottom of every dip of the speed |r'(u)| (where a near-cusp hides between samples),
    so a bend of any radius gets cells of its own: its total turn and the rise of its
    curvature, not its radius, set their number. Piecewise contours keep the uniform nodes
    (lines, arcs and corners are solved in closed form).
    """
    n = seed_grid_size(contour) if n is None else int(n)
    if n < 8:
        raise ValueError("the seed grid needs at least 8 nodes per side")
    base = contour.u_of_s(np.arange(n, dtype=np.float64) * (contour.perimeter / n))
    if contour.is_piecewise:
        return base
    pts = np.unique(np.mod(np.concatenate([base, np.asarray(contour.dense_u), _speed_dip_minima(contour)]), 1.0))
    k_ref = _KAPPA_REF / contour.size
    # the bisection, every interval to its leaves in one compiled pass (sorted by left end)
    left, turn, vary = _smooth_c.split_intervals(
        contour.pieces, np.ascontiguousarray(pts), k_ref, _SPLIT * _MAX_TURN, _SPLIT * _MAX_LOG_KAPPA, _MAX_SPLIT_LEVELS
    )
    # greedy merge: a uniform node always starts a cell; a fine interval that would take the
    # current cell past either limit starts a new one (only cells over a limit need the walk)
    # np.isin(left, base mod 1) by binary search in the sorted base (isin sorts both: 10x slower)
    bs = np.sort(np.mod(base, 1.0))
    at = np.minimum(np.searchsorted(bs, left), bs.size - 1)
    is_base = bs[at] == left
    keep = is_base.copy()
    starts = np.flatnonzero(is_base)
    over = (np.add.reduceat(turn, starts) > _MAX_TURN) | (np.add.reduceat(vary, starts) > _MAX_LOG_KAPPA)
    ends = np.append(starts[1:], left.size)
    # compiled: the per-interval walk was a Python loop over thousands of leaves
    _smooth_c.merge_cells(
        np.ascontiguousarray(turn, dtype=np.float64), np.ascontiguousarray(vary, dtype=np.float64),
        np.ascontiguousarray(starts[over], dtype=np.intp), np.ascontiguousarray(ends[over], dtype=np.intp),
        _MAX_TURN, _MAX_LOG_KAPPA, keep,
    )  # fmt: skip
    return left[keep]


def seed_fields(contour: Contour, n: int | None = None) -> GridFields:
    """The grasp fields on the seed grid of :func:`seed_nodes` (uniform unless a bend is too
    tight for the uniform grid)."""
    u = seed_nodes(contour, n)
    if u.size == (seed_grid_size(contour) if n is None else int(n)):
        return grid_fields(contour, int(u.size))  # the uniform grid, bitwise
    return grid_fields_at(contour, contour.frame(u))


# per contour: the grid size, the precision check and the nodes all read the dips
_DIPS: weakref.WeakKeyDictionary[Contour, FloatArray] = weakref.WeakKeyDictionary()


def _speed_dip_minima(contour: Contour) -> FloatArray:
    """Parameters of the bottom of every dip of the sampled speed |r'(u)| well below its
    median (golden section, 48 steps, to ~1e-13 of the sample spacing), shape (m,)."""
    got = _DIPS.get(contour)
    if got is None:
        got = _find_speed_dips(contour)
        got.flags.writeable = False
        _DIPS[contour] = got
    return got


def _find_speed_dips(contour: Contour) -> FloatArray:
    u = np.asarray(contour.dense_u)
    sp = contour.dense_frames[:, 5]
    # local minima of the periodic samples (np.roll's neighbours, by slices: the same tests)
    low = np.empty(sp.size, dtype=np.bool_)
    low[1:-1] = (sp[1:-1] <= sp[:-2]) & (sp[1:-1] <= sp[2:])
    low[0] = (sp[0] <= sp[-1]) & (sp[0] <= sp[1 % sp.size])
    low[-1] = (sp[-1] <= sp[-2]) & (sp[-1] <= sp[0])
    dips = np.flatnonzero(low & (sp < 0.5 * np.median(sp)))
    if dips.size == 0:
        return np.zeros(0)
    h = 1.0 / u.size
    a, b = u[dips] - h, u[dips] + h
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(48):
        c, d = b - g * (b - a), a + g * (b - a)
        sc = contour.frame(np.mod(np.concatenate([c, d]), 1.0), with_s=False, with_dkappa=False).speed
        left = sc[: c.size] < sc[c.size :]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
    return np.mod(0.5 * (a + b), 1.0)


def max_curvature(contour: Contour) -> float:
    """Largest |κ| of the curve: on the dense samples, and at the bottom of every dip of the
    speed |r'(u)| between them.

    A near-cusp (the control polygon folding back on itself) can hide between two dense
    samples: a 7-point star measured κ ≤ 4.3e3 1/m on them but reached 2.5e12 1/m between.
    There κ = |r' × r''| / |r'|³ peaks where the speed is least, so each dip of the sampled
    speed well below the median is narrowed down and κ taken there too.
    """
    kappa_max = float(np.max(np.abs(contour.dense_frames[:, 4])))
    dip = _speed_dip_minima(contour)
    if dip.size == 0:
        return kappa_max
    k = contour.frame(dip, with_s=False, with_dkappa=False).kappa
    return max(kappa_max, float(np.max(np.abs(k))))


MU_STATIC = 0.05


@dataclass(frozen=True, eq=False)
class Analysis:
    """Immutable result of :func:`analyze`.

    Attributes
    ----------
    contour : the analysed contour.
    grid : C-space grid size n.
    cspace : S, α and feasibility on the n × n grid.
    curves : symmetry, anti-symmetry and critical sets (exact points).
    seeds : type 1 seeds and type 2 points, most stable first.
    jaw : the parallel-jaw C-space.
    mu_static : μ of the static stability figures.
    timings : milliseconds per stage.
    notes : sentences on what the seed search left out (degenerate shapes), for the user.
    finger_radius : R of the disc fingers analysed (m); 0 for point fingers. For R > 0 the
        analysed ``contour`` is the R-offset of ``part`` (:func:`analyze_fingers`) with
        ``contact_radius`` R: the grasps' points are the disc centres, their S, α and J those
        of the contacts on the part (:meth:`contacts`).
    part : the part itself when ``contour`` is its offset, else None (``contour`` is the part).
    """

    contour: Contour
    grid: int
    cspace: CSpaceMap
    curves: CurveSets
    seeds: tuple[Seed, ...]
    jaw: JawProfile
    mu_static: float
    timings: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    finger_radius: float = 0.0
    part: Contour | None = None

    @property
    def analysed_on(self) -> str:
        """What the analysis ran on, for tables and rows: ``"part"`` or ``"offset R=0.004 m"``."""
        return "part" if self.finger_radius == 0 else f"offset R={self.finger_radius:g} m"

    def contacts(self, grasp: Grasp) -> FloatArray:
        """(2, 2) contact points on the part, p_i = c_i - R n_i (the grasp's own points when R = 0)."""
        return np.asarray(grasp.points) - self.finger_radius * np.asarray(grasp.normals)

    def on_part(self, grasp: Grasp) -> Grasp:
        """``grasp`` as it touches the part: the same grasp for point fingers; for disc fingers
        its contacts p_i (:meth:`contacts`) with the offset's normals (the part's at p_i, or the
        disc's contact direction at a convex corner), ``u`` and ``s`` the part's parameters
        there (its nearest point, refined on the curve), κ the part's there. S, α and J stay
        those of the analysed grasp (already the contacts'; J in the offset's arc length).
        Used to check a gripper's reach, and to simulate, on the real part."""
        if self.part is None:
            return grasp
        p = self.contacts(grasp)
        u = nearest_u(self.part, p)
        k_off = np.asarray(grasp.kappa, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            # the part's curvature at p (a parallel curve shares the centres of curvature);
            # +inf on the offset's corner arcs (κ_off = 1/R), where p is the corner itself
            kappa = np.where(k_off * self.finger_radius < 1.0, k_off / (1.0 - self.finger_radius * k_off), np.inf)
        return replace(grasp, u=u, s=self.part.s_of_u(u), points=p, kappa=kappa)

    def certify(self, systems: tuple[str, ...] = ("1", "2s", "2a")) -> Certificate:
        """A proof of where every root of the seed systems lies, and which seeds sit in unique
        boxes (:func:`graspcore.certify.certify`; MATH.md, "Certified seeds"). Computed per
        call (seconds). Disc fingers: the certificate is of the analysed offset."""
        from graspcore.certify import certify  # python-flint only when asked for

        return certify(self.contour, self.seeds, systems)

    def on_parts(self, grasps: Sequence[Grasp]) -> list[Grasp]:
        """:meth:`on_part` of every grasp, the nearest points of all contacts found at once
        (the same values: each grasp's pair refined as if alone). A family's reach over its
        extent (:func:`graspcore.gripper.best_reachable_member`) maps hundreds of grasps."""
        if self.part is None:
            return list(grasps)
        if not grasps:
            return []
        p = np.concatenate([self.contacts(g) for g in grasps])
        u = nearest_u(self.part, p, group=2).reshape(-1, 2)
        s = self.part.s_of_u(u.ravel()).reshape(-1, 2)
        k_off = np.array([g.kappa for g in grasps], dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            kappa = np.where(k_off * self.finger_radius < 1.0, k_off / (1.0 - self.finger_radius * k_off), np.inf)
        pts = p.reshape(-1, 2, 2)
        return [replace(g, u=u[i], s=s[i], points=pts[i], kappa=kappa[i]) for i, g in enumerate(grasps)]

    def minima(self) -> tuple[Seed, ...]:
        """The seed grasps proper: type 1 seeds and type 2 minima."""
        return tuple(sd for sd in self.seeds if sd.kind == "min")

    @cached_property
    def merge_tree(self) -> MergeTree:
        """Births and merges of the force-closure regions {S < μ} at exact S values
        (:func:`graspcore.regions.merge_tree`; computed on first use, about 0.1 s)."""
        return merge_tree(self.contour, self.seeds)

    def regions(self, mu: float) -> int:
        """Number of distinct force-closure regions at μ: components of {S < μ} with a grasp and
        its finger swap counted once. Exact, from the merge tree; the same at every grid."""
        return self.merge_tree.count(mu)

    def to_dict(self, mu: float | None = None) -> dict[str, object]:
        """JSON form; ``mu`` (default ``mu_static``) is the friction of the ``"regions"`` count."""
        m = self.mu_static if mu is None else float(mu)
        out: dict[str, object] = {
            "perimeter": self.contour.perimeter,
            "size": self.contour.size,
            "grid": self.grid,
            "mu_static": self.mu_static,
            "mu": m,
            "regions": self.regions(m),
            "merge_tree": self.merge_tree.to_dict(),
            "contour": self.contour.to_dict(),
            "seeds": [sd.to_dict() for sd in self.seeds],
            "notes": list(self.notes),
        }
        if self.finger_radius > 0:  # disc fingers: the seeds' points are the disc centres
            out["finger_radius"] = self.finger_radius
            out["analysed_on"] = self.analysed_on
            out["contacts"] = [self.contacts(sd.grasp).tolist() for sd in self.seeds]
        return out


_P = ParamSpec("_P")
_R = TypeVar("_R")


def gc_paused(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """``fn`` with Python's cyclic garbage collector paused while it runs (restored after, if it
    was on). An analysis builds tens of thousands of small acyclic objects (seeds, grasps, their
    arrays: 1,656 seeds on the 1,600-edge gear), and each generation's threshold they cross
    would otherwise walk every tracked object again: 10-30 % of that analysis' time. The
    objects are freed by reference counting as before; only cycles wait for the next pass."""

    @functools.wraps(fn)
    def run(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        was = gc.isenabled()
        gc.disable()
        try:
            return fn(*args, **kwargs)
        finally:
            if was:
                gc.enable()

    return run


# glibc's malloc serves a block of at least its mmap threshold (128 KiB at start) by a fresh
# mapping, and hands the top of its heap back to the kernel once more than twice the threshold
# is free there; the threshold rises, up to 32 MiB, to the size of the largest mapped block
# freed. An analysis allocates and frees several MiB of grids (six 512 KiB grids at 256, a
# finer seed grid's on top), so in a process that has never freed a large block every analysis
# returned them and the next faulted them in again: ~1,500 minor page faults and 2-3 ms of
# system time per analysis at 256. Freeing one untouched block of this size (mapped, never
# written, so no page is faulted) raises the threshold once, as any process that once freed a
# large array has it: the grids then stay in the heap (up to twice this much free memory kept
# for reuse). Elsewhere (another allocator, or a fixed MALLOC_MMAP_THRESHOLD_ or
# MALLOC_TRIM_THRESHOLD_, which turn the rise off) it is a harmless allocation.
_HEAP_BLOCK = 16 * 2**20
_heap_raised = False


def _raise_heap_threshold() -> None:
    """Once per process: free one untouched :data:`_HEAP_BLOCK`-byte block (see above)."""
    global _heap_raised
    if not _heap_raised:
        _heap_raised = True
        np.empty(_HEAP_BLOCK, dtype=np.uint8)  # freed at once: the point is the free


@gc_paused
def analyze(
    contour: Contour, grid: int = DEFAULT_GRID, mu_static: float = MU_STATIC, jaw_samples: int = 180
) -> Analysis:
    """Full analysis of a contour's grasp C-space.

    Parameters
    ----------
    contour : the object outline.
    grid : C-space grid nodes per side of the map (display resolution). Seeds come from their
        own grid (:func:`seed_nodes`) and are refined on the spline whatever the grid; the
        curve sets are traced on the coarser of the two grids, their points refined exactly.
    mu_static : friction at which the static safe ranges are measured.
    jaw_samples : jaw angles sampled for the parallel-jaw profile.
    """
    _raise_heap_threshold()
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    n_seed = seed_grid_size(contour)
    on_seeds = seed_fields(contour, n_seed)
    # the curve tracer reads a uniform arc-length grid: a refined seed grid keeps it from them
    uniform = on_seeds if on_seeds.n == n_seed else grid_fields(contour, n_seed) if grid > n_seed else None
    if grid == n_seed and uniform is not None:
        fields = uniform
        cmap = fields.cspace
    elif grid <= n_seed:
        fields = grid_fields(contour, grid)
        cmap = fields.cspace
    else:
        # a display grid finer than the seed grid only shows S: the curves and seeds use the
        # seed grid, so S alone is computed here (a sixth of the memory of all six grids)
        assert uniform is not None
        fields = uniform
        cmap = friction_map(contour, grid)
    t1 = time.perf_counter()
    # curve points are exact whatever the grid; a display grid finer than the seed grid would
    # only add vertices, so the curves are traced on the coarser of the two
    curves = curve_sets(fields)
    if contour.is_piecewise:
        from graspcore.families import mask_degenerate_curves  # bands, not grid noise

        curves = mask_degenerate_curves(contour, curves)
    t2 = time.perf_counter()
    jaw = jaw_profile(contour, jaw_samples)
    t3 = time.perf_counter()
    from graspcore.families import degenerate_roots, exact_seeds  # lines, arcs, corners in closed form

    seeds, notes = find_seeds_with_notes(
        on_seeds, mu_static=mu_static, hull_starts=jaw.type1_starts(), exclude=degenerate_roots(contour)
    )

    seeds, notes = exact_seeds(contour, seeds, notes, mu_static)
    t4 = time.perf_counter()
    timings.update(
        grid=(t1 - t0) * 1e3, curves=(t2 - t1) * 1e3, jaw=(t3 - t2) * 1e3, seeds=(t4 - t3) * 1e3, total=(t4 - t0) * 1e3
    )
    return Analysis(
        contour=contour,
        grid=grid,
        cspace=cmap,
        curves=curves,
        seeds=seeds,
        jaw=jaw,
        mu_static=mu_static,
        timings=timings,
        notes=notes,
    )


def analyze_fingers(
    part: Contour,
    finger_radius: float = 0.0,
    grid: int = DEFAULT_GRID,
    mu_static: float = MU_STATIC,
    jaw_samples: int = 180,
) -> Analysis:
    """The analysis of ``part`` grasped by disc fingers of radius ``finger_radius`` (m).

    R = 0 is :func:`analyze` of the part (point fingers). R > 0 analyses the R-offset
    (:func:`graspcore.families.finger_offset`), where a disc centre touching the part is a
    point: the result carries R and the part (:attr:`Analysis.contacts`,
    :meth:`Analysis.on_part`). The command line (``analyze --finger-radius``) and the
    catalogue run both call this.

    Raises
    ------
    ContourError
        If R is negative or not finite, or the offset cannot be built (one line saying why).
    """
    rho = float(finger_radius)
    if not (math.isfinite(rho) and rho >= 0):
        raise ContourError(f"the finger radius must be a finite number >= 0, got {finger_radius!r}")
    if rho == 0:
        return analyze(part, grid=grid, mu_static=mu_static, jaw_samples=jaw_samples)
    from graspcore.families import finger_offset  # disc fingers: centres on the R-offset

    t0 = time.perf_counter()
    offset = finger_offset(part, rho)
    t1 = time.perf_counter()
    a = analyze(offset, grid=grid, mu_static=mu_static, jaw_samples=jaw_samples)
    timings = dict(a.timings, offset=(t1 - t0) * 1e3)
    timings["total"] += timings["offset"]
    return replace(a, finger_radius=rho, part=part, timings=timings)


# candidates per point from the KD-tree; the brute-force argmin is among them unless more than
# this many samples tie with it to round-off
_NEAREST_CANDIDATES = 8


def _nearest_sample(contour: Contour, dense: FloatArray, p: FloatArray) -> NDArray[np.intp]:
    """Index (k,) of the dense sample nearest to each point, the brute force's answer
    (``argmin`` of ``np.hypot`` over every sample, the first of equal ones) found through a
    KD-tree of the samples (kept in ``contour.memo``): its few nearest candidates are compared
    by the same ``np.hypot`` and the first of equal ones wins. O(k log n) instead of O(k n)."""
    if p.shape[0] == 0:
        return np.zeros(0, dtype=np.intp)
    k = min(_NEAREST_CANDIDATES, dense.shape[0])
    tree = contour.memo.get("dense_kdtree")
    if tree is None:
        from scipy.spatial import KDTree

        tree = contour.memo["dense_kdtree"] = KDTree(dense)
    _, cand = tree.query(p, k=k)
    cand = np.sort(np.asarray(cand, dtype=np.intp).reshape(p.shape[0], k), axis=1)  # equal ones: the first index
    d = np.hypot(dense[cand, 0] - p[:, None, 0], dense[cand, 1] - p[:, None, 1])
    return np.asarray(cand[np.arange(p.shape[0]), np.argmin(d, axis=1)], dtype=np.intp)


def nearest_u(contour: Contour, points: FloatArray, group: int = 0) -> FloatArray:
    """Parameters (k,) of the points of ``contour`` nearest to ``points`` (k, 2).

    The nearest dense sample starts Newton's method on |r(u) - p|² (steps kept within a
    sample spacing of the start, so a convex corner, where the distance has a kink, is not
    overshot); the better of the start and the refined parameter is returned. ``group``: see
    :func:`graspcore.contour.refine_nearest` (blocks of rows refined as if alone).
    """
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    dense = np.asarray(contour.dense_points)
    du = np.asarray(contour.dense_u)
    i = _nearest_sample(contour, dense, p)
    u0 = du[i]
    u = refine_nearest(contour, p, u0, 1.0 / du.size, 12, group)
    d_new = np.hypot(*(contour.point(np.mod(u, 1.0)) - p).T)
    d_old = np.hypot(*(dense[i] - p).T)
    return np.mod(np.where(d_new <= d_old, u, u0), 1.0)
