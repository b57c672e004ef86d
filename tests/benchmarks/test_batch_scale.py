"""The --scale run's own design is cheap by construction: no part of its catalogue fits it.

(No timings here: the CPU per part is what ``python -m benchmarks.batch --scale N`` reports.)
"""

from __future__ import annotations

import glob
from pathlib import Path

from benchmarks.batch import SCALE_DESIGN, scale_design
from graspcore.batch.rows import part_rows
from graspcore.batch.synthetic import write_cheap_catalogue

QUALITY = (
    "best_reachable_safe_range",
    "best_reachable_epsilon_l1",
    "best_reachable_p_hold",
    "best_reachable_icr_halfwidth",
    "max_reachable_p_hold",
)


def test_no_cheap_part_fits_the_scale_design_yet_each_is_analysed(tmp_path: Path) -> None:
    d = scale_design()
    assert (d.finger, d.gripper.max_opening, d.mu) == ("plates", SCALE_DESIGN["max_opening"], SCALE_DESIGN["mu"])
    write_cheap_catalogue(str(tmp_path), 12, seed=5)
    files = sorted(glob.glob(str(tmp_path / "*" / "*.json")))
    assert len(files) == 12
    for f in files:
        (row,) = part_rows(f, f, (d,), "s", 16)
        assert row["error"] is None, row["error"]
        # the analysis ran on the part itself (plates: no disc offset) and found seeds
        assert row["analysed_on"] == "part" and row["n_seeds"] > 0
        assert row["n_type1"] + row["n_type2_min"] >= 1
        assert 0.0 < row["fc_fraction"] < 1.0
        # nothing reachable: the reason is the opening, and no quality column was computed
        assert row["n_reachable"] == 0
        assert "more than the gripper's 10.0 mm" in row["best_reachable_reason"]
        assert all(row[c] is None for c in QUALITY)
