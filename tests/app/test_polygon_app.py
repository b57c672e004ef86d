"""The app's polygon editor, disc fingers and jaw plot, driven through a live session (clicks as
the scene delivers them, panel callbacks as the browser triggers them)."""

from __future__ import annotations

import asyncio
import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.controller import ClientApp
from app.server import App
from app.views.panel import jaw_plot_data
from benchmarks.latency import ProbeClient
from graspcore.families import path_of
from graspcore.grasp import evaluate_grasp
from graspcore.path import Arc, Line
from tests.app.test_reliability import wait_for

TIMEOUT = 60.0
RECT = np.array([[-0.04, -0.02], [0.04, -0.02], [0.04, 0.02], [-0.04, 0.02]])  # 80 x 40 mm


@pytest.fixture(scope="module")
def server() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0, grid=64, coarse_grid=32)
    yield app
    app.stop()


@pytest.fixture
def capp(server: App) -> Iterator[tuple[ClientApp, list[tuple[str, str]]]]:
    before = set(server.clients)
    probe = ProbeClient(server.url)
    ca: ClientApp = wait_for(
        lambda: next((server.clients[c] for c in server.clients if c not in before), None), TIMEOUT
    )
    notices: list[tuple[str, str]] = []
    original = ca.notify

    def record(title: str, body: str, *args: Any, **kwargs: Any) -> None:
        notices.append((title, body))
        original(title, body, *args, **kwargs)

    ca.notify = record  # type: ignore[method-assign]
    assert ca.wait_idle(TIMEOUT)
    yield ca, notices
    probe.close()


def _draw(ca: ClientApp, vertices: np.ndarray, close: bool = True) -> None:
    ca.session.set_edit_mode("polygon")
    assert ca.wait_idle(TIMEOUT)
    world = ca.session.frame.to_world(vertices)
    for q in world:
        ca.handle_click(q)
    if close:
        ca.handle_click(world[0] + 0.004)  # near the first vertex: closes


def test_rectangle_drawn_by_clicks_reports_its_two_families(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, notices = capp
    before = ca.session.contour
    _draw(ca, RECT)
    assert ca.wait_idle(TIMEOUT)
    snap = ca.session.snapshot()
    assert snap.shape is not None and snap.edit_mode == "drag" and snap.contour is not before
    assert np.allclose(snap.shape.vertices, RECT, atol=1e-12)
    assert all(isinstance(s, Line) for s in path_of(snap.contour).segments)
    assert snap.contour.perimeter == pytest.approx(0.24, rel=1e-9)
    assert np.allclose(snap.handles, snap.shape.vertices)  # the vertices are the handles
    res = ca.result
    assert res is not None and res.contour is snap.contour
    rows = [b.label for b in ca.panel.seed_rows]
    assert sum("type 1 family" in r for r in rows) == 2, rows
    assert "polygon of 4 vertices" in ca.panel.status.content
    assert not any(t == "Something went wrong" for t, _ in notices)


def test_invalid_drawings_give_one_notice_and_change_nothing(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, notices = capp
    before = ca.session.snapshot()
    _draw(ca, RECT[:2], close=False)
    asyncio.run(ca._on_close_polygon(None))  # the Close polygon button
    assert [t for t, _ in notices] == ["Invalid polygon"]
    assert "at least 3 vertices" in notices[0][1]
    after = ca.session.snapshot()
    assert after.contour is before.contour and after.edit_mode == "polygon" and len(after.draw_points) == 2
    ca.session.draw_cancel()
    notices.clear()
    bowtie = np.array([[-0.04, -0.02], [0.04, 0.02], [0.04, -0.02], [-0.04, 0.02]])
    _draw(ca, bowtie)
    assert [t for t, _ in notices] == ["Invalid polygon"] and "crosses itself" in notices[0][1]
    assert ca.session.contour is before.contour and not ca.session.can_undo


def test_vertex_drag_and_fillet_slider(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, notices = capp
    _draw(ca, RECT)
    assert ca.wait_idle(TIMEOUT)
    s = ca.session
    s.begin_drag()
    assert s.drag_to(2, [0.05, 0.03]) is None
    assert s.end_drag()
    shape = s.snapshot().shape
    assert shape is not None and np.allclose(shape.vertices[[0, 1, 3]], RECT[[0, 1, 3]])
    assert all(isinstance(seg, Line) for seg in path_of(s.contour).segments)
    # a click on vertex 2 selects its corner; the slider then fillets that corner alone
    ca.handle_click(s.frame.to_world(shape.vertices[2:3])[0])
    assert s.snapshot().corner == 2
    ca.panel.corner_radius._impl.value = 6.0  # as the browser sends it, then its callback
    asyncio.run(ca._on_corner_radius(None))
    arcs = [seg for seg in path_of(s.contour).segments if isinstance(seg, Arc)]
    assert len(arcs) == 1 and arcs[0].radius == pytest.approx(0.006, rel=1e-12)
    assert "Corner **3**" in ca.panel.corner_note.content
    # too large a fillet: one notice, nothing changes, the slider goes back to 6 mm
    kept = s.contour
    ca.panel.corner_radius._impl.value = float(ca.panel.corner_radius.max) + 50.0
    asyncio.run(ca._on_corner_radius(None))
    assert s.contour is kept and [t for t, _ in notices][-1] == "Fillet does not fit"
    assert ca.panel.corner_radius.value == pytest.approx(6.0)
    # "Fillet all corners": the selected corner's 6 mm on all four, the slider then sets them all
    asyncio.run(ca._on_all_corners(None))
    arcs = [seg for seg in path_of(s.contour).segments if isinstance(seg, Arc)]
    assert s.snapshot().corner is None and len(arcs) == 4
    assert all(a.radius == pytest.approx(0.006, rel=1e-12) for a in arcs)
    assert s.undo() and s.undo() and not any(isinstance(seg, Arc) for seg in path_of(s.contour).segments)


def _with_disc_fingers(ca: ClientApp, shape: np.ndarray, radius: float) -> Any:
    """Draw ``shape``, set the finger radius and switch disc fingers on; the settled session."""
    _draw(ca, shape)
    assert ca.wait_idle(TIMEOUT)
    s = ca.session
    s.set_gripper_sizes(radius=radius)
    ca.panel.disc_fingers._impl.value = True
    asyncio.run(ca._on_disc_fingers(None))
    assert ca.wait_idle(TIMEOUT)
    return s


def test_disc_fingers_analyse_the_offset_of_the_panel_radius(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, _ = capp
    s = _with_disc_fingers(ca, RECT, 0.005)
    snap = s.snapshot()
    assert snap.finger_radius == 0.005
    res = ca.result
    assert res is not None and res.contour is not snap.contour
    # a convex polygon's ρ-offset: its edges moved out by ρ, its corners quarter circles of radius ρ
    assert res.contour.perimeter == pytest.approx(0.24 + 2 * math.pi * 0.005, rel=1e-9)
    arcs = [seg for seg in path_of(res.contour).segments if isinstance(seg, Arc)]
    assert len(arcs) == 4 and all(a.radius == pytest.approx(0.005, rel=1e-12) for a in arcs)
    assert sum("type 1 family" in b.label for b in ca.panel.seed_rows) == 2
    assert "disc fingers R = 5.0 mm" in ca.panel.status.content
    # a click on the drawn part picks the disc centred 5 mm out along the normal there
    s.set_edit_mode("drag")
    ca.handle_click(s.frame.to_world(np.array([[0.01, -0.02]]))[0])
    pick = s.snapshot().pick_u
    assert pick is not None
    spacing = res.contour.perimeter / len(res.contour.dense_u)
    assert np.hypot(*(res.contour.point(np.array([pick]))[0] - [0.01, -0.025])) <= spacing
    # the arm gets the grasp on the part itself: the disc centres moved back by ρ along the normals
    ca.select_seed(0)
    snap = s.snapshot()
    assert snap.selection is not None
    g = evaluate_grasp(res.contour, *snap.selection.u)
    mapped = ca._on_shape(snap, res.contour).selection
    assert mapped is not None
    on_part = snap.contour.point(np.array(mapped.u))
    spacing = snap.contour.perimeter / len(snap.contour.dense_u)
    assert np.all(np.hypot(*(on_part - (g.points - 0.005 * g.normals)).T) <= spacing)
    # the arm panel's radius slider alone re-runs the analysis on the new offset
    s.set_gripper_sizes(radius=0.003)
    assert wait_for(
        lambda: ca.wait_idle(TIMEOUT) and ca.result is not None and ca.result.contour is not res.contour, TIMEOUT
    )
    offset3 = ca.result
    assert offset3 is not None and offset3.contour.perimeter == pytest.approx(0.24 + 2 * math.pi * 0.003, rel=1e-9)
    ca.panel.disc_fingers._impl.value = False
    asyncio.run(ca._on_disc_fingers(None))
    assert ca.wait_idle(TIMEOUT)
    assert ca.result is not None and ca.result.contour is s.contour


def test_disc_fingers_on_a_notch_narrower_than_the_disc(capp: tuple[ClientApp, list[Any]]) -> None:
    # a 3 mm notch and 5 mm discs: the offset bridges the notch, no fallback to point fingers
    ca, notices = capp
    x, h = 0.04, 0.0015
    notch = np.array([[-x, -0.02], [x, -0.02], [x, 0.02], [h, 0.02], [h, 0.0], [-h, 0.0], [-h, 0.02], [-x, 0.02]])
    s = _with_disc_fingers(ca, notch, 0.005)
    res = ca.result
    assert res is not None and res.contour is not s.contour
    beta = math.asin(0.0015 / 0.005)
    assert res.contour.perimeter == pytest.approx(0.24 + 2 * math.pi * 0.005 - 0.003 + 0.01 * beta, rel=1e-12)
    assert not ca.offset_failed(s.snapshot()) and not any(t == "Disc fingers" for t, _ in notices)
    assert "disc fingers R = 5.0 mm" in ca.panel.status.content
    ca.panel.disc_fingers._impl.value = False
    asyncio.run(ca._on_disc_fingers(None))
    assert ca.wait_idle(TIMEOUT)


def test_status_line_says_when_the_offset_failed(
    capp: tuple[ClientApp, list[Any]], monkeypatch: pytest.MonkeyPatch
) -> None:
    import app.controller as controller
    from graspcore.errors import ContourError

    def refuse(contour: Any, rho: float) -> Any:
        raise ContourError("no offset here")

    monkeypatch.setattr(controller, "finger_offset", refuse)
    ca, notices = capp
    # a shape no earlier test has offset (the offsets are cached per shape)
    s = _with_disc_fingers(ca, RECT * 1.01, 0.004)
    assert ca.result is not None and ca.result.contour is s.contour
    assert ca.offset_failed(s.snapshot())
    status = ca.panel.status.content
    assert "disc fingers R =" not in status and "point fingers analysed" in status
    assert any(t == "Disc fingers" for t, _ in notices)
    ca.panel.disc_fingers._impl.value = False
    asyncio.run(ca._on_disc_fingers(None))
    assert ca.wait_idle(TIMEOUT)


def test_jaw_plot_marks_the_squeeze_orientations(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, _ = capp
    _draw(ca, RECT)
    assert ca.wait_idle(TIMEOUT)
    ca.session.set_gripper("plates")
    ca.request_analysis()
    assert ca.wait_idle(TIMEOUT)
    plot = ca.panel.jaw_plot
    assert plot is not None and plot.visible
    x, _, _, stable, unstable = (np.asarray(col) for col in plot.data)
    marked = np.isfinite(stable)
    # a rectangle: stable squeezes with a jaw flush on a side (θ = 0°, 90°), widths 80 and 40 mm
    assert np.allclose(np.sort(x[marked]), [0.0, 90.0], atol=1e-9)
    assert np.allclose(np.sort(stable[marked]), [40.0, 80.0], atol=1e-9)
    # unstable ones along the diagonals, at the diagonal's length
    diag = math.hypot(80.0, 40.0)
    assert np.allclose(unstable[np.isfinite(unstable)], diag, atol=1e-9)
    assert np.allclose(
        np.sort(x[np.isfinite(unstable)]), [math.degrees(math.atan2(40, 80)), 180 - math.degrees(math.atan2(40, 80))]
    )


def test_jaw_plot_data_inserts_the_exact_angles() -> None:
    theta = np.linspace(0.0, np.pi, 6, endpoint=False)
    friction = np.array([0.0, 0.5, np.inf, 0.5, 0.2, 0.1])
    width = np.full(6, 0.05)
    cols, y_top, (lo, hi) = jaw_plot_data(theta, friction, width, [(0.1, 0.04, "stable"), (2.0, 0.06, "unstable")])
    x, s, _, st, un = cols
    assert x.shape == (8,) and np.all(np.diff(x) >= 0)
    assert np.nanmax(st) == pytest.approx(40.0) and x[np.isfinite(st)] == pytest.approx([math.degrees(0.1)])
    assert np.nanmax(un) == pytest.approx(60.0) and x[np.isfinite(un)] == pytest.approx([math.degrees(2.0)])
    assert s.max() == 3.0 and y_top == 3.0  # an infinite S is drawn at the top
    assert lo < 40.0 and hi > 60.0


def test_an_imported_polygon_is_an_editable_polygon(capp: tuple[ClientApp, list[Any]]) -> None:
    import json

    import viser

    ca, notices = capp
    doc = {"kind": "polygon", "units": "mm", "vertices": (RECT * 1e3).tolist(), "radii": [0, 4, 0, 0]}
    ca.panel.upload._impl.value = viser.UploadedFile(name="plate.json", content=json.dumps(doc).encode())
    ca._on_upload(None)
    snap = ca.session.snapshot()
    assert snap.name == "plate.json" and snap.shape is not None
    assert np.allclose(snap.shape.vertices, RECT, atol=1e-12) and np.allclose(snap.shape.radii, [0, 0.004, 0, 0])
    assert notices[-1] == ("Imported", "plate.json: a polygon of 4 vertices.")
    # its JSON export is the polygon again, which imports as the same editable polygon
    name, data = ca.export("json")
    assert name == "plate.json" and json.loads(data)["kind"] == "polygon"
    ca.panel.upload._impl.value = viser.UploadedFile(name="again.json", content=data)
    ca._on_upload(None)
    again = ca.session.shape
    assert again is not None and np.allclose(again.vertices, snap.shape.vertices, rtol=0, atol=1e-15)
    assert np.allclose(again.radii, snap.shape.radii, rtol=1e-12, atol=0)
    # a smooth outline stays a B-spline whose control points are dragged
    a = np.linspace(0, 2 * np.pi, 9, endpoint=False)[:-1]
    bean = {"kind": "bspline", "degree": 3, "control_points": np.c_[0.05 * np.cos(a), 0.03 * np.sin(a)].tolist()}
    ca.panel.upload._impl.value = viser.UploadedFile(name="bean.json", content=json.dumps(bean).encode())
    ca._on_upload(None)
    assert ca.session.shape is None and ca.session.contour.n_control == 8


def test_jaw_plot_of_a_spline_marks_the_sampled_extrema(capp: tuple[ClientApp, list[Any]]) -> None:
    ca, _ = capp
    ca.session.load(ca.app.samples["ellipse"].contour, "ellipse")
    ca.session.set_gripper("plates")
    ca.request_analysis()
    assert ca.wait_idle(TIMEOUT)
    res = ca.result
    assert res is not None and res.jaw is not None and not res.contour.is_piecewise
    x, _, _, stable, unstable = (np.asarray(col) for col in ca.panel.jaw_plot.data)  # type: ignore[union-attr]
    w = res.jaw.width * 1e3
    # an ellipse squeezes stably across its minor axis (θ = 90°) and unstably across its major axis
    assert np.allclose(x[np.isfinite(stable)], [90.0], atol=1.0) and np.nanmax(stable) == pytest.approx(w.min())
    assert np.allclose(x[np.isfinite(unstable)] % 180.0, [0.0], atol=1.0) and np.nanmax(unstable) == pytest.approx(
        w.max()
    )


def test_an_import_heals_tessellated_arcs_as_the_panel_says(capp: tuple[ClientApp, list[Any]]) -> None:
    """The "Heal tessellation (µm)" input applies when a file is read; its report is in the notice."""
    import viser

    from app.uploads import heal_metres, heal_note
    from graspcore.errors import ContourError

    ca, notices = capp
    dxf = (Path(__file__).resolve().parents[2] / "samples" / "cad" / "circle_360_lines.dxf").read_bytes()
    assert ca.panel.heal_um.value == pytest.approx(1.0)  # the library's default, 1 µm
    ca.panel.upload._impl.value = viser.UploadedFile(name="circle.dxf", content=dxf)
    ca._on_upload(None)
    assert ca.session.contour.n_pieces == 2 and ca.session.shape is None
    assert notices[-1][0] == "Imported" and notices[-1][1].startswith(
        "circle.dxf: an exact outline of 2 pieces. Healed: 360 lines -> 2 arcs (max deviation 0.38 µm"
    )
    # a dodecagon of r = 10 mm: its sides are 0.34 mm from the circle; 1 mm heals it, 0 keeps it
    ring = [[10 * math.cos(a), 10 * math.sin(a)] for a in np.arange(12) * math.pi / 6]
    doc = json.dumps({"kind": "polygon", "units": "mm", "vertices": ring}).encode()
    for um, pieces in ((1000.0, 2), (0.0, 12)):
        ca.panel.heal_um.value = um
        ca.panel.upload._impl.value = viser.UploadedFile(name="ring.json", content=doc)
        ca._on_upload(None)
        assert ca.session.contour.n_pieces == pieces
    assert notices[-1] == ("Imported", "ring.json: a polygon of 12 vertices.")
    assert heal_metres(2.5) == pytest.approx(2.5e-6) and heal_note(None) == ""
    with pytest.raises(ContourError, match="healing tolerance"):
        heal_metres(-1.0)
