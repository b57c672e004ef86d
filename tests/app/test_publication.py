"""Publication figures by matplotlib (app.publication): SVG, PDF and PNG with real text."""

from __future__ import annotations

import re
import sys

import numpy as np
import pytest

from app import publication as pub
from app.samples import load_samples
from graspcore.analysis import Analysis, analyze
from graspcore.morph import make_blend, trace_morph
from graspcore.sweep import friction_sweep

SAMPLES = load_samples()


@pytest.fixture(scope="module")
def blob() -> Analysis:
    return analyze(SAMPLES["fig6_blob"].contour, grid=96)


def _svg_text(fig: object) -> str:
    import matplotlib as mpl

    with mpl.rc_context({"svg.fonttype": "none"}):  # text as text, to read it back
        svg = pub.to_bytes(fig, "svg").decode()  # type: ignore[arg-type]
    return re.sub(r"<!--.*?-->", "", svg, flags=re.S)  # what is drawn, not the math source in comments


def test_matplotlib_is_imported_lazily() -> None:
    import subprocess

    code = "import app.publication, sys; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_number_never_prints_negative_zero() -> None:
    assert pub.number(-1e-8) == "0.00" and pub.number(0.5) == "0.50" and pub.number(-0.25) == "-0.25"


def test_three_formats(blob: Analysis) -> None:
    c = blob.contour
    fig = pub.cspace_figure(blob.cspace.friction, c.perimeter, title="fig6")
    svg, pdf, png = (pub.to_bytes(fig, f) for f in pub.FORMATS)
    assert svg.lstrip().startswith(b"<?xml") and b"<svg" in svg
    assert pdf.startswith(b"%PDF")
    assert png.startswith(b"\x89PNG")
    assert pub.to_bytes(fig, "svg") == svg  # no time stamp: the same figure, the same file
    with pytest.raises(ValueError, match="unknown figure format"):
        pub.to_bytes(fig, "gif")


def test_curves_figure_has_the_legend_and_colour_bar(blob: Analysis) -> None:
    c = blob.contour
    curves = {k: list(getattr(blob.curves, k)) for k in ("symmetry", "anti_symmetry", "critical")}
    fig = pub.cspace_figure(blob.cspace.friction, c.perimeter, curves=curves, seeds=blob.seeds, mu=0.3, colour=True)
    text = _svg_text(fig)
    for entry in ("symmetry set", "anti-symmetry set", "critical set", "infeasible", "type 1 seed", "saddle"):
        assert entry in text, entry
    assert "force closure at" in text and "μ" in text  # math text renders μ, not "mu"
    assert len(fig.axes[0].child_axes) == 1  # the colour bar, as tall as the square


def test_bifurcation_and_sweep_use_real_symbols(blob: Analysis) -> None:
    a, b = SAMPLES["wedge"].contour, SAMPLES["wedge_perturbed"].contour
    morph = trace_morph(make_blend(a, b), samples=3)
    text = _svg_text(pub.bifurcation_figure(morph, lam=-1e-8, title="wedge → wedge_perturbed"))
    assert "→" in text and "λ" in text and "lambda" not in text
    assert "0.00" in text and not re.search(r"-0\.0+1", text)
    sw = friction_sweep(blob.cspace, blob.seeds, steps=31, tree=blob.merge_tree)
    text = _svg_text(pub.sweep_figure(sw, mu=0.3))
    assert "μ" in text and "distinct regions (exact)" in text


def test_grasp_figure(blob: Analysis) -> None:
    sd = blob.seeds[0]
    fig = pub.grasp_figure(blob.contour, sd.grasp, 0.3, blob.seeds, sd.safe_interval, title="blob")
    png = pub.to_bytes(fig, "png")
    import cv2

    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and min(img.shape[:2]) > 400
    assert "finger 1" in _svg_text(fig)
