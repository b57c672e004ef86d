"""One call from a contour to everything the views draw: ``analyze(contour) -> Analysis``."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap, friction_map, grid_fields
from graspcore.curves import CurveSets, curve_sets
from graspcore.errors import ContourError
from graspcore.grasp import Grasp
from graspcore.jaws import JawProfile, jaw_profile
from graspcore.regions import MergeTree, merge_tree
from graspcore.seeds import Seed, find_seeds_with_notes

DEFAULT_GRID = 256
# Seed candidates come from their own grid, whatever the display grid: at least this fine,
# finer for sharply bent contours, and no finer than the maximum (beyond, refuse).
SEED_GRID_MIN = 256
SEED_GRID_MAX = 1024
# cells per (perimeter x curvature): a bend of radius ρ spans ~πρ of arc and needs a few cells
_CELLS_PER_BEND = 0.8


def seed_grid_size(contour: Contour) -> int:
    """Grid size for seed candidates: ``max(256, 0.8 L κ_max)`` rounded up to 64.

    Raises
    ------
    ContourError
        If the sharpest bend is too tight for a 1024 grid (radius below L / 1280).
    """
    if contour.is_piecewise:
        # lines, arcs and corners are solved in closed form: only polynomial pieces need cells
        from graspcore.families import polynomial_curvature

        need = _CELLS_PER_BEND * contour.perimeter * polynomial_curvature(contour)
        return int(max(SEED_GRID_MIN, 64 * math.ceil(min(need, SEED_GRID_MAX) / 64)))
    kappa_max = max_curvature(contour)
    need = _CELLS_PER_BEND * contour.perimeter * kappa_max
    if need > SEED_GRID_MAX:
        raise ContourError(
            f"the contour bends too sharply to analyse: its tightest bend has radius {1e3 / kappa_max:.3g} mm, "
            f"below 1/{SEED_GRID_MAX / _CELLS_PER_BEND:.0f} of its perimeter ({contour.perimeter * 1e3:.3g} mm); "
            "smooth it or use fewer control points"
        )
    return int(max(SEED_GRID_MIN, 64 * math.ceil(need / 64)))


def max_curvature(contour: Contour) -> float:
    """Largest |κ| of the curve: on the dense samples, and at the bottom of every dip of the
    speed |r'(u)| between them.

    A near-cusp (the control polygon folding back on itself) can hide between two dense
    samples: a 7-point star measured κ ≤ 4.3e3 1/m on them but reached 2.5e12 1/m between,
    was analysed, and its hull type 1 seed was lost at the tip. There κ = |r' × r''| / |r'|³
    peaks where the speed is least, so each dip of the sampled speed well below the median is
    narrowed down (golden section, 48 steps, to ~1e-13 of the spacing) and κ taken there too.
    """
    u = np.asarray(contour.dense_u)
    kappa, sp = contour.dense_frames[:, 4], contour.dense_frames[:, 5]
    kappa_max = float(np.max(np.abs(kappa)))
    dips = np.flatnonzero((sp <= np.roll(sp, 1)) & (sp <= np.roll(sp, -1)) & (sp < 0.5 * np.median(sp)))
    if dips.size == 0:
        return kappa_max
    h = 1.0 / u.size
    a, b = u[dips] - h, u[dips] + h
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(48):
        c, d = b - g * (b - a), a + g * (b - a)
        sc = contour.frame(np.mod(np.concatenate([c, d]), 1.0), with_s=False, with_dkappa=False).speed
        left = sc[: c.size] < sc[c.size :]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
    k = contour.frame(np.mod(0.5 * (a + b), 1.0), with_s=False, with_dkappa=False).kappa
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


def analyze(
    contour: Contour, grid: int = DEFAULT_GRID, mu_static: float = MU_STATIC, jaw_samples: int = 180
) -> Analysis:
    """Full analysis of a contour's grasp C-space.

    Parameters
    ----------
    contour : the object outline.
    grid : C-space grid nodes per side of the map (display resolution). Seeds come from their
        own grid (:func:`seed_grid_size`) and are refined on the spline whatever the grid; the
        curve sets are traced on the coarser of the two grids, their points refined exactly.
    mu_static : friction at which the static safe ranges are measured.
    jaw_samples : jaw angles sampled for the parallel-jaw profile.
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    n_seed = seed_grid_size(contour)
    seed_fields = grid_fields(contour, n_seed)
    if grid == n_seed:
        fields = seed_fields
        cmap = fields.cspace
    elif grid < n_seed:
        fields = grid_fields(contour, grid)
        cmap = fields.cspace
    else:
        # a display grid finer than the seed grid only shows S: the curves and seeds use the
        # seed grid, so S alone is computed here (a sixth of the memory of all six grids)
        fields = seed_fields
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
        seed_fields, mu_static=mu_static, hull_starts=jaw.type1_starts(), exclude=degenerate_roots(contour)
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


def nearest_u(contour: Contour, points: FloatArray) -> FloatArray:
    """Parameters (k,) of the points of ``contour`` nearest to ``points`` (k, 2).

    The nearest dense sample starts Newton's method on |r(u) - p|² (steps kept within a
    sample spacing of the start, so a convex corner, where the distance has a kink, is not
    overshot); the better of the start and the refined parameter is returned.
    """
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    dense = np.asarray(contour.dense_points)
    du = np.asarray(contour.dense_u)
    i = np.argmin(np.hypot(dense[None, :, 0] - p[:, None, 0], dense[None, :, 1] - p[:, None, 1]), axis=1)
    u0 = du[i]
    h = 1.0 / du.size
    u = u0.copy()
    for _ in range(12):
        r, r1, r2 = contour.derivatives(np.mod(u, 1.0), order=2)
        diff = r - p
        g = np.einsum("ij,ij->i", diff, r1)
        hess = np.einsum("ij,ij->i", r1, r1) + np.einsum("ij,ij->i", diff, r2)
        step = np.where(hess > 0, -g / np.where(hess > 0, hess, 1.0), 0.0)
        u = np.clip(u + np.clip(step, -h, h), u0 - 2 * h, u0 + 2 * h)
        if np.max(np.abs(step)) < 1e-15:
            break
    d_new = np.hypot(*(contour.point(np.mod(u, 1.0)) - p).T)
    d_old = np.hypot(*(dense[i] - p).T)
    return np.mod(np.where(d_new <= d_old, u, u0), 1.0)
