"""The type 2 band about the diagonal, examined on splines (MATH.md, "The type 2 band")."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from graspcore.analysis import Analysis, analyze
from graspcore.certify import Certificate
from graspcore.certify.verify import verify
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture(scope="module")
def kidney() -> tuple[Analysis, Certificate]:
    a = analyze(load_contour(SAMPLES / "kidney.json"))
    return a, a.certify(("2s",))


def _band_seed(a: Analysis) -> int:
    """The kidney's 2s seed 4.5 mm from the diagonal (S = 5.394, s = 0.05261 / 0.05711 m)."""
    got = [
        i
        for i, sd in enumerate(a.seeds)
        if sd.type == "2s" and np.allclose(np.sort(np.asarray(sd.grasp.s)), [0.05261, 0.05711], atol=1e-5)
    ]
    assert len(got) == 1
    return got[0]


def test_the_kidney_band_seed_sits_in_its_unique_box(kidney: tuple[Analysis, Certificate]) -> None:
    a, cert = kidney
    assert cert.band_spans == 0.0 and cert.band == 0  # nothing left out
    assert cert.complete and cert.unknown == 0
    assert sum(b.status == "unique" for b in cert.boxes) == 10
    i = _band_seed(a)
    boxes = [b for b in cert.boxes if b.seed == i]
    assert len(boxes) == 2 and all(b.status == "unique" for b in boxes)  # both finger orders
    s = np.sort(np.asarray(a.seeds[i].grasp.s))
    assert s == pytest.approx([0.05261023, 0.05711027], abs=1e-8)
    n = a.contour.n_control
    for b in boxes:
        g = b.g if b.g[0, 0] < b.g[1, 0] else b.g[::-1]
        assert 0.0 < g[1, 0] - g[0, 1] < 2.0  # inside the old 2-span band
        assert (b.s[:, 1] - b.s[:, 0]).max() <= 1e-9 * a.contour.perimeter
        assert g[0, 0] < g[0, 1] < n
    assert "no seed is reported there" not in cert.describe()
    assert "proven complete" in cert.describe()


def test_the_verifier_reproves_the_band_and_rejects_a_moved_band_box(kidney: tuple[Analysis, Certificate]) -> None:
    a, cert = kidney
    data: Any = a.to_dict()
    data["certificate"] = cert.to_dict()
    rep = verify(data)
    assert rep.ok, rep.problems
    assert rep.unique_checked == 10
    i = _band_seed(a)
    k = next(j for j, b in enumerate(cert.boxes) if b.seed == i)
    tampered: Any = copy.deepcopy(data)
    s = tampered["certificate"]["boxes"][k]["s"]
    big_l = a.contour.perimeter
    s[0] = [x + 3e-8 * big_l for x in s[0]]  # off the root: Krawczyk must fail on it
    rep = verify(tampered)
    assert not rep.ok
    assert any(p.startswith(f"type 2s box s = {s}") and "Krawczyk" in p for p in rep.problems)
    # and a certificate that declares the old band on a spline while claiming the seed is not
    # in the band no longer hides it: without the band seed's boxes the cover fails there
    dropped: Any = copy.deepcopy(data)
    dropped["certificate"]["boxes"] = [b for b in dropped["certificate"]["boxes"] if b["seed"] != i]
    rep = verify(dropped)
    assert not rep.ok


def test_the_wedge_band_seed_sits_in_a_unique_box() -> None:
    a = analyze(load_contour(SAMPLES / "wedge.json"))
    cert = a.certify(("2s",))
    assert cert.unknown == 0 and cert.band == 0
    # the analysis' seed 1.5 spans from the diagonal, across the seam
    i = next(
        j
        for j, sd in enumerate(a.seeds)
        if sd.type == "2s" and np.allclose(np.sort(np.asarray(sd.grasp.u) * 62), [0.75017, 61.24985], atol=1e-4)
    )
    assert i in cert.certified_seeds
    boxes = [b for b in cert.boxes if b.seed == i]
    assert len(boxes) >= 1 and all(b.status == "unique" for b in boxes)
