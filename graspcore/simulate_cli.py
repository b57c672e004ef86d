"""The ``simulate`` subcommand of the ``graspcore`` command line.

``graspcore simulate CONTOUR --grasp S1 S2 [--mu MU] [--force N] [--finger thin|plates]
[--radius R] [--shake] [--min-force] [--json OUT]`` squeezes the extruded contour between the
two fingers at arc lengths S1 and S2 (m), lifts it 50 mm in MuJoCo (:mod:`graspcore.physics`)
and says whether it held. ``--shake`` shakes the hand vertically after the lift (±10 mm at 2 Hz
for 1 s unless told otherwise); ``--min-force`` also finds the least squeeze that holds (a
bisection over the force, every trial on the same model). Exit status 0 if held, 1 if it
slipped or dropped, 2 on bad input (one line on stderr).

The JSON holds ``{"held", "outcome", "S", "predicted_hold", "rise_mm", "rotation_deg",
"slip_mm": [f1, f2], "t": [...], "object_pose": [[x, y, z, qw, qx, qy, qz], ...]}``: the
object's pose over time in the contour's frame (x, y as the contour, z up from the table, the
quaternion w first), plus the inputs, ``"shake"`` (null, or its amplitude, frequency, length
and the outcome of the lift before it) and ``"min_force_N"`` (with ``--min-force``: the least
squeeze that holds, or null if even the bisection's upper end does not).
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from graspcore.errors import ContourError

EXIT_HELD = 0
EXIT_NOT_HELD = 1
MIN_FORCE_RANGE = (0.25, 100.0)  # N, searched by --min-force
# a finger of this gripper cannot sit on the grasp at all: nothing meaningful to simulate
_MISFIT = ("concave", "collision", "hull", "parallel", "offset")


def add_parser(subparsers: Any) -> None:
    """Register ``simulate`` on the ``graspcore`` subparsers."""
    from graspcore.gripper import GripperModel
    from graspcore.physics.model import PhysicsParams
    from graspcore.physics.trial import DEFAULT_FORCE, SHAKE_AMPLITUDE, SHAKE_FREQUENCY, SHAKE_TIME

    d = GripperModel()
    pp = PhysicsParams()
    p = subparsers.add_parser("simulate", help="squeeze and lift a grasp in MuJoCo: does it hold?")
    p.add_argument("contour", help="contour file: JSON, SVG, CSV or .npy")
    p.add_argument("--grasp", nargs=2, type=float, metavar=("S1", "S2"), required=True, help="arc lengths (m)")
    p.add_argument("--mu", type=float, default=0.3, help="friction at the finger contacts (default 0.3)")
    p.add_argument("--force", type=float, default=DEFAULT_FORCE, help=f"squeeze force, N (default {DEFAULT_FORCE:g})")
    p.add_argument("--finger", choices=("thin", "plates"), default="thin", help="finger type (default thin)")
    p.add_argument("--radius", type=float, default=d.radius, help=f"thin finger radius, m (default {d.radius:g})")
    p.add_argument(
        "--plate-width", type=float, default=d.plate_width, help=f"plate width, m (default {d.plate_width:g})"
    )
    p.add_argument("--thickness", type=float, default=pp.thickness, help=f"object height, m (default {pp.thickness:g})")
    p.add_argument("--density", type=float, default=pp.density, help=f"kg/m³ (default {pp.density:g})")
    p.add_argument("--table-mu", type=float, default=pp.table_mu, help=f"table friction (default {pp.table_mu:g})")
    shake = f"±{SHAKE_AMPLITUDE * 1e3:g} mm at {SHAKE_FREQUENCY:g} Hz for {SHAKE_TIME:g} s"
    p.add_argument("--shake", action="store_true", help=f"shake vertically after the lift ({shake})")
    p.add_argument("--shake-amplitude", type=float, default=SHAKE_AMPLITUDE, help="shake amplitude, m (with --shake)")
    p.add_argument("--shake-frequency", type=float, default=SHAKE_FREQUENCY, help="shake frequency, Hz (with --shake)")
    p.add_argument("--shake-time", type=float, default=SHAKE_TIME, help="shake length, s (with --shake)")
    p.add_argument(
        "--min-force", action="store_true",
        help=f"also find the least squeeze that holds ({MIN_FORCE_RANGE[0]:g}-{MIN_FORCE_RANGE[1]:g} N, bisection)",
    )  # fmt: skip
    p.add_argument("--json", metavar="OUT", help="write the trial as JSON")
    from graspcore.cli import add_heal_argument

    add_heal_argument(p)


def _check(args: argparse.Namespace) -> None:
    if not all(math.isfinite(v) for v in args.grasp):
        raise ContourError("--grasp needs two finite arc lengths (m)")
    if not (math.isfinite(args.mu) and 0 <= args.mu < 100):
        raise ContourError("--mu must be a friction coefficient in [0, 100)")
    if not (math.isfinite(args.force) and 0 < args.force <= 1000):
        raise ContourError("--force must be a squeeze force in (0, 1000] N")
    if not (math.isfinite(args.table_mu) and 0 <= args.table_mu < 100):
        raise ContourError("--table-mu must be a friction coefficient in [0, 100)")
    if not (math.isfinite(args.thickness) and 1e-4 <= args.thickness <= 1.0):
        raise ContourError("--thickness must be between 0.0001 and 1 m")
    if not (math.isfinite(args.density) and 1.0 <= args.density <= 1e5):
        raise ContourError("--density must be between 1 and 100000 kg/m³")
    if not (math.isfinite(args.shake_amplitude) and 0 < args.shake_amplitude <= 0.1):
        raise ContourError("--shake-amplitude must be between 0 and 0.1 m")
    if not (math.isfinite(args.shake_frequency) and 0.1 <= args.shake_frequency <= 50):
        raise ContourError("--shake-frequency must be between 0.1 and 50 Hz")
    if not (math.isfinite(args.shake_time) and 0 < args.shake_time <= 10):
        raise ContourError("--shake-time must be between 0 and 10 s")


def run(args: argparse.Namespace) -> int:
    """Run the trial; 0 if held, 1 if not (bad input raises :class:`ContourError`)."""
    from graspcore.formats import load_contour
    from graspcore.grasp import grasp_at_s
    from graspcore.gripper import GripperModel, reachability
    from graspcore.physics.model import PhysicsParams, build_model
    from graspcore.physics.trial import TrialPlan, least_holding_force, run_trial

    _check(args)
    contour = load_contour(args.contour, heal=args.heal)
    size = contour.size
    if not (math.isfinite(args.radius) and 0 < args.radius < size):
        raise ContourError(f"--radius must be a positive length below the contour's size ({size:.3g} m)")
    if not (math.isfinite(args.plate_width) and 0 < args.plate_width < 10 * size):
        raise ContourError("--plate-width must be a positive length (m)")
    try:
        gripper = GripperModel(finger=args.finger, radius=args.radius, plate_width=args.plate_width)
        params = PhysicsParams(thickness=args.thickness, density=args.density, table_mu=args.table_mu)
    except ValueError as exc:
        raise ContourError(str(exc)) from exc
    grasp = grasp_at_s(contour, *args.grasp)
    if grasp.length < 1e-6 * size:
        raise ContourError("--grasp: the two fingers are at the same point")
    reach = reachability(contour, grasp, gripper)
    misfit = [c for c in reach.codes if c in _MISFIT]
    if misfit:
        raise ContourError(f"the fingers cannot sit on this grasp: {reach.reason}")
    plan = TrialPlan()
    if args.shake:
        plan = plan.with_shake(args.shake_amplitude, args.shake_frequency, args.shake_time)
    gm = build_model(contour, gripper, params)
    result = run_trial(gm, grasp, args.mu, args.force, plan)
    doc = result.to_dict()
    min_force = math.nan
    if args.min_force:
        lo, hi = MIN_FORCE_RANGE
        min_force = least_holding_force(gm, grasp, args.mu, lo, hi, plan=plan)
        doc.update(min_force_N=min_force if math.isfinite(min_force) else None, min_force_range_N=[lo, hi])
    doc.update(
        s=[float(x) for x in grasp.s],
        u=[float(x) for x in grasp.u],
        finger=gripper.finger,
        radius=gripper.radius if gripper.thin else None,
        plate_width=None if gripper.thin else gripper.plate_width,
        thickness=params.thickness,
        density=params.density,
        mass_kg=gm.mass.mass,
        frame="contour: x, y as the contour, z up from the table; quaternion w, x, y, z",
    )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(doc, fh)
    predicted = "holds" if result.predicted_hold else "slips"
    s = f"{grasp.friction:.4g}" if math.isfinite(grasp.friction) else "inf (infeasible)"
    print(
        f"{result.outcome}: rise {result.rise * 1e3:.1f} mm, rotation {math.degrees(result.rotation):.2f}°, "
        f"slip {result.slip[0] * 1e3:.2f} / {result.slip[1] * 1e3:.2f} mm; S = {s}, μ = {args.mu:g}: "
        f"the first-order test predicts it {predicted}"
    )
    if result.lift_outcome is not None:
        print(
            f"shake ±{plan.shake_amplitude * 1e3:g} mm at {plan.shake_frequency:g} Hz for "
            f"{plan.shake_duration:g} s: {result.lift_outcome} after the lift, {result.outcome} after the shake"
        )
    if args.min_force:
        print(
            f"least squeeze that holds: {min_force:.3g} N"
            if math.isfinite(min_force)
            else f"no squeeze up to {MIN_FORCE_RANGE[1]:g} N holds"
        )
    return EXIT_HELD if result.held else EXIT_NOT_HELD
