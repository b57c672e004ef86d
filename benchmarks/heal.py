"""Tessellation healing (graspcore.heal): ``python -m benchmarks.heal [--analyze]``.

1. ``heal_path`` alone on tessellations that heal (the catalogue's 360-line circle, 2000-line
   ellipse) and on noise that mostly does not (2000 lines, 30 µm radial noise: every position
   is tried and refused);
2. with ``--analyze``: ``analyze`` (grid 256) of ``samples/cad/circle_360_lines.dxf`` read as
   drawn (``heal=0``) and healed, beside ``circle.dxf`` (the seeds counted too).

The best of ``--repeat`` runs is printed with the load average: the machine may be shared.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from pathlib import Path as FsPath

import numpy as np

from graspcore.analysis import analyze
from graspcore.dxf import parse_dxf_path
from graspcore.formats import load_contour
from graspcore.heal import heal_path
from graspcore.path import Path

CAD = FsPath(__file__).resolve().parents[1] / "samples" / "cad"


def _best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _cases() -> dict[str, Path]:
    k = 2000
    t = np.arange(k) * 2 * math.pi / k
    rr = 0.01 + np.random.default_rng(7).uniform(-30e-6, 30e-6, k)
    return {
        "circle_360_lines.dxf": parse_dxf_path((CAD / "circle_360_lines.dxf").read_text()),
        "ellipse, 2000 lines": Path.polygon(np.column_stack([0.02 * np.cos(t), 0.01 * np.sin(t)])),
        "noise 30 um, 2000 lines": Path.polygon(np.column_stack([rr * np.cos(t), rr * np.sin(t)])),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the best is printed (default 3)")
    ap.add_argument("--analyze", action="store_true", help="also time the analysis drawn vs healed (slow: ~20 s)")
    args = ap.parse_args(argv)
    a, b, c = os.getloadavg()
    print(f"load {a:.1f}/{b:.1f}/{c:.1f} on {os.cpu_count()} cores")
    for name, path in _cases().items():
        seconds = _best(lambda p=path: heal_path(p), args.repeat)
        print(f"heal_path {name:>24}: {seconds * 1e3:8.1f} ms  {heal_path(path)[1].describe()}")
    if args.analyze:
        for label, file, heal in (
            ("as drawn", "circle_360_lines.dxf", 0.0),
            ("healed", "circle_360_lines.dxf", 1e-6),
            ("CIRCLE", "circle.dxf", 1e-6),
        ):
            contour = load_contour(CAD / file, heal=heal)
            t0 = time.perf_counter()
            result = analyze(contour, grid=256)
            seconds = time.perf_counter() - t0
            print(f"analyze {file} {label:>8}: {seconds:6.2f} s, {contour.n_pieces} pieces, {len(result.seeds)} seeds")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
