"""One client's wiring: session, views, panel, worker and every callback.

Callbacks are ``async`` (run in order on the event loop) and only change the session and kick
the worker; the worker's two lanes compute and publish (see :mod:`app.worker`). Every callback
is guarded: an exception becomes a notification and a log line, never a dead session.

:class:`ClientApp` is the :class:`app.context.ClientContext` of its features (tours and
teaching tools, capture, the arm view): they get it as ``ctx`` and use nothing else of it.
"""

from __future__ import annotations

import functools
import logging
import threading
import time
from collections import deque
from collections.abc import Callable, Coroutine
from dataclasses import replace
from typing import Any, TypeVar

import numpy as np
import viser
from numpy.typing import NDArray

from app import compute, render, three
from app.capture import CaptureController
from app.certification import CertifyLane
from app.context import AsyncCallback, Callback, ServerContext
from app.editing import PolygonShape, closes_polygon, polygon_json, polygon_of
from app.exports import THREE_EXPORTS, DownloadLane, export_file, safe_stem, three_export_file
from app.follow import FollowerLock
from app.presenter_key import keys_match
from app.samples import Sample
from app.session import EDIT_MODES, GRIPPERS, EditMode, Selection, Session, Snapshot, nearest_index
from app.slots import CPU_SLOTS
from app.teaching import TeachingTools
from app.uploads import DEFAULT_TRANSFER_CAP, display_name, heal_metres, heal_note, limit_uploads
from app.views import layout
from app.views.arm_view import ArmView
from app.views.cspace_view import CSpaceView, seed_marker_points
from app.views.panel import (
    EDIT_LABELS,
    GRIPPER_LABELS,
    SHADE_LABELS,
    SORT_LABELS,
    VIEW_BOXES,
    Panel,
    fmt,
    shape_summary,
)
from app.views.results_panel import ResultsPanel
from app.views.surfaces import SurfacesView
from app.views.three_view import SpacingTracePanel, ThreeView, seed_points
from app.views.workspace import WorkspaceView
from app.worker import LatestWorker
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.families import finger_offset
from graspcore.formats import MAX_UPLOAD_BYTES, parse_contour_report
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.heal import HealReport
from graspcore.jaws import squeeze_orientations
from graspcore.stability import dynamic_class, safe_interval, spring_hessian

_OFFSETS_KEPT = 8  # disc-finger offsets cached per client (see ClientApp.analysed)
log = logging.getLogger(__name__)
T = TypeVar("T")

CLICK_RADIUS = 0.035  # world units: how close a click must be to a seed, a handle or the contour
LATENCY_SAMPLES = 20000
PANEL_WIDTH = 330  # pixels of the docked control panel
LITE_QUEUE = 2  # heat passes waiting for a slot (app.slots) from which drag frames are lightened
LITE_GRID = 64  # heat-map grid of those frames


CUSTOM_SAMPLE = "(own shape)"  # the Sample dropdown when the shape is no built-in sample
EXPORT_LABELS = {"json": "the contour JSON", "svg": "the contour SVG", "analysis": "the analysis JSON",
                 "seeds": "the seeds CSV", "png": "the C-space PNG"}  # fmt: skip


class ClientApp:
    """Everything one browser tab owns.

    Parameters
    ----------
    app : the server-wide application (samples, grid sizes, presenter registry).
    client : the viser client handle.
    """

    def __init__(self, app: ServerContext, client: viser.ClientHandle) -> None:
        self.app = app
        self.client = client
        sample = app.samples[app.start_sample]
        self.session = Session(sample.contour, sample.name)
        self.grid = app.grid
        self.coarse_grid = app.coarse_grid
        # (input arrival, end of the atomic publish that first showed it), perf_counter seconds
        self.input_log: deque[tuple[float, float]] = deque(maxlen=LATENCY_SAMPLES)
        self.heat_frames = 0
        # ((id of the result, μ), seed rank -> GraspQuality) of the seed table (_seed_quality)
        self._quality_cache: tuple[tuple[int, float], dict[int, Any]] | None = None
        self.fine_published_at = 0.0  # perf_counter() when a full-grid analysis was last published
        # (snapshot taken, curves and seeds published) per analysis pass, perf_counter() seconds
        self.analysis_log: deque[tuple[float, float]] = deque(maxlen=LATENCY_SAMPLES)
        # (lane "heat" or "analysis", grid, coarse, compute ms) per pass, for benchmarks.latency: the
        # heat pass's with the disc fingers' offset it may build, the analysis's own (Result.ms)
        self.pass_log: deque[tuple[str, int, bool, float]] = deque(maxlen=LATENCY_SAMPLES)
        self.result: compute.Result | None = None  # the latest published analysis
        self.heat_grid = 0
        self._heat_cache: tuple[Any, float, NDArray[np.uint8]] | None = None
        self._eps_cache: tuple[Any, NDArray[np.uint8]] | None = None
        self._torque_cache: tuple[Contour, Any] | None = None  # the part's torque scale (ρ, centroid)
        self._interval_cache: dict[tuple[int, tuple[float, float]], FloatArray] = {}
        self._zoom: float | None = None  # the C-space zoom's half side (a fraction of L), or None
        self._patch: tuple[Any, Any] | None = None  # (key, S patch) of the zoomed window
        self._notify_lock = threading.Lock()
        self._last_notice: dict[str, float] = {}
        self._drag_error = False
        self._drag_lock = threading.Lock()
        self._pending_drag: tuple[int, FloatArray] | None = None  # newest pointer position of a drag
        self._closed = False
        self.timings: dict[str, float] = {}
        self.mirrored_of: tuple[int, int] | None = None  # (presenter, version) last mirrored
        self._offset_lock = threading.Lock()
        self._offset_build = threading.Lock()  # one build at a time: a second lane asking waits for it
        # the ρ-offsets of the last few (contour, ρ): the heat lane moves on during a drag while
        # the analysis lane still works on an older snapshot, and each must keep its own
        self._offsets: list[tuple[Contour, float, Contour]] = []
        self._squeeze: tuple[Contour, list[tuple[float, float, str]]] | None = None  # jaw plot markers
        self._seen_radius = 0.0  # the disc-finger radius of the last session change
        # thumb and pair (app.three): (contour, spacing, ThreeFound) of the seed table, and the μ* image
        self._three: tuple[Contour, float, three.ThreeFound] | None = None
        self._three_rgb: tuple[Any, float, NDArray[np.uint8]] | None = None
        self._three_grasp: tuple[Any, Contour, three.ThreeGrasp] | None = None  # the selected grasp's

        scene, gui = client.scene, client.gui
        with client.atomic():
            self.workspace = WorkspaceView(scene, self.guard_async(self._on_handle_drag))
            self.cspace = CSpaceView(scene)
            self.surfaces = SurfacesView(scene)
            self.three_view = ThreeView(scene, self.cspace)
            self.panel = Panel(gui, list(app.samples), sample.name)
            gui.main_panel.dock_right()
            gui.main_panel.set_width(PANEL_WIDTH)
        self.upload_limit = limit_uploads(client, DEFAULT_TRANSFER_CAP, self._upload_refused)
        self.upload_limit.set_limit(self.panel.upload, MAX_UPLOAD_BYTES)  # contours: 20 MiB
        self.worker_heat = LatestWorker(
            self._heat_step, self._on_worker_error, f"heat-{client.client_id}", slots=CPU_SLOTS.urgent
        )
        self.worker_analysis = LatestWorker(self._analysis_step, self._on_worker_error, f"analysis-{client.client_id}")
        self.arm = ArmView(self, self.panel.gripper_folder)  # the 3D arm cell
        spacing_order = getattr(self.panel.spacing, "order", None)  # the thumb and pair's trace against d: below d
        self.spacing_trace = SpacingTracePanel(
            self, self.panel.gripper_folder, None if spacing_order is None else float(spacing_order) + 0.5
        )
        self.capture = CaptureController(self, self.panel.capture_folder)  # photos and video
        status_order = getattr(self.panel.status, "order", None)  # the tours folder goes just below it
        self.teaching = TeachingTools(self, None if status_order is None else float(status_order) + 0.01)
        self.results = ResultsPanel(self)  # graspcore batch results, worst parts first
        self.certify = CertifyLane(self, self.panel.seed_folder)  # the Certify button (issue 27)
        p, t = self.panel, self.teaching  # read-only while following the presenter (banner and Leave below the status)
        # exports and figures only read the (mirrored) state: a follower keeps them
        readers = (p.export_json, p.export_svg, p.export_analysis, p.export_seeds, p.export_png, t.fig_format,
                   t.fig_contours, t.fig_curves, t.fig_grasp, t.fig_bifurcation, t.fig_sweep)  # fmt: skip
        self.follow_lock = FollowerLock(
            gui, lambda: app.set_follower(self, False), (p.presenter_key, p.present, p.follow, *readers),
            None if status_order is None else float(status_order) + 0.005,
        )  # fmt: skip
        self.downloads = DownloadLane(self, f"downloads-{client.client_id}")  # exports and figures, off the callbacks
        self._wire()
        self.session.subscribe(self._session_changed)
        self.set_camera("top", panel_pending=True)
        self.worker_heat.start()
        self.worker_analysis.start()
        self.arm.start()
        self.refresh()

    # ------------------------------------------------------------------ the context of the features
    @property
    def samples(self) -> dict[str, Sample]:
        """The built-in samples by name."""
        return self.app.samples  # type: ignore[return-value]

    def refresh(self) -> None:
        """Ask the fast lane for a pass with the newest state (it asks the slow lane when needed)."""
        if not self._closed:
            self.worker_heat.kick()

    def request_analysis(self) -> None:
        """Ask the slow lane for a pass (curves, seeds, seed table, 3D views)."""
        if not self._closed:
            self.worker_analysis.kick()

    def _session_changed(self, snap: Snapshot) -> None:
        """The panel follows every change of the session, whoever made it; so does the analysis
        when the disc fingers' radius changes (the arm panel's slider sets it)."""
        try:
            self.panel.show_state(snap, self.app.samples)
        except Exception:
            log.exception("client %s: the panel could not follow the session", self.client.client_id)
        if snap.finger_radius != self._seen_radius:
            self._seen_radius = snap.finger_radius
            self.refresh()

    # ------------------------------------------------------------------ lifecycle

    def close(self) -> None:
        """Stop the worker lanes (on disconnect)."""
        self._closed = True
        self.worker_heat.stop()
        self.worker_analysis.stop()
        self.arm.close()
        self.capture.close()
        self.teaching.close()
        self.downloads.close()
        self.certify.close()
        self.spacing_trace.close()

    def wait_idle(self, timeout: float = 20.0) -> bool:
        """Block until both lanes are idle (tests and benchmarks)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.worker_heat.wait_idle(0.05) and self.worker_analysis.wait_idle(0.05):
                time.sleep(0.02)
                if self.worker_heat.wait_idle(0.01) and self.worker_analysis.wait_idle(0.01):
                    return True
        return False

    # ------------------------------------------------------------------ guards and notices
    def notify(self, title: str, body: str, color: str = "red", key: str | None = None, every: float = 0.0) -> None:
        """Show a notification (at most once per ``every`` seconds for a given ``key``)."""
        now = time.monotonic()
        with self._notify_lock:
            k = key or title
            if every > 0 and now - self._last_notice.get(k, -1e9) < every:
                return
            self._last_notice[k] = now
        try:
            self.client.add_notification(title, body, color=color, auto_close_seconds=6.0)  # type: ignore[arg-type]
        except Exception:
            log.exception("could not send a notification to client %s", self.client.client_id)

    def report(self, where: str, exc: BaseException) -> None:
        """A failure as a notification and a log line (an invalid contour as a short notice)."""
        if isinstance(exc, ContourError):
            log.info("client %s: %s: %s", self.client.client_id, where, exc)
            self.notify("Invalid contour", f"{_sentence(exc)} The last good contour is kept.", key=where, every=1.0)
        else:
            log.exception("client %s: %s failed", self.client.client_id, where, exc_info=exc)
            self.notify("Something went wrong", f"{where}: {type(exc).__name__}: {exc}", key=where, every=1.0)

    def guard_async(self, fn: AsyncCallback) -> AsyncCallback:
        """``fn`` wrapped so that an exception is reported, never raised into viser."""

        @functools.wraps(fn)
        async def wrapper(event: Any) -> None:
            if self._read_only(event):
                return
            try:
                await fn(event)
            except Exception as exc:
                self.report(fn.__name__.strip("_").replace("_", " "), exc)

        return wrapper

    def guard(self, fn: Callback) -> Callback:
        """``fn`` wrapped so that an exception is reported, never raised into viser."""

        @functools.wraps(fn)
        def wrapper(event: Any) -> None:
            if self._read_only(event):
                return
            try:
                fn(event)
            except Exception as exc:
                self.report(fn.__name__.strip("_").replace("_", " "), exc)

        return wrapper

    def _read_only(self, event: Any) -> bool:
        """A browser's input to a tab that follows the presenter: dropped (see app.follow)."""
        lock = getattr(self, "follow_lock", None)
        return lock is not None and lock.blocks(event)

    def _on_worker_error(self, exc: Exception) -> None:
        self.report("compute", exc)

    # ------------------------------------------------------------------ wiring
    def _wire(self) -> None:
        p = self.panel
        a = self.guard_async
        s = self.guard

        def on(handle: Any, fn: Callable[[Any], Coroutine[Any, Any, None]]) -> None:
            handle.on_update(a(fn)) if not hasattr(handle, "on_click") else handle.on_click(a(fn))

        p.mu.on_update(a(self._on_mu))
        p.sample.on_update(a(self._on_sample))
        p.edit_mode.on_update(a(self._on_edit_mode))
        p.gripper.on_update(a(self._on_gripper))
        p.sort.on_update(a(self._on_sort))
        p.shade.on_update(a(self._on_shade))
        for key, box in VIEW_BOXES.items():
            getattr(p, box).on_update(a(self._option_callback(key, box)))
        on(p.undo, self._on_undo)
        on(p.redo, self._on_redo)
        on(p.reset, self._on_reset)
        on(p.finish_draw, self._on_finish_draw)
        on(p.close_polygon, self._on_close_polygon)
        on(p.all_corners, self._on_all_corners)
        p.corner_radius.on_update(a(self._on_corner_radius))
        p.disc_fingers.on_update(a(self._on_disc_fingers))
        p.spacing.on_update(a(self._on_spacing))
        on(p.cancel_draw, self._on_cancel_draw)
        on(p.clear_selection, self._on_clear_selection)
        on(p.view_top, self._on_view_top)
        on(p.view_3d, self._on_view_3d)
        p.present.on_update(a(self._on_present))
        p.follow.on_update(a(self._on_follow))
        # slow work (parsing, rendering files) runs on the pool, not the event loop
        p.upload.on_upload(s(self._on_upload))
        p.export_json.on_click(s(self._export_callback("json")))
        p.export_svg.on_click(s(self._export_callback("svg")))
        p.export_analysis.on_click(s(self._export_callback("analysis")))
        p.export_seeds.on_click(s(self._export_callback("seeds")))
        p.export_png.on_click(s(self._export_callback("png")))
        self.client.scene.on_click()(a(self._on_scene_click))  # type: ignore[arg-type]

    def set_camera(self, which: str, panel_pending: bool = False, *, zoom: float | None = None) -> None:
        """Point the camera at the main views ("top") or at the landscape and torus ("3d").

        ``panel_pending``: the client has not yet reported the canvas narrowed by the docked
        panel, so its width is taken off the reported one. ``zoom`` (top only, with a selection):
        look at the C-space window of that half side (a fraction of L) around the selected grasp,
        drawn from its own S patch; any other call leaves the zoom.
        """
        cam = self.client.camera
        fov = float(np.radians(30.0))
        snap = self.session.snapshot()
        self._zoom = zoom if which == "top" and zoom is not None and snap.selection is not None else None
        scale = 1.0 if self._zoom is None else layout.zoom_mark_scale(self._zoom * layout.CSPACE_SIZE)
        if scale != self.cspace.mark_scale:  # the marks and the patch are redrawn at the new scale
            self.cspace.mark_scale = scale
            self.refresh()
            self.request_analysis()
        if self._zoom is not None and snap.selection is not None:
            seen = self.analysed(snap)
            s = seen.s_of_u(np.asarray(snap.selection.u, dtype=np.float64))
            centre, half = layout.zoom_window(s, seen.perimeter, self._zoom)
            look = np.array([float(centre[0]), float(centre[1]), 0.0])
            pos = look + np.array([0.0, 0.0, 1.1 * half / np.tan(fov / 2)])  # the window's height fills the view
            up = (0.0, 1.0, 0.0)
        elif which == "top":
            lo, hi = layout.CONTENT_BOX
            look = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0])
            try:
                width = cam.image_width - (PANEL_WIDTH if panel_pending and cam.image_width > 2 * PANEL_WIDTH else 0)
                aspect = max(width, 1) / max(cam.image_height, 1)
            except AssertionError:
                aspect = 1.0
            t = np.tan(fov / 2)
            dist = max((hi[1] - lo[1]) / (2 * t), (hi[0] - lo[0]) / (2 * t * max(aspect, 0.2)))
            pos = look + np.array([0.0, 0.0, dist])
            up = (0.0, 1.0, 0.0)
        else:
            mid = 0.5 * (layout.LANDSCAPE_CENTRE + layout.TORUS_CENTRE)
            look = np.array([mid[0], mid[1], 0.1])
            pos = look + np.array([0.0, -3.2, 3.0])
            up = (0.0, 0.0, 1.0)
        self.workspace.labels.visible = which != "3d"  # the top view's labels, edge-on in 3D
        cam.fov = fov
        cam.up_direction = up
        cam.position = tuple(float(x) for x in pos)  # type: ignore[assignment]
        cam.look_at = tuple(float(x) for x in look)  # type: ignore[assignment]

    # ------------------------------------------------------------------ panel callbacks
    def _input(self) -> None:
        self.session.note_input()
        self.refresh()

    async def _on_mu(self, _: Any) -> None:
        self.session.set_mu(float(self.panel.read("mu")))
        self._input()

    async def _on_sample(self, _: Any) -> None:
        name = str(self.panel.read("sample"))
        sample = self.app.samples.get(name)
        if sample is None or (name == self.session.name and self.session.contour is sample.contour):
            return
        self.session.load(sample.contour, name)
        self._input()

    async def _on_edit_mode(self, _: Any) -> None:
        value, changed = self.panel.read_changed("edit_mode")
        if not changed:  # the echo of a mode the session set (a closed polygon returns to dragging)
            return
        label = str(value)
        mode: EditMode = next(m for m in EDIT_MODES if EDIT_LABELS[m] == label)
        self.session.set_edit_mode(mode)
        self._input()

    async def _on_gripper(self, _: Any) -> None:
        label = str(self.panel.read("gripper"))
        self.session.set_gripper(next(g for g in GRIPPERS if GRIPPER_LABELS[g] == label))
        self._input()
        self.worker_analysis.kick()

    async def _on_sort(self, _: Any) -> None:
        self.worker_analysis.kick()

    async def _on_shade(self, _: Any) -> None:
        self.worker_heat.kick()

    def _option_callback(self, key: str, box: str) -> Callable[[Any], Coroutine[Any, Any, None]]:
        async def cb(_: Any) -> None:
            self.session.set_options(**{key: bool(self.panel.read(box))})
            self._input()
            self.worker_analysis.kick()

        cb.__name__ = f"toggle_{key}"
        return cb

    async def _on_undo(self, _: Any) -> None:
        if self.session.undo():
            self._input()

    async def _on_redo(self, _: Any) -> None:
        if self.session.redo():
            self._input()

    async def _on_reset(self, _: Any) -> None:
        self.session.reset()
        self._input()

    async def _on_finish_draw(self, _: Any) -> None:
        snap = self.session.snapshot()
        if len(snap.draw_points) < 4:
            self.notify("Not enough points", "Place at least 4 control points before finishing.", color="yellow")
            return
        self.session.draw_finish()
        self.session.set_edit_mode("drag")
        self._input()

    async def _on_close_polygon(self, _: Any) -> None:
        self.close_polygon()

    def close_polygon(self) -> bool:
        """Make the clicked vertices the contour, an exact polygon; False (one notice, nothing
        changed) if they make no valid polygon."""
        try:
            shape = self.session.draw_close_polygon()
        except ContourError as exc:
            self.notify("Invalid polygon", f"{_sentence(exc)} Nothing was changed.", key="polygon", every=0.5)
            return False
        self.session.set_edit_mode("drag")
        self.notify("Polygon", f"{shape.n_vertices} vertices: drag them, or fillet the corners.", color="green")
        self._input()
        return True

    async def _on_all_corners(self, _: Any) -> None:
        """The selected corner's fillet radius for every corner (then the slider sets them all)."""
        snap = self.session.snapshot()
        if snap.shape is None:
            return
        radius = float(snap.shape.radii[snap.corner]) if snap.corner is not None else None
        self.session.select_corner(None)
        try:
            if radius is not None:
                self.session.set_fillet(radius)
        except ContourError as exc:
            self.notify("Fillet does not fit", f"{_sentence(exc)} Nothing was changed.", key="fillet", every=0.5)
        self._input()

    async def _on_corner_radius(self, _: Any) -> None:
        value, changed = self.panel.read_changed("corner_radius")
        if self.session.shape is None or not changed:  # not the echo of the radius the session set
            return
        mm = float(value)
        try:
            changed = self.session.set_fillet(mm * 1e-3)
        except ContourError as exc:
            self.notify("Fillet does not fit", f"{_sentence(exc)} Nothing was changed.", key="fillet", every=0.5)
            self.panel.show_state(self.session.snapshot(), self.app.samples)  # the slider back to the radius kept
            return
        if changed:
            self._input()

    async def _on_disc_fingers(self, _: Any) -> None:
        self.session.set_disc_fingers(bool(self.panel.read("disc_fingers")))
        self._input()
        self.worker_analysis.kick()

    async def _on_spacing(self, _: Any) -> None:
        value, changed = self.panel.read_changed("spacing")
        if not changed:  # the echo of the spacing the session set (a tour step)
            return
        self.session.set_spacing(float(value) * 1e-3)
        self._input()
        self.worker_analysis.kick()

    def three_found(self, snap: Snapshot) -> three.ThreeFound | None:
        """The thumb-and-pair seeds of the latest slow pass if they are of this shape and spacing."""
        got = self._three
        if got is None or got[0] is not snap.contour or got[1] != three.spacing_used(snap.contour, snap.spacing):
            return None
        return got[2]

    def select_three_seed(self, index: int) -> None:
        """Select the thumb-and-pair seed ``index`` (in the table's order) of the latest pass."""
        snap = self.session.snapshot()
        found = self.three_found(snap)
        if found is None or not 0 <= index < len(found.seeds):
            return
        u = snap.contour.u_of_s(np.asarray(found.seeds[index].s, dtype=np.float64))
        self.session.select(Selection(u=(float(u[0]), float(u[1])), source="three", seed_rank=int(index)))
        self._input()

    def analysed(self, snap: Snapshot, build: bool = True) -> Contour:
        """The contour the grasp analysis runs on: the shape for point fingers, its ρ-offset for
        disc fingers of radius ρ (exact: a disc touching the shape is a point on the offset).

        The offset (the outer boundary of part ⊕ disc) exists for every valid part; should it
        still fail, that is reported, the point-finger analysis of the shape is used and the
        status line says so (:meth:`offset_failed`). ``build=False`` (on the event loop):
        never build an offset (0.1-0.8 s on a B-spline), take the one the lanes built, if any.
        """
        rho = snap.finger_radius
        if rho <= 0:
            return snap.contour
        hit = self._cached_offset(snap.contour, rho)
        if hit is not None:
            return hit
        if not build:  # the newest offset built, of a shape a moment older
            with self._offset_lock:
                return self._offsets[-1][2] if self._offsets else snap.contour
        with self._offset_build:
            hit = self._cached_offset(snap.contour, rho)  # built by another lane meanwhile
            if hit is not None:
                return hit
            try:
                off = compute.check_contour(finger_offset(snap.contour, rho))
            except ContourError as exc:
                msg = f"{_sentence(exc)} Point fingers are analysed."
                self.notify("Disc fingers", msg, color="yellow", key="disc", every=2.0)
                off = snap.contour
            with self._offset_lock:
                self._offsets = [*self._offsets[-(_OFFSETS_KEPT - 1) :], (snap.contour, rho, off)]
        return off

    def offset_failed(self, snap: Snapshot) -> bool:
        """Whether the disc fingers' offset of this shape could not be built (the analysis then
        runs on point fingers, and the status line must not claim disc fingers)."""
        return snap.finger_radius > 0 and self._cached_offset(snap.contour, snap.finger_radius) is snap.contour

    def _cached_offset(self, contour: Contour, rho: float) -> Contour | None:
        with self._offset_lock:
            return next((off for c, r, off in reversed(self._offsets) if c is contour and r == rho), None)

    async def _on_cancel_draw(self, _: Any) -> None:
        self.session.draw_cancel()
        self._input()

    async def _on_clear_selection(self, _: Any) -> None:
        self.session.select(None)
        self._input()

    async def _on_view_top(self, _: Any) -> None:
        self.set_camera("top")

    async def _on_view_3d(self, _: Any) -> None:
        opts = self.session.options
        if not (opts.landscape and opts.torus):
            self.session.set_options(landscape=True, torus=True)
            self._input()
            self.worker_analysis.kick()
        self.set_camera("3d")

    async def _on_present(self, _: Any) -> None:
        on = bool(self.panel.present.value)
        if on and not keys_match(str(self.panel.presenter_key.value), self.app.presenter_key):
            self.panel.present.value = False
            self.notify("Presenter key needed", "Type the key printed on the server's console.", color="yellow")
            return
        self.app.set_presenter(self, on)

    async def _on_follow(self, _: Any) -> None:
        self.app.set_follower(self, bool(self.panel.follow.value))

    def _sync_sample_dropdown(self) -> None:
        """The Sample dropdown names the shape shown: its sample, or "(own shape)" after an
        import, a capture, a drawing or a blend (choosing that entry loads nothing)."""
        name = self.session.name
        box = self.panel.sample
        want = name if name in self.app.samples else CUSTOM_SAMPLE
        if want == CUSTOM_SAMPLE and CUSTOM_SAMPLE not in box.options:
            box.options = (*box.options, CUSTOM_SAMPLE)  # added last: the current value stays valid
        if box.value != want:
            box.value = want

    # ------------------------------------------------------------------ upload and export
    def _on_upload(self, _: Any) -> None:
        f = self.panel.upload.value
        name = display_name(f.name)  # shown in markdown (raw HTML on) and to followers: never as sent
        try:
            if len(f.content) > MAX_UPLOAD_BYTES:
                raise ContourError(f"the file is too large ({len(f.content)} bytes; the limit is {MAX_UPLOAD_BYTES})")
            heal = heal_metres(self.panel.heal_um.value)  # tessellated arcs merged as the file is read
            shape, healed = _exact_polygon(f.content, f.name, heal)  # lines and fillets: an editable polygon
            # other paths and DXF stay exact (nothing to drag); sampled outlines are fitted with a
            # B-spline, whose control points the editor drags
            if shape is not None:
                contour = shape.contour
            else:
                contour, healed = parse_contour_report(f.content, f.name, exact="auto", heal=heal)
            self.session.load(contour, name, shape=shape)
        except ContourError as exc:
            self.notify(f"Could not import {name}", f"{_sentence(exc)} The current contour is kept.", key="upload")
            return
        what = (
            f"a polygon of {shape.n_vertices} vertices"
            if shape is not None
            else f"{contour.n_control} control points"
            if contour.n_control
            else f"an exact outline of {contour.pieces.shape[0]} pieces"
        )
        self.notify("Imported", f"{name}: {what}.{heal_note(healed)}", color="green")
        self._input()

    def _upload_refused(self, name: str, size: int, limit: int) -> None:
        """An upload dropped while arriving (too large; see :mod:`app.uploads`)."""
        self.notify(
            f"Could not import {display_name(name)}",
            f"The file is too large ({size} bytes; the limit is {limit}). Nothing was changed.",
            key="upload",
        )

    def _export_callback(self, what: str) -> Callable[[Any], None]:
        label = EXPORT_LABELS.get(what, what)

        def cb(_: Any) -> None:
            self.downloads.request(label, functools.partial(self.export, what), self.panel.export_status)

        cb.__name__ = f"export_{what}"
        return cb

    def export(self, what: str) -> tuple[str, bytes]:
        """File name and bytes of an export (see :func:`app.exports.export_file`)."""
        snap = self.session.snapshot()
        g = self.arm.gripper
        settings = {"gripper": snap.gripper, "gripper_model": {k: getattr(g, k) for k in g.__dataclass_fields__}}
        if what == "json" and snap.shape is not None:  # a polygon as its vertices and fillets: it imports editable
            return f"{safe_stem(snap.name)}.json", polygon_json(snap.shape)  # the name export_file gives
        if what in ("json", "svg"):
            return export_file(what, snap.contour, snap.name, self.grid, snap.mu, settings)
        if snap.gripper == "thumb_pair" and what in THREE_EXPORTS:  # the μ* map's seeds and image, not S
            d = settings["spacing"] = three.spacing_used(snap.contour, snap.spacing)
            return three_export_file(what, snap.contour, snap.name, self.grid, snap.mu, d, settings)
        # the analyses are of what the fingers see: the part, or its offset for disc fingers
        settings["finger_radius"] = snap.finger_radius
        name, data = export_file(what, self.analysed(snap), snap.name, self.grid, snap.mu, settings)
        lane = getattr(self, "certify", None)  # (hosts built without the Certify lane export without it)
        if what == "analysis" and lane is not None:  # with the Certify button's certificate, if of these seeds
            data = lane.with_certificate(data, compute.full(self.analysed(snap), self.grid))
        return name, data

    # ------------------------------------------------------------------ scene input
    async def _on_handle_drag(self, event: viser.SceneNodeDragEvent[viser.BatchedMeshHandle]) -> None:
        idx = event.instance_index
        if idx is None:
            return
        snap_frame = self.session.frame
        if event.phase == "start":
            self._drag_error = False
            self.session.begin_drag()
            if self.session.shape is not None:  # dragging a vertex selects its corner for the fillet
                self.session.select_corner(int(idx))
        q = self._pointer_on_table(event.end_position)
        if q is not None and event.phase != "end":
            with self._drag_lock:  # only recorded here: the heat lane applies the newest one
                self._pending_drag = (int(idx), snap_frame.from_world(q[None])[0])
        if event.phase == "end":
            self._apply_drag()
            ok = self.session.end_drag()
            if not ok:
                self.notify(
                    "Invalid shape",
                    "The drag ended on an invalid shape; the last good contour is kept.",
                    key="drag-end",
                )
        self._input()

    def _apply_drag(self) -> None:
        """Move the dragged control point to the newest recorded pointer position.

        Building and checking the new contour costs ~2 ms: on the event loop, 20 tabs dragging at
        20 Hz saturated it, so the drag callback only records the position (latest wins) and the
        heat lane (or the drag's end) applies it. The lock keeps an application in flight from
        landing after the drag's end.
        """
        with self._drag_lock:
            pending, self._pending_drag = self._pending_drag, None
            if pending is None:
                return
            err = self.session.drag_to(*pending)
        if err is not None:
            self._drag_error = True
            self.notify("Invalid shape", f"{_sentence(err)} The last good contour is kept.", key="drag", every=1.5)

    def _pointer_on_table(self, p: tuple[float, float, float]) -> FloatArray | None:
        """Where the line of sight through a drag point meets the table plane (z = 0)."""
        try:
            cam = np.asarray(self.client.camera.position, dtype=np.float64)
        except AssertionError:
            return np.asarray(p[:2], dtype=np.float64)
        d = np.asarray(p, dtype=np.float64) - cam
        hit = layout.ray_to_plane(cam, d, layout.Z_HANDLES)
        return hit if hit is not None else np.asarray(p[:2], dtype=np.float64)

    async def _on_scene_click(self, event: viser.SceneClickEvent) -> None:
        q = layout.ray_to_plane(event.ray_origin, event.ray_direction, 0.0)
        if q is None:
            return
        self.handle_click(q)

    def handle_click(self, q: FloatArray) -> None:
        """A click at world point ``q`` (2,) on the z = 0 plane."""
        if self.capture.handle_click(q):  # a capture click mode (snake points, a length, a box)
            return
        snap = self.session.snapshot()
        c = self.analysed(snap, build=False)
        s = layout.cspace_to_s(q, c.perimeter)
        if s is not None:
            self._click_cspace(q, s, snap)
        elif layout.on_table(q):
            self._click_table(q, snap)
        else:
            return
        self._input()

    def _click_cspace(self, q: FloatArray, s: FloatArray, snap: Snapshot) -> None:
        if snap.gripper == "thumb_pair":  # a three-finger seed marker, or the grasp clicked
            found = self.three_found(snap)
            if found is not None and snap.options.seeds:
                j = nearest_index(seed_points(found, snap.contour.perimeter), q, CLICK_RADIUS)
                if j is not None:
                    u3 = snap.contour.u_of_s(np.asarray(found.seeds[j].s, dtype=np.float64))
                    self.session.select(Selection(u=(float(u3[0]), float(u3[1])), source="three", seed_rank=j))
                    return
            u3 = snap.contour.u_of_s(np.asarray(s))
            self.session.select(Selection(u=(float(u3[0]), float(u3[1])), source="cspace"))
            return
        res = self.result
        if res is not None and res.seeds and snap.options.seeds:
            marks = seed_marker_points(res.seeds, res.contour.perimeter)
            j = nearest_index(np.array([m[1] for m in marks]), q, CLICK_RADIUS)
            if j is not None:
                i = marks[j][0]
                sd = res.seeds[i]
                u = (float(sd.grasp.u[0]), float(sd.grasp.u[1]))
                if j % 2 == 1:  # the mirror marker: fingers swapped
                    u = (u[1], u[0])
                self.session.select(Selection(u=u, source="seed", seed_rank=int(sd.rank)))
                return
        if snap.gripper == "plates" and res is not None and res.jaw is not None:
            js = np.concatenate(
                [res.contour.s_of_u(res.jaw.u[:, 0])[:, None], res.contour.s_of_u(res.jaw.u[:, 1])[:, None]], axis=1
            )
            both = np.vstack([js, js[:, ::-1]])
            w = layout.s_to_cspace(both, res.contour.perimeter)
            k = int(np.argmin(np.hypot(*(w - q).T)))
            s = both[k]
            c = res.contour
        else:
            c = self.analysed(snap, build=False)
        u = c.u_of_s(np.asarray(s))
        self.session.select(Selection(u=(float(u[0]), float(u[1])), source="cspace"))

    def _click_table(self, q: FloatArray, snap: Snapshot) -> None:
        frame, c = snap.frame, self.analysed(snap, build=False)
        p = frame.from_world(q[None])[0]
        mode = snap.edit_mode
        if mode == "draw":
            self.session.draw_add(p)
        elif mode == "polygon":
            drawn = np.array(snap.draw_points, dtype=np.float64).reshape(-1, 2)
            if closes_polygon(frame.to_world(drawn) if drawn.size else drawn, q, CLICK_RADIUS):
                self.close_polygon()  # a click on the first vertex closes the polygon
            else:
                self.session.draw_add(p)
        elif mode == "insert":
            self.session.insert_point(p)
        elif mode == "delete":
            i = nearest_index(frame.to_world(snap.handles), q, CLICK_RADIUS)
            if i is None:
                self.notify(
                    "Nothing to delete", "Click on an orange control point.", color="yellow", key="del", every=1
                )
                return
            self.session.delete_point(i)
        else:
            if snap.shape is not None:  # a click on a polygon vertex selects (or releases) its corner
                i = nearest_index(frame.to_world(snap.shape.vertices), q, CLICK_RADIUS)
                if i is not None:
                    self.session.select_corner(None if i == snap.corner else i)
                    return
            dense = frame.to_world(c.dense_points)
            i = nearest_index(dense, q, CLICK_RADIUS)
            if i is None and c is not snap.contour:
                # disc fingers: a click on the drawn part picks the disc centred ρ out along its normal
                j = nearest_index(frame.to_world(snap.contour.dense_points), q, CLICK_RADIUS)
                if j is not None:
                    fr = snap.contour.frame(np.array([snap.contour.dense_u[j]]), with_s=False)
                    centre = fr.r[0] + snap.finger_radius * fr.n[0]
                    i = int(np.argmin(np.hypot(*(np.asarray(c.dense_points) - centre).T)))
            if i is None:
                return
            self.session.pick_contact(float(c.dense_u[i]))

    # ------------------------------------------------------------------ worker: fast lane
    def _grid_for(self, snap: Snapshot, refine: bool, coarse: int) -> tuple[int, bool]:
        is_coarse = snap.dragging and not refine and coarse < self.grid
        return (coarse if is_coarse else self.grid), is_coarse

    def _analysis_grid_for(self, snap: Snapshot, refine: bool) -> tuple[int, bool]:
        """The slow lane's grid: coarser than the heat map's while dragging."""
        return self._grid_for(snap, refine, min(self.coarse_grid, self.app.coarse_analysis_grid))

    def _heat_step(self, refine: bool) -> bool:
        """Heat map, contour, handles and the selected grasp: fast, published atomically."""
        self._apply_drag()
        snap = self.session.snapshot()
        inputs = self.session.take_inputs()
        grid, coarse = self._grid_for(snap, refine, self.coarse_grid)
        # overloaded during a drag (other tabs' passes queued): a coarser heat map, the contour and
        # the handles only; the selected grasp, its marks and the panel follow when the pointer rests
        lite = coarse and CPU_SLOTS.waiting_urgent >= LITE_QUEUE
        if lite:
            grid = min(grid, LITE_GRID)
        t0 = time.perf_counter()
        seen = self.analysed(snap)  # the shape, or the offset disc fingers see
        cmap = compute.heat(seen, grid)
        tri = snap.gripper == "thumb_pair"  # the μ* map of the thumb and pair (app.three)
        tmap = compute.three_heat(seen, three.spacing_used(seen, snap.spacing), grid) if tri else None
        if tmap is not None:
            rgb = self._mu_star_rgb(tmap, snap.mu)
        elif lite:
            rgb = render.heat_rgb(cmap.friction, snap.mu)
        elif self.panel.shade.value == SHADE_LABELS[1]:
            rgb = self._epsilon_rgb(snap, seen, cmap)
        else:
            rgb = self._heat_rgb(cmap, snap.mu)
        regions = compute.region_count(seen, snap.mu)  # exact (merge tree), None until counted
        grasp, interval = (None, None) if lite or tri else self._selected(snap)
        tgrasp = self._three_selected(snap) if tri and not lite else None
        t1 = time.perf_counter()
        plates = snap.gripper == "plates"
        with self.client.atomic():
            ws = self.workspace
            ws.show_contour(snap.contour, snap.frame, snap.options.control_polygon, snap.options.hull)
            ws.show_offset(seen if seen is not snap.contour else None, snap.frame)
            drawing = snap.edit_mode in ("draw", "polygon")
            editable = snap.options.control_polygon or snap.shape is not None  # a polygon's vertices: always
            ws.show_handles(snap.handles, snap.frame, editable and not drawing)
            ws.show_corner(None if snap.shape is None or snap.corner is None else snap.handles[snap.corner], snap.frame)
            ws.show_draft(np.array(snap.draw_points, dtype=np.float64).reshape(-1, 2), snap.frame)
            pick = None if snap.pick_u is None else seen.point([snap.pick_u])[0]
            ws.show_pick(pick, snap.frame)
            if not lite:
                ws.show_grasp(grasp, snap.frame, snap.mu, interval, snap.gripper, snap.finger_radius)
                self.three_view.set_mode(tri)
                self.three_view.show_grasp(tgrasp, snap.frame, snap.mu)
            self.cspace.show_heat(rgb)
            if tri:  # the zoom patch is of S
                self.cspace.show_zoom(None)
            else:
                self.cspace.show_zoom(*self._zoom_patch(snap, seen))
            if not lite:
                sel_s = None if grasp is None else np.asarray(grasp.s, dtype=np.float64)
                if tgrasp is not None:
                    sel_s = np.asarray(tgrasp.s, dtype=np.float64)
                self.cspace.show_selection(sel_s, seen.perimeter, interval)
                self._update_panel(snap, grasp, interval, regions, plates)
                if tmap is not None:
                    self._update_three_panel(snap, tmap, tgrasp)
        t2 = time.perf_counter()
        if inputs:
            self.input_log.extend((t, t2) for t in inputs)
            self.heat_frames += 1
        self.heat_grid = grid
        self.timings.update(heat_compute=(t1 - t0) * 1e3, heat_publish=(t2 - t1) * 1e3)
        self.pass_log.append(("heat", grid, coarse, (t1 - t0) * 1e3))
        res = self.result
        # compare with the grid the slow lane would pick, not this lane's: the two differ while
        # dragging, and the heat grid would have each lane wake the other on every pass
        if res is None or res.contour is not seen or res.grid != self._analysis_grid_for(snap, refine)[0]:
            self.worker_analysis.kick()
        self.arm.note_snapshot(self._on_shape(snap, seen))
        self.capture.on_publish(snap)
        self.app.presenter_changed(self, snap)
        self.follow_lock.sync()  # a follower's inputs added since stay locked
        return coarse

    def _on_shape(self, snap: Snapshot, seen: Contour) -> Snapshot:
        """``snap`` with its selection on the shape itself, for views that model the fingers on
        the real part (the arm): a grasp on the ρ-offset has its contacts at p - ρ n."""
        sel = snap.selection
        if sel is None or seen is snap.contour:
            return snap
        g = evaluate_grasp(seen, sel.u[0], sel.u[1])
        contacts = g.points - snap.finger_radius * g.normals
        dense = np.asarray(snap.contour.dense_points)
        idx = [int(np.argmin(np.hypot(*(dense - p).T))) for p in contacts]
        u = (float(snap.contour.dense_u[idx[0]]), float(snap.contour.dense_u[idx[1]]))
        return replace(snap, selection=Selection(u=u, source=sel.source))

    def _zoom_patch(self, snap: Snapshot, seen: Contour) -> tuple[NDArray[np.uint8] | None, Any, float]:
        """The zoomed window's heat patch, its world centre and side (None while not zoomed)."""
        if self._zoom is None or snap.selection is None:
            return None, None, 0.0
        s = seen.s_of_u(np.asarray(snap.selection.u, dtype=np.float64))
        centre, half = layout.zoom_window(s, seen.perimeter, self._zoom)
        key = (id(seen), s.tobytes(), self._zoom)
        if self._patch is None or self._patch[0] != key:
            self._patch = (key, compute.friction_patch(seen, s, self._zoom * seen.perimeter))
        return render.heat_rgb(self._patch[1], snap.mu), centre, 2.0 * half

    def _epsilon_rgb(self, snap: Snapshot, seen: Contour, cmap: Any) -> NDArray[np.uint8]:
        """The C-space shaded by ε (L1) at μ (cached per map, μ and finger radius)."""
        key = (cmap, snap.mu, snap.finger_radius, id(snap.contour))
        ec = self._eps_cache
        if ec is not None and ec[0] == key:
            return ec[1]
        radius = snap.finger_radius if seen is not snap.contour else 0.0
        scale = self._part_torque(snap.contour)
        rgb = render.epsilon_rgb(compute.epsilon_map(seen, snap.contour, radius, cmap, snap.mu, scale))
        self._eps_cache = (key, rgb)
        return rgb

    def _mu_star_rgb(self, tmap: Any, mu: float) -> NDArray[np.uint8]:
        """The μ* image of the thumb and pair (cached per map and μ)."""
        hc = self._three_rgb
        if hc is not None and hc[0] is tmap and hc[1] == mu:
            return hc[2]
        rgb = three.mu_star_rgb(tmap.mu_star, mu)
        self._three_rgb = (tmap, mu, rgb)
        return rgb

    def _three_selected(self, snap: Snapshot) -> three.ThreeGrasp | None:
        """The selected grasp as the thumb (at s1) and the pair (centred at s2)."""
        sel = snap.selection
        if sel is None:
            return None
        c = snap.contour
        d = three.spacing_used(c, snap.spacing)
        key = (id(c), sel.u, d)  # the exact μ* (numpy reference) costs ~10 ms: once per grasp
        hit = self._three_grasp
        if hit is not None and hit[0] == key and hit[1] is c:
            return hit[2]
        s = c.s_of_u(np.asarray(sel.u, dtype=np.float64))
        g = three.three_grasp(c, float(s[0]), float(s[1]), d)
        self._three_grasp = (key, c, g)
        return g

    def _update_three_panel(self, snap: Snapshot, tmap: Any, g: three.ThreeGrasp | None) -> None:
        """The thumb-and-pair lines of the panel: μ* over the map, the seeds, the readout."""
        p = self.panel
        found = self.three_found(snap)
        _set_md(p.regions, "  \n".join(three.regions_lines(tmap.mu_star, found, snap.mu, tmap.spacing)))
        title = "Selected grasp"
        sel = snap.selection
        rank = None if sel is None or sel.source != "three" else sel.seed_rank
        if found is not None and rank is not None and 0 <= rank < len(found.seeds):
            sd = found.seeds[rank]
            title = f"Seed #{rank + 1}: {three.KIND_WORDS.get(sd.kind, sd.kind)}"
        _set_md(p.readout, three.readout(g, snap.mu, title, pick_pending=snap.pick_u is not None))
        p.clear_selection.disabled = g is None

    def _heat_rgb(self, cmap: Any, mu: float) -> NDArray[np.uint8]:
        """The heat-map image (cached per map and μ)."""
        hc = self._heat_cache
        if hc is not None and hc[0] is cmap and hc[1] == mu:
            return hc[2]
        rgb = render.heat_rgb(cmap.friction, mu)
        self._heat_cache = (cmap, mu, rgb)
        return rgb

    def _selected(self, snap: Snapshot) -> tuple[Grasp | None, FloatArray | None]:
        sel = snap.selection
        if sel is None:
            return None, None
        seen = self.analysed(snap)
        g = evaluate_grasp(seen, sel.u[0], sel.u[1])
        key = (id(seen), sel.u)
        iv = self._interval_cache.get(key)
        if iv is None:
            iv = np.asarray(safe_interval(seen, sel.u[0], sel.u[1], compute.MU_STATIC), dtype=np.float64)
            if len(self._interval_cache) > 64:
                self._interval_cache.clear()
            self._interval_cache[key] = iv
        return g, iv

    def _update_panel(
        self, snap: Snapshot, grasp: Grasp | None, interval: FloatArray | None, regions: int | None, plates: bool
    ) -> None:
        p = self.panel
        res = self.result
        holding = []
        if res is not None:
            holding = [
                sd
                for sd in res.seeds
                if sd.kind != "regular" and sd.grasp.friction < snap.mu and (not plates or sd.on_hull)
            ]
        mu = render.mu_text(snap.mu)
        lines = [
            f"Counting the force-closure regions at μ = {mu}…"
            if regions is None
            else f"**{regions}** distinct force-closure region{'s' if regions != 1 else ''} at μ = {mu}"
        ]
        if res is not None:
            if holding:
                items = ", ".join(
                    f"#{sd.rank + 1} ({sd.type} {sd.kind}, S = {sd.grasp.friction:.3f})" for sd in holding[:8]
                )
                more = f" and {len(holding) - 8} more" if len(holding) > 8 else ""
                lines.append(f"Seeds that hold ({len(holding)}): {items}{more}")
            else:
                lines.append("No seed holds at this μ.")
        self._sync_sample_dropdown()
        if snap.gripper != "thumb_pair":  # the thumb and pair's lines are _update_three_panel's
            _set_md(p.regions, "  \n".join(lines))
            _set_md(p.readout, self._readout(snap, grasp, interval))
            p.clear_selection.disabled = grasp is None
        grid_note = f"grid {self.heat_grid or self.grid}"
        r = self.result
        extra = "" if r is None else f", {len(r.seeds)} seeds/points, analysis {r.ms:.0f} ms at {r.grid}"
        follower = " — following the presenter" if self.app.is_follower(self) else ""
        _set_md(
            p.status,
            f"_{snap.name}: {shape_summary(snap, self.offset_failed(snap))}, L = {snap.contour.perimeter:.4g} m, "
            f"{grid_note}{extra}{follower}_",
        )

    def _readout(self, snap: Snapshot, g: Grasp | None, interval: FloatArray | None) -> str:
        if g is None:
            if snap.pick_u is not None:
                return "_Finger 1 placed: click a second point on the contour._"
            return "_No grasp selected. Click a seed, the heat map, or two points on the contour._"
        sel = snap.selection
        title = "Selected grasp"
        res = self.result
        seed = None
        if sel is not None and sel.source == "seed" and res is not None:
            seed = next((sd for sd in res.seeds if sd.rank == sel.seed_rank), None)
        if seed is not None:
            title = f"Seed #{seed.rank + 1}: type {seed.type}, {seed.kind}"
        holds = g.feasible and g.friction < snap.mu
        dyn = dynamic_class(spring_hessian(self.analysed(snap), float(g.u[0]), float(g.u[1])))
        to_mm = 1e3

        def rng(i: int) -> str:
            if interval is None or not np.all(np.isfinite(interval[i])):
                return "—"
            lo, hi = interval[i] * to_mm
            return f"±{hi:.2f}" if abs(lo + hi) < 5e-3 else f"{lo:+.2f}/{hi:+.2f}"

        rows = [
            f"**{title}**  ",
            f"S = **{fmt(g.friction)}** — {'holds' if holds else 'does not hold'} at μ = {render.mu_text(snap.mu)}"
            + ("" if g.feasible else " (infeasible: a finger pulls)")
            + "  ",
            f"dynamic class: **{seed.stability if seed is not None and seed.stability else dyn}**"
            + ("" if seed is not None and seed.stability else " (spring potential)")
            + "  ",
            f"chord l = {g.length * to_mm:.2f} mm, det J = {fmt(g.det_j, 2)}",
            *(self._quality_readout(res, seed, snap.mu) or self._epsilon_readout(snap, g)),
            "",
            "| | finger 1 | finger 2 |",
            "|---|---|---|",
            f"| s (mm) | {g.s[0] * to_mm:.2f} | {g.s[1] * to_mm:.2f} |",
            f"| α (deg) | {g.alpha_deg[0]:+.2f} | {g.alpha_deg[1]:+.2f} |",
            f"| κ (1/m) | {g.kappa[0]:.2f} | {g.kappa[1]:.2f} |",
            f"| safe range, μ=0.05 (mm) | {rng(0)} | {rng(1)} |",
        ]
        return "\n".join(rows)

    # ------------------------------------------------------------------ worker: slow lane
    def _analysis_step(self, refine: bool) -> bool:
        """Curves, seeds, seed table, jaw plot and the 3D views."""
        t_snap = time.perf_counter()
        snap = self.session.snapshot()
        grid, coarse = self._analysis_grid_for(snap, refine)
        if coarse and CPU_SLOTS.waiting_urgent >= LITE_QUEUE:
            return True  # overloaded during a drag: analyse when this tab pauses (the refinement pass)
        res = compute.full(self.analysed(snap), grid)
        self.certify.note_result(res)  # a new contour supersedes the certificate
        self._track_seed_selection(snap, res)
        self._auto_select(snap, res, coarse)
        plates = snap.gripper == "plates"
        tri = snap.gripper == "thumb_pair"
        opts = snap.options
        L = res.contour.perimeter
        found = None
        if tri:  # the three-finger seeds (1-3 s): on a still shape only, a drag keeps the last ones
            found = self.three_found(snap)
            if found is None and not coarse:
                d = three.spacing_used(snap.contour, snap.spacing)
                found = compute.three_found(snap.contour, d, min(compute.THREE_SEED_GRID, self.grid))
                self._three = (snap.contour, found.spacing, found)
        with CPU_SLOTS, self.client.atomic():  # queue with the heat passes (see app.slots)
            self.cspace.show_curves(res.curves, L, id(res), opts.curves and not tri, plates)
            self.cspace.show_seeds(res.seeds, L, id(res), opts.seeds and not tri, plates)
            self.three_view.set_mode(tri)
            if tri:
                self.three_view.show_cspace(found, L, opts.seeds)
                self._update_three_table(snap, found)
            else:
                self._update_seed_table(res, plates, None if coarse else snap.mu)
            self.spacing_trace.show(snap, found)  # shown in thumb-and-pair mode only
            self.panel.gripper_note.content = (
                "_Plates: only the anti-symmetry set (bold, long dashes) is reachable; the plot shows S(θ). "
                "Clicking the heat map snaps to the nearest jaw grasp._"
                if plates
                else three.NOTE
                if tri
                else ""
            )
            jaw = res.jaw
            self.panel.set_jaw(
                None if jaw is None else jaw.theta,
                None if jaw is None else jaw.friction,
                (id(res), plates),  # the squeeze marks are computed for plates only
                plates,
                width=None if jaw is None else jaw.width,
                squeeze=self._squeeze_of(res.contour, jaw) if plates and jaw is not None else (),
            )
            surf = tri and (opts.landscape or opts.torus)  # the 3D views show μ* too (the heat lane's map, cached)
            tm = compute.three_heat(res.contour, three.spacing_used(res.contour, snap.spacing), grid) if surf else None
            self.surfaces.show(
                res, snap.mu, opts.landscape, opts.torus, opts.curves, None if tm is None else (tm, found)
            )
        t_pub = time.perf_counter()
        self.analysis_log.append((t_snap, t_pub))
        self.pass_log.append(("analysis", grid, coarse, res.ms))  # its own time (a cache hit: when computed)
        if not coarse:
            self.fine_published_at = t_pub
        if not coarse:
            compute.merge_tree(res)  # the exact region count of the panel (the fast lane reads it)
        self.result = res
        self.follow_lock.sync()  # the seed table's new rows
        self.arm.note_result(res)
        self.timings["analysis"] = res.ms
        self.refresh()  # the fast lane refreshes readouts that depend on the seeds
        return coarse

    def _squeeze_of(self, contour: Contour, jaw: Any) -> list[tuple[float, float, str]]:
        """Goldberg's stable and unstable squeeze orientations ``(theta, width, class)`` for the
        jaw plot, kept for the last contour: exact (graspcore.jaws) on every contour, also on
        every pass of a drag (6-12 ms CPU on the built-in samples)."""
        hit = self._squeeze
        if hit is not None and hit[0] is contour:
            return hit[1]
        got: list[tuple[float, float, str]] = []
        try:
            got = squeeze_orientations(contour)
        except (ContourError, ValueError, FloatingPointError) as exc:
            log.info("client %s: no squeeze orientations: %s", self.client.client_id, exc)
        self._squeeze = (contour, got)
        return got

    def _auto_select(self, snap: Snapshot, res: compute.Result, coarse: bool) -> None:
        """On a new document, select its most stable seed (fig. 3/4 rectangles at once)."""
        if coarse or res.contour is not self.analysed(snap):
            return
        top = next((sd for sd in res.seeds if sd.rank == 0), None)
        sel = (
            None
            if top is None
            else Selection(u=(float(top.grasp.u[0]), float(top.grasp.u[1])), source="seed", seed_rank=0)
        )
        self.session.auto_select(snap.document, sel)

    def _track_seed_selection(self, snap: Snapshot, res: compute.Result) -> None:
        """Keep a selected seed selected while the shape changes (nearest seed of the same type)."""
        sel = snap.selection
        if sel is None or sel.source != "seed" or not res.seeds or res.contour is not self.analysed(snap):
            return
        old = self.result
        typ = None
        if old is not None:
            typ = next((sd.type for sd in old.seeds if sd.rank == sel.seed_rank), None)
        best, best_d, swap = None, np.inf, False
        for sd in res.seeds:
            if typ is not None and sd.type != typ:
                continue
            for sw in (False, True):
                u = sd.grasp.u[::-1] if sw else sd.grasp.u
                d = float(np.max(np.abs(np.remainder(np.asarray(sel.u) - u + 0.5, 1.0) - 0.5)))
                if d < best_d:
                    best, best_d, swap = sd, d, sw
        if best is None or best_d > 0.05:
            return
        u = best.grasp.u[::-1] if swap else best.grasp.u
        new = Selection(u=(float(u[0]), float(u[1])), source="seed", seed_rank=int(best.rank))
        self.session.follow_selection(sel, new)

    def _update_seed_table(self, res: compute.Result, plates: bool, mu: float | None = None) -> None:
        """The seed rows; with ``mu`` (a fine result) each shows ε and p_hold at μ, which the
        table can be sorted by (a drag's coarse results skip them)."""
        order = str(self.panel.sort.value)
        seeds = [sd for sd in res.seeds if not plates or (sd.on_hull and sd.type in ("1", "2a"))]
        quality = self._seed_quality(res, mu)
        if order == SORT_LABELS[1]:
            seeds.sort(key=lambda sd: (sd.grasp.friction, sd.rank))
        elif order == SORT_LABELS[2]:
            seeds.sort(key=lambda sd: (sd.type, sd.kind != "min", sd.rank))
        elif order in SORT_LABELS[3:5] and quality:
            pick = (lambda q: q.epsilon_l1) if order == SORT_LABELS[3] else (lambda q: q.p_hold)
            seeds.sort(key=lambda sd: (-pick(quality[sd.rank]) if sd.rank in quality else 1.0, sd.rank))
        else:
            seeds.sort(key=lambda sd: sd.rank)
        certified = self.certify.certified_ranks(res)  # ✓: the seed sits in a proven unique box
        labels = [self.certify.mark(seed_label(sd), sd, certified) for sd in seeds]
        # shown under the row, never cut off
        notes = [seed_note(quality.get(sd.rank), self.arm.seed_suffix(res, sd)) for sd in seeds]
        ranks = [int(sd.rank) for sd in seeds]

        def on_row(i: int) -> Callback:
            def seed_table(_: Any) -> None:
                self.select_seed(ranks[i])

            return self.guard(seed_table)  # a follower's click is dropped, as on every input

        self.panel.set_seed_rows(labels, (tuple(labels), tuple(notes), order), on_row, notes)

    def _update_three_table(self, snap: Snapshot, found: three.ThreeFound | None) -> None:
        """The seed rows of the thumb and pair: the μ* = 0 families (most stable first), then the
        minima by μ*; a row selects its seed."""
        if found is None:
            self.panel.set_seed_rows([], ("three", None), lambda i: self.guard(lambda _: None))
            self.panel.seed_note.content = "_Finding the three-finger seeds…_"
            return
        L = snap.contour.perimeter
        labels = [three.seed_label(i, sd) for i, sd in enumerate(found.seeds)]
        notes = [three.seed_note(sd, L) for sd in found.seeds]

        def on_row(i: int) -> Callback:
            def three_seed_table(_: Any) -> None:
                self.select_three_seed(i)

            return self.guard(three_seed_table)

        self.panel.set_seed_rows(labels, ("three", id(found), tuple(labels)), on_row, notes)
        if found.error:
            self.panel.seed_note.content = f"_No three-finger seeds: {found.error}._"

    def _quality_readout(self, res: compute.Result | None, seed: Any, mu: float) -> list[str]:
        """A seed's ε and p_hold at μ, from the seed table's figures (none for other grasps,
        whose p_hold would cost a quadrature on every drag step)."""
        cached = self._quality_cache
        if seed is None or res is None or cached is None or cached[0] != (id(res), float(mu)):
            return []
        q = cached[1].get(int(seed.rank))
        if q is None:
            return []
        return [
            f"  \nε (Ferrari–Canny L1) = **{fmt(q.epsilon_l1)}**, L∞ = {fmt(q.epsilon_linf)} (ρ = "
            f"{q.torque_scale * 1e3:.2f} mm); p_hold = **{q.p_hold:.3f}** (σ_s = {q.sigma_s * 1e3:g} mm, "
            f"σ_μ = {q.sigma_mu:g})"
        ]

    def _epsilon_readout(self, snap: Snapshot, g: Grasp) -> list[str]:
        """Any selected grasp's ε (L1, L∞) at μ, exact and cheap (its p_hold, a quadrature, is
        the seed table's): at the contacts on the part, with the part's torque scale."""
        from graspcore.errors import ContourError
        from graspcore.quality import epsilon

        part = snap.contour
        try:
            ts = self._part_torque(part)
            radius = snap.finger_radius if self.analysed(snap) is not part else 0.0
            pts = np.asarray(g.points) - radius * np.asarray(g.normals)
            e1, einf = epsilon(pts, -np.asarray(g.normals), snap.mu, ts.centroid, ts.rho)
        except (ContourError, ValueError):
            return []
        return [
            f"  \nε (Ferrari–Canny L1) = **{fmt(e1)}**, L∞ = {fmt(einf)} (ρ = {ts.rho * 1e3:.2f} mm); "
            "p_hold: see the seed rows"
        ]

    def _part_torque(self, part: Contour) -> Any:
        """The part's :func:`graspcore.quality.torque_scale` (ρ and centroid), kept for the
        latest part: the readout and the ε map share it. ContourError if it has no area."""
        from graspcore.quality import torque_scale

        cached = self._torque_cache
        if cached is not None and cached[0] is part:
            return cached[1]
        ts = torque_scale(part)
        self._torque_cache = (part, ts)
        return ts

    def _seed_quality(self, res: compute.Result, mu: float | None) -> dict[int, Any]:
        """Seed rank -> its :class:`graspcore.quality.GraspQuality` at ``mu`` (ε and p_hold;
        no ICR), cached for the latest result; empty without ``mu`` or an analysis."""
        if mu is None or res.analysis is None:
            return {}
        key = (id(res), float(mu))
        cached = self._quality_cache
        if cached is not None and cached[0] == key:
            return cached[1]
        from graspcore.errors import ContourError
        from graspcore.quality import grasp_quality, torque_scale

        a = res.analysis
        try:
            ts = torque_scale(a.part if a.part is not None else a.contour)
            out = {int(sd.rank): grasp_quality(a, sd.grasp, mu, scale=ts, with_icr=False) for sd in res.seeds}
        except ContourError:  # e.g. a part too small for the default placement error: no column
            out = {}
        self._quality_cache = (key, out)
        return out

    def select_seed(self, rank: int) -> None:
        """Select the seed of a given rank in the latest analysis."""
        res = self.result
        if res is None:
            return
        sd = next((x for x in res.seeds if x.rank == rank), None)
        if sd is None:
            return
        self.session.select(Selection(u=(float(sd.grasp.u[0]), float(sd.grasp.u[1])), source="seed", seed_rank=rank))
        self._input()


def seed_label(sd: Any) -> str:
    """One seed-table row's button: rank, type, kind, S and stability (short: a button shows
    one line, never wrapped)."""
    stab = sd.stability or ("—" if sd.type != "1" else "?")
    hull = "" if sd.on_hull else " (inside hull)"
    kind = getattr(sd, "display_kind", sd.kind)  # a family of type 1 grasps shows as "family"
    return f"#{sd.rank + 1}  type {sd.type} {kind}  S={sd.grasp.friction:.3f}  {stab}{hull}"


def seed_note(quality: Any = None, reach: str = "") -> str:
    """The text under a seed's button: its ε and p_hold (a :class:`graspcore.quality.GraspQuality`,
    if computed) and why the gripper, the arm or the physics check refuses it."""
    q = "" if quality is None else f"ε={quality.epsilon_l1:.3f} p={quality.p_hold:.2f}"
    return "  ".join(t for t in (q, reach.strip()) if t)


def _exact_polygon(data: bytes, name: str, heal: float) -> tuple[PolygonShape | None, HealReport | None]:
    """The editable polygon (lines and fillets) of an imported file read exactly (tessellation
    healed within ``heal`` metres), else None, and what healing merged."""
    try:
        contour, healed = parse_contour_report(data, name, heal=heal)
    except ContourError:  # the B-spline reading of the file decides what to tell
        return None, None
    return polygon_of(contour), healed


def _sentence(exc: BaseException) -> str:
    """An error message as a sentence (capitalised, ending with a full stop)."""
    text = str(exc).strip() or type(exc).__name__
    text = text[0].upper() + text[1:]
    return text if text.endswith((".", "!", "?")) else text + "."


def _set_md(handle: viser.GuiMarkdownHandle, text: str) -> None:
    if handle.content != text:
        handle.content = text
