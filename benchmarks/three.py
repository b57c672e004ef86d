"""The thumb-and-pair μ* map against the two-finger analysis.

``python -m benchmarks.three [--grid 256] [--repeats 3] [--spacing 0.05]`` times, on each
sample of ``samples/`` (B-splines) and a rectangle, :func:`graspcore.three.three_map` (μ* on
every cell, compiled, exact per cell) against :func:`graspcore.analysis.analyze` at the same
grid (the two-finger analysis: S, curve sets, seeds), the best of ``repeats`` CPU times each
(``time.process_time``: both are single-threaded, and CPU time is steadier on a shared machine),
and reports the ratio (target ≤ 5×) and the shares of cells in frictionless equilibrium
(μ* = 0) and closed by no friction. The spacing is a fraction of the perimeter.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.formats import load_contour
from graspcore.path import Path as GPath
from graspcore.three import three_map

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
NAMES = ("ellipse", "fig6_blob", "kidney", "plug", "screwdriver", "star", "wedge")


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--spacing", type=float, default=0.05, help="pair spacing as a fraction of the perimeter")
    args = ap.parse_args(argv)
    contours: list[tuple[str, Contour]] = [(n, load_contour(SAMPLES / f"{n}.json")) for n in NAMES]
    contours.append(("rectangle", GPath.polygon([[0, 0], [0.06, 0], [0.06, 0.03], [0, 0.03]]).to_contour()))
    print(f"grid {args.grid}, spacing {args.spacing:g} L, best of {args.repeats}")
    print(f"{'sample':<12} {'analyze ms':>10} {'mu* map ms':>10} {'ratio':>6} {'mu*=0 %':>8} {'none %':>7}")
    ratios = []
    for name, c in contours:
        d = args.spacing * c.perimeter
        three_map(c, d, 16)  # warm caches (arc table) as analyze's first call does
        analyze(c, grid=32)
        t2 = _best(lambda c=c: analyze(c, grid=args.grid), args.repeats)
        t3 = _best(lambda c=c, d=d: three_map(c, d, args.grid), args.repeats)
        mu = three_map(c, d, args.grid).mu_star
        ratios.append(t3 / t2)
        print(f"{name:<12} {t2 * 1e3:>10.1f} {t3 * 1e3:>10.1f} {t3 / t2:>6.2f} {100 * np.mean(mu == 0):>8.3f} "
              f"{100 * np.mean(np.isinf(mu)):>7.2f}")  # fmt: skip
    print(f"ratio: median {np.median(ratios):.2f}, largest {max(ratios):.2f} (target <= 5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
