"""The CAD catalogue in samples/cad: rebuilt byte for byte by its script, and every part analysed
as read (no warning: pytest turns warnings into errors) with the seeds its geometry implies."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from graspcore.analysis import analyze
from graspcore.families import CornerSeed, FamilySeed
from graspcore.formats import load_contour

CAD = Path(__file__).resolve().parents[1] / "samples" / "cad"
PARTS = sorted(p for p in CAD.iterdir() if p.suffix in (".dxf", ".svg", ".csv") and "360" not in p.name)


def test_make_cad_check_matches_the_files() -> None:
    done = subprocess.run([sys.executable, str(CAD / "make_cad.py"), "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("path", PARTS, ids=[p.name for p in PARTS])
def test_every_part_analyses(path: Path) -> None:
    a = analyze(load_contour(path), grid=128)
    assert a.seeds, path.name
    assert all(math.isfinite(sd.grasp.friction) for sd in a.seeds)


def test_hex_nut_has_three_face_families_and_three_diagonals() -> None:
    c = load_contour(CAD / "hex_nut.dxf")
    assert c.perimeter == pytest.approx(6 * 0.019 / math.sqrt(3), rel=1e-12)
    a = analyze(c, grid=128)
    assert sum(isinstance(sd, FamilySeed) for sd in a.seeds) == 3
    assert sum(isinstance(sd, CornerSeed) for sd in a.seeds) == 3
    assert all(sd.grasp.friction == pytest.approx(0.0, abs=1e-12) for sd in a.seeds)
