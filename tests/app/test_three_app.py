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

from app import compute, three
from app.controller import ClientApp
from app.exports import three_export_file
from app.session import Session
from graspcore.three import three_map, thumb_pair_contacts

D = 0.01  # the rectangle's pair spacing (MATH.md: bands where |a − b| < d/2)


def test_the_analysis_exports_are_of_the_mu_star_map_and_its_seeds() -> None:
    c = three.rectangle()
    mu = 0.15
    name, data = three_export_file("analysis", c, "box", 32, mu, D, {"gripper": "thumb_pair"})
    doc = json.loads(data)
    assert name == "box-thumb-pair-analysis.json" and doc["gripper"] == "thumb_pair"
    m = three_map(c, D, 32).mu_star
    assert doc["spacing"] == D and doc["grid"] == 32 and doc["mu"] == mu
    assert doc["closed_fraction"] == pytest.approx(np.mean(m < mu), abs=0) and doc["zero_fraction"] > 0
    assert doc["no_closure_fraction"] == pytest.approx(np.mean(np.isinf(m)), abs=0)
    found = compute.three_found(c, D, 32)  # the seed table's seeds, in its order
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
    name, data = three_export_file("seeds", c, "box", 32, mu, D)
    rows = list(csv.DictReader(io.StringIO(data.decode())))
    assert name == "box-thumb-pair-seeds.csv" and len(rows) == len(found.seeds)
    for r, sd in zip(rows, found.seeds, strict=True):
        assert r["kind"] == sd.kind and float(r["mu_star"]) == pytest.approx(sd.mu_star, rel=1e-8, abs=1e-12)
        assert float(r["s_b"]) - float(r["s_a"]) == pytest.approx(D, abs=1e-9) or r["s_b"] < r["s_a"]
        assert (r["share"] != "") == (sd.kind in ("band", "curve"))
    name, data = three_export_file("png", c, "box", 32, mu, D)
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert name == "box-thumb-pair-cspace.png" and img is not None
    pink = np.all(np.abs(img[:, :, ::-1].astype(int) - three.ZERO_RGB) <= 2, axis=-1)  # μ* = 0 drawn as it is
    assert pink.sum() > 200


def test_the_explorer_exports_the_three_finger_map_in_thumb_and_pair_mode() -> None:
    session = Session(three.rectangle(), "rect")
    session.set_gripper("thumb_pair")
    session.set_spacing(D)
    fake: Any = SimpleNamespace(
        session=session, grid=32, arm=SimpleNamespace(gripper=session.gripper_model()),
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
