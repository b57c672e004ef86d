"""The app's only entry into graspcore's heavy calls, with a small shared cache.

``heat`` is the fast first stage (the S grid), ``full`` the whole analysis (curves, seeds,
jaw profile). Results are cached by contour identity, so tabs following a presenter reuse
the presenter's results instead of recomputing them.

The full analysis runs in a helper process (one, shared by all clients; see app.helper) so
that it does not compete for the interpreter lock with the fast lane that publishes heat maps;
if the process cannot be used it runs in the calling thread instead.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from app.helper import Helper, HelperDiedError, HelperTimeoutError
from graspcore.analysis import analyze, seed_grid_size
from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap, friction_map

MU_STATIC = 0.05  # the paper's μ for the finger rectangles (figs. 3 and 4)
# Set GRASP_EXPLORER_INPROCESS=1 to run the analysis in the calling thread.
USE_PROCESS = os.environ.get("GRASP_EXPLORER_INPROCESS", "") not in ("1", "true", "yes")
log = logging.getLogger(__name__)
_HELPER: Helper | None = None
_HELPER_LOCK = threading.Lock()
_HELPER_FAILURES = 0
_MAX_HELPER_FAILURES = 3
# A helper stuck on one analysis would stall every client's slow lane (one helper serves all):
# past this many seconds (queueing included) it is killed and a new one starts on the next call.
ANALYSIS_TIMEOUT = float(os.environ.get("GRASP_EXPLORER_ANALYSIS_TIMEOUT", "120"))


class AnalysisTimeoutError(TimeoutError):
    """The helper process did not finish an analysis in :data:`ANALYSIS_TIMEOUT` seconds."""


@dataclass(frozen=True, eq=False)
class Result:
    """What the views draw for one contour at one grid size.

    Attributes
    ----------
    contour, grid : the input.
    cspace : the S grid.
    curves : the three curve sets (``.symmetry``, ``.anti_symmetry``, ``.critical``) or None.
    seeds : ranked seeds (most stable first).
    jaw : the parallel-jaw profile, or None.
    analysis : the graspcore Analysis (None in the fallback).
    ms : compute time in milliseconds.
    """

    contour: Contour
    grid: int
    cspace: CSpaceMap
    curves: Any = None
    seeds: tuple[Any, ...] = ()
    jaw: Any = None
    analysis: Any = None
    ms: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)


class _Cache:
    def __init__(self, size: int) -> None:
        self._size = size
        self._items: OrderedDict[tuple[int, int, str], tuple[Contour, Any]] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, contour: Contour, grid: int, kind: str) -> Any:
        key = (id(contour), grid, kind)
        with self._lock:
            hit = self._items.get(key)
            if hit is None or hit[0] is not contour:
                return None
            self._items.move_to_end(key)
            return hit[1]

    def put(self, contour: Contour, grid: int, kind: str, value: Any) -> None:
        with self._lock:
            self._items[(id(contour), grid, kind)] = (contour, value)
            while len(self._items) > self._size:
                self._items.popitem(last=False)


_CACHE = _Cache(24)


def check_contour(contour: Contour) -> Contour:
    """Raise ContourError if graspcore would refuse to analyse ``contour`` (too sharp a bend);
    edits and imports call this so that such a shape never replaces the last good one."""
    seed_grid_size(contour)
    return contour


def heat(contour: Contour, grid: int) -> CSpaceMap:
    """The S grid (fast stage)."""
    got = _CACHE.get(contour, grid, "heat")
    if got is None:
        full_hit = _CACHE.get(contour, grid, "full")
        got = full_hit.cspace if full_hit is not None else friction_map(contour, grid)
        _CACHE.put(contour, grid, "heat", got)
    return got


def three_heat(contour: Contour, spacing: float, grid: int) -> Any:
    """The thumb-and-pair μ* grid (:func:`graspcore.three.three_map`, compiled, exact per node)
    at the pair spacing ``spacing`` (fast stage, cached as the S grid is)."""
    from graspcore.three import three_map

    kind = f"three:{float(spacing)!r}"
    got = _CACHE.get(contour, grid, kind)
    if got is None:
        got = three_map(contour, spacing, grid)
        _CACHE.put(contour, grid, kind, got)
    return got


THREE_SEED_GRID = 128  # the grid the three-finger seeds are searched on (MATH.md: counts stable 16-64)


def three_found(contour: Contour, spacing: float, grid: int = THREE_SEED_GRID) -> Any:
    """The three-finger map's seeds and μ* = 0 curve points (:class:`app.three.ThreeFound`;
    slow stage, 1-3 s on the samples; cached per contour and spacing)."""
    from app.three import ThreeFound, zero_curve_points
    from graspcore.three import three_seeds

    kind = f"three-seeds:{float(spacing)!r}"
    got = _CACHE.get(contour, grid, kind)
    if got is None:
        t0 = time.perf_counter()
        tm = three_heat(contour, spacing, grid) if spacing > 0 else None
        error = ""
        try:
            seeds = tuple(three_seeds(contour, spacing, grid, tm=tm))
        except ValueError as exc:  # graspcore's search failed (a root not bracketed): say so, show no seeds
            log.warning("three-finger seeds at d = %g, grid %d: %s", spacing, grid, exc)
            seeds, error = (), f"the seed search failed at this spacing and grid ({exc})"
        zero = zero_curve_points(contour, spacing, grid)
        got = ThreeFound(float(spacing), seeds, zero, int(grid), (time.perf_counter() - t0) * 1e3, error)
        _CACHE.put(contour, grid, kind, got)
    return got


ZOOM_PATCH = 192  # samples per side of the zoomed window's own S patch


def friction_patch(contour: Contour, centre: Any, half: float, n: int = ZOOM_PATCH) -> Any:
    """S on an n x n lattice of the window ``|s_i - centre_i| <= half`` (arc lengths, wrapped on
    the torus), evaluated exactly at each node (``graspcore.grasp.fields_at``), not read off the
    C-space grid: a zoomed view shows detail finer than the grid's. Axis 0 = s1, axis 1 = s2."""
    import numpy as np

    from graspcore.grasp import fields_at

    L = contour.perimeter
    c = np.asarray(centre, dtype=np.float64)
    t = (np.arange(n) + 0.5) / n * (2.0 * half) - half  # pixel centres
    a, b = np.meshgrid(np.mod(c[0] + t, L), np.mod(c[1] + t, L), indexing="ij")
    f = fields_at(contour, contour.u_of_s(a.ravel()), contour.u_of_s(b.ravel()))
    return f.friction.reshape(n, n)


def epsilon_map(seen: Contour, part: Contour, radius: float, cmap: Any, mu: float, scale: Any = None) -> Any:
    """The Ferrari–Canny ε (L1) of every grasp of the C-space grid ``cmap`` at ``mu`` (0 where
    there is no force closure), shape (n, n), axis 0 = s1: the map the C-space shows when shaded
    by quality (:func:`graspcore.quality.epsilon_l1_pairs`, exact per node). Disc fingers of
    radius ``radius`` touch ``part`` at the grid's points of the analysed offset ``seen`` less
    ρ times the normal; the torque scale is the part's (``scale``, its
    :func:`graspcore.quality.torque_scale` if already known)."""
    import numpy as np

    from graspcore.quality import epsilon_l1_pairs, torque_scale

    fr = seen.frame(np.asarray(cmap.u, dtype=np.float64), with_s=False, with_dkappa=False)
    pts = fr.r - radius * fr.n
    inward = -fr.n
    n = pts.shape[0]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    contacts = np.stack([pts[i.ravel()], pts[j.ravel()]], axis=1)
    normals = np.stack([inward[i.ravel()], inward[j.ravel()]], axis=1)
    ts = torque_scale(part) if scale is None else scale
    eps = epsilon_l1_pairs(contacts, normals, mu, ts.centroid, ts.rho).reshape(n, n)
    np.fill_diagonal(eps, 0.0)  # both fingers at one point: no grasp
    return eps


def full(contour: Contour, grid: int) -> Result:
    """The whole analysis (slow stage)."""
    got = _CACHE.get(contour, grid, "full")
    if got is not None:
        return got
    t0 = time.perf_counter()
    a = _run_analysis(contour, grid)
    res = Result(
        contour=contour,
        grid=grid,
        cspace=a.cspace,
        curves=a.curves,
        seeds=tuple(a.seeds),
        jaw=a.jaw,
        analysis=a,
        ms=(time.perf_counter() - t0) * 1e3,
        timings=dict(a.timings),
    )
    _CACHE.put(contour, grid, "full", res)
    return res


def merge_tree(res: Result) -> Any:
    """The exact merge tree of the result's regions {S < μ} (graspcore.regions; computed on the
    first call, about 0.1 s, then kept per contour: it does not depend on the grid)."""
    if res.analysis is None:
        return None
    got = _CACHE.get(res.contour, 0, "tree")
    if got is None:
        got = res.analysis.merge_tree
        _CACHE.put(res.contour, 0, "tree", got)
    return got


def region_count(contour: Contour, mu: float) -> int | None:
    """Exact number of distinct force-closure regions at μ, or None until :func:`merge_tree`
    has run for this contour (never blocks)."""
    tree = _CACHE.get(contour, 0, "tree")
    return None if tree is None else int(tree.count(mu))


def _remote_analyze(points: Any, degree: int, grid: int, mu_static: float) -> Any:
    """Runs in the helper process: rebuild the contour (bit-identical) and analyse it; degree 0
    means ``points`` is the piece table of an exact piecewise contour (:func:`_rebuilt_pieces`)."""
    contour = _rebuilt_pieces(points) if degree == 0 else Contour.from_control_points(points, degree)
    return analyze(contour, grid=grid, mu_static=mu_static)


def _rebuilt_pieces(table: Any) -> Contour:
    """The piecewise contour whose :attr:`~graspcore.contour.Contour.pieces` ``table`` is, as
    :meth:`Contour.from_pieces` would build it, without its checks: the table is a contour's
    of this app (validated when it was built; counter-clockwise, as every contour's table is),
    sent here bit for bit. Those checks were 3-4 ms of a dragged offset's settled analysis (the
    Gauss-Legendre lengths of every polynomial piece, the dense points' simplicity test)."""
    return Contour(control_points=None, degree=0, piece_table=table)


def _warm() -> None:
    """Run a tiny analysis now, so that the first real one does not wait for the imports and for
    loading the compiled kernels."""
    import numpy as np

    t = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    contour = Contour.from_control_points(np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)])
    analyze(contour, grid=32)
    friction_map(contour, 32)  # S alone: what a display grid finer than the seed grid uses


def warm_in_background() -> threading.Thread:
    """Load the kernels this process uses (the heat map's) on a background thread."""
    import numpy as np

    def run() -> None:
        t = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
        try:
            friction_map(Contour.from_control_points(np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)]), 32)
        except Exception:  # warming is an optimisation: a failure shows up in the first real call
            log.exception("kernel warm-up failed")

    thread = threading.Thread(target=run, name="grasp-explorer-warm", daemon=True)
    thread.start()
    return thread


def _helper() -> Helper | None:
    global _HELPER, _HELPER_FAILURES
    if not USE_PROCESS or _HELPER_FAILURES >= _MAX_HELPER_FAILURES:
        return None
    with _HELPER_LOCK:
        if _HELPER is None:
            try:
                _HELPER = Helper(initializer=_warm, name="grasp-explorer-analysis")
            except HelperDiedError as exc:
                _HELPER_FAILURES += 1
                log.warning("%s; analysing in this process", exc)
                return None
        return _HELPER


def start_helper() -> None:
    """Start the helper process ahead of the first analysis (optional); it compiles the kernels."""
    _helper()


def stop_helper() -> None:
    """Stop the helper process."""
    global _HELPER
    with _HELPER_LOCK:
        helper, _HELPER = _HELPER, None
    if helper is not None:
        helper.stop()


def _drop_helper(helper: Helper, why: str) -> None:
    """Count one failure for ``helper`` (however many calls saw it) and forget it: the next
    analysis starts a new one."""
    global _HELPER, _HELPER_FAILURES
    with _HELPER_LOCK:
        if _HELPER is not helper:
            return
        _HELPER = None
        _HELPER_FAILURES += 1
        failures = _HELPER_FAILURES
    log.warning("analysis process %s (failure %d of %d)", why, failures, _MAX_HELPER_FAILURES)


def _run_analysis(contour: Contour, grid: int) -> Any:
    helper = _helper()
    if helper is not None:
        try:
            return helper.call(
                _remote_analyze,
                contour.pieces if contour.is_piecewise else contour.control_points,
                0 if contour.is_piecewise else contour.degree,
                grid,
                MU_STATIC,
                timeout=ANALYSIS_TIMEOUT,
            )
        except HelperTimeoutError:
            _drop_helper(helper, f"timed out after {ANALYSIS_TIMEOUT:g} s; restarting it")
            helper.stop(wait=0.0)  # it may be busy with someone else's call that hangs
            raise AnalysisTimeoutError(
                f"the analysis took longer than {ANALYSIS_TIMEOUT:g} s and was stopped (grid {grid})"
            ) from None
        except HelperDiedError as exc:  # a dead helper must not break the app: compute here this time
            _drop_helper(helper, f"failed ({exc}); analysing in this process")
    return analyze(contour, grid=grid, mu_static=MU_STATIC)
