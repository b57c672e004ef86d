"""One part against every design of the run: the result rows (plain dicts, one per design).

Everything here runs on a Dask worker: the part is parsed from the bytes the client shipped
(or read from its path, locally) and analysed as ``graspcore analyze`` does
(:func:`~graspcore.analysis.analyze_fingers`): a thin-finger design of radius R on the part's
R-offset (disc fingers), a plates design on the part itself. One analysis per distinct radius,
reused across the μ of the designs with that radius (the static safe ranges and the seed
ranking depend on μ; nothing else of the analysis does), and each design's gripper is checked
on the seed grasps as they touch the part. A part that cannot be read or analysed, or whose
offset cannot be built, gives one error row per design (saying why), never an exception.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from graspcore._types import FloatArray
from graspcore.analysis import Analysis, analyze_fingers
from graspcore.batch.spec import DesignSpec
from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap
from graspcore.errors import ContourError
from graspcore.grasp import fields_at
from graspcore.gripper import GripperModel
from graspcore.heal import DEFAULT_HEAL
from graspcore.seeds import Seed, rank_seeds
from graspcore.stability import region_area, safe_intervals

# Sub-samples per cell side where {S < μ} has its boundary (see :func:`fc_fraction`).
FC_SUBSAMPLES = 4
_IMAGE_MAGIC = (b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff")

Row = dict[str, Any]

# (name, pyarrow type name) of every column, in order: the Parquet schema (run.py) and the
# error rows follow it. ``analysed_on`` says what the figures are of ("part", or "offset R=… m"
# for thin fingers, whose s1, s2, perimeter and n_control are then the offset's);
# ``best_reachable_x1 … _y2`` are the best reachable grasp's contact points on the part (m,
# the part file's frame) whatever was analysed. ``fc_fraction_reachable``: the share of the
# C-space where S < μ and the design reaches (None for plates, which reach only the parallel-
# jaw curve, a set of measure zero); ε, p_hold and ICR (graspcore.quality) are the best
# reachable grasp's, ``max_reachable_*`` the largest over all reachable seeds, at the design's
# μ, σ_s and σ_μ. With a design's scene (spec.py), a seed counts as reachable only when its
# fingers are also free of the other objects: ``n_blocked`` counts the seeds the design reaches
# that the scene blocks, ``best_reachable_blocked_by`` says what blocks the seed that would be
# best without the scene (null when it is free, or without a scene).
COLUMNS: tuple[tuple[str, str], ...] = (
    ("part", "string"),
    ("design", "string"),
    ("content_sha256", "string"),
    ("design_sha256", "string"),
    ("settings", "string"),
    ("error", "string"),
    ("grid", "int32"),
    ("mu", "float64"),
    ("finger", "string"),
    ("radius", "float64"),
    ("analysed_on", "string"),
    ("perimeter", "float64"),
    ("n_control", "int32"),
    ("n_seeds", "int32"),
    ("n_type1", "int32"),
    ("n_type2_min", "int32"),
    ("best_S", "float64"),
    ("n_reachable", "int32"),
    ("best_reachable_type", "string"),
    ("best_reachable_S", "float64"),
    ("best_reachable_s1", "float64"),
    ("best_reachable_s2", "float64"),
    ("best_reachable_x1", "float64"),
    ("best_reachable_y1", "float64"),
    ("best_reachable_x2", "float64"),
    ("best_reachable_y2", "float64"),
    ("best_reachable_safe_lo1", "float64"),
    ("best_reachable_safe_hi1", "float64"),
    ("best_reachable_safe_lo2", "float64"),
    ("best_reachable_safe_hi2", "float64"),
    ("best_reachable_safe_range", "float64"),
    ("best_reachable_stability", "string"),
    ("best_reachable_reason", "string"),
    ("n_blocked", "int32"),
    ("best_reachable_blocked_by", "string"),
    ("best_reachable_extent", "string"),
    ("min_mu_to_hold", "float64"),
    ("fc_fraction", "float64"),
    ("fc_fraction_reachable", "float64"),
    ("torque_scale", "float64"),
    ("sigma_s", "float64"),
    ("sigma_mu", "float64"),
    ("best_reachable_epsilon_l1", "float64"),
    ("best_reachable_epsilon_linf", "float64"),
    ("best_reachable_p_hold", "float64"),
    ("best_reachable_icr_halfwidth", "float64"),
    ("max_reachable_epsilon_l1", "float64"),
    ("max_reachable_p_hold", "float64"),
    ("sim_held", "bool_"),
    ("analysis_ms", "float64"),
)
COLUMN_NAMES = tuple(c for c, _ in COLUMNS)


def one_line(exc: BaseException) -> str:
    """An exception as one line for the ``error`` column (at most 300 characters)."""
    msg = " ".join(str(exc).split())
    if not isinstance(exc, ContourError):
        msg = f"internal error ({type(exc).__name__}: {msg})" if msg else f"internal error ({type(exc).__name__})"
    msg = msg or type(exc).__name__
    return msg if len(msg) <= 300 else msg[:297] + "..."


def read_part(path: str, heal: float = DEFAULT_HEAL) -> tuple[Contour, str]:
    """The contour in a part file and the SHA-256 of the bytes read.

    ``heal`` is the tessellation healing tolerance in metres (:func:`graspcore.heal.heal_path`;
    0 reads the file as drawn). The bytes go through :func:`parse_part`.

    Raises
    ------
    ContourError
        One line: unreadable, unknown format, invalid contour, ...
    """
    from graspcore.formats import MAX_UPLOAD_BYTES

    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_UPLOAD_BYTES + 1)
    except OSError as exc:
        raise ContourError(f"cannot read {path}: {exc.strerror or exc}") from exc
    return parse_part(data, path, heal), hashlib.sha256(data).hexdigest()


def parse_part(data: bytes, name: str, heal: float = DEFAULT_HEAL) -> Contour:
    """The contour in the bytes of a part file (the twin of :func:`read_part` for bytes that
    travelled, e.g. to a Dask worker that cannot see the client's files).

    ``name`` is the file's name or path, used for the format's tie-break hint and in error
    messages only (never opened). Images (PNG, JPEG) go through
    :func:`graspcore.capture.capture` at the scale of the ArUco marker in the photo (40 mm,
    DICT_4X4_50; a photo without one is refused); everything else through
    :func:`graspcore.formats.parse_contour`, so any format that parser learns (e.g. DXF) is
    read here too.

    Raises
    ------
    ContourError
        One line: too large, unknown format, invalid contour, ...
    """
    from graspcore.formats import parse_contour

    if data.startswith(_IMAGE_MAGIC):
        from graspcore.capture import capture, decode_image, marker_scale

        image = decode_image(data)
        scale = marker_scale(image)  # a photo's scale is measured, never assumed
        if scale is None:
            raise ContourError(
                f"{os.path.basename(name)}: no 40 mm ArUco marker (DICT_4X4_50) in the photo to measure its scale "
                "(trace it with 'graspcore capture --scale M_PER_PX' and list the JSON instead)"
            )
        return capture(image, scale=scale.m_per_px).contour
    return parse_contour(data, os.path.basename(name), heal=heal)


def fc_fraction(contour: Contour, cmap: CSpaceMap, mu: float, seeds: tuple[Seed, ...] = ()) -> float:
    """Share of the C-space torus (arc length × arc length, area L²) where S < μ.

    The grid nodes sit at equal arc-length steps, so each cell has area (L/n)². A cell whose
    four corner nodes agree counts whole (in or out); a cell where they disagree (the region's
    boundary crosses it), or that holds a seed with S < μ (a region smaller than a cell that
    no node sees), is measured by evaluating S exactly on the spline at
    :data:`FC_SUBSAMPLES`² points inside it. The error is then a fraction of the boundary
    cells' area rather than the node-sampling error of every cell, so the figure converges
    with the grid instead of depending on it (tests compare grids 128 to 512).

    Parameters
    ----------
    contour : the part.
    cmap : its friction map (n × n, node i at s_i = i L / n, both axes wrapping).
    mu : friction coefficient.
    seeds : seeds whose cells are always sub-sampled (those with S < μ are used).

    Returns
    -------
    The fraction in [0, 1].
    """
    return _fraction(contour, cmap, mu, seeds, None)


def fc_fraction_reachable(analysis: Analysis, gripper: GripperModel, mu: float) -> float | None:
    """:func:`fc_fraction` of what ``gripper`` reaches: the share of the torus where S < μ and
    the thin fingers reach the grasp (:func:`graspcore.gripper.thin_pair_mask`: the contacts fit,
    the jaw pushes in, the width is within the opening range), the same cell rule with
    "inside" meaning both, the boundary cells sub-sampled for both. None for plates (they
    reach only the parallel-jaw curve, which has no area).

    For disc fingers the analysis runs on the R-offset; the reach is judged at the contacts on
    the part of each node (and sub-sample) of the offset's grid.
    """
    if not gripper.thin:
        return None
    from graspcore.analysis import nearest_u
    from graspcore.gripper import thin_node_pairs_reachable, thin_pairs_reachable

    contour = analysis.contour
    part = contour if analysis.part is None else analysis.part

    def on_part(u: FloatArray) -> FloatArray:
        if analysis.part is None:
            return u
        fr = contour.frame(u, with_s=False, with_dkappa=False)
        return nearest_u(part, fr.r - analysis.finger_radius * fr.n)

    def nodes(u: FloatArray, where: NDArray[np.bool_]) -> NDArray[np.bool_]:
        # the reach mask of the nodes, evaluated only where S < μ (elsewhere it is not read)
        out = np.zeros(where.shape, dtype=bool)
        i, j = np.nonzero(where)
        out[i, j] = thin_node_pairs_reachable(part, gripper, on_part(u), i, j)
        return out

    def pairs(u1: FloatArray, u2: FloatArray) -> NDArray[np.bool_]:
        uu, inv = np.unique(np.concatenate([u1, u2]), return_inverse=True)
        up = on_part(uu)
        return thin_pairs_reachable(part, gripper, up[inv[: u1.size]], up[inv[u1.size :]])

    return _fraction(contour, analysis.cspace, mu, analysis.seeds, (nodes, pairs))


def _fraction(
    contour: Contour,
    cmap: CSpaceMap,
    mu: float,
    seeds: tuple[Seed, ...],
    reach: tuple[
        Callable[[FloatArray, NDArray[np.bool_]], NDArray[np.bool_]],
        Callable[[FloatArray, FloatArray], NDArray[np.bool_]],
    ]
    | None,
) -> float:
    """The cell rule of :func:`fc_fraction` with "inside" = S < μ and, if given, reached:
    ``reach`` is (the node parameters (n,) and the (n, n) pairs asked -> (n, n) bool, true only
    where asked and reached; the pairs (u1[i], u2[i]) -> (k,) bool)."""
    n = cmap.n
    inside = np.asarray(cmap.friction) < mu
    if reach is not None:
        inside &= reach[0](np.asarray(cmap.u, dtype=np.float64), inside)
    c = inside.astype(np.int8)
    right = np.roll(c, -1, axis=0)
    corners = c + right + np.roll(c, -1, axis=1) + np.roll(right, -1, axis=1)
    full = float(np.count_nonzero(corners == 4))
    mixed = (corners > 0) & (corners < 4)
    L = contour.perimeter
    for sd in seeds:
        if sd.grasp.friction < mu:
            i, j = (math.floor(s / L * n) % n for s in sd.grasp.s)
            if corners[i, j] == 0:  # a cell with every corner inside already counts whole
                mixed[i, j] = mixed[j, i] = True
    ci, cj = np.nonzero(mixed)
    if ci.size == 0:
        return full / (n * n)
    k = FC_SUBSAMPLES
    off = (np.arange(k) + 0.5) / k
    u_sub = contour.u_of_s((np.arange(n)[:, None] + off[None, :]).ravel() * (L / n)).reshape(n, k)
    u1 = np.repeat(u_sub[ci], k, axis=1).ravel()  # (cells, k*k): a varies slowest
    u2 = np.tile(u_sub[cj], (1, k)).ravel()
    ok = fields_at(contour, u1, u2).friction < mu
    if reach is not None and np.any(ok):
        ok[ok] = reach[1](u1[ok], u2[ok])  # the reach of the sub-samples in force closure only
    part = float(np.count_nonzero(ok)) / (k * k)
    return (full + part) / (n * n)


def at_mu(analysis: Analysis, mu: float) -> Analysis:
    """The analysis as :func:`~graspcore.analysis.analyze` gives it with ``mu_static=mu``.

    Only the static figures of the type 1 seeds (safe intervals, region areas) and the
    ranking depend on μ; the seeds themselves, the maps and the curves do not, so a second
    design with another μ costs this instead of a second analysis.
    """
    if mu == analysis.mu_static:
        return analysis
    seeds = list(analysis.seeds)
    idx = [i for i, sd in enumerate(seeds) if sd.type == "1"]
    if idx:
        u = np.array([seeds[i].grasp.u for i in idx])
        iv = safe_intervals(analysis.contour, u[:, 0].copy(), u[:, 1].copy(), mu)
        for k, i in enumerate(idx):
            sd = seeds[i]
            seeds[i] = replace(sd, safe_interval=iv[k], mu_static=mu, region_area=region_area(sd.grasp.det_j, mu))
    for i, sd in enumerate(seeds):
        if sd.type != "1":
            seeds[i] = replace(sd, mu_static=mu)
    return replace(analysis, seeds=rank_seeds(seeds), mu_static=mu)


def _base(part: str, spec: DesignSpec, sha: str | None, settings: str, grid: int) -> Row:
    row: Row = dict.fromkeys(COLUMN_NAMES)
    g = spec.gripper
    row.update(
        part=part,
        design=spec.name,
        content_sha256=sha,
        design_sha256=spec.sha256,
        settings=settings,
        grid=grid,
        mu=spec.mu,
        finger=spec.finger,
        radius=g.radius if g.thin and spec.spacing is None else None,
    )
    return row


def design_row(
    row: Row, analysis: Analysis, spec: DesignSpec, simulate: Callable[[Contour, Seed, DesignSpec], bool] | None
) -> Row:
    """Fill ``row`` with the analysis figures and ``spec``'s reachability on the seed grasps.

    ``analysis`` is :func:`~graspcore.analysis.analyze_fingers` of the part for the design's
    finger (its radius for thin fingers, 0 for plates). The reach is checked on the part itself,
    at each seed's contacts there (:meth:`~graspcore.analysis.Analysis.on_part`); with the
    design's scene, a seed the design reaches must also be free of the other objects
    (:func:`graspcore.scene.clutter_reach`, the part on the table as the spec places it)."""
    from graspcore.gripper import reachability, reachable_many

    contour = analysis.contour
    part = contour if analysis.part is None else analysis.part
    minima = _families_over_extent(analysis, spec)  # ranked most stable first
    type1 = [sd for sd in analysis.seeds if sd.type == "1"]
    # continuous families of type 1 grasps, where the analysis reports them, count as seeds too
    families = getattr(analysis, "families", ()) or ()
    on_part = analysis.on_parts([sd.grasp for sd in minima]) if minima else []
    # the reasons (costly: per grasp in Python) only matter when no seed is reachable
    fits = [bool(f) for f in reachable_many(part, on_part, spec.gripper)]
    blocked_by: list[str] = [""] * len(minima)  # the scene's reason, per seed the design reaches
    if spec.scene is not None and any(fits):
        from graspcore.scene import clutter_reach

        scene, k = spec.scene_with(part)
        for i, g in enumerate(on_part):
            if fits[i]:
                blocked_by[i] = clutter_reach(scene, k, g, spec.gripper).reason
    ok = [sd for sd, f, b in zip(minima, fits, blocked_by, strict=True) if f and not b]
    first_fit = next((i for i, f in enumerate(fits) if f), None)
    row.update(
        analysed_on=analysis.analysed_on,
        perimeter=contour.perimeter,
        n_control=contour.n_control,
        n_seeds=len(analysis.seeds),
        n_type1=len(type1) + len(families),
        n_type2_min=sum(1 for sd in minima if sd.type != "1"),
        best_S=min((sd.friction for sd in minima), default=None),
        n_reachable=len(ok),
        fc_fraction=fc_fraction(contour, analysis.cspace, spec.mu, analysis.seeds),
        fc_fraction_reachable=fc_fraction_reachable(analysis, spec.gripper, spec.mu),
        sigma_s=spec.sigma_s,
        sigma_mu=spec.sigma_mu,
        n_blocked=sum(1 for b in blocked_by if b) if spec.scene is not None else None,
        best_reachable_blocked_by=(blocked_by[first_fit] or None) if first_fit is not None else None,
    )
    if not ok:
        # the best seed's reason says what the design lacks
        reason = reachability(part, on_part, spec.gripper)[0].reason if minima else "no seed grasps"
        row["best_reachable_reason"] = reason
        if first_fit is not None:  # the design reaches some: the scene blocks them all
            n = sum(fits)
            every = "the one seed grasp" if n == 1 else f"all {n} seed grasps"
            row["best_reachable_reason"] = (
                f"the scene blocks {every} the design reaches (the best: {blocked_by[first_fit]})"
            )
        row["sim_held"] = None  # nothing was simulated: best_reachable_reason says why
        return row
    best = ok[0]
    g = best.grasp
    iv = safe_intervals(contour, g.u[:1].copy(), g.u[1:].copy(), spec.mu)[0]
    half = np.minimum(-iv[:, 0], iv[:, 1])
    p = analysis.contacts(g)
    row.update(
        best_reachable_type=best.type,
        best_reachable_S=float(g.friction),
        best_reachable_s1=float(g.s[0]),
        best_reachable_s2=float(g.s[1]),
        best_reachable_x1=float(p[0, 0]),
        best_reachable_y1=float(p[0, 1]),
        best_reachable_x2=float(p[1, 0]),
        best_reachable_y2=float(p[1, 1]),
        best_reachable_safe_lo1=_finite(iv[0, 0]),
        best_reachable_safe_hi1=_finite(iv[0, 1]),
        best_reachable_safe_lo2=_finite(iv[1, 0]),
        best_reachable_safe_hi2=_finite(iv[1, 1]),
        best_reachable_safe_range=_finite(float(np.min(half))),
        best_reachable_stability=best.stability,
        best_reachable_extent=_extent_json(best),
        min_mu_to_hold=float(min(sd.friction for sd in ok)),
    )
    from graspcore.quality import grasp_quality, p_hold_many, torque_scale

    ts = torque_scale(part)
    # p_hold of every reachable seed in one batch; the ICR half-width (the costliest figure)
    # of the best grasp only
    holds = p_hold_many(contour, [sd.grasp.s for sd in ok], spec.mu, spec.sigma_s, spec.sigma_mu)
    qs = [
        grasp_quality(analysis, sd.grasp, spec.mu, spec.sigma_s, spec.sigma_mu, ts, with_icr=k == 0, hold=holds[k])
        for k, sd in enumerate(ok)
    ]
    row.update(
        torque_scale=ts.rho,
        best_reachable_epsilon_l1=qs[0].epsilon_l1,
        best_reachable_epsilon_linf=qs[0].epsilon_linf,
        best_reachable_p_hold=qs[0].p_hold,
        best_reachable_icr_halfwidth=qs[0].icr_halfwidth,
        max_reachable_epsilon_l1=max(q.epsilon_l1 for q in qs),
        max_reachable_p_hold=max(q.p_hold for q in qs),
    )
    if simulate is not None:
        from graspcore.physics.model import SimulationError  # loaded with the simulator

        try:
            row["sim_held"] = bool(simulate(part, replace(best, grasp=analysis.on_part(g)), spec))
        except Exception as exc:  # the analysis stands; the row says why physics has no answer
            row["sim_held"] = None
            why = " ".join(str(exc).split()) if isinstance(exc, SimulationError) else one_line(exc)
            row["error"] = f"simulation failed: {why}"[:300]
    return row


def _families_over_extent(analysis: Analysis, spec: DesignSpec) -> tuple[Seed, ...]:
    """The analysis' minima with each family judged over its extent
    (:func:`~graspcore.gripper.best_reachable_members`, the reach checked on the part at the
    members' contacts): one with a reachable member is represented by its best one; re-ranked."""
    from graspcore.families import FamilySeed
    from graspcore.gripper import best_reachable_members

    minima = analysis.minima()
    out = list(minima)
    changed = False
    at = [i for i, sd in enumerate(out) if isinstance(sd, FamilySeed)]
    fams = [sd for sd in out if isinstance(sd, FamilySeed)]
    # all the part's families at once: one reach call per stage instead of one per family
    judged = best_reachable_members(
        analysis.contour, fams, spec.gripper, spec.mu, part=analysis.part, on_parts=analysis.on_parts
    )
    for i, (member, extent) in zip(at, judged, strict=True):
        if len(extent):
            out[i], changed = member, True
    return rank_seeds(out) if changed else minima


def _extent_json(seed: Seed) -> str | None:
    """A family's reachable sub-extents as JSON ``[[[s1a, s2a], [s1b, s2b]], ...]`` (m)."""
    extent = getattr(seed, "reachable_extent", None)
    if extent is None:
        return None
    return json.dumps([[[float(x) for x in row] for row in e] for e in extent])


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def part_rows(
    part: str,
    path: str,
    designs: tuple[DesignSpec, ...],
    settings: str,
    grid: int,
    simulate: Callable[[Contour, Seed, DesignSpec], bool] | None = None,
    heal: float = DEFAULT_HEAL,
    *,
    data: bytes | None = None,
) -> list[Row]:
    """One row per design for the part at ``path`` (``part`` is the name as given; ``heal``:
    see :func:`read_part`).

    With ``data`` (the file's bytes, read elsewhere: a worker that cannot see ``path``), the
    part is parsed from them (:func:`parse_part`) and ``path`` is never opened; the rows'
    ``content_sha256`` is the hash of ``data``.
    """
    t0 = time.perf_counter()
    sha: str | None = None
    try:
        if data is not None:
            sha = hashlib.sha256(data).hexdigest()
            contour = parse_part(data, path, heal)
        else:
            contour, sha = read_part(path, heal)
    except Exception as exc:
        msg = one_line(exc)
        if sha is None and data is None and os.path.exists(path):
            from graspcore.batch.discover import file_sha256

            sha = file_sha256(path)
        return [_base(part, d, sha, settings, grid) | {"error": msg} for d in designs]
    # per (finger radius, μ): thin fingers of radius R are analysed on the R-offset, plates on
    # the part (R = 0); a second μ of the same radius reuses its analysis (at_mu)
    analyses: dict[tuple[float, float], Analysis | str] = {}
    rows = []
    for d in designs:
        row = _base(part, d, sha, settings, grid)
        if d.spacing is not None:  # a thumb against a pair: its own figures (batch/three_rows.py)
            from graspcore.batch.three_rows import thumb_pair_row

            try:
                thumb_pair_row(row, contour, d, grid, simulate=simulate is not None)
            except Exception as exc:
                row["error"] = one_line(exc)
            rows.append(row)
            continue
        radius = float(d.gripper.radius) if d.gripper.thin else 0.0
        if (radius, d.mu) not in analyses:
            try:
                same = (a for (r, _), a in analyses.items() if r == radius)
                first = next(same, None)
                if isinstance(first, str):  # this radius failed (e.g. its offset cannot be built)
                    raise ContourError(first)
                if first is None:
                    analyses[radius, d.mu] = analyze_fingers(contour, radius, grid=grid, mu_static=d.mu)
                else:
                    analyses[radius, d.mu] = at_mu(first, d.mu)
            except Exception as exc:
                msg = one_line(exc)
                if radius > 0 and isinstance(exc, ContourError) and not msg.startswith("disc fingers"):
                    msg = one_line(ContourError(f"disc fingers of radius {radius * 1e3:.3g} mm: {msg}"))
                analyses[radius, d.mu] = msg
        a = analyses[radius, d.mu]
        if isinstance(a, str):
            row["error"] = a
        else:
            try:
                design_row(row, a, d, simulate)
            except Exception as exc:
                row["error"] = one_line(exc)
        rows.append(row)
    ms = (time.perf_counter() - t0) * 1e3
    for row in rows:
        row["analysis_ms"] = ms
    return rows


def load_simulator() -> Callable[[Contour, Seed, DesignSpec], bool]:
    """The physics check for ``--simulate``: does the design hold the part at its best grasp?

    Raises
    ------
    ContourError
        One line if :mod:`graspcore.physics` (or its grasp simulation) is not available.
    """
    try:
        from graspcore.physics.model import build_model
        from graspcore.physics.trial import run_trial
    except ImportError as exc:
        raise ContourError(
            f"--simulate needs graspcore.physics (MuJoCo), which fails to load ({one_line(exc)})"
        ) from exc

    def held(contour: Contour, seed: Seed, spec: DesignSpec) -> bool:
        """Whether the trial holds; a model or trial that cannot be simulated raises
        (SimulationError, ContourError) rather than reading as not held."""
        # one model per part and design (the trial sets the grasp in place on it)
        return bool(run_trial(build_model(contour, spec.gripper), seed.grasp, spec.mu, spec.force).held)

    return held
