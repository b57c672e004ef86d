"""app.compute: the helper process's rebuild of a contour."""

from __future__ import annotations

import pickle

import numpy as np

from app.compute import _rebuilt_pieces, _remote_analyze
from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.families import finger_offset
from tests.conftest import star_contour


def test_rebuilt_pieces_is_the_checked_contour() -> None:
    off = finger_offset(star_contour(2, amplitude=0.25), 0.003)
    sent = pickle.loads(pickle.dumps(np.asarray(off.pieces)))  # as the helper receives it
    checked, rebuilt = Contour.from_pieces(sent), _rebuilt_pieces(sent)
    assert rebuilt.contact_radius == checked.contact_radius == 0.003
    assert np.array_equal(rebuilt.pieces, checked.pieces)
    assert not rebuilt.pieces.flags.writeable
    assert rebuilt.input_was_clockwise is checked.input_was_clockwise is False
    assert rebuilt.perimeter == checked.perimeter


def test_remote_analysis_of_an_offset_has_the_seeds_of_the_local_one() -> None:
    off = finger_offset(star_contour(4, amplitude=0.2), 0.002)
    remote = _remote_analyze(pickle.loads(pickle.dumps(np.asarray(off.pieces))), 0, 64, 0.05)
    local = analyze(off, grid=64, mu_static=0.05)
    assert len(remote.seeds) == len(local.seeds) > 0
    for a, b in zip(remote.seeds, local.seeds, strict=True):
        assert (a.type, a.kind) == (b.type, b.kind)
        assert np.array_equal(a.grasp.s, b.grasp.s)
