"""Pick-and-place planning among other objects: how long the planner takes.

``python -m benchmarks.pick_place [--objects N] [--repeats K] [--json OUT]``

A scene of N objects (default 10): the part, a wall of tall blocks between it and its place
(the carry must go around), and small boxes and cylinders scattered at fixed random poses
(seeded) where they leave the part, its place and the wall free. Each repeat plans the whole
pick and place (``app.arm.pick_place.plan_pick_place``) from scratch with a different OMPL seed;
the figures are the median and the maximum of the planning time (both planned phases, wall
clock) and of the whole call (with the checks, the IK and the timing), and the configurations
checked. Target: ≤ 1 s for 10 objects.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

import app.arm.pick_place as pp
from graspcore.grasp import grasp_at_s
from graspcore.gripper import thin
from graspcore.scene import Scene, parse_scene

W, H = 0.04, 0.03


def _box(w: float, h: float) -> dict[str, object]:
    return {"kind": "polygon", "vertices": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]}


def cluttered_scene(n: int, seed: int = 0) -> Scene:
    """The part at (0.55, -0.2), its place at (0.55, 0.2) behind a wall of three tall blocks, and
    n - 4 scattered objects (at least 60 mm from the part, the place and the wall)."""
    rng = np.random.default_rng(seed)
    objs: list[dict[str, object]] = [{"contour": _box(W, H), "pose": [0.55, -0.2, 0.0], "height": 0.02, "name": "part"}]
    for k, x in enumerate((0.4833, 0.55, 0.6167)):
        objs.append({"contour": _box(0.0667, 0.02), "pose": [x, 0.0, 0.0], "height": 0.15, "name": f"block {k}"})
    keep = np.array([[0.55, -0.2], [0.55, 0.2], [0.45, 0.0], [0.55, 0.0], [0.65, 0.0]])
    while len(objs) < n:
        p = rng.uniform([0.25, -0.45], [0.8, 0.45])
        if np.min(np.hypot(*(keep - p).T)) < 0.09 or not 0.3 < float(np.hypot(*p)) < 0.78:
            continue
        keep = np.vstack([keep, p])
        if rng.random() < 0.5:
            contour: dict[str, object] = _box(float(rng.uniform(0.02, 0.05)), float(rng.uniform(0.02, 0.05)))
        else:
            r = float(rng.uniform(0.01, 0.025))
            contour = {"kind": "polygon", "vertices": [[-r, -r], [r, -r], [r, r], [-r, r]], "radii": r * 0.999}
        height = float(rng.choice([0.01, 0.04, 0.12]))
        objs.append({"contour": contour, "pose": [*p.tolist(), float(rng.uniform(0, 90))], "height": height,
                     "name": f"clutter {len(objs)}"})  # fmt: skip
    return parse_scene({"objects": objs})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", metavar="OUT")
    args = ap.parse_args()
    scene = cluttered_scene(args.objects)
    grasp = grasp_at_s(scene.objects[0].contour, W / 2, W + H + W / 2)
    planning, whole, checked = [], [], []
    for k in range(args.repeats):
        pp.SEED = k + 1
        t0 = time.perf_counter()
        plan = pp.plan_pick_place(scene, 0, grasp, (0.55, 0.2, 0.0), thin(0.004))
        whole.append(time.perf_counter() - t0)
        planning.append(plan.planning_seconds)
        checked.append(plan.states_checked)
    out = {
        "objects": len(scene),
        "repeats": args.repeats,
        "planning_s_median": statistics.median(planning),
        "planning_s_max": max(planning),
        "call_s_median": statistics.median(whole),
        "call_s_max": max(whole),
        "configurations_checked_median": statistics.median(checked),
        "duration_s": plan.path.duration,
    }
    print(
        f"{out['objects']} objects, {args.repeats} plans: planning median {out['planning_s_median'] * 1e3:.0f} ms "
        f"(max {out['planning_s_max'] * 1e3:.0f} ms), whole call median {out['call_s_median'] * 1e3:.0f} ms, "
        f"{out['configurations_checked_median']:.0f} configurations checked; motion {out['duration_s']:.1f} s"
    )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
