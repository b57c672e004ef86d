"""``grasp-explorer plan-reach CONTOUR --grasp S1 S2 --json OUT``: plan the arm's reach for one
grasp and write the joint trajectory and the fingertip positions over time.

The JSON holds ``{"t": [...], "joints": {NAME: [...]}, "fingertips": [[[x, y, z], [x, y, z]],
...], "close_index": K}`` (fingertip contact points in the contour's own frame, metres, z above
the table; K the sample at which the fingers close on the object) plus the inputs, the
verdicts and the planner's own checks. Exit status: 0 planned, 1 unreachable (the JSON says
why), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from app.arm.planner import DEFAULT_POSE_XY, SAMPLE_RATE, ObjectPose, plan_reach
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.grasp import grasp_at_s
from graspcore.gripper import GripperModel

EXIT_UNREACHABLE = 1
EXIT_BAD_INPUT = 2
PROG = "grasp-explorer plan-reach"


DESCRIPTION = "Plan the simulated SCARA arm's reach for a grasp and write the trajectory as JSON."


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plan-reach`` to the ``grasp-explorer`` subcommands (see :mod:`app.main`)."""
    _add_arguments(
        sub.add_parser("plan-reach", help="plan the arm's reach for a grasp, as JSON", description=DESCRIPTION)
    )


def build_parser() -> argparse.ArgumentParser:
    """The parser of this command on its own (``python -m app.arm.cli``)."""
    return _add_arguments(argparse.ArgumentParser(prog=PROG, description=DESCRIPTION))


def _add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("contour", help="contour file (JSON, SVG, CSV, .npy) or the name of a built-in sample")
    p.add_argument("--grasp", nargs=2, type=float, metavar=("S1", "S2"), required=True, help="arc lengths (m)")
    p.add_argument("--json", metavar="OUT", required=True, help="where to write the plan")
    add_gripper_arguments(p)
    p.add_argument(
        "--pose",
        nargs=3,
        type=float,
        metavar=("X", "Y", "DEG"),
        default=(*DEFAULT_POSE_XY, 0.0),
        help="object position (m) in front of the arm and its turn (degrees) (default 0.55 0 0)",
    )
    p.add_argument("--rate", type=float, default=SAMPLE_RATE, help=f"samples per second (default {SAMPLE_RATE:g})")
    return p


def add_gripper_arguments(p: argparse.ArgumentParser) -> None:
    """The gripper's and the friction's options, shared by the arm's commands."""
    p.add_argument("--finger", choices=("thin", "plates"), default="thin", help="finger type (default thin)")
    d = GripperModel()
    p.add_argument("--radius", type=float, default=d.radius, help=f"thin finger radius, m (default {d.radius})")
    p.add_argument("--plate-width", type=float, default=d.plate_width, help=f"plate width, m (default {d.plate_width})")
    p.add_argument("--opening", type=float, default=d.max_opening, help=f"maximum opening, m (default {d.max_opening})")
    p.add_argument("--stroke", type=float, default=d.stroke, help=f"travel of each finger, m (default {d.stroke})")
    p.add_argument(
        "--clearance", type=float, default=d.clearance, help=f"extra opening on approach, m (default {d.clearance})"
    )
    p.add_argument("--mu", type=float, default=0.3, help="friction coefficient (default 0.3)")


def gripper_from_args(args: argparse.Namespace) -> GripperModel:
    """The gripper of :func:`add_gripper_arguments`' options; ContourError on bad values."""
    try:
        return GripperModel(
            finger=args.finger,
            radius=args.radius,
            plate_width=args.plate_width,
            max_opening=args.opening,
            stroke=args.stroke,
            clearance=args.clearance,
        )
    except ValueError as exc:
        raise ContourError(str(exc)) from exc


def _load(name: str) -> Contour:
    from graspcore.formats import load_contour

    path = Path(name)
    if path.exists():
        return load_contour(path)
    from app.samples import load_samples

    samples = load_samples()
    for key, sample in samples.items():
        if key.lower() == name.lower():
            return sample.contour
    raise ContourError(f"no file or sample named {name!r} (samples: {', '.join(samples)})")


def _plan(args: argparse.Namespace) -> int:
    contour = _load(args.contour)
    if not all(math.isfinite(v) for v in args.grasp):
        raise ContourError("--grasp needs two finite arc lengths")
    if not 0 <= args.mu < 100 or not 1 <= args.rate <= 2000:
        raise ContourError("--mu must be in [0, 100) and --rate in [1, 2000]")
    gripper = gripper_from_args(args)
    grasp = grasp_at_s(contour, *args.grasp)
    pose = ObjectPose(args.pose[0], args.pose[1], math.radians(args.pose[2]))
    plan = plan_reach(contour, grasp, gripper, pose=pose, mu=args.mu)
    data = plan.to_json(rate=args.rate)
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump(data, fh)
    if not plan.reachable:
        print(f"{PROG}: unreachable: {plan.reason}", file=sys.stderr)
        return EXIT_UNREACHABLE
    chk = data["checks"]
    print(
        f"planned {len(data['t'])} samples over {data['t'][-1]:.2f} s, fingers close at sample {data['close_index']}; "
        f"fingertip error {chk['tip_error_m'] * 1e3:.2g} mm, jaw angle error {chk['jaw_error_deg']:.2g}°; "
        f"{'holds' if plan.holds else 'slips'} at μ = {args.mu:g}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the command on its own."""
    return run(build_parser().parse_args(argv))


def run(args: argparse.Namespace) -> int:
    """Plan and write; bad input gives exit status 2 and one line on stderr."""
    try:
        return _plan(args)
    except ContourError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"{PROG}: cannot read or write a file: {exc.strerror or exc}", file=sys.stderr)
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
