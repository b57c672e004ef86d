"""``graspcore batch``: a part catalogue against gripper designs, on Dask.

``graspcore batch PARTS... --gripper A.json [--gripper B.json ...] --out RESULTS
[--scheduler ADDRESS] [--workers N] [--grid 256] [--simulate] [--worker-writes]``
"""

from __future__ import annotations

import argparse
import sys
from typing import Any


def add_parser(subparsers: Any) -> None:
    """Register the ``batch`` subcommand."""
    p = subparsers.add_parser(
        "batch",
        help="analyse a catalogue of parts against gripper designs on Dask (Parquet results and a report)",
    )
    p.add_argument(
        "parts",
        nargs="+",
        metavar="PARTS",
        help="contour files, folders or globs (JSON, SVG, CSV, NPY, DXF, images), fsspec URLs of files or "
        "folders (the workers read them), or @FILE: a catalogue of such, one a line",
    )
    p.add_argument(
        "--gripper",
        action="append",
        required=True,
        metavar="SPEC.json",
        help="a gripper design spec (repeat for several)",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="RESULTS",
        help="results folder or fsspec URL, e.g. s3://bucket/results (a Parquet dataset, committed by this process)",
    )
    p.add_argument(
        "--worker-writes",
        action="store_true",
        help="the workers write their rows to --out themselves (staged, committed by this process): "
        "every worker must reach --out",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://host:8786 (default: a local cluster)",
    )
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--grid", type=int, default=256, help="C-space grid per side (default 256)")
    p.add_argument("--simulate", action="store_true", help="also simulate the best reachable grasp (graspcore.physics)")
    p.add_argument("--no-report", action="store_true", help="skip the report under RESULTS/_report")
    from graspcore.cli import add_heal_argument

    add_heal_argument(p)


def run(args: argparse.Namespace) -> int:
    """Run the batch; the summary goes to stdout, progress to stderr."""
    from graspcore.batch.run import run_batch
    from graspcore.batch.spec import load_specs
    from graspcore.errors import ContourError

    if args.workers is not None and not 1 <= args.workers <= 512:
        raise ContourError("--workers must be between 1 and 512")
    designs = load_specs(args.gripper)
    s = run_batch(
        args.parts, designs, args.out, scheduler=args.scheduler, workers=args.workers, grid=args.grid,
        simulate=args.simulate, heal=args.heal, progress=True, report=not args.no_report,
        worker_writes=args.worker_writes,
    )  # fmt: skip
    done = s.n_parts - s.n_skipped
    print(
        f"{s.n_parts} parts x {s.n_designs} designs: {done} analysed, {s.n_skipped} already done, "
        f"{s.n_errors} error rows; {s.seconds:.1f} s ({s.parts_per_second:.1f} parts/s, cluster start "
        f"{s.cluster_seconds:.1f} s) -> {s.out}"
    )
    if s.report:
        print(f"report: {s.report}")
    sys.stdout.flush()
    if done and s.n_errors == s.n_rows:
        # nothing could be analysed: the run did not do what was asked
        print(f"graspcore: every one of the {done} parts analysed failed (see the error column)", file=sys.stderr)
        return 1
    return 0
