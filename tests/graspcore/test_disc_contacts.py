"""Disc fingers judged at their contact points (MATH.md, "Disc fingers: S at the contact points").

The analysed contour is the R-offset of the part (the disc centres) and carries R
(``Contour.contact_radius``); S, α, J and the curve sets are those of the contacts
p = c - R n on the part. References: the point-finger analysis of the part at the same
contacts, closed forms on the hex nut, finite differences for J.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspcore.analysis import analyze_fingers, nearest_u
from graspcore.contour import Contour
from graspcore.cspace import grid_fields
from graspcore.errors import ContourError
from graspcore.families import finger_offset
from graspcore.formats import load_contour
from graspcore.grasp import evaluate_grasp, evaluate_grasps, fields_at, pair_fields

SAMPLES = Path(__file__).resolve().parents[2] / "samples"
HEX = SAMPLES / "cad" / "hex_nut.dxf"  # 19 mm across the flats, a flat facing ±x


def _off_centre(contour: Contour, across: float, shift: float) -> tuple[float, float]:
    """Parameters of the grasp across the ±x flats, ``shift`` off centre in opposite directions."""
    pts = np.array([[-across / 2, -shift], [across / 2, shift]])
    u = nearest_u(contour, pts)
    assert contour.point(u) == pytest.approx(pts, abs=1e-12)
    return float(u[0]), float(u[1])


def test_hex_off_centre_grasp_needs_the_friction_of_its_contacts() -> None:
    """Across the 19 mm hex, 1.5 mm off centre in opposite directions: tan α = 3/19 = 0.158 at
    the contacts, for 4 mm and 0.5 mm discs alike; between the 4 mm disc centres it would be
    3/27 = 0.111 (what the offset alone gave)."""
    part = load_contour(HEX)
    point = evaluate_grasp(part, *_off_centre(part, 0.019, 0.0015))
    assert point.friction == pytest.approx(3 / 19, rel=1e-12)
    for radius in (0.004, 0.0005):
        off = finger_offset(part, radius)
        assert off.contact_radius == radius
        g = evaluate_grasp(off, *_off_centre(off, 0.019 + 2 * radius, 0.0015))
        assert g.friction == pytest.approx(3 / 19, rel=1e-12)
        assert g.alpha == pytest.approx(point.alpha, abs=1e-12)
        assert g.length == pytest.approx(point.length, rel=1e-12)  # the chord between the contacts
        assert g.points == pytest.approx(point.points + radius * point.normals, abs=1e-12)  # the centres
    centres = finger_offset(part, 0.004).with_contact_radius(0.0)
    g = evaluate_grasp(centres, *_off_centre(centres, 0.027, 0.0015))
    assert g.friction == pytest.approx(3 / 27, rel=1e-12)


def _contact_pairs(
    part: Contour, radius: float, rng: np.random.Generator, m: int = 400, tol: float = 1e-12
) -> tuple[Contour, np.ndarray, np.ndarray]:
    """Random feasible disc grasps (S < 10) on the offset and the part's parameters of their
    contacts (which lie within ``tol`` of the part)."""
    off = finger_offset(part, radius)
    u = rng.random((m, 2))
    gs = evaluate_grasps(off, u[:, 0].copy(), u[:, 1].copy())
    keep = [k for k, g in enumerate(gs) if g.friction < 10 and abs(u[k, 0] - u[k, 1]) > 0.02]
    u = u[keep]
    p = np.stack([gs[k].points - radius * gs[k].normals for k in keep])  # (k, 2, 2)
    on_part = nearest_u(part, p.reshape(-1, 2)).reshape(-1, 2)
    assert part.point(on_part.ravel()) == pytest.approx(p.reshape(-1, 2), abs=tol)
    return off, u, on_part


@pytest.mark.parametrize(
    ("name", "radius", "exact"),
    [
        ("cad/rounded_triangle.dxf", 0.004, True),
        ("cad/rounded_triangle.dxf", 0.0005, True),
        ("ellipse.json", 0.004, False),
    ],
)
def test_disc_and_point_fingers_agree_at_the_same_contacts(name: str, radius: float, exact: bool) -> None:
    """S and α of a disc grasp equal the point-finger values at its contacts, and J in the
    offset's arc length is the part's J scaled by λ_i = ds_part/dσ = 1 - R κ_i.

    Lines and arcs offset exactly: 1e-9. A B-spline's offset is cubic Hermite pieces within
    1e-7 of the size (MATH.md): its contacts are within 1e-8 m of the part (measured 6e-9 on the
    ellipse) and its normals within 1e-5 rad, which bounds the agreement there."""
    part = load_contour(SAMPLES / name)
    off, u, on_part = _contact_pairs(part, radius, np.random.default_rng(3), tol=1e-12 if exact else 1e-8)
    assert len(u) > 100
    disc = evaluate_grasps(off, u[:, 0].copy(), u[:, 1].copy())
    point = evaluate_grasps(part, on_part[:, 0].copy(), on_part[:, 1].copy())
    tol = 1e-9 if exact else 2e-5
    for d, p in zip(disc, point, strict=True):
        assert d.friction == pytest.approx(p.friction, rel=10 * tol, abs=tol)
        assert d.alpha == pytest.approx(p.alpha, abs=tol)
        assert d.normals == pytest.approx(p.normals, abs=tol)
        if exact:
            lam = 1.0 - radius * d.kappa
            scale = np.max(np.abs(p.jacobian * lam[None, :])) + 1.0
            assert d.jacobian == pytest.approx(p.jacobian * lam[None, :], abs=1e-7 * scale)


def test_disc_s_of_a_bspline_centre_path_is_the_s_of_its_contacts() -> None:
    """A B-spline taken as the disc centres' path itself (its inner parallel curve is the part,
    exact by construction): S and α from the kernels equal S of the contacts p = c - R n with
    the normals n, computed here from the vectors (1e-9)."""
    centres = load_contour(SAMPLES / "kidney.json")
    radius = 0.5 / float(np.max(centres.dense_frames[:, 4]))  # λ = 1 - R κ >= 1/2: a regular part
    disc = centres.with_contact_radius(radius)
    rng = np.random.default_rng(11)
    u1, u2 = rng.random(2000), rng.random(2000)
    gs = evaluate_grasps(disc, u1, u2)
    fr1, fr2 = centres.frame(u1), centres.frame(u2)
    p1, p2 = fr1.r - radius * fr1.n, fr2.r - radius * fr2.n
    d = (p2 - p1) / np.hypot(*(p2 - p1).T)[:, None]

    # α1: from -n1 to d; α2: minus the angle from -n2 to -d (MATH.md, "A grasp")
    def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]

    a1 = np.arctan2(cross(-fr1.n, d), np.einsum("ij,ij->i", -fr1.n, d))
    a2 = -np.arctan2(cross(-fr2.n, -d), np.einsum("ij,ij->i", -fr2.n, -d))
    feasible = (np.abs(a1) < np.pi / 2) & (np.abs(a2) < np.pi / 2)
    s = np.where(feasible, np.maximum(np.abs(np.tan(a1)), np.abs(np.tan(a2))), np.inf)
    got_s = np.array([g.friction for g in gs])
    assert np.array_equal(np.isfinite(got_s), np.isfinite(s))
    fin = np.isfinite(s) & (s < 100)
    assert fin.sum() > 300
    assert got_s[fin] == pytest.approx(s[fin], rel=1e-9, abs=1e-12)
    got_a = np.array([g.alpha for g in gs])
    assert got_a[fin] == pytest.approx(np.stack([a1, a2], axis=1)[fin], abs=1e-9)


def test_disc_jacobian_is_the_derivative_of_alpha_along_the_offset() -> None:
    """J = ∂(α1, α2)/∂(σ1, σ2) by central differences along the offset (kidney B-spline, 4 mm;
    pairs away from the Hermite pieces' joints, where κ and J jump)."""
    part = load_contour(SAMPLES / "kidney.json")
    off = finger_offset(part, 0.004)
    rng = np.random.default_rng(5)
    h = 1e-6 * off.perimeter
    m = off.n_pieces
    done = 0
    for u1, u2 in rng.random((200, 2)):
        x = np.array([u1, u2]) * m
        if abs(u1 - u2) < 0.05 or np.any(np.abs(x - np.rint(x)) < 0.01):
            continue
        g = evaluate_grasp(off, u1, u2)
        if not g.friction < 10:
            continue
        s = off.s_of_u(np.array([u1, u2]))
        num = np.empty((2, 2))
        for i in range(2):
            plus, minus = s.copy(), s.copy()
            plus[i] += h
            minus[i] -= h
            up, um = off.u_of_s(np.mod(plus, off.perimeter)), off.u_of_s(np.mod(minus, off.perimeter))
            num[:, i] = (evaluate_grasp(off, *up).alpha - evaluate_grasp(off, *um).alpha) / (2 * h)
        assert g.jacobian == pytest.approx(num, rel=1e-5, abs=1e-5 * np.max(np.abs(num)))
        done += 1
    assert done > 30


def test_kernels_match_the_numpy_reference_with_a_contact_radius() -> None:
    """The compiled pair fields and grids take R from the table; the numpy pair_fields takes it
    as an argument: they agree, and R = 0 is the point-finger contour bit for bit."""
    part = load_contour(SAMPLES / "kidney.json")
    off = finger_offset(part, 0.004)
    rng = np.random.default_rng(8)
    u1, u2 = rng.random(300), rng.random(300)
    got = fields_at(off, u1, u2)
    ref = pair_fields(off.frame(u1), off.frame(u2), contact_radius=0.004)
    for name in ("cos_b1", "sin_b1", "cos_b2", "sin_b2", "length", "a1", "a2", "critical", "symmetry"):
        assert getattr(got, name) == pytest.approx(getattr(ref, name), rel=1e-9, abs=1e-12), name
    g = grid_fields(off, 64)
    fr = g.frame
    idx = np.arange(64)
    grid_ref = pair_fields(fr, fr, idx[:, None], idx[None, :], contact_radius=0.004)
    assert g.pairs.critical == pytest.approx(grid_ref.critical, rel=1e-9, abs=1e-15)
    assert np.array_equal(np.isfinite(g.pairs.friction), np.isfinite(grid_ref.friction))
    fin = np.isfinite(grid_ref.friction)
    assert g.pairs.friction[fin] == pytest.approx(grid_ref.friction[fin], rel=1e-9)
    plain = off.with_contact_radius(0.0)
    a, b = fields_at(plain, u1, u2), pair_fields(plain.frame(u1), plain.frame(u2))
    for name in ("cos_b1", "sin_b1", "length", "a1", "a2"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12, abs=1e-15)
    assert np.array_equal(plain.pieces, finger_offset(part, 0.004).piece_table)  # R only in the last column
    assert np.all(off.pieces[:, -1] == 0.004) and np.all(plain.pieces[:, -1] == 0.0)


def test_hex_seeds_are_the_point_finger_seeds() -> None:
    """At R = 4 mm the hex's type 1 seeds touch where the point fingers' do: the three face
    families (face centres, safe ±3.8 mm) and the three long diagonals (the disc on each corner)."""
    part = load_contour(HEX)
    point = analyze_fingers(part, 0.0, mu_static=0.2)
    disc = analyze_fingers(part, 0.004, mu_static=0.2)

    def type1(a):  # type: ignore[no-untyped-def]
        keys = []
        for sd in a.seeds:
            if sd.type == "1":
                p = np.round(a.contacts(sd.grasp) * 1e6) / 1e6 + 0.0  # 1 µm, no -0
                keys.append((getattr(sd, "display_kind", sd.kind), tuple(map(tuple, p[np.lexsort(p.T[::-1])]))))
        return sorted(keys)

    assert type1(disc) == type1(point)
    fams = [sd for sd in disc.seeds if getattr(sd, "display_kind", "") == "family"]
    assert len(fams) == 3
    for sd in fams:
        assert sd.grasp.friction < 1e-12 and sd.grasp.length == pytest.approx(0.019, rel=1e-12)
        assert sd.safe_range == pytest.approx([0.0038, 0.0038], rel=1e-9)
    # a disc on a corner rolls: its contact stays on the corner while its normal turns at 1/R,
    # so with the other finger fixed α = σ/R and S = μ at σ = R atan μ
    corners = [sd for sd in disc.seeds if sd.type == "1" and sd not in fams]
    assert len(corners) == 3
    for sd in corners:
        assert sd.grasp.det_j == pytest.approx(-1 / 0.004**2, rel=1e-6)
        assert sd.safe_range == pytest.approx([0.004 * np.arctan(0.2)] * 2, rel=1e-6)


def test_disc_critical_set_and_type2_seeds_are_those_of_the_contact_s() -> None:
    """The critical set's exact points have det J = 0 of the contact J, and type 2 seeds satisfy
    their two equations (2s: α1 = α2; 2a: n1 × n2 = 0) with det J = 0 (kidney, R = 4 mm)."""
    part = load_contour(SAMPLES / "kidney.json")
    a = analyze_fingers(part, 0.004, grid=128, mu_static=0.2)
    off = a.contour
    pts = np.concatenate([np.asarray(p) for p in a.curves.critical])
    u = off.u_of_s(pts.ravel()).reshape(-1, 2)
    # the offset of a B-spline is C1 cubic Hermite pieces: κ, and the critical field with it,
    # jump at their joints, where a piece of the set ends (evaluated one-sided there)
    x = u * off.n_pieces
    inside = np.all(np.abs(x - np.rint(x)) > 1e-9, axis=1)
    u = u[inside]
    assert len(u) > 200
    gs = evaluate_grasps(off, u[:, 0].copy(), u[:, 1].copy())
    for g in gs:
        k, ell = np.abs(g.kappa), g.length
        scale = k[0] * k[1] * ell**2 + ell * (k[0] + k[1])  # of l² det J's terms
        assert abs(g.det_j) * ell**2 <= 1e-9 * scale
    type2 = [sd for sd in a.seeds if sd.type in ("2s", "2a")]
    assert type2
    for sd in type2:
        g = sd.grasp
        k, ell = np.abs(g.kappa), g.length
        assert abs(g.det_j) * ell**2 <= 1e-9 * (k[0] * k[1] * ell**2 + ell * (k[0] + k[1]))
        if sd.type == "2s":
            assert g.alpha[0] == pytest.approx(g.alpha[1], abs=1e-9)
        else:
            assert g.alpha[0] == pytest.approx(-g.alpha[1], abs=1e-9)


def test_mujoco_holds_the_off_centre_hex_grasp_from_its_contact_s() -> None:
    """The hex grasp 1.5 mm off centre (S = 0.158 at the contacts) with 4 mm and 0.5 mm discs:
    MuJoCo holds it at μ = 0.2 and it slips at μ = 0.1, as the contact S says (the disc-centre
    S, 0.111, would have predicted a hold at 0.15 for the 4 mm discs)."""
    pytest.importorskip("mujoco")
    from graspcore.gripper import thin
    from graspcore.physics import build_model, run_trial

    part = load_contour(HEX)
    a = analyze_fingers(part, 0.004, grid=64, mu_static=0.2)
    g = a.on_part(evaluate_grasp(a.contour, *_off_centre(a.contour, 0.027, 0.0015)))
    assert g.friction == pytest.approx(3 / 19, rel=1e-12)
    assert g.points == pytest.approx(np.array([[-0.0095, -0.0015], [0.0095, 0.0015]]), abs=1e-12)
    for radius in (0.004, 0.0005):
        gm = build_model(part, thin(radius=radius))
        held = run_trial(gm, g, 0.2)
        assert held.held and held.predicted_hold, (radius, held.outcome)
        slipped = run_trial(gm, g, 0.1)
        assert not slipped.held and not slipped.predicted_hold, (radius, slipped.outcome)


def test_the_contact_radius_survives_a_round_trip_through_the_piece_table() -> None:
    """``Contour.from_pieces(c.pieces)`` (how the app sends a contour to its analysis process)
    keeps R, stripped from the stored table; a ragged last column is refused in one line."""
    off = finger_offset(load_contour(HEX), 0.004)
    back = Contour.from_pieces(off.pieces)
    assert back.contact_radius == 0.004 and np.array_equal(back.pieces, off.pieces)
    assert np.all(back.piece_table[:, -1] == 0)
    moved = off.transformed(rotation=0.3, translation=(0.01, 0.0), scale=2.0)
    assert moved.contact_radius == 0.008
    bad = np.array(off.pieces)
    bad[0, -1] = 0.001
    with pytest.raises(ContourError, match="contact radius"):
        Contour.from_pieces(bad)


def test_on_parts_is_on_part_of_each_grasp_bit_for_bit() -> None:
    """The batched map to the part (one nearest-point search for all contacts, each pair
    refined as if alone) gives exactly :meth:`Analysis.on_part` of each grasp: on the hex nut's
    4 mm offset, its seeds and 40 grasps along the offset (its lines and corner arcs)."""
    a = analyze_fingers(load_contour(HEX), 0.004, grid=32)
    u = np.random.default_rng(4).uniform(0.0, 1.0, (40, 2))
    grasps = [sd.grasp for sd in a.seeds] + list(evaluate_grasps(a.contour, u[:, 0].copy(), u[:, 1].copy()))
    one = [a.on_part(g) for g in grasps]
    many = a.on_parts(grasps)
    assert len(many) == len(one) > 40
    for x, y in zip(one, many, strict=True):
        for name in ("u", "s", "points", "kappa", "normals", "alpha"):
            assert np.array_equal(getattr(x, name), getattr(y, name)), name
    assert a.on_parts([]) == []


def test_nearest_u_kd_tree_start_is_the_brute_force_one() -> None:
    """nearest_u's start sample (KD-tree candidates compared by np.hypot, the first of equal
    ones) is the brute-force argmin over all dense samples, ties and far points included."""
    from graspcore.analysis import _nearest_sample

    c = load_contour(Path(__file__).resolve().parents[2] / "samples" / "star.json")
    dense = np.asarray(c.dense_points)
    rng = np.random.default_rng(5)
    lo, hi = dense.min(axis=0), dense.max(axis=0)
    p = np.concatenate([rng.uniform(lo - 0.02, hi + 0.02, (300, 2)), dense[::7], 0.5 * (dense[:-1:5] + dense[1::5])])
    want = np.argmin(np.hypot(dense[None, :, 0] - p[:, None, 0], dense[None, :, 1] - p[:, None, 1]), axis=1)
    assert np.array_equal(_nearest_sample(c, dense, p), want)
