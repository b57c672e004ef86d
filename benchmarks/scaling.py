"""Scaling of the analysis of piecewise contours with the number of straight edges.

``python -m benchmarks.scaling [--edges 200 400 800 1600 3200] [--grid 256] [--repeat 3]
[--search-only]`` analyses outlines of straight edges read as drawn (a CAD polyline: every
edge a piece, every vertex a corner), at each edge count:

- ``gear``: a gear of 12 square teeth whose tips and roots are circular arcs polygonised into
  short chords (convex corners at the tips, concave at the roots, radial flanks; opposite
  teeth give families of parallel chords);
- ``star``: a random star polygon, the radius a random smooth function of the angle (four
  harmonics, seeded) polygonised at evenly spaced angles (a blob drawn as a polyline).

Reported per shape and size: the pieces and seeds, the median time of the exact pair search
(:func:`graspcore.families.exact_type1`), of the whole analysis (``analyze`` at the grid,
kernels warm) with its stages, the analysis time's ratio to the naive numpy S grid at the same
grid (:func:`benchmarks.baseline.friction_grid` of a 12-point B-spline: the all-pairs
broadcast, measured in the same run), and each size's time over the previous size's. The
targets of issue 22: 1,600 edges within 15x the naive grid, 3,200 edges at most 2.6x the 1,600.
``--search-only`` times the pair search alone (the large sizes' curve grids need gigabytes).
Run it on one core (``taskset -c 0 python -m benchmarks.scaling``) for stable figures; on a
shared, loaded machine ``--cpu`` times everything (the naive grid too) in process CPU time,
which other processes do not inflate (the stages, from ``analyze``'s timings, stay wall time).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.baseline import Curve, friction_grid
from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.families import exact_type1, path_of
from graspcore.path import Path

TEETH = 12
_clock = time.perf_counter  # time.process_time with --cpu


def gear(edges: int) -> Contour:
    """A gear of 12 square teeth with about ``edges`` straight edges (a multiple of 24).

    Each tooth is a tip arc (radius 1, half the pitch) and a root arc (radius 0.75) joined by
    radial flanks; each arc is polygonised into ``edges / 24 - 1`` chords. 5 cm across.
    """
    k = max(1, edges // (2 * TEETH) - 1)  # chords per tip and per root
    pitch = 2 * np.pi / TEETH
    verts = []
    for t in range(TEETH):
        a0 = t * pitch
        tip = a0 + np.linspace(0.0, pitch / 2, k + 1)
        root = a0 + pitch / 2 + np.linspace(0.0, pitch / 2, k + 1)
        verts.extend(np.column_stack([np.cos(tip), np.sin(tip)]))
        verts.extend(0.75 * np.column_stack([np.cos(root), np.sin(root)]))
    return Path.polygon(0.025 * np.array(verts)).to_contour()


def star(edges: int, seed: int = 0) -> Contour:
    """A random star polygon of ``edges`` edges: radius 1 + Σ a_k cos(kθ + φ_k), k = 2..5,
    a_k uniform in [0, 0.12], φ_k uniform (seeded), at evenly spaced θ. 5 cm across."""
    rng = np.random.default_rng(seed)
    ang = np.linspace(0.0, 2 * np.pi, edges, endpoint=False)
    r = np.ones(edges)
    for k in range(2, 6):
        r += rng.uniform(0.0, 0.12) * np.cos(k * ang + rng.uniform(0.0, 2 * np.pi))
    return Path.polygon(0.025 * np.column_stack([r * np.cos(ang), r * np.sin(ang)])).to_contour()


SHAPES = {"gear": gear, "star": star}


def _median_time(fn, repeat: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        t0 = _clock()
        fn()
        times.append(_clock() - t0)
    return statistics.median(times)


def naive_grid_ms(grid: int, repeat: int) -> float:
    """Median time of the naive numpy S grid (all pairs broadcast) of a 12-point B-spline."""
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    curve = Curve.from_control_points(0.025 * np.column_stack([1.2 * np.cos(ang), 0.8 * np.sin(ang)]))
    friction_grid(curve, grid)
    return 1e3 * _median_time(lambda: friction_grid(curve, grid), repeat)


def run(
    edges: tuple[int, ...] = (200, 400, 800, 1600, 3200),
    grid: int = 256,
    repeat: int = 3,
    search_only: bool = False,
    shapes: tuple[str, ...] = tuple(SHAPES),
) -> list[dict[str, object]]:
    """One row per shape and size: ``shape, edges, pieces, seeds, families, points,
    search_ms, analysis_ms`` (NaN with ``search_only``), ``stages`` (ms by stage),
    ``naive_ms`` and ``ratio`` (analysis over the naive grid)."""
    naive = naive_grid_ms(grid, max(repeat, 3))
    analyze(gear(48), grid=64)  # warm the kernels and imports outside the timing
    rows: list[dict[str, object]] = []
    for name in shapes:
        for n in edges:
            contour = SHAPES[name](n)
            path = path_of(contour)
            fams, pts = exact_type1(path)
            search = 1e3 * _median_time(lambda path=path: exact_type1(path), repeat)
            row: dict[str, object] = {
                "shape": name,
                "edges": n,
                "pieces": contour.n_pieces,
                "families": len(fams),
                "points": len(pts),
                "search_ms": search,
                "analysis_ms": float("nan"),
                "seeds": None,
                "stages": {},
                "naive_ms": naive,
                "ratio": float("nan"),
            }
            if not search_only:
                times, an = [], None
                for _ in range(repeat):
                    fresh = SHAPES[name](n)  # no cache carried over between repeats
                    t0 = _clock()
                    an = analyze(fresh, grid=grid)
                    times.append(_clock() - t0)
                assert an is not None
                row["analysis_ms"] = 1e3 * statistics.median(times)
                row["seeds"] = len(an.seeds)
                row["stages"] = {k: v for k, v in an.timings.items() if k != "total"}
                row["ratio"] = float(row["analysis_ms"]) / naive  # type: ignore[arg-type]
            rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--edges", type=int, nargs="+", default=[200, 400, 800, 1600, 3200])
    parser.add_argument("--grid", type=int, default=256)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--shape", action="append", choices=list(SHAPES), help="only this shape (repeatable)")
    parser.add_argument("--search-only", action="store_true", help="time the exact pair search alone")
    parser.add_argument("--cpu", action="store_true", help="process CPU time, not wall time (a loaded machine)")
    args = parser.parse_args()
    if args.cpu:
        global _clock
        _clock = time.process_time
    rows = run(tuple(args.edges), args.grid, args.repeat, args.search_only, tuple(args.shape or SHAPES))
    print(f"naive numpy S grid at {args.grid}: {rows[0]['naive_ms']:.1f} ms" + (" CPU" if args.cpu else ""))
    prev: dict[str, dict[str, object]] = {}
    for r in rows:
        p = prev.get(str(r["shape"]))
        grow = ""
        if p is not None:
            key = "search_ms" if args.search_only else "analysis_ms"
            grow = f", x{float(r[key]) / float(p[key]):.2f} over {p['edges']} edges"  # type: ignore[arg-type]
        stages = ", ".join(f"{k} {float(v):.0f}" for k, v in r["stages"].items())  # type: ignore[union-attr]
        print(
            f"{r['shape']:5s} {r['edges']:5d} edges ({r['pieces']} pieces): search {float(r['search_ms']):.1f} ms "  # type: ignore[arg-type]
            f"({r['families']} families, {r['points']} points)"
            + (
                ""
                if args.search_only
                else f"; analysis {float(r['analysis_ms']):.0f} ms = {float(r['ratio']):.1f}x naive, "  # type: ignore[arg-type]
                f"{r['seeds']} seeds [{stages} ms]"
            )
            + grow,
            flush=True,
        )
        prev[str(r["shape"])] = r


if __name__ == "__main__":
    main()
