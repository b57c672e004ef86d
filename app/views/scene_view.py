"""The arm's table as a scene (issue 29): the part the arm grasps among other objects.

The table holds the session's part (the arm view's object, at its :class:`ObjectPose`) and any
number of neighbours (samples, uploaded contours, the photo's other objects, or a whole scene
file), each a prism of its outline and height at its pose, movable with a transform gizmo (x, y
and the turn about z). A scene is the JSON of :mod:`graspcore.scene`; the app writes the part
as object 1 with its contour inline, and reads object 1 of an uploaded scene as the part.

Two pose conventions meet here: the arm view places the part's **bounding-box centre** at
(x, y) (:func:`app.arm.planner.object_origin`), a scene places the outline's **own origin**
(rotate by deg about it, then shift by (x, y)); :func:`scene_pose` and :func:`object_pose`
convert between them. Both are in the table frame, whose origin is the arm's base axis.

Reach in clutter (:func:`graspcore.scene.clutter_reach`): a seed whose fingers would hit a
neighbour on the way down or while closing is unreachable in the seed table with the reason,
and :func:`clutter_blocked` hatches the C-space cells where the same happens (the same finger
regions, built for every grid pair at once from the gripper's :class:`ReachMask`).

Threads: the gizmo and button callbacks only record what changed and kick a worker; the arm
view's worker recomputes the seed notes and the hatch (the scene is part of their keys), this
view's own worker draws the prisms and plans the pick and place (:mod:`app.arm.pick_place`,
with the carry simulated in MuJoCo), and a player thread plays the planned motion.
"""

from __future__ import annotations

import json
import logging
import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import viser
from numpy.typing import NDArray

from app.arm.pick_place import PickPlacePlan, PlanningError, plan_pick_place
from app.arm.planner import OBJECT_HEIGHT, ObjectPose, object_origin
from app.samples import SAMPLES_DIR
from app.views.prism import prism_mesh
from app.worker import CPU_SLOTS, LatestWorker
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.grasp import Grasp
from graspcore.gripper import GripperModel, ReachMask
from graspcore.scene import (
    FINGER_BELOW_CONTACT,
    TOUCH_TOL,
    Scene,
    SceneObject,
    clutter_reach,
    footprint_clearance,
    parse_scene,
    scene_json,
)

if TYPE_CHECKING:
    from app.context import ClientContext


class ArmLike(Protocol):
    """What the scene view uses of the arm view (:class:`app.views.arm_view.ArmView`)."""

    ctx: ClientContext
    client: viser.ClientHandle
    handle: viser.TransformControlsHandle

    @property
    def pose(self) -> ObjectPose: ...
    @property
    def gripper(self) -> GripperModel: ...
    def kick(self) -> None: ...
    def set_pose(self, pose: ObjectPose) -> None: ...
    def hand_over(self) -> None: ...
    def show_scene_frame(self, q: FloatArray, obj: tuple[float, float, float, float]) -> None: ...


log = logging.getLogger(__name__)

PART_NAME = "part"
NEIGHBOUR_RGB = (150, 165, 185)
PLACE_RGB = (40, 160, 90)
NEIGHBOUR_HEIGHT = 0.05  # default height of an added neighbour (m)
NEIGHBOUR_GAP = 0.04  # an added neighbour starts this far beside the part's footprint (m)
MAX_SCENE_BYTES = 2 * 1024 * 1024
PLAY_FPS = 30.0


# ---------------------------------------------------------------------- poses
def scene_pose(pose: ObjectPose, origin: FloatArray) -> tuple[float, float, float]:
    """The scene pose (x, y, deg) of a part that the arm view places by ``pose`` (its
    bounding-box centre ``origin``, in the outline's frame, at (pose.x, pose.y))."""
    t = np.array([pose.x, pose.y]) - pose.rotation() @ np.asarray(origin, dtype=np.float64)
    return float(t[0]), float(t[1]), math.degrees(pose.theta)


def object_pose(pose: tuple[float, float, float], origin: FloatArray) -> ObjectPose:
    """The inverse of :func:`scene_pose`."""
    p = ObjectPose(0.0, 0.0, math.radians(pose[2]))
    c = p.rotation() @ np.asarray(origin, dtype=np.float64) + np.array(pose[:2])
    return ObjectPose(float(c[0]), float(c[1]), p.theta)


def part_object(contour: Contour, pose: ObjectPose, height: float = OBJECT_HEIGHT) -> SceneObject:
    """The arm view's part as a scene object (its contour inline, so that a saved scene holds it)."""
    return SceneObject(contour, scene_pose(pose, object_origin(contour)), height, PART_NAME, None, contour.to_dict())


def arm_scene(contour: Contour, pose: ObjectPose, neighbours: tuple[SceneObject, ...]) -> Scene:
    """The table: the part (object 0) and its neighbours."""
    return Scene((part_object(contour, pose), *neighbours))


def neighbour(contour: Contour, name: str, centre: tuple[float, float], deg: float = 0.0,
              height: float = NEIGHBOUR_HEIGHT) -> SceneObject:  # fmt: skip
    """A neighbour with its bounding-box centre at ``centre`` (table frame), its contour inline."""
    if not 0 < height < 10:
        raise ContourError(f"a neighbour's height must be between 0 and 10 m, got {height:g}")
    p = scene_pose(ObjectPose(centre[0], centre[1], math.radians(deg)), object_origin(contour))
    return SceneObject(contour, p, float(height), name, None, contour.to_dict())


def beside(scene: Scene, contour: Contour) -> tuple[float, float]:
    """A free spot for a new object: right of (+y) everything already on the table."""
    hi = max(float(o.outline()[:, 1].max()) for o in scene.objects)
    part = scene.objects[0].outline()
    pts = np.asarray(contour.dense_points)
    half = 0.5 * float(pts[:, 1].max() - pts[:, 1].min())
    x = 0.5 * float(part[:, 0].min() + part[:, 0].max())
    return x, hi + NEIGHBOUR_GAP + half


# ---------------------------------------------------------------------- scene files
def read_scene(data: bytes, name: str = "scene.json") -> Scene:
    """A scene from an uploaded file: contours inline or the file name of a sample (never a path
    on the server); ContourError with one line on bad input."""
    if len(data) > MAX_SCENE_BYTES:
        raise ContourError(f"{name}: the scene file is too large ({len(data)} bytes; the limit is {MAX_SCENE_BYTES})")
    try:
        obj = json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise ContourError(f"{name}: a scene is a UTF-8 JSON file") from None
    except json.JSONDecodeError as exc:
        raise ContourError(f"{name}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    items = obj.get("objects") if isinstance(obj, dict) else None
    for k, item in enumerate(items if isinstance(items, list) else [], start=1):
        src = item.get("contour") if isinstance(item, dict) else None
        if isinstance(src, str) and (Path(src).name != src or not (SAMPLES_DIR / src).is_file()):
            raise ContourError(
                f"scene object {k}: an uploaded scene's contours are inline or a sample's file name, not {src!r}"
            )
    return parse_scene(obj, SAMPLES_DIR)


def scene_bytes(scene: Scene) -> bytes:
    """The scene file (:func:`graspcore.scene.scene_json`) as UTF-8 bytes."""
    return json.dumps(scene_json(scene), indent=1).encode("utf-8")


def is_scene_file(data: bytes) -> bool:
    """Whether an upload is a scene (a JSON object with "objects") rather than one contour."""
    try:
        obj = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return False
    return isinstance(obj, dict) and "objects" in obj


# ---------------------------------------------------------------------- reach in clutter
@dataclass(frozen=True)
class SeedClutter:
    """A seed blocked by a neighbour: a few words for the table and the whole sentence."""

    label: str  # "finger 2 would hit the mug"
    reason: str  # "Finger 2 would hit the mug on its way down."


def seed_clutter(scene: Scene, grasp: Grasp, gripper: GripperModel) -> SeedClutter | None:
    """Whether the part's (object 0's) grasp is blocked by a neighbour; None if it is free."""
    if len(scene) < 2:
        return None
    r = clutter_reach(scene, 0, grasp, gripper)
    if not r.blocked:
        return None
    label = f"finger {r.finger} would hit the {scene.objects[r.obstacle].name}"
    return SeedClutter(label, r.reason[0].upper() + r.reason[1:] + ".")


def clutter_blocked(
    scene: Scene, mask: ReachMask, gripper: GripperModel, where: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """Which grid pairs (n, n) of the part (object 0) a neighbour blocks, tested where ``where``.

    The finger regions are those of :func:`graspcore.scene.clutter_reach`, from the mask's jaw
    centre, width and axis (the placement's): thin fingers' axes at the centre ∓ (w/2 + ρ) e,
    plates' faces at the centre ∓ (w/2) e, opened by half the clearance each; the approach is
    the open position and the sweep runs from it to contact.
    """
    import shapely

    n = mask.n
    out = np.zeros((n, n), dtype=bool)
    part = scene.objects[0]
    bottom = max(0.0, 0.5 * part.height - FINGER_BELOW_CONTACT)
    others = [o for o in scene.objects[1:] if o.height > bottom]
    ok = where & np.isfinite(mask.width) & np.isfinite(mask.axis_angle)
    if not others or not ok.any():
        return out
    idx = np.flatnonzero(ok.ravel())
    centre = part.to_table(mask.centre.reshape(-1, 2)[idx])
    a = mask.axis_angle.ravel()[idx] + math.radians(part.pose[2])
    e = np.stack([np.cos(a), np.sin(a)], axis=1)
    perp = np.stack([-e[:, 1], e[:, 0]], axis=1)
    half_w = 0.5 * mask.width.ravel()[idx][:, None]
    back = 0.5 * gripper.clearance
    regions: list[NDArray[np.object_]] = []
    for sign in (-1.0, 1.0):
        if gripper.thin:
            c = centre + sign * (half_w + gripper.radius) * e
            o = c + sign * back * e
            regions.append(np.asarray(shapely.points(o), dtype=object))
            regions.append(np.asarray(shapely.linestrings(np.stack([o, c], axis=1)), dtype=object))
        else:
            face = centre + sign * half_w * e
            o = face + sign * back * e
            h = 0.5 * gripper.plate_width * perp
            t = sign * gripper.plate_thickness * e
            open_slab = np.stack([o - h, o + h, o + h + t, o - h + t], axis=1)
            both = np.concatenate([open_slab, np.stack([face - h, face + h, face + h + t, face - h + t], axis=1)], 1)
            regions.append(np.asarray(shapely.polygons(open_slab), dtype=object))
            regions.append(np.asarray(shapely.convex_hull(shapely.multipoints(both)), dtype=object))
    pad = gripper.radius if gripper.thin else 0.0
    # broad phase: every region lies within `reach` of the jaw centre
    finger = gripper.radius if gripper.thin else math.hypot(0.5 * gripper.plate_width, gripper.plate_thickness)
    reach = half_w[:, 0] + back + 2.0 * finger + pad
    hit = np.zeros(idx.size, dtype=bool)
    for other in others:
        pts = other.outline()
        mid = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        radius = float(np.max(np.hypot(pts[:, 0] - mid[0], pts[:, 1] - mid[1])))
        near = np.flatnonzero(~hit & (np.hypot(centre[:, 0] - mid[0], centre[:, 1] - mid[1]) <= reach + radius))
        if near.size == 0:
            continue
        fp = other.footprint()
        shapely.prepare(fp)
        for geoms in regions:
            hit[near] |= footprint_clearance(fp, geoms[near], pad) < -TOUCH_TOL
    out.ravel()[idx[hit]] = True
    return out


# ---------------------------------------------------------------------- pick and place
@dataclass(frozen=True)
class PlanOutcome:
    """What the "Plan pick and place" button got: a plan, or the one reason there is none."""

    plan: PickPlacePlan | None
    message: str  # markdown for the status line


def plan_in_scene(scene: Scene, grasp: Grasp, place: tuple[float, float, float], gripper: GripperModel, mu: float,
                  simulate: bool = True) -> PlanOutcome:  # fmt: skip
    """Plan the part's (object 0's) pick with ``grasp`` and its place at ``place`` (scene pose);
    with ``simulate`` the carry runs in MuJoCo and says whether the grasp held or slipped."""
    try:
        plan = plan_pick_place(scene, 0, grasp, place, gripper, mu=mu, simulate=simulate)
    except PlanningError as exc:
        return PlanOutcome(None, f"**No plan:** {exc}.")
    return PlanOutcome(plan, plan_message(plan))


def plan_message(plan: PickPlacePlan) -> str:
    """The planned motion's summary: its length, the planner's time and the carry's outcome."""
    sim = plan.simulation
    if sim is not None:
        slip = max(float(x) for x in sim.slip) * 1e3
        verdict = (
            f"the carry **kept the grasp** (MuJoCo: {sim.outcome}, slip {slip:.2f} mm)"
            if plan.held
            else f"the carry **slipped** (MuJoCo: {sim.outcome}, slip {slip:.1f} mm)"
        )
    else:
        verdict = "the grasp " + ("holds (S < μ; not simulated)" if plan.held else "slips (S ≥ μ; not simulated)")
    carried = sum(1 for s in plan.path.segments if s.name == "carry")
    moves = "1 straight move" if carried == 1 else f"{carried} straight moves"
    return (
        f"**Planned:** {plan.path.duration:.1f} s of motion, the carry in {moves}, "
        f"{plan.planning_seconds:.2f} s of planning; {verdict}."
    )


# ---------------------------------------------------------------------- the view
class SceneView:
    """The scene controls and nodes of one client's arm cell (see the module docstring).

    Parameters
    ----------
    arm : the arm view whose table this is (its context, client, object node and URDF).
    """

    def __init__(self, arm: ArmLike) -> None:
        self.arm = arm
        self.ctx = arm.ctx
        self.client = arm.client
        self._lock = threading.RLock()
        self._neighbours: tuple[SceneObject, ...] = ()
        self.version = 0  # bumped on every change of the neighbours (the arm view's keys)
        self._place: tuple[float, float, float] | None = None  # scene pose of the part at the place
        self._requests: list[str] = []
        self._drawn: dict[int, tuple[int, Any]] = {}  # slot -> (id of the object drawn, handles)
        self._slots: list[int] = []  # slot of each neighbour, in order
        self._next_slot = 0
        self._place_drawn: Any = None
        self.outcome: PlanOutcome | None = None
        self.playing = False
        self._play_stop = threading.Event()
        self._player: threading.Thread | None = None
        self.worker = LatestWorker(self._step, self._on_error, f"scene-{self.client.client_id}", idle_seconds=1e9,
                                   slots=CPU_SLOTS)  # fmt: skip

    # ------------------------------------------------------------------ state
    @property
    def neighbours(self) -> tuple[SceneObject, ...]:
        with self._lock:
            return self._neighbours

    def scene(self) -> Scene:
        """The table now: the session's part at the arm view's pose, and the neighbours."""
        return arm_scene(self.ctx.session.contour, self.arm.pose, self.neighbours)

    def set_neighbours(self, objs: tuple[SceneObject, ...]) -> None:
        with self._lock:
            self._neighbours = tuple(objs)
            self._slots = self._slots[: len(objs)] + [self._new_slot() for _ in range(len(objs) - len(self._slots))]
            self.version += 1
        self._changed()

    def add(self, obj: SceneObject) -> None:
        self.set_neighbours((*self.neighbours, obj))

    def move(self, k: int, pose: tuple[float, float, float]) -> None:
        """Neighbour ``k`` (from 0) to the scene pose ``pose``."""
        with self._lock:
            objs = list(self._neighbours)
            if not 0 <= k < len(objs):
                return
            o = objs[k]
            old = o.pose
            if abs(pose[0] - old[0]) < 1e-6 and abs(pose[1] - old[1]) < 1e-6 and abs(pose[2] - old[2]) < 1e-4:
                return  # the browser echoes poses in single precision
            objs[k] = SceneObject(o.contour, pose, o.height, o.name, o.source, o.inline)
            self._neighbours = tuple(objs)
            self.version += 1
        self._changed()

    def remove(self, k: int) -> None:
        with self._lock:
            if not 0 <= k < len(self._neighbours):
                return
            self._neighbours = self._neighbours[:k] + self._neighbours[k + 1 :]
            del self._slots[k]
            self.version += 1
        self._changed()

    def load(self, scene: Scene) -> None:
        """Object 1 becomes the part (the session's contour, unless it is the same shape, and the
        arm view's pose), the others its neighbours."""
        first = scene.objects[0]
        current = self.ctx.session.contour
        if json.dumps(first.contour.to_dict()) != json.dumps(current.to_dict()):
            self.ctx.session.load(first.contour, first.name)
            self.ctx.refresh()
        self.arm.set_pose(object_pose(first.pose, object_origin(first.contour)))
        self.set_neighbours(scene.objects[1:])

    def set_place(self, place: tuple[float, float, float] | None) -> None:
        with self._lock:
            self._place = place
        self.kick()

    @property
    def place(self) -> tuple[float, float, float]:
        """The place pose (scene pose of the part): as set, else the part's pose moved 15 cm in y."""
        with self._lock:
            if self._place is not None:
                return self._place
        x, y, deg = part_object(self.ctx.session.contour, self.arm.pose).pose
        return x, y - 0.15 if y > 0 else y + 0.15, deg

    def request(self, what: str) -> None:
        """Queue "plan" (plan and play the pick and place of the selected grasp)."""
        with self._lock:
            self._requests.append(what)
        self.kick()

    def _new_slot(self) -> int:
        self._next_slot += 1
        return self._next_slot

    def _changed(self) -> None:
        self.kick()
        self.arm.kick()  # the seed notes and the hatch, on the arm view's worker

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        self.worker.start()
        self.kick()

    def close(self) -> None:
        self._play_stop.set()
        self.worker.stop()

    def kick(self) -> None:
        self.worker.kick()

    def stop(self) -> None:
        """Stop playing the pick and place (the arm view plays its own clip)."""
        self._play_stop.set()
        self.playing = False
        self.replay.disabled = self.outcome is None or self.outcome.plan is None

    def wait_idle(self, timeout: float = 60.0) -> bool:
        return self.worker.wait_idle(timeout)

    def _on_error(self, exc: Exception) -> None:
        log.error("client %s: scene pass failed: %s", self.client.client_id, exc)
        self.ctx.notify("Scene", f"{type(exc).__name__}: {exc}", key="scene-error", every=2.0)

    # ------------------------------------------------------------------ worker
    def _step(self, refine: bool) -> bool:
        with self._lock:
            requests, self._requests = self._requests, []
        self._sync_nodes()
        for what in requests:
            if what == "plan":
                self._do_plan()
            elif what == "photo":
                self._do_photo()
        return False

    def _sync_nodes(self) -> None:
        """Draw, move or remove the neighbours' prisms and gizmos and the place marker."""
        with self._lock:
            objs, slots = self._neighbours, list(self._slots)
        sc = self.client.scene
        keep = set(slots)
        with self.client.atomic():
            for slot in [s for s in self._drawn if s not in keep]:
                for h in self._drawn.pop(slot)[1]:
                    h.remove()
            for k, (slot, o) in enumerate(zip(slots, objs, strict=True)):
                drawn = self._drawn.get(slot)
                if drawn is None or drawn[0] != id(o.contour):
                    if drawn is not None:
                        for h in drawn[1]:
                            h.remove()
                    drawn = (id(o.contour), self._draw(slot, k, o))
                    self._drawn[slot] = drawn
                node, label, handle = drawn[1]
                node.position = (o.pose[0], o.pose[1], 0.0)
                node.wxyz = _rot_z(math.radians(o.pose[2]))
                c = object_pose(o.pose, object_origin(o.contour))
                label.position = (c.x, c.y, o.height + 0.012)
                if not self.playing:
                    handle.position = (c.x, c.y, o.height + 0.004)
                    handle.wxyz = _rot_z(c.theta)
            self._sync_place(sc)
        note = (
            "_Only the part is on the table._"
            if not objs
            else f"_The part and {len(objs)} neighbour{'s' if len(objs) > 1 else ''}: "
            + ", ".join(f"{o.name} ({o.height * 1e3:.0f} mm)" for o in objs[:8])
            + (" …" if len(objs) > 8 else "")
            + "; move them with their gizmos._"
        )
        if self.note.content != note:
            self.note.content = note

    def _draw(self, slot: int, k: int, o: SceneObject) -> tuple[Any, Any, Any]:
        from app.views import _nodes as nd

        sc = self.client.scene
        root = f"/arm/scene/n{slot}"
        node = sc.add_frame(root, show_axes=False)
        v, f = prism_mesh(o.contour, np.zeros(2), o.height)
        sc.add_mesh_simple(f"{root}/body", v.astype(np.float32), f, color=NEIGHBOUR_RGB, flat_shading=True,
                           side="double", cast_shadow=True, receive_shadow=True)  # fmt: skip
        sc.add_line_segments(f"{root}/outline", nd.segments3(np.asarray(o.contour.dense_points), o.height + 0.0006,
                             closed=True), (255, 255, 255), thickness=0.002)  # fmt: skip
        label = sc.add_label(f"/arm/scene/l{slot}", o.name, position=(0.0, 0.0, o.height + 0.012),
                             font_size_mode="scene", font_scene_height=0.018)  # fmt: skip
        handle = sc.add_transform_controls(
            f"/arm/scene/h{slot}", scale=0.08, active_axes=(True, True, False), depth_test=False, opacity=0.7,
        )  # fmt: skip
        handle.on_update(self.ctx.guard_async(self._gizmo_callback(slot)))
        return node, label, handle

    def _gizmo_callback(self, slot: int) -> Any:
        async def cb(event: viser.TransformControlsEvent) -> None:
            if event.client is None:
                return
            with self._lock:
                if slot not in self._slots:
                    return
                k = self._slots.index(slot)
                o = self._neighbours[k]
            x, y, _ = (float(v) for v in event.target.position)
            w, _, _, z = (float(v) for v in event.target.wxyz)
            self.move(k, scene_pose(ObjectPose(x, y, 2.0 * math.atan2(z, w)), object_origin(o.contour)))

        return cb

    def _sync_place(self, sc: Any) -> None:
        """The place target: the part's outline at the place pose, with its own gizmo."""
        from app.views import _nodes as nd

        contour = self.ctx.session.contour
        place = self.place
        c = object_pose(place, object_origin(contour))
        if self._place_drawn is None or self._place_drawn[0] != id(contour):
            if self._place_drawn is not None:
                for h in self._place_drawn[1:]:
                    h.remove()
            node = sc.add_frame("/arm/scene/place", show_axes=False)
            sc.add_line_segments("/arm/scene/place/outline", nd.segments3(np.asarray(contour.dense_points), 0.0015,
                                 closed=True), PLACE_RGB, thickness=0.004)  # fmt: skip
            handle = sc.add_transform_controls(
                "/arm/scene/place_handle", scale=0.07, active_axes=(True, True, False), depth_test=False, opacity=0.6,
            )  # fmt: skip
            handle.on_update(self.ctx.guard_async(self._on_place_gizmo))
            self._place_drawn = (id(contour), node, handle)
        _, node, handle = self._place_drawn
        node.position = (place[0], place[1], 0.0)
        node.wxyz = _rot_z(math.radians(place[2]))
        if not self.playing:
            handle.position = (c.x, c.y, 0.004)
            handle.wxyz = _rot_z(c.theta)
        for h, v in ((self.place_x, c.x), (self.place_y, c.y), (self.place_deg, math.degrees(c.theta))):
            if abs(float(h.value) - v) > 1e-6:
                h.value = round(v, 4)

    async def _on_place_gizmo(self, event: viser.TransformControlsEvent) -> None:
        if event.client is None:
            return
        x, y, _ = (float(v) for v in event.target.position)
        w, _, _, z = (float(v) for v in event.target.wxyz)
        self.set_place(scene_pose(ObjectPose(x, y, 2.0 * math.atan2(z, w)), object_origin(self.ctx.session.contour)))

    # ------------------------------------------------------------------ planning and playing
    def selected_grasp(self) -> Grasp | None:
        """The selected grasp on the part, as the arm view plans it."""
        from graspcore.grasp import evaluate_grasp

        snap = self.ctx.session.snapshot()
        sel = snap.selection
        return None if sel is None else evaluate_grasp(snap.contour, sel.u[0], sel.u[1])

    def _do_plan(self) -> None:
        grasp = self.selected_grasp()
        if grasp is None:
            self._status("_Select a grasp first (a seed, the heat map or two contour points)._")
            return
        self._status("_Planning the pick and place (OMPL, then the carry in MuJoCo)…_")
        snap = self.ctx.session.snapshot()
        outcome = plan_in_scene(self.scene(), grasp, self.place, self.arm.gripper, float(snap.mu))
        self.outcome = outcome
        self._status(outcome.message)
        if outcome.plan is None:
            self.ctx.notify("No pick-and-place plan", outcome.message.replace("**", ""), color="yellow",
                            key="scene-plan")  # fmt: skip
            return
        self.play(outcome.plan)

    def _do_photo(self) -> None:
        """Add the photo's other objects, where the photo shows them beside the part (they share
        its frame, so the part's pose places them too)."""
        from graspcore.capture import capture

        cap = getattr(self.ctx, "capture", None)
        snap = self.ctx.session.snapshot()
        if cap is None or cap.image is None or cap.doc_name is None or snap.name != cap.doc_name:
            self.ctx.notify("No photo", "The part is not an object of a photo: capture one first.", color="yellow",
                            key="scene-photo")  # fmt: skip
            return
        numbers = [o.number for o in cap.objects if o.number != cap.number]
        if not numbers:
            self.ctx.notify("No other objects", "The photo shows only the part.", color="yellow", key="scene-photo")
            return
        pose = part_object(snap.contour, self.arm.pose).pose
        height = float(self.height.value) * 1e-3
        added = []
        for k in numbers:
            try:
                got = capture(cap.image, method=cap._method(), scale=1.0, number=k,
                              dictionary=str(cap.panel.marker_dict.value))  # fmt: skip
            except ContourError as exc:
                log.info("photo object %d: %s", k, exc)
                continue
            c = got.contour_px.transformed(scale=cap.doc_scale)
            added.append(SceneObject(c, pose, height, f"object {k}", None, c.to_dict()))
        self.set_neighbours((*self.neighbours, *added))
        self._status(f"_Added {len(added)} of the photo's {len(numbers)} other objects._")

    def play(self, plan: PickPlacePlan) -> None:
        """Play the planned motion in the arm view on a player thread (joints, fingers, the part)."""
        self._play_stop.set()
        if self._player is not None:
            self._player.join(1.0)
        self._play_stop = threading.Event()
        self.arm.hand_over()  # the arm view's own clip stops, its gizmo hides
        self.playing = True
        self.replay.disabled = True
        stop = self._play_stop
        self._player = threading.Thread(target=self._play, args=(plan, stop), daemon=True,
                                        name=f"scene-player-{self.client.client_id}")  # fmt: skip
        self._player.start()

    def _play(self, plan: PickPlacePlan, stop: threading.Event) -> None:
        import time

        t = plan.path.sample_times(PLAY_FPS)
        q, _, _ = plan.path.at(t)
        poses = plan.object_poses(t, q)
        origin = object_origin(plan.scene.objects[plan.index].contour)
        start = time.perf_counter()
        try:
            for k in range(t.size):
                if stop.is_set():
                    return
                delay = t[k] - (time.perf_counter() - start)
                if delay > 0 and stop.wait(delay):
                    return
                self.arm.show_scene_frame(q[k], _bbox_pose(poses[k], origin))
                if k % 8 == 0 or k == t.size - 1:
                    phase = next((n for n, a, b in plan.path.phases() if a <= t[k] <= b), "")
                    self.play_status.content = f"t = {t[k]:.2f} / {plan.path.duration:.2f} s — **{phase}**"
        finally:
            if not stop.is_set():
                self.playing = False
                self.replay.disabled = False
                self.arm.handle.visible = True
        if not stop.is_set() and t.size:
            # the part stays where the carry left it: the table's pose is the plan's last one
            x, y, _, th = _bbox_pose(poses[-1], origin)
            self.arm.set_pose(ObjectPose(x, y, th))

    def _status(self, text: str) -> None:
        if self.status.content != text:
            self.status.content = text

    # ------------------------------------------------------------------ gui
    def build_gui(self, gui: viser.GuiApi) -> None:
        """The "Scene on the arm's table" controls (inside the arm view's folder)."""
        names = list(self.ctx.samples)
        with gui.add_folder("Scene on the arm's table", expand_by_default=False):
            self.note = gui.add_markdown("_Only the part is on the table._")
            self.sample = gui.add_dropdown("Neighbour", tuple(names) or ("(no samples)",))
            self.height = gui.add_number("Its height (mm)", NEIGHBOUR_HEIGHT * 1e3, min=1.0, max=500.0, step=1.0)
            self.add_button = gui.add_button("Add to the table")
            self.photo_button = gui.add_button("Add the photo's other objects")
            self.upload = gui.add_upload_button("Upload a scene or an object (JSON)", mime_type="*/*")
            self.remove_button = gui.add_button("Remove the last neighbour")
            self.download = gui.add_button("Download the scene")
            self.place_x = gui.add_number("Place x (m)", 0.55, min=-1.0, max=1.0, step=0.005)
            self.place_y = gui.add_number("Place y (m)", 0.0, min=-1.0, max=1.0, step=0.005)
            self.place_deg = gui.add_number("Place turn (deg)", 0.0, min=-180.0, max=180.0, step=1.0)
            self.plan_button = gui.add_button("Plan pick and place", icon=viser.Icon.ROUTE)
            self.replay = gui.add_button("Replay", disabled=True)
            self.status = gui.add_markdown("")
            self.play_status = gui.add_markdown("")
        limit = getattr(self.ctx, "upload_limit", None)
        if limit is not None:
            limit.set_limit(self.upload, MAX_SCENE_BYTES)
        a = self.ctx.guard_async
        self.add_button.on_click(a(self._on_add))
        self.photo_button.on_click(a(self._on_photo))
        self.upload.on_upload(a(self._on_upload))
        self.remove_button.on_click(a(self._on_remove))
        self.download.on_click(a(self._on_download))
        for h in (self.place_x, self.place_y, self.place_deg):
            h.on_update(a(self._on_place_input))
        self.plan_button.on_click(a(self._on_plan))
        self.replay.on_click(a(self._on_replay))

    async def _on_add(self, event: viser.GuiEvent) -> None:
        sample = self.ctx.samples.get(str(self.sample.value))
        if sample is None:
            return
        scene = self.scene()
        self.add(neighbour(sample.contour, sample.name, beside(scene, sample.contour),
                           height=float(self.height.value) * 1e-3))  # fmt: skip

    async def _on_photo(self, event: viser.GuiEvent) -> None:
        with self._lock:
            self._requests.append("photo")
        self.kick()

    async def _on_remove(self, event: viser.GuiEvent) -> None:
        self.remove(len(self.neighbours) - 1)

    async def _on_upload(self, event: viser.GuiEvent) -> None:
        f = self.upload.value
        data, name = bytes(f.content), str(f.name)
        try:
            if is_scene_file(data):
                self.load(read_scene(data, name))
            else:
                from graspcore.formats import parse_contour

                contour = parse_contour(data, name)
                stem = Path(name).stem or "upload"
                self.add(
                    neighbour(contour, stem, beside(self.scene(), contour), height=float(self.height.value) * 1e-3)
                )
        except ContourError as exc:
            self.ctx.notify(f"Could not read {Path(name).name}", str(exc), key="scene-upload")

    async def _on_download(self, event: viser.GuiEvent) -> None:
        self.client.send_file_download("scene.json", scene_bytes(self.scene()), save_immediately=True)

    async def _on_place_input(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        p = ObjectPose(float(self.place_x.value), float(self.place_y.value), math.radians(float(self.place_deg.value)))
        self.set_place(scene_pose(p, object_origin(self.ctx.session.contour)))

    async def _on_plan(self, event: viser.GuiEvent) -> None:
        self.request("plan")

    async def _on_replay(self, event: viser.GuiEvent) -> None:
        if self.outcome is not None and self.outcome.plan is not None:
            self.play(self.outcome.plan)


def _rot_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def _bbox_pose(pose: FloatArray, origin: FloatArray) -> tuple[float, float, float, float]:
    """A plan's object pose (x, y, z, qw, qx, qy, qz; the outline's origin) as the arm view's
    object node takes it: (x, y) of the bounding-box centre ``origin``, z, and the turn (rad)."""
    th = 2.0 * math.atan2(float(pose[6]), float(pose[3]))
    p = object_pose((float(pose[0]), float(pose[1]), math.degrees(th)), origin)
    return p.x, p.y, float(pose[2]), th


__all__ = [
    "PlanOutcome",
    "SceneView",
    "arm_scene",
    "clutter_blocked",
    "object_pose",
    "plan_in_scene",
    "read_scene",
    "scene_bytes",
    "scene_pose",
    "seed_clutter",
]
