"""The captured horse: which outline the capture chooses, and its analysis against a naive grid.

``python -m benchmarks.horse [--repeat 7]`` captures ``samples/capture/horse.png`` (the
scikit-image horse silhouette, 400 × 328 px, at 0.2 mm/px), prints the description lengths of
the path (lines and arcs) and of the B-spline, the chosen outline's piece count, and times
``analyze`` on it against ``benchmarks.baseline.friction_grid`` at 256 (S, α1, α2 by numpy
broadcasting, what a user would write first), best and median of ``--repeat`` runs each (default 7),
in one process. ``--cpu`` times in process CPU time instead of wall time (a loaded machine).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cv2

from benchmarks.baseline import Curve, friction_grid
from graspcore.analysis import analyze, seed_nodes
from graspcore.capture import capture

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "capture" / "horse.png"
SCALE = 2e-4  # metres per pixel
_clock = time.perf_counter  # time.process_time with --cpu


def _times(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Best and median time (s, wall or with --cpu CPU) of ``repeat`` calls (the machine may be shared)."""
    ts = []
    for _ in range(repeat):
        t0 = _clock()
        fn()
        ts.append(_clock() - t0)
    return min(ts), statistics.median(ts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="the captured horse: outline choice and analysis time")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--cpu", action="store_true", help="process CPU time, not wall time (a loaded machine)")
    args = ap.parse_args(argv)
    if args.cpu:
        global _clock
        _clock = time.process_time
    image = cv2.imread(str(SAMPLE))
    if image is None:
        raise SystemExit(f"cannot read {SAMPLE}")
    t0 = time.perf_counter()
    cap = capture(image, scale=SCALE)
    fit = cap.outline_fit()
    scores = cap.outline_scores()
    exact = fit if scores["path"] < scores["bspline"] else None  # what lines_and_arcs() returns
    t_capture = time.perf_counter() - t0
    contour = exact.path.to_contour() if exact is not None else cap.contour
    chosen = exact.describe() if exact is not None else f"B-spline of {cap.n_control} control points"
    print(f"capture {t_capture:.2f} s: {cap.points.shape[0]} refined points")
    print(f"  path    {fit.describe()}: rms {fit.rms / SCALE:.3f} px, description length {scores['path']:.0f}")
    spline = f"{cap.n_control} control points: rms {cap.rms_px:.3f} px"
    print(f"  bspline {spline}, description length {scores['bspline']:.0f}")
    print(f"  chosen: {chosen} ({contour.n_pieces} pieces), seed grid {seed_nodes(contour).size} nodes")
    an = analyze(contour)
    t_analysis, m_analysis = _times(lambda: analyze(contour), args.repeat)
    if contour.control_points is None:
        print("the chosen outline is a path: the baseline needs a B-spline")
        return 0
    curve = Curve.from_control_points(contour.control_points)
    t_base, m_base = _times(lambda: friction_grid(curve, 256), args.repeat)
    print(f"analyze: {len(an.seeds)} seeds, best {t_analysis:.3f} s, median {m_analysis:.3f} s")
    print(f"naive numpy S grid at 256: best {t_base:.4f} s, median {m_base:.4f} s")
    print(f"ratio: best/best {t_analysis / t_base:.1f}x, median/median {m_analysis / m_base:.1f}x (target <= 30x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
