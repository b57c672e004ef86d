"""Publication figures drawn by matplotlib: SVG and PDF (vector, real fonts, math text) and PNG.

The figures a user puts in a paper or a slide, as functions returning a
``matplotlib.figure.Figure``: the C-space of an :class:`~graspcore.analysis.Analysis` as contours
of S (the paper's fig. 7, :func:`contours_figure`) or with its curve sets and seeds (fig. 11,
:func:`curves_figure`), the object with a grasp (:func:`grasp_figure`), S of the seeds along a
morph (:func:`bifurcation_figure`) and the region count against μ (:func:`sweep_figure`). The
explorer draws its figure downloads with these, and a notebook uses them the same way
(``docs/figures.ipynb``).

matplotlib is imported inside the functions (as shapely.plotting does), so importing graspcore
does not load it; only the object-oriented API is used (no pyplot state), so figures can be
drawn from any thread. Every C-space figure carries the legend of its marks and, where S is
shown in colour, the colour bar.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from matplotlib.typing import LineStyleType

    from graspcore.contour import Contour
    from graspcore.cspace import CSpaceMap
    from graspcore.curves import CurveSets
    from graspcore.grasp import Grasp
    from graspcore.morph import MorphResult
    from graspcore.sweep import FrictionSweep

FORMATS = ("svg", "pdf", "png")
# S is shown on an arctangent scale: S_HALF maps to the middle of the colour table and S = inf to
# its top, so the whole torus has structure while small S (the part that matters) is spread out
S_HALF = 0.6
# |tan α| beyond this is a chord along the outline's own tangent (two fingers on one straight side):
# the feasibility boundary itself, where round-off alone decides between +inf and 1e14. It is
# drawn as infeasible, so such a block is one solid colour instead of a lattice of both.
S_DEGENERATE = 1e8
FIG7_LEVELS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0)
TYPE_COLOURS = {"1": "#333333", "2s": "#d63fbf", "2a": "#f08c00"}
_SHORT_DASH: LineStyleType = (0.0, (2.0, 2.0))
_LONG_DASH: LineStyleType = (0.0, (7.0, 3.0))


def number(x: float, digits: int = 2) -> str:
    """A number for a label: fixed digits, and never a negative zero (λ = -1e-8 reads 0.00)."""
    text = f"{x:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def to_bytes(fig: Figure, fmt: str, dpi: int = 200) -> bytes:
    """The figure as SVG, PDF or PNG bytes (no time stamps, so equal figures give equal files)."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; choose one of {', '.join(FORMATS)}")
    import matplotlib as mpl

    buf = io.BytesIO()
    metadata: dict[str, Any] = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}[fmt]
    with mpl.rc_context({"svg.hashsalt": "grasp-explorer"}):  # fixed element ids in the SVG
        fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight", metadata=metadata)
    return buf.getvalue()


def _figure(
    width: float, height: float, layout: Literal["constrained", "compressed", "tight"] | None = "constrained"
) -> Figure:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout=layout)
    fig.set_facecolor("white")
    return fig


def torus_ticks(ax: Any, perimeter: float, fingers: tuple[str, str] = ("finger 1", "finger 2")) -> None:
    """Axes of a C-space plot: the square [0, L]², ticks at quarters of L, axes named after the
    ``fingers`` at s1 and s2."""
    ticks = [k / 4 * perimeter for k in range(5)]
    labels = ["0", "$L/4$", "$L/2$", "$3L/4$", "$L$"]
    ax.set_xticks(ticks, labels)
    ax.set_yticks(ticks, labels)
    ax.set_xlim(0, perimeter)
    ax.set_ylim(0, perimeter)
    ax.set_aspect("equal")
    ax.set_xlabel(f"$s_1$ ({fingers[0]}) $\\rightarrow$")
    ax.set_ylabel(f"$s_2$ ({fingers[1]}) $\\rightarrow$")


def cspace_figure(
    friction: ArrayLike,
    perimeter: float,
    levels: Sequence[float] = FIG7_LEVELS,
    curves: Mapping[str, Any] | None = None,
    seeds: Sequence[Any] = (),
    mu: float | None = None,
    colour: bool = False,
    title: str = "C-space diagram: contours of S",
) -> Figure:
    """The C-space of S: contour lines (fig. 7), with ``curves`` and ``seeds`` the curve sets
    and seed markers over them (fig. 11), with ``colour`` S in colour and its colour bar, with
    ``mu`` the force-closure region {S < μ} tinted.

    friction : (n, n) S on the arc-length grid (axis 0 = s1), +inf where infeasible.
    curves : {"symmetry": pieces, "anti_symmetry": pieces, "critical": pieces}, each piece (m, 2)
        in (s1, s2), and optionally "band": the half-width of the diagonal band where the critical
        set is not resolved (shaded).
    seeds : objects with ``.s`` (s1, s2) or ``.grasp.s``, ``.type`` and ``.kind``.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    s = np.asarray(friction, dtype=np.float64)
    n = s.shape[0]
    grid = np.arange(n) * perimeter / n
    fig = _figure(5.0, 4.2, layout=None)
    ax = fig.add_subplot()
    infeasible = ~(s < S_DEGENERATE)  # NaN and +inf included
    handles: list[Any] = []
    extent = (0.0, perimeter, 0.0, perimeter)
    if colour:
        from matplotlib import colormaps

        cmap = colormaps["viridis"]  # the explorer's heat map uses the same table (OpenCV's viridis)
        shown = np.arctan(np.where(infeasible, np.nan, s) / S_HALF) * 2 / np.pi
        im = ax.imshow(shown.T, origin="lower", extent=extent, cmap=cmap, vmin=0, vmax=1, interpolation="nearest")
        bar = fig.colorbar(im, cax=ax.inset_axes((1.03, 0.0, 0.04, 1.0)))  # exactly as tall as the square
        vals = [0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0]
        bar.set_ticks([np.arctan(v / S_HALF) * 2 / np.pi for v in vals], labels=[f"{v:g}" for v in vals])
        bar.set_label(r"$S = \max(|\tan\alpha_1|, |\tan\alpha_2|)$")
    grey = np.where(infeasible.T, 1.0, np.nan)
    ax.imshow(
        grey, origin="lower", extent=extent, cmap=ListedColormap(["#3a3a40" if colour else "#eeeeee"]), vmin=0, vmax=1
    )
    handles.append(Patch(facecolor="#3a3a40" if colour else "#eeeeee", edgecolor="#999999", label="infeasible"))
    if mu is not None and mu > 0:  # {S < 0} is empty: no region to tint or name
        region = np.where((s < mu).T, 1.0, np.nan)
        ax.imshow(region, origin="lower", extent=extent, cmap=ListedColormap(["white"]), alpha=0.45, vmin=0, vmax=1)
        handles.append(Patch(facecolor="white", edgecolor="#777777", label=f"force closure at μ = {number(mu)}"))
    finite = np.where(infeasible, np.nan, s)
    line_colour = "#bbbbbb" if curves is not None or colour else "black"
    ax.contour(grid, grid, finite.T, levels=sorted(levels), colors=line_colour, linewidths=0.6)
    handles.append(
        Line2D([], [], color=line_colour, lw=0.6, label="contours of S: " + ", ".join(f"{v:g}" for v in levels))
    )
    if curves is not None:
        ink = "white" if colour else "black"
        styles: tuple[tuple[str, LineStyleType, str], ...] = (
            ("symmetry", _SHORT_DASH, "symmetry set"),
            ("anti_symmetry", _LONG_DASH, "anti-symmetry set"),
            ("critical", "solid", "critical set"),
        )
        for name, style, label in styles:
            c = "black" if name == "critical" else ink
            for piece in curves.get(name, ()):
                q = np.asarray(piece, dtype=np.float64)
                if q.shape[0] >= 2:
                    ax.plot(q[:, 0], q[:, 1], color=c, lw=1.2, linestyle=style)
            handles.append(Line2D([], [], color="black", lw=1.2, linestyle=style, label=label))
    band = float(curves.get("band", 0.0)) if curves is not None else 0.0
    if curves is not None and band > 0:
        x = np.array([0.0, perimeter])
        ax.fill_between(x, x - band, x + band, color="white", alpha=0.35, lw=0)
        for shift in (perimeter, -perimeter):  # the band continues across the seams
            ax.fill_between(x, x - band + shift, x + band + shift, color="white", alpha=0.35, lw=0)
        handles.append(
            Patch(facecolor="white", edgecolor="#999999", alpha=0.6, label="diagonal band: critical set unresolved")
        )
    kinds_seen: set[tuple[str, str]] = set()
    for sd in seeds:
        pair = np.asarray(getattr(sd, "s", None) if hasattr(sd, "s") else sd.grasp.s, dtype=np.float64)
        typ, kind = str(sd.type), str(sd.kind)
        if kind == "regular":
            continue
        big = typ == "1"
        marker = "D" if kind == "saddle" else "o"
        face = "white" if kind == "saddle" else ("black" if not colour else TYPE_COLOURS.get(typ, "black"))
        if colour and big:
            face = "white"
        for a, b in ((pair[0], pair[1]), (pair[1], pair[0])):
            ax.plot([a], [b], marker=marker, ms=8 if big else 5.5, mfc=face, mec="black", mew=1.0, ls="none")
        kinds_seen.add((typ, kind))
    for (typ, kind), label in (
        (("1", "min"), "type 1 seed (S = 0)"),
        (("2s", "min"), "type 2s minimum"),
        (("2a", "min"), "type 2a minimum"),
    ):
        if (typ, kind) in kinds_seen:
            face = "black" if not colour else ("white" if typ == "1" else TYPE_COLOURS[typ])
            ms = 8 if typ == "1" else 5.5
            handles.append(Line2D([], [], marker="o", ms=ms, mfc=face, mec="black", ls="none", label=label))
    if any(k == "saddle" for _, k in kinds_seen):
        handles.append(
            Line2D(
                [], [], marker="D", ms=5.5, mfc="white", mec="black", ls="none", label="type 2 saddle (regions join)"
            )
        )
    torus_ticks(ax, perimeter)
    ax.set_title(f"{title}   ($L$ = {perimeter * 1e3:.1f} mm)", fontsize=10)
    if colour or curves is not None:  # a long key: beside the square (past the colour bar)
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.32 if colour else 1.03, 1.0), fontsize=8,
                  frameon=False, borderaxespad=0.0)  # fmt: skip
    else:  # fig. 7's two entries: under the square, so the figure is not half blank
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8, frameon=False,
                  borderaxespad=0.0)  # fmt: skip
    return fig


def curve_pieces(curves: CurveSets | None) -> dict[str, Any]:
    """The curve sets as :func:`cspace_figure` takes them: {"symmetry", "anti_symmetry",
    "critical"}: lists of (m, 2) pieces in (s1, s2), and "band": the diagonal band's half-width."""
    if curves is None:
        return {}
    out: dict[str, Any] = {k: list(getattr(curves, k)) for k in ("symmetry", "anti_symmetry", "critical")}
    out["band"] = float(getattr(curves, "diagonal_band", 0.0) or 0.0)
    return out


class Analysed(Protocol):
    """What the C-space figures read of an analysis: an :class:`~graspcore.analysis.Analysis`,
    or any result with the same four attributes (the explorer's cached results)."""

    @property
    def contour(self) -> Contour: ...
    @property
    def cspace(self) -> CSpaceMap: ...
    @property
    def curves(self) -> CurveSets | None: ...
    @property
    def seeds(self) -> Sequence[Any]: ...


def contours_figure(analysis: Analysed, friction: ArrayLike | None = None, title: str = "") -> Figure:
    """The paper's fig. 7 for an analysis: contours of S over the torus.

    friction : (n, n) S on a finer arc-length grid to draw instead of the analysis' own
        (:func:`graspcore.cspace.friction_map`), for smoother lines.
    """
    s = analysis.cspace.friction if friction is None else friction
    return cspace_figure(s, analysis.contour.perimeter, title=title or "C-space diagram: contours of S")


def curves_figure(
    analysis: Analysed, mu: float | None = None, friction: ArrayLike | None = None, title: str = ""
) -> Figure:
    """The paper's fig. 11 for an analysis: S in colour, the symmetry, anti-symmetry and critical
    sets, the seeds, and with ``mu`` the force-closure region {S < μ} tinted."""
    s = analysis.cspace.friction if friction is None else friction
    return cspace_figure(
        s,
        analysis.contour.perimeter,
        curves=curve_pieces(analysis.curves),
        seeds=analysis.seeds,
        mu=mu,
        colour=True,
        title=title or "curve sets and seeds",
    )


def grasp_figure(
    contour: Contour,
    grasp: Grasp | None,
    mu: float,
    seeds: Sequence[Any] = (),
    interval: ArrayLike | None = None,
    title: str = "",
) -> Figure:
    """The object with the selected grasp: fingers, chord, friction cones of half-angle arctan μ,
    the safe ranges at the static μ, and the seed grasps' contact points."""
    fig = _figure(5.6, 5.0)
    ax = fig.add_subplot()
    pts = np.asarray(contour.dense_points) * 1e3
    ax.fill(pts[:, 0], pts[:, 1], color="#f2ede4", zorder=0)
    ax.plot(np.r_[pts[:, 0], pts[0, 0]], np.r_[pts[:, 1], pts[0, 1]], color="black", lw=1.2)
    for sd in seeds:
        if sd.kind == "regular":
            continue
        p = np.asarray(sd.grasp.points) * 1e3
        ax.plot(p[:, 0], p[:, 1], marker="o", ms=4, ls="none", color=TYPE_COLOURS.get(sd.type, "black"))
    caption = ""
    if grasp is not None:
        p = np.asarray(grasp.points) * 1e3
        nrm = np.asarray(grasp.normals)
        size = float(np.ptp(pts, axis=0).max())
        ax.plot(p[:, 0], p[:, 1], color="black", lw=1.0, ls="--")
        half = float(np.arctan(mu))
        for i, colour in enumerate(("#dc3232", "#285adc")):
            # the friction cone: forces within arctan μ of the inward normal, apex at the contact
            ang = float(np.arctan2(-nrm[i, 1], -nrm[i, 0]))
            r = 0.22 * size
            tri = p[i] + r * np.array([[0.0, 0.0], [np.cos(ang - half), np.sin(ang - half)],
                                       [np.cos(ang + half), np.sin(ang + half)]])  # fmt: skip
            ax.fill(tri[:, 0], tri[:, 1], color=colour, alpha=0.25, lw=0)
            ax.plot([p[i, 0]], [p[i, 1]], marker="o", ms=8, color=colour, mec="black")
            ax.annotate(f"finger {i + 1}", p[i], textcoords="offset points", xytext=(6, 6), fontsize=8, color=colour)
        a1, a2 = (number(float(a), 1) for a in grasp.alpha_deg)
        caption = rf"$S = {grasp.friction:.3f}$, $\mu = {number(mu)}$, $\alpha_1 = {a1}^\circ$, $\alpha_2 = {a2}^\circ$"
        if interval is not None:
            iv = np.asarray(interval, dtype=np.float64)
            if np.all(np.isfinite(iv)):
                for i in range(2):
                    s0 = float(grasp.s[i])
                    ss = np.linspace(s0 + iv[i, 0], s0 + iv[i, 1], 24)
                    q = contour.point(contour.u_of_s(ss)) * 1e3
                    ax.plot(q[:, 0], q[:, 1], color="#e0b000", lw=4, alpha=0.8, solid_capstyle="butt")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    # the grasp's numbers as the title's second line: below the axes they met the x label
    ax.set_title((title or "grasp") + (f"\n{caption}" if caption else ""), fontsize=10)
    return fig


def bifurcation_figure(result: MorphResult, lam: float | None = None, title: str = "") -> Figure:
    """S of every seed against the blend λ: type by colour, minima solid, saddles dashed; births
    discs, deaths crosses, transitions open circles; the current λ as a red line."""
    from matplotlib.lines import Line2D

    fig = _figure(6.4, 4.0)
    ax = fig.add_subplot()
    lo, hi = result.lam_range
    top = 0.2
    for br in result.branches:
        if all(k == "regular" for k in br.kind):
            continue
        colour = TYPE_COLOURS.get(br.type, "black")
        kinds = list(br.kind)
        start = 0
        for i in range(1, len(kinds) + 1):
            if i == len(kinds) or kinds[i] != kinds[start]:
                seg = slice(start, min(i + 1, len(kinds)))
                k = kinds[start]
                if k != "regular":
                    ax.plot(br.lam[seg], br.friction[seg], color=colour, lw=2.0 if k == "min" else 1.2,
                            ls="solid" if k == "min" else (0, (4, 2)))  # fmt: skip
                    fin = br.friction[seg][np.isfinite(br.friction[seg])]
                    if fin.size:
                        top = max(top, float(fin.max()))
                start = i
    for ev in result.events:
        if all(k == "regular" for k in ev.kinds):
            continue
        colour = TYPE_COLOURS.get(ev.seed_type, "black")
        if ev.type == "birth":
            ax.plot([ev.lam], [ev.friction], "o", mfc=colour, mec="black", ms=6)
        elif ev.type == "death":
            ax.plot([ev.lam], [ev.friction], "x", color="black", ms=7, mew=2)
        else:
            ax.plot([ev.lam], [ev.friction], "o", mfc="none", mec="black", ms=6)
    if lam is not None and lo - 1e-6 <= lam <= hi + 1e-6:  # a slider's λ can miss the range by rounding
        ax.axvline(lam, color="#e03030", lw=1.0)
        # inside the axes, clear of the title
        ax.text(lam, 0.98, f" λ = {number(lam)}", transform=ax.get_xaxis_transform(), color="#e03030",
                va="top", fontsize=8)  # fmt: skip
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, min(1.5, 1.1 * top))
    ax.set_xlabel(r"blend $\lambda$")
    ax.set_ylabel(r"$S$ (friction needed)")
    ax.set_title(title or "S of every seed along the blend", fontsize=10)
    handles = [Line2D([], [], color=TYPE_COLOURS[t], lw=2, label=f"type {t}") for t in ("1", "2s", "2a")]
    handles += [
        Line2D([], [], color="#555555", lw=1.2, ls=(0, (4, 2)), label="saddle"),
        Line2D([], [], marker="o", color="#555555", ls="none", label="birth"),
        Line2D([], [], marker="x", color="black", mew=2, ls="none", label="death"),
    ]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    return fig


def sweep_figure(sweep: FrictionSweep, mu: float | None = None, title: str = "") -> Figure:
    """The exact number of distinct force-closure regions against μ (steps at the births and
    merges), type 2 births dashed in their type's colour, merges as grey ticks."""
    from matplotlib.lines import Line2D

    fig = _figure(6.0, 3.6)
    ax = fig.add_subplot()
    x1 = float(sweep.mu[-1]) if sweep.mu.size else 1.5
    xs, ys = sweep.steps(x1)
    ax.step(np.append(xs, x1), np.append(ys, ys[-1]), where="post", color="black", lw=2)
    for b, t in zip(sweep.births, sweep.birth_types, strict=True):
        if t != "1" and b <= x1:
            ax.axvline(b, color=TYPE_COLOURS.get(t, "black"), lw=1, ls=(0, (4, 3)))
            ax.annotate(f"{b:.3f}", (b, 0.0), textcoords="offset points", xytext=(3, 3), fontsize=7,
                        color=TYPE_COLOURS.get(t, "black"))  # fmt: skip
    for s in sweep.merges:
        if s <= x1:
            ax.plot([s, s], [0, 0.25], color="#888888", lw=1)
    if mu is not None:
        ax.axvline(mu, color="#e03030", lw=1)
        # inside the axes: above them it met the title
        ax.text(mu, 0.98, f" μ = {number(mu)}", transform=ax.get_xaxis_transform(), color="#e03030", fontsize=8,
                va="top")  # fmt: skip
    ax.set_xlim(0, x1)
    ax.set_ylim(0, max(4, int(ys.max(initial=0)) + 1))
    ax.set_xlabel(r"friction coefficient $\mu$")
    ax.set_ylabel(r"regions of $\{S < \mu\}$")
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_title(title or "Force-closure regions against friction", fontsize=10)
    handles = [
        Line2D([], [], color="black", lw=2, label="distinct regions (exact)"),
        Line2D([], [], color=TYPE_COLOURS["2s"], ls=(0, (4, 3)), label="birth at a 2s minimum"),
        Line2D([], [], color=TYPE_COLOURS["2a"], ls=(0, (4, 3)), label="birth at a 2a minimum"),
        Line2D([], [], color="#888888", label="merge at a saddle"),
    ]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    return fig
