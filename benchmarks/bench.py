"""Benchmarks of graspcore: ``python -m benchmarks.bench [--quick] [--json OUT] [--repeats N]``.

Sections (each a median over ``--repeats`` runs, 7 by default and 3 with ``--quick``):

1. **analysis** -- :func:`graspcore.analysis.analyze` at grids 128, 256 and 512 on each
   sample, per stage (``Analysis.timings``: grid, curves, seeds, jaw, total);
2. **update** -- the app's update step: analysis plus the heat-map image and its JPEG, with the
   app's own :func:`app.render.heat_rgb` and :func:`app.render.encode_jpeg`, at 128 and 256;
3. **capture / tracking** -- per 640 × 480 frame: :func:`graspcore.capture.contour_from_image`
   and :meth:`graspcore.tracking.AutoTracker.step`;
4. **scaling** -- total time against the grid size and against the number of control points,
   with the fitted log-log exponent;
5. **memory** -- tracemalloc peak (numpy's buffers are traced) of ``analyze(grid=1024)`` and
   its resident-set peak (``ru_maxrss`` after resetting the kernel's peak mark), each in a
   fresh interpreter;
6. **baseline** -- ``benchmarks/baseline.py`` (scipy BSpline, a dense numpy S grid, grid
   minima polished by Nelder–Mead, contourpy zero sets), its accuracy against the seeds of
   kind "min", and ``ratio = baseline time / our time`` at grid 256 once the baseline's
   tolerances are tight enough to be as accurate (≤ 1e-6 × size where it gets there);
7. **profile** -- the ten functions with the largest own time in ``analyze(grid=256)``.

The first ``analyze`` of the process (imports, numba's compilation or cache load) is timed
apart as the warm-up and kept out of every median. Every timing is taken with both
``time.perf_counter`` (wall) and ``time.process_time`` (CPU of this process); on a machine
shared with other work the wall time is the noisier of the two.
Each run analyses a fresh copy of the contour (cold per-contour caches, as after a drag).

Run from the repository root (``benchmarks`` is not installed). Samples are read from the
checkout's ``samples/*.json`` when present, else built in.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import json
import math
import os
import platform
import pstats
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar

import cv2
import numpy as np
from numpy.typing import NDArray

from app import render
from benchmarks import baseline as baseline_mod
from graspcore._types import FloatArray
from graspcore.analysis import analyze
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.grasp import fields_at
from graspcore.seeds import SEED_SYSTEMS

Record = dict[str, float]
T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parents[1]
SAMPLES_DIR = REPO_ROOT / "samples"
SAMPLE_NAMES = ("ellipse", "plug", "star")

ANALYSIS_GRIDS = (128, 256, 512)
UPDATE_GRIDS = (128, 256)
SCALING_GRIDS = (64, 96, 128, 192, 256, 384, 512)
SCALING_CONTROLS = (16, 32, 64, 128, 256)
MEMORY_GRID = 1024
BASELINE_GRID = 256
# Nelder–Mead tolerance ladder of the baseline (xatol in u; fatol = xatol), loosest first.
BASELINE_XATOL = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12)
# Target position accuracy of the baseline, relative to the contour size.
TARGET_ACCURACY = 1e-6
# A baseline minimum farther than this (× size) from every seed of ours counts as not found.
MATCH_RADIUS = 1e-3
UPDATE_MU = 0.3  # the explorer's starting μ: the heat map shades {S < μ}
FRAME_SHAPE = (480, 640, 3)
PROFILE_TOP = 10


# --------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class BenchConfig:
    """What to run.

    Attributes
    ----------
    quick : the reduced set (one sample for scaling and memory, fewer grids).
    repeats : runs per measurement (medians are reported).
    analysis_grids, update_grids : grids of sections 1 and 2.
    scaling_grids, scaling_controls : grids and control-point counts of section 4.
    scaling_all_samples : grid scaling on every sample (else the representative one).
    memory_all_samples : memory on every sample (else the representative one).
    baseline_xatol : the baseline's tolerance ladder.
    memory_grid, baseline_grid, profile_grid : grids of sections 5, 6 and 7.
    memory_isolated : measure memory in a fresh interpreter per sample.
    """

    quick: bool
    repeats: int
    analysis_grids: tuple[int, ...] = ANALYSIS_GRIDS
    update_grids: tuple[int, ...] = UPDATE_GRIDS
    scaling_grids: tuple[int, ...] = SCALING_GRIDS
    scaling_controls: tuple[int, ...] = SCALING_CONTROLS
    scaling_all_samples: bool = True
    memory_all_samples: bool = True
    baseline_xatol: tuple[float, ...] = BASELINE_XATOL
    memory_grid: int = MEMORY_GRID
    baseline_grid: int = BASELINE_GRID
    profile_grid: int = BASELINE_GRID
    memory_isolated: bool = True

    @classmethod
    def make(cls, quick: bool, repeats: int | None = None) -> BenchConfig:
        """Defaults of the full (7 repeats) or ``--quick`` (3 repeats) run."""
        if not quick:
            return cls(quick=False, repeats=repeats or 7)
        return cls(
            quick=True,
            repeats=repeats or 3,
            scaling_grids=(64, 128, 256, 512),
            scaling_controls=(16, 64, 256),
            scaling_all_samples=False,
            memory_all_samples=False,
            baseline_xatol=(1e-4, 1e-6, 1e-8),
        )


# --------------------------------------------------------------------------- samples
@dataclass(frozen=True)
class BenchSample:
    """A contour to benchmark and where it came from.

    Attributes
    ----------
    name : sample name.
    contour : the contour.
    source : file path, or "built-in".
    note : how it was read (empty if by :func:`graspcore.formats.load_contour`).
    """

    name: str
    contour: Contour
    source: str
    note: str = ""


def builtin_ellipse() -> Contour:
    """Ellipse a = 0.06 m, b = 0.04 m fitted with 64 control points."""
    t = np.linspace(0.0, 2.0 * np.pi, 4000, endpoint=False)
    return fit_points(np.c_[0.06 * np.cos(t), 0.04 * np.sin(t)], n_control=64).contour


def builtin_star(seed: int = 3, n: int = 14, amplitude: float = 0.2) -> Contour:
    """A random smooth star-shaped contour from ``n`` control points (fixed seed)."""
    rng = np.random.default_rng(seed)
    ang = 2 * np.pi * np.arange(n) / n
    radius = 0.05 * (1 + amplitude * sum(rng.normal() * np.cos(k * ang + rng.uniform(0, 6)) / k for k in (2, 3, 4)))
    return Contour.from_control_points(np.c_[radius * np.cos(ang), radius * np.sin(ang)])


def bean_points(m: int = 4000) -> FloatArray:
    """Dense samples of a bean: an ellipse (38 × 21 mm semi-axes) bent around a 50 mm circle."""
    t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    x, y = 0.038 * np.cos(t), 0.021 * np.sin(t)
    bend = 0.05
    phi, rho = x / bend, bend - y
    return np.c_[rho * np.sin(phi), bend - rho * np.cos(phi)]


def builtin_bean(n_control: int = 64) -> Contour:
    """The bean of :func:`bean_points` fitted with ``n_control`` control points."""
    return fit_points(bean_points(), n_control=n_control).contour


_BUILTINS: dict[str, tuple[str, Callable[[], Contour]]] = {
    "ellipse": ("ellipse", builtin_ellipse),
    "plug": ("bean", builtin_bean),
    "star": ("star", builtin_star),
}


def _read_bspline_json(path: Path) -> Contour:
    """The canonical B-spline JSON, ignoring keys other than ``degree`` and ``control_points``."""
    obj = json.loads(path.read_text(encoding="utf-8"))
    if not isinstance(obj, dict) or obj.get("kind") != "bspline":
        raise ContourError("not a bspline JSON object")
    return Contour.from_control_points(obj["control_points"], int(obj.get("degree", 3)))


def load_samples(names: Sequence[str] = SAMPLE_NAMES, samples_dir: Path = SAMPLES_DIR) -> list[BenchSample]:
    """The benchmark samples: ``samples/<name>.json`` if readable, else the built-in stand-in.

    A file that :func:`~graspcore.formats.load_contour` refuses but that holds the canonical
    B-spline form is read directly (its extra keys ignored) and the refusal is kept as a note.
    """
    from graspcore.formats import load_contour

    out: list[BenchSample] = []
    for name in names:
        path = samples_dir / f"{name}.json"
        if path.is_file():
            try:
                out.append(BenchSample(name, load_contour(path), str(path)))
                continue
            except ContourError as exc:
                refusal = f"load_contour refused it ({exc})"
            try:
                note = refusal + "; control points read directly"
                out.append(BenchSample(name, _read_bspline_json(path), str(path), note))
                continue
            except (ContourError, OSError, ValueError, KeyError, TypeError) as exc:
                note = f"{refusal}; unreadable ({exc}): built-in used"
        else:
            note = f"{path.name} absent: built-in used"
        label, make = _BUILTINS.get(name, (name, builtin_star))
        note = note.replace("built-in", f"built-in {label}")
        out.append(BenchSample(label, make(), "built-in", note))
    return out


def fresh(contour: Contour) -> Contour:
    """A copy of ``contour`` with empty per-contour caches (arc length table, hull, ...)."""
    return dataclasses.replace(contour)


# --------------------------------------------------------------------------- timing
def _timed(fn: Callable[[], T]) -> tuple[float, float, T]:
    """Wall and CPU milliseconds of one call, and its result."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    c1, w1 = time.process_time(), time.perf_counter()
    return (w1 - w0) * 1e3, (c1 - c0) * 1e3, out


def medians(records: Sequence[Record]) -> Record:
    """Per-key medians of a list of records with the same keys."""
    return {k: float(statistics.median(r.get(k, math.nan) for r in records)) for k in records[0]}


def median_of(fn: Callable[..., Record], repeats: int, *args: Any) -> Record:
    """Per-key medians of ``fn(*args)`` over ``repeats`` runs (at least one)."""
    return medians([fn(*args) for _ in range(max(1, repeats))])


def interleaved_medians(fn: Callable[..., Record], cells: Sequence[tuple[Any, ...]], repeats: int) -> list[Record]:
    """Per-key medians of ``fn(*cell)`` for each cell, the repeats taken round-robin over the
    cells: a burst of load on a shared machine then spoils one run of many cells, not the
    median of one."""
    runs: list[list[Record]] = [[] for _ in cells]
    for _ in range(max(1, repeats)):
        for k, cell in enumerate(cells):
            runs[k].append(fn(*cell))
    return [medians(r) for r in runs]


def _time_frames(
    step: Callable[[NDArray[np.uint8]], object], frames: Sequence[NDArray[np.uint8]], repeats: int
) -> Record:
    """Medians of ``step(frame)`` over ``repeats`` frames (cycling through ``frames``)."""
    recs = []
    for k in range(max(1, repeats)):
        frame = frames[k % len(frames)]
        wall, cpu, _ = _timed(lambda frame=frame: step(frame))
        recs.append({"wall": wall, "cpu": cpu})
    return medians(recs)


def analysis_record(contour: Contour, grid: int) -> Record:
    """One timed :func:`analyze` on a fresh copy: wall, CPU and per-stage milliseconds."""
    c = fresh(contour)
    wall, cpu, result = _timed(lambda: analyze(c, grid=grid))
    rec = {"wall": wall, "cpu": cpu}
    rec.update({f"stage_{k}": float(v) for k, v in result.timings.items()})
    return rec


# --------------------------------------------------------------------------- 1. analysis
def bench_analysis(samples: Sequence[BenchSample], grids: Sequence[int], repeats: int) -> dict[str, Any]:
    """Section 1: medians per sample and grid, and medians over the samples."""
    return _per_sample_and_grid(analysis_record, samples, grids, repeats)


def _per_sample_and_grid(
    fn: Callable[[Contour, int], Record], samples: Sequence[BenchSample], grids: Sequence[int], repeats: int
) -> dict[str, Any]:
    """Medians of ``fn(contour, grid)`` per sample and grid (interleaved), and over samples."""
    cells = [(smp, g) for smp in samples for g in grids]
    results = interleaved_medians(fn, [(smp.contour, g) for smp, g in cells], repeats)
    per: dict[str, dict[str, Record]] = {smp.name: {} for smp in samples}
    for (smp, g), rec in zip(cells, results, strict=True):
        per[smp.name][str(g)] = rec
    over = {str(g): medians([per[s.name][str(g)] for s in samples]) for g in grids}
    return {"per_sample": per, "median_over_samples": over}


# --------------------------------------------------------------------------- 2. update step
def update_record(contour: Contour, grid: int) -> Record:
    """One app update step on a fresh copy: analysis, then heat-map encoding (ms, bytes)."""
    c = fresh(contour)
    w0, c0 = time.perf_counter(), time.process_time()
    result = analyze(c, grid=grid)
    w1, c1 = time.perf_counter(), time.process_time()
    jpeg = render.encode_jpeg(render.heat_rgb(result.cspace.friction, UPDATE_MU))
    w2, c2 = time.perf_counter(), time.process_time()
    return {
        "wall": (w2 - w0) * 1e3,
        "cpu": (c2 - c0) * 1e3,
        "analysis_wall": (w1 - w0) * 1e3,
        "encode_wall": (w2 - w1) * 1e3,
        "encode_cpu": (c2 - c1) * 1e3,
        "jpeg_kb": len(jpeg) / 1024.0,
    }


def bench_update(samples: Sequence[BenchSample], grids: Sequence[int], repeats: int) -> dict[str, Any]:
    """Section 2: the update step per sample and grid, and medians over the samples."""
    return _per_sample_and_grid(update_record, samples, grids, repeats)


# --------------------------------------------------------------------------- 3. capture / tracking
def synthetic_frames(count: int = 8, shape: tuple[int, int, int] = FRAME_SHAPE) -> list[NDArray[np.uint8]]:
    """Camera-like BGR frames: a dark ellipse on a light table, moving a few pixels a frame."""
    frames = []
    h, w = shape[:2]
    for k in range(count):
        img = np.full(shape, 205, dtype=np.uint8)
        centre = (w // 2 + 3 * k, h // 2 + 2 * k)
        cv2.ellipse(img, centre, (150, 100), 10.0 + 2.0 * k, 0.0, 360.0, (40, 40, 40), -1, cv2.LINE_AA)
        frames.append(img)
    return frames


def bench_capture(repeats: int) -> dict[str, Any]:
    """Section 3a: per-frame capture, :func:`graspcore.capture.contour_from_image` on 640 × 480 frames."""
    from graspcore.capture import contour_from_image

    frames = synthetic_frames()
    try:
        contour_from_image(frames[0])
        timing = _time_frames(contour_from_image, frames[1:], repeats)
    except Exception as exc:
        return {"status": "n/a", "reason": f"contour_from_image(frame) failed: {type(exc).__name__}: {exc}"}
    return {"status": "ok", "entry": "graspcore.capture.contour_from_image", **timing}


def bench_tracking(repeats: int) -> dict[str, Any]:
    """Section 3b: per-frame tracking, :meth:`graspcore.tracking.AutoTracker.step` on 640 × 480
    frames (the first frame captures the object, later ones are tracking steps)."""
    from graspcore.tracking import AutoTracker

    frames = synthetic_frames()
    try:
        tracker = AutoTracker()
        tracker.step(frames[0])
        timing = _time_frames(tracker.step, frames[1:], repeats)
    except Exception as exc:
        return {"status": "n/a", "reason": f"AutoTracker.step(frame) failed: {type(exc).__name__}: {exc}"}
    return {"status": "ok", "entry": "graspcore.tracking.AutoTracker.step", **timing}


# --------------------------------------------------------------------------- 4. scaling
def loglog_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """Slope of ``log y`` against ``log x`` (least squares, ``np.polyfit``); NaN if < 2 points."""
    xs, ys = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    ok = (xs > 0) & (ys > 0)
    if np.count_nonzero(ok) < 2:
        return math.nan
    return float(np.polyfit(np.log(xs[ok]), np.log(ys[ok]), 1)[0])


_STAGES = ("grid", "curves", "seeds", "jaw", "total")


def _stage(rec: Record, stage: str) -> float:
    """A stage's milliseconds from ``Analysis.timings`` (NaN if that stage is not reported)."""
    return rec.get(f"stage_{stage}", math.nan)


def _exponents(sizes: Sequence[int], recs: Sequence[Record]) -> dict[str, float]:
    out = {"wall": loglog_exponent(sizes, [r["wall"] for r in recs])}
    out.update({st: loglog_exponent(sizes, [_stage(r, st) for r in recs]) for st in _STAGES})
    return out


def bench_grid_scaling(samples: Sequence[BenchSample], grids: Sequence[int], repeats: int) -> dict[str, Any]:
    """Section 4a: total and per-stage time against the grid size, with log-log exponents.

    Below ``analysis.SEED_GRID_MIN`` the seeds are searched on that grid whatever the display
    grid, so the exponent is also fitted on the grids at or above it alone (when there are two).
    """
    from graspcore.analysis import SEED_GRID_MIN

    per: dict[str, Any] = {}
    for smp in samples:
        recs = [median_of(analysis_record, repeats, smp.contour, g) for g in grids]
        big = [i for i, g in enumerate(grids) if g >= SEED_GRID_MIN]
        per[smp.name] = {
            "grids": list(grids),
            "ms": [r["wall"] for r in recs],
            "cpu_ms": [r["cpu"] for r in recs],
            "stages_ms": {st: [_stage(r, st) for r in recs] for st in _STAGES},
            "exponent": _exponents(grids, recs),
            "exponent_seed_grid": _exponents([grids[i] for i in big], [recs[i] for i in big])
            if len(big) >= 2
            else None,
        }
    first = next(iter(per.values()))
    return {
        "per_sample": per,
        "exponent_median": float(statistics.median(p["exponent"]["wall"] for p in per.values())),
        "exponent_seed_grid_median": float(statistics.median(p["exponent_seed_grid"]["wall"] for p in per.values()))
        if all(p["exponent_seed_grid"] for p in per.values())
        else None,
        "grids": first["grids"],
    }


def bench_control_scaling(counts: Sequence[int], repeats: int, grid: int = 256) -> dict[str, Any]:
    """Section 4b: total time at ``grid`` against the control-point count (the bean, refitted)."""
    pts = bean_points()
    recs: list[Record] = []
    fits: list[float] = []
    seeds: list[int] = []
    for n in counts:
        contour = fit_points(pts, n_control=n).contour
        recs.append(median_of(analysis_record, repeats, contour, grid))
        fits.append(contour.size)
        seeds.append(len(analyze(contour, grid=grid).minima()))
    return {
        "grid": grid,
        "controls": list(counts),
        "ms": [r["wall"] for r in recs],
        "cpu_ms": [r["cpu"] for r in recs],
        "stages_ms": {st: [_stage(r, st) for r in recs] for st in _STAGES},
        "minima": seeds,
        "exponent": _exponents(counts, recs),
    }


# --------------------------------------------------------------------------- 5. memory
def _reset_peak_rss() -> bool:
    """Reset the kernel's peak-RSS mark of this process to its current RSS (Linux >= 4.0)."""
    try:
        Path("/proc/self/clear_refs").write_text("5", encoding="ascii")
    except OSError:
        return False
    return True


def _maxrss_mib() -> float:
    """``ru_maxrss`` in MiB (KiB on Linux, bytes on macOS)."""
    scale = 1.0 / 2**20 if sys.platform == "darwin" else 1.0 / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def _current_rss_mib() -> float:
    """Resident set size now, in MiB (``/proc/self/statm``), or NaN where unavailable."""
    try:
        pages = int(Path("/proc/self/statm").read_text(encoding="ascii").split()[1])
    except (OSError, ValueError, IndexError):
        return math.nan
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def memory_record(contour: Contour, grid: int = MEMORY_GRID) -> dict[str, Any]:
    """Memory of one ``analyze(grid=...)``.

    First a plain run for the resident-set peak: the kernel's peak mark is reset to the
    current RSS (``/proc/self/clear_refs``), so ``ru_maxrss`` afterwards minus the RSS before
    is this run's own peak; where the reset is impossible only the growth of the process's
    high-water mark is reported (a lower bound). Then a run under ``tracemalloc`` for the
    peak of traced allocations (numpy registers its buffers, so arrays are counted).

    Returns
    -------
    dict with ``peak_mb`` (tracemalloc, MiB above the start of the run), ``rss_delta_mb``,
    ``rss_method`` and the wall milliseconds of both runs.
    """
    analyze(fresh(contour), grid=16)  # warm imports and code paths on a tiny grid
    c = fresh(contour)
    reset = _reset_peak_rss()
    before = _current_rss_mib() if reset else _maxrss_mib()
    wall_plain, _, _ = _timed(lambda: analyze(c, grid=grid))
    rss_delta = _maxrss_mib() - before
    c = fresh(contour)
    tracemalloc.start()
    try:
        base, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        wall_traced, _, _ = _timed(lambda: analyze(c, grid=grid))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return {
        "peak_mb": (peak - base) / 2**20,
        "rss_delta_mb": rss_delta,
        "rss_method": "peak RSS reset (clear_refs)" if reset else "ru_maxrss growth (lower bound)",
        "wall_ms": wall_plain,
        "wall_traced_ms": wall_traced,
    }


def _memory_worker() -> None:
    """Entry of the isolated memory run: a JSON job on stdin, the :func:`memory_record` on stdout."""
    job = json.loads(sys.stdin.read())
    contour = Contour.from_control_points(job["control_points"], job["degree"])
    print(json.dumps(memory_record(contour, int(job["grid"]))))


def measure_memory(contour: Contour, grid: int = MEMORY_GRID, isolate: bool = True) -> dict[str, Any]:
    """:func:`memory_record` in a fresh interpreter, else (or if that fails) in this process.

    A fresh interpreter matters for the resident set: memory freed by earlier runs stays in
    this process's heap and would be reused without raising its RSS.
    """
    if isolate:
        job = {"control_points": np.asarray(contour.control_points).tolist(), "degree": contour.degree, "grid": grid}
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), *filter(None, [env.get("PYTHONPATH")])])
        try:
            proc = subprocess.run(
                [sys.executable, "-c", "from benchmarks.bench import _memory_worker; _memory_worker()"],
                input=json.dumps(job),
                capture_output=True,
                text=True,
                env=env,
                timeout=600,
                check=True,
            )
            return {**json.loads(proc.stdout.strip().splitlines()[-1]), "isolated": True}
        except (OSError, subprocess.SubprocessError, ValueError, IndexError) as exc:
            fallback = f"fresh interpreter failed ({type(exc).__name__}); in-process"
    else:
        fallback = "in-process"
    return {**memory_record(contour, grid), "isolated": False, "note": fallback}


def bench_memory(samples: Sequence[BenchSample], grid: int = MEMORY_GRID, isolate: bool = True) -> dict[str, Any]:
    """Section 5: memory per sample (each in a fresh interpreter) and the median peak."""
    per = {smp.name: measure_memory(smp.contour, grid, isolate) for smp in samples}
    return {
        "grid": grid,
        "per_sample": per,
        "peak_mb_median": float(statistics.median(p["peak_mb"] for p in per.values())),
        "rss_delta_mb_median": float(statistics.median(p["rss_delta_mb"] for p in per.values())),
    }


# --------------------------------------------------------------------------- 6. baseline
def seed_position_error(contour: Contour, typ: str, u: FloatArray, h: float = 1e-7) -> float:
    """A posteriori error (metres) of a refined seed: the size of one more Newton step.

    The seed solves a 2 × 2 system in ``(u1, u2)`` (type 1: sin β1 = sin β2 = 0; type 2: the
    ridge and the critical field); ``δ = J⁻¹ F`` with a central-difference ``J`` estimates
    how far the exact root is, mapped to finger displacements ``|r(u_i + δ_i) - r(u_i)|``.
    """
    system = SEED_SYSTEMS[typ]
    u1, u2 = float(u[0]), float(u[1])
    a = np.array([u1, u1 + h, u1 - h, u1, u1])
    b = np.array([u2, u2, u2, u2 + h, u2 - h])
    f1, f2 = system(fields_at(contour, a, b))
    jac = np.array([[f1[1] - f1[2], f1[3] - f1[4]], [f2[1] - f2[2], f2[3] - f2[4]]]) / (2 * h)
    try:
        delta = np.linalg.solve(jac, -np.array([f1[0], f2[0]]))
    except np.linalg.LinAlgError:
        return math.inf
    pts = contour.point(np.array([u1, u2, u1 + delta[0], u2 + delta[1]]))
    return float(max(np.hypot(*(pts[2] - pts[0])), np.hypot(*(pts[3] - pts[1]))))


def match_minima(ours: FloatArray, theirs: FloatArray, radius: float) -> dict[str, Any]:
    """Match finger-point pairs as unordered pairs, each of ours to its nearest of theirs.

    Parameters
    ----------
    ours, theirs : (m, 2, 2) and (k, 2, 2) finger points of minima (metres).
    radius : farther than this counts as not found.

    Returns
    -------
    dict with ``errors`` (per minimum of ours, metres; inf if none of theirs), ``found``,
    ``missed`` and ``extra`` (theirs matched by none of ours within ``radius``).
    """
    ours = np.asarray(ours, dtype=np.float64).reshape(-1, 2, 2)
    theirs = np.asarray(theirs, dtype=np.float64).reshape(-1, 2, 2)
    if ours.shape[0] == 0 or theirs.shape[0] == 0:
        return {"errors": [math.inf] * ours.shape[0], "found": 0, "missed": ours.shape[0], "extra": theirs.shape[0]}
    same = np.max(np.linalg.norm(theirs[None, :, :, :] - ours[:, None, :, :], axis=-1), axis=-1)
    swap = np.max(np.linalg.norm(theirs[None, :, ::-1, :] - ours[:, None, :, :], axis=-1), axis=-1)
    dist = np.minimum(same, swap)  # (m, k)
    errors = dist.min(axis=1)
    near = dist <= radius
    return {
        "errors": [float(e) for e in errors],
        "found": int(np.count_nonzero(errors <= radius)),
        "missed": int(np.count_nonzero(errors > radius)),
        "extra": int(np.count_nonzero(~near.any(axis=0))),
    }


def _finite_max(values: Sequence[float]) -> float:
    return float(max(values)) if len(values) else math.nan


def baseline_record(mod: ModuleType, contour: Contour, xatol: float, grid: int = BASELINE_GRID) -> Record:
    """One timed baseline run (wall and CPU milliseconds)."""
    wall, cpu, _ = _timed(lambda: mod.run_baseline(contour.control_points, contour.degree, grid, xatol))
    return {"wall": wall, "cpu": cpu}


def _baseline_accuracy(
    mod: ModuleType, contour: Contour, ours_pts: FloatArray, xatol: float, grid: int
) -> dict[str, Any]:
    wall, cpu, res = _timed(lambda: mod.run_baseline(contour.control_points, contour.degree, grid, xatol))
    match = match_minima(ours_pts, res.points, MATCH_RADIUS * contour.size)
    found = [e for e in match["errors"] if e <= MATCH_RADIUS * contour.size]
    err = _finite_max(found) if match["missed"] == 0 else math.inf
    return {
        "xatol": xatol,
        "max_error_m": err,
        "max_error_rel": err / contour.size,
        "found": match["found"],
        "missed": match["missed"],
        "extra": match["extra"],
        "starts": res.minima.starts,
        "nfev": res.minima.nfev,
        "unconverged": res.minima.unconverged,
        "wall_once_ms": wall,
        "cpu_once_ms": cpu,
    }


def paired_record(mod: ModuleType, contour: Contour, xatols: Sequence[float], grid: int = BASELINE_GRID) -> Record:
    """Ours and the baseline timed back to back, so that both see the same machine load.

    Returns
    -------
    ``ours_wall``/``ours_cpu`` (one :func:`analyze`) and ``base{i}_wall``/``base{i}_cpu``
    for each tolerance ``xatols[i]``, in milliseconds.
    """
    rec = {f"ours_{k}": v for k, v in analysis_record(contour, grid).items() if k in ("wall", "cpu")}
    for i, x in enumerate(xatols):
        rec.update({f"base{i}_{k}": v for k, v in baseline_record(mod, contour, x, grid).items()})
    return rec


def bench_baseline(
    samples: Sequence[BenchSample],
    tolerances: Sequence[float],
    repeats: int,
    grid: int = BASELINE_GRID,
) -> dict[str, Any]:
    """Section 6: the baseline against ``analyze(grid=256)`` at equal accuracy.

    For each sample the baseline's Nelder–Mead tolerance is tightened along ``tolerances``
    until its minima are within ``TARGET_ACCURACY × size`` of our seeds of kind "min" (all
    found); if it never gets there the setting with the smallest error is timed and flagged,
    the loosest (cheapest) among equal errors, e.g. when it misses a seed at every tolerance,
    so that the ratio is then a lower bound. The chosen
    and the tightest settings are then timed alternately with :func:`analyze`
    (:func:`paired_record`), and the ratios are of those medians.

    Parameters
    ----------
    samples : the contours.
    tolerances : xatol ladder, loosest first.
    repeats : timed runs of each side.
    grid : grid of both sides (256 in the report).
    """
    mod = baseline_mod
    per: dict[str, Any] = {}
    for smp in samples:
        c = smp.contour
        ours = analyze(fresh(c), grid=grid)
        mins = ours.minima()
        ours_pts = np.array([sd.grasp.points for sd in mins], dtype=np.float64).reshape(-1, 2, 2)
        ours_err = _finite_max(
            [seed_position_error(c, sd.type, np.asarray(sd.grasp.u, dtype=np.float64)) for sd in mins]
        )
        ladder = [_baseline_accuracy(mod, c, ours_pts, x, grid) for x in tolerances]
        target = TARGET_ACCURACY * c.size
        good = [row for row in ladder if row["max_error_m"] <= target]
        reached = bool(good)
        chosen = good[0] if good else min(ladder, key=lambda row: (row["max_error_m"], -row["xatol"]))
        tightest = ladder[-1]
        xatols = [chosen["xatol"]] if tightest is chosen else [chosen["xatol"], tightest["xatol"]]
        paired = median_of(paired_record, repeats, mod, c, xatols, grid)
        mine = {"wall": paired["ours_wall"], "cpu": paired["ours_cpu"]}
        base = {"wall": paired["base0_wall"], "cpu": paired["base0_cpu"]}
        last = len(xatols) - 1
        base_tight = {"wall": paired[f"base{last}_wall"], "cpu": paired[f"base{last}_cpu"]}
        per[smp.name] = {
            "ours_minima": len(mins),
            "ours_error_m": ours_err,
            "ours_error_rel": ours_err / c.size,
            "ours_ms": mine["wall"],
            "ours_cpu_ms": mine["cpu"],
            "target_m": target,
            "target_reached": reached,
            "chosen_xatol": chosen["xatol"],
            "baseline_error_m": chosen["max_error_m"],
            "baseline_error_rel": chosen["max_error_rel"],
            "baseline_extra_minima": chosen["extra"],
            "baseline_ms": base["wall"],
            "baseline_cpu_ms": base["cpu"],
            "ratio": base["wall"] / mine["wall"],
            "ratio_cpu": base["cpu"] / mine["cpu"] if mine["cpu"] > 0 else math.nan,
            "tightest_xatol": tightest["xatol"],
            "tightest_error_rel": tightest["max_error_rel"],
            "tightest_ms": base_tight["wall"],
            "ratio_tightest": base_tight["wall"] / mine["wall"],
            "ladder": ladder,
        }
    ratios = [p["ratio"] for p in per.values()]
    return {
        "status": "ok",
        "grid": grid,
        "target_rel": TARGET_ACCURACY,
        "per_sample": per,
        "ratio_median": float(statistics.median(ratios)),
        "ratio_cpu_median": float(statistics.median(p["ratio_cpu"] for p in per.values())),
        "ratio_tightest_median": float(statistics.median(p["ratio_tightest"] for p in per.values())),
    }


# --------------------------------------------------------------------------- 7. profile
def profile_analysis(contour: Contour, grid: int = 256, top: int = PROFILE_TOP, runs: int = 1) -> list[dict[str, Any]]:
    """The ``top`` functions by own CPU time (cProfile ``tottime``) in ``analyze(grid=...)``.

    Parameters
    ----------
    contour : the contour (a fresh copy per run).
    grid : C-space grid.
    top : rows to keep.
    runs : profiled runs; times are reported per run.

    Returns
    -------
    list of ``{"function", "calls", "tottime_ms", "cumtime_ms"}``, per run, largest first.
    """
    analyze(fresh(contour), grid=grid)  # not profiled: first-call costs (imports, JIT cache) stay out
    prof = cProfile.Profile(time.process_time_ns, 1e-9)  # CPU time in ns: robust to other processes
    for _ in range(max(1, runs)):
        c = fresh(contour)
        prof.enable()
        analyze(c, grid=grid)
        prof.disable()
    # raw entries: get_stats_profile() would round every time to 1 ms
    raw: dict[tuple[str, int, str], tuple[Any, ...]] = pstats.Stats(prof).stats  # pyright: ignore[reportAttributeAccessIssue]
    rows = sorted(raw.items(), key=lambda kv: kv[1][2], reverse=True)[:top]
    k = max(1, runs)
    out = []
    for (filename, line, func), (_, ncalls, tottime, cumtime, _) in rows:
        where = f"{Path(filename).name}:{line}" if line else filename
        out.append(
            {
                "function": f"{func} ({where})",
                "calls": ncalls / k,
                "tottime_ms": tottime * 1e3 / k,
                "cumtime_ms": cumtime * 1e3 / k,
            }
        )
    return out


# --------------------------------------------------------------------------- report
def _fmt(x: object, digits: int = 1) -> str:
    if isinstance(x, float):
        if not math.isfinite(x):
            return "inf" if x > 0 else ("-inf" if x < 0 else "nan")
        return f"{x:.{digits}f}"
    return str(x)


def _sci(x: float) -> str:
    return f"{x:.1e}" if math.isfinite(x) else "inf"


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """Plain text table, columns right-aligned except the first."""
    cells = [[str(h) for h in headers]] + [[_fmt(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = []
    for k, row in enumerate(cells):
        parts = [row[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(row[1:], widths[1:], strict=True)]
        lines.append("  ".join(parts).rstrip())
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def render_report(result: dict[str, Any]) -> str:
    """The human-readable report of a :func:`run` result."""
    out: list[str] = []
    meta = result["meta"]
    out.append(
        f"graspcore bench ({'quick' if meta['quick'] else 'full'}, medians of {meta['repeats']}; "
        f"wall = perf_counter, cpu = process_time; {meta['cpus']} CPUs, "
        f"load {meta['load_start']} -> {meta['load_end']})"
    )
    first = meta["first_call_ms"]
    out.append(
        f"  first analyze of the process (imports, numba compile or cache load; not in the medians): "
        f"{first['wall']:.0f} ms wall, {first['cpu']:.0f} ms cpu"
    )
    for smp in result["samples"]:
        note = f" - {smp['note']}" if smp["note"] else ""
        out.append(f"  sample {smp['name']}: {smp['source']} ({smp['n_control']} control points){note}")

    ana = result["analysis"]
    out.append("\n1. analyze(contour, grid=g), ms")
    rows = []
    for name, by_grid in ana["per_sample"].items():
        for g, r in by_grid.items():
            rows.append([name, g, r["wall"], r["cpu"], *(_stage(r, s) for s in _STAGES[:-1])])
    for g, r in ana["median_over_samples"].items():
        rows.append(["median", g, r["wall"], r["cpu"], *(_stage(r, s) for s in _STAGES[:-1])])
    out.append(format_table(["sample", "grid", "wall", "cpu", "grid", "curves", "seeds", "jaw"], rows))

    upd = result["update"]
    out.append(f"\n2. update step = analyze + heat-map JPEG (q={render.JPEG_QUALITY}), ms")
    rows = []
    for name, by_grid in upd["per_sample"].items():
        for g, r in by_grid.items():
            rows.append([name, g, r["wall"], r["cpu"], r["analysis_wall"], r["encode_wall"], r["jpeg_kb"]])
    for g, r in upd["median_over_samples"].items():
        rows.append(["median", g, r["wall"], r["cpu"], r["analysis_wall"], r["encode_wall"], r["jpeg_kb"]])
    out.append(format_table(["sample", "grid", "wall", "cpu", "analyze", "encode", "KiB"], rows))

    out.append("\n3. per 640x480 frame")
    for key in ("capture", "tracking"):
        r = result[key]
        if r["status"] == "ok":
            out.append(f"  {key}: {r['wall']:.1f} ms wall, {r['cpu']:.1f} ms cpu ({r['entry']})")
        else:
            out.append(f"  {key}: n/a - {r['reason']}")

    sc = result["scaling"]
    out.append("\n4. scaling (total wall ms)")
    gs = sc["grid"]
    from graspcore.analysis import SEED_GRID_MIN

    rows = [
        [name, *p["ms"], p["exponent"]["wall"], p["exponent_seed_grid"]["wall"] if p["exponent_seed_grid"] else "-"]
        for name, p in gs["per_sample"].items()
    ]
    out.append(format_table(["grid", *map(str, gs["grids"]), "exp", f"exp>={SEED_GRID_MIN}"], rows))
    for name, p in gs["per_sample"].items():
        if p["exponent_seed_grid"]:
            txt = ", ".join(f"{st} {p['exponent_seed_grid'][st]:.2f}" for st in _STAGES[:-1])
            out.append(f"  stage exponents (grid >= {SEED_GRID_MIN}), {name}: {txt}")
    cs = sc["controls"]
    out.append(
        format_table(
            ["control points", *map(str, cs["controls"]), "exp"],
            [[f"grid {cs['grid']}", *cs["ms"], cs["exponent"]["wall"]], ["minima", *cs["minima"], ""]],
        )
    )

    mem = result["memory"]
    out.append(f"\n5. memory, analyze(grid={mem['grid']})")
    for name, r in mem["per_sample"].items():
        out.append(
            f"  {name}: tracemalloc peak {r['peak_mb']:.1f} MiB, RSS peak +{r['rss_delta_mb']:.1f} MiB "
            f"({'fresh interpreter' if r['isolated'] else r['note']}, {r['rss_method']}; "
            f"{r['wall_ms']:.0f} ms plain, {r['wall_traced_ms']:.0f} ms traced)"
        )

    bl = result["baseline"]
    out.append(f"\n6. baseline (benchmarks/baseline.py) vs analyze, grid {bl.get('grid', BASELINE_GRID)}")
    if bl["status"] != "ok":
        out.append(f"  skipped: {bl['reason']}")
    else:
        rows = []
        for name, p in bl["per_sample"].items():
            rows.append(
                [
                    name,
                    p["ours_minima"],
                    _sci(p["ours_error_rel"]),
                    _sci(p["baseline_error_rel"]) + ("" if p["target_reached"] else " (!)"),
                    _sci(p["chosen_xatol"]),
                    p["baseline_extra_minima"],
                    p["ours_ms"],
                    p["baseline_ms"],
                    f"{p['ratio']:.2f}",
                    f"{p['ratio_cpu']:.2f}",
                ]
            )
        out.append(
            format_table(
                [
                    "sample",
                    "minima",
                    "our err/size",
                    "base err/size",
                    "xatol",
                    "extra",
                    "ours ms",
                    "base ms",
                    "ratio",
                    "cpu ratio",
                ],
                rows,
            )
        )
        tight = _sci(next(iter(bl["per_sample"].values()))["tightest_xatol"])
        out.append(
            f"  ratio = baseline wall / our wall at equal accuracy (target {TARGET_ACCURACY:g} x size; "
            f"'(!)' = not reached): median {bl['ratio_median']:.2f} (cpu {bl['ratio_cpu_median']:.2f}); "
            f"at the tightest xatol {tight}: {bl['ratio_tightest_median']:.2f}"
        )
        out.append(
            "  our err: one more Newton step at each seed; base err: distance to our seeds; "
            "extra: baseline minima we do not have"
        )
        for name, p in bl["per_sample"].items():
            steps = "; ".join(
                f"{_sci(r['xatol'])}: {_sci(r['max_error_rel'])} "
                f"({r['wall_once_ms']:.0f} ms, {r['nfev']} fev, {r['extra']} extra)"
                for r in p["ladder"]
            )
            out.append(f"  ladder {name}: {steps}")

    pr = result["profile"]
    out.append(
        f"\n7. profile of analyze(grid={pr['grid']}) on {pr['sample']}, cProfile over {pr['runs']} runs: "
        f"top {len(pr['top'])} by own CPU time (process_time, ms per run)"
    )
    rows = [[r["function"], f"{r['calls']:g}", r["tottime_ms"], r["cumtime_ms"]] for r in pr["top"]]
    out.append(format_table(["function", "calls", "tottime", "cumtime"], rows))

    h = result
    out.append(
        "\nsummary (wall; cpu in brackets): analysis_ms "
        + ", ".join(f"{k}: {v:.1f} [{h['analysis_cpu_ms'][k]:.1f}]" for k, v in h["analysis_ms"].items())
        + " | update_ms "
        + ", ".join(f"{k}: {v:.1f} [{h['update_cpu_ms'][k]:.1f}]" for k, v in h["update_ms"].items())
        + f" | baseline_ratio {_fmt(h['baseline_ratio'], 2)} [{_fmt(h['baseline_ratio_cpu'], 2)}]"
        + f" | peak_mb_1024 {_fmt(h['peak_mb_1024'], 1)} | {meta['elapsed_s']:.1f} s"
    )
    return "\n".join(out)


def _jsonable(x: object) -> object:
    """JSON-safe copy: numpy scalars to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _load() -> str:
    try:
        return "/".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - platform dependent
        return "?"


def pick_representative(samples: Sequence[BenchSample]) -> BenchSample:
    """The sample used where one is enough: the one with the most seeds of kind "min"."""
    return max(samples, key=lambda s: (len(analyze(fresh(s.contour), grid=128).minima()), s.contour.n_control))


def run(
    config: BenchConfig,
    progress: Callable[[str], None] | None = None,
    samples: Sequence[BenchSample] | None = None,
) -> dict[str, Any]:
    """Run every section and return the result (headline keys first, then the details).

    Parameters
    ----------
    config : what to run.
    progress : called with a short message before each section (e.g. ``print`` to stderr).
    samples : the contours (default :func:`load_samples`).
    """
    start = time.perf_counter()

    def say(msg: str) -> None:
        if progress is not None:
            progress(f"{time.perf_counter() - start:6.1f} s  {msg}")

    load_start = _load()
    samples = list(samples) if samples is not None else load_samples()
    say("warm-up")
    first_wall, first_cpu, _ = _timed(lambda: analyze(fresh(samples[0].contour), grid=64))
    for smp in samples:  # every sample once, so that no median holds a first call
        analyze(fresh(smp.contour), grid=64)
    rep = pick_representative(samples)
    say(f"memory (grid {config.memory_grid})")
    memory = bench_memory(samples if config.memory_all_samples else [rep], config.memory_grid, config.memory_isolated)
    say("analysis")
    analysis = bench_analysis(samples, config.analysis_grids, config.repeats)
    say("update step")
    update = bench_update(samples, config.update_grids, config.repeats)
    say("capture / tracking")
    capture = bench_capture(config.repeats)
    tracking = bench_tracking(config.repeats)
    say("scaling")
    grid_scaling = bench_grid_scaling(
        samples if config.scaling_all_samples else [rep], config.scaling_grids, config.repeats
    )
    control_scaling = bench_control_scaling(config.scaling_controls, config.repeats)
    say("baseline")
    baseline = bench_baseline(samples, config.baseline_xatol, config.repeats, config.baseline_grid)
    say("profile")
    profile = {
        "sample": rep.name,
        "grid": config.profile_grid,
        "runs": config.repeats,
        "top": profile_analysis(rep.contour, config.profile_grid, runs=config.repeats),
    }
    say("done")
    over = analysis["median_over_samples"]
    result: dict[str, Any] = {
        "analysis_ms": {str(g): over[str(g)]["wall"] for g in config.analysis_grids},
        "update_ms": {str(g): r["wall"] for g, r in update["median_over_samples"].items()},
        "baseline_ratio": baseline.get("ratio_median", math.nan),
        "peak_mb_1024": memory["peak_mb_median"],
        "baseline_ratio_cpu": baseline.get("ratio_cpu_median", math.nan),
        "rss_peak_mb_1024": memory["rss_delta_mb_median"],
        "analysis_cpu_ms": {str(g): over[str(g)]["cpu"] for g in config.analysis_grids},
        "update_cpu_ms": {str(g): r["cpu"] for g, r in update["median_over_samples"].items()},
        "scaling_exponent_grid": grid_scaling["exponent_median"],
        "scaling_exponent_seed_grid": grid_scaling["exponent_seed_grid_median"],
        "scaling_exponent_controls": control_scaling["exponent"]["wall"],
        "samples": [
            {
                "name": s.name,
                "source": s.source,
                "note": s.note,
                "n_control": s.contour.n_control,
                "size_m": s.contour.size,
            }
            for s in samples
        ],
        "analysis": analysis,
        "update": update,
        "capture": capture,
        "tracking": tracking,
        "scaling": {"grid": grid_scaling, "controls": control_scaling},
        "memory": memory,
        "baseline": baseline,
        "profile": profile,
    }
    result["meta"] = {
        "quick": config.quick,
        "repeats": config.repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "cpus": os.cpu_count(),
        "load_start": load_start,
        "load_end": _load(),
        "first_call_ms": {"wall": first_wall, "cpu": first_cpu},
        "elapsed_s": time.perf_counter() - start,
        "timers": "wall = time.perf_counter, cpu = time.process_time (this process, all threads)",
    }
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """Command line entry: run, print the table, optionally write the JSON."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.bench", description="Benchmarks of graspcore (see the module docstring)."
    )
    parser.add_argument("--quick", action="store_true", help="reduced set (3 repeats, fewer grids), under 40 s")
    parser.add_argument("--json", metavar="OUT", help="write the results as JSON to OUT")
    parser.add_argument("--repeats", type=int, metavar="N", help="runs per measurement (default 7, quick 3)")
    args = parser.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        parser.error("--repeats must be at least 1")
    config = BenchConfig.make(args.quick, args.repeats)
    result = run(config, progress=lambda msg: print(f"[bench] {msg}", file=sys.stderr, flush=True))
    print(render_report(result))
    if args.json:
        Path(args.json).write_text(json.dumps(_jsonable(result), indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
