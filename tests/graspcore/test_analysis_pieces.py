"""Analysis of exact piecewise contours: families once, corner seeds, no spray, hull flags."""

from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path as FsPath

import numpy as np
import pytest

from graspcore.analysis import analyze
from graspcore.cli import main
from graspcore.families import CornerSeed, FamilySeed, finger_offset
from graspcore.path import Path

RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]


def _ngon(n: int, r: float = 0.03) -> Path:
    return Path.polygon([[r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)] for k in range(n)])


def _kinds(an) -> Counter:
    return Counter(type(sd).__name__ for sd in an.seeds)


def test_rectangle_two_families_two_diagonals_nothing_else() -> None:
    an = analyze(Path.polygon(RECT).to_contour())
    assert _kinds(an) == Counter({"FamilySeed": 2, "CornerSeed": 2})
    fams = sorted((sd for sd in an.seeds if isinstance(sd, FamilySeed)), key=lambda sd: sd.extent[0, 0])
    # bottom-top: s1 along the bottom 0 .. 0.08, s2 along the top 0.20 .. 0.12 (arc length from (0, 0))
    assert np.allclose(fams[0].extent, [[0.0, 0.2], [0.08, 0.12]], rtol=0, atol=1e-15)
    # right-left: s1 0.08 .. 0.12 on the right side, s2 0.24 (= 0) .. 0.20 on the left
    assert np.allclose(np.mod(fams[1].extent, 0.24), [[0.08, 0.0], [0.12, 0.2]], rtol=0, atol=1e-15)
    for f in fams:
        assert f.grasp.friction == pytest.approx(0.0, abs=1e-15)
        assert f.stability == "stable" and f.on_hull
    # the representatives pass through the centroid
    mids = sorted(tuple(np.round(f.grasp.points.mean(axis=0), 12)) for f in fams)
    assert mids == [(0.04, 0.02), (0.04, 0.02)]
    corners = [sd for sd in an.seeds if isinstance(sd, CornerSeed)]
    assert all(sd.at_corner == (True, True) and sd.stability == "unstable" for sd in corners)
    assert sorted(sd.grasp.length for sd in corners) == pytest.approx([math.hypot(0.08, 0.04)] * 2)


def test_regular_hexagon_three_families() -> None:
    an = analyze(_ngon(6).to_contour())
    assert _kinds(an) == Counter({"FamilySeed": 3, "CornerSeed": 3})


@pytest.mark.parametrize("n", [5, 7])
def test_odd_ngon_corner_seeds_only(n: int) -> None:
    an = analyze(_ngon(n).to_contour())
    assert _kinds(an) == Counter({"CornerSeed": 2 * n})
    assert all(sd.on_hull for sd in an.seeds)


def test_slot_one_family_and_its_axis() -> None:
    an = analyze(Path.slot(0.05, 0.01).to_contour())
    assert _kinds(an) == Counter({"FamilySeed": 1, "Seed": 1})
    axis = next(sd for sd in an.seeds if not isinstance(sd, FamilySeed))
    assert axis.type == "1" and axis.grasp.length == pytest.approx(0.07, rel=1e-14)
    assert axis.stability == "unstable"  # the long axis: P is a maximum


def test_rounded_rectangle() -> None:
    an = analyze(Path.rounded_polygon(RECT, 0.003).to_contour())
    assert _kinds(an) == Counter({"FamilySeed": 2, "Seed": 2})
    diag = [sd for sd in an.seeds if not isinstance(sd, FamilySeed)]
    assert all(sd.type == "1" and sd.grasp.friction < 1e-12 for sd in diag)


def test_l_shape_with_concave_corner() -> None:
    path = Path.polygon([[0, 0], [0.06, 0], [0.06, 0.02], [0.02, 0.02], [0.02, 0.05], [0, 0.05]])
    an = analyze(path.to_contour())
    assert _kinds(an) == Counter({"FamilySeed": 4, "CornerSeed": 3})
    assert len(an.seeds) < 20


def test_disc_fingers_see_the_offset() -> None:
    contour = Path.polygon(RECT).to_contour()
    an = analyze(finger_offset(contour, 0.005))
    assert _kinds(an) == Counter({"FamilySeed": 2, "Seed": 2})
    fams = [sd for sd in an.seeds if isinstance(sd, FamilySeed)]
    # the chord runs between the contacts on the part (the disc centres are 2R further apart)
    assert sorted(round(sd.grasp.length, 12) for sd in fams) == [0.04, 0.08]
    centres = sorted(round(float(np.hypot(*(sd.grasp.points[1] - sd.grasp.points[0]))), 12) for sd in fams)
    assert centres == [0.05, 0.09]


def test_cli_rectangle_from_four_points(tmp_path: FsPath, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "rect.csv"
    src.write_text("x,y\n0,0\n0.08,0\n0.08,0.04\n0,0.04\n")
    out = tmp_path / "rect.json"
    assert main(["analyze", str(src), "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert table.count(" family ") == 2
    data = json.loads(out.read_text())
    fams = [sd for sd in data["seeds"] if sd["kind"] == "family"]
    assert len(fams) == 2 and all(sd["type"] == "1" and len(sd["extent"]) == 2 for sd in fams)
    assert len(data["seeds"]) < 20


def test_cli_hexagon_and_finger_radius(tmp_path: FsPath, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "hex.json"
    verts = [[0.03 * math.cos(k * math.pi / 3), 0.03 * math.sin(k * math.pi / 3)] for k in range(6)]
    src.write_text(json.dumps({"kind": "polygon", "vertices": verts}))
    assert main(["analyze", str(src)]) == 0
    assert capsys.readouterr().out.count(" family ") == 3
    assert main(["analyze", str(src), "--finger-radius", "0.004"]) == 0
    assert capsys.readouterr().out.count(" family ") == 3
    assert main(["analyze", str(src), "--finger-radius", "-1"]) == 2
    assert "finger radius" in capsys.readouterr().err


def test_degenerate_curve_sets_are_bands_not_grid_noise() -> None:
    an = analyze(Path.slot(0.05, 0.01).to_contour())
    # each cap against itself and against the other cap lies on one circle: α1 ≡ α2 and det J ≡ 0;
    # the two sides are antiparallel lines: n1 × n2 ≡ 0 (and det J ≡ 0) between them
    blocks = {b[0] for b in an.curves.degenerate}
    assert blocks == {"symmetry", "critical", "anti_symmetry"}
    for name in ("symmetry", "critical", "anti_symmetry"):
        for poly in an.curves.by_name(name):
            for b in (b for b in an.curves.degenerate if b[0] == name):
                inside = (poly[:, 0] > b[1]) & (poly[:, 0] < b[2]) & (poly[:, 1] > b[3]) & (poly[:, 1] < b[4])
                assert not inside.any()
    circle = analyze(Path.circle(0.02).to_contour())
    assert circle.curves.symmetry == () and circle.curves.critical == ()
    rect = analyze(Path.polygon(RECT).to_contour())
    assert rect.curves.critical == ()


def test_photographed_box_becomes_lines() -> None:
    from graspcore.capture import capture
    from graspcore.families import path_of
    from graspcore.path import Line

    img = np.full((300, 400, 3), 230, np.uint8)
    img[80:221, 60:341] = 40
    contour = capture(img, scale=2e-4).exact_contour()
    segs = path_of(contour).segments
    assert all(isinstance(s, Line) for s in segs) and len(segs) <= 8
    an = analyze(contour)
    assert sum(isinstance(sd, FamilySeed) for sd in an.seeds) == 2
    assert len(an.seeds) < 30


def test_morph_refuses_mixed_kinds() -> None:
    from graspcore.errors import ContourError
    from graspcore.morph import make_blend

    rect = Path.polygon(RECT).to_contour()
    with pytest.raises(ContourError, match="one kind") as info:
        make_blend(rect, Path.slot(0.05, 0.01).to_contour())
    assert "\n" not in str(info.value)
    other = Path.polygon([[0, 0], [0.07, 0], [0.08, 0.05], [0, 0.04]]).to_contour()
    assert make_blend(rect, other).a is rect


def test_analyze_pauses_the_garbage_collector_and_restores_it() -> None:
    """The collector is off while an analysis runs and back on after it, also after an error;
    left off if it was off."""
    import gc

    from graspcore.analysis import gc_paused

    seen = []

    @gc_paused
    def probe(fail: bool) -> None:
        seen.append(gc.isenabled())
        if fail:
            raise ValueError("boom")

    assert gc.isenabled()
    probe(False)
    with pytest.raises(ValueError, match="boom"):
        probe(True)
    assert seen == [False, False] and gc.isenabled()
    gc.disable()
    try:
        probe(False)
        assert not gc.isenabled()
    finally:
        gc.enable()
