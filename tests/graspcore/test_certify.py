"""Certified seeds (graspcore.certify): proofs in ball arithmetic, and the independent verifier."""

from __future__ import annotations

import copy
import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from graspcore.analysis import Analysis, analyze
from graspcore.certify import Certificate, certify
from graspcore.certify.verify import verify
from graspcore.cli import main
from graspcore.contour import Contour, fit_points
from graspcore.errors import ContourError
from graspcore.formats import load_contour
from graspcore.morph import Blend

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def _in(s: np.ndarray, x: float, big_l: float) -> bool:
    """x (mod L) lies in the arc-length interval s = [lo, hi] (hi may pass L)."""
    return any(s[0] <= x + k * big_l <= s[1] for k in (-1, 0, 1))


def _seed_in_box(box: Any, seed_s: np.ndarray, big_l: float) -> bool:
    return any(_in(box.s[0], a, big_l) and _in(box.s[1], b, big_l) for a, b in (seed_s, seed_s[::-1]))


@pytest.fixture(scope="module")
def ellipse() -> tuple[Analysis, Certificate]:
    a = analyze(load_contour(SAMPLES / "ellipse.json"))
    return a, a.certify(("1",))


def test_ellipse_type1_four_roots_at_the_axes_in_closed_form(ellipse: tuple[Analysis, Certificate]) -> None:
    """The ellipse sample's control polygon is symmetric about both axes, so its double normals
    are the axes exactly: s = 0, L/4 (minor), L/2, 3L/4; two roots each, one per finger order."""
    a, cert = ellipse
    big_l = a.contour.perimeter
    assert cert.complete and cert.unknown == 0
    unique = [b for b in cert.boxes if b.status == "unique"]
    assert len(unique) == 4 and cert.excluded == cert.leaves - 4
    axes = [(0.0, 0.5), (0.25, 0.75), (0.5, 0.0), (0.75, 0.25)]
    for f1, f2 in axes:
        hits = [b for b in unique if _in(b.s[0], f1 * big_l, big_l) and _in(b.s[1], f2 * big_l, big_l)]
        assert len(hits) == 1, (f1, f2)
    for b in unique:
        assert float(np.max(b.s[:, 1] - b.s[:, 0])) <= 1e-9 * big_l
    # every type 1 seed sits in a unique box, and the box names it
    for i, sd in enumerate(a.seeds):
        if sd.type == "1":
            boxes = [b for b in unique if b.seed == i]
            assert len(boxes) == 2 and all(_seed_in_box(b, np.asarray(sd.grasp.s), big_l) for b in boxes)
    assert cert.certified_seeds == {i for i, sd in enumerate(a.seeds) if sd.type == "1"}


def test_verifier_accepts_and_rejects_tampered_certificates(ellipse: tuple[Analysis, Certificate]) -> None:
    a, cert = ellipse
    data = a.to_dict()
    data["certificate"] = cert.to_dict()
    rep = verify(data)
    assert rep.ok, rep.problems
    assert rep.unique_checked == 4
    # a root's box dropped: the verifier's own cover finds the root outside every listed box
    dropped = copy.deepcopy(data)
    dropped["certificate"]["boxes"].pop(0)
    rep = verify(dropped)
    assert not rep.ok and any("outside every listed box" in p for p in rep.problems)
    # a box moved off its root by 1e-6 of the perimeter
    moved = copy.deepcopy(data)
    box = moved["certificate"]["boxes"][1]["s"]
    box[0] = [x + 1e-6 * a.contour.perimeter for x in box[0]]
    assert not verify(moved).ok
    # a box naming the wrong seed
    wrong = copy.deepcopy(data)
    bx = wrong["certificate"]["boxes"][0]
    bx["seed"] = next(i for i, sd in enumerate(a.seeds) if sd.type == "1" and i != bx["seed"])
    assert not verify(wrong).ok
    # complete claimed over an unknown box
    claimed = copy.deepcopy(data)
    claimed["certificate"]["boxes"].append({"system": "1", "s": [[0.0, 0.001], [0.1, 0.101]], "status": "unknown"})
    claimed["certificate"]["unknown"] = 1
    rep = verify(claimed)
    assert not rep.ok and any("complete is claimed" in p for p in rep.problems)


def test_kidney_type1_complete_and_every_seed_in_its_box() -> None:
    """A non-convex contour (concave side): all type 1 roots, feasible or not, in unique boxes."""
    a = analyze(load_contour(SAMPLES / "kidney.json"))
    cert = a.certify(("1",))
    big_l = a.contour.perimeter
    assert cert.complete
    seeds = [i for i, sd in enumerate(a.seeds) if sd.type == "1"]
    assert cert.certified_seeds == set(seeds)
    for b in cert.boxes:
        if b.seed is not None:
            assert _seed_in_box(b, np.asarray(a.seeds[b.seed].grasp.s), big_l)
    n_unique = sum(b.status == "unique" for b in cert.boxes)
    assert n_unique % 2 == 0 and n_unique >= 2 * len(seeds)  # both finger orders; some roots pull


def _lobed_blend() -> Blend:
    """The morph tests' ellipse blended into three lobes (generic folds)."""
    t = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    a = fit_points(np.c_[0.06 * np.cos(t), 0.04 * np.sin(t)], n_control=32).contour
    p = np.asarray(a.control_points)
    ang = np.arctan2(p[:, 1], p[:, 0])
    return Blend(a, Contour.from_control_points(p * (1 + 0.12 * np.cos(3 * ang + 0.7))[:, None]))


# the 2a birth of trace_morph(_lobed_blend()) (a corner fold, on the knot line u2 = 24/32)
FOLD_LAM = 0.8219272923428556
FOLD_U = np.array([0.17001167, 0.75])


def _near_fold(box: Any, n: int) -> bool:
    g = np.mod(box.g.mean(axis=1) / n, 1.0)
    return any(float(np.max(np.abs(((g - u) + 0.5) % 1.0 - 0.5))) < 2e-3 for u in (FOLD_U, FOLD_U[::-1]))


def test_fold_of_a_morph_is_unknown_at_the_fold_and_unique_either_side() -> None:
    blend = _lobed_blend()
    got = {}
    for lam in (FOLD_LAM - 2e-3, FOLD_LAM, FOLD_LAM + 2e-3):
        c = blend.contour(lam)
        seeds = analyze(c).seeds
        got[lam] = (c, certify(c, seeds, ("2a",)))
    c, at = got[FOLD_LAM]
    assert not at.complete
    near = [b for b in at.boxes if _near_fold(b, c.n_control)]
    assert near and all(b.status == "unknown" and "singular Jacobian" in b.reason for b in near)
    c, below = got[FOLD_LAM - 2e-3]
    assert below.complete and not any(_near_fold(b, c.n_control) for b in below.boxes)
    c, above = got[FOLD_LAM + 2e-3]
    assert above.complete
    born = [b for b in above.boxes if _near_fold(b, c.n_control)]
    assert len(born) == 4 and all(b.status == "unique" and b.seed is not None for b in born)  # 2 roots x 2 orders
    assert {seeds[b.seed].kind for b in born if b.seed is not None} == {"min", "saddle"}


def test_cli_certify_then_verify(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cert.json"
    assert main(["analyze", str(SAMPLES / "ellipse.json"), "--certify", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "proven complete" in text and "   0*" in text
    cert = json.loads(out.read_text())["certificate"]
    assert set(cert) >= {"complete", "boxes", "leaves", "excluded", "unknown", "seconds"}
    assert cert["complete"] is True and {b["status"] for b in cert["boxes"]} == {"unique"}
    assert main(["verify-certificate", str(out)]) == 0
    assert "certificate verified" in capsys.readouterr().out
    data = json.loads(out.read_text())
    data["certificate"]["boxes"] = data["certificate"]["boxes"][1:]
    out.write_text(json.dumps(data))
    assert main(["verify-certificate", str(out)]) == 1
    assert "REJECTED" in capsys.readouterr().out


def _rectangle(w: float = 0.08, h: float = 0.04) -> Contour:
    pts = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
    rows = []
    for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1], strict=True):
        rows.append([0, x0, x1 - x0, 0, 0, 0, 0, y0, y1 - y0, 0, 0, 0, 0, 0])
    return Contour.from_pieces(rows)


def test_rectangle_type1_in_closed_form_two_families_and_two_diagonals() -> None:
    """4 lines, 4 convex corners: the two families of parallel faces (each in both finger
    orders, spanning the whole faces) and the two diagonals (corner to corner, both orders)."""
    c = _rectangle()
    a = analyze(c)
    cert = a.certify(("1",))
    assert cert.complete and cert.unknown == 0 and cert.families == 4
    big_l = c.perimeter  # 0.24: bottom s in [0, .08], right [.08, .12], top [.12, .2], left [.2, .24]
    fam = sorted((b for b in cert.boxes if b.status == "family"), key=lambda b: (b.s[0, 0], b.s[1, 0]))
    assert len(fam) == 4 and {b.family for b in fam} == {"edges"}
    got = sorted(
        tuple(sorted(tuple((np.round(np.asarray(e) % big_l, 12) % big_l).tolist()) for e in np.asarray(b.extent)))
        for b in fam
    )
    # bottom x = s1 faces top x = 0.2 - s2; right y = s1 - 0.08 faces left y = 0.24 - s2
    want = sorted(
        [
            ((0.0, 0.2), (0.08, 0.12)),
            ((0.08, 0.24), (0.12, 0.2)),
            ((0.12, 0.08), (0.2, 0.0)),
            ((0.2, 0.12), (0.24, 0.08)),
        ]
    )
    want = sorted(
        tuple(sorted((round(x % big_l, 12) % big_l, round(y % big_l, 12) % big_l) for x, y in f)) for f in want
    )
    np.testing.assert_allclose(np.array(got), np.array(want), atol=1e-12)
    uniq = [b for b in cert.boxes if b.status == "unique"]
    assert len(uniq) == 4 and all(b.corner == (True, True) for b in uniq)
    corners = {0.0, 0.08, 0.12, 0.2}
    for b in uniq:
        s1, s2 = (float(np.mean(b.s[i])) % big_l for i in range(2))
        assert min(abs(s1 - x) for x in corners) < 1e-12 and abs(abs(s1 - s2) - 0.12) < 1e-12  # opposite corners
        assert float(np.max(b.s[:, 1] - b.s[:, 0])) <= 1e-9 * big_l
    assert cert.certified_seeds == set(range(len(a.seeds)))


@pytest.mark.parametrize(
    ("name", "unique", "families"),
    [("hex_nut.dxf", 6, 6), ("slot.dxf", 2, 2), ("gear20.dxf", 640, 40)],
)
def test_cad_parts_of_lines_and_arcs_complete(name: str, unique: int, families: int) -> None:
    """Type 1 on DXF parts: the hex nut's 3 face families and 3 long diagonals, the slot's
    family and axis, the 20-tooth gear's 20 concentric-arc families and 280 corner grasps (and
    the roots a finger would pull at), each in both finger orders; every seed certified."""
    a = analyze(load_contour(SAMPLES / "cad" / name))
    cert = a.certify(("1",))
    assert cert.complete and cert.unknown == 0
    assert sum(b.status == "unique" for b in cert.boxes) == unique
    assert sum(b.status == "family" for b in cert.boxes) == families
    held = {b.seed for b in cert.boxes if b.seed is not None}
    assert held == set(range(len(a.seeds)))
    big_l = a.contour.perimeter
    for b in cert.boxes:
        if b.status == "unique":
            assert float(np.max(b.s[:, 1] - b.s[:, 0])) <= 1e-9 * big_l
            if b.seed is not None:
                assert _seed_in_box(b, np.asarray(a.seeds[b.seed].grasp.s), big_l)


def test_piecewise_type2_degenerate_cells_and_bad_systems_are_refused() -> None:
    """Type 2 on the rectangle: G ≡ 0 on two lines, so every 2s cell is a degenerate family
    (16), and 2a keeps the 8 parallel cells (r1' x r2' = d1 x d2 ≠ 0 excludes the others);
    the slot's line-arc and arc-arc cells go through branch and prune, no root outside the band."""
    cert = certify(_rectangle(), (), ("2s", "2a"))
    assert cert.complete and cert.unknown == 0
    kinds = Counter((b.system, b.status, b.family) for b in cert.boxes)
    assert kinds == {("2s", "family", "degenerate"): 16, ("2a", "family", "degenerate"): 8}
    assert cert.excluded == 8 and cert.leaves == 32
    slot = analyze(load_contour(SAMPLES / "cad" / "slot.dxf"))
    c2 = slot.certify(("2s", "2a"))
    assert c2.complete and c2.unknown == 0 and not any(b.status == "unique" for b in c2.boxes)
    data = slot.to_dict()
    data["certificate"] = c2.to_dict()
    assert verify(data).ok
    # type 1: the verifier's own cover of the cells finds the axis root when its box is dropped
    data["certificate"] = slot.certify(("1",)).to_dict()
    assert verify(data).ok
    dropped = copy.deepcopy(data)
    dropped["certificate"]["boxes"] = [b for b in dropped["certificate"]["boxes"] if b["status"] != "unique"][:]
    rep = verify(dropped)
    assert not rep.ok and any("outside every listed box" in p for p in rep.problems)
    with pytest.raises(ContourError, match="unknown seed systems"):
        certify(load_contour(SAMPLES / "ellipse.json"), (), ("3",))


def _cubic_row(
    p0: tuple[float, float], p1: tuple[float, float], p2: tuple[float, float], p3: tuple[float, float]
) -> list[float]:
    b = np.array([p0, p1, p2, p3], dtype=np.float64)
    a = [b[0], 3 * (b[1] - b[0]), 3 * (b[2] - 2 * b[1] + b[0]), b[3] - 3 * b[2] + 3 * b[1] - b[0]]
    return [0, *(float(x[0]) for x in a), 0, 0, *(float(x[1]) for x in a), 0, 0, 0]


def test_a_bezier_piece_by_branch_and_prune_and_its_corners_by_1d_krawczyk() -> None:
    """A 40 mm square whose top is a cubic bulge (symmetric about x = 20 mm): the double normal
    x = 20 mm from the bottom line to the cubic's middle (t = 1/2 on both: the cells are cut at
    1/π so no bisection lands on it), the family of the two sides, and the bottom corners'
    normals to the cubic; complete for 1, 2s and 2a, and verified."""
    rows = [
        [0, 0.0, 0.04, 0, 0, 0, 0, 0.0, 0.0, 0, 0, 0, 0, 0],
        [0, 0.04, 0.0, 0, 0, 0, 0, 0.0, 0.04, 0, 0, 0, 0, 0],
        _cubic_row((0.04, 0.04), (0.03, 0.055), (0.01, 0.055), (0.0, 0.04)),
        [0, 0.0, 0.0, 0, 0, 0, 0, 0.04, -0.04, 0, 0, 0, 0, 0],
    ]
    a = analyze(Contour.from_pieces(rows))
    cert = a.certify()
    assert cert.complete and cert.certified_seeds == set(range(len(a.seeds)))
    uniq = [b for b in cert.boxes if b.system == "1" and b.status == "unique"]
    assert len(uniq) == 6 and sum(b.family == "edges" for b in cert.boxes) == 2
    mid = [b for b in uniq if not any(b.corner)]
    assert len(mid) == 2 and all(np.allclose(b.g.mean(axis=1) % 1.0, 0.5, atol=1e-12) for b in mid)
    data = a.to_dict()
    data["certificate"] = cert.to_dict()
    rep = verify(data)
    assert rep.ok, rep.problems


def fam_of(boxes: list[dict[str, Any]]) -> dict[str, Any]:
    return next(b for b in boxes if b["status"] == "family")


@pytest.mark.parametrize("which", ["rectangle", "hex_nut.dxf"])
def test_verifier_on_piecewise_certificates(which: str) -> None:
    """The piecewise verifier re-proves every box with its own ball tests, and rejects a
    moved corner box, a family cut short, a family dropped and a box naming the wrong seed."""
    c = _rectangle() if which == "rectangle" else load_contour(SAMPLES / "cad" / which)
    a = analyze(c)
    data = a.to_dict()
    data["certificate"] = a.certify(("1",)).to_dict()
    rep = verify(data)
    assert rep.ok, rep.problems
    assert rep.unique_checked == sum(b["status"] == "unique" for b in data["certificate"]["boxes"])
    big_l = c.perimeter
    boxes = data["certificate"]["boxes"]
    moved = copy.deepcopy(data)
    bx = next(b for b in moved["certificate"]["boxes"] if b["status"] == "unique")
    bx["s"][1] = [x + 1e-3 * big_l for x in bx["s"][1]]
    assert not verify(moved).ok
    short = copy.deepcopy(data)
    fam = next(b for b in short["certificate"]["boxes"] if b["status"] == "family")
    e = np.asarray(fam["extent"])
    fam["extent"] = [e[0].tolist(), (0.5 * (e[0] + e[1])).tolist()]
    assert not verify(short).ok
    # a family box dropped: its cell of parallel lines is decided at its corners, not skipped
    dropped = copy.deepcopy(data)
    dropped["certificate"]["boxes"] = [b for b in boxes if b is not fam_of(boxes)]
    rep = verify(dropped)
    assert not rep.ok and any("no family box lists it" in p for p in rep.problems)
    wrong = copy.deepcopy(data)
    i = next(k for k, b in enumerate(boxes) if b["seed"] is not None)
    others = [b["seed"] for b in boxes if b["seed"] is not None and b["seed"] != boxes[i]["seed"]]
    wrong["certificate"]["boxes"][i]["seed"] = others[0]
    assert not verify(wrong).ok


def test_mirror_pairs_carry_the_symmetric_field_and_unknown_boxes_on_them_say_so() -> None:
    """A mirror-symmetric control polygon (P_{k-i} = σ P_i) has σ r(g) = r(c - g), c = k - 2:
    on the line g1 + g2 = c the symmetric field vanishes (to rounding) at every point; an
    unknown 2s box meeting it gives that reason."""
    from graspcore.certify import _mirror_reasons
    from graspcore.certify.balls import SplineBalls
    from graspcore.certify.solver import Leaf
    from graspcore.certify.symmetry import mirror_lines
    from graspcore.certify.systems import system

    screw = load_contour(SAMPLES / "screwdriver.json")
    assert mirror_lines(screw) == [0.0]
    assert mirror_lines(load_contour(SAMPLES / "ellipse.json")) == [0.0, 32.0]  # both axes
    assert mirror_lines(load_contour(SAMPLES / "kidney.json")) == []
    n = screw.n_control
    balls = SplineBalls(np.asarray(screw.control_points).tolist(), screw.degree)
    on_line, off_line = [], []
    for g in np.linspace(0.37, n - 0.2, 7):
        for q, out in ((n - g, on_line), (n - g + 0.5, off_line)):
            f = system("2s", balls.jets(g, g, 3), balls.jets(q, q, 3))
            out.append([abs(float(x.mid())) for x in f])
    # the symmetric field at rounding on the line, against its size half a span off it
    assert max(x[0] for x in on_line) < 1e-9 * max(x[0] for x in off_line)
    on = Leaf("2s", "unknown", (23.0, 23.01, 24.99, 25.0), (23.0, 23.01, 24.99, 25.0), "singular")
    off = Leaf("2s", "unknown", (10.0, 10.01, 20.0, 20.01), (10.0, 10.01, 20.0, 20.01), "singular")
    got = _mirror_reasons(screw, [on, off])
    assert got[0].reason.startswith("on the mirror pairs g1 + g2 = 0") and got[1].reason == "singular"
