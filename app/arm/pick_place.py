"""Pick, carry and place one object of a scene around the others.

The arm (:mod:`app.arm.scara`) takes object K of a :class:`graspcore.scene.Scene` with a grasp
and puts it down at a place pose. The motion, in phases:

``prepare`` (open the fingers, quill to the travel height) → ``transfer`` (planned) → ``descend``
→ ``close`` → ``lift`` → ``carry`` (planned) → ``lower`` → ``release`` → ``retreat``.

The two planned phases move the shoulder, elbow and wrist (q1, q2, q4) at a fixed quill height
and finger opening. They are planned with OMPL's RRTConnect in that joint space, shortcut by
OMPL's path simplifier, and checked against the other objects: the fingers, the palm and, while
carrying, the object itself are vertical prisms from their lowest point up, and each meets an
object only where their footprints overlap and the object reaches above that lowest point (so
the arm may pass over low objects, and goes around tall ones). The planner works with a
:data:`SAFETY` margin; the path is then verified densely (at most :data:`VERIFY_STEP` of motion
of any point between checks) with no margin. Every straight segment is timed by ruckig
(:mod:`app.arm.timing`): rest to rest, jerk-limited, on the checked segment.

The vertical phases are those of :func:`graspcore.scene.clutter_reach`: a grasp whose fingers
would hit a neighbour on the way down or while closing is refused with the reason, and so is a
place pose where the object would overlap another or the fingers could not open.

Whether the grasp holds while the object is carried is simulated in MuJoCo
(:func:`simulate_carry`): the squeeze, the lift and the planned carry, so that the carry's
accelerations either keep the grasp or make it slip. Held, the object follows the hand from the
lift to the release; slipped, it moves as MuJoCo moved it. Unsimulated, force closure at μ
(S < μ) decides, and an object that does not hold stays on the table.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.arm.planner import finger_local_points
from app.arm.scara import DEFAULT_GEOMETRY, JOINTS, ScaraGeometry, finger_points, flange_batch, inverse_kinematics
from app.arm.timing import TimedPath
from graspcore._types import FloatArray
from graspcore.errors import ContourError
from graspcore.grasp import Grasp
from graspcore.gripper import GripperModel, reachability
from graspcore.physics import PhysicsParams, build_model, run_trial
from graspcore.physics.model import ContactSettings
from graspcore.physics.trial import DEFAULT_FORCE, TrialPlan, TrialResult
from graspcore.scene import Scene, clutter_reach, footprint_clearance

APPROACH_CLEAR = 0.025  # fingertips this far above the grasped object's top before descending (m)
LIFT = 0.06  # the object's underside rises this far (m)
SAFETY = 0.008  # margin of the planner's checks (m)
PLAN_STEP = 0.008  # the planner checks a motion at most this far apart (m of any point)
VERIFY_STEP = 0.001  # the final path is verified at most this far apart (m of any point)
PALM_HALF_WIDTH = 0.015  # the palm's half-width across the jaw axis (m)
PLAN_TIME = 2.0  # seconds the planner may spend on one phase
SIMPLIFY_TIME = 0.1  # seconds the path simplifier may spend
SEED = 1  # OMPL's random seed: the same scene gives the same plan
SAMPLE_RATE = 60.0
# Contacts of the simulated carry: twice as stiff as the trials' at half their step. A soft
# contact that sticks still creeps by about (momentum change) / (its damping); a carry changes
# the object's momentum many times, and at the trials' settings that creep alone passed the
# 0.5 mm slip of "held" at twice the default speed, whatever S and μ were (measured: 0.42 and
# 0.51 mm at S = 0.2, μ = 0.3). Here it stays below 0.1 mm until friction gives.
CARRY_CONTACTS = ContactSettings(solref=(0.002, 1.0), timestep=0.0005)


class PlanningError(Exception):
    """No collision-free plan (the message says why); the command exits 1."""


@dataclass(frozen=True, eq=False)
class _Body:
    """One moving body at k configurations: its footprints are ``coords`` (points (k, 2), or
    rings (k, m, 2)) grown by ``pad``; each lies within ``radius`` of ``centre`` (k, 2)."""

    coords: FloatArray
    pad: float  # the footprint is the point or ring grown by this (m)
    bottom: FloatArray  # (k,) lowest point above the table (m)
    centre: FloatArray
    radius: float

    def geoms(self, rows: NDArray[np.intp]) -> NDArray[np.object_]:
        """The footprints of configurations ``rows`` as a shapely array."""
        import shapely

        c = self.coords[rows]
        return np.asarray(shapely.points(c) if c.ndim == 2 else shapely.polygons(c), dtype=object)


@dataclass(frozen=True, eq=False)
class _Carry:
    """The carried object relative to the gripper: its turn and position in the gripper frame."""

    theta: float
    offset: FloatArray  # (2,)
    z0: float  # flange height when the object rests on the table


class _World:
    """The obstacles and the moving bodies of the arm (see the module docstring)."""

    def __init__(self, scene: Scene, index: int, gripper: GripperModel, pl_tips: FloatArray, pl_axes: FloatArray,
                 geo: ScaraGeometry) -> None:  # fmt: skip
        import shapely

        self.scene, self.index, self.gripper, self.geo = scene, index, gripper, geo
        self.tips_local, self.axes_local = pl_tips, pl_axes
        self.footprints = [o.footprint() for o in scene.objects]
        for fp in self.footprints:
            shapely.prepare(fp)
        self.heights = np.array([o.height for o in scene.objects])
        self.outline = np.asarray(scene.objects[index].contour.dense_points)
        self.outline_radius = float(np.max(np.hypot(self.outline[:, 0], self.outline[:, 1])))
        # each footprint's bounding circle, for the broad phase of the tests
        self.centres = np.empty((len(scene), 2))
        self.radii = np.empty(len(scene))
        for j, o in enumerate(scene.objects):
            pts = o.outline()
            mid = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
            self.centres[j] = mid
            self.radii[j] = float(np.max(np.hypot(pts[:, 0] - mid[0], pts[:, 1] - mid[1])))
        self.checks = 0  # configurations tested

    # ------------------------------------------------------------------ bodies
    def bodies(self, q: FloatArray, carry: _Carry | None) -> list[_Body]:
        """The fingers, the palm and (when carrying) the object at configurations ``q`` (k, 6)."""
        geo, g = self.geo, self.gripper
        qq = np.atleast_2d(q)
        pos, yaw = flange_batch(qq, geo)
        e = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)  # (k, 2) jaw axis
        perp = np.stack([-e[:, 1], e[:, 0]], axis=1)
        centres = finger_points(qq, self.axes_local, geo)  # (k, 2, 3)
        out: list[_Body] = []
        for i, sign in enumerate((-1.0, 1.0)):
            c = centres[:, i, :]
            bottom = c[:, 2] - geo.tip_up
            if g.thin:
                out.append(_Body(c[:, :2], g.radius, bottom, c[:, :2], g.radius))
            else:
                f = c[:, :2]
                half = 0.5 * g.plate_width * perp
                t = sign * g.plate_thickness * e
                ring = np.stack([f - half, f + half, f + half + t, f - half + t], axis=1)
                radius = math.hypot(0.5 * g.plate_width, g.plate_thickness)
                out.append(_Body(ring, 0.0, bottom, f, radius))
        thick = 2.0 * g.radius if g.thin else g.plate_thickness
        reach = (np.maximum(qq[:, 4], qq[:, 5]) + thick)[:, None]
        lo, hi = pos[:, :2] - reach * e, pos[:, :2] + reach * e
        h = PALM_HALF_WIDTH * perp
        palm = np.stack([lo - h, hi - h, hi + h, lo + h], axis=1)
        palm_radius = math.hypot(float(reach.max()), PALM_HALF_WIDTH)
        out.append(_Body(palm, 0.0, pos[:, 2] - geo.wrist_drop, pos[:, :2], palm_radius))
        if carry is not None:
            origin, th, bottom = self.object_pose(qq, carry)
            c, s = np.cos(th), np.sin(th)
            x, y = self.outline[None, :, 0], self.outline[None, :, 1]
            ring = np.stack([c[:, None] * x - s[:, None] * y, s[:, None] * x + c[:, None] * y], axis=2)
            out.append(_Body(ring + origin[:, None, :], 0.0, bottom, origin, self.outline_radius))
        return out

    def object_pose(self, q: FloatArray, carry: _Carry) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The carried object's pose at configurations ``q`` (k, 6): translation (k, 2), turn
        (k,) (rad) and underside height (k,)."""
        pos, yaw = flange_batch(np.atleast_2d(q), self.geo)
        c, s = np.cos(yaw), np.sin(yaw)
        ox, oy = carry.offset
        origin = pos[:, :2] + np.stack([c * ox - s * oy, s * ox + c * oy], axis=1)
        return origin, yaw + carry.theta, pos[:, 2] - carry.z0

    # ------------------------------------------------------------------ tests
    def _near(self, body: _Body, j: int, reach: float) -> NDArray[np.bool_]:
        """Configurations where the body's bounding circle comes within ``reach`` of obstacle j's."""
        d = np.hypot(body.centre[:, 0] - self.centres[j, 0], body.centre[:, 1] - self.centres[j, 1])
        return d <= body.radius + self.radii[j] + reach

    def hits(self, q: FloatArray, carry: _Carry | None, obstacles: list[int], margin: float) -> FloatArray:
        """Per configuration of ``q`` (k, 6), the first obstacle (index) that a body meets
        within ``margin``, or -1; shape (k,)."""
        import shapely

        qq = np.atleast_2d(q)
        self.checks += qq.shape[0]
        out = np.full(qq.shape[0], -1)
        for body in self.bodies(qq, carry):
            for j in obstacles:
                rows = np.flatnonzero(
                    (self.heights[j] > body.bottom - margin) & self._near(body, j, margin) & (out < 0)
                )
                if rows.size == 0:
                    continue
                fp = self.footprints[j]
                reach = body.pad + margin
                geoms = body.geoms(rows)
                hit = shapely.dwithin(fp, geoms, reach) if reach > 0 else shapely.intersects(fp, geoms)
                out[rows[hit]] = j
        return out

    def clearance(self, q: FloatArray, carry: _Carry | None, obstacles: list[int]) -> FloatArray:
        """Per configuration (k,), the smallest distance (m) between a body and an obstacle's
        prism: horizontal where the obstacle reaches above the body's lowest point, else the
        3D distance over it; negative where they overlap."""
        qq = np.atleast_2d(q)
        best = np.full(qq.shape[0], np.inf)
        every = np.arange(qq.shape[0])
        for body in self.bodies(qq, carry):
            geoms = body.geoms(every)
            for j in obstacles:
                d = footprint_clearance(self.footprints[j], geoms, body.pad)
                gap = body.bottom - self.heights[j]
                c = np.where(gap >= 0, np.hypot(np.maximum(d, 0.0), np.maximum(gap, 0.0)), d)
                best = np.minimum(best, c)
        return best

    def motion_steps(self, q0: FloatArray, q1: FloatArray, step: float) -> int:
        """Checks needed so that no point of the arm's bodies moves more than ``step`` between two."""
        dq = np.abs(q1 - q0)
        geo = self.geo
        extent = float(np.max(np.linalg.norm(self.outline - self.outline.mean(axis=0), axis=1))) + 0.1
        move = (
            (geo.link1 + geo.link2 + extent) * dq[0]
            + (geo.link2 + extent) * dq[1]
            + dq[2]
            + extent * dq[3]
            + dq[4]
            + dq[5]
        )
        return max(1, math.ceil(move / step))

    def segment_hit(self, q0: FloatArray, q1: FloatArray, carry: _Carry | None, obstacles: list[int],
                    margin: float, step: float) -> int:  # fmt: skip
        """The first obstacle met along the straight move ``q0 → q1`` (checked densely), or -1."""
        n = self.motion_steps(q0, q1, step)
        f = np.arange(n + 1) / n
        hit = self.hits(q0[None, :] + f[:, None] * (q1 - q0)[None, :], carry, obstacles, margin)
        first = np.flatnonzero(hit >= 0)
        return int(hit[first[0]]) if first.size else -1


def _ompl_path(world: _World, q0: FloatArray, q1: FloatArray, carry: _Carry | None, obstacles: list[int],
               limits: tuple[FloatArray, FloatArray], seconds: float) -> list[FloatArray] | None:  # fmt: skip
    """A collision-free path q0 → q1 moving only q1, q2, q4 (RRTConnect, then simplified), or None."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(SEED)
    free = (0, 1, 3)
    lo, hi = limits
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i, j in enumerate(free):
        bounds.setLow(i, float(lo[j]))
        bounds.setHigh(i, float(hi[j]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    base = q0.copy()

    def full(state: Any) -> FloatArray:
        q = base.copy()
        q[0], q[1], q[3] = state[0], state[1], state[2]
        return q

    def valid(state: Any) -> bool:
        return bool(world.hits(full(state), carry, obstacles, SAFETY)[0] < 0)

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()

    class _Motion(ob.MotionValidator):  # a whole edge in one batched check
        def checkMotion(self, s1: Any, s2: Any, *_: Any) -> bool:  # noqa: N802 (OMPL's name)
            return world.segment_hit(full(s1), full(s2), carry, obstacles, SAFETY, PLAN_STEP) < 0

    motion = _Motion(si)
    si.setMotionValidator(motion)
    start: Any = space.allocState()  # a real-vector state, indexed by coordinate
    goal: Any = space.allocState()
    for i, j in enumerate(free):
        start[i] = float(q0[j])
        goal[i] = float(q1[j])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    ss.solve(seconds)
    if not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution(SIMPLIFY_TIME)
    path = ss.getSolutionPath()
    pts = [full(path.getState(i)) for i in range(path.getStateCount())]
    pts[0], pts[-1] = q0.copy(), q1.copy()
    return pts


@dataclass(frozen=True, eq=False)
class PickPlacePlan:
    """A planned pick and place (see the module docstring).

    Attributes
    ----------
    scene, index : the scene and the object moved (index from 0).
    grasp : the grasp on the object, in its outline's frame.
    place : (x, y, deg) the object's place pose (the scene's pose convention).
    held : the grasp holds the object while it is carried: the MuJoCo carry's outcome where it
        was simulated, else force closure (S < μ).
    path : the timed joint path.
    carry_from, carry_to : the times (s) between which the object is lifted (from the lift's
        start to the release's start).
    planning_seconds : the time the planner took (both planned phases).
    states_checked : configurations the planner tested.
    simulation : the MuJoCo trial of the grasp, its lift and its carry (None if not simulated).
    """

    scene: Scene
    index: int
    grasp: Grasp
    place: tuple[float, float, float]
    gripper: GripperModel
    mu: float
    held: bool
    path: TimedPath
    carry_from: float
    carry_to: float
    planning_seconds: float
    states_checked: int
    geometry: ScaraGeometry = DEFAULT_GEOMETRY
    lift: float = LIFT
    simulation: TrialResult | None = None
    _world: _World | None = None
    _carry: _Carry | None = None

    def object_poses(self, t: FloatArray, q: FloatArray) -> FloatArray:
        """The object's pose (k, 7) at times ``t`` (k,) with joints ``q`` (k, 6): x, y, z of its
        underside, and the unit quaternion (w, x, y, z) of its turn, in the table frame."""
        assert self._world is not None and self._carry is not None
        obj = self.scene.objects[self.index]
        xy = np.tile(np.array(obj.pose[:2]), (t.size, 1))
        th = np.full(t.size, math.radians(obj.pose[2]))
        z = np.zeros(t.size)
        if self.held:
            moving = (self.carry_from <= t) & (t <= self.carry_to)
            o, a, h = self._world.object_pose(q[moving], self._carry)
            xy[moving], th[moving], z[moving] = o, a, np.maximum(h, 0.0)
            after = t > self.carry_to
            xy[after], th[after] = self.place[:2], math.radians(self.place[2])
        elif self.simulation is not None:
            self._simulated_poses(t, q, xy, th, z)
        zero = np.zeros(t.size)
        return np.column_stack([xy, z, np.cos(th / 2), zero, zero, np.sin(th / 2)])

    def _simulated_poses(self, t: FloatArray, q: FloatArray, xy: FloatArray, th: FloatArray, z: FloatArray) -> None:
        """A grasp that did not hold: the object as MuJoCo moved it, from the lift on (the trial's
        lift and carry laid on the plan's: the carry's starts aligned), then where it ended up,
        lowered with the hand."""
        assert self.simulation is not None and self._world is not None and self._carry is not None
        sim = self.simulation
        obj = self.scene.objects[self.index]
        spans = {n: (a, b) for n, a, b in self.path.phases()}
        shift = spans["carry"][0] - sim.plan.shake_start  # plan time = trial time + shift
        ts = sim.t + shift
        c, s = math.cos(math.radians(obj.pose[2])), math.sin(math.radians(obj.pose[2]))
        px = c * sim.pose[:, 0] - s * sim.pose[:, 1] + obj.pose[0]
        py = s * sim.pose[:, 0] + c * sim.pose[:, 1] + obj.pose[1]
        yaw = math.radians(obj.pose[2]) + 2.0 * np.arctan2(sim.pose[:, 6], sim.pose[:, 3])
        rise = sim.pose[:, 2] - sim.pose[0, 2]
        on = t >= spans["lift"][0]
        tt = np.clip(t[on], ts[0], ts[-1])
        xy[on, 0], xy[on, 1] = np.interp(tt, ts, px), np.interp(tt, ts, py)
        th[on] = np.interp(tt, ts, np.unwrap(yaw))
        z[on] = np.maximum(np.interp(tt, ts, rise), 0.0)
        # after the carry the hand lowers: a slipped object still in the hand comes down with it
        late = t > ts[-1]
        if late.any():
            _, _, h = self._world.object_pose(q[late], self._carry)
            _, _, h_end = self._world.object_pose(self.path.at([spans["carry"][1]])[0], self._carry)
            z[late] = np.maximum(rise[-1] - (h_end[0] - h), 0.0)

    def clearances(self, t: FloatArray, q: FloatArray) -> FloatArray:
        """The clearance (m) to the nearest other object at each sample (k,) (see
        :meth:`_World.clearance`; the carried object counts while it is lifted)."""
        assert self._world is not None and self._carry is not None
        obstacles = self.scene.obstacles(self.index)
        out = self._world.clearance(q, None, obstacles)
        if self.held:
            carried = (self.carry_from < t) & (t < self.carry_to)
            if carried.any():
                out[carried] = self._world.clearance(q[carried], self._carry, obstacles)
        return out

    def to_json(self, rate: float = SAMPLE_RATE) -> dict[str, Any]:
        """The ``plan-pick-place`` JSON (see :mod:`app.arm.pick_place_cli`)."""
        assert self._world is not None
        t = self.path.sample_times(rate)
        q, _, _ = self.path.at(t)
        tips = finger_points(q, self._world.tips_local, self.geometry)
        g = self.grasp
        return {
            "t": t.tolist(),
            "joints": {name: q[:, j].tolist() for j, name in enumerate(JOINTS)},
            "fingertips": tips.tolist(),
            "object_pose": self.object_poses(t, q).tolist(),
            "clearance": self.clearances(t, q).tolist(),
            "held": self.held,
            "simulation": None if self.simulation is None else _simulation_json(self.simulation),
            "object": self.index + 1,
            "grasp": {"s": [float(x) for x in g.s], "S": float(g.friction) if math.isfinite(g.friction) else None},
            "mu": self.mu,
            "place": list(self.place),
            "phases": [{"name": n, "start": a, "end": b} for n, a, b in self.path.phases()],
            "planner": {
                "name": "RRTConnect (OMPL), simplified; timed by ruckig",
                "seconds": self.planning_seconds,
                "states_checked": self.states_checked,
                "safety_margin_m": SAFETY,
            },
            "frame": "table: origin on the arm's base axis, z up, metres",
            "rate_hz": rate,
        }


def _simulation_json(sim: TrialResult) -> dict[str, Any]:
    return {
        "engine": "MuJoCo: squeeze, lift, the planned carry, hold",
        "outcome": sim.outcome,
        "rise_mm": float(sim.rise * 1e3),
        "rotation_deg": float(math.degrees(sim.rotation)),
        "slip_mm": [float(x * 1e3) for x in sim.slip],
        "force_n": sim.force,
        "predicted_hold": sim.predicted_hold,
    }


def simulate_carry(
    plan: PickPlacePlan, force: float = DEFAULT_FORCE, params: PhysicsParams | None = None
) -> TrialResult:
    """Simulate the plan's grasp in MuJoCo: the squeeze, the lift and then the planned carry.

    The hand follows the carry phase of ``plan.path`` (its horizontal motion and turn about the
    quill axis, sampled at the physics time step, relative to where the carry starts), so the
    carry's accelerations either keep the grasp or make it slip. ``params`` defaults to
    :data:`CARRY_CONTACTS` (see there).
    """
    obj = plan.scene.objects[plan.index]
    params = params if params is not None else PhysicsParams(settings=CARRY_CONTACTS)
    gm = build_model(obj.contour, plan.gripper, params, carry=True)
    st = gm.grasp_setup(plan.grasp)
    spans = {n: (a, b) for n, a, b in plan.path.phases()}
    t0, t1 = spans["carry"]
    dt = float(gm.model.opt.timestep)
    n = max(1, math.ceil((t1 - t0) / dt))
    q, _, _ = plan.path.at(t0 + (t1 - t0) * np.arange(1, n + 1) / n)
    pos, yaw = flange_batch(q, plan.geometry)
    q0, _, _ = plan.path.at([t0])
    pos0, yaw0 = flange_batch(q0, plan.geometry)
    d = pos[:, :2] - pos0[0, :2]
    # the model's hand x axis (the squeeze direction) in the table frame
    a = math.radians(obj.pose[2]) + math.atan2(float(st.axis[1]), float(st.axis[0]))
    c, s = math.cos(a), math.sin(a)
    carry = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], yaw - yaw0[0]])
    return run_trial(gm, plan.grasp, plan.mu, force, TrialPlan(lift=plan.lift), carry=carry)


def _ik(geo: ScaraGeometry, xy: FloatArray, z: float, yaw: float, ref: FloatArray, what: str) -> FloatArray:
    ik = inverse_kinematics(float(xy[0]), float(xy[1]), z, yaw, geo, ref)
    if not ik.ok:
        raise PlanningError(f"the arm cannot reach {what}: {ik.reason}")
    return ik.q


def plan_pick_place(
    scene: Scene,
    index: int,
    grasp: Grasp,
    place: tuple[float, float, float],
    gripper: GripperModel,
    mu: float = 0.3,
    geo: ScaraGeometry = DEFAULT_GEOMETRY,
    speed: float = 1.0,
    lift: float = LIFT,
    start: ArrayLike | None = None,
    simulate: bool = True,
    force: float = DEFAULT_FORCE,
) -> PickPlacePlan:
    """Plan the pick of object ``index`` (from 0) with ``grasp`` and its place at ``place``;
    with ``simulate``, carry it in MuJoCo too (:func:`simulate_carry`, squeezing with ``force``
    newtons per finger) and take ``held`` from that.

    Raises
    ------
    PlanningError
        If the grasp is blocked (the reason names the finger and the object), the gripper or
        the arm cannot take it, the place is occupied, or no collision-free path exists.
    """
    if not 0 <= index < len(scene):
        raise ContourError(f"object {index + 1} is not in the scene ({len(scene)} objects)")
    obj = scene.objects[index]
    reach = reachability(obj.contour, grasp, gripper)
    if not reach.reachable or reach.placement is None:
        raise PlanningError(f"the gripper cannot take the grasp: {reach.reason}")
    pl = reach.placement
    free = clutter_reach(scene, index, grasp, gripper)
    if free.blocked:
        raise PlanningError(f"the grasp is blocked: {free.reason}")
    placed = scene.moved(index, place)
    occupied = [
        placed.objects[j].name
        for j in placed.obstacles(index)
        if placed.objects[index].footprint().intersection(placed.objects[j].footprint()).area > 0
    ]
    if occupied:
        raise PlanningError(f"the place pose overlaps the {', the '.join(occupied)}")
    at_place = clutter_reach(placed, index, grasp, gripper)
    if at_place.blocked:
        raise PlanningError(f"at the place pose {at_place.reason.replace('while closing', 'while opening')}")

    tips, axes = finger_local_points(pl, gripper, geo)
    world = _World(scene, index, gripper, tips, axes, geo)
    lo, hi = geo.limit_arrays(gripper)
    margin = np.array([1e-3, 1e-3, 1e-4, 1e-3, 0.0, 0.0])
    limits = (lo + margin, hi - margin)
    open_half = 0.5 * min(pl.width + gripper.clearance, gripper.max_opening)
    close_half = 0.5 * pl.width
    contact_z = 0.5 * obj.height
    flange_contact = contact_z + geo.tip_drop
    # the open fingers' lowest point APPROACH_CLEAR above the object's top
    flange_above = max(obj.height + APPROACH_CLEAR + geo.finger_length + geo.wrist_drop, flange_contact + 0.01)
    flange_lift = flange_contact + lift

    def pose_of(o_xy: FloatArray, o_deg: float) -> tuple[FloatArray, float]:
        c, s = math.cos(math.radians(o_deg)), math.sin(math.radians(o_deg))
        rot = np.array([[c, -s], [s, c]])
        return rot @ pl.centre + o_xy, math.radians(o_deg) + math.atan2(float(pl.axis[1]), float(pl.axis[0]))

    g_xy, g_yaw = pose_of(np.array(obj.pose[:2]), obj.pose[2])
    q_home = np.clip(geo.home(gripper) if start is None else np.asarray(start, dtype=np.float64), *limits)
    arm = _ik(geo, g_xy, flange_above, g_yaw, q_home, "above the grasp")
    q_above = np.r_[arm, open_half, open_half]
    q_down = q_above.copy()
    q_down[2] = geo.flange_z0 - flange_contact
    q_closed = q_down.copy()
    q_closed[4:] = close_half
    q_lift = q_closed.copy()
    q_lift[2] = geo.flange_z0 - flange_lift
    if not limits[0][2] <= q_lift[2]:
        raise PlanningError(f"the quill cannot lift the object by {lift * 1e3:.0f} mm from this grasp")
    # the object in the gripper's frame, fixed from the closing on
    e = np.array([math.cos(g_yaw), math.sin(g_yaw)])
    rot_g = np.array([[e[0], -e[1]], [e[1], e[0]]])
    carry = _Carry(math.radians(obj.pose[2]) - g_yaw, rot_g.T @ (np.array(obj.pose[:2]) - g_xy), flange_contact)

    p_xy, p_yaw = pose_of(np.array(place[:2]), place[2])
    everyone = list(range(len(scene)))
    others = scene.obstacles(index)
    t0 = time.perf_counter()
    q_travel = q_home.copy()
    q_travel[2] = q_above[2]
    q_travel[4:] = open_half
    if world.hits(q_home, None, everyone, 0.0)[0] >= 0:
        raise PlanningError("the arm's parked pose meets an object of the scene")
    j = world.segment_hit(q_home, q_travel, None, everyone, 0.0, VERIFY_STEP)
    if j >= 0:
        raise PlanningError(f"the gripper would hit the {scene.objects[j].name} when it comes down to travel height")
    transfer = _phase_path(world, q_travel, q_above, None, everyone, limits, "reach the grasp")
    candidates = []
    for ref in (q_lift, np.r_[q_lift[0], -q_lift[1], q_lift[2:]]):
        ik = inverse_kinematics(float(p_xy[0]), float(p_xy[1]), flange_lift, p_yaw, geo, ref)
        if ik.ok and not any(np.allclose(ik.q, c[:4]) for c in candidates):
            candidates.append(np.r_[ik.q, close_half, close_half])
    if not candidates:
        _ik(geo, p_xy, flange_lift, p_yaw, q_lift, "the place pose")
    carry_path: list[FloatArray] | None = None
    why = ""
    for q_goal in candidates:
        # the lowered pose must be in reach too
        ik_low = inverse_kinematics(float(p_xy[0]), float(p_xy[1]), flange_contact, p_yaw, geo, q_goal)
        if not ik_low.ok:
            why = f"the arm cannot lower the object at the place pose: {ik_low.reason}"
            continue
        try:
            carry_path = _phase_path(world, q_lift, q_goal, carry, others, limits, "carry the object to the place")
            break
        except PlanningError as exc:
            why = str(exc)
    if carry_path is None:
        raise PlanningError(why)
    q_place_high = carry_path[-1]
    q_low = q_place_high.copy()
    q_low[2] = geo.flange_z0 - flange_contact
    q_release = q_low.copy()
    q_release[4:] = open_half
    q_retreat = q_release.copy()
    q_retreat[2] = q_above[2]
    seconds = time.perf_counter() - t0
    moves: list[tuple[str, ArrayLike]] = [("prepare", q_travel)]
    moves += [("transfer", q) for q in transfer[1:]]
    moves += [("descend", q_down), ("close", q_closed), ("lift", q_lift)]
    moves += [("carry", q) for q in carry_path[1:]]
    moves += [("lower", q_low), ("release", q_release), ("retreat", q_retreat)]
    path = TimedPath.chain(q_home, moves, speed)
    spans = {n: (a, b) for n, a, b in path.phases()}
    plan = PickPlacePlan(
        scene=scene,
        index=index,
        grasp=grasp,
        place=(float(place[0]), float(place[1]), float(place[2])),
        gripper=gripper,
        mu=float(mu),
        held=bool(grasp.feasible and grasp.friction < mu),
        path=path,
        carry_from=spans["lift"][0],
        carry_to=spans["release"][0],
        planning_seconds=seconds,
        states_checked=world.checks,
        geometry=geo,
        lift=lift,
        _world=world,
        _carry=carry,
    )
    if not simulate:
        return plan
    sim = simulate_carry(plan, force)
    return replace(plan, held=sim.held, simulation=sim)


def _phase_path(world: _World, q0: FloatArray, q1: FloatArray, carry: _Carry | None, obstacles: list[int],
                limits: tuple[FloatArray, FloatArray], what: str) -> list[FloatArray]:  # fmt: skip
    """The straight move if it is free, else a planned one; verified densely with no margin."""
    names = world.scene.objects
    for q, end in ((q0, "start"), (q1, "goal")):
        j = int(world.hits(q, carry, obstacles, 0.0)[0])
        if j >= 0:
            raise PlanningError(f"cannot {what}: at its {end} the arm meets the {names[j].name}")
    if world.segment_hit(q0, q1, carry, obstacles, SAFETY, PLAN_STEP) < 0:
        pts: list[FloatArray] | None = [q0, q1]
    else:
        pts = _ompl_path(world, q0, q1, carry, obstacles, limits, PLAN_TIME)
    if pts is None:
        raise PlanningError(f"no collision-free path found to {what} (RRTConnect, {PLAN_TIME:g} s)")
    for a, b in itertools.pairwise(pts):
        j = world.segment_hit(a, b, carry, obstacles, 0.0, VERIFY_STEP)
        if j >= 0:
            raise PlanningError(f"the path to {what} grazes the {names[j].name} (planner margin too small)")
    return pts
