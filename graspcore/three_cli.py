"""The ``three`` subcommand of the ``graspcore`` command line: a thumb against a pair.

``graspcore three CONTOUR --spacing D [--mu MU] [--grid N] [--json OUT]`` prints and writes the
seeds of the μ* map of the thumb-and-pair gripper (MATH.md, "Three fingers"): the μ* = 0
families by their most stable points, then the minima with μ* > 0. ``--grasp S1 S2`` judges
one grasp instead (thumb at S1, the pair centred at S2): ``{"mu_star", "contacts": [[x, y] ×
3], "normals": [[nx, ny] × 3], "s": [...], ...}``, thumb first, outward normals, ``"mu_star":
null`` where no finite μ closes it. ``--grasp S1 S2 --simulate [--mu MU] [--force N]`` also
squeezes and lifts that grasp in MuJoCo (:mod:`graspcore.physics.three`) and adds ``"simulation":
{"held", "outcome", "predicted_hold", "rise_mm", "slip_mm": [thumb, A, B], ...}``; its exit
status is then 0 if held, 1 if not. Exit status 0, or 2 with one line on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from graspcore.errors import ContourError


def add_parser(subparsers: Any) -> None:
    """Register ``three`` on the ``graspcore`` subparsers."""
    p = subparsers.add_parser("three", help="a thumb against a pair of fingers: μ*, the least friction that closes")
    p.add_argument("contour", help="contour file: JSON, SVG, DXF, CSV or .npy")
    p.add_argument("--spacing", type=float, required=True, metavar="D", help="the pair's spacing, arc length (m)")
    p.add_argument(
        "--mu",
        type=float,
        default=None,
        help="also say which grasps close with this friction (with --simulate: the fingers' friction, default 0.3)",
    )
    p.add_argument("--grasp", nargs=2, type=float, metavar=("S1", "S2"), help="one grasp: thumb at S1, pair at S2 (m)")
    p.add_argument(
        "--simulate", action="store_true", help="with --grasp: squeeze and lift it in MuJoCo (exit 0 held, 1 not)"
    )
    p.add_argument("--force", type=float, default=None, help="with --simulate: squeeze of the thumb and the jaw, N")
    p.add_argument("--grid", type=int, default=128, help="C-space grid per side for the seeds (default 128)")
    p.add_argument("--json", metavar="OUT", help="write the result as JSON")
    from graspcore.cli import add_heal_argument

    add_heal_argument(p)


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def grasp_dict(contour: Any, s1: float, s2: float, spacing: float, mu: float | None) -> dict[str, Any]:
    """One thumb-and-pair grasp as JSON data (thumb first)."""
    import numpy as np

    from graspcore.three.grid import mu_star_at, thumb_pair_contacts
    from graspcore.three.seeds import equilibrium_margin

    L = contour.perimeter
    p, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), spacing)
    ms = float(mu_star_at(contour, [s1], [s2], spacing)[0])
    out: dict[str, Any] = {
        "mu_star": _finite_or_none(ms),
        "contacts": p[0].tolist(),
        "normals": np.c_[t[0, :, 1], -t[0, :, 0]].tolist(),
        "s": [s1 % L, (s2 - 0.5 * spacing) % L, (s2 + 0.5 * spacing) % L],
        "spacing": spacing,
        "frictionless_equilibrium": ms == 0.0,
        "equilibrium_share": equilibrium_margin(contour, s1 % L, s2 % L, spacing) if ms == 0.0 else None,
        "perimeter": L,
    }
    if mu is not None:
        out["mu"] = mu
        out["closed"] = bool(ms < mu)
    return out


def run(args: argparse.Namespace) -> int:
    from graspcore.formats import load_contour_report
    from graspcore.three.grid import check_spacing, three_map
    from graspcore.three.seeds import three_seeds

    if not math.isfinite(args.spacing):
        raise ContourError("--spacing must be a finite arc length (m)")
    if args.mu is not None and not (math.isfinite(args.mu) and 0 <= args.mu < 100):
        raise ContourError("--mu must be a friction coefficient in [0, 100)")
    if args.grasp is not None and not all(math.isfinite(v) for v in args.grasp):
        raise ContourError("--grasp needs two finite arc lengths (m)")
    if args.simulate and args.grasp is None:
        raise ContourError("--simulate needs --grasp S1 S2")
    if args.force is not None and not (math.isfinite(args.force) and 0 < args.force <= 1000):
        raise ContourError("--force must be a squeeze force in (0, 1000] N")
    if not 8 <= args.grid <= 1024:
        raise ContourError("--grid must be between 8 and 1024")
    contour, _ = load_contour_report(args.contour, heal=args.heal)
    d = check_spacing(contour, args.spacing)
    status = 0
    if args.grasp is not None:
        data = grasp_dict(contour, float(args.grasp[0]), float(args.grasp[1]), d, args.mu)
        ms = data["mu_star"]
        print(f"mu* = {'none (no finite friction closes it)' if ms is None else f'{ms:.12g}'}")
        for name, (x, y), s in zip(("thumb", "pair A", "pair B"), data["contacts"], data["s"], strict=True):
            print(f"  {name:<7} s = {s:.6f} m  at ({x:.6f}, {y:.6f})")
        if args.simulate:
            status = _simulate(contour, args, d, data)
    else:
        tm = three_map(contour, d, args.grid)
        seeds = three_seeds(contour, d, args.grid, tm=tm)
        data = {
            "spacing": d, "grid": args.grid, "perimeter": contour.perimeter,
            "seeds": [{**sd.to_dict(), "mu_star": _finite_or_none(sd.mu_star)} for sd in seeds],
        }  # fmt: skip
        print(f"thumb and pair, spacing {d:g} m: {len(seeds)} seeds (grid {args.grid})")
        print(f"{'rank':>4} {'kind':>7} {'s1':>9} {'s2':>9} {'mu*':>12} {'share':>7}")
        for k, sd in enumerate(seeds, 1):
            print(f"{k:>4} {sd.kind:>7} {sd.s[0]:>9.5f} {sd.s[1]:>9.5f} {sd.mu_star:>12.6g} {sd.margin:>7.4f}")
        if args.mu is not None:
            closed = float((tm.mu_star < args.mu).mean())
            data["mu"] = args.mu
            data["closed_fraction"] = closed
            print(f"closed at mu = {args.mu:g}: {100 * closed:.2f} % of the grid")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=2)
    return status


def _simulate(contour: Any, args: argparse.Namespace, spacing: float, data: dict[str, Any]) -> int:
    """Squeeze and lift the ``--grasp`` in MuJoCo; its figures go into ``data["simulation"]``."""
    from graspcore.physics.three import build_three_model, fit_problem, run_three_trial, three_grasp
    from graspcore.physics.trial import DEFAULT_FORCE

    mu = 0.3 if args.mu is None else float(args.mu)
    force = DEFAULT_FORCE if args.force is None else float(args.force)
    g = three_grasp(contour, float(args.grasp[0]), float(args.grasp[1]), spacing)
    tm = build_three_model(contour)
    why = fit_problem(contour, g, tm.gripper)
    if why is not None:
        raise ContourError(f"the thumb and pair cannot sit on this grasp: {why}")
    r = run_three_trial(tm, g, mu, force)
    sim = r.to_dict()
    sim["mass_kg"] = tm.mass.mass
    data["simulation"] = sim
    slip = " / ".join(f"{x * 1e3:.2f}" for x in r.slip)
    print(
        f"{r.outcome}: rise {r.rise * 1e3:.1f} mm, rotation {math.degrees(r.rotation):.2f}°, slip {slip} mm; "
        f"μ = {mu:g}: μ* < μ predicts it {'holds' if r.predicted_hold else 'slips'}"
    )
    return 0 if r.held else 1
