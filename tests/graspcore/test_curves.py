"""graspcore.curves: the three curve sets of the ellipse (docs/MATH.md, "Ellipse"), and of contours with
lines and arcs (pieces stop at the joints, degenerate blocks are bands)."""

from __future__ import annotations

import numpy as np
import pytest

from graspcore.analysis import analyze
from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.curves import curve_sets, degenerate_blocks, degenerate_pairs, zero_set_residual
from graspcore.formats import load_contour
from graspcore.path import Path
from tests.graspcore.test_golden import SAMPLES


def test_the_anti_symmetry_set_is_the_chords_through_the_centre(ellipse: Contour) -> None:
    cs = curve_sets(grid_fields(ellipse, 64))
    L = ellipse.perimeter
    pts = np.concatenate(cs.anti_symmetry)
    assert pts.shape[0] > 50
    gap = np.remainder(pts[:, 1] - pts[:, 0], L)
    np.testing.assert_allclose(gap, L / 2, rtol=0, atol=1e-9 * L)
    centre = ellipse.point(ellipse.u_of_s(pts.ravel())).reshape(-1, 2, 2).mean(axis=1)
    np.testing.assert_allclose(centre, 0.0, atol=1e-9)


def test_every_set_lies_on_its_exact_zero_set(ellipse: Contour) -> None:
    cs = curve_sets(grid_fields(ellipse, 64))
    L = ellipse.perimeter
    for name in ("symmetry", "anti_symmetry", "critical"):
        pieces = cs.by_name(name)
        assert pieces, name
        pts = np.concatenate(pieces)
        assert np.all((pts >= 0) & (pts <= L))
        assert float(zero_set_residual(ellipse, name, pts).max()) < 1e-9, name
    assert cs.max_residual < 1e-9


def test_the_sets_do_not_depend_on_the_grid(ellipse: Contour) -> None:
    counts = {
        n: tuple(len(curve_sets(grid_fields(ellipse, n)).by_name(k)) for k in ("symmetry", "anti_symmetry"))
        for n in (48, 96)
    }
    assert counts[48] == counts[96]


# ------------------------------------------------------------------ piecewise contours and straight spans
RECT = [[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]


def _runs_of(contour: Contour, pts: np.ndarray) -> np.ndarray:
    """Run index (n, 2) of arc-length points, each taken just inside its run."""
    starts, _ = degenerate_pairs(contour)
    m = contour.n_pieces
    edges = contour.s_of_u(starts / m)
    edges[0] = 0.0
    return np.searchsorted(edges, pts, side="right") - 1


def test_a_rounded_rectangle_has_no_critical_set_and_its_sets_stop_at_the_joints() -> None:
    """80 × 40 with 5 mm fillets. On two lines and on one fillet det J ≡ 0 (drawn as bands); a
    finger on a line and one on a fillet have det J ∝ a1 = t1 · d⊥, zero only where the chord runs
    along the line, which the other fillets never reach; two different fillets (radius r) need
    a2 - a1 = l / r ≤ 2, i.e. a chord l ≤ 2r = 10 mm, but distinct fillets are at least 30 mm apart.
    So the critical set has no piece at all, at any grid (the tracer used to draw 48 pieces of
    grid noise along the joints), and every piece of the other sets lies in one block of pieces."""
    c = Path.rounded_polygon(RECT, 0.005).to_contour()
    counts = {}
    for n in (128, 256, 512):
        cs = analyze(c, grid=n).curves
        assert cs.critical == ()
        counts[n] = (len(cs.symmetry), len(cs.anti_symmetry))
        for name in ("symmetry", "anti_symmetry"):
            for poly in cs.by_name(name):
                assert float(zero_set_residual(c, name, poly).max()) < 1e-9
                mid = 0.5 * (poly[1:] + poly[:-1])  # segment midpoints: inside the block, not on its edge
                runs = _runs_of(c, mid)
                assert np.all(runs == runs[0]), name
        assert {b[0] for b in cs.degenerate} == {"critical", "symmetry", "anti_symmetry"}
    assert counts[128] == counts[256] == counts[512]


def test_the_wedge_sample_has_few_critical_pieces_whatever_the_grid() -> None:
    """The fig. 9 wedge is a B-spline whose straight sides are spans over collinear control
    points (κ ~ 1e-9 / L from their decimals): det J vanishes there to round-off, and the tracer
    drew 123-133 pieces of noise over the straight × straight block. The block is now a band;
    what remains is 18 pieces, 9 finger-swap pairs, the same at every grid, on the exact set."""
    c = load_contour(SAMPLES / "wedge.json")
    assert not c.is_piecewise
    _, pairs = degenerate_pairs(c)
    straight = np.diag(pairs["critical"])
    assert int(np.count_nonzero(straight)) == 2  # the two straight sides
    L = c.perimeter
    for n in (128, 256, 512):
        cs = analyze(c, grid=n).curves
        assert len(cs.critical) == 18, n
        # each piece's finger swap is another piece (the fields are swap-symmetric): 9 pairs
        keys = [frozenset(map(tuple, np.round(p / L, 9))) for p in cs.critical]
        swapped = [frozenset(map(tuple, np.round(p[:, ::-1] / L, 9))) for p in cs.critical]
        assert sorted(map(hash, keys)) == sorted(map(hash, swapped))
        assert all(k != w for k, w in zip(keys, swapped, strict=True))
        pts = np.concatenate(cs.critical)
        assert float(zero_set_residual(c, "critical", pts).max()) < 1e-9
        runs = _runs_of(c, pts)
        assert not np.any(pairs["critical"][runs[:, 0], runs[:, 1]])  # nothing on the straight × straight band


@pytest.mark.parametrize("n", [128, 512])
def test_the_slot_sets_do_not_depend_on_the_grid(n: int) -> None:
    slot = Path.slot(0.05, 0.01).to_contour()
    ref = analyze(slot, grid=256).curves
    cs = analyze(slot, grid=n).curves
    for name in ("symmetry", "anti_symmetry", "critical"):
        assert len(cs.by_name(name)) == len(ref.by_name(name)), name


def test_degenerate_pairs_merge_into_disjoint_rectangles_covering_them() -> None:
    """Random masks (and the all-True and all-False ones): the rectangles are disjoint and their
    union is the mask, entry for entry; all-True is one rectangle."""
    from graspcore.curves import _rectangles

    rng = np.random.default_rng(3)
    masks = [rng.random((k, k)) < p for k, p in ((1, 0.5), (7, 0.3), (40, 0.6), (40, 0.97))]
    masks += [np.ones((9, 9), dtype=bool), np.zeros((9, 9), dtype=bool)]
    for mask in masks:
        cover = np.zeros(mask.shape, dtype=np.int64)
        for r0, r1, c0, c1 in _rectangles(mask):
            cover[r0:r1, c0:c1] += 1
        assert np.array_equal(cover, mask.astype(np.int64))
    assert _rectangles(np.ones((9, 9), dtype=bool)).tolist() == [[0, 9, 0, 9]]


def test_a_polygons_critical_band_is_one_block() -> None:
    """Every pair of a polygon's lines has det J ≡ 0: one block [0, L]², not k² of them; the
    antiparallel pairs of a regular hexagon are its 3 opposite sides, both ways round."""
    hexagon = [[0.03 * np.cos(k * np.pi / 3), 0.03 * np.sin(k * np.pi / 3)] for k in range(6)]
    c = Path.polygon(np.array(hexagon)).to_contour()
    blocks = degenerate_blocks(c)
    crit = [b for b in blocks if b[0] == "critical"]
    assert crit == [("critical", 0.0, c.perimeter, 0.0, c.perimeter)]
    anti = [b for b in blocks if b[0] == "anti_symmetry"]
    side = c.perimeter / 6
    assert len(anti) == 6
    for _, a0, a1, b0, b1 in anti:
        assert a1 - a0 == pytest.approx(side) and b1 - b0 == pytest.approx(side)
        assert (b0 - a0) % c.perimeter == pytest.approx(3 * side)


def _hexagon() -> Contour:
    return Path.polygon(
        np.array([[0.03 * np.cos(k * np.pi / 3), 0.03 * np.sin(k * np.pi / 3)] for k in range(6)])
    ).to_contour()


def test_a_polygons_symmetry_set_is_one_exact_segment_per_ordered_pair_of_sides() -> None:
    """On a regular hexagon every ordered pair of distinct sides has one chord direction with
    α1 = α2 (d = (n2 - n1) / |n2 - n1|): 6 · 5 = 30 straight pieces, at every grid, on the
    exact zero set; n1 × n2 and κ1κ2 vanish only on degenerate blocks (no anti or critical
    piece). The grid tracer finds the same 30."""
    import graspcore.curves as curves_mod

    c = _hexagon()
    for n in (64, 256, 1024):
        cs = curve_sets(grid_fields(c, n))
        assert len(cs.symmetry) == 30 and cs.anti_symmetry == () and cs.critical == ()
        assert cs.max_residual < 1e-12
        for p in cs.symmetry:
            assert p.shape == (2, 2)
            inner = p[0] + np.array([[0.25], [0.5], [0.75]]) * (p[1] - p[0])  # off the joints
            assert float(zero_set_residual(c, "symmetry", inner).max()) < 1e-12
    traced = curves_mod._all_lines
    try:
        curves_mod._all_lines = lambda contour: False  # the grid tracer's answer
        assert len(curve_sets(grid_fields(c, 256)).symmetry) == 30
    finally:
        curves_mod._all_lines = traced


def test_a_random_polygons_symmetry_pieces_are_where_dense_sampling_sees_the_field_change_sign() -> None:
    """A 40-edge star: a block (side i × side j) holds a piece iff the symmetry field,
    sampled densely with the sides' own normals, changes sign between feasible neighbours
    away from the diagonal band (an independent check of the closed form)."""
    from benchmarks.scaling import star
    from graspcore.curves import _run_edges

    c = star(40)
    cs = curve_sets(grid_fields(c, 256))
    edges = _run_edges(c, np.arange(c.n_pieces))
    found = set()
    for p in cs.symmetry:
        mid = 0.5 * (p[0] + p[1])
        found.add((int(np.searchsorted(edges, mid[0]) - 1), int(np.searchsorted(edges, mid[1]) - 1)))
    from graspcore.pieces import end_points

    first, last = end_points(np.asarray(c.pieces))
    vec = last - first
    m = c.n_pieces
    q = (np.arange(48) + 0.5) / 48  # sample parameters inside each side
    L = c.perimeter
    sampled = set()
    for i in range(m):
        for j in range(m):
            if i == j:
                continue
            p1 = first[i] + q[:, None, None] * vec[i]  # (48, 1, 2)
            p2 = first[j] + q[None, :, None] * vec[j]  # (1, 48, 2)
            ch = p2 - p1
            ch /= np.linalg.norm(ch, axis=-1, keepdims=True)
            t1, t2 = vec[i] / np.linalg.norm(vec[i]), vec[j] / np.linalg.norm(vec[j])
            n1, n2 = np.array([t1[1], -t1[0]]), np.array([t2[1], -t2[0]])
            cb1, cb2 = -(ch @ n1), ch @ n2
            sb1, sb2 = -(ch[..., 1] * n1[0] - ch[..., 0] * n1[1]), ch[..., 1] * n2[0] - ch[..., 0] * n2[1]
            f = sb1 * cb2 + cb1 * sb2
            gap = np.abs(
                (edges[i] + q[:, None] * (edges[i + 1] - edges[i]))
                - (edges[j] + q[None, :] * (edges[j + 1] - edges[j]))
            )
            ok = (cb1 > 0) & (cb2 > 0) & (np.minimum(gap, L - gap) > cs.diagonal_band + 0.05 * L)
            change = (ok[1:] & ok[:-1] & (f[1:] * f[:-1] < 0)).any() or (
                ok[:, 1:] & ok[:, :-1] & (f[:, 1:] * f[:, :-1] < 0)
            ).any()
            if change:
                sampled.add((i, j))
    assert sampled and sampled <= found
    # what sampling cannot confirm is near the diagonal or cuts a corner of its block, less
    # than two samples long
    seg = {}
    for p in cs.symmetry:
        mid = 0.5 * (p[0] + p[1])
        seg[(int(np.searchsorted(edges, mid[0]) - 1), int(np.searchsorted(edges, mid[1]) - 1))] = p
    for i, j in found - sampled:
        p = seg[(i, j)]
        gap = np.abs(p[:, 0] - p[:, 1])
        near = float(np.min(np.minimum(gap, L - gap))) <= cs.diagonal_band + 0.05 * L
        short = np.all(np.abs(p[1] - p[0]) <= 2.0 / 48 * np.array([edges[i + 1] - edges[i], edges[j + 1] - edges[j]]))
        assert near or short, (i, j)


def test_a_polygons_degenerate_blocks_are_those_of_the_k2_pair_matrices() -> None:
    """The closed-form sets of a polygon list their degenerate blocks from sorted side
    directions (no k x k matrix): the same rectangles as degenerate_blocks over
    degenerate_pairs' matrices (the reference), on a hexagon (3 antiparallel pairs each way),
    a 48-edge gear (opposite teeth) and a star with no antiparallel sides."""
    from benchmarks.scaling import gear, star

    for c in (_hexagon(), gear(48), star(40)):
        cs = curve_sets(grid_fields(c, 64))
        assert cs.degenerate == degenerate_blocks(c)
    assert [b[0] for b in curve_sets(grid_fields(_hexagon(), 64)).degenerate].count("anti_symmetry") == 6


def test_polylines_is_a_sequence_of_read_only_views() -> None:
    from graspcore.curves import Polylines

    pts = np.arange(14.0).reshape(7, 2)
    pl = Polylines(pts, np.array([0, 2, 5, 7]))
    assert len(pl) == 3 and [p.shape[0] for p in pl] == [2, 3, 2]
    assert np.array_equal(pl[1], pts[2:5]) and np.array_equal(pl[-1], pts[5:7])
    assert not pl[0].flags.writeable
    assert pl == (pts[0:2], pts[2:5], pts[5:7]) and pl != (pts[0:2],)
    assert Polylines(np.zeros((0, 2)), np.array([0])) == ()
    import pickle

    assert pickle.loads(pickle.dumps(pl)) == pl
    with pytest.raises(IndexError):
        pl[3]
    with pytest.raises(ValueError, match="offsets"):
        Polylines(pts, np.array([0, 8]))


def test_a_polygons_symmetry_set_is_built_only_when_read() -> None:
    """The analysis of a polygon leaves its symmetry set unbuilt (k² segments only views
    read); reading it builds the segments :func:`_polygon_symmetry` gives, once, and a pickle
    carries the recipe, not the points (a 48-edge gear)."""
    import pickle

    from benchmarks.scaling import gear
    from graspcore.analysis import analyze
    from graspcore.curves import LazyPolylines, Polylines, _polygon_symmetry

    c = gear(48)
    cs = analyze(c, grid=64).curves
    sym = cs.symmetry
    assert isinstance(sym, LazyPolylines) and not sym.built
    assert cs.degenerate and cs.traced_residual == 0.0 and not sym.built  # blocks and band need no segments
    back = pickle.loads(pickle.dumps(cs))
    assert not back.symmetry.built
    want, worst = _polygon_symmetry(c, 64)  # the band of the 64 grid the curves are traced on
    assert len(sym) == len(want) > 100 and sym.built
    assert isinstance(sym.polylines, Polylines) and sym.polylines is sym.polylines  # built once
    assert np.array_equal(sym.points, want.points) and np.array_equal(sym.offsets, want.offsets)
    assert sym == want and back.symmetry == sym and list(sym)[3].shape == (2, 2)
    assert cs.max_residual == worst < 1e-12


@pytest.mark.parametrize("chunk", [1, 7, 10_000])
def test_polygon_symmetry_points_is_the_segments_and_their_mirrors(chunk: int) -> None:
    """``_polygon_c.polygon_symmetry_points`` writes :func:`polygon_symmetry`'s segments in
    place, each chunk of rows of pairs followed by its mirrors s1 <-> s2: the same floats, the
    same order, whatever the chunk (a 90-sided star polygon)."""
    from graspcore import _polygon_c
    from graspcore import pieces as _pieces
    from graspcore.curves import _run_edges

    ang = np.linspace(0.0, 2 * np.pi, 90, endpoint=False)
    r = 1.0 + 0.15 * np.cos(3 * ang) + 0.05 * np.sin(7 * ang)
    contour = Path.polygon(np.column_stack([r * np.cos(ang), r * np.sin(ang)])).to_contour()
    tab = np.asarray(contour.pieces)
    m, L = tab.shape[0], contour.perimeter
    first, last = _pieces.end_points(tab)
    edges = _run_edges(contour, np.arange(m))
    t = last - first
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    nrm = np.stack([t[:, 1], -t[:, 0]], axis=1)
    args = (np.ascontiguousarray(first), np.ascontiguousarray(t), nrm, np.diff(edges), edges, L, 0.01 * L, 1e-12 * L)
    gi, _, p, worst = _polygon_c.polygon_symmetry(*args)
    parts = []
    for c0 in range(0, m, chunk):
        rows = (gi >= c0) & (gi < c0 + chunk)
        parts.extend((p[rows], p[rows][:, :, ::-1]))
    want = np.concatenate(parts).reshape(-1, 2)
    pts, worst2 = _polygon_c.polygon_symmetry_points(*args, chunk)
    assert p.shape[0] > 500  # many pairs of sides of a star have a segment
    np.testing.assert_array_equal(pts, want)
    assert worst2 == worst < 1e-9
