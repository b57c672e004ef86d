"""The explorer's picture on a recording's scene: the table with the object and the selected
grasp, the C-space diagram (heat map, curve sets, seeds, cross-hair) and the 3D surfaces,
drawn by the app's own views (:mod:`app.views`), plus a one-line readout in the scene (the
live app shows it in the panel, which a recording does not hold).

The views diff what they draw, so a frame re-sends only the nodes that changed, and the heat
map goes out as JPEG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import viser

from app import compute, render, three
from app.views import layout
from app.views.cspace_view import CSpaceView
from app.views.layout import CSPACE_ORIGIN, CSPACE_SIZE, LABEL_BOX, TABLE_CENTRE, TABLE_SIZE, TableFrame
from app.views.legend import legend_bottom
from app.views.surfaces import SurfacesView
from app.views.three_view import ThreeView
from app.views.workspace import WorkspaceView
from graspcore._types import FloatArray
from graspcore.analysis import Analysis, analyze
from graspcore.contour import Contour
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.stability import safe_interval

DEFAULT_GRID = 256
_COUNT_GRID = 64  # the grid of the analyses made only for a region count (the count is exact at any grid)
NO_VIEWS: Mapping[str, bool] = {
    "curves": False,
    "seeds": True,
    "hull": False,
    "landscape": False,
    "torus": False,
}


async def _no_drag(_: Any) -> None:
    """Recordings are not interactive: handle drags go nowhere."""


class Analyses:
    """Full analyses by contour, computed in this process (a batch export does not need the
    live app's helper process) and kept for the export's duration."""

    def __init__(self, grid: int = DEFAULT_GRID) -> None:
        self.grid = int(grid)
        self._items: dict[int, tuple[Contour, compute.Result]] = {}
        self._coarse: dict[int, tuple[Contour, Analysis]] = {}

    def __call__(self, contour: Contour) -> compute.Result:
        hit = self._items.get(id(contour))
        if hit is not None and hit[0] is contour:
            return hit[1]
        a = analyze(contour, grid=self.grid, mu_static=compute.MU_STATIC)
        res = compute.Result(
            contour=contour,
            grid=self.grid,
            cspace=a.cspace,
            curves=a.curves,
            seeds=tuple(a.seeds),
            jaw=a.jaw,
            analysis=a,
        )
        self._items[id(contour)] = (contour, res)
        return res

    def region_count(self, contour: Contour, mu: float) -> int:
        """The exact number of distinct force-closure regions at μ (the merge tree's, as the live
        panel shows). A frame drawn without its analysis (a morph step) is analysed on a coarse
        grid for it: the merge tree's count does not depend on the grid."""
        hit = self._items.get(id(contour))
        if hit is not None and hit[0] is contour and hit[1].analysis is not None:
            return int(hit[1].analysis.regions(mu))
        coarse = self._coarse.get(id(contour))
        if coarse is None or coarse[0] is not contour:
            a = analyze(contour, grid=_COUNT_GRID, mu_static=compute.MU_STATIC)
            coarse = self._coarse[id(contour)] = (contour, a)
        return int(coarse[1].regions(mu))


@dataclass(frozen=True)
class Frame:
    """What one frame of the explorer shows.

    Attributes
    ----------
    contour, name : the object.
    table : the table frame (fixed for a document, so the picture does not jump).
    mu : friction coefficient.
    u : spline parameters (u1, u2) of the selected grasp, or None.
    views : toggles ("curves", "seeds", "hull", "landscape", "torus").
    gripper : "fingers" or "plates".
    seeds : seeds to draw instead of the analysis' (e.g. traced along a morph), or None.
    seeds_key : what identifies ``seeds`` (the views redraw when it changes).
    analysed : whether to run the full analysis (curves, seeds, surfaces); without it only the
        heat map, the contour, the grasp and ``seeds`` are drawn.
    zoom : with a grasp, the C-space window's half side (a fraction of L) that a zoomed camera
        shows around it (its own S patch, the marks at their screen size); None: no zoom.
    spacing : the pair's spacing d of the "thumb_pair" gripper, whose C-space shows μ*
        (:mod:`app.three`): the μ* map, its μ* = 0 curves and seeds, the thumb and the pair.
    """

    contour: Contour
    name: str
    table: TableFrame
    mu: float
    u: tuple[float, float] | None = None
    views: Mapping[str, bool] = field(default_factory=lambda: dict(NO_VIEWS))
    gripper: str = "fingers"
    seeds: Sequence[Any] | None = None
    seeds_key: Any = None
    analysed: bool = True
    zoom: float | None = None
    spacing: float = 0.0


# The readout's two lines sit below the marks' legend; the offline camera's box reaches READOUT_BOTTOM.
READOUT_FONT = 0.034
READOUT_TOP = legend_bottom() - 0.015
READOUT_BOTTOM = READOUT_TOP - 2 * LABEL_BOX * READOUT_FONT


class ExplorerScene:
    """The app's views on a (server-wide) scene; :meth:`show` draws a :class:`Frame`."""

    def __init__(self, scene: viser.SceneApi, analyses: Analyses, heat_grid: int = DEFAULT_GRID) -> None:
        self.scene = scene
        self.analyses = analyses
        self.heat_grid = int(heat_grid)
        self.workspace = WorkspaceView(scene, _no_drag)
        self.cspace = CSpaceView(scene)
        self.three = ThreeView(scene, self.cspace)
        self.surfaces = SurfacesView(scene)
        # the live app's table label asks for drags; a recording cannot be dragged
        scene.add_label(
            "/labels/table",
            "The object on the table",
            position=(float(TABLE_CENTRE[0] - TABLE_SIZE / 2), float(TABLE_CENTRE[1] + TABLE_SIZE / 2 + 0.02), 0.0),
            anchor="bottom-left",
            font_size_mode="scene",
            font_scene_height=0.04,
        )
        self._readout = scene.add_label(
            "/labels/readout",
            " ",
            position=(float(CSPACE_ORIGIN[0]), READOUT_TOP, 0.0),  # below the legend, clear of the s₁ axis label
            anchor="top-left",
            font_size_mode="scene",
            font_scene_height=READOUT_FONT,
        )
        self.grasp: Grasp | None = None
        self.result: compute.Result | None = None
        self._three_text = ""

    def show(self, f: Frame) -> None:
        """Draw a frame (only what changed since the last one is sent)."""
        views = {**NO_VIEWS, **f.views}
        plates = f.gripper == "plates"
        contour = f.contour
        L = contour.perimeter
        cmap = compute.heat(contour, self.heat_grid)
        grasp, interval = None, None
        if f.u is not None:
            grasp = evaluate_grasp(contour, f.u[0], f.u[1])
            interval = np.asarray(safe_interval(contour, f.u[0], f.u[1], compute.MU_STATIC), dtype=np.float64)
        res = self.analyses(contour) if f.analysed else None
        tri = f.gripper == "thumb_pair"
        if tri:  # the thumb and pair: μ*, its own marks, no two-finger grasp, curves or seeds
            self._show_three(f)
            grasp, interval = None, None
        elif self._three_text:  # back from a thumb-and-pair frame
            self.three.set_mode(False)
            self._three_text = ""
        # messages recorded at one instant play together: no atomic() grouping is needed
        ws = self.workspace
        ws.show_contour(contour, f.table, False, bool(views["hull"]))
        ws.show_grasp(grasp, f.table, f.mu, interval, f.gripper)
        if not tri:
            self.cspace.show_heat(render.heat_rgb(cmap.friction, f.mu))
        zoom = f.zoom if grasp is not None else None
        self.cspace.mark_scale = 1.0 if zoom is None else layout.zoom_mark_scale(zoom * layout.CSPACE_SIZE)
        if zoom is not None and grasp is not None:
            s_sel = np.asarray(grasp.s, dtype=np.float64)
            centre, half = layout.zoom_window(s_sel, L, zoom)
            patch = compute.friction_patch(contour, s_sel, zoom * L)
            self.cspace.show_zoom(render.heat_rgb(patch, f.mu), centre, 2.0 * half)
        else:
            self.cspace.show_zoom(None)
        if not tri:
            self.cspace.show_selection(None if grasp is None else np.asarray(grasp.s, float), L, interval)
        seeds = f.seeds if f.seeds is not None else (() if res is None else res.seeds)
        key = f.seeds_key if f.seeds is not None else (None if res is None else id(res))
        self.cspace.show_curves(None if res is None else res.curves, L, key, bool(views["curves"]) and not tri, plates)
        self.cspace.show_seeds(seeds, L, key, bool(views["seeds"]) and not tri, plates)
        if res is not None:
            self.surfaces.show(res, f.mu, bool(views["landscape"]), bool(views["torus"]), bool(views["curves"]))
        else:
            self.surfaces.show(None, f.mu, False, False, False)
        text = self._three_text if tri else readout(self.analyses.region_count(contour, f.mu), f.mu, grasp)
        if self._readout.text != text:
            self._readout.text = text
        self.grasp = grasp
        self.result = res

    def _show_three(self, f: Frame) -> None:
        """The thumb-and-pair picture of a frame (app.three, as the live app draws it)."""
        c, L = f.contour, f.contour.perimeter
        d = three.spacing_used(c, f.spacing)
        tmap = compute.three_heat(c, d, self.heat_grid)
        self.three.set_mode(True)
        self.cspace.show_heat(three.mu_star_rgb(tmap.mu_star, f.mu))
        found = compute.three_found(c, d, min(compute.THREE_SEED_GRID, self.heat_grid))
        self.three.show_cspace(found, L, bool({**NO_VIEWS, **f.views}["seeds"]))
        g = None
        if f.u is not None:
            s = c.s_of_u(np.asarray(f.u, dtype=np.float64))
            g = three.three_grasp(c, float(s[0]), float(s[1]), d)
        self.three.show_grasp(g, f.table, f.mu)
        self.cspace.show_selection(None if g is None else np.asarray(g.s, dtype=np.float64), L, None)
        self.workspace.show_grasp(None, f.table, f.mu, None, "fingers")
        head = f"μ = {render.mu_text(f.mu)}:  thumb and pair, d = {d * 1e3:.1f} mm"
        self._three_text = head if g is None else head + (
            f"\nselected grasp: μ* = {three.mu_star_text(g.mu_star)}, {'holds' if g.holds(f.mu) else 'does not hold'}"
        )  # fmt: skip


def readout(regions: int, mu: float, grasp: Grasp | None) -> str:
    """One line under the C-space square: μ, the region count, the selected grasp's verdict."""
    text = f"μ = {render.mu_text(mu)}:  {regions} force-closure region{'s' if regions != 1 else ''}"
    if grasp is not None:
        holds = grasp.feasible and grasp.friction < mu
        verdict = "holds" if holds else ("infeasible" if not grasp.feasible else "does not hold")
        text += f"\nselected grasp: S = {grasp.friction:.3f}, {verdict}"
    return text


def seed_at(u: Sequence[float] | FloatArray, contour: Contour, seed_type: str, kind: str, rank: int = 0) -> Any:
    """A seed-like record (what :meth:`app.views.cspace_view.CSpaceView.show_seeds` reads) at
    spline parameters ``u``: used for seeds traced along a morph."""
    s = contour.s_of_u(np.asarray(u, dtype=np.float64))
    return _Seed(grasp=_Point(s=s), type=seed_type, kind=kind, on_hull=True, rank=rank)


@dataclass(frozen=True)
class _Point:
    s: Any


@dataclass(frozen=True)
class _Seed:
    grasp: _Point
    type: str
    kind: str
    on_hull: bool
    rank: int


def cspace_box() -> tuple[tuple[float, float], tuple[float, float]]:
    """The C-space square with its labels and legend (world box)."""
    x0, y0 = (float(v) for v in CSPACE_ORIGIN)
    return (x0 - 0.1, y0 - 0.2), (x0 + CSPACE_SIZE + 0.3, y0 + CSPACE_SIZE + 0.07)
