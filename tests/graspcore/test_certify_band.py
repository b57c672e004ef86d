"""graspcore.certify.band: a 2s seed inside the type 2 band, on an exact mirror line, proven by
the mirror lemmas."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspcore.analysis import analyze
from graspcore.certify.balls import SplineBalls
from graspcore.certify.band import band_seed_boxes
from graspcore.certify.mirror import MirrorLemma, exact_mirror_lines
from graspcore.formats import load_contour

SAMPLES = Path(__file__).resolve().parents[2] / "samples"


def test_the_wedge_seed_in_the_band_gets_a_narrow_unique_box_in_both_finger_orders() -> None:
    c = load_contour(SAMPLES / "wedge.json")
    a = analyze(c)
    lemma = MirrorLemma(SplineBalls(np.asarray(c.control_points).tolist(), c.degree), exact_mirror_lines(c))
    band = [
        i
        for i, sd in enumerate(a.seeds)
        if sd.type == "2s" and abs(((sd.grasp.u[1] - sd.grasp.u[0]) * 62 + 31) % 62 - 31) < 2.0
    ]
    assert len(band) == 1
    g = np.asarray(a.seeds[band[0]].grasp.u) * 62
    assert abs(g[0] - 0.75) < 1e-3 and abs(g[0] + g[1] - 62.0) < 1e-12
    held = set(range(len(a.seeds))) - set(band)
    got = band_seed_boxes(lemma, a.seeds, held, 62)
    assert [i for i, _ in got] == band * 2
    for _, box in got:
        assert float(np.max(box[:, 1] - box[:, 0])) <= 1e-9
        assert any(np.all((box[:, 0] <= pair) & (pair <= box[:, 1])) for pair in (g, g[::-1]))
    # a seed already held, or off every mirror line, gets none
    assert band_seed_boxes(lemma, a.seeds, set(range(len(a.seeds))), 62) == []
    off_line = [i for i, sd in enumerate(a.seeds) if sd.type == "2s" and abs(sum(sd.grasp.u) - 1.0) > 1e-3]
    assert off_line and band_seed_boxes(lemma, [a.seeds[i] for i in off_line], set(), 62) == []
