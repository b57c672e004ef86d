"""The safe-interval march's frames of line pieces (stability._piece_frames with lines=True)
against its general Horner evaluation: the same points and normals bit for bit, disc fingers
(the table's contact radius) and axis-parallel lines included."""

from __future__ import annotations

import numpy as np

from graspcore.path import Path
from graspcore.stability import _piece_frames


def test_line_frames_equal_the_general_evaluation() -> None:
    rng = np.random.default_rng(3)
    square = Path.polygon([[0, 0], [0.03, 0], [0.03, 0.02], [0, 0.02]]).to_contour()  # axis-parallel edges
    star = Path.polygon(rng.uniform(0.5, 1.0, (40, 1)) * np.column_stack(
        [np.cos(np.linspace(0, 2 * np.pi, 40, endpoint=False)), np.sin(np.linspace(0, 2 * np.pi, 40, endpoint=False))]
    )).to_contour()  # fmt: skip
    for contour in (square, star, square.with_contact_radius(0.004), star.with_contact_radius(0.01)):
        tab = np.asarray(contour.pieces, dtype=np.float64)
        k = rng.integers(0, tab.shape[0], 500)
        t = rng.uniform(0.0, 1.0, 500)
        t[:20] = [0.0, 1.0] * 10
        p0, n0 = _piece_frames(tab, k, t)
        p1, n1 = _piece_frames(tab, k, t, lines=True)
        np.testing.assert_array_equal(p1, p0)
        np.testing.assert_array_equal(n1, n0)
        assert np.array_equal(np.signbit(n1), np.signbit(n0))
