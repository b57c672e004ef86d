"""Catalogue run pieces without a cluster: gripper specs, part discovery, rows, fc_fraction."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from graspcore.analysis import analyze, analyze_fingers
from graspcore.batch.discover import discover, expand
from graspcore.batch.rows import COLUMN_NAMES, design_row, fc_fraction, parse_part, part_rows
from graspcore.batch.spec import SpecError, load_spec, load_specs, spec_from_dict
from graspcore.batch.synthetic import random_contour
from graspcore.cspace import friction_map
from graspcore.errors import ContourError
from graspcore.formats import contour_to_json, load_contour
from graspcore.grasp import fields_at

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
THIN = {"finger": "thin", "radius": 0.004, "max_opening": 0.1, "stroke": 0.045, "clearance": 0.01, "mu": 0.3}


def test_spec_reads_the_shipped_designs() -> None:
    a = load_spec(SAMPLES / "grippers" / "thin_4mm.json")
    b = load_spec(SAMPLES / "grippers" / "plates_30mm.json")
    assert (a.name, a.gripper.finger, a.gripper.radius, a.mu, a.force) == ("thin_4mm", "thin", 0.004, 0.3, 10.0)
    assert (b.name, b.gripper.finger, b.gripper.plate_width, b.mu) == ("plates_30mm", "plates", 0.03, 0.5)
    assert a.sha256 != b.sha256 and len(a.sha256) == 64


def test_spec_hash_follows_the_content_not_the_name() -> None:
    assert spec_from_dict("a", THIN).sha256 == spec_from_dict("b", dict(THIN)).sha256
    assert spec_from_dict("a", THIN).sha256 != spec_from_dict("a", THIN | {"radius": 0.005}).sha256


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ([], "JSON object"),
        ({"mu": 0.3}, "'finger' is required"),
        ({"finger": "thin"}, "'mu' is required"),
        ({"finger": "claw", "mu": 0.3}, "'finger' must be one of"),
        (THIN | {"raduis": 0.004}, "unknown key 'raduis'"),
        (THIN | {"mu": -1}, "'mu' must be a positive"),
        (THIN | {"mu": True}, "'mu' must be a finite number"),
        (THIN | {"radius": "4mm"}, "'radius' must be a finite number"),
        (THIN | {"radius": 0.0}, "radius must be a positive length"),
        (THIN | {"force": 0}, "'force' must be a positive"),
        (THIN | {"stroke": 0.2}, "closes beyond zero"),
    ],
)
def test_bad_specs_give_one_line(doc: object, needle: str) -> None:
    with pytest.raises(SpecError) as err:
        spec_from_dict("x", doc, where="x.json")
    msg = str(err.value)
    assert needle in msg and "\n" not in msg and msg.startswith("x.json: ")


def test_spec_files(tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text("{nope")
    with pytest.raises(SpecError, match=r"bad.json: not valid JSON"):
        load_spec(tmp_path / "bad.json")
    with pytest.raises(SpecError, match="cannot read gripper spec"):
        load_spec(tmp_path / "missing.json")
    (tmp_path / "d1").mkdir()
    (tmp_path / "d2").mkdir()
    for d in ("d1", "d2"):
        (tmp_path / d / "same.json").write_text(json.dumps(THIN))
    with pytest.raises(SpecError, match="both named 'same'"):
        load_specs([str(tmp_path / "d1" / "same.json"), str(tmp_path / "d2" / "same.json")])


def test_discovery_of_files_folders_and_globs(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / ".hidden").mkdir()
    (tmp_path / "_report").mkdir()
    for name in ("a.json", "b.svg", "sub/c.csv", "sub/d.npy", "e.dxf", "notes.md", ".hidden/x.json", "_report/y.json"):
        (tmp_path / name).write_text("x")
    found = expand([str(tmp_path)])
    rel = [str(Path(p).relative_to(tmp_path)) for p in found]
    assert rel == ["a.json", "b.svg", "e.dxf", "sub/c.csv", "sub/d.npy"]
    # a glob, an explicit file of any extension, a missing name, and duplicates once
    got = expand([str(tmp_path / "*.json"), str(tmp_path / "notes.md"), str(tmp_path / "a.json"), "nope.json"])
    assert got == [str(tmp_path / "a.json"), str(tmp_path / "notes.md"), "nope.json"]
    refs = discover([str(tmp_path / "a.json"), "nope.json"])
    assert refs[0].sha256 is not None and len(refs[0].sha256) == 64 and refs[1].sha256 is None


def test_rows_of_a_sample_and_of_bad_parts(tmp_path: Path) -> None:
    d = (load_spec(SAMPLES / "grippers" / "thin_4mm.json"), load_spec(SAMPLES / "grippers" / "plates_30mm.json"))
    rows = part_rows("kidney", str(SAMPLES / "kidney.json"), d, "s", 128)
    assert [r["design"] for r in rows] == ["thin_4mm", "plates_30mm"]
    for r in rows:
        assert set(r) == set(COLUMN_NAMES)
        assert r["error"] is None and r["n_type1"] >= 2 and r["n_reachable"] >= 1
        assert r["min_mu_to_hold"] <= r["best_reachable_S"] + 1e-12
        lo1, hi1 = r["best_reachable_safe_lo1"], r["best_reachable_safe_hi1"]
        assert lo1 < 0 < hi1 and r["best_reachable_safe_range"] <= min(-lo1, hi1) + 1e-15
        assert 0 < r["fc_fraction"] < 1
    bad = tmp_path / "bad.json"
    bad.write_text('{"kind": "bspline"')
    for p in (bad, tmp_path / "missing.json"):
        rows = part_rows(str(p), str(p), d, "s", 128)
        assert len(rows) == 2 and all(r["error"] and "\n" not in r["error"] for r in rows)
        assert all(r["n_type1"] is None for r in rows)
    assert rows[0]["content_sha256"] is None


def _reference_fraction(contour, mu: float, n: int = 1024) -> float:  # type: ignore[no-untyped-def]
    """S evaluated exactly on the spline at n × n cell centres (half a cell off the nodes)."""
    L = contour.perimeter
    u = contour.u_of_s((np.arange(n) + 0.5) * (L / n))
    s = fields_at(contour, np.repeat(u, n), np.tile(u, n)).friction
    return float(np.mean(s < mu))


@pytest.mark.parametrize("seed", [3, 11])
def test_fc_fraction_does_not_depend_on_the_grid(seed: int) -> None:
    c = random_contour(np.random.default_rng(seed))
    mu = 0.3
    ref = _reference_fraction(c, mu)
    a = analyze(c, grid=256, mu_static=mu)
    got = {n: fc_fraction(c, friction_map(c, n), mu, a.seeds) for n in (64, 128, 256, 512)}
    for n, f in got.items():
        assert abs(f - ref) < 1e-3, (n, f, ref)
    # plain node counting on the coarse grid is off by far more
    naive = float(np.mean(np.asarray(friction_map(c, 64).friction) < mu))
    assert abs(got[64] - ref) < abs(naive - ref) or abs(naive - ref) < 1e-3


def test_fc_fraction_of_a_tiny_region_around_a_seed() -> None:
    """At small μ the regions around the seeds are smaller than a cell: the seed cells are
    sub-sampled, so the fraction is not zero on a coarse grid."""
    c = random_contour(np.random.default_rng(5))
    mu = 0.01
    a = analyze(c, grid=256, mu_static=mu)
    ref = _reference_fraction(c, mu, 2048)
    f = fc_fraction(c, friction_map(c, 32), mu, a.seeds)
    assert ref > 0 and f > 0 and abs(f - ref) < 0.5 * ref + 2e-5


def test_part_rows_match_a_json_round_trip(tmp_path: Path) -> None:
    c = random_contour(np.random.default_rng(2))
    p = tmp_path / "p.json"
    p.write_text(contour_to_json(c))
    d = (spec_from_dict("t", THIN),)
    (row,) = part_rows("p", str(p), d, "s", 256)
    a = analyze_fingers(c, 0.004, grid=256, mu_static=0.3)  # the thin design's 4 mm discs
    assert row["perimeter"] == pytest.approx(a.contour.perimeter, rel=1e-12)
    assert row["n_type1"] == sum(sd.type == "1" for sd in a.seeds)


@pytest.mark.parametrize("seed", [1, 4, 9])
def test_an_analysis_moved_to_another_mu_equals_a_fresh_one(seed: int) -> None:
    from graspcore.batch.rows import at_mu

    c = random_contour(np.random.default_rng(seed))
    moved = at_mu(analyze(c, grid=256, mu_static=0.3), 0.5)
    fresh = analyze(c, grid=256, mu_static=0.5)
    assert moved.mu_static == 0.5 and len(moved.seeds) == len(fresh.seeds)
    for a, b in zip(moved.seeds, fresh.seeds, strict=True):
        assert (a.type, a.kind, a.rank, a.stability, a.mu_static) == (b.type, b.kind, b.rank, b.stability, b.mu_static)
        np.testing.assert_array_equal(a.grasp.u, b.grasp.u)
        np.testing.assert_array_equal(a.safe_interval, b.safe_interval)
        assert a.region_area == b.region_area or (np.isnan(a.region_area) and np.isnan(b.region_area))


def test_worst_first_order() -> None:
    from graspcore.batch.report import worst_first

    def row(part: str, **kw: Any) -> dict[str, Any]:
        base = {"part": part, "design": "d", "mu": 0.3, "error": None, "n_reachable": 1, "min_mu_to_hold": 0.0}
        return base | {"best_reachable_safe_range": 1e-3} | kw

    rows = [
        row("held_wide", best_reachable_safe_range=3e-3),
        row("broken", error="bad"),
        row("held_narrow", best_reachable_safe_range=1e-4),
        row("slippery", min_mu_to_hold=0.4),
        row("unreachable", n_reachable=0, min_mu_to_hold=None),
        row("very_slippery", min_mu_to_hold=0.9),
        row("other", design="e"),
    ]
    order = [r["part"] for r in worst_first(rows, "d")]
    assert order == ["unreachable", "very_slippery", "slippery", "held_narrow", "held_wide", "broken"]


def test_the_report_scans_columns_in_the_same_order(tmp_path: Path) -> None:
    """worst_of on the dataset's columns gives worst_first's order (ties by name, errors out)."""
    from graspcore.batch.report import design_rows, worst_first, worst_of
    from graspcore.batch.store import write_rows

    def row(part: str, **kw: Any) -> dict[str, Any]:
        base = dict.fromkeys(COLUMN_NAMES) | {"part": part, "design": "d", "mu": 0.3, "n_reachable": 1}
        return base | {"min_mu_to_hold": 0.0, "best_reachable_safe_range": 1e-3, "settings": "s"} | kw

    rows = [
        row("held_wide", best_reachable_safe_range=3e-3),
        row("broken", error="bad"),
        row("held_narrow", best_reachable_safe_range=1e-4),
        row("b_tie", best_reachable_safe_range=1e-4),
        row("slippery", min_mu_to_hold=0.4),
        row("no_safe", best_reachable_safe_range=None),
        row("unreachable", n_reachable=0, min_mu_to_hold=None),
        row("very_slippery", min_mu_to_hold=0.9),
        row("unheld", min_mu_to_hold=None),
        row("other", design="e"),
        row("other_settings", settings="t", n_reachable=0),
    ]
    write_rows(str(tmp_path), "a", rows[:5])
    write_rows(str(tmp_path), "b", rows[5:])
    want = [r["part"] for r in worst_first([r for r in rows if r["settings"] == "s"], "d") if r["error"] is None]
    assert want[:3] == ["unreachable", "unheld", "very_slippery"]
    table = design_rows(str(tmp_path), "d", "s")
    assert table.num_rows == 9
    assert [r["part"] for r in worst_of(table, 20)] == want
    assert [r["part"] for r in worst_of(table, 3)] == want[:3]


def test_results_and_report_on_an_fsspec_url() -> None:
    """memory:// (fsspec's in-process store): rows, designs, dedupe and the report never touch a disk."""
    import fsspec

    from graspcore.batch.report import write_report
    from graspcore.batch.store import Current, compact, done_rows, read_designs, read_results, write_designs, write_rows

    out = "memory://graspcore-test/results"
    d = (spec_from_dict("t", THIN),)
    rows = part_rows("kidney", str(SAMPLES / "kidney.json"), d, "s", 96)
    write_rows(out, "k1", rows)
    write_rows(out, "k2", rows)  # a duplicate: compaction keeps one
    write_designs(out, d)
    assert done_rows(out) == {("kidney", "t", rows[0]["content_sha256"], d[0].sha256, "s")}
    current = Current()
    current.add("kidney", "t", rows[0]["content_sha256"], d[0].sha256, "s")
    assert compact(out, current) == (1, 2)  # the duplicate dropped, the two files merged
    assert read_results(out).to_pylist() == rows and read_designs(out) == {"t": d[0]}
    index = write_report(out, ["t"], "s")
    fs = fsspec.filesystem("memory")
    assert "kidney" in fs.cat(index).decode() and fs.exists("/graspcore-test/results/_report/graspable.png")
    fs.rm("/graspcore-test", recursive=True)


def test_a_truncated_result_file_is_removed_and_its_rows_redone(tmp_path: Path) -> None:
    from graspcore.batch.store import done_rows, result_files, write_rows

    d = (spec_from_dict("t", THIN),)
    rows = part_rows("kidney", str(SAMPLES / "kidney.json"), d, "s", 128)
    path = write_rows(str(tmp_path), "k1", rows)
    assert done_rows(str(tmp_path)) == {("kidney", "t", rows[0]["content_sha256"], d[0].sha256, "s")}
    Path(path).write_bytes(Path(path).read_bytes()[:100])
    assert done_rows(str(tmp_path)) == set() and result_files(str(tmp_path)) == []


def _design(name: str, **kw: object) -> Any:
    return spec_from_dict(name, THIN | kw)


def test_thin_designs_are_analysed_on_their_own_offset_as_analyze_does() -> None:
    """A thin design of radius R gets exactly ``analyze_fingers(part, R)`` (the CLI's
    ``analyze --finger-radius R``): one analysis per radius, a second μ reusing it."""
    part = load_contour(SAMPLES / "cad" / "hex_nut.dxf")
    d4, d4b, d6 = _design("r4"), _design("r4b", mu=0.2), _design("r6", radius=0.006)
    plates = load_spec(SAMPLES / "grippers" / "plates_30mm.json")
    rows = part_rows("hex", str(SAMPLES / "cad" / "hex_nut.dxf"), (d4, d4b, d6, plates), "s", 128)
    for r, d in zip(rows, (d4, d4b, d6, plates), strict=True):
        radius = d.gripper.radius if d.gripper.thin else 0.0
        a = analyze_fingers(part, radius, grid=128, mu_static=d.mu)
        assert r["error"] is None
        assert r["analysed_on"] == a.analysed_on == ("part" if radius == 0 else f"offset R={radius:g} m")
        assert r["perimeter"] == pytest.approx(a.contour.perimeter, rel=1e-12)
        minima = a.minima()
        assert r["n_type1"] == sum(sd.type == "1" for sd in a.seeds)
        assert r["best_S"] == pytest.approx(min(sd.friction for sd in minima), abs=1e-12)
        assert r["n_reachable"] >= 1
        best = next(
            sd for sd in minima if (sd.grasp.s == pytest.approx([r["best_reachable_s1"], r["best_reachable_s2"]]))
        )
        iv = best.safe_interval
        assert (r["best_reachable_safe_lo1"], r["best_reachable_safe_hi1"]) == pytest.approx(tuple(iv[0]), rel=1e-9)
        # the contacts on the part: on the hex's faces (apothem 9.5 mm), whatever the finger
        p = np.array(
            [[r["best_reachable_x1"], r["best_reachable_y1"]], [r["best_reachable_x2"], r["best_reachable_y2"]]]
        )
        assert p == pytest.approx(a.contacts(best.grasp), abs=1e-12)
        assert np.hypot(*p.T) == pytest.approx([0.0095, 0.0095], abs=1e-9)
    # the disc analyses are of the offsets: 4 mm and 6 mm give different perimeters, 0 the part's
    per = [r["perimeter"] for r in rows]
    assert per[0] == per[1] and per[0] != per[2] and per[3] == pytest.approx(part.perimeter, rel=1e-12)
    assert per[0] == pytest.approx(part.perimeter + 2 * np.pi * 0.004, rel=1e-9)


def test_a_part_whose_offset_cannot_be_built_gets_an_error_row(monkeypatch: pytest.MonkeyPatch) -> None:
    """The L-bracket's concave fillet (r = 3 mm) takes a 4 mm disc (the offset bridges what the
    disc cannot enter); were its offset refused, the thin row says so (and nothing else), the
    plates row is a full row of the part."""
    import graspcore.families as families

    path = str(SAMPLES / "cad" / "l_bracket.dxf")
    designs = (_design("r4"), _design("r4b", mu=0.2), load_spec(SAMPLES / "grippers" / "plates_30mm.json"))
    rows = part_rows("l", path, designs, "s", 128)
    assert all(r["error"] is None for r in rows)
    assert rows[0]["analysed_on"] == "offset R=0.004 m" and rows[0]["n_type1"] >= 2

    def refuse(contour: object, rho: float) -> object:
        raise ContourError("the offset is refused here")

    monkeypatch.setattr(families, "finger_offset", refuse)
    rows = part_rows("l", path, designs, "s", 128)
    for r in rows[:2]:
        assert r["error"] == "disc fingers of radius 4 mm: the offset is refused here"
        assert all(r[c] is None for c in ("n_type1", "perimeter", "analysed_on", "best_reachable_x1", "fc_fraction"))
    assert rows[2]["error"] is None and rows[2]["analysed_on"] == "part" and rows[2]["n_type1"] >= 2


def test_design_row_of_a_disc_analysis() -> None:
    """The row function itself: contacts p = c - R n on the part, reach checked there."""
    part = load_contour(SAMPLES / "cad" / "slot.dxf")
    d = _design("r4")
    a = analyze_fingers(part, 0.004, grid=128, mu_static=d.mu)
    row = design_row(dict.fromkeys(COLUMN_NAMES), a, d, None)
    assert row["analysed_on"] == "offset R=0.004 m" and row["n_reachable"] >= 1
    best = a.minima()[0]
    assert (row["best_reachable_s1"], row["best_reachable_s2"]) == pytest.approx(tuple(best.grasp.s), abs=1e-12)
    p = a.contacts(best.grasp)
    assert [row["best_reachable_x1"], row["best_reachable_y1"], row["best_reachable_x2"], row["best_reachable_y2"]] == (
        pytest.approx(p.ravel(), abs=1e-12)
    )
    # the contacts lie on the part: its boundary is within round-off of them, the normals too
    on = a.on_part(best.grasp)
    fr = part.frame(on.u, with_s=False, with_dkappa=False)
    assert fr.r == pytest.approx(p, abs=1e-12) and fr.n == pytest.approx(best.grasp.normals, abs=1e-9)
    # the safe range is the offset analysis' own (7.2 mm on the slot's 8 mm flats), not the part's
    assert row["best_reachable_safe_range"] == pytest.approx(min(best.safe_range), rel=1e-9)


def test_part_rows_from_bytes_equal_rows_from_the_file(tmp_path: Path) -> None:
    """The bytes a worker receives give the rows the file gives; the path is never opened."""
    d = (spec_from_dict("t", THIN), spec_from_dict("t2", {**THIN, "mu": 0.5}))
    # a sampled CSV part whose fit is a B-spline (the spline branch of the point fitting), 160
    # points: gear_points.csv (4,000 points, 8 s a part) read the same way
    t = np.linspace(0.0, 2.0 * np.pi, 160, endpoint=False)
    blob = np.c_[0.03 * np.cos(t) + 0.004 * np.cos(3 * t), 0.02 * np.sin(t)]
    (tmp_path / "blob.csv").write_text("x,y\n" + "".join(f"{x:.9g},{y:.9g}\n" for x, y in blob))
    assert parse_part((tmp_path / "blob.csv").read_bytes(), "blob.csv").control_points is not None
    for src in (SAMPLES / "kidney.json", tmp_path / "blob.csv"):
        name = src.name
        ref = part_rows(name, str(src), d, "s", 96)
        got = part_rows(name, str(tmp_path / "nowhere" / name), d, "s", 96, data=src.read_bytes())
        for a, b in zip(ref, got, strict=True):
            a.pop("analysis_ms"), b.pop("analysis_ms")
            assert a == b
    bad = part_rows("bad.json", str(tmp_path / "bad.json"), d, "s", 96, data=b'{"kind": "bspline"')
    assert [r["content_sha256"] for r in bad] == [hashlib.sha256(b'{"kind": "bspline"').hexdigest()] * 2
    assert all(r["error"] and "cannot read" not in r["error"] for r in bad)
    assert parse_part((SAMPLES / "kidney.json").read_bytes(), "x/kidney.json").perimeter == pytest.approx(
        ref_perimeter(SAMPLES / "kidney.json"), rel=1e-15
    )


def ref_perimeter(path: Path) -> float:
    from graspcore.formats import load_contour

    return load_contour(path).perimeter


def test_the_report_prints_a_friction_of_round_off_as_0() -> None:
    from graspcore.batch.report import _mu, _verdict

    assert _mu(7.166e-17) == "0" and _mu(0.3) == "0.3" and _mu(0.123456) == "0.1235"
    row = {"error": None, "n_reachable": 1, "min_mu_to_hold": 0.5, "mu": 0.3}
    assert _verdict(row) == "needs μ ≥ 0.5"
