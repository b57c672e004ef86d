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


def main(argv: list[str]) -> int:
    check = "--check" in argv
    status = 0
    for path in sorted(HERE.glob("*.json")):
        entry = catalogue(path)
        out = HERE / "golden" / f"{path.stem}.seeds.json"
        text = json.dumps(entry, indent=1) + "\n"
        if check:
            if not out.exists() or out.read_text() != text:
                print(f"{out.name}: differs from the current analysis")
                status = 1
        else:
            out.write_text(text)
            print(f"{out.name}: {len(entry['seeds'])} minima and saddles, counts {entry['counts']}")
    return status


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
