"""Publication figures by matplotlib (graspcore.figures): SVG, PDF and PNG with real text."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from graspcore import figures as pub
from graspcore.analysis import Analysis, analyze
from graspcore.formats import load_contour
from graspcore.morph import make_blend, trace_morph
from graspcore.sweep import friction_sweep

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


@pytest.fixture(scope="module")
def blob() -> Analysis:
    return analyze(load_contour(SAMPLES / "fig6_blob.json"), grid=96)


def _svg_text(fig: object) -> str:
    import matplotlib as mpl

    with mpl.rc_context({"svg.fonttype": "none"}):  # text as text, to read it back
        svg = pub.to_bytes(fig, "svg").decode()  # type: ignore[arg-type]
    return re.sub(r"<!--.*?-->", "", svg, flags=re.S)  # what is drawn, not the math source in comments


def test_matplotlib_is_imported_lazily() -> None:
    import subprocess

    code = "import graspcore.figures, sys; print('matplotlib' in sys.modules)"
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
    a, b = load_contour(SAMPLES / "wedge.json"), load_contour(SAMPLES / "wedge_perturbed.json")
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


def test_figures_of_an_analysis(blob: Analysis) -> None:
    text = _svg_text(pub.curves_figure(blob, mu=0.3, title="blob"))
    assert "force closure at μ = 0.30" in text and "critical set" in text and "type 1 seed" in text
    text = _svg_text(pub.contours_figure(blob))
    assert "contours of S" in text and "critical set" not in text
    assert set(pub.curve_pieces(blob.curves)) == {"symmetry", "anti_symmetry", "critical", "band"}
    assert pub.curve_pieces(None) == {}
    assert "force closure" not in _svg_text(pub.curves_figure(blob, mu=0.0))  # {S < 0} is empty: no key for it


def test_the_docs_notebook_runs() -> None:
    import nbformat
    from nbclient import NotebookClient

    docs = Path(__file__).resolve().parents[2] / "docs"
    nb = nbformat.read(docs / "figures.ipynb", as_version=4)
    NotebookClient(nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": str(docs)}}).execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("force-closure regions at mu = 0.3" in o.get("text", "") for o in outputs)
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2  # fig. 11 and the sweep are shown inline


def _overlaps(fig: object) -> list[tuple[str, str]]:
    """Pairs of visible, non-empty texts of a drawn figure whose boxes overlap (titles, labels,
    tick labels, annotations and legend entries alike)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)  # type: ignore[arg-type]
    canvas.draw()
    renderer = canvas.get_renderer()
    texts = [
        t
        for t in fig.findobj(Text)  # type: ignore[attr-defined]
        if t.get_visible() and t.get_text().strip() and t.get_window_extent(renderer).width > 0
    ]
    boxes = [t.get_window_extent(renderer).shrunk(0.97, 0.9) for t in texts]  # a hair of slack for antialiasing
    return [
        (texts[i].get_text(), texts[j].get_text())
        for i in range(len(texts))
        for j in range(i + 1, len(texts))
        if boxes[i].overlaps(boxes[j])
    ]


def test_no_text_of_any_figure_overlaps_another(blob: Analysis) -> None:
    from graspcore.sweep import friction_sweep

    a, b = load_contour(SAMPLES / "wedge.json"), load_contour(SAMPLES / "wedge_perturbed.json")
    morph = trace_morph(make_blend(a, b))
    sd = blob.seeds[0]
    sweep = friction_sweep(blob.cspace, blob.seeds, tree=blob.merge_tree)
    figs = {
        "fig7": pub.contours_figure(blob, title="fig6_blob: contours of S"),
        "fig11": pub.curves_figure(blob, mu=0.3, title="fig6_blob: curves and seeds"),
        "fig11 at mu 0": pub.curves_figure(blob, mu=0.0),
        "grasp": pub.grasp_figure(blob.contour, sd.grasp, 0.3, blob.seeds, sd.safe_interval, title="fig6_blob"),
        "bifurcation": pub.bifurcation_figure(morph, lam=0.0, title="wedge → wedge_perturbed"),
        "sweep at 0": pub.sweep_figure(sweep, mu=0.0, title="fig6_blob: regions of S < μ"),
        "sweep": pub.sweep_figure(sweep, mu=0.3),
    }
    found = {name: _overlaps(f) for name, f in figs.items()}
    assert not any(found.values()), {k: v for k, v in found.items() if v}
