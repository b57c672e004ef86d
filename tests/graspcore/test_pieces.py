"""Piece tables (graspcore.pieces): the lengths of the pieces."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore import pieces as pc
from graspcore.contour import Contour
from graspcore.families import finger_offset
from tests.conftest import star_contour


def _random_table(rng: np.random.Generator, m: int, width: int) -> np.ndarray:
    tab = rng.normal(size=(m, width))
    tab[:, 0] = 0.0
    tab[:, -1] = 0.0
    arc = rng.random(m) < 0.3
    tab[arc, 0] = pc.PieceKind.ARC
    tab[arc, pc.ARC_R] = np.abs(tab[arc, pc.ARC_R]) + 0.1
    lin = ~arc & (rng.random(m) < 0.2)  # degree-1 rows: the exact branch
    nc = pc.poly_terms(tab)
    tab[lin, 3 : 1 + nc] = 0.0
    tab[lin, 3 + nc : 1 + 2 * nc] = 0.0
    return tab


@pytest.mark.parametrize("seed", range(6))
def test_piece_lengths_are_the_row_per_node_floats(seed: int) -> None:
    rng = np.random.default_rng(seed)
    tab = _random_table(rng, int(rng.integers(1, 400)), 14 if seed % 2 else 2 + 2 * 8)
    ref = pc._piece_lengths_reference(tab)
    assert np.array_equal(pc.piece_lengths(tab), ref)
    tab.flags.writeable = False  # the kept path: the first call computes, the second reads
    assert np.array_equal(pc.piece_lengths(tab), ref)
    assert np.array_equal(pc.piece_lengths(tab), ref)


@pytest.mark.parametrize("rho", [0.001, 0.004])
def test_piece_lengths_of_an_offset_are_the_reference(rho: float) -> None:
    off = finger_offset(star_contour(3, amplitude=0.3), rho)
    tab = np.asarray(off.pieces)
    assert tab.shape[0] > 50
    assert np.array_equal(pc.piece_lengths(tab), pc._piece_lengths_reference(np.array(tab)))


def test_piece_lengths_real_values() -> None:
    # the unit square's sides, an arc of radius 2 over 90°, and x = t³ on [0, 1] (length 1,
    # by the quadrature: the speed 3t² is a polynomial it integrates exactly)
    cubic = np.zeros(pc.WIDTH)
    cubic[pc.POLY_X + 3] = 1.0
    tab = np.array([pc.line_piece((0, 0), (1, 0)), pc.arc_piece((0, 0), 2.0, 0.0, np.pi / 2), cubic])
    np.testing.assert_allclose(pc.piece_lengths(tab), [1.0, np.pi, 1.0], rtol=1e-15)


def test_kept_lengths_are_shared_and_private() -> None:
    off = finger_offset(star_contour(5, amplitude=0.2), 0.002)
    again = Contour.from_pieces(off.pieces)  # what the helper process rebuilds: R in the last column
    a, b = pc.piece_lengths(off.pieces), pc.piece_lengths(again.pieces)
    assert np.array_equal(a, b)
    a[:] = -1.0  # a caller's copy: the kept lengths are not changed
    assert np.all(pc.piece_lengths(off.pieces) > 0)
    assert np.array_equal(pc.piece_lengths(off.pieces), b)
