"""The thumb-and-pair gripper in the explorer (app.three, its views, panel, seed table and tour):
the μ* map against graspcore.three and the rectangle's closed form, the μ* = 0 set, the readout,
the seed rows, the tour's numbers, and a live session switched to it (no browser)."""

from __future__ import annotations

import colorsys
import threading
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from app import compute, render, three
from app.samples import SAMPLES_DIR
from app.session import Selection
from app.tours import THREE_BAND, THREE_OFF, TOURS, expected_nodes
from graspcore.cspace import friction_map
from graspcore.formats import load_contour
from graspcore.three import mu_star_at, three_map
from graspcore.three.seeds import concurrency

W, H = 0.08, 0.04  # the tour's rectangle
D = 0.01
ELLIPSE = load_contour(SAMPLES_DIR / "ellipse.json")  # the sample the tour quotes


def _closed_form(a: Any, b: Any, d: float) -> Any:
    """μ* of a thumb at x = a (bottom face) against the pair at x = b ± d/2 (top face), MATH.md."""
    return np.maximum(0.0, np.abs(np.asarray(a) - np.asarray(b)) - d / 2) / H


def test_the_map_is_graspcores_mu_star_and_the_rectangles_closed_form() -> None:
    c = three.rectangle()
    n = 48  # L = 240 mm: a node every 5 mm, on the faces' ends too
    tm = compute.three_heat(c, D, n)
    assert compute.three_heat(c, D, n) is tm  # cached per contour, spacing and grid
    assert np.array_equal(tm.mu_star, three_map(c, D, n).mu_star)
    s = tm.s
    a_idx = np.nonzero((s > 0.0) & (s < W))[0]  # thumb on the bottom face (s = x)
    b_idx = np.nonzero((s > W + H + D / 2) & (s < 2 * W + H - D / 2))[0]  # pair inside the top face
    a, b = s[a_idx], 2 * W + H - s[b_idx]
    got = tm.mu_star[np.ix_(a_idx, b_idx)]
    want = _closed_form(a[:, None], b[None, :], D)
    assert np.max(np.abs(got - want)) < 1e-12
    gap = np.abs(a[:, None] - b[None, :])
    band = gap < D / 2 - 1e-12  # the band's edge |a − b| = d/2 (a node here) is μ* = 0 too
    assert band.sum() >= len(a_idx) - 2 and np.all(got[band] == 0.0) and np.all(got[gap > D / 2 + 1e-12] > 0.0)
    # per node, the per-grasp compiled value (the readout's; the three corners once gave 1.0)
    rng = np.random.default_rng(28)
    cells = [(5, 28), (11, 36), (28, 5), *(tuple(rng.integers(0, n, 2)) for _ in range(30))]  # corners first
    for i, j in cells:
        g = three.three_grasp(c, float(s[i]), float(s[j]), D)
        assert g.mu_star == pytest.approx(tm.mu_star[i, j], rel=1e-12, abs=1e-12), (s[i], s[j])
    # d = 0: the pair is one finger and the map is the two-finger S
    s0 = compute.three_heat(c, 0.0, n).mu_star
    sf = friction_map(c, n).friction
    ok = np.isfinite(s0) & np.isfinite(sf) & (np.abs(s0) < 10)
    assert ok.sum() > n and np.max(np.abs(s0[ok] - sf[ok])) < 1e-9


def test_the_image_shows_mu_star_zero_in_pink_and_force_closure_tinted() -> None:
    c = three.rectangle()
    tm = compute.three_heat(c, D, 48)
    mu = 0.15
    rgb = three.mu_star_rgb(tm.mu_star, mu)
    plain = render.heat_rgb(tm.mu_star, mu)
    zero = tm.mu_star.T == 0.0  # rgb[j, i] is (s1_i, s2_j)
    assert zero.any() and np.all(rgb[zero] == three.ZERO_RGB)
    assert np.array_equal(rgb[~zero], plain[~zero])  # elsewhere the S map's colours, tint and grey
    assert np.all(rgb[np.isinf(tm.mu_star.T)] == render.INFEASIBLE_RGB)
    h, _, sat = colorsys.rgb_to_hls(*(x / 255 for x in three.ZERO_RGB))
    assert 290 <= h * 360 <= 335 and sat > 0.35  # the texts call it pink


def test_the_zero_curves_are_exact_points_of_frictionless_equilibrium() -> None:
    c = ELLIPSE
    d = 0.02
    pts = three.zero_curve_points(c, d, 32)
    assert pts.shape[0] >= 8  # four short curves (the axis grasps), each crossing grid lines
    f = concurrency(c, pts[:, 0], pts[:, 1], d)
    assert np.max(np.abs(f)) < 1e-12 and np.all(mu_star_at(c, pts[:, 0], pts[:, 1], d) <= 1e-8)
    # on grid lines: one coordinate of each point is a node (s = i L / n), the other is solved
    node = np.abs(pts * 32 / c.perimeter - np.rint(pts * 32 / c.perimeter)) < 1e-9
    assert np.all(node.any(axis=1))
    assert three.zero_curve_points(three.rectangle(), D, 32).shape == (0, 2)  # straight faces: bands only
    assert three.zero_curve_points(c, 0.0, 32).shape == (0, 2)  # d = 0: F ≡ 0, the pair is one finger


def test_the_zero_curves_of_a_polygon_are_drawn_along_its_exact_segments() -> None:
    """On a polygon the points lie along graspcore's exact μ* = 0 segments (no grid search):
    F vanishes at each, every segment's ends are among them, and the points are at most L/n apart
    along each segment; a finer n only adds points on the same segments."""
    from graspcore.path import Path
    from graspcore.three.polygon import polygon_curves, polygon_faces

    c = Path.polygon([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]]).to_contour()  # MATH.md's triangle
    d, L = 0.1, c.perimeter
    faces = polygon_faces(c)
    assert faces is not None
    segs = [seg for curve in polygon_curves(faces, d) for seg in curve.segments]
    assert len(segs) == 3
    ends = np.array([np.asarray(e) % L for p0, p1, _ in segs for e in (p0, p1)])
    for n in (16, 64):
        pts = three.zero_curve_points(c, d, n)
        to_end = np.min(np.hypot(*(pts[:, None, :] - ends[None, :, :]).transpose(2, 0, 1)), axis=1)
        assert np.sum(to_end < 1e-12) == ends.shape[0]  # every segment's ends, once each
        inner = pts[to_end > 1e-9]  # at an end a pair finger is on a vertex, where the normal jumps
        assert inner.shape[0] >= 3 and np.max(np.abs(concurrency(c, inner[:, 0], inner[:, 1], d))) < 1e-12
        gaps = np.hypot(*np.diff(pts, axis=0).T)
        assert np.all(gaps[gaps < 0.5 * L] <= L / n + 1e-12)  # within a segment (jumps between them aside)


def test_the_readout_gives_mu_star_and_the_three_contacts() -> None:
    c = three.rectangle()
    s = c.s_of_u(np.array(THREE_OFF))
    g = three.three_grasp(c, float(s[0]), float(s[1]), D)
    assert g.mu_star == pytest.approx(0.125, abs=1e-12) and np.isnan(g.margin)
    assert np.allclose(g.points, [[0.05, 0.0], [0.045, H], [0.035, H]], atol=1e-12)
    assert np.allclose(g.normals, [[0, 1], [0, -1], [0, -1]], atol=1e-12)  # inward
    text = three.readout(g, 0.15)
    assert "μ* = **0.125** — holds at μ = 0.15" in text and "| x (mm) | 50.00 | 45.00 | 35.00 |" in text
    assert "does not hold at μ = 0.10" in three.readout(g, 0.10)
    s = c.s_of_u(np.array(THREE_BAND))
    band = three.three_grasp(c, float(s[0]), float(s[1]), D)
    assert band.mu_star == 0.0 and 0.0 < band.margin < 0.25
    assert "frictionless equilibrium" in three.readout(band, 0.05)
    none = three.three_grasp(c, 0.02, 0.04, D)  # all three on the bottom face
    assert np.isinf(none.mu_star) and "∞ (no μ closes it)" in three.readout(none, 1.0)
    assert three.spacing_used(c, 1.0) == pytest.approx(three.SPACING_LIMIT * c.perimeter)


def test_the_seed_rows_list_the_families_then_the_minima() -> None:
    c = three.rectangle()
    found = compute.three_found(c, D, 16)
    assert compute.three_found(c, D, 16) is found
    labels = [three.seed_label(i, sd) for i, sd in enumerate(found.seeds)]
    assert labels[:4] == [f"#{i + 1}  band  μ*=0  share 0.250" for i in range(4)]
    minima = [k for k, sd in enumerate(found.seeds) if sd.kind not in ("band", "curve")]
    assert minima and min(minima) > 3 and all(found.seeds[k].mu_star > 0 for k in minima)
    assert all("μ*=" in labels[k] and "share" not in labels[k] for k in minima)
    note = three.seed_note(found.seeds[0], c.perimeter)
    assert note.startswith("most stable point of the family: thumb s₁ = ")
    lines = three.regions_lines(compute.three_heat(c, D, 16).mu_star, found, 0.05, D)
    assert lines[0].startswith("**Thumb and pair**, spacing d = 10.0 mm") and "families" in lines[1]


def test_the_tour_tells_bradys_story_with_true_numbers() -> None:
    tour = next(t for t in TOURS if t.key == "three_fingers")
    steps = tour.steps
    assert steps[0].gripper == "fingers" and all(st.gripper == "thumb_pair" for st in steps[1:])
    assert [st.spacing for st in steps[1:]] == [0.0, 0.01, 0.01, 0.03, 0.02]
    c = three.rectangle()
    band, off = (c.s_of_u(np.array(u)) for u in (THREE_BAND, THREE_OFF))
    assert mu_star_at(c, [band[0]], [band[1]], 0.01)[0] == 0.0  # "|a − b| < d/2": μ* = 0
    assert mu_star_at(c, [off[0]], [off[1]], 0.01)[0] == pytest.approx(0.125, abs=1e-12)
    from graspcore.grasp import evaluate_grasp

    assert evaluate_grasp(c, *THREE_OFF).friction == pytest.approx(0.25, abs=1e-12)  # two fingers: S = 0.25
    assert mu_star_at(c, [off[0]], [off[1]], 0.03)[0] == 0.0  # d = 30 mm: in the band
    assert mu_star_at(c, [off[0]], [off[1]], 0.0)[0] == pytest.approx(0.25, abs=1e-12)  # d = 0: μ* = S
    # the ellipse: 4 curves, the most stable at the major axis' ends with share 0.258
    ell = ELLIPSE
    found = compute.three_found(ell, 0.02, 32)
    assert [sd.kind for sd in found.seeds] == ["curve"] * 4
    top = found.seeds[0]
    pick = ell.s_of_u(np.array(steps[-1].pick.u))  # type: ignore[union-attr]
    gap = np.abs((np.array(top.s) - pick + ell.perimeter / 2) % ell.perimeter - ell.perimeter / 2)
    assert gap.max() < 1e-6 * ell.perimeter and round(top.margin, 3) == 0.258
    for st in steps[1:]:
        nodes = expected_nodes(st)
        assert "/cspace/three/zero" in nodes and "/grasp/three/cones" in nodes
        assert "/grasp/sel/chord" not in nodes


# ---------------------------------------------------------------------- a live session (no browser)
@pytest.fixture(scope="module")
def capp() -> Iterator[Any]:
    from app.server import App
    from benchmarks.latency import ProbeClient
    from tests.app.test_reliability import wait_for

    use_process, compute.USE_PROCESS = compute.USE_PROCESS, False  # no helper process to start: a small grid
    app = App(host="127.0.0.1", port=0, grid=32, coarse_grid=16)
    probe = ProbeClient(app.url)
    ca = wait_for(lambda: next(iter(app.clients.values()), None), 60.0)
    assert ca.wait_idle(60.0)
    yield ca
    probe.close()
    app.stop()
    compute.USE_PROCESS = use_process


def test_the_panel_switch_shows_mu_star_its_seeds_and_the_three_contacts(capp: Any) -> None:
    import asyncio

    ca = capp
    p = ca.panel
    assert not p.spacing.visible and "Thumb and pair" in p.gripper.options
    p.gripper.value = "Thumb and pair"  # as the browser sets it, then its callback
    asyncio.run(ca._on_gripper(None))
    p.spacing.value = 20.0
    asyncio.run(ca._on_spacing(None))
    c = ca.session.contour
    u = c.u_of_s(np.array([0.5, 0.0]) * c.perimeter)
    ca.session.select(Selection(u=(float(u[0]), float(u[1])), source="cspace"))
    ca.refresh()
    assert ca.wait_idle(60.0)
    snap = ca.session.snapshot()
    assert snap.gripper == "thumb_pair" and snap.spacing == pytest.approx(0.02) and p.spacing.visible
    assert not p.disc_fingers.visible
    # the heat map is the μ* map of graspcore.three at the session's μ
    heat = ca.cspace.diff._keys["heat"]
    assert np.array_equal(heat, three.mu_star_rgb(three_map(c, 0.02, 32).mu_star, snap.mu))
    assert ca.cspace.labels["legend_title"].text == "μ*" and ca.cspace.labels["title"].text == three.TITLE
    assert "μ* = **0**" in p.readout.content and "(thumb and pair, d = 20.0 mm)" in p.readout.content
    assert "μ\\*" in p.gripper_note.content
    rows = [b.label for b in p.seed_rows]
    assert len(rows) == 4 and all("curve  μ*=0" in r for r in rows)
    ca.select_three_seed(2)
    assert ca.wait_idle(60.0)
    sel = ca.session.selection
    assert sel is not None and sel.source == "three" and sel.seed_rank == 2
    assert p.readout.content.startswith("**Seed #3: curve**")
    assert ca.three_view._grasp.visible and ca.three_view._cs.visible
    # back to two fingers: the S map, the C-space labels and the two-finger seed rows
    p.gripper.value = "Thin fingers"
    asyncio.run(ca._on_gripper(None))
    assert ca.wait_idle(60.0)
    assert ca.cspace.labels["legend_title"].text == "S" and not ca.three_view._cs.visible
    assert any("type 1" in b.label for b in p.seed_rows) and not p.spacing.visible


def test_the_trace_against_d_runs_off_the_callback_and_marks_the_current_d(
    capp: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import asyncio

    from app.views import three_view

    monkeypatch.setattr(three, "TRACE_STEPS", 4)  # d = 0, 20, 40, 60 mm: a quick trace
    ca = capp
    p, panel = ca.panel, ca.spacing_trace
    bar: list[tuple[float, float]] = []  # (fraction reported, the bar's value then)
    real = three_view.trace_spacing

    def spy(contour: Any, spacings: Any, n: int, progress: Any = None) -> Any:
        def report(done: float) -> None:
            progress(done)
            bar.append((done, panel.progress.value))

        return real(contour, spacings, n, progress=report)

    monkeypatch.setattr(three_view, "trace_spacing", spy)
    assert not panel.folder.visible  # two fingers: no trace against d
    p.gripper.value = "Thumb and pair"
    asyncio.run(ca._on_gripper(None))
    p.spacing.value = 20.0
    asyncio.run(ca._on_spacing(None))
    assert ca.wait_idle(60.0) and panel.folder.visible and panel.plot.chart is None
    panel._on_compute(None)  # the button: it only starts the trace's thread
    assert panel.thread is not None and panel.thread is not threading.current_thread()
    panel.thread.join(120.0)
    assert ca.wait_idle(60.0)
    assert bar == [(0.25, 25.0), (0.5, 50.0), (0.75, 75.0), (1.0, 100.0)] and not panel.progress.visible
    c = ca.session.contour
    got = panel.trace
    assert got is not None and got[0] is c and got[2] == 32  # the app's grid (32) is below TRACE_GRID
    tr = got[1]
    assert tr.spacings == three.trace_spacings(c, 4) and len(tr.seeds) == 4
    assert [sd.kind for sd in tr.seeds[0]] == ["type1"] * 4  # d = 0: the two-finger seeds, both ways round
    assert all(sd.kind == "curve" for sd in tr.seeds[1]) and len(tr.branches) >= 4
    ch = panel.plot.chart
    assert ch is not None and panel.key.visible and "branches over d = 0.0" in panel.summary.content
    x, line = ch.data[0], ch.values("d shown")
    assert set(x[np.isfinite(line)]) == {20.0}  # the current d, in mm
    found = ca.three_found(ca.session.snapshot())
    at = ch.values("seeds at d")
    assert found is not None and sorted(at[np.isfinite(at)]) == sorted(sd.mu_star for sd in found.seeds)
    p.spacing.value = 10.0  # another d: the same trace, the line moves
    asyncio.run(ca._on_spacing(None))
    assert ca.wait_idle(60.0)
    assert panel.plot.chart is not None and set(x := panel.plot.chart.data[0]) >= {10.0}
    line = panel.plot.chart.values("d shown")
    assert set(x[np.isfinite(line)]) == {10.0} and panel.trace is got
    ca.session.set_options(landscape=True)  # the 3D landscape: of μ*, as the heat map
    ca.request_analysis()
    assert ca.wait_idle(60.0)
    title = next(h for h in ca.surfaces._nodes["landscape"] if h.name == "/landscape/title")
    assert title.text.startswith("μ* landscape of the thumb and pair, d = 10.0 mm")
    ca.session.set_options(landscape=False)
    p.gripper.value = "Thin fingers"
    asyncio.run(ca._on_gripper(None))
    assert ca.wait_idle(60.0) and not panel.folder.visible
