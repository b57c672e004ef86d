"""The thumb-and-pair gripper in MuJoCo: how often μ* < μ agrees with the squeeze-and-lift trial.

``python -m benchmarks.three_physics [--grasps 40] [--seed 1] [--spacing 0.016] [--json OUT]``

On a rectangle (60 × 30 mm), the ellipse sample and a convex pentagon, random grasps (the
thumb at a uniform s1, the pair centred at a uniform s2, spacing d in metres) where the thin
4 mm fingers fit (:func:`graspcore.physics.three.fit_problem`) and μ* ≤ 1, each tried at
μ ∈ {0.1, 0.2, 0.3, 0.5, 0.8}, the thumb and the jaw squeezing with 40 × the sample's weight
each, as the two-finger study does (``benchmarks.physics``). The confusion matrix of the
prediction μ* < μ against the simulated outcome (held) leaves out the band |μ* − μ| < 0.03.
CPU time (``time.process_time``) of the trials is reported beside.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.physics import BAND, MUS, WEIGHT_RATIO, Confusion
from graspcore.contour import Contour
from graspcore.formats import load_contour
from graspcore.path import Path as GPath
from graspcore.physics.three import build_three_model, fit_problem, run_three_trial, three_grasp

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
G = 9.81
MU_STAR_MAX = 1.0  # grasps kept: μ* ≤ this


def samples() -> list[tuple[str, Contour]]:
    """The study's three shapes: a rectangle, the ellipse sample, a convex pentagon (m)."""
    pent = [[0.0, 0.0], [0.05, -0.004], [0.062, 0.03], [0.03, 0.052], [-0.008, 0.03]]
    return [
        ("rectangle", GPath.polygon([[0, 0], [0.06, 0], [0.06, 0.03], [0, 0.03]]).to_contour()),
        ("ellipse", load_contour(SAMPLES / "ellipse.json")),
        ("pentagon", GPath.polygon(pent).to_contour()),
    ]


def study(name: str, contour: Contour, n_grasps: int, spacing: float, seed: int) -> dict[str, Any]:
    """The agreement study on one shape (see the module docstring)."""
    tm = build_three_model(contour)
    force = WEIGHT_RATIO * tm.mass.mass * G
    rng = np.random.default_rng(seed)
    L = contour.perimeter
    grasps = []
    tries = 0
    while len(grasps) < n_grasps and tries < 200 * n_grasps:
        tries += 1
        g = three_grasp(contour, float(rng.uniform(0, L)), float(rng.uniform(0, L)), spacing)
        # μ* above the largest μ tried would only add trivial "slips"
        if g.mu_star <= MU_STAR_MAX and fit_problem(contour, g, tm.gripper) is None:
            grasps.append(g)
    box = Confusion()
    band = trials = 0
    t0 = time.process_time()
    for g in grasps:
        for mu in MUS:
            if abs(g.mu_star - mu) < BAND:
                band += 1
                continue
            r = run_three_trial(tm, g, mu, force)
            trials += 1
            box.add(r.predicted_hold, r.held)
            if r.predicted_hold != r.held:
                box.cases.append(
                    {
                        "s": [round(float(x), 5) for x in g.s],
                        "mu_star": round(g.mu_star, 4),
                        "mu": mu,
                        "outcome": r.outcome,
                        "rise_mm": round(r.rise * 1e3, 2),
                        "rotation_deg": round(math.degrees(r.rotation), 2),
                        "slip_mm": [round(float(x) * 1e3, 3) for x in r.slip],
                    }
                )
    cpu = time.process_time() - t0
    mu_vals = [g.mu_star for g in grasps]
    return {
        "sample": name,
        "mass_kg": tm.mass.mass,
        "force_N": force,
        "grasps": len(grasps),
        "frictionless": sum(1 for m in mu_vals if m == 0),
        "mu_star_range": [min(mu_vals), max(mu_vals)] if mu_vals else None,
        "trials": trials,
        "in_band": band,
        "cpu_s": cpu,
        "confusion": box,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.three_physics", description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--grasps", type=int, default=40, help="random grasps per shape (default 40)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--spacing", type=float, default=0.016, help="the pair's spacing, m (default 0.016)")
    ap.add_argument("--json", metavar="OUT", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    print(f"thumb and pair, spacing {args.spacing * 1e3:g} mm, {args.grasps} random grasps a shape, "
          f"μ in {MUS}, band |μ* − μ| < {BAND}, squeeze {WEIGHT_RATIO:g} × weight")  # fmt: skip
    print("sample | mass g | grasps (μ* = 0) | trials | band | TP | FN | FP | TN | agreement | CPU s")
    total = Confusion()
    out = []
    for name, c in samples():
        r = study(name, c, args.grasps, args.spacing, args.seed)
        box: Confusion = r["confusion"]
        for k in ("tp", "fn", "fp", "tn"):
            setattr(total, k, getattr(total, k) + getattr(box, k))
        print(f"{name} | {1e3 * r['mass_kg']:.0f} | {r['grasps']} ({r['frictionless']}) | {r['trials']} | "
              f"{r['in_band']} | {box.row()} | {r['cpu_s']:.1f}")  # fmt: skip
        for case in box.cases:
            print("   disagrees:", case)
        out.append({**{k: v for k, v in r.items() if k != "confusion"}, "tp": box.tp, "fn": box.fn, "fp": box.fp,
                    "tn": box.tn, "agreement": box.agreement, "disagreements": box.cases})  # fmt: skip
    print(f"all | | | {total.total} | | {total.row()} | (target >= 98 %)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"spacing": args.spacing, "samples": out, "agreement": total.agreement}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
