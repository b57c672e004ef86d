"""The thumb-and-pair gripper's exports, 3D views and trace against d (app.exports, app.three,
app.views.surfaces, app.views.plots): the files and views show the μ* map, not S (no browser)."""

from __future__ import annotations

import csv
import io
import json
from types import SimpleNamespace
from typing import Any

import cv2
import numpy as np
import pytest

from app import compute, render, three
from app.controller import ClientApp
from app.exports import three_export_file
from app.session import Session
from app.views import plots
from graspcore.three import SpacingTrace, ThreeSeed, three_map, thumb_pair_contacts

D = 0.01  # the rectangle's pair spacing (MATH.md: bands where |a − b| < d/2)


def test_the_analysis_exports_are_of_the_mu_star_map_and_its_seeds() -> None:
    c = three.rectangle()
    mu = 0.15
    name, data = three_export_file("analysis", c, "box", 16, mu, D, {"gripper": "thumb_pair"})
    doc = json.loads(data)
    assert name == "box-thumb-pair-analysis.json" and doc["gripper"] == "thumb_pair"
    m = three_map(c, D, 16).mu_star
    assert doc["spacing"] == D and doc["grid"] == 16 and doc["mu"] == mu
    assert doc["closed_fraction"] == pytest.approx(np.mean(m < mu), abs=0) and doc["zero_fraction"] > 0
    assert doc["no_closure_fraction"] == pytest.approx(np.mean(np.isinf(m)), abs=0)
    found = compute.three_found(c, D, 16)  # the seed table's seeds, in its order
    seeds = doc["seeds"]
    assert [s["kind"] for s in seeds] == [sd.kind for sd in found.seeds] and seeds[0]["rank"] == 1
    assert [s["kind"] for s in seeds[:4]] == ["band"] * 4 and all(s["mu_star"] == 0.0 for s in seeds[:4])
    assert all(s["margin"] == pytest.approx(0.25, abs=1e-9) for s in seeds[:4])  # the bands' share 1/4
    for s, sd in zip(seeds, found.seeds, strict=True):
        p, _ = thumb_pair_contacts(c, [sd.s[0]], [sd.s[1]], D)
        assert np.allclose(s["contacts"], p[0], atol=1e-15) and s["closed"] == (sd.mu_star < mu)
        assert s["mu_star"] == pytest.approx(sd.mu_star, rel=1e-12, abs=1e-15)
    # the rectangle's bands: the thumb on one long face, the pair facing it on the other (y 0 and 40 mm)
    ys = sorted(round(p[1], 12) for p in np.array(seeds[0]["contacts"]))
    assert ys in ([0.0, 0.0, 0.04], [0.0, 0.04, 0.04])
    assert doc["contour"] == c.to_dict() and doc["settings"] == {"gripper": "thumb_pair"}
    name, data = three_export_file("seeds", c, "box", 16, mu, D)
    rows = list(csv.DictReader(io.StringIO(data.decode())))
    assert name == "box-thumb-pair-seeds.csv" and len(rows) == len(found.seeds)
    for r, sd in zip(rows, found.seeds, strict=True):
        assert r["kind"] == sd.kind and float(r["mu_star"]) == pytest.approx(sd.mu_star, rel=1e-8, abs=1e-12)
        assert float(r["s_b"]) - float(r["s_a"]) == pytest.approx(D, abs=1e-9) or r["s_b"] < r["s_a"]
        assert (r["share"] != "") == (sd.kind in ("band", "curve"))
    name, data = three_export_file("png", c, "box", 16, mu, D)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert name == "box-thumb-pair-cspace.png" and img is not None
    pink = np.all(np.abs(img[:, :, ::-1].astype(int) - three.ZERO_RGB) <= 2, axis=-1)  # μ* = 0 drawn as it is
    assert pink.sum() > 200


def test_the_explorer_exports_the_three_finger_map_in_thumb_and_pair_mode() -> None:
    session = Session(three.rectangle(), "rect")
    session.set_gripper("thumb_pair")
    session.set_spacing(D)
    fake: Any = SimpleNamespace(
        session=session, grid=16, arm=SimpleNamespace(gripper=session.gripper_model()),
        analysed=lambda snap, build=True: snap.contour,
    )  # fmt: skip
    name, data = ClientApp.export(fake, "analysis")
    doc = json.loads(data)
    assert name == "rect-thumb-pair-analysis.json" and doc["settings"]["spacing"] == D
    assert doc["settings"]["gripper"] == "thumb_pair" and len(doc["seeds"]) >= 4
    assert ClientApp.export(fake, "seeds")[0] == "rect-thumb-pair-seeds.csv"
    assert ClientApp.export(fake, "json")[0] == "rect.json"  # the contour itself: as for two fingers
    session.set_gripper("fingers")
    assert ClientApp.export(fake, "analysis")[0] == "rect-analysis.json"


def _trace() -> SpacingTrace:
    """A hand-made trace at d = 0, 10, 20 mm: a type 2s seed whose μ* the pair lowers (0.4 →
    0.3 → 0.25, a "moment" minimum from 10 mm on), a type 1 seed that becomes a μ* = 0 curve, a
    span minimum born at 10 mm that ends there (a seed at one spacing), and one born at 20 mm."""

    def sd(kind: str, mu: float, s: float) -> ThreeSeed:
        return ThreeSeed(kind=kind, s=(s, s + 0.1), mu_star=mu, margin=0.0, size=1)

    seeds = (
        (sd("type2s", 0.4, 0.0), sd("type1", 0.0, 0.2)),
        (sd("moment", 0.3, 0.0), sd("curve", 0.0, 0.2), sd("span", 0.9, 0.1)),
        (sd("moment", 0.25, 0.0), sd("curve", 0.0, 0.2), sd("span", 2.5, 0.15)),
    )
    branches = (((0, 0), (1, 0), (2, 0)), ((0, 1), (1, 1), (2, 1)), ((1, 2),), ((2, 2),))
    return SpacingTrace(spacings=(0.0, 0.01, 0.02), seeds=seeds, branches=branches)


def test_the_trace_against_d_plots_mu_star_of_every_branch_with_d_marked() -> None:
    tr = _trace()
    ch = plots.spacing_chart(tr, 0.015, (0.0, 0.27))
    x = ch.data[0]
    labels = [s.get("label") for s in ch.series]
    assert labels[0] == "d (mm)" and ch.scales["x"]["range"] == (0.0, 20.0)
    top = ch.scales["y"]["range"][1]
    assert top == 1.5  # 1.1 × the largest μ* (2.5), at most 1.5: larger μ* are drawn at the top
    # the type 2s branch: 0.4 at d = 0, then a moment minimum; its kind splits it where it changes
    two, moment = ch.values("type2s (1)"), ch.values("moment (1)")
    assert two[x == 0.0][0] == 0.4 and np.nanmax(two) == 0.4 and np.isnan(two[x == 20.0]).all()
    assert moment[x == 10.0][-1] == pytest.approx(0.3) and moment[x == 20.0][0] == pytest.approx(0.25)
    assert np.all(ch.values("curve (2)")[(x >= 10.0) & (x <= 20.0)] == 0.0)  # the family at μ* = 0
    assert labels.count("type1 (2)") == 1
    lone = ch.values("at one spacing")
    assert sorted(lone[np.isfinite(lone)]) == pytest.approx([0.9, top])  # 2.5 is above the top
    assert "appears" not in labels and "ends" not in labels  # the born and dead here are the lone ones
    line = ch.values("d shown")
    assert set(x[np.isfinite(line)]) == {15.0} and np.nanmin(line) == 0.0 and np.nanmax(line) == top
    at = ch.values("seeds at d")
    assert sorted(at[np.isfinite(at)]) == [0.0, 0.27] and np.all(x[np.isfinite(at)] == 15.0)
    assert "d shown" not in [s.get("label") for s in plots.spacing_chart(tr, 0.03).series]  # past the trace
    st = three.branch_story(tr)
    assert st.born == (2, 3) and st.died == (2,) and st.improved == (0,) and st.worse == ()
    lines = three.trace_lines(tr, 64, 1234.0)
    assert lines[0] == "4 branches over d = 0.0 … 20.0 mm (3 spacings, grid 64), 1234 ms"
    assert "2 branches appear as d grows" in lines[3] and "1 end" in lines[3]
    assert lines[4].endswith("the pair lowers μ* at 1 and raises it at 0")
    ds = three.trace_spacings(three.rectangle())
    assert ds[0] == 0.0 and ds[-1] == pytest.approx(0.06) and len(ds) == three.TRACE_STEPS  # the slider's range


def test_the_3d_surfaces_show_mu_star_its_zero_set_and_seeds_in_thumb_and_pair_mode() -> None:
    import viser

    from app.views.surfaces import LANDSCAPE_HEIGHT, MESH_NODES, SurfacesView, _downsample

    c = three.rectangle()
    d = 0.03  # bands |a − b| < 15 mm: whole faces of the 32-grid at μ* = 0
    tm = three_map(c, d, 32)
    seeds = (ThreeSeed("band", (0.04, 0.16), 0.0, 0.25, 9), ThreeSeed("span", (0.01, 0.1), 0.4, 0.0, 1))
    found = three.ThreeFound(d, seeds, np.array([[0.05, 0.15], [0.06, 0.14]]), 32)
    res: Any = SimpleNamespace(contour=c, cspace=SimpleNamespace(friction=np.ones((32, 32))), seeds=(), curves=None)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        view = SurfacesView(server.scene)
        view.show(res, 0.3, True, True, True, (tm, found))
        for which in ("landscape", "torus"):
            nodes = {h.name: h for h in view._nodes[which]}
            assert {f"/{which}/{x}" for x in ("band_zero", "zero", "seeds")} <= set(nodes), sorted(nodes)
            assert "μ* " in nodes[f"/{which}/title"].text and "d = 30.0 mm" in nodes[f"/{which}/title"].text
            zero = nodes[f"/{which}/band_zero"]
            assert tuple(zero.color) == three.ZERO_RGB
            assert np.asarray(zero.faces).shape[0] > 100  # the bands' faces
            curve = nodes[f"/{which}/zero"]  # the exact μ* = 0 curve points
            assert len(curve.points) == 2 and np.all(np.asarray(curve.colors) == three.ZERO_RGB)
            pts = nodes[f"/{which}/seeds"]
            assert len(pts.points) == 2  # each seed once: no swap symmetry for a thumb and a pair
            assert [tuple(x) for x in pts.colors] == [three.FAMILY_RGB, three.MINIMUM_RGB]
            assert not any(name.endswith(("symmetry", "critical")) for name in nodes)  # no two-finger curve sets
        mesh = next(h for h in view._nodes["landscape"] if h.name == "/landscape/band0")
        z = np.asarray(mesh.vertices)[:, 2]  # the heights are μ* on the S scale, inf at the top
        h = render.s_to_unit(_downsample(np.asarray(tm.mu_star), MESH_NODES)).ravel()
        assert np.allclose(z, LANDSCAPE_HEIGHT * np.where(np.isfinite(h), h, 1.0), atol=1e-6)
        view.show(res, 0.3, True, True, True)  # two fingers again: S, its title, no μ* = 0 marks
        names = [h.name for h in view._nodes["landscape"]]
        assert "/landscape/zero" not in names and "/landscape/band_zero" not in names
        assert next(h for h in view._nodes["landscape"] if h.name == "/landscape/title").text.startswith("S landscape")
    finally:
        server.stop()
