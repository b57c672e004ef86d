"""The 3D arm cell: a SCARA (after the ADEPT One) with a two-finger gripper, loaded from URDF
with viser's URDF support, the object as a prism on its table (movable with a gizmo or the
sliders), the wrist camera's frustum and, optionally, its view.

Threads (``docs/VISER_NOTES.md``): callbacks only record settings and kick this view's own
latest-wins worker, or tell the player to play, pause or seek. The worker rebuilds the URDF
when the gripper changes, recomputes the reachable part of the C-space, the seed-table notes
and the readouts, and plans reaches on request. The player is one thread per client that, at
~30 Hz while playing, only sets the joint configuration, the object's pose and the scrubber.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
import viser
from numpy.typing import NDArray

from app.arm.planner import (
    CONTACT_HEIGHT,
    OBJECT_HEIGHT,
    ArmPlan,
    ObjectPose,
    arm_mask,
    arm_reach,
    object_origin,
    plan_reach,
    plan_summary,
)
from app.arm.scara import DEFAULT_GEOMETRY, camera_pose, finger_points
from app.arm.urdf import load_urdf, scara_urdf
from app.physics_lift import ArmPhysics
from app.views import _nodes as nd
from app.views.prism import prism_mesh
from app.views.reach_view import ReachOverlay, reach_rgba
from app.views.scene_view import SceneView, SeedClutter, clutter_blocked, seed_clutter
from app.worker import CPU_SLOTS, LatestWorker
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.families import FamilySeed
from graspcore.grasp import Grasp, evaluate_grasp
from graspcore.gripper import GripperModel, Reach, ReachMask, best_reachable_member, reach_mask, reachability

if TYPE_CHECKING:
    from app.context import ClientContext

log = logging.getLogger(__name__)

# The cell sits right of the C-space square, on the same z = 0 plane, at true scale (metres).
ARM_ORIGIN = (2.35, -0.05)
TABLE_LO = (-0.28, -0.62)
TABLE_HI = (0.95, 0.62)
TABLE_RGB = (214, 206, 192)
OBJECT_RGB = (196, 150, 98)
OUTLINE_RGB = (255, 255, 255)
FPS = 40.0  # frames sent per second while playing: the browser gets ≥ 30 even when two share a flush
SLIDER_HZ = 10.0
CAMERA_HZ = 10.0
STATUS_HZ = 4.0
CAMERA_IMAGE = (192, 144)  # width, height of the wrist camera view
POSE_LIMITS = ((0.05, 0.9), (-0.6, 0.6))


TABLE_WORDS = {
    "infeasible": "infeasible",
    "concave": "bend tighter than finger",
    "collision": "finger hits the body",
    "sweep": "finger hits the body",
    "hull": "inside the hull",
    "parallel": "normals not parallel",
    "offset": "off the plates",
    "push": "jaw would not push",
}


def add_arm_cell(scene: viser.SceneApi) -> viser.FrameHandle:
    """The arm cell's frame ``/arm`` at :data:`ARM_ORIGIN`, its table and the dashed rings of the
    SCARA's reach (outer and inner, over the shoulder's range); the live view and the static
    pages build the same cell."""
    root = scene.add_frame("/arm", show_axes=False, position=(ARM_ORIGIN[0], ARM_ORIGIN[1], 0.0))
    lo, hi = np.array(TABLE_LO), np.array(TABLE_HI)
    mid = 0.5 * (lo + hi)
    scene.add_box(
        "/arm/table", color=TABLE_RGB, dimensions=(float(hi[0] - lo[0]), float(hi[1] - lo[1]), 0.02),
        position=(float(mid[0]), float(mid[1]), -0.0105), cast_shadow=False, receive_shadow=True,
    )  # fmt: skip
    geo = DEFAULT_GEOMETRY
    a = np.linspace(-geo.shoulder_limit, geo.shoulder_limit, 181)
    rings = [nd.dashes3(np.c_[r * np.cos(a), r * np.sin(a)], 0.0008, 0.02, 0.015) for r in (geo.reach, geo.min_reach)]
    scene.add_line_segments("/arm/workspace", np.concatenate(rings), (120, 120, 130), thickness=0.003)
    return root


@dataclass(frozen=True)
class SeedReach:
    """Gripper and arm verdict on one seed."""

    reachable: bool
    label: str  # a few words for the seed table
    reason: str  # full sentences
    reach: Reach | None
    grasp: Grasp | None = None  # the grasp judged, on the part (a family's best reachable member)


def part_map(analysis: Any, part: Contour, radius: float) -> Callable[[Grasp], Grasp] | None:
    """The map of a grasp on the analysed contour to its contacts on ``part``
    (:meth:`graspcore.analysis.Analysis.on_part`) for disc fingers of ``radius`` (the analysis
    ran on the offset); None for point fingers (the analysed contour is the part)."""
    if not radius > 0 or analysis is None:
        return None
    return replace(analysis, finger_radius=float(radius), part=part).on_part


def judge_seeds(
    seeds: list[Any],
    contour: Contour,
    gripper: GripperModel,
    part: Contour | None = None,
    on_part: Callable[[Grasp], Grasp] | None = None,
) -> list[tuple[Grasp, Reach]]:
    """The gripper's verdict on each seed, as the batch gives it (``graspcore.batch.rows``).

    A family (a :class:`~graspcore.families.FamilySeed` with ``u_ends``) is judged over its
    extent by :func:`graspcore.gripper.best_reachable_member`: reachable if any member is,
    represented by its best reachable member. Reach is checked on the part at the contacts
    (``part`` and ``on_part`` for disc fingers, whose centres follow the analysed offset
    ``contour``; both None for point fingers).

    Returns
    -------
    Per seed, in order: the grasp judged (on the part) and its :class:`Reach`.
    """
    body = contour if part is None else part
    onto = (lambda g: g) if on_part is None else on_part
    judged: list[Grasp] = []
    for sd in seeds:
        g = sd.grasp
        if isinstance(sd, FamilySeed) and sd.u_ends is not None:
            member, extent = best_reachable_member(contour, sd, gripper, part=part, on_part=on_part)
            if len(extent):
                g = member.grasp
        judged.append(onto(g))
    return list(zip(judged, reachability(body, judged, gripper), strict=True))


def reach_label(reach: Reach, gripper: GripperModel) -> str:
    """A few words (with numbers) for a seed-table row of an unreachable grasp."""
    pl = reach.placement
    if reach.code == "wide":
        return f"too wide ({reach.opening * 1e3:.0f} > {gripper.max_opening * 1e3:.0f} mm)"
    if reach.code == "narrow" and pl is not None:
        return f"too narrow ({pl.width * 1e3:.0f} < {gripper.min_opening * 1e3:.0f} mm)"
    return TABLE_WORDS.get(reach.code, reach.short)


def _offset_of(res: Any, snap: Any) -> bool:
    """Whether ``res`` is the analysis of the disc fingers' offset of ``snap``'s shape (its
    contour carries the snapshot's finger radius as its contact radius)."""
    rho = float(getattr(snap, "finger_radius", 0.0) or 0.0)
    return rho > 0 and res.contour is not snap.contour and res.contour.contact_radius == rho


# ---------------------------------------------------------------------- player
class ArmPlayer:
    """One animation thread per client: while playing, advances the time and calls ``show(t)``
    about ``rate`` times a second; paused, it sleeps.

    Parameters
    ----------
    show : called with the time (s) on the player's thread; must be quick.
    name : thread name.
    rate : frames per second.
    """

    def __init__(self, show: Callable[[float], None], name: str = "arm-player", rate: float = FPS) -> None:
        self._show = show
        self.rate = float(rate)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self.duration = 0.0
        self.t = 0.0
        self.playing = False
        self.speed = 1.0
        self.frames = 0
        self.frame_ms = 0.0  # smoothed cost of one frame (ms)
        self._stamps: list[float] = []
        self._on_end: Callable[[], None] | None = None
        self._seek = False
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    @property
    def fps(self) -> float:
        """Frames shown per second while playing (over the last second of play)."""
        with self._lock:
            st = list(self._stamps)
        if len(st) < 2:
            return 0.0
        return (len(st) - 1) / max(st[-1] - st[0], 1e-9)

    def load(self, duration: float, play: bool = True, on_end: Callable[[], None] | None = None) -> None:
        """A new clip of ``duration`` seconds, from t = 0."""
        with self._lock:
            self.duration = float(duration)
            self.t = 0.0
            self.playing = play
            self._on_end = on_end
            self._stamps.clear()
        self._wake.set()

    def play(self) -> None:
        with self._lock:
            if self.duration <= 0:
                return
            if self.t >= self.duration:
                self.t = 0.0
            self.playing = True
            self._stamps.clear()
        self._wake.set()

    def pause(self) -> None:
        with self._lock:
            self.playing = False
            self._stamps.clear()

    def seek(self, t: float) -> None:
        """Pause and show time ``t``."""
        with self._lock:
            self.playing = False
            self.t = float(np.clip(t, 0.0, self.duration))
            self._seek = True
            self._stamps.clear()
        self._wake.set()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not threading.current_thread():
            self._thread.join(2.0)

    def _run(self) -> None:
        period = 1.0 / self.rate
        last = time.perf_counter()
        next_tick = last
        while not self._stop.is_set():
            with self._lock:
                playing = self.playing
                seek = self._seek
                self._seek = False
            if not playing and not seek:
                self._wake.wait(0.5)
                self._wake.clear()
                last = next_tick = time.perf_counter()
                continue
            now = time.perf_counter()
            ended = None
            with self._lock:
                if self.playing:
                    self.t = min(self.duration, self.t + (now - last) * self.speed)
                    if self.t >= self.duration:
                        self.playing = False
                        ended, self._on_end = self._on_end, None
                t = self.t
                if self.playing or ended is not None:
                    self._stamps.append(now)
                    del self._stamps[: -int(self.rate * 1.5)]
            last = now
            try:
                f0 = time.perf_counter()
                self._show(t)
                self.frames += 1
                self.frame_ms = 0.9 * self.frame_ms + 0.1 * (time.perf_counter() - f0) * 1e3
            except Exception:
                log.exception("arm player: frame at t = %.3f failed", t)
            if ended is not None:
                try:
                    ended()
                except Exception:
                    log.exception("arm player: end-of-clip callback failed")
            next_tick += period
            delay = next_tick - time.perf_counter()
            if delay > 0:
                self._wake.wait(delay)
                self._wake.clear()
            elif delay < -2 * period:  # far behind (a stall): start the schedule afresh
                next_tick = time.perf_counter()
            # slightly late: the next frame follows at once, so jitter does not lower the rate


# ---------------------------------------------------------------------- meshes
# prism_mesh: app.views.prism (the scene view draws the neighbours with it too)


def _yaw_wxyz(yaw: float) -> tuple[float, float, float, float]:
    return nd.rot_z(yaw)


def _frame_name(urdf: Any, link: str, root: str) -> str:
    """The viser node name ViserUrdf gives a link's frame (its ancestor path under ``root``)."""
    scene = urdf.scene
    frames = []
    name = link
    while name != scene.graph.base_frame:
        frames.append(name)
        name = scene.graph.transforms.parents[name]
    return "/".join([f"{root}/visual", *frames[::-1]])


# ---------------------------------------------------------------------- the view
def constrained_stroke(wanted_mm: float, opening_mm: float) -> float:
    """The stroke per finger (mm) the gripper can have: the user's value, unless the fingers
    would close past each other (2 × stroke must stay below the opening less 1 mm); the user's
    value comes back when the opening allows it again."""
    cap = max(math.floor(0.5 * (opening_mm - 1.0)), 1)
    return float(min(wanted_mm, cap))


class ArmView:
    """The arm cell of one client (see the module docstring).

    Parameters
    ----------
    ctx : the client's context (session, latest analysis, seed selection, notices, guards).
    folder : the panel folder ("Gripper & arm") the controls go in.
    """

    def __init__(self, ctx: ClientContext, folder: Any) -> None:
        self.ctx = ctx
        self.client = client = ctx.client
        self.enabled = True
        self._lock = threading.RLock()
        self._pose = ObjectPose()
        self._requests: list[str] = []
        self._plan: ArmPlan | None = None
        self._plan_key: Any = None
        self._urdf_key: Any = None
        self._object_key: Any = None
        self._mask_key: Any = None
        self._reach_mask: tuple[Any, GripperModel, ReachMask] | None = None  # (result, gripper, its mask)
        self._seed_key: Any = None
        self._seed_cache: dict[int, SeedReach] = {}
        self._judged: tuple[Any, list[tuple[Grasp, Reach]]] | None = None  # judge_seeds, per result
        self._sel_key: Any = None
        self._last_snapshot_key: Any = None
        self._dragging = False
        self._log: list[str] = []
        self._urdf: Any = None
        self._robot_frame: viser.FrameHandle | None = None
        self._robot_gen = 0
        self._camera_node: str | None = None
        self._camera_on_arm = False
        self._slider_at = 0.0
        self._camera_at = 0.0
        self._wrist_key: Any = None  # what the parked arm's wrist view last showed
        self._status_at = 0.0
        self._contour: Contour | None = None
        self._origin = np.zeros(2)
        self._sel_text = ""  # readout parts: the selected grasp, the plan
        self._plan_text = ""
        self._mask_fraction: float | None = None
        # presenter mode (the server sets both): the arm view this one follows, if any, and the
        # views that follow this one; a follower plays the presenter's clips, never plans its own
        self.leader: Callable[[], ArmView | None] = lambda: None
        self.followers: Callable[[], list[ArmView]] = lambda: []
        self._led_playing = False  # while following: whether the presenter's clip is playing
        self.worker = LatestWorker(
            self._step, self._on_error, f"arm-{client.client_id}", idle_seconds=1e9, slots=CPU_SLOTS
        )
        self.player = ArmPlayer(self._show_time, f"arm-player-{client.client_id}")
        self.physics = ArmPhysics(self)  # the lift simulated in MuJoCo, the seeds' physics check
        self.scene_view = SceneView(self)  # the other objects on the table, pick and place among them
        try:
            with client.atomic():
                self._build_scene()
                self._build_gui(folder)
            self.reach_overlay = ReachOverlay(client.scene)
        except Exception:
            log.exception("client %s: the arm view could not be built", client.client_id)
            self.enabled = False

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        if self.enabled:
            self.worker.start()
            self.physics.start()
            self.scene_view.start()
            self.kick()

    def close(self) -> None:
        self.enabled = False
        self.player.stop()
        self.worker.stop()
        self.physics.close()
        self.scene_view.close()

    def kick(self) -> None:
        if self.enabled:
            self.worker.kick()

    def wait_idle(self, timeout: float = 20.0) -> bool:
        return self.worker.wait_idle(timeout)

    def _on_error(self, exc: Exception) -> None:
        log.error("client %s: arm view pass failed: %s", self.client.client_id, exc)
        self.ctx.notify("Arm", f"{type(exc).__name__}: {exc}", key="arm-error", every=2.0)

    # ------------------------------------------------------------------ hooks from the controller
    def note_snapshot(self, snap: Any) -> None:
        """Called after each fast-lane pass: wake the worker if anything it shows changed.

        While a control point is dragged the arm waits (the heat lanes of every client share the
        interpreter); the drag's end is a change and wakes it.
        """
        if not self.enabled:
            return
        self._dragging = bool(snap.dragging)
        sel = snap.selection
        key = (id(snap.contour), None if sel is None else sel.u, snap.mu, snap.gripper, snap.dragging)
        if key != self._last_snapshot_key:
            self._last_snapshot_key = key
            if not snap.dragging:
                self.kick()

    def note_result(self, res: Any) -> None:
        """Called when the analysis lane has published a new result."""
        if not self._dragging:
            self.kick()

    def seed_suffix(self, res: Any, sd: Any) -> str:
        """Seed-table note: empty if the gripper and the arm can take the seed, else the reason."""
        if not self.enabled or self._dragging:  # notes come back when the drag ends
            return ""
        got = self._seed_reach(res).get(int(sd.rank))
        physics = self.physics.suffix(res, sd)
        if got is None or got.reachable:
            return physics
        return f"  ✗ {got.label}" + physics

    # ------------------------------------------------------------------ settings
    @property
    def gripper(self) -> GripperModel:
        """The current gripper, as the session holds it (the sliders set its sizes there)."""
        return self.ctx.session.gripper_model()

    @property
    def pose(self) -> ObjectPose:
        with self._lock:
            return self._pose

    @property
    def plan(self) -> ArmPlan | None:
        with self._lock:
            return self._plan

    def set_pose(self, pose: ObjectPose) -> None:
        (lx, hx), (ly, hy) = POSE_LIMITS
        p = ObjectPose(
            float(np.clip(pose.x, lx, hx)), float(np.clip(pose.y, ly, hy)), math.remainder(pose.theta, 2 * math.pi)
        )
        with self._lock:
            old = self._pose
            dt = abs(math.remainder(p.theta - old.theta, 2 * math.pi))
            if abs(p.x - old.x) < 1e-6 and abs(p.y - old.y) < 1e-6 and dt < 1e-5:
                return  # the browser echoes poses in single precision: that is not a move
            self._pose = p
        self.kick()
        self.scene_view.kick()  # the part moved on the scene's table: its default place too
        self._kick_followers()

    def request(self, what: str) -> None:
        """Queue "grasp" (plan and play the selected grasp) or "auto" (most stable first)."""
        with self._lock:
            self._requests.append(what)
        self.kick()

    # ------------------------------------------------------------------ scene
    def _build_scene(self) -> None:
        sc = self.client.scene
        self.root = add_arm_cell(sc)
        lo, hi = np.array(TABLE_LO), np.array(TABLE_HI)
        mid = 0.5 * (lo + hi)
        sc.add_label(
            "/arm/title",
            "SCARA after the ADEPT One",
            position=(float(mid[0]), float(lo[1]) + 0.03, 0.001), anchor="bottom-center",
            font_size_mode="scene", font_scene_height=0.03,
        )  # fmt: skip
        self.robot_root = sc.add_frame("/arm/robot", show_axes=False)
        self.object_node = sc.add_frame("/arm/object", show_axes=False)
        self.path_root = sc.add_frame("/arm/path", show_axes=False)
        self.handle = sc.add_transform_controls(
            "/arm/handle", scale=0.12, active_axes=(True, True, False), depth_test=False, opacity=0.8,
            position=(self._pose.x, self._pose.y, OBJECT_HEIGHT + 0.004),
        )  # fmt: skip
        self.handle.on_update(self.ctx.guard_async(self._on_handle))

    def _build_gui(self, folder: Any) -> None:
        gui = self.client.gui
        g = self.ctx.session.gripper_model()
        with folder:
            self.radius = gui.add_slider("Finger radius (mm)", 0.5, 15.0, 0.5, g.radius * 1e3)
            self.plate_width = gui.add_slider("Plate width (mm)", 5.0, 80.0, 1.0, g.plate_width * 1e3, visible=False)
            self.opening = gui.add_slider("Max opening (mm)", 10.0, 250.0, 1.0, g.max_opening * 1e3)
            self.stroke = gui.add_slider("Stroke per finger (mm)", 2.0, 120.0, 1.0, g.stroke * 1e3)
            self._stroke_wanted = g.stroke * 1e3  # the user's stroke; the opening may cap what is used
            self.shade = gui.add_checkbox("Hatch unreachable grasps in C-space", True)
            self.reach_note = gui.add_markdown("")
            with gui.add_folder("Arm", expand_by_default=True):
                self.grasp_button = gui.add_button("Grasp selected", icon=viser.Icon.HAND_GRAB)
                self.auto_button = gui.add_button("Try the most stable first", icon=viser.Icon.LIST_NUMBERS)
                self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
                self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
                self.time_slider = gui.add_slider("Time (s)", 0.0, 1.0, 0.01, 0.0, disabled=True)
                self.play_status = gui.add_markdown("_No motion planned._")
                self.readout = gui.add_markdown("")
                self.physics.build_gui(gui)
                self.view_arm = gui.add_button("Camera: arm")
                self.camera_view = gui.add_checkbox("Wrist camera view", False)
                self.camera_image = gui.add_image(
                    np.zeros((CAMERA_IMAGE[1], CAMERA_IMAGE[0], 3), np.uint8), label="wrist camera", visible=False
                )
            with gui.add_folder("Object on the arm's table", expand_by_default=False):
                self.pose_x = gui.add_slider("x (m)", POSE_LIMITS[0][0], POSE_LIMITS[0][1], 0.005, self._pose.x)
                self.pose_y = gui.add_slider("y (m)", POSE_LIMITS[1][0], POSE_LIMITS[1][1], 0.005, self._pose.y)
                self.pose_theta = gui.add_slider("Turn (deg)", -180.0, 180.0, 1.0, 0.0)
                self.pose_reset = gui.add_button("Reset object")
            self.scene_view.build_gui(gui)
        a = self.ctx.guard_async  # a failure notifies, the session goes on
        for h in (self.radius, self.plate_width, self.opening, self.stroke):
            h.on_update(a(self._on_gripper_param))
        self.shade.on_update(a(self._on_any))
        self.camera_view.on_update(a(self._on_camera_view))
        self.grasp_button.on_click(a(self._on_grasp))
        self.auto_button.on_click(a(self._on_auto))
        self.play_button.on_click(a(self._on_play))
        self.pause_button.on_click(a(self._on_pause))
        self.time_slider.on_update(a(self._on_scrub))
        self.view_arm.on_click(a(self._on_view_arm))
        for h in (self.pose_x, self.pose_y, self.pose_theta):
            h.on_update(a(self._on_pose_slider))
        self.pose_reset.on_click(a(self._on_pose_reset))

    # ------------------------------------------------------------------ callbacks (quick, never block; guarded)
    async def _on_gripper_param(self, event: viser.GuiEvent) -> None:
        opening = float(self.opening.value) * 1e-3
        if event.target is self.stroke and event.client is not None:
            self._stroke_wanted = float(self.stroke.value)  # what the user set, kept through constraints
        stroke = constrained_stroke(self._stroke_wanted, opening * 1e3) * 1e-3
        if round(stroke * 1e3) != round(float(self.stroke.value)):
            self.stroke.value = round(stroke * 1e3)
        self.ctx.session.set_gripper_sizes(
            radius=float(self.radius.value) * 1e-3,
            plate_width=float(self.plate_width.value) * 1e-3,
            max_opening=opening,
            stroke=stroke,
        )
        self.kick()

    async def _on_any(self, event: viser.GuiEvent) -> None:
        self.kick()

    async def _on_camera_view(self, event: viser.GuiEvent) -> None:
        self.camera_image.visible = bool(self.camera_view.value)
        self._camera_at = 0.0
        self._wrist_key = None
        if not self.player.playing:
            self.player.seek(self.player.t)
        self.kick()  # nothing to play: the worker renders the view from the parked arm

    async def _on_grasp(self, event: viser.GuiEvent) -> None:
        self.request("grasp")

    async def _on_auto(self, event: viser.GuiEvent) -> None:
        self.request("auto")

    async def _on_play(self, event: viser.GuiEvent) -> None:
        self.player.play()

    async def _on_pause(self, event: viser.GuiEvent) -> None:
        self.player.pause()

    async def _on_scrub(self, event: viser.GuiEvent) -> None:
        if event.client is None:  # the player moving the scrubber
            return
        self.player.seek(float(self.time_slider.value))

    async def _on_view_arm(self, event: viser.GuiEvent) -> None:
        self.set_camera()

    async def _on_pose_slider(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        self.set_pose(
            ObjectPose(float(self.pose_x.value), float(self.pose_y.value), math.radians(float(self.pose_theta.value)))
        )

    async def _on_pose_reset(self, event: viser.GuiEvent) -> None:
        self.set_pose(ObjectPose())

    async def _on_handle(self, event: viser.TransformControlsEvent) -> None:
        if event.client is None:
            return
        x, y, _ = (float(v) for v in event.target.position)
        w, _, _, z = (float(v) for v in event.target.wxyz)
        self.set_pose(ObjectPose(x, y, 2.0 * math.atan2(z, w)))

    def set_camera(self) -> None:
        """Look at the arm cell from the front, obliquely, z up."""
        cam = self.client.camera
        try:
            aspect = max(cam.image_width, 1) / max(cam.image_height, 1)
        except AssertionError:  # the client has not reported its canvas yet
            aspect = 1.5
        look = np.array([ARM_ORIGIN[0] + 0.36, ARM_ORIGIN[1] + 0.04, 0.1])
        back = max(0.85, 1.25 / max(aspect, 0.3))  # a narrow canvas needs the camera further back
        cam.fov = float(np.radians(40.0))
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = tuple(float(v) for v in look + back * np.array([0.5, -1.55, 0.95]))  # type: ignore[assignment]
        cam.look_at = tuple(float(v) for v in look)  # type: ignore[assignment]
        self._camera_on_arm = True

    # ------------------------------------------------------------------ worker
    def _step(self, refine: bool) -> bool:
        snap = self.ctx.session.snapshot()
        if snap.dragging and not self._requests:
            return False
        res = self.ctx.result
        leader = self.leader()
        led_pose = None if leader is None else leader.pose
        with self._lock:
            requests, self._requests = self._requests, []
            if led_pose is not None:
                requests = []  # a follower's own requests never reach here (read-only): none are kept
                self._pose = led_pose
        if leader is None:
            self._led_playing = False
        gripper = self.gripper
        pose = self.pose
        contour = snap.contour
        self._sync_sliders(gripper)
        self._sync_urdf(gripper)
        self._sync_object(contour, pose, bool(snap.dragging))
        if leader is None:
            self._sync_plan(contour, gripper, pose, snap.mu)
        if res is not None and res.contour is contour:
            self._sync_mask(res, gripper, pose)
        if res is not None and (res.contour is contour or _offset_of(res, snap)):
            seeds = self._seed_reach(res)  # judged on the part, with disc fingers too
            self._sync_reach_note(res, seeds, gripper)
        if res is not None and res.contour is contour:
            self.physics.note(res, gripper, snap.mu)
        self._sync_selected(snap, gripper, pose)
        if leader is not None:
            self._follow(leader)
        for what in requests:
            if what == "grasp":
                self._do_grasp(snap, gripper, pose)
            elif what == "auto":
                self._do_auto(snap, res, gripper, pose)
        self._sync_wrist()
        return False

    def _sync_sliders(self, gripper: GripperModel) -> None:
        """The size sliders follow the session's gripper (set elsewhere too: a batch design)."""
        mm = (
            (self.radius, gripper.radius * 1e3),
            (self.plate_width, gripper.plate_width * 1e3),
            (self.opening, gripper.max_opening * 1e3),
            (self.stroke, gripper.stroke * 1e3),
        )
        if abs(float(self.stroke.value) - mm[3][1]) > 1e-6:
            self._stroke_wanted = mm[3][1]  # first: the slider's callback constrains this value
        for handle, value in mm:
            if abs(float(handle.value) - value) > 1e-6:
                handle.value = value

    def _sync_urdf(self, gripper: GripperModel) -> None:
        key = (
            gripper.finger,
            gripper.radius,
            gripper.plate_width,
            gripper.plate_thickness,
            gripper.max_opening,
            gripper.stroke,
        )
        if key == self._urdf_key:
            return
        self._urdf_key = key
        from viser.extras import ViserUrdf

        model = load_urdf(scara_urdf(gripper))
        self.player.pause()
        with self._lock, self.client.atomic():
            # each build gets its own root: removing the old root removes its whole tree at once
            # (ViserUrdf.remove() removes parents before children and warns for every child)
            old = self._robot_frame
            self._robot_gen += 1
            root = f"/arm/robot/g{self._robot_gen}"
            self._robot_frame = self.client.scene.add_frame(root, show_axes=False)
            if old is not None:
                old.remove()
            self._urdf = ViserUrdf(self.client, model, root_node_name=root)
            self._camera_node = _frame_name(model, "camera", root)
            self.client.scene.add_camera_frustum(
                f"{self._camera_node}/frustum", fov=DEFAULT_GEOMETRY.camera_fov,
                aspect=CAMERA_IMAGE[0] / CAMERA_IMAGE[1], scale=0.035, thickness=0.0012, color=(20, 120, 220),
            )  # fmt: skip
            self._urdf.update_cfg(DEFAULT_GEOMETRY.home(gripper))
            self.radius.visible = gripper.thin
            self.plate_width.visible = not gripper.thin
        self._drop_plan("the gripper changed")

    def _sync_object(self, contour: Contour, pose: ObjectPose, dragging: bool = False) -> None:
        key = id(contour)
        if key != self._object_key and not dragging:  # while a control point is dragged, the old prism stays
            self._object_key = key
            self.scene_view.kick()  # the place target shows the new outline
            self._contour = contour
            self._origin = object_origin(contour)
            v, f = prism_mesh(contour, self._origin, OBJECT_HEIGHT)
            outline = np.asarray(contour.dense_points) - self._origin
            with self.client.atomic():
                self.client.scene.add_mesh_simple(
                    "/arm/object/body", v.astype(np.float32), f, color=OBJECT_RGB, flat_shading=True,
                    side="double", cast_shadow=True, receive_shadow=True,
                )  # fmt: skip
                self.client.scene.add_line_segments(
                    "/arm/object/outline", nd.segments3(outline, OBJECT_HEIGHT + 0.0006, closed=True), OUTLINE_RGB,
                    thickness=0.0025,
                )  # fmt: skip
        if (self.plan is None or self.plan.pose != pose) and not self.scene_view.playing:
            self._place_object(pose)

    def _place_object(self, pose: ObjectPose) -> None:
        with self.client.atomic():
            self.object_node.position = (pose.x, pose.y, 0.0)
            self.object_node.wxyz = _yaw_wxyz(pose.theta)
            self.handle.position = (pose.x, pose.y, OBJECT_HEIGHT + 0.004)
            self.handle.wxyz = _yaw_wxyz(pose.theta)
            for h, v in ((self.pose_x, pose.x), (self.pose_y, pose.y), (self.pose_theta, math.degrees(pose.theta))):
                if abs(float(h.value) - v) > 1e-6:
                    h.value = round(v, 4)

    def _sync_plan(self, contour: Contour, gripper: GripperModel, pose: ObjectPose, mu: float) -> None:
        plan = self.plan
        if plan is None:
            return
        if plan.contour is not contour or plan.gripper != gripper or plan.pose != pose:
            self._drop_plan("the object, its pose or the gripper changed")
        elif plan.mu != mu:
            new = plan_reach(contour, plan.grasp, gripper, pose=pose, mu=mu)
            with self._lock:
                self._plan = new
            self._set_readout_plan(new)
            if not self.player.playing:
                self.player.seek(self.player.t)

    def _drop_plan(self, why: str) -> None:
        with self._lock:
            had = self._plan is not None
            self._plan = None
        self._wrist_key = None  # the wrist view returns to the parked arm
        self.player.load(0.0, play=False)
        if self._urdf is not None:
            with self.client.atomic():
                self._urdf.update_cfg(DEFAULT_GEOMETRY.home(self.gripper))
                self.path_root.visible = False
                self.handle.visible = True
                self.play_button.disabled = True
                self.pause_button.disabled = True
                self.time_slider.disabled = True
        self._place_object(self.pose)
        if had:
            self.play_status.content = f"_Motion cleared ({why}); press **Grasp selected** to plan again._"
            self._plan_text = ""
        self._kick_followers()

    def _sync_mask(self, res: Any, gripper: GripperModel, pose: ObjectPose) -> None:
        shade = bool(self.shade.value)
        key = (id(res), gripper, pose, shade, self.scene_view.version)
        if key == self._mask_key:
            return
        self._mask_key = key
        if not shade:
            self.reach_overlay.show(None, False)
            return
        # the gripper's mask does not move with the part or its neighbours: kept (0.4 s at grid 128)
        cached = self._reach_mask
        if cached is not None and cached[0] is res and cached[1] == gripper:
            m = cached[2]
        else:
            m = reach_mask(res.contour, gripper, res.cspace)
            self._reach_mask = (res, gripper, m)
        arm = arm_mask(m, pose, object_origin(res.contour))
        if self.scene_view.neighbours:  # grasps a neighbour blocks are hatched as the arm's
            arm &= ~clutter_blocked(self.scene_view.scene(), m, gripper, m.reachable & arm)
        self.reach_overlay.show(reach_rgba(m.reachable, arm, m.code), True)
        self._mask_fraction = float(np.mean(m.reachable & arm))

    def _seed_reach(self, res: Any) -> dict[int, SeedReach]:
        gripper = self.gripper
        pose = self.pose
        table = getattr(self, "scene_view", None)  # the other objects on the table (None: only the part)
        scene = None if table is None or not table.neighbours else table.scene()
        key = (id(res), gripper, pose, 0 if table is None else table.version)
        with self._lock:
            if key == self._seed_key:
                return self._seed_cache
        # judged on the part (the shape the arm holds); the analysis may be of its offset
        part = self.ctx.session.snapshot().contour
        on_part = None if res.contour is part else part_map(res.analysis, part, res.contour.contact_radius)
        origin = object_origin(part)
        out: dict[int, SeedReach] = {}
        seeds = list(res.seeds)
        # the families' judgement (0.1-0.4 s on a CAD part) does not depend on the pose: kept
        jkey = (id(res), gripper, id(part))
        if self._judged is not None and self._judged[0] == jkey:
            judged = self._judged[1]
        else:
            judged = judge_seeds(seeds, res.contour, gripper, part if on_part is not None else None, on_part)
            self._judged = (jkey, judged)
        for sd, (g, r) in zip(seeds, judged, strict=True):
            if not r.reachable:
                out[int(sd.rank)] = SeedReach(False, reach_label(r, gripper), r.reason, r, g)
                continue
            ok, why = arm_reach(r.placement, pose, origin)
            blocked = seed_clutter(scene, g, gripper) if ok and scene is not None else None  # a neighbour in the way
            if blocked is not None:
                out[int(sd.rank)] = SeedReach(False, blocked.label, blocked.reason, r, g)
                continue
            out[int(sd.rank)] = SeedReach(ok, "" if ok else "out of reach", why, r, g)
        changed = False
        with self._lock:
            if key != self._seed_key:
                changed = True
                self._seed_key, self._seed_cache = key, out
        if changed:
            self.ctx.request_analysis()  # the seed table shows these notes
        return out

    def _sync_reach_note(self, res: Any, seeds: dict[int, SeedReach], gripper: GripperModel) -> None:
        minima = [sd for sd in res.seeds if sd.kind == "min"]
        ok = [sd for sd in minima if seeds.get(int(sd.rank)) is not None and seeds[int(sd.rank)].reachable]
        frac = self._mask_fraction
        text = (
            f"_{gripper.describe()}: **{len(ok)} of {len(minima)}** seed grasps reachable"
            + ("" if frac is None or not self.shade.value else f"; {100 * frac:.0f} % of the C-space (hatched: not)")
            + "._"
        )
        bad = [sd for sd in minima if sd not in ok and int(sd.rank) in seeds]
        if bad:
            text += "  \n" + "  \n".join(f"#{sd.rank + 1}: {seeds[int(sd.rank)].reason}" for sd in bad[:6])
            if len(bad) > 6:
                text += f"  \n… and {len(bad) - 6} more."
        if self.reach_note.content != text:
            self.reach_note.content = text

    def _sync_selected(self, snap: Any, gripper: GripperModel, pose: ObjectPose) -> None:
        sel = snap.selection
        key = (id(snap.contour), None if sel is None else sel.u, gripper, pose, snap.mu, self.scene_view.version)
        if key == self._sel_key:
            return
        self._sel_key = key
        if sel is None:
            text = "_Select a grasp (a seed, the heat map or two contour points), then **Grasp selected**._"
        else:
            g = evaluate_grasp(snap.contour, sel.u[0], sel.u[1])
            r = reachability(snap.contour, g, gripper)
            if r.reachable:
                ok, why = arm_reach(r.placement, pose, object_origin(snap.contour))
                blocked = self._clutter(g, gripper) if ok else None
                if blocked is not None:
                    ok, why = False, blocked.reason
            else:
                ok, why = False, r.reason
            fc = g.feasible and g.friction < snap.mu
            text = (
                f"**Selected grasp: {'reachable' if ok else 'unreachable'}**"
                + (f" — {why}" if not ok else f" (opening {r.opening * 1e3:.1f} mm)")
                + f"  \n{'In force closure' if fc else 'Not in force closure'} at μ = {snap.mu:.2f}"
                + f" (S = {g.friction:.3f})."
            )
        self._sel_text = text
        self._render_readout()

    def _render_readout(self) -> None:
        parts = [self._sel_text, self._plan_text]
        if self._log:
            parts.append("**Most stable first:**  \n" + "  \n".join(self._log[-8:]))
        text = "\n\n".join(p for p in parts if p)
        if self.readout.content != text:
            self.readout.content = text
            self._kick_followers()

    def _set_readout_plan(self, plan: ArmPlan) -> None:
        physics = self.physics.simulate(plan)  # MuJoCo decides the lift (this worker's thread)
        self._plan_text = plan_summary(plan) + (f"\n\n{physics}" if physics else "")
        self._render_readout()

    # ------------------------------------------------------------------ planning and playing
    def _do_grasp(self, snap: Any, gripper: GripperModel, pose: ObjectPose) -> None:
        sel = snap.selection
        with self._lock:
            self._log = []
        if sel is None:
            self.ctx.notify(
                "No grasp selected",
                "Select a grasp first (a seed, the heat map or two contour points).",
                color="yellow",
            )
            return
        g = evaluate_grasp(snap.contour, sel.u[0], sel.u[1])
        blocked = self._clutter(g, gripper)
        if blocked is not None:  # the reach is planned on an empty table: refuse what a neighbour blocks
            self.ctx.notify("Unreachable grasp", blocked.reason, color="yellow", key="arm-unreachable")
            return
        plan = plan_reach(snap.contour, g, gripper, pose=pose, mu=snap.mu)
        self._start(plan)
        if not plan.reachable:
            self.ctx.notify("Unreachable grasp", plan.reason, color="yellow", key="arm-unreachable")

    def _do_auto(self, snap: Any, res: Any, gripper: GripperModel, pose: ObjectPose) -> None:
        if res is None or res.contour is not snap.contour:
            self.ctx.notify("Still analysing", "The seeds are not ready yet; try again in a moment.", color="yellow")
            return
        log_lines: list[str] = []
        chosen: ArmPlan | None = None
        judged = self._seed_reach(res)
        for sd in sorted((s for s in res.seeds if s.kind == "min"), key=lambda s: s.rank):
            got = judged.get(int(sd.rank))
            # a family by its best reachable member, on the part
            g = sd.grasp if got is None or got.grasp is None else got.grasp
            plan = plan_reach(snap.contour, g, gripper, pose=pose, mu=snap.mu)
            tag = f"#{sd.rank + 1} (type {sd.type}, S = {sd.grasp.friction:.3f})"
            blocked = self._clutter(g, gripper)
            if blocked is not None:
                log_lines.append(f"{tag}: skipped — {blocked.label}")
                continue
            if not plan.reachable:
                log_lines.append(f"{tag}: skipped — {plan.reason}")
                continue
            if not plan.holds:
                log_lines.append(f"{tag}: skipped — would slip: S ≥ μ = {snap.mu:.2f}")
                continue
            log_lines.append(f"{tag}: **reachable and holds — grasping**")
            chosen = plan
            self.ctx.select_seed(int(sd.rank))
            break
        if chosen is None:
            log_lines.append("_No seed is reachable and holds at this μ with this gripper._")
        with self._lock:
            self._log = log_lines
        if chosen is not None:
            self._start(chosen)
        else:
            self._render_readout()

    def _clutter(self, g: Grasp, gripper: GripperModel) -> SeedClutter | None:
        """Whether a neighbour on the scene's table blocks the grasp ``g`` on the part."""
        if not self.scene_view.neighbours:
            return None
        return seed_clutter(self.scene_view.scene(), g, gripper)

    def _start(self, plan: ArmPlan) -> None:
        self.scene_view.stop()  # the scene's pick and place stops playing
        with self._lock:
            self._plan = plan
        self._set_readout_plan(plan)
        self._show_clip(plan, play=True)
        self._kick_followers()

    def _show_clip(self, plan: ArmPlan, play: bool) -> None:
        """Load a planned motion: its fingertip paths, the scrubber and the player (``play``: at once)."""
        if not plan.reachable or plan.trajectory is None:
            self.player.load(0.0, play=False)
            self.play_status.content = "_Unreachable: nothing to play._"
            return
        # planned fingertip paths, drawn once
        t, _, _, _ = plan.sample(30.0)
        tips = plan.fingertips_at(t)
        with self.client.atomic():
            for i in range(2):
                segs = np.stack([tips[:-1, i], tips[1:, i]], axis=1)
                self.client.scene.add_line_segments(
                    f"/arm/path/finger{i + 1}", segs, nd.FINGER_RGB[i], thickness=0.0025
                )
            self.path_root.visible = True
            self.time_slider.max = round(plan.duration, 2)
            self.time_slider.disabled = False
            self.play_button.disabled = False
            self.pause_button.disabled = False
        if play and not self._camera_on_arm:  # a follower's camera follows the presenter's
            self.set_camera()
        self.player.load(plan.duration, play=play)

    def hand_over(self) -> None:
        """The scene view plays a pick and place: this view's own clip stops and its gizmo hides."""
        self._drop_plan("a pick and place is playing")
        with self.client.atomic():
            self.handle.visible = False

    def show_scene_frame(self, q: FloatArray, obj: tuple[float, float, float, float]) -> None:
        """One frame of the scene view's pick and place (its player thread): the joints ``q``
        (6,) and the part at ``obj`` = (x, y of its bounding-box centre, z, turn in rad)."""
        urdf = self._urdf
        if urdf is None:
            return
        with self.client.atomic():
            urdf.update_cfg(q)
            self.object_node.position = (obj[0], obj[1], obj[2])
            self.object_node.wxyz = _yaw_wxyz(obj[3])

    # ------------------------------------------------------------------ presenter mode
    def _kick_followers(self) -> None:
        """The views following this one take its new plan, readout or pose (on their own workers)."""
        for f in self.followers():
            f.kick()

    def _follow(self, leader: ArmView) -> None:
        """Take the presenter's clip (worker thread): its plan, its simulated lift and its readout,
        shown at the presenter's time. The lift is the presenter's simulation, never run again."""
        with leader._lock:
            plan, lines = leader._plan, list(leader._log)
        text, lift = leader._plan_text, leader.physics.lift
        if plan is None:
            if self.plan is not None:
                self._drop_plan("the presenter cleared it")
        else:
            self.physics.adopt(lift if lift is not None and lift.plan is plan else None)
            if plan is not self.plan:
                with self._lock:
                    self._plan = plan
                self._show_clip(plan, play=False)
                if plan.trajectory is not None:
                    self.player.seek(leader.player.t)
        with self._lock:
            changed = (text, lines) != (self._plan_text, self._log)
            self._plan_text, self._log = text, lines
        if changed:
            self._render_readout()

    def follow_frame(self, plan: ArmPlan, t: float, playing: bool) -> None:
        """The presenter's view just showed time ``t`` of ``plan`` (its player thread; quick): this
        view shows the same instant on its own player thread (the newest wins), or takes the clip
        first on its worker."""
        if not self.enabled:
            return
        if self.plan is not plan:
            self.kick()
            return
        self._led_playing = playing
        self.player.seek(t)

    def _show_time(self, t: float) -> None:
        """One animation frame (player thread): joints, object pose, scrubber, camera view."""
        with self._lock:
            plan, urdf = self._plan, self._urdf
        if plan is None or urdf is None or plan.trajectory is None:
            return
        q = plan.joints_at([t])[0]
        obj = plan.object_at([t])[0]
        now = time.perf_counter()
        playing = self.player.playing or self._led_playing  # a follower's player shows the presenter's frames
        hide = t < plan.duration  # the gizmo would hide the gripper; back when the clip is over
        with self.client.atomic():
            if self.handle.visible == hide:
                self.handle.visible = not hide
            urdf.update_cfg(q)
            sim = self.physics.object_pose(plan, t)  # the simulated body's pose, when there is one
            self.object_node.position = (float(obj[0]), float(obj[1]), float(obj[2])) if sim is None else sim[0]
            self.object_node.wxyz = _yaw_wxyz(float(obj[3])) if sim is None else sim[1]
            if now - self._slider_at >= 1.0 / SLIDER_HZ or not playing:
                self._slider_at = now
                self.time_slider.value = round(t, 2)
        if self.camera_view.value and (now - self._camera_at >= 1.0 / CAMERA_HZ or not playing):
            self._camera_at = now
            self.camera_image.image = self.wrist_view(plan, t)
        if now - self._status_at >= 1.0 / STATUS_HZ or not playing:
            self._status_at = now
            phase = next((s.name for s in plan.trajectory.segments if t <= s.t1), "hold")
            fps = self.player.fps
            state = "playing" if playing else "paused" if t < plan.duration else "done"
            contact = " · fingers on the grasp points" if t >= plan.contact_time else ""
            rate = f", {fps:.0f} fps" if fps else ""
            self.play_status.content = f"t = {t:.2f} / {plan.duration:.2f} s — **{phase}** ({state}{rate}){contact}"
        for f in self.followers():  # followers show the same frame of the same clip
            try:
                f.follow_frame(plan, t, self.player.playing)
            except Exception:
                log.exception("arm frame for a follower")

    def wrist_view(self, plan: ArmPlan, t: float) -> NDArray[np.uint8]:
        """The wrist camera's image at time ``t`` of a planned motion (see :func:`wrist_image`)."""
        obj = plan.object_at([t])[0]
        return wrist_image(plan.joints_at([t])[0], obj, plan.contour, plan.origin, plan.tips_local, plan.grasp.points)

    def home_view(self) -> NDArray[np.uint8]:
        """The wrist camera's image with the arm parked (no motion planned): the current
        object at its pose, seen from the home configuration."""
        contour = self.ctx.session.contour
        pose = self.pose
        z = -(DEFAULT_GEOMETRY.finger_length - DEFAULT_GEOMETRY.tip_up)  # the fingertips, on the jaw line
        tips = np.array([[0.0, 0.0, z], [0.0, 0.0, z]])
        obj = np.array([pose.x, pose.y, 0.0, pose.theta])
        return wrist_image(DEFAULT_GEOMETRY.home(self.gripper), obj, contour, object_origin(contour), tips)

    def _sync_wrist(self) -> None:
        """With the wrist camera open and nothing to play, show the view from the parked arm
        (the player shows the planned motion's frames)."""
        plan = self.plan
        if not self.camera_view.value or (plan is not None and plan.trajectory is not None):
            return
        key = (id(self.ctx.session.contour), self.gripper, self.pose)
        if key == self._wrist_key:
            return
        self._wrist_key = key
        self.camera_image.image = self.home_view()


def wrist_image(
    q: FloatArray,
    obj: FloatArray,
    contour: Contour,
    origin: FloatArray,
    tips_local: FloatArray,
    grasp_points: FloatArray | None = None,
) -> NDArray[np.uint8]:
    """The wrist camera's image: the object's outline in white (the paper's tracked contour)
    on its top face, the fingertips and the grasp points, on the table.

    Parameters
    ----------
    q : (6,) joint configuration.
    obj : (4,) the object's pose: x, y, z (its underside) and yaw in the cell.
    contour, origin : the outline and its contour-frame point placed at (x, y).
    tips_local : (2, 3) the fingertip points in their finger frames.
    grasp_points : (2, 2) the grasp's contact points in the contour frame, if any.

    Returns
    -------
    (h, w, 3) RGB image, ``CAMERA_IMAGE`` = (w, h).
    """
    w, h = CAMERA_IMAGE
    img = np.empty((h, w, 3), np.uint8)
    img[:] = TABLE_RGB
    centre, rot = camera_pose(q)
    f = 0.5 * h / math.tan(0.5 * DEFAULT_GEOMETRY.camera_fov)

    def project(p: FloatArray) -> tuple[NDArray[np.int32], NDArray[np.bool_]]:
        c = (p - centre) @ rot
        z = c[:, 2]
        ok = z > 1e-3
        uv = np.stack([f * c[:, 0] / np.where(ok, z, 1) + w / 2, f * c[:, 1] / np.where(ok, z, 1) + h / 2], axis=1)
        return np.round(uv * 4).astype(np.int32), ok

    ring = np.asarray(contour.dense_points)[:: max(1, contour.dense_points.shape[0] // 240)] - origin
    cy, sy = math.cos(obj[3]), math.sin(obj[3])
    turn = np.array([[cy, sy], [-sy, cy]])
    xy = ring @ turn + obj[:2]
    top = np.c_[xy, np.full(len(xy), obj[2] + OBJECT_HEIGHT)]
    uv, ok = project(top)
    if ok.all():
        cv2.fillPoly(img, [uv.reshape(-1, 1, 2)], OBJECT_RGB, lineType=cv2.LINE_AA, shift=2)
        cv2.polylines(img, [uv.reshape(-1, 1, 2)], True, OUTLINE_RGB, 2, lineType=cv2.LINE_AA, shift=2)
    tips = finger_points(np.asarray(q)[None], tips_local)[0]
    puv, pok = project(tips)
    for i in range(2):
        if pok[i]:
            cv2.circle(img, (int(puv[i, 0]), int(puv[i, 1])), 4 * 4, nd.FINGER_RGB[i], -1, cv2.LINE_AA, shift=2)
    if grasp_points is not None:
        gp = (np.asarray(grasp_points) - origin) @ turn + obj[:2]  # on the moving object
        guv, gok = project(np.c_[gp, np.full(2, obj[2] + CONTACT_HEIGHT)])
        for i in range(2):
            if gok[i]:
                cv2.drawMarker(img, (int(guv[i, 0] / 4), int(guv[i, 1] / 4)), (255, 255, 0), cv2.MARKER_CROSS, 8, 1)
    return img
