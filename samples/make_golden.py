"""Write the golden catalogue: the expected seeds of every sample, read by tests/graspcore/test_golden.py.

    python samples/make_golden.py           # rewrite samples/golden/*.seeds.json
    python samples/make_golden.py --check   # compare the current analysis with the files

The expected values are graspcore's own at grid 256, reviewed against the paper (see the
README of this folder) and cross-checked by tests/test_independent.py on other contours.
Minima and saddles are recorded one by one; regular points only by count. Points on
continua (``isolated`` false) are representatives, recorded by count only.
"""

from __future__ import annotations

import json
import math
import sys
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from graspcore.analysis import analyze  # noqa: E402
from graspcore.formats import load_contour  # noqa: E402

GRID = 256


def catalogue(path: Path) -> dict[str, object]:
    """The golden entry of one sample file."""
    an = analyze(load_contour(path), grid=GRID)
    seeds = []
    for sd in an.seeds:
        if sd.kind == "regular" or not sd.isolated:
            continue
        g = sd.grasp
        seeds.append(
            {
                "type": sd.type,
                "kind": sd.kind,
                "stability": sd.stability,
                "on_hull": sd.on_hull,
                "u": [round(float(x), 12) for x in g.u],
                "points": [[round(float(v), 12) for v in p] for p in g.points],
                "S": round(float(g.friction), 12),
                "det_j": float(f"{g.det_j:.10g}"),
            }
        )
    counts = Counter(f"{sd.type}/{sd.kind}/{'isolated' if sd.isolated else 'continuum'}" for sd in an.seeds)
    return {
        "sample": path.name,
        "grid": GRID,
        "size": an.contour.size,
        "perimeter": an.contour.perimeter,
        "counts": dict(sorted(counts.items())),
        "seeds": seeds,
    }


def _differs(entry: dict, expected: dict) -> str:
    """Why ``entry`` is not ``expected`` as tests/graspcore/test_golden.py judges it ("" when it
    is): the counts of isolated points exactly; each expected seed matched by the nearest found
    seed of its type and kind (mirror images of equal S come in either order), its points within
    1e-8 of the size, S within 1e-8, det J within 1e-6 (relative or absolute: where it vanishes
    it is a rounding residue, ~1e-14), its stability and hull flag exactly. Continua are
    recorded by a representative count, which is not compared."""
    iso = {k: n for k, n in expected["counts"].items() if k.endswith("/isolated")}
    if {k: n for k, n in entry["counts"].items() if k.endswith("/isolated")} != iso:
        return "the counts of isolated points"
    if len(entry["seeds"]) != len(expected["seeds"]):
        return "the number of seeds"

    def far(got: dict, exp: dict) -> float:
        return max(
            abs(a - b) for p, q in zip(got["points"], exp["points"], strict=True) for a, b in zip(p, q, strict=True)
        )

    for k, exp in enumerate(expected["seeds"]):
        same = [g for g in entry["seeds"] if (g["type"], g["kind"]) == (exp["type"], exp["kind"])]
        if not same:
            return f"seed {k}: no {exp['type']} {exp['kind']}"
        got = min(same, key=lambda g: far(g, exp))
        if far(got, exp) > 1e-8 * expected["size"] or abs(got["S"] - exp["S"]) > 1e-8:
            return f"seed {k}'s position or S"
        if not math.isclose(got["det_j"], exp["det_j"], rel_tol=1e-6, abs_tol=1e-6):
            return f"seed {k}'s det J"
        if (got["stability"], got["on_hull"]) != (exp["stability"], exp["on_hull"]):
            return f"seed {k}'s stability or hull flag"
    return ""


def main(argv: list[str]) -> int:
    check = "--check" in argv
    status = 0
    for path in sorted(HERE.glob("*.json")):
        entry = catalogue(path)
        out = HERE / "golden" / f"{path.stem}.seeds.json"
        text = json.dumps(entry, indent=1) + "\n"
        if check:
            why = _differs(entry, json.loads(out.read_text())) if out.exists() else "no such file"
            if why:
                print(f"{out.name}: differs from the current analysis ({why})")
                status = 1
        else:
            out.write_text(text)
            print(f"{out.name}: {len(entry['seeds'])} minima and saddles, counts {entry['counts']}")
    return status


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
