"""Scene nodes of the thumb-and-pair gripper: the μ* = 0 curve points and the three-finger
seeds over the C-space square (under ``/cspace/three``), and the selected grasp's three
contacts with their friction cones on the table (under ``/grasp/three``). The heat map itself
is the C-space view's (coloured by :func:`app.three.mu_star_rgb`). And the panel's trace of the
seeds against the pair's spacing d (:class:`SpacingTracePanel`, a bifurcation diagram against d
as the morph's is against λ)."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from app import three
from app.views import _nodes as nd
from app.views import plots
from app.views.layout import FONT_TICK, Z_CURVES, Z_SEEDS, Z_SELECTION, TableFrame, s_to_cspace
from app.views.plots import PanelPlot
from app.views.workspace import CONE_LENGTH, FINGER_RADIUS
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.three import SpacingTrace, trace_spacing

if TYPE_CHECKING:
    from app.context import ClientContext
    from app.session import Snapshot

log = logging.getLogger(__name__)

ZERO_POINT = 0.007  # world size of a μ* = 0 curve point (the square is 1 unit wide)
SEED_POINT = 0.034
PAIR_LABELS = ("T", "A", "B")  # thumb, pair finger at s2 − d/2, at s2 + d/2


class ThreeView:
    """The thumb-and-pair marks of one client (see the module docstring)."""

    def __init__(self, scene: viser.SceneApi, cspace: Any = None) -> None:
        self.scene = scene
        self.cspace = cspace  # the C-space view whose title and axis labels the mode renames
        self.diff = nd.Diff()
        self._cs = scene.add_frame("/cspace/three", show_axes=False, visible=False)
        self._grasp = scene.add_frame("/grasp/three", show_axes=False, visible=False)

    def set_mode(self, on: bool) -> None:
        """Show the marks (thumb and pair) or hide them (the two-finger grippers); the C-space
        labels name what the heat map shows."""
        if not self.diff.changed("mode", on):
            return
        self._cs.visible = on
        if not on:
            self._grasp.visible = False
        labels = getattr(self.cspace, "labels", None)
        if labels:
            from app.views.cspace_view import AXIS_S1, AXIS_S2, TITLE

            for name, two, mine in (("title", TITLE, three.TITLE), ("s1", AXIS_S1, three.AXIS_S1),
                                    ("s2", AXIS_S2, three.AXIS_S2), ("legend_title", "S", "μ*")):  # fmt: skip
                if name in labels:
                    labels[name].text = mine if on else two

    def show_cspace(self, found: three.ThreeFound | None, perimeter: float, seeds_visible: bool) -> None:
        """The μ* = 0 curve points (always, they are the map's content) and the seed markers
        (pink: μ* = 0 families at their most stable point; white: isolated minima)."""
        key = (None if found is None else id(found), perimeter, seeds_visible)
        if not self.diff.changed("cspace", key):
            return
        zero = np.zeros((0, 2)) if found is None else found.zero
        pts = s_to_cspace(zero, perimeter) if zero.size else np.zeros((1, 2))
        self.scene.add_point_cloud(
            "/cspace/three/zero",
            nd.with_z(pts, Z_CURVES + 0.001).astype(np.float32),
            colors=three.ZERO_RGB,
            point_size=ZERO_POINT,
            point_shape="circle",
            visible=bool(zero.size),
        )
        seeds: Sequence[Any] = () if found is None else found.seeds
        for name, rgb, want in (("families", three.FAMILY_RGB, True), ("minima", three.MINIMUM_RGB, False)):
            sel = [sd.s for sd in seeds if (sd.kind in ("band", "curve")) == want]
            at = s_to_cspace(np.array(sel, dtype=np.float64), perimeter) if sel else np.zeros((1, 2))
            show = bool(sel) and seeds_visible
            for suffix, size, colour in (("_rim", SEED_POINT * 1.35, (0, 0, 0)), ("", SEED_POINT, rgb)):
                self.scene.add_point_cloud(
                    f"/cspace/three/{name}{suffix}",
                    nd.with_z(at, Z_SEEDS + (0.0 if suffix else -0.001)).astype(np.float32),
                    colors=colour,
                    point_size=size,
                    point_shape="circle",
                    visible=show,
                )

    def show_grasp(self, g: three.ThreeGrasp | None, frame: TableFrame, mu: float) -> None:
        """The thumb (red) and the pair (blue) at their contacts, labelled T, A, B, with their
        friction cones (green where the grasp closes at μ, μ* < μ; orange where it does not)."""
        key = None if g is None else (g.s, g.spacing, frame, mu, g.points.tobytes())
        if not self.diff.changed("grasp", key):
            return
        self._grasp.visible = g is not None
        if g is None:
            return
        p = frame.to_world(g.points)
        inward = g.normals
        z = Z_SELECTION
        half = float(np.arctan(mu))
        segs, verts = [], []
        centres = p - inward * FINGER_RADIUS  # the fingers sit outside, touching the contour
        labs = centres - inward * 0.03
        texts: list[str] = list(PAIR_LABELS)
        if np.hypot(*(labs[2] - labs[1])) < 1.25 * FONT_TICK:
            # a pair closer than its letters (d → 0): one label for both, between them
            labs[1] = 0.5 * (labs[1] + labs[2])
            texts[1], texts[2] = f"{PAIR_LABELS[1]},{PAIR_LABELS[2]}", ""
        for i in range(3):
            rgb = three.THUMB_RGB if i == 0 else three.PAIR_RGB
            c = centres[i]
            self.scene.add_icosphere(
                f"/grasp/three/finger{i}", FINGER_RADIUS * (1.0 if i == 0 else 0.8), rgb,
                position=(float(c[0]), float(c[1]), z + 0.01),
            )  # fmt: skip
            lab = labs[i]
            self.scene.add_label(
                f"/grasp/three/label{i}",
                texts[i],
                position=(float(lab[0]), float(lab[1]), z),
                anchor="center-center",
                font_size_mode="scene",
                font_scene_height=FONT_TICK,
            )
            base = float(np.arctan2(inward[i, 1], inward[i, 0]))
            ends = [p[i] + CONE_LENGTH * np.array([np.cos(base + k * half), np.sin(base + k * half)]) for k in (-1, 1)]
            segs += [[p[i], ends[0]], [p[i], ends[1]]]
            verts += [p[i], ends[0], ends[1]]
        rgb = nd.CONE_OK_RGB if g.holds(mu) else nd.CONE_BAD_RGB
        self.scene.add_line_segments("/grasp/three/cones", nd.with_z3(np.array(segs), z), rgb, thickness=0.003)
        self.scene.add_mesh_simple(
            "/grasp/three/cone_fill",
            vertices=nd.with_z(np.array(verts), z - 0.001).astype(np.float32),
            faces=np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8]], np.int32),
            color=rgb,
            opacity=0.25,
            side="double",
        )


def seed_points(found: three.ThreeFound, perimeter: float) -> FloatArray:
    """World points (k, 2) of the seed markers, in the order of ``found.seeds``."""
    if not found.seeds:
        return np.zeros((0, 2))
    return s_to_cspace(np.array([sd.s for sd in found.seeds], dtype=np.float64), perimeter)


class SpacingTracePanel:
    """The "Seeds against the spacing d" folder of one tab (thumb and pair only): a button that
    traces the seeds of the μ* map as d grows (:func:`graspcore.three.trace_spacing` over
    :func:`app.three.trace_spacings`, on its own thread: several seconds, never in a callback),
    a summary, and the plot of μ* of every branch against d with the current d and the seed
    table's μ* marked in red (:func:`app.views.plots.spacing_chart`). The analysis lane calls
    :meth:`show` with its snapshot and seeds; a trace of another shape is not shown.

    Parameters
    ----------
    ctx : the tab's context (session, GUI, grid size, failure reports, the analysis lane).
    folder : the folder it goes in (the gripper's), after ``order`` (viser's; None: at the end).
    """

    def __init__(self, ctx: ClientContext, folder: Any, order: float | None = None) -> None:
        self.ctx = ctx
        gui = ctx.client.gui
        with folder:
            self.folder = gui.add_folder("Seeds against the spacing d", order=order, expand_by_default=True,
                                         visible=False)  # fmt: skip
        with self.folder:
            self.compute = gui.add_button("Trace the seeds as d grows")
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.summary = gui.add_markdown(
                "_The seeds of the μ\\* map traced from d = 0 (the two-finger seeds) to the slider's top._"
            )
            self.key = gui.add_markdown(three.TRACE_KEY, visible=False)
        self.plot = PanelPlot(gui, self.folder, legend=False)
        self._lock = threading.Lock()
        self._tracing = False
        self._closed = False
        self.trace: tuple[Contour, SpacingTrace, int, float] | None = None  # (contour, trace, grid, ms)
        self._key: Any = None
        self.thread: threading.Thread | None = None
        self.compute.on_click(ctx.guard(self._on_compute))

    def close(self) -> None:
        self._closed = True

    def _on_compute(self, _: Any) -> None:
        with self._lock:
            if self._tracing:
                return
            self._tracing = True
        snap = self.ctx.session.snapshot()
        grid = min(three.TRACE_GRID, int(self.ctx.grid))
        ds = three.trace_spacings(snap.contour, three.TRACE_STEPS)
        self.compute.disabled = True
        self.progress.value = 0.0  # the fraction of the spacings done (trace_spacing's progress)
        self.progress.visible = True
        self.summary.content = (
            f"_Tracing the seeds at {len(ds)} spacings, d = 0 … {ds[-1] * 1e3:.1f} mm, grid {grid} (some seconds)…_"
        )
        self.thread = threading.Thread(
            target=self._run, args=(snap.contour, ds, grid), name=f"three-trace-{self.ctx.client.client_id}",
            daemon=True,
        )  # fmt: skip
        self.thread.start()

    def _run(self, contour: Contour, spacings: Sequence[float], grid: int) -> None:
        def progress(done: float) -> None:  # once per spacing: a few updates, no throttle needed
            self.progress.value = 100.0 * done

        try:
            t0 = time.perf_counter()
            tr = trace_spacing(contour, spacings, grid, progress=progress)
            ms = (time.perf_counter() - t0) * 1e3
            log.info("thumb-and-pair trace: %d spacings at grid %d, %.0f ms", len(spacings), grid, ms)
            with self._lock:
                self.trace = (contour, tr, grid, ms)
                self._key = None
        except Exception as exc:
            self.summary.content = "_The trace failed (see the notice)._"
            self.ctx.report("trace of the seeds against d", exc)
        finally:
            with self._lock:
                self._tracing = False
            self.compute.disabled = False
            self.progress.visible = False
        if not self._closed:
            self.ctx.request_analysis()  # the analysis lane draws it, with the table's seeds at d

    def show(self, snap: Snapshot, found: three.ThreeFound | None) -> None:
        """Show the folder in thumb-and-pair mode and the trace of this shape, with ``snap``'s
        spacing and ``found``'s μ* (the seed table's) marked."""
        on = snap.gripper == "thumb_pair"
        if self.folder.visible != on:
            self.folder.visible = on
        with self._lock:
            got, tracing = self.trace, self._tracing
        if not on or got is None or tracing:
            return
        contour, tr, grid, ms = got
        if contour is not snap.contour:
            self._key = "other shape"
            self.summary.content = "_The shape changed since the trace: trace again._"
            self.key.visible = False
            if self.plot.handle is not None:
                self.plot.handle.visible = False
            return
        d = three.spacing_used(contour, snap.spacing)
        at = () if found is None else tuple(float(sd.mu_star) for sd in found.seeds)
        key = (id(tr), d, at)
        if key == self._key:
            return
        self._key = key
        self.summary.content = "  \n".join(three.trace_lines(tr, grid, ms))
        self.key.visible = True
        self.plot.show(plots.spacing_chart(tr, d, at))
        if self.plot.handle is not None and not self.plot.handle.visible:
            self.plot.handle.visible = True
