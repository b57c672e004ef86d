"""The app's only entry into graspcore's heavy calls, with a small shared cache.

``heat`` is the fast first stage (the S grid), ``full`` the whole analysis (curves, seeds,
jaw profile). Results are cached by contour identity, so tabs following a presenter reuse
the presenter's results instead of recomputing them.

The full analysis runs in a helper process (one, shared by all clients) so that it does not
compete for the interpreter lock with the fast lane that publishes heat maps; if the process
cannot be used it runs in the calling thread instead.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from graspcore.analysis import analyze, seed_grid_size
from graspcore.contour import Contour
from graspcore.cspace import CSpaceMap, friction_map

MU_STATIC = 0.05  # the paper's μ for the finger rectangles (figs. 3 and 4)
# Set GRASP_EXPLORER_INPROCESS=1 to run the analysis in the calling thread.
USE_PROCESS = os.environ.get("GRASP_EXPLORER_INPROCESS", "") not in ("1", "true", "yes")
log = logging.getLogger(__name__)
_POOL: ProcessPoolExecutor | None = None
_POOL_LOCK = threading.Lock()
_POOL_FAILURES = 0
_MAX_POOL_FAILURES = 3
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


def _remote_analyze(points: Any, degree: int, grid: int, mu_static: float) -> Any:
    """Runs in the helper process: rebuild the contour (bit-identical) and analyse it."""
    return analyze(Contour.from_control_points(points, degree), grid=grid, mu_static=mu_static)


def _warm() -> None:
    """Compile graspcore's kernels now (numba: about 40 s on a fresh 2-core machine, then
    cached on disk), so that the first real analysis is not the one that waits."""
    import numpy as np

    t = np.linspace(0.0, 2.0 * np.pi, 12, endpoint=False)
    contour = Contour.from_control_points(np.c_[0.05 * np.cos(t), 0.03 * np.sin(t)])
    analyze(contour, grid=32)
    friction_map(contour, 32)  # S alone: what a display grid finer than the seed grid uses


def warm_in_background() -> threading.Thread:
    """Compile the kernels this process uses (the heat map's) on a background thread."""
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


def _pool() -> ProcessPoolExecutor | None:
    global _POOL
    if not USE_PROCESS or _POOL_FAILURES >= _MAX_POOL_FAILURES:
        return None
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ProcessPoolExecutor(
                max_workers=1, mp_context=multiprocessing.get_context("spawn"), initializer=_warm
            )
        return _POOL


@contextlib.contextmanager
def _main_not_reimported() -> Iterator[None]:
    """Hide the main script from ``spawn`` while the helper starts.

    The helper needs only this module; without this, a script that creates the app outside an
    ``if __name__ == "__main__":`` guard would be re-run by the child and kill it.
    """
    main = sys.modules.get("__main__")
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if main is not None and k in main.__dict__}
    try:
        if main is not None:
            main.__dict__.pop("__file__", None)
            main.__dict__["__spec__"] = None
        yield
    finally:
        if main is not None:
            main.__dict__.pop("__spec__", None)
            main.__dict__.update(saved)


def _submit(pool: ProcessPoolExecutor, fn: Any, *args: Any) -> Any:
    with _POOL_LOCK, _main_not_reimported():
        return pool.submit(fn, *args)


def start_pool() -> None:
    """Start the helper process ahead of the first analysis (optional)."""
    p = _pool()
    if p is not None:
        _submit(p, _warm)


def shutdown_pool() -> None:
    """Stop the helper process."""
    global _POOL
    with _POOL_LOCK:
        pool, _POOL = _POOL, None
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)


def _kill_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a hung helper: the next analysis starts a new one (counts as one pool failure)."""
    global _POOL, _POOL_FAILURES
    with _POOL_LOCK:
        if _POOL is pool:
            _POOL_FAILURES += 1
            _POOL = None
    log.warning("analysis process timed out after %g s; restarting it", ANALYSIS_TIMEOUT)
    for proc in list(getattr(pool, "_processes", {}).values()):
        with contextlib.suppress(Exception):
            proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def _run_analysis(contour: Contour, grid: int) -> Any:
    global _POOL, _POOL_FAILURES
    pool = _pool()
    if pool is not None:
        try:
            future = _submit(pool, _remote_analyze, contour.control_points, contour.degree, grid, MU_STATIC)
            try:
                return future.result(timeout=ANALYSIS_TIMEOUT)
            except TimeoutError:
                _kill_pool(pool)
                raise AnalysisTimeoutError(
                    f"the analysis took longer than {ANALYSIS_TIMEOUT:g} s and was stopped (grid {grid})"
                ) from None
        except BrokenProcessPool as exc:  # a dead helper must not break the app: compute here this time
            with _POOL_LOCK:
                if _POOL is pool:  # one failure per helper, however many analyses were queued on it
                    _POOL_FAILURES += 1
                    _POOL = None
            log.warning(
                "analysis process failed (%s); analysing in this process (failure %d of %d)",
                exc,
                _POOL_FAILURES,
                _MAX_POOL_FAILURES,
            )
        except RuntimeError as exc:  # the pool was shut down meanwhile (server stopping)
            log.info("analysis pool unavailable (%s); analysing in this process", exc)
    return analyze(contour, grid=grid, mu_static=MU_STATIC)
