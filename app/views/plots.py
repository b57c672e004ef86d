"""The teaching tools' panel plots as viser uPlot charts: the morph's bifurcation diagram, the
friction sweep (exact region count against μ) and the thumb-and-pair seeds against the pair's
spacing d.

uPlot's aligned mode shares one x array between all series and viser sends every series as a
float64 array, so a series cannot carry uPlot's null gaps. Each curve is therefore a run over
one x interval: :func:`aligned` merges the runs onto one sorted x (repeated x values draw the
vertical steps and marker lines) and gives each run its own samples where it has them, its
linear interpolation between them and NaN outside its interval (the canvas skips NaN points).
Point series (births, merges, the seeds at λ) are NaN except at their points and are drawn with
a transparent line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
import viser.uplot as uplot

from graspcore._types import FloatArray
from graspcore.morph import MorphResult
from graspcore.sweep import FrictionSweep
from graspcore.three import SpacingTrace

TYPE_COLOURS = {"1": "#333333", "2s": "#d63fbf", "2a": "#f08c00"}  # as the exported figures
MARKER = "#e03030"  # the current λ or μ
MERGE = "#888888"
NONE = "rgba(0,0,0,0)"  # the line of a point series


@dataclass(frozen=True)
class Curve:
    """One series before alignment.

    Attributes
    ----------
    x, y : (m,) samples, x non-decreasing (a repeated x is a vertical segment).
    series : its uPlot series options.
    points : a point series: NaN between its samples, never interpolated.
    """

    x: FloatArray
    y: FloatArray
    series: uplot.Series
    points: bool = False


@dataclass(frozen=True)
class Chart:
    """What :meth:`PanelPlot.show` sends: aligned data, series, scales and the title."""

    data: tuple[FloatArray, ...]
    series: tuple[uplot.Series, ...]
    scales: dict[str, uplot.Scale]
    title: str

    def values(self, label: str) -> FloatArray:
        """The y values of the series called ``label`` (NaN where it has none)."""
        i = next(i for i, s in enumerate(self.series) if s.get("label") == label)
        return self.data[i]


def aligned(curves: Sequence[Curve]) -> tuple[FloatArray, list[FloatArray]]:
    """Merge curves onto one x (see the module docstring).

    Returns
    -------
    x : (n,) every curve's x, sorted stably (curve by curve at equal x).
    ys : one (n,) array per curve: its own samples at its entries; for a line, at the other
        curves' entries inside its x interval, its linear interpolation (at one of its repeated
        x, the value on the side of that entry), NaN elsewhere.
    """
    xs = [np.asarray(c.x, dtype=np.float64).ravel() for c in curves]
    owner = np.concatenate([np.full(x.size, i) for i, x in enumerate(xs)]) if xs else np.zeros(0, int)
    index = np.concatenate([np.arange(x.size) for x in xs]) if xs else np.zeros(0, int)
    allx = np.concatenate(xs) if xs else np.zeros(0)
    order = np.lexsort((index, owner, allx))
    x, owner, index = allx[order], owner[order], index[order]
    ys = []
    for i, c in enumerate(curves):
        cx, cy = xs[i], np.asarray(c.y, dtype=np.float64).ravel()
        y = np.full(x.size, np.nan)
        mine = owner == i
        y[mine] = cy[index[mine]]
        if not c.points and cx.size:
            other = ~mine & (x >= cx[0]) & (x <= cx[-1])
            before = owner < i  # at a repeated x of this curve: an earlier curve's entry sees the left value
            lo = np.searchsorted(cx, x, side="left")
            hi = np.searchsorted(cx, x, side="right")
            exact = lo < hi
            left, right = cy[np.minimum(lo, cx.size - 1)], cy[np.maximum(hi - 1, 0)]
            y[other & exact] = np.where(before, left, right)[other & exact]
            between = other & ~exact
            y[between] = np.interp(x[between], cx, cy)
        ys.append(y)
    return x, ys


def chart(
    curves: Sequence[Curve], x_range: tuple[float, float], y_range: tuple[float, float], title: str, x_label: str
) -> Chart:
    """Aligned data, series (the x series, called ``x_label``, first) and fixed scales of ``curves``."""
    x, ys = aligned(curves)
    return Chart(
        data=(x, *ys),
        series=(uplot.Series(label=x_label), *(c.series for c in curves)),
        scales={
            "x": uplot.Scale(time=False, auto=False, range=(float(x_range[0]), float(x_range[1]))),
            "y": uplot.Scale(auto=False, range=(float(y_range[0]), float(y_range[1]))),
        },
        title=title,
    )


def _points(x: Sequence[float], y: Sequence[float], label: str, fill: str, size: float = 8.0) -> Curve:
    xa, ya = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    order = np.argsort(xa, kind="stable")
    return Curve(
        xa[order],
        ya[order],
        uplot.Series(
            label=label,
            stroke=NONE,
            width=1,
            points=uplot.Series_Points(show=True, size=size, fill=fill, stroke="#000000", width=1),
        ),
        points=True,
    )


def _vline(x: float, y0: float, y1: float, label: str) -> Curve:
    return Curve(np.array([x, x]), np.array([y0, y1]), uplot.Series(label=label, stroke=MARKER, width=1.5))


def _runs(lam: FloatArray, kind: Sequence[str]) -> list[slice]:
    """Pieces of a branch with one kind and one direction in λ (a branch through a fold runs
    back); neighbouring pieces share their end sample, so the curve stays connected."""
    n = len(kind)
    step = np.sign(np.diff(np.asarray(lam, dtype=np.float64)))
    cuts = [
        i
        for i in range(1, n - 1)
        if kind[i] != kind[i - 1] or step[i - 1] * step[i] < 0  # a new kind, or λ turns back at i
    ]
    if n >= 2 and kind[n - 1] != kind[n - 2]:
        cuts.append(n - 1)
    starts, ends = [0, *cuts], [*cuts, n - 1]
    return [slice(p, q + 1) for p, q in zip(starts, ends, strict=True) if q > p]


def bifurcation_chart(result: MorphResult, lam: float | None = None) -> Chart:
    """S of every seed branch against λ (type by colour, minima solid, saddles dashed), births and
    deaths as points, and the current λ as a red line with the seeds there as red points."""
    lo, hi = result.lam_range
    curves: list[Curve] = []
    top = 0.2
    for br in result.branches:
        for sl in _runs(br.lam, br.kind):
            k = br.kind[sl.start]
            x, y = np.asarray(br.lam[sl], dtype=np.float64), np.asarray(br.friction[sl], dtype=np.float64)
            ok = np.isfinite(x) & np.isfinite(y)
            if k == "regular" or ok.sum() < 2:
                continue
            x, y = x[ok], y[ok]
            if x[-1] < x[0]:
                x, y = x[::-1], y[::-1]
            top = max(top, float(y.max()))
            colour = TYPE_COLOURS.get(br.type, "#000000")
            style = uplot.Series(
                label=f"type {br.type} {k} ({br.id + 1})", stroke=colour, width=2.0 if k == "min" else 1.4
            )
            if k == "saddle":
                style["dash"] = (5.0, 3.0)
            curves.append(Curve(x, y, style))
    top = min(1.5, 1.1 * top)
    seeds = [ev for ev in result.events if any(k != "regular" for k in ev.kinds)]
    for what in ("birth", "death"):
        evs = [ev for ev in seeds if ev.type == what]
        if evs:
            fill = "#000000" if what == "death" else "#ffffff"
            curves.append(_points([ev.lam for ev in evs], [min(ev.friction, top) for ev in evs], what, fill))
    if lam is not None and lo - 1e-6 <= lam <= hi + 1e-6:
        curves.append(_vline(float(lam), 0.0, top, "λ shown"))
        at = [min(float(s), top) for br, _, s, k in result.seeds_at(lam) if k != "regular" and br.type]
        if at:
            curves.append(_points([float(lam)] * len(at), at, "seeds at λ", MARKER, size=6.0))
    return chart(curves, (lo, hi), (0.0, top), "S of every seed along the blend λ", "λ")


THREE_COLOURS = {"band": "#ff3cc8", "curve": "#ff3cc8", "span": "#f08c00", "moment": "#1f6fd0",
                 "type1": TYPE_COLOURS["1"], "type2s": TYPE_COLOURS["2s"], "type2a": TYPE_COLOURS["2a"]}  # fmt: skip
LONE = "#aaaaaa"  # a seed found at one spacing only


def spacing_chart(trace: SpacingTrace, d: float | None = None, at: Sequence[float] = ()) -> Chart:
    """μ* of every branch of a thumb-and-pair trace against the pair's spacing d (mm), coloured
    by the seed's kind (a branch whose kind changes is split there, as the morph's), the
    branches that appear (white) and end (black) as points, seeds found at one spacing only as
    grey points, and the current ``d`` as a red line with ``at`` (the table's μ*) as red points
    on it. μ* above the plot's top (at most 1.5) is drawn at the top."""
    ds = np.asarray(trace.spacings, dtype=np.float64) * 1e3
    last = len(ds) - 1
    mus = [np.array([trace.seeds[k][i].mu_star for k, i in br], dtype=np.float64) for br in trace.branches]
    finite = [m[np.isfinite(m)] for m in mus]
    top = min(1.5, 1.1 * max([0.2, *(float(m.max()) for m in finite if m.size)]))
    curves: list[Curve] = []
    born: list[tuple[float, float]] = []
    died: list[tuple[float, float]] = []
    lone: list[tuple[float, float]] = []
    for b, br in enumerate(trace.branches):
        x = ds[[k for k, _ in br]]
        y = np.minimum(mus[b], top)
        kinds = [trace.seeds[k][i].kind for k, i in br]
        if len(br) == 1:
            lone.append((float(x[0]), float(y[0])))
            continue
        for sl in _runs(x, kinds):
            k = kinds[sl.start]
            style = uplot.Series(label=f"{k} ({b + 1})", stroke=THREE_COLOURS.get(k, "#000000"), width=2.0)
            curves.append(Curve(x[sl], y[sl], style))
        if br[0][0] > 0:
            born.append((float(x[0]), float(y[0])))
        if br[-1][0] < last:
            died.append((float(x[-1]), float(y[-1])))
    for pts, label, fill, size in ((born, "appears", "#ffffff", 8.0), (died, "ends", "#000000", 8.0),
                                   (lone, "at one spacing", LONE, 6.0)):  # fmt: skip
        if pts:
            curves.append(_points([p[0] for p in pts], [p[1] for p in pts], label, fill, size))
    if d is not None and ds.size and ds[0] - 1e-9 <= d * 1e3 <= ds[-1] + 1e-9:
        curves.append(_vline(float(d) * 1e3, 0.0, top, "d shown"))
        ys = [min(float(v), top) for v in at if np.isfinite(v)]
        if ys:
            curves.append(_points([float(d) * 1e3] * len(ys), ys, "seeds at d", MARKER, size=6.0))
    lo = float(ds[0]) if ds.size else 0.0
    hi = float(ds[-1]) if ds.size and ds[-1] > lo else lo + 1.0
    return chart(curves, (lo, hi), (0.0, top), "μ* of every seed against the pair's spacing", "d (mm)")


def sweep_chart(sweep: FrictionSweep, mu: float | None = None) -> Chart:
    """The exact number of distinct force-closure regions against μ (a staircase with its steps at
    the exact S of the births and merges), the type 2 births and the merges as points, and the
    current μ as a red line."""
    x1 = float(sweep.mu[-1]) if sweep.mu.size else 1.5
    xs, ys = sweep.steps(x1)
    # the staircase: each step's value from its μ to the next step's
    sx = np.append(np.repeat(xs, 2)[1:], x1)
    sy = np.repeat(ys.astype(np.float64), 2)
    ymax = float(max(4, int(ys.max(initial=0)) + 1))

    def count_at(s: float) -> float:
        """The count just above ``s`` (at a step, the value it steps to)."""
        return float(ys[max(int(np.searchsorted(xs, s, side="right")) - 1, 0)])

    curves = [Curve(sx, sy, uplot.Series(label="regions (exact)", stroke="#000000", width=2.0))]
    for t in ("2s", "2a"):
        b = [float(v) for v, ty in zip(sweep.births, sweep.birth_types, strict=True) if ty == t and v <= x1]
        if b:
            curves.append(_points(b, [count_at(v) for v in b], f"birth at a {t} minimum", TYPE_COLOURS[t]))
    m = [float(s) for s in sweep.merges if s <= x1]
    if m:
        curves.append(_points(m, [count_at(s) for s in m], "merge at a saddle", MERGE, size=7.0))
    if mu is not None:
        curves.append(_vline(float(mu), 0.0, ymax, "μ now"))
    return chart(curves, (0.0, x1), (0.0, ymax), "Regions of {S < μ} against μ", "μ")


class PanelPlot:
    """One uPlot chart in a panel folder: added on the first :meth:`show`, then updated.

    Parameters
    ----------
    gui : the client's GUI.
    folder : the folder it goes in.
    legend : show uPlot's legend (the series labels with their values under the cursor).
    """

    def __init__(self, gui: viser.GuiApi, folder: Any, legend: bool = True, aspect: float = 1.5) -> None:
        self._gui = gui
        self._folder = folder
        self._legend = legend
        self._aspect = aspect
        self.handle: viser.GuiUplotHandle | None = None
        self.chart: Chart | None = None

    def show(self, c: Chart) -> None:
        """Send ``c``: only the data when the series stay, else the chart anew in its place (a
        separate series update would reach uPlot before its data, with the counts apart)."""
        self.chart = c
        h = self.handle
        if h is not None and h.series == c.series:
            h.data = c.data
            if h.scales != c.scales:
                h.scales = c.scales
            return
        order = None if h is None else h.order
        if h is not None:
            h.remove()
        with self._folder:
            self.handle = self._gui.add_uplot(
                c.data,
                c.series,
                title=c.title,
                scales=c.scales,
                legend=uplot.Legend(show=self._legend),
                aspect=self._aspect,
                order=order,
            )
