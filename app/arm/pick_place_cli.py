"""``grasp-explorer plan-pick-place SCENE.json --object K --grasp S1 S2 --place X Y DEG --json OUT``:
pick object K of a scene, carry it around the others and put it down at a place pose.

The JSON holds ``{"t": [...], "joints": {NAME: [...]}, "fingertips": [[[x, y, z], [x, y, z]],
...], "object_pose": [[x, y, z, qw, qx, qy, qz], ...], "clearance": [...], "held": bool, ...}``:
every position in the table frame (origin on the arm's base axis, z up, metres), the object's
pose with z its underside's height, and per sample the clearance (m) to the nearest other
object (see :mod:`app.arm.pick_place`); ``"held"`` is the outcome of the carry simulated in
MuJoCo, with its figures under ``"simulation"`` (``--no-simulate``: force closure). Exit
status: 0 planned, 1 blocked or no collision-free plan (the reason on stderr), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

from app.arm.cli import add_gripper_arguments, gripper_from_args
from app.arm.pick_place import LIFT, SAMPLE_RATE, PlanningError, plan_pick_place
from graspcore.errors import ContourError
from graspcore.grasp import grasp_at_s
from graspcore.scene import load_scene

EXIT_NO_PLAN = 1
EXIT_BAD_INPUT = 2
PROG = "grasp-explorer plan-pick-place"
DESCRIPTION = "Plan the arm's pick, carry and place of one object of a scene around the others, as JSON."


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``plan-pick-place`` to the ``grasp-explorer`` subcommands (see :mod:`app.main`)."""
    _add_arguments(
        sub.add_parser("plan-pick-place", help="plan a pick and place among other objects", description=DESCRIPTION)
    )


def _add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p.add_argument("scene", help='scene file: {"objects": [{"contour": ..., "pose": [x, y, deg], "height": h}, ...]}')
    p.add_argument("--object", type=int, required=True, metavar="K", help="the object to move (from 1)")
    p.add_argument("--grasp", nargs=2, type=float, metavar=("S1", "S2"), required=True, help="arc lengths (m)")
    p.add_argument(
        "--place", nargs=3, type=float, metavar=("X", "Y", "DEG"), required=True, help="the object's place pose"
    )
    p.add_argument("--json", metavar="OUT", required=True, help="where to write the plan")
    add_gripper_arguments(p)
    p.add_argument("--speed", type=float, default=1.0, help="scale of the joint speed limits (default 1)")
    p.add_argument("--lift", type=float, default=LIFT, help=f"how far the object is lifted, m (default {LIFT:g})")
    p.add_argument("--rate", type=float, default=SAMPLE_RATE, help=f"samples per second (default {SAMPLE_RATE:g})")
    p.add_argument(
        "--no-simulate",
        action="store_true",
        help="skip the MuJoCo carry ('held' is then force closure, S < mu)",
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Plan and write; bad input gives exit status 2 and one line on stderr."""
    try:
        return _plan(args)
    except PlanningError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_NO_PLAN
    except ContourError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"{PROG}: cannot read or write a file: {exc.strerror or exc}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _plan(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    if not 1 <= args.object <= len(scene):
        raise ContourError(f"--object must be between 1 and {len(scene)} (the scene's objects), got {args.object}")
    values = [*args.grasp, *args.place, args.speed, args.lift, args.mu, args.rate]
    if not all(math.isfinite(v) for v in values):
        raise ContourError("--grasp, --place, --speed, --lift, --mu and --rate need finite numbers")
    if not (0 < args.speed <= 10 and 0 < args.lift <= 0.15 and 0 <= args.mu < 100 and 1 <= args.rate <= 2000):
        raise ContourError(
            "--speed must be in (0, 10], --lift in (0, 0.15] m, --mu in [0, 100) and --rate in [1, 2000]"
        )
    gripper = gripper_from_args(args)
    k = args.object - 1
    grasp = grasp_at_s(scene.objects[k].contour, *args.grasp)
    plan = plan_pick_place(
        scene, k, grasp, (args.place[0], args.place[1], args.place[2]), gripper, mu=args.mu, speed=args.speed,
        lift=args.lift, simulate=not args.no_simulate,
    )  # fmt: skip
    data = plan.to_json(rate=args.rate)
    with open(args.json, "w", encoding="utf-8") as fh:
        json.dump(data, fh)
    how = "in MuJoCo" if plan.simulation is not None else "by force closure (not simulated)"
    outcome = plan.simulation.outcome if plan.simulation is not None else ("held" if plan.held else "slips")
    print(
        f"planned {len(data['t'])} samples over {data['t'][-1]:.2f} s in {plan.planning_seconds:.2f} s of planning; "
        f"smallest clearance {min(data['clearance']) * 1e3:.1f} mm; the carry: {outcome} at μ = {args.mu:g} {how}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the command on its own (``python -m app.arm.pick_place_cli``)."""
    p = _add_arguments(argparse.ArgumentParser(prog=PROG, description=DESCRIPTION))
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
