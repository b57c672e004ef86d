"""(Re)create the built-in sample contours in this folder, deterministically.

Usage::

    python samples/make_samples.py            # write the *.json samples and gear_points.csv
    python samples/make_samples.py --check    # rebuild in memory, compare with the files on
                                              # disk and re-verify the numbers quoted in the
                                              # descriptions (about a second)

Every outline is authored for this project (numbers below); nothing is traced from the
paper's figures. Units are metres. Each ``*.json`` file is the canonical exchange form of
``docs/MATH.md`` (a uniform periodic cubic B-spline given by its control polygon, counter-
clockwise) plus a ``name`` and a ``description``. Coordinates are rounded to 1e-12 m so that
the files do not depend on the last bits of the linear algebra.

Construction methods:

* analytic outlines (ellipse, polar curves, profiles) are sampled densely and fitted with
  :func:`graspcore.contour.fit_points` at a fixed number of control points;
* the plug is a polyline of lines and arcs, resampled uniformly by arc length, smoothed by a
  compactly supported cubic-B-spline kernel (concave fillets, C² joints), made slightly
  convex face by face, and resampled into its own control polygon (no fitting ripples);
* the wedges are given directly by their control polygons: control points on a straight line
  give an exactly straight piece of curve, so the unperturbed wedge has truly straight sides.

The S values and parameters quoted in the descriptions of fig6_blob and wedge_perturbed were
found on a dense (u1, u2) grid of S and refined on the spline; ``--check`` re-finds them.

Only numpy and graspcore are used.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE.parent) not in sys.path:
    sys.path.insert(0, str(HERE.parent))

from graspcore.contour import Contour, fit_points  # noqa: E402

DECIMALS = 12
N_DENSE = 4000  # dense samples of analytic outlines before fitting


@dataclass(frozen=True)
class Sample:
    name: str
    description: str
    contour: Contour


# --------------------------------------------------------------------------- helpers
def _fit(points: np.ndarray, n_control: int, start: tuple[float, float]) -> Contour:
    """Fit ``n_control`` control points, then renumber them cyclically so that ``u = 0`` is
    the segment start closest to ``start`` (an exact reparametrisation ``u -> u + k/n``)."""
    contour = fit_points(points, n_control=n_control).contour
    return _start_near(contour, start)


def _start_near(contour: Contour, start: tuple[float, float]) -> Contour:
    n = contour.n_control
    knots = contour.point(np.arange(n) / n)
    k = int(np.argmin(np.hypot(knots[:, 0] - start[0], knots[:, 1] - start[1])))
    return Contour.from_control_points(np.roll(np.asarray(contour.control_points), -k, axis=0), contour.degree)


def _resample_closed(poly: np.ndarray, n: int) -> np.ndarray:
    """``n`` points uniformly spaced by arc length along the closed polyline ``poly`` (m, 2).

    The first output point is ``poly[0]``.
    """
    closed = np.vstack([poly, poly[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(n) * (cum[-1] / n)
    x = np.interp(s, cum, closed[:, 0])
    y = np.interp(s, cum, closed[:, 1])
    return np.stack([x, y], axis=1)


def _smooth_closed(pts: np.ndarray, half_width: int) -> np.ndarray:
    """Periodic convolution of uniformly spaced closed samples with a cubic B-spline kernel.

    The kernel has compact support (``2 * half_width + 1`` samples), so samples farther
    than ``half_width`` from any corner stay exactly where they are (a straight run stays
    straight); corners are replaced by C² roundings whose size is about the half width.
    """
    x = np.linspace(-2.0, 2.0, 2 * half_width + 1)
    ax = np.abs(x)
    k = np.where(ax < 1, 2 / 3 - ax**2 + ax**3 / 2, np.where(ax < 2, (2 - ax) ** 3 / 6, 0.0))
    k /= k.sum()
    out = np.zeros_like(pts)
    for off, w in zip(range(-half_width, half_width + 1), k, strict=True):
        out += w * np.roll(pts, -off, axis=0)
    return out


def _arc(centre: tuple[float, float], radius: float, a0: float, a1: float, n: int) -> np.ndarray:
    """``n`` points on a circular arc from angle a0 to a1 (radians), both ends included."""
    a = np.linspace(a0, a1, n)
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1)


# --------------------------------------------------------------------------- 1. ellipse
ELLIPSE_A, ELLIPSE_B = 0.06, 0.04


def ellipse() -> Sample:
    a, b = ELLIPSE_A, ELLIPSE_B
    t = 2 * np.pi * np.arange(N_DENSE) / N_DENSE
    contour = _fit(np.stack([a * np.cos(t), b * np.sin(t)], axis=1), 64, (a, 0.0))
    s_max = (a * a - b * b) / (2 * a * b)
    desc = (
        f"Fig. 11: ellipse x = a cos t, y = b sin t with a = {a} m, b = {b} m, centred at the origin, "
        f"major axis along x (least-squares fit of {N_DENSE} exact samples, 64 control points, "
        "u = 0 at (a, 0)). Analytic values: type 1 seeds on the major axis (dynamically unstable) "
        "and the minor axis (conditionally stable); along the anti-symmetry set (chords through "
        f"the centre) S rises from 0 at the axes to (a^2 - b^2)/(2ab) = {s_max:.6f} at t = pi/4, 3pi/4 "
        "(two type 2a saddles); no type 2s points."
    )
    return Sample("ellipse", desc, contour)


# --------------------------------------------------------------------------- 2. fig. 6 blob
# ln r(theta) = ln R + sum of pi-periodic terms in phi = theta - pi/2, so r(theta + pi) = r(theta)
# (point symmetric). Along a chord through the centre, tan(alpha) = (ln r)'(theta); at phi = 0:
#   (ln r)'   = 2 B1 + 4 B2            = 0.2   (the chord is not normal: S = 0.2)
#   (ln r)''  = -4 A1 - 16 A2          = 0     (so the chord lies on the critical set)
#   (ln r)''' = -8 B1 - 64 B2          = 1.12  (> 0: S has a minimum along the ridge)
BLOB_R = 0.04
BLOB_A1, BLOB_B1, BLOB_A2, BLOB_B2 = 0.15, 0.18, -0.0375, -0.04


def blob_radius(theta: np.ndarray) -> np.ndarray:
    ph = theta - np.pi / 2
    h = BLOB_A1 * np.cos(2 * ph) + BLOB_B1 * np.sin(2 * ph) + BLOB_A2 * np.cos(4 * ph) + BLOB_B2 * np.sin(4 * ph)
    return BLOB_R * np.exp(h)


def fig6_blob() -> Sample:
    th = 2 * np.pi * np.arange(N_DENSE) / N_DENSE
    r = blob_radius(th)
    contour = _fit(np.stack([r * np.cos(th), r * np.sin(th)], axis=1), 64, (float(r[0]), 0.0))
    desc = (
        "In the spirit of figs. 6/7: a point-symmetric closed curve in polar form "
        f"r(theta) = {BLOB_R} m * exp({BLOB_A1} cos 2p + {BLOB_B1} sin 2p {BLOB_A2:+} cos 4p {BLOB_B2:+} sin 4p), "
        "p = theta - pi/2, fitted with 64 control points (u = 0 at theta = 0). The vertical chord "
        "(theta = pi/2, 3pi/2) passes through the centre, so alpha1 = -alpha2 (anti-symmetry set); "
        "tan alpha = (ln r)' = 0.2 there, (ln r)'' = 0 puts it on the critical set and (ln r)''' > 0 "
        "makes it a minimum along the set; both fingers are convex with kappa*l/cos(alpha) = 2, so S is "
        "V-shaped across it. Verified on a dense S grid (local minimum, refined on the spline): an "
        "isolated type 2a seed with S = 0.2000 at u = (0.2245, 0.7245), fingers at theta = 90.1 and "
        "270.1 deg (the exact polar curve has it at 90 and 270 deg), besides 4 type 1 seeds: 5 "
        "distinct minima of S, as in fig. 6b."
    )
    return Sample("fig6_blob", desc, contour)


# --------------------------------------------------------------------------- 3. wedges (fig. 9)
WEDGE_SIDE = 0.10  # length of the two long sides (m), apex angle 60 degrees
WEDGE_STEP = 0.005  # control point spacing along the sides and the base (m)
WEDGE_APEX_RADIUS = 0.004  # radius of the arc the apex control points sit on
WEDGE_BASE_SAG = 0.009  # height of the convex (parabolic) base above its corners
# perturbation of wedge_perturbed: a shallow inward dent of depth DENT_A and width DENT_SIGMA,
# centred DENT_T0 from the apex, on both sides (mirror symmetric). An inward dent (not an
# outward bump) keeps the side angle monotone between the dent and the apex rounding, so the
# mirror pairs have exactly one local minimum of S (the seed) and one saddle per side pair.
DENT_A, DENT_SIGMA, DENT_T0 = 0.0008, 0.015, 0.05


def wedge_control_points(dent: float = 0.0) -> np.ndarray:
    """Control polygon of the fig. 9 wedge (apex at the origin, axis along +y), CCW.

    The sides are rows of collinear control points (exactly straight curve pieces); the apex
    control points lie on a 4 mm arc tangent to both sides, the base corners are single
    control points rounded by the spline. ``dent`` moves the side control points inward by
    ``dent * exp(-((t - t0)/sigma)^2)`` (t = distance from the apex). ``P_1`` is the apex tip,
    so ``r(0)`` is the tip and ``r(u)``, ``r(1 - u)`` are mirror images.
    """
    half = math.radians(30.0)
    e_r = np.array([math.sin(half), math.cos(half)])  # along the right side, from the apex
    n_r = np.array([math.cos(half), -math.sin(half)])  # its outward normal
    mirror = np.array([-1.0, 1.0])
    rho = WEDGE_APEX_RADIUS
    centre = np.array([0.0, rho / math.sin(half)])
    d0 = rho / math.tan(half)  # tangent points of the apex arc, from the apex
    ns = round((WEDGE_SIDE - d0) / WEDGE_STEP)
    t = d0 + np.arange(ns + 1) * ((WEDGE_SIDE - d0) / ns)  # t[0]: tangent point, t[-1]: corner
    w = dent * np.exp(-(((t - DENT_T0) / DENT_SIGMA) ** 2))
    w[[0, -1]] = 0.0
    right = t[:, None] * e_r - w[:, None] * n_r
    ang = np.radians([-90.0, -60.0])  # apex arc points between the tip and the tangent point
    apex_right = centre + rho * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    corner = right[-1]
    # base: a parabolic arc through the two corners (curvature varies along it: a circular arc
    # would make every chord of the base a mirror pair, a degenerate 2-D symmetry set)
    nb = 2 * round(corner[0] / WEDGE_STEP)  # base intervals, even: a base point on the axis
    xb = corner[0] * (1 - 2 * np.arange(1, nb // 2 + 1) / nb)  # from the corner to x = 0
    base_right = np.stack([xb, corner[1] + WEDGE_BASE_SAG * (1 - (xb / corner[0]) ** 2)], axis=1)
    half_poly = np.vstack([apex_right, right, base_right])  # tip ... base point on the axis
    other = (half_poly[1:-1] * mirror)[::-1]
    poly = np.vstack([half_poly, other])
    poly[:, 0] = np.where(np.abs(poly[:, 0]) < 1e-15, 0.0, poly[:, 0])
    return np.roll(poly, 1, axis=0)  # the tip becomes P_1: u = 0 is the apex tip


def wedge() -> Sample:
    contour = Contour.from_control_points(wedge_control_points(0.0))
    desc = (
        "Fig. 9a: a piece of an equilateral triangle - apex angle 60 deg (the lines of the sides "
        f"meet at the origin), axis of symmetry along +y, two exactly straight sides {WEDGE_SIDE} m long "
        f"(rows of collinear control points every ~{WEDGE_STEP} m), closed by a convex parabolic base arc "
        f"rising {WEDGE_BASE_SAG} m above the corners; apex and base corners rounded (smallest radii of "
        "curvature 3.5 mm and 1.3 mm). u = 0 at the apex. Mirror-symmetric finger pairs on the two "
        "straight sides form a continuum (a line in C-space) that all need the same friction "
        "S = tan 30 deg = 0.57735: non-generic, no isolated minimum there. Same control point count "
        "as wedge_perturbed (for morphing)."
    )
    return Sample("wedge", desc, contour)


def wedge_perturbed() -> Sample:
    contour = Contour.from_control_points(wedge_control_points(DENT_A))
    desc = (
        "Fig. 9b: the wedge with a shallow smooth inward dent on both long sides (side control points "
        f"moved in by {DENT_A} m * exp(-((t - {DENT_T0})/{DENT_SIGMA})^2), t = distance from the apex; "
        "still mirror symmetric). On the apex side of the dent each side has an inflection where it is "
        "steepest; the mirror pair of fingers there is an isolated type 2s seed (both fingers at "
        "inflections: S is V-shaped across the symmetry set and minimal along it). Verified on a dense "
        "S grid (local minimum, refined on the spline): isolated minimum S = 0.5218 (alpha1 = alpha2 = "
        "27.55 deg, below tan 30 deg = 0.5774) at u = (0.1375, 0.8625), fingers at (+-0.0191, 0.0339) m on "
        "the two long sides (38.9 mm from the apex), chord horizontal; the other inflection pair "
        "(S = 0.636) is a type 2s saddle. Same control point count as wedge."
    )
    return Sample("wedge_perturbed", desc, contour)


# --------------------------------------------------------------------------- 4. plug (fig. 3)
PLUG_N = 48


def plug() -> Sample:
    hx, hy, rc = 0.025, 0.020, 0.006  # body half-width, half-height, corner radius
    sw0, sw1, sl = 0.008, 0.0055, 0.014  # stub half-width at the body / at the end, length
    q = 24
    pts = [
        _arc((hx - rc, hy - rc), rc, 0.0, np.pi / 2, q),  # top right corner
        _arc((-hx + rc, hy - rc), rc, np.pi / 2, np.pi, q),
        _arc((-hx + rc, -hy + rc), rc, np.pi, 1.5 * np.pi, q),
        np.array([[-sw0, -hy], [-sw1, -hy - sl + sw1]]),  # tapered cable strain relief
        _arc((0.0, -hy - sl + sw1), sw1, np.pi, 2 * np.pi, q),  # its rounded end
        np.array([[sw0, -hy]]),
        _arc((hx - rc, -hy + rc), rc, 1.5 * np.pi, 2 * np.pi, q),
    ]
    dense = _resample_closed(np.vstack(pts), 6000)
    # 2.5 mm kernel: concave fillets where the stub meets the body, every joint C²
    spacing = float(np.hypot(*(dense[1] - dense[0])))
    dense = _smooth_closed(dense, round(0.0025 / spacing))
    # faces made slightly convex (sagitta 0.4 mm): parallel grasps between them are isolated
    x, y = dense[:, 0], dense[:, 1]
    yb = np.clip(y, -hy, hy)
    xs = np.clip(x, -hx, hx)
    x = x * (1 + 0.016 * (1 - (yb / hy) ** 2))
    y = y * (1 + 0.02 * (1 - (xs / hx) ** 2))
    outline = np.stack([x, y], axis=1)
    # the control polygon is the outline itself, resampled (smooth: no fitting ripples)
    ctrl = _resample_closed(outline, PLUG_N)
    contour = _start_near(Contour.from_control_points(ctrl), (hx, 0.0))
    desc = (
        "Fig. 3: outline of an electrical plug seen from above - a 50 x 40 mm rounded-rectangle body "
        "(corner radius 6 mm, faces very slightly convex so that parallel grasps are isolated) with a "
        "tapered cable strain-relief stub (16 mm wide at the body, 11 mm at its rounded end, 14 mm long) "
        "centred on the lower face, joined by concave fillets. Polyline smoothed by a 2.5 mm compact "
        f"kernel and resampled by arc length into {PLUG_N} control points. Non-convex (4 inflections)."
    )
    return Sample("plug", desc, contour)


# --------------------------------------------------------------------------- 5. screwdriver (fig. 4)
def screwdriver() -> Sample:
    a, b = 0.05, 0.0125  # half-length, nominal half-width
    t = 2 * np.pi * np.arange(N_DENSE) / N_DENSE
    c = np.cos(t)
    x = a * c

    def bump(x0: float, w: float) -> np.ndarray:
        return np.exp(-(((x - x0) / w) ** 2))

    # grip bulge toward the back (x < 0), waist, small flare, then the taper to the ferrule
    g = 1.0 + 0.10 * bump(-0.016, 0.02) - 0.14 * bump(0.02, 0.01) + 0.05 * bump(0.035, 0.006)
    g *= 1.0 - 0.25 / (1.0 + np.exp(-(x - 0.044) / 0.003))
    # half-width b * g(x) * sqrt(1 - (x/a)^6): flat-sided, with round (non-flat) ends
    y = b * g * np.sin(t) * np.sqrt(1 + c**2 + c**4)  # = b g sqrt(1 - c^6), with the sign of sin t
    contour = _fit(np.stack([x, y], axis=1), 48, (a, 0.0))
    desc = (
        "Fig. 4: outline of a screwdriver handle, 100 mm long and about 25 mm wide, axis along x: "
        "a bulged grip toward the back end (x < 0), a slight waist, a small flare and a taper to the "
        "ferrule end (x > 0); both ends rounded. Half-width b g(x) sqrt(1 - (x/a)^6) with a = 0.05 m, "
        "b = 0.0125 m and a smooth profile g; fitted with 48 control points."
    )
    return Sample("screwdriver", desc, contour)


# --------------------------------------------------------------------------- 6. kidney
def kidney() -> Sample:
    a, b, bend = 0.037, 0.020, 0.040
    t = 2 * np.pi * np.arange(N_DENSE) / N_DENSE
    x0 = a * np.cos(t)
    y0 = b * np.sin(t) * (1 + 0.25 * (x0 / a) ** 2)  # fuller lobes at the ends
    y0 -= 0.3 * b * np.exp(-((x0 / (0.45 * a)) ** 2)) * ((1 + np.sin(t)) / 2) ** 2  # the hilum dent
    # bend the (fattened) ellipse around a circle of radius `bend` centred above it
    phi = x0 / bend
    rho = bend - y0
    x = rho * np.sin(phi)
    y = bend - rho * np.cos(phi)
    contour = _fit(np.stack([x, y - y.mean()], axis=1), 40, (0.0, -1.0))
    desc = (
        "A kidney / bean shape about 80 mm across: an ellipse (semi-axes 38 and 21 mm, fuller toward "
        "its ends) bent around a circle of radius 45 mm, so the upper side is concave. Fitted with 40 "
        "control points. Non-convex: type 1 seeds on the convex hull and others inside the dent."
    )
    return Sample("kidney", desc, contour)


# --------------------------------------------------------------------------- 7. star
def star() -> Sample:
    r_in, r_out, k = 0.017, 0.040, 1.4
    th = 2 * np.pi * np.arange(N_DENSE) / N_DENSE
    prof = (np.exp(-k * (1 - np.cos(5 * (th - np.pi / 2)))) - math.exp(-2 * k)) / (1 - math.exp(-2 * k))
    r = r_in + (r_out - r_in) * prof
    contour = _fit(np.stack([r * np.cos(th), r * np.sin(th)], axis=1), 80, (0.0, r_out))
    desc = (
        "A smooth five-pointed star about 80 mm across (one tip up): polar r(theta) = r_in + (r_out - r_in) f, "
        f"r_in = {r_in} m, r_out = {r_out} m, f = normalised exp(-{k} (1 - cos 5(theta - pi/2))): rounded "
        "tips, concave flanks between them (ten inflections). Fitted with 80 control points."
    )
    return Sample("star", desc, contour)


# --------------------------------------------------------------------------- 8. gear points
GEAR_R, GEAR_A, GEAR_TEETH, GEAR_SHARP = 0.04, 0.004, 12, 1.5


def gear_points() -> np.ndarray:
    """4000 points of a smooth 12-tooth gear-like outline, listed clockwise, shape (4000, 2)."""
    th = -2 * np.pi * np.arange(N_DENSE) / N_DENSE  # decreasing angle: clockwise
    tooth = np.tanh(GEAR_SHARP * np.cos(GEAR_TEETH * th)) / math.tanh(GEAR_SHARP)
    r = GEAR_R + GEAR_A * tooth
    return np.stack([r * np.cos(th), r * np.sin(th)], axis=1)


SAMPLES: tuple[Callable[[], Sample], ...] = (
    ellipse,
    fig6_blob,
    wedge,
    wedge_perturbed,
    plug,
    screwdriver,
    kidney,
    star,
)


# --------------------------------------------------------------------------- output
def sample_json(sample: Sample) -> str:
    d = sample.contour.to_dict()
    pts = np.round(np.asarray(sample.contour.control_points), DECIMALS) + 0.0  # no "-0.0"
    obj = {
        "kind": d["kind"],
        "degree": d["degree"],
        "control_points": [[float(x), float(y)] for x, y in pts],
        "name": sample.name,
        "description": sample.description,
    }
    lines = ",\n".join(f"    [{x!r}, {y!r}]" for x, y in obj["control_points"])
    return (
        "{\n"
        f'  "kind": "{obj["kind"]}",\n'
        f'  "degree": {obj["degree"]},\n'
        f'  "control_points": [\n{lines}\n  ],\n'
        f'  "name": {json.dumps(obj["name"])},\n'
        f'  "description": {json.dumps(obj["description"], ensure_ascii=False)}\n'
        "}\n"
    )


def gear_csv() -> str:
    pts = np.round(gear_points(), DECIMALS) + 0.0
    return "x,y\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in pts)


def build_all() -> dict[str, str]:
    """File name -> file text for every sample."""
    out = {f"{make.__name__}.json": sample_json(make()) for make in SAMPLES}
    out["gear_points.csv"] = gear_csv()
    return out


# --------------------------------------------------------------------------- checks
def _friction(contour: Contour, u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    """S = max(|tan a1|, |tan a2|) (MATH.md signs), +inf where infeasible."""
    f1 = contour.frame(np.ravel(u1), with_s=False)
    f2 = contour.frame(np.ravel(u2), with_s=False)
    d = f2.r - f1.r
    ell = np.hypot(d[:, 0], d[:, 1])
    d = d / np.where(ell > 0, ell, 1.0)[:, None]
    cb1 = -np.einsum("ij,ij->i", f1.n, d)
    sb1 = -(f1.n[:, 0] * d[:, 1] - f1.n[:, 1] * d[:, 0])
    cb2 = np.einsum("ij,ij->i", f2.n, d)
    sb2 = f2.n[:, 0] * d[:, 1] - f2.n[:, 1] * d[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.maximum(np.abs(sb1) / cb1, np.abs(sb2) / cb2)
    s = np.where((cb1 > 0) & (cb2 > 0) & (ell > 0), s, np.inf)
    return s.reshape(np.shape(u1))


def _local_min(contour: Contour, u1: float, u2: float, h: float = 4e-3) -> tuple[float, float, float]:
    """Zoom a (u1, u2) grid onto the nearest local minimum of S; returns (S, u1, u2)."""
    best = (float(_friction(contour, np.array([u1]), np.array([u2]))[0]), u1, u2)
    g = np.linspace(-1.0, 1.0, 41)
    while h > 1e-10:
        a, b = np.meshgrid(best[1] + h * g, best[2] + h * g, indexing="ij")
        s = _friction(contour, a, b)
        i, j = np.unravel_index(int(np.argmin(s)), s.shape)
        best = (float(s[i, j]), float(a[i, j]), float(b[i, j]))
        if 0 < i < 40 and 0 < j < 40:
            h *= 0.25
    return best


def _is_isolated_min(contour: Contour, s0: float, u1: float, u2: float) -> bool:
    ang = np.linspace(0.0, 2 * np.pi, 96, endpoint=False)
    for rad in (1e-4, 1e-3, 5e-3):
        s = _friction(contour, u1 + rad * np.cos(ang), u2 + rad * np.sin(ang))
        if not np.all(s > s0):
            return False
    return True


def check() -> int:
    problems: list[str] = []
    built = build_all()
    for fname, text in built.items():
        path = HERE / fname
        if not path.exists() or path.read_text() != text:
            problems.append(f"{fname}: differs from a fresh build (run make_samples.py)")
    contours: dict[str, Contour] = {}
    for fname, text in built.items():
        if not fname.endswith(".json"):
            continue
        obj = json.loads(text)
        c = Contour.from_control_points(obj["control_points"], obj["degree"])
        contours[obj["name"]] = c
        lo, hi = c.dense_points.min(axis=0), c.dense_points.max(axis=0)
        ext = float(np.max(hi - lo))
        ok = 12 <= c.n_control <= 80 and not c.input_was_clockwise and 0.03 <= ext <= 0.20
        w, h = 100 * (hi - lo)
        print(
            f"{obj['name']:16s} n_control={c.n_control:3d} bbox={w:.1f} x {h:.1f} cm "
            f"inflections={len(c.inflections())} {'ok' if ok else 'FAIL'}"
        )
        if not ok:
            problems.append(f"{fname}: n_control, orientation or size out of range")
    # claims in the descriptions
    e = contours["ellipse"]
    uu = np.arange(20000) / 20000
    s_anti = _friction(e, uu, uu + 0.5)  # chords through the centre (the fit is point symmetric)
    want = (ELLIPSE_A**2 - ELLIPSE_B**2) / (2 * ELLIPSE_A * ELLIPSE_B)
    k = int(np.argmax(s_anti))
    pk = e.point(uu[k : k + 1])[0]
    t_k = math.degrees(math.atan2(pk[1] / ELLIPSE_B, pk[0] / ELLIPSE_A)) % 180
    print(
        f"ellipse: max of S on the chords through the centre {s_anti[k]:.6f} at t = {t_k:.2f} deg "
        f"(analytic {want:.6f} at 45 / 135 deg)"
    )
    if abs(s_anti[k] - want) > 1e-5 or min(abs(t_k - 45), abs(t_k - 135)) > 0.1:
        problems.append("ellipse: type 2a saddle value")
    for name, start, s_want in (("fig6_blob", (0.2245, 0.7245), 0.2000), ("wedge_perturbed", (0.1375, 0.8625), 0.5218)):
        c = contours[name]
        s0, u1, u2 = _local_min(c, *start)
        iso = _is_isolated_min(c, s0, u1, u2)
        p = c.point(np.array([u1, u2]))
        print(
            f"{name}: local min S = {s0:.6f} at u = ({u1:.6f}, {u2:.6f}), points {np.round(p, 5).tolist()}, "
            f"isolated: {iso}"
        )
        if not iso or abs(s0 - s_want) > 1e-4 or abs(u1 - start[0]) > 1e-3 or abs(u2 - start[1]) > 1e-3:
            problems.append(f"{name}: type 2 minimum not where the description says")
    w = contours["wedge"]
    fr = w.frame(w.dense_u, with_s=False)
    on_side = (fr.r[:, 1] > 0.02) & (fr.r[:, 1] < 0.075) & (fr.r[:, 0] > 0)
    u_side = w.dense_u[on_side]
    # the mirror partner of u on the other side: same height
    p = w.point(u_side)
    u_mirror = 1.0 - u_side  # r(u) and r(1 - u) are mirror images
    pm = w.point(np.mod(u_mirror, 1.0))
    s = _friction(w, u_side, np.mod(u_mirror, 1.0))
    mirror_err = float(np.max(np.abs(pm - p * np.array([-1.0, 1.0]))))
    print(
        f"wedge: S on {u_side.size} mirror pairs of the straight sides: {s.min():.8f} .. {s.max():.8f} "
        f"(tan 30 = {math.tan(math.pi / 6):.8f}; mirror residual {mirror_err:.1e} m)"
    )
    if mirror_err > 1e-9 or np.max(np.abs(s - math.tan(math.pi / 6))) > 1e-6:
        problems.append("wedge: mirror pairs of the sides do not all have S = tan 30 deg")
    if contours["wedge"].n_control != contours["wedge_perturbed"].n_control:
        problems.append("wedge and wedge_perturbed have different control point counts")
    gear = gear_points()
    area = 0.5 * float(np.sum(gear[:, 0] * np.roll(gear[:, 1], -1) - gear[:, 1] * np.roll(gear[:, 0], -1)))
    print(f"gear_points.csv: {gear.shape[0]} points, signed area {area:.6g} m^2 ({'clockwise' if area < 0 else 'CCW'})")
    if gear.shape[0] != 4000 or area >= 0:
        problems.append("gear_points.csv: expected 4000 clockwise points")
    for msg in problems:
        print("PROBLEM:", msg)
    return 1 if problems else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="verify the files and the claims, write nothing")
    args = ap.parse_args(argv)
    if args.check:
        return check()
    for fname, text in build_all().items():
        (HERE / fname).write_text(text)
        print("wrote", HERE / fname)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
