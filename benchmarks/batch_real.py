"""Batch throughput on real outlines with disc fingers: ``python -m benchmarks.batch_real``.

``python -m benchmarks.batch_real [--parts 300] [--workers 2] [--finger-radius 0.004]
[--grid 256] [--seed 0]`` writes ``parts`` outlines of :func:`benchmarks.realparts.outlines`
(CAD-like polygons, rounded polygons, slots and brackets, half as exact SVG paths, half as
noisy sampled CSV points) into a catalogue folder and runs ``graspcore batch`` on it
(:func:`graspcore.batch.run.run_batch`, a LocalCluster it starts itself: a whole cold run,
cluster start included) against the shipped ``thin_4mm`` design, or that design with the
finger radius ``--finger-radius`` (metres): every part is analysed on its offset (disc
fingers). The target of issue 22 is 40 parts/s on 2 workers with a 4 mm finger. Printed:
parts/s, the cluster start, the worker CPU per part, the error rows, the load average.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from benchmarks.realparts import outlines
from graspcore.batch.run import BatchSummary, run_batch
from graspcore.batch.spec import load_spec, spec_from_dict

DESIGN = Path(__file__).resolve().parents[1] / "samples" / "grippers" / "thin_4mm.json"


def write_outlines(folder: str, parts: int, seed: int) -> int:
    """The first ``parts`` outlines of :func:`benchmarks.realparts.outlines` as files."""
    os.makedirs(folder, exist_ok=True)
    found = outlines((parts + 1) // 2, seed)[:parts]
    for k, (ident, data, name) in enumerate(found):
        ext = os.path.splitext(name)[1]
        with open(os.path.join(folder, f"{k:04d}_{ident.replace('/', '_').replace('#', '_')}{ext}"), "wb") as f:
            f.write(data)
    return len(found)


def run(
    parts: int = 300, workers: int = 2, finger_radius: float | None = None, grid: int = 256, seed: int = 0
) -> BatchSummary:
    design = load_spec(DESIGN)
    if finger_radius is not None:
        doc = dict(design.to_dict(), radius=float(finger_radius))
        design = spec_from_dict(f"thin_{finger_radius * 1e3:g}mm", doc)
    with tempfile.TemporaryDirectory(prefix="bench-batch-real-") as tmp:
        cat = os.path.join(tmp, "catalogue")
        n = write_outlines(cat, parts, seed)
        s = run_batch([cat], (design,), os.path.join(tmp, "out"), workers=workers, grid=grid, progress=False,
                      report=False)  # fmt: skip
    cpu = sum(t.cpu_seconds for t in s.tasks) / max(1, s.n_parts - s.n_skipped) * 1e3
    a, b, c = os.getloadavg()
    print(
        f"{n} real outlines, design {design.name} (R = {design.gripper.radius * 1e3:.1f} mm), grid {grid}, "
        f"{workers} workers: "
        f"{s.n_parts} parts in {s.seconds:.1f} s = {s.parts_per_second:.1f} parts/s (cluster start "
        f"{s.cluster_seconds:.1f} s), worker CPU {cpu:.1f} ms/part, {s.n_errors} error rows "
        f"[load {a:.1f}/{b:.1f}/{c:.1f} on {os.cpu_count()} cores]",
        flush=True,
    )
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--parts", type=int, default=300)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--finger-radius", type=float, default=None, help="the design's finger radius (m); default 0.004")
    ap.add_argument("--grid", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    run(args.parts, args.workers, args.finger_radius, args.grid, args.seed)


if __name__ == "__main__":
    main()
