"""The thumb-and-pair gripper in the explorer (MATH.md, "Three fingers"): its μ* heat map, the
μ* = 0 set drawn as it is, its seeds and the readout of one grasp. Plain numpy, no viser.

The thumb sits at arc length s1 (the C-space's x axis), the pair's two fingers at s2 ± d/2
(s2 on the y axis). The map is graspcore's compiled μ* (:func:`graspcore.three.three_map`);
force closure at the session's μ is μ* < μ, tinted as the two-finger map tints S < μ. The
frictionless-equilibrium set μ* = 0 is drawn in pink: the grid nodes where μ* is exactly 0
(bands: the pair facing a parallel straight face) and the points of the curves F = 0 (the
three normal lines concurrent) refined on the outline, where they cross the grid's lines.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.optimize import brentq

from app import render
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.three import ThreeSeed, mu_star_at, thumb_pair_contacts
from graspcore.three.polygon import Faces, polygon_curves, polygon_faces
from graspcore.three.seeds import BAND_F, MARGIN_MIN, MU_CURVE, concurrency, equilibrium_margin

SPACING_MAX_MM = 60.0  # the spacing slider's range (it stops below SPACING_LIMIT L on small parts)
SPACING_LIMIT = 0.45  # the spacing used is at most this fraction of L (the map needs d < L/2)
ZERO_RGB = (255, 60, 200)  # pink: μ* = 0, frictionless equilibrium
FAMILY_RGB = (255, 60, 200)  # the seed markers of the μ* = 0 families
MINIMUM_RGB = (255, 255, 255)  # the seed markers of isolated minima with μ* > 0
THUMB_RGB = (220, 50, 50)  # red: the thumb (finger 1's colour)
PAIR_RGB = (40, 90, 220)  # blue: the pair (finger 2's colour)
TITLE = "C-space: μ* (least friction to close)\nred square edges: torus seams (s = 0 ≡ L)"
AXIS_S1 = "s₁ (thumb) →"
AXIS_S2 = "↑ s₂ (pair centre)"
NOTE = (
    "_Thumb and pair: the C-space shows **μ\\***, the least friction that closes the grasp (the thumb at "
    "s₁, the pair's fingers at s₂ ± d/2); white tint: force closure at this μ (μ\\* < μ); **pink**: μ\\* = 0, "
    "the grasps in frictionless equilibrium (bands where the pair faces a parallel straight face, curves "
    "where its normals meet the thumb's); grey: no μ closes the grasp. The C-space axes have no swap "
    "symmetry here. The 3D landscape and torus (Views) show μ\\* too; the arm cell and its lift still grip with two "
    "fingers, at s₁ and s₂._"
)
RECTANGLE = "rectangle 80 × 40 mm"  # the tour's shape (no sample file: built here)


def spacing_used(contour: Contour, spacing: float) -> float:
    """The pair spacing the map is computed with: the session's, at most SPACING_LIMIT L."""
    return float(min(max(float(spacing), 0.0), SPACING_LIMIT * contour.perimeter))


def spacing_max_mm(contour: Contour) -> float:
    """The spacing slider's top (mm) for this contour."""
    return float(min(SPACING_MAX_MM, math.floor(SPACING_LIMIT * contour.perimeter * 1e4) / 10.0))


def mu_star_rgb(mu_star: FloatArray, mu: float) -> render.ImageU8:
    """Colour a μ* grid (axis 0 = thumb s1) like the S map (:func:`app.render.heat_rgb`: the
    colour scale, iso-lines, force closure μ* < μ tinted and outlined, grey where no μ closes),
    with the nodes of μ* = 0 (frictionless equilibrium) in :data:`ZERO_RGB`."""
    m = np.asarray(mu_star, dtype=np.float64)
    rgb = render.heat_rgb(m, mu)
    rgb[m.T == 0.0] = ZERO_RGB  # rgb[j, i] is (s1_i, s2_j)
    return rgb


def zero_curve_points(contour: Contour, spacing: float, n: int) -> FloatArray:
    """Points (m, 2) of the curves of frictionless equilibrium (s1, s2), each on a curve, for
    drawing them; none at d = 0 (F ≡ 0: the pair is one finger).

    On a polygon the curves are known exactly (:func:`graspcore.three.polygon.polygon_curves`:
    straight segments), and the points are spread along them at most L/n apart. Elsewhere,
    where F = det(N_0, N_A, N_B) changes sign along a grid line of the ``n × n`` grid (not
    across a corner's jump, nor at a band where F ≡ 0), the root is solved by Brent's method in
    the moving finger's s (to 1e-14 L) and kept if μ* there is 0 to rounding (MU_CURVE) with
    all three weights positive (MATH.md, "Seeds of the map"): as many points as the curves
    cross grid lines."""
    L = contour.perimeter
    d = float(spacing)
    if d <= 0:
        return np.zeros((0, 2))
    faces = polygon_faces(contour)
    if faces is not None:
        return _polygon_zero_points(faces, d, n)
    s = np.arange(int(n), dtype=np.float64) * (L / int(n))
    a, b = np.meshgrid(s, s, indexing="ij")
    f = concurrency(contour, a.ravel(), b.ravel(), d).reshape(a.shape)
    step = L / int(n)
    out: list[tuple[float, float]] = []
    for axis in (0, 1):
        g = np.roll(f, -1, axis=axis)
        cross = (f * g < 0) & (np.abs(f) >= BAND_F) & (np.abs(g) >= BAND_F)
        for i, j in zip(*np.nonzero(cross), strict=True):
            a0, b0 = float(s[i]), float(s[j])

            def fn(x: float, a0: float = a0, b0: float = b0, axis: int = axis) -> float:
                pa, pb = (x, b0) if axis == 0 else (a0, x)
                return float(concurrency(contour, np.array([pa]), np.array([pb]), d)[0])

            x0 = a0 if axis == 0 else b0
            if fn(x0) * fn(x0 + step) >= 0:  # the grid's end node is the other side of a vertex (or of s = L)
                continue
            x = float(brentq(fn, x0, x0 + step, xtol=1e-14 * L))  # type: ignore[arg-type]
            if abs(fn(x)) > 1e-9 * max(abs(float(f[i, j])), abs(float(g[i, j]))):
                continue  # a sign change across a corner (the normal jumps) is no zero
            pt = (x % L, b0) if axis == 0 else (a0, x % L)
            out.append(pt)
    if not out:
        return np.zeros((0, 2))
    pts = np.array(out, dtype=np.float64)
    ok = mu_star_at(contour, pts[:, 0], pts[:, 1], d) <= MU_CURVE
    pts = pts[ok]
    keep = [equilibrium_margin(contour, float(p[0]), float(p[1]), d) > MARGIN_MIN for p in pts]
    return pts[np.array(keep, dtype=bool)] if pts.size else pts


def _polygon_zero_points(faces: Faces, d: float, n: int) -> FloatArray:
    """Points (m, 2) along the exact μ* = 0 segments of a polygon, at most L/n apart, both ends
    of each segment included, taken mod L."""
    L = faces.perimeter
    step = L / max(int(n), 1)
    pts: list[FloatArray] = []
    for curve in polygon_curves(faces, d):
        for p0, p1, _share in curve.segments:
            a, b = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
            k = max(2, math.ceil(float(np.hypot(*(b - a))) / step) + 1)
            pts.append(a + np.linspace(0.0, 1.0, k)[:, None] * (b - a))
    return np.mod(np.concatenate(pts), L) if pts else np.zeros((0, 2))


@dataclass(frozen=True)
class ThreeFound:
    """The three-finger map's seeds and its μ* = 0 curves for one contour and spacing.

    Attributes
    ----------
    spacing : the pair's spacing d used (arc length).
    seeds : :func:`graspcore.three.three_seeds` (families most stable first, then minima).
    zero : (m, 2) points (s1, s2) on the μ* = 0 curves (:func:`zero_curve_points`).
    grid : the grid both were found on.
    ms : compute time (ms).
    error : why no seeds were found ("" if the search ran; the table says it).
    """

    spacing: float
    seeds: tuple[ThreeSeed, ...]
    zero: FloatArray
    grid: int
    ms: float = 0.0
    error: str = ""


@dataclass(frozen=True)
class ThreeGrasp:
    """One thumb-and-pair grasp: contacts (3, 2) thumb, pair A (s2 − d/2), pair B (s2 + d/2),
    inward normals (3, 2), arc lengths (3,), μ* (+inf: no μ closes it) and, at μ* = 0, the
    smallest share min λ_i / Σ λ_i of its frictionless equilibrium (NaN otherwise)."""

    s: tuple[float, float]
    spacing: float
    points: FloatArray
    normals: FloatArray
    arc: FloatArray
    mu_star: float
    margin: float

    def holds(self, mu: float) -> bool:
        """Force closure at μ: μ* < μ."""
        return bool(self.mu_star < mu)


def three_grasp(contour: Contour, s1: float, s2: float, spacing: float) -> ThreeGrasp:
    """The grasp with the thumb at s1 and the pair centred at s2 (arc lengths)."""
    L = contour.perimeter
    p, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), spacing)
    nu = np.stack([-t[0, :, 1], t[0, :, 0]], axis=1)  # inward normals (MATH.md: ν = (−t_y, t_x))
    mu = float(mu_star_at(contour, [s1], [s2], spacing)[0])  # compiled, exact (MATH.md): one grasp, no grid
    margin = equilibrium_margin(contour, s1, s2, spacing) if mu == 0.0 and spacing > 0 else float("nan")
    arc = np.mod(np.array([s1, s2 - 0.5 * spacing, s2 + 0.5 * spacing]), L)
    return ThreeGrasp((float(s1) % L, float(s2) % L), float(spacing), p[0], nu, arc, mu, float(margin))


def mu_star_text(mu: float) -> str:
    """μ* for a readout: 3 decimals, exact 0, '∞ (no μ closes it)'."""
    if not np.isfinite(mu):
        return "∞ (no μ closes it)"
    return "0" if mu == 0.0 else f"{mu:.3f}"


KIND_WORDS = {"band": "band", "curve": "curve", "span": "span min", "moment": "min", "type1": "type 1",
              "type2s": "type 2s", "type2a": "type 2a"}  # fmt: skip


def seed_label(i: int, sd: ThreeSeed) -> str:
    """A seed-table row (one line): rank, kind, μ* and, for a μ* = 0 family, its share."""
    kind = KIND_WORDS.get(sd.kind, sd.kind)
    if sd.kind in ("band", "curve"):
        return f"#{i + 1}  {kind}  μ*=0  share {sd.margin:.3f}"
    return f"#{i + 1}  {kind}  μ*={sd.mu_star:.3f}"


def seed_note(sd: ThreeSeed, perimeter: float) -> str:
    """The line under a seed's row: where it is (thumb s1, pair centre s2 as fractions of L)."""
    what = "most stable point of the family" if sd.kind in ("band", "curve") else "isolated minimum"
    size = f", {sd.size} points found" if sd.kind in ("band", "curve") else ""
    return f"{what}: thumb s₁ = {sd.s[0] / perimeter:.3f} L, pair s₂ = {sd.s[1] / perimeter:.3f} L{size}"


def regions_lines(mu_star: FloatArray, found: ThreeFound | None, mu: float, spacing: float) -> list[str]:
    """The panel's lines above the readout: the spacing, the share of the grid in force closure
    at μ and at μ* = 0, the families and minima found."""
    m = np.asarray(mu_star)
    closed = float(np.mean(m < mu)) * 100.0
    zero = float(np.mean(m == 0.0)) * 100.0
    lines = [
        f"**Thumb and pair**, spacing d = {spacing * 1e3:.1f} mm: μ* < μ = {render.mu_text(mu)} on "
        f"{closed:.1f} % of the grid; μ* = 0 on {zero:.1f} % (bands)"
    ]
    if found is None:
        lines.append("Finding the three-finger seeds…")
    elif found.error:
        lines.append(f"No three-finger seeds: {found.error}.")
    else:
        fam = sum(1 for sd in found.seeds if sd.kind in ("band", "curve"))
        holding = [i for i, sd in enumerate(found.seeds) if sd.mu_star < mu]
        lines.append(
            f"{fam} μ* = 0 famil{'y' if fam == 1 else 'ies'}, {len(found.seeds) - fam} minima with μ* > 0; "
            f"{len(holding)} seed{'s' if len(holding) != 1 else ''} hold at this μ"
        )
    return lines


def readout(g: ThreeGrasp | None, mu: float, title: str = "Selected grasp", pick_pending: bool = False) -> str:
    """The readout of a thumb-and-pair grasp: μ*, whether it holds at μ, the three contacts."""
    if g is None:
        if pick_pending:
            return "_Thumb placed: click a second point on the contour for the pair's centre._"
        return "_No grasp selected. Click a seed, the μ* map, or two points on the contour (thumb, then pair)._"
    holds = g.holds(mu)
    rows = [
        f"**{title}** (thumb and pair, d = {g.spacing * 1e3:.1f} mm)  ",
        f"μ* = **{mu_star_text(g.mu_star)}** — {'holds' if holds else 'does not hold'} at μ = "
        f"{render.mu_text(mu)} (force closure iff μ* < μ)  ",
    ]
    if g.mu_star == 0.0:
        share = "" if not np.isfinite(g.margin) else f"; smallest share min λᵢ/Σλ = {g.margin:.3f}"
        rows.append(f"frictionless equilibrium: the three normal lines balance{share}  ")
    to_mm = 1e3
    rows += [
        "",
        "| | thumb | pair A | pair B |",
        "|---|---|---|---|",
        "| s (mm) | " + " | ".join(f"{x * to_mm:.2f}" for x in g.arc) + " |",
        "| x (mm) | " + " | ".join(f"{p[0] * to_mm:.2f}" for p in g.points) + " |",
        "| y (mm) | " + " | ".join(f"{p[1] * to_mm:.2f}" for p in g.points) + " |",
    ]
    return "\n".join(rows)


@lru_cache(maxsize=1)
def rectangle() -> Contour:
    """The tour's rectangle, 80 × 40 mm (s = 0 at its lower left corner, counter-clockwise: the
    bottom face is s ∈ [0, 80] mm with s = x, the top face s ∈ [120, 200] mm with s = 200 mm − x)."""
    from graspcore.path import Path

    return Path.polygon([[0.0, 0.0], [0.08, 0.0], [0.08, 0.04], [0.0, 0.04]]).to_contour()


def tour_shapes() -> Mapping[str, Contour]:
    """Shapes the tours use that are no built-in sample, by name."""
    return {RECTANGLE: rectangle()}


def seeds_holding(seeds: Sequence[ThreeSeed], mu: float) -> list[int]:
    """Indices of the seeds in force closure at μ."""
    return [i for i, sd in enumerate(seeds) if sd.mu_star < mu]


def mu_star_figure(contour: Contour, tm: Any, found: ThreeFound | None, mu: float, title: str = "") -> Any:
    """The thumb-and-pair C-space as a paper-style figure (the "C-space PNG" export): μ* in
    colour on the arctangent scale of the S figures (:data:`graspcore.figures.S_HALF`), grey where
    no μ closes, μ* < μ tinted white, μ* = 0 nodes and curve points in pink, the seeds marked
    (pink: μ* = 0 families at their most stable point; white: minima). ``tm`` is the
    :class:`graspcore.three.ThreeMap`; axis 0 is the thumb's s1, as on the screen."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from graspcore.figures import S_HALF, torus_ticks

    m = np.asarray(tm.mu_star, dtype=np.float64)
    L = contour.perimeter
    fig = Figure(figsize=(5.0, 4.2))
    fig.set_facecolor("white")
    ax = fig.add_subplot()
    extent = (0.0, L, 0.0, L)
    pink = "#{:02x}{:02x}{:02x}".format(*ZERO_RGB)
    none = ~np.isfinite(m)
    shown = np.arctan(np.where(none, np.nan, m) / S_HALF) * 2 / np.pi
    im = ax.imshow(shown.T, origin="lower", extent=extent, cmap=colormaps["viridis"], vmin=0, vmax=1,
                   interpolation="nearest")  # fmt: skip
    bar = fig.colorbar(im, cax=ax.inset_axes((1.03, 0.0, 0.04, 1.0)))
    vals = [0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
    bar.set_ticks([np.arctan(v / S_HALF) * 2 / np.pi for v in vals], labels=[f"{v:g}" for v in vals])
    bar.set_label("μ* (least friction that closes)")
    handles: list[Any] = []
    for mask, colour, label, alpha in (
        (none, "#3a3a40", "no μ closes it", 1.0),
        (m < mu, "white", f"force closure at μ = {render.mu_text(mu)} (μ* < μ)", 0.45),
        (m == 0.0, pink, "μ* = 0: frictionless equilibrium", 1.0),
    ):
        if not mask.any():
            continue
        ax.imshow(np.where(mask.T, 1.0, np.nan), origin="lower", extent=extent, cmap=ListedColormap([colour]),
                  alpha=alpha, vmin=0, vmax=1, interpolation="nearest")  # fmt: skip
        handles.append(Patch(facecolor=colour, edgecolor="#777777", alpha=alpha, label=label))
    if found is not None and found.zero.size:
        ax.plot(found.zero[:, 0], found.zero[:, 1], ls="none", marker=".", ms=2.5, color=pink)
        handles.append(Line2D([], [], ls="none", marker=".", ms=5, color=pink, label="μ* = 0 curves (exact points)"))
    seeds = () if found is None else found.seeds
    kinds = ((True, pink, "μ* = 0 family (its most stable point)"), (False, "white", "minimum, μ* > 0"))
    for fam, face, label in kinds:
        pts = np.array([sd.s for sd in seeds if (sd.kind in ("band", "curve")) == fam], dtype=np.float64)
        if pts.size:
            ax.plot(pts[:, 0], pts[:, 1], ls="none", marker="o", ms=6, mfc=face, mec="black", mew=1.0)
            handles.append(Line2D([], [], ls="none", marker="o", ms=6, mfc=face, mec="black", label=label))
    torus_ticks(ax, L, ("thumb", "pair centre"))
    d = float(tm.spacing)
    ax.set_title(f"{title}   thumb and pair, d = {d * 1e3:.1f} mm ($L$ = {L * 1e3:.1f} mm)", fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.32, 1.0), fontsize=8, frameon=False,
              borderaxespad=0.0)  # fmt: skip
    return fig


# ---------------------------------------------------------------------- the trace against d
TRACE_STEPS = 9  # spacings traced, from 0 to the spacing slider's top
TRACE_GRID = 64  # the trace's seed grid (at most the app's; MATH.md: the seed counts are stable from 16 to 64)


def trace_spacings(contour: Contour, steps: int = TRACE_STEPS) -> tuple[float, ...]:
    """The spacings the trace against d visits: ``steps`` evenly from 0 to the slider's top."""
    top = spacing_max_mm(contour) * 1e-3
    return tuple(float(x) for x in np.linspace(0.0, top, int(steps)))


@dataclass(frozen=True)
class BranchStory:
    """What a :class:`graspcore.three.SpacingTrace` tells (numbers for the panel's summary).

    Attributes
    ----------
    start, end : (spacing, μ*) of each branch's first and last seed.
    born, died : branches that start after the first spacing / end before the last.
    improved, worse : branches present at d = 0 (two-finger seeds) whose μ* at their last
        spacing is below / above their μ* at d = 0 (by more than 1e-9).
    """

    start: tuple[tuple[float, float], ...]
    end: tuple[tuple[float, float], ...]
    born: tuple[int, ...]
    died: tuple[int, ...]
    improved: tuple[int, ...]
    worse: tuple[int, ...]


def branch_story(trace: Any) -> BranchStory:
    """The births, deaths and changes of μ* along the branches of ``trace`` (a SpacingTrace)."""
    last = len(trace.spacings) - 1
    start, end, born, died, improved, worse = [], [], [], [], [], []
    for b, br in enumerate(trace.branches):
        (k0, i0), (k1, i1) = br[0], br[-1]
        m0, m1 = trace.seeds[k0][i0].mu_star, trace.seeds[k1][i1].mu_star
        start.append((trace.spacings[k0], m0))
        end.append((trace.spacings[k1], m1))
        if k0 > 0:
            born.append(b)
        if k1 < last:
            died.append(b)
        if k0 == 0 and k1 > 0 and trace.spacings[0] == 0.0:
            if m1 < m0 - 1e-9:
                improved.append(b)
            elif m1 > m0 + 1e-9:
                worse.append(b)
    return BranchStory(*(tuple(x) for x in (start, end, born, died, improved, worse)))  # type: ignore[arg-type]


def trace_lines(trace: Any, grid: int, ms: float) -> list[str]:
    """The summary above the plot of the trace against d."""
    st = branch_story(trace)
    d = trace.spacings
    fam = [sum(1 for sd in step if sd.kind in ("band", "curve")) for step in trace.seeds]
    lines = [
        f"{len(trace.branches)} branches over d = {d[0] * 1e3:.1f} … {d[-1] * 1e3:.1f} mm ({len(d)} spacings, "
        f"grid {grid}), {ms:.0f} ms",
        f"- at d = {d[0] * 1e3:.1f} mm: {len(trace.seeds[0])} seeds"
        + (" (the two-finger seeds, each both ways round)" if d[0] == 0.0 else ""),
        f"- at d = {d[-1] * 1e3:.1f} mm: {len(trace.seeds[-1])} seeds, {fam[-1]} of them μ* = 0 families",
        f"- {len(st.born)} branches appear as d grows (new seeds of the pair), {len(st.died)} end",
    ]
    if d[0] == 0.0:
        lines.append(
            f"- of the two-finger seeds traced on, the pair lowers μ* at {len(st.improved)} and raises it at "
            f"{len(st.worse)}"
        )
    return lines


TRACE_KEY = (
    "_μ\\* of each seed against the pair's spacing d: **pink** μ\\* = 0 families, **orange** span minima, "
    "**blue** moment minima; at d = 0 the two-finger seeds (type 1 dark grey, 2s magenta, 2a orange); white points: "
    "a branch appears, black points: it ends, grey: a seed found at one spacing only; the red line is the d shown, "
    "its points the seeds of the table._"
)
