"""Certified seeds (graspcore.certify): ``python -m benchmarks.certify [--systems 1,2a] [--repeat 3] [--gear]``.

For each built-in sample (``samples/*.json``) the analysis, then ``certify`` of each seed
system on its own: the median wall time of ``--repeat`` runs (one process, one core), the
leaves, unique and unknown boxes, and the ratio to the analysis. ``--gear`` adds the fitted
12-tooth gear (``samples/gear_points.csv``, 192 control points), ``--cad`` the piecewise DXF
parts (type 1 in closed form, type 2 cell by cell; n is then the piece count), ``--cpu`` reports CPU time.
Targets (issue 27): <= 2 s per sample and <= 100x the analysis. The load average is printed: the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

from graspcore.analysis import analyze
from graspcore.certify import SYSTEMS, certify
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--systems", default=",".join(SYSTEMS), help="seed systems to certify (default 1,2s,2a)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--gear", action="store_true", help="also the 192-control-point gear")
    ap.add_argument("--cad", action="store_true", help="also the piecewise CAD parts (samples/cad/*.dxf; type 1 only)")
    ap.add_argument("--only", default="", help="comma-separated sample names")
    ap.add_argument(
        "--cpu", action="store_true", help="CPU time of this process (a loaded machine) instead of wall time"
    )
    args = ap.parse_args()
    systems = [s.strip() for s in args.systems.split(",")]
    files = sorted(SAMPLES.glob("*.json"))
    if args.only:
        files = [f for f in files if f.stem in args.only.split(",")]
    if args.gear:
        files.append(SAMPLES / "gear_points.csv")
    if args.cad:
        files.extend(sorted((SAMPLES / "cad").glob("*.dxf")))
    clock = "CPU" if args.cpu else "wall"
    print(f"load average {os.getloadavg()[0]:.2f}; median of {args.repeat} run(s), {clock} time")
    print(
        f"{'sample':>16} {'n':>4} {'analysis s':>10} "
        + " ".join(f"{'type ' + s + ' s':>10} {'leaves':>7} {'uniq':>5} {'unkn':>5}" for s in systems)
        + f" {'total s':>8} {'ratio':>6} complete"
    )
    totals = []
    for f in files:
        c = load_contour(f)
        clock_fn = time.process_time if args.cpu else time.perf_counter
        t0 = clock_fn()
        a = analyze(c)
        t_an = clock_fn() - t0
        cols, total, complete = [], 0.0, True
        for s in systems:
            times = []
            cert = None
            for _ in range(args.repeat):
                c0 = time.process_time()
                cert = certify(c, a.seeds, (s,))
                times.append(time.process_time() - c0 if args.cpu else cert.seconds)
            assert cert is not None
            med = statistics.median(times)
            total += med
            complete &= cert.complete
            uniq = sum(b.status == "unique" for b in cert.boxes)
            cols.append(f"{med:>10.2f} {cert.leaves:>7} {uniq:>5} {cert.unknown:>5}")
        totals.append(total)
        print(
            f"{f.stem:>16} {c.n_control or c.n_pieces:>4} {t_an:>10.3f} "
            + " ".join(cols)
            + f" {total:>8.2f} {total / t_an:>6.0f} {complete}"
        )
    if totals:
        print(f"median total {statistics.median(totals):.2f} s over {len(totals)} contours (target <= 2 s)")


if __name__ == "__main__":
    main()
