"""Plan the arm's reach for one grasp: transfer, descend, close, lift, hold.

The object is a prism of height :data:`OBJECT_HEIGHT` standing on the table with its outline
the contour, placed by an :class:`ObjectPose` (the contour's bounding-box centre at (x, y) in
the cell, turned by θ). For a grasp the planner

1. places the closed fingers on the contour (:func:`graspcore.gripper.placement`), the jaw axis
   through the two fingers (along the chord for type 1 and 2s grasps);
2. solves the closed-form IK for the palm centre at the contact height and the jaw yaw;
3. chains minimum-jerk moves: home → above the grasp (fingers opening to the jaw width plus
   the clearance) → straight down (quill only) → close until both fingers touch the grasp
   points (fingers only) → lift (quill only) → hold.

The object follows the lift when the grasp is in force closure at μ (S < μ); otherwise it
slips out (a kinematic illustration) and :attr:`ArmPlan.slip` says why. Fingertip points are
the points fixed to each finger that touch the contour at closing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from app.arm.scara import DEFAULT_GEOMETRY, JOINTS, ScaraGeometry, finger_points, inverse_kinematics, reachable_xy
from app.arm.trajectory import Trajectory, min_jerk
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp
from graspcore.gripper import (
    GripperModel,
    JawPlacement,
    Reach,
    ReachMask,
    curve_distance,
    inside_body,
    reachability,
)

OBJECT_HEIGHT = 0.02  # the prism's height (m)
CONTACT_HEIGHT = 0.5 * OBJECT_HEIGHT  # fingertips touch at mid-height
APPROACH_HEIGHT = 0.05  # fingertips above the contact height before descending
LIFT_HEIGHT = 0.06
DURATIONS = {"descend": 1.0, "close": 0.8, "lift": 1.2, "hold": 0.7}
SAMPLE_RATE = 60.0  # Hz of the JSON samples
CHECK_RATE = 240.0  # Hz of the planner's own path checks
DEFAULT_POSE_XY = (0.55, 0.0)


@dataclass(frozen=True)
class ObjectPose:
    """Where the object lies in the cell: its outline's bounding-box centre at (x, y) (m), turned
    by ``theta`` (rad) about the vertical."""

    x: float = DEFAULT_POSE_XY[0]
    y: float = DEFAULT_POSE_XY[1]
    theta: float = 0.0

    def rotation(self) -> FloatArray:
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([[c, -s], [s, c]])


def object_origin(contour: Contour) -> FloatArray:
    """The contour-frame point that an :class:`ObjectPose` places: its bounding-box centre."""
    pts = np.asarray(contour.dense_points)
    return 0.5 * (pts.min(axis=0) + pts.max(axis=0))


def to_cell(points: ArrayLike, pose: ObjectPose, origin: ArrayLike) -> FloatArray:
    """Contour-frame points (k, 2) to cell coordinates (k, 2)."""
    p = np.atleast_2d(np.asarray(points, dtype=np.float64)) - np.asarray(origin, dtype=np.float64)
    return p @ pose.rotation().T + np.array([pose.x, pose.y])


def to_contour(points: ArrayLike, pose: ObjectPose, origin: ArrayLike) -> FloatArray:
    """Cell points (k, 2) back to the contour frame (k, 2)."""
    p = np.atleast_2d(np.asarray(points, dtype=np.float64)) - np.array([pose.x, pose.y])
    return p @ pose.rotation() + np.asarray(origin, dtype=np.float64)


def slip_explanation(grasp: Grasp, mu: float) -> str:
    """Why the grasp is not in force closure at μ (empty if it is)."""
    if grasp.feasible and grasp.friction < mu:
        return ""
    if not grasp.feasible:
        return "The grasp is infeasible: a finger would pull on the body, so nothing holds it."
    cone = math.degrees(math.atan(mu))
    alpha = np.abs(np.degrees(grasp.alpha))
    bad = [i for i in range(2) if alpha[i] >= cone - 1e-12]
    fingers = " and ".join(f"finger {i + 1} ({alpha[i]:.1f}°)" for i in bad)
    verb = "slides" if len(bad) == 1 else "slide"
    return (
        f"Not in force closure: S = {grasp.friction:.3f} ≥ μ = {mu:.2f}. The squeeze along the chord leaves the "
        f"friction cone (±{cone:.1f}° at μ = {mu:.2f}) at {fingers}, which {verb} along the contour: the object "
        "slips out as the arm lifts."
    )


def _slip_motion(grasp: Grasp, mu: float, pose: ObjectPose) -> tuple[FloatArray, float]:
    """Kinematic slip: in-plane displacement (2,) in the cell and turn (rad) of the object."""
    r, nrm = grasp.points, grasp.normals
    d = (r[1] - r[0]) / max(grasp.length, 1e-300)
    push = [d, -d]
    mid = 0.5 * (r[0] + r[1])
    v = np.zeros(2)
    w = 0.0
    cone = math.atan(mu) if mu > 0 else 0.0
    for i in range(2):
        if abs(grasp.alpha[i]) < cone:
            continue
        f = push[i]
        tang = f - (f @ nrm[i]) * nrm[i]
        v += tang
        arm = r[i] - mid
        w += float(arm[0] * tang[1] - arm[1] * tang[0])
    scale = min(0.5 * grasp.length, 0.02)
    nv = float(np.hypot(v[0], v[1]))
    disp = v / nv * scale if nv > 1e-9 else np.zeros(2)
    turn = float(np.clip(w / max(grasp.length, 1e-9) * 2.0, -0.3, 0.3))
    return disp @ pose.rotation().T, turn


@dataclass(frozen=True, eq=False)
class PathChecks:
    """What the planner verified along the path (sampled at :data:`CHECK_RATE`).

    Attributes
    ----------
    tip_error : max distance (m) between each fingertip and its grasp point (at the contact
        height) at the closing instant.
    jaw_error : angle (rad) between the jaw axis (the gripper's x axis, from the joints) and the
        chord at the closing instant.
    limit_margin : smallest distance to a joint limit along the path, per joint (rad or m).
    min_clearance : smallest finger clearance from the body before contact (m; inf if the
        fingers never come down beside the object).
    contact_clearance : finger clearance at the closing instant (≈ 0: touching).
    """

    tip_error: float
    jaw_error: float
    limit_margin: dict[str, float]
    min_clearance: float
    contact_clearance: float


@dataclass(frozen=True, eq=False)
class ArmPlan:
    """A planned reach (see the module docstring).

    Attributes
    ----------
    contour : the object outline.
    grasp : the grasp, in the contour frame.
    reach : the gripper's verdict on it.
    reachable : the gripper and the arm can take it.
    reason : why not (empty if reachable).
    holds, slip : force closure at ``mu``, and why it slips if not.
    gripper, pose, origin, mu, geometry : the inputs.
    trajectory : the joint trajectory (None if unreachable).
    tips_local : (2, 3) each finger's contact point in its finger frame.
    axes_local : (2, 3) each finger's centre (thin: axis; plates: face centre) in its frame.
    contact_time : the closing instant (s).
    slip_shift, slip_turn : the slip illustration's in-plane displacement (cell) and turn.
    """

    contour: Contour
    grasp: Grasp
    reach: Reach
    reachable: bool
    reason: str
    holds: bool
    slip: str
    gripper: GripperModel
    pose: ObjectPose
    origin: FloatArray
    mu: float
    geometry: ScaraGeometry = DEFAULT_GEOMETRY
    trajectory: Trajectory | None = None
    tips_local: FloatArray = field(default_factory=lambda: np.zeros((2, 3)))
    axes_local: FloatArray = field(default_factory=lambda: np.zeros((2, 3)))
    contact_time: float = math.nan
    slip_shift: FloatArray = field(default_factory=lambda: np.zeros(2))
    slip_turn: float = 0.0

    @property
    def duration(self) -> float:
        return 0.0 if self.trajectory is None else self.trajectory.duration

    def joints_at(self, t: ArrayLike) -> FloatArray:
        """Joints (k, 6) at times ``t``."""
        if self.trajectory is None:
            tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
            return np.tile(self.geometry.home(self.gripper), (tt.size, 1))
        return self.trajectory.at(t)

    def fingertips_at(self, t: ArrayLike) -> FloatArray:
        """Fingertip contact points (k, 2, 3) in the cell."""
        return finger_points(self.joints_at(t), self.tips_local, self.geometry)

    def object_at(self, t: ArrayLike) -> FloatArray:
        """Object pose (k, 4): x, y, z (its underside) and yaw in the cell."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.tile([self.pose.x, self.pose.y, 0.0, self.pose.theta], (tt.size, 1))
        if self.trajectory is None:
            return out
        lift = self.trajectory.segment("lift")
        z_tip = self.fingertips_at(tt)[:, 0, 2]
        rise = np.where(tt > lift.t0, z_tip - CONTACT_HEIGHT, 0.0)
        if self.holds:
            out[:, 2] = np.maximum(rise, 0.0)
            return out
        f = np.clip((tt - lift.t0) / lift.duration, 0.0, 1.0)
        follow = f <= 0.25
        s_fall, _, _ = min_jerk((f - 0.25) / 0.45)
        z_at_release = float(self.fingertips_at([lift.t0 + 0.25 * lift.duration])[0, 0, 2] - CONTACT_HEIGHT)
        out[:, 2] = np.where(follow, np.maximum(rise, 0.0), z_at_release * (1.0 - s_fall))
        k = np.where(follow, 0.0, s_fall)
        # the object turns about the grasp midpoint and shifts along the slip
        mid = to_cell(0.5 * (self.grasp.points[0] + self.grasp.points[1]), self.pose, self.origin)[0]
        base = np.array([self.pose.x, self.pose.y])
        for i in range(tt.size):
            a = self.slip_turn * k[i]
            c, s = math.cos(a), math.sin(a)
            p = mid + np.array([[c, -s], [s, c]]) @ (base - mid) + self.slip_shift * k[i]
            out[i, 0:2] = p
            out[i, 3] = self.pose.theta + a
        return out

    # ------------------------------------------------------------------ checks and JSON
    def sample(self, rate: float = SAMPLE_RATE) -> tuple[FloatArray, FloatArray, int, dict[str, tuple[int, int]]]:
        """Sample times, joints (k, 6), the closing index and the phase index spans."""
        if self.trajectory is None:
            return np.zeros(0), np.zeros((0, 6)), -1, {}
        t, spans = self.trajectory.sample_times(rate)
        return t, self.trajectory.at(t), spans["close"][1], spans

    def checks(self, rate: float = CHECK_RATE) -> PathChecks:
        """Verify the plan: fingertips and jaw angle at closing, joint limits, clearance."""
        if self.trajectory is None:
            raise ValueError("an unreachable grasp has no path to check")
        _, q, k, _ = self.sample(rate)
        tips = finger_points(q, self.tips_local, self.geometry)
        pts_c = np.stack([to_contour(tips[:, i, :2], self.pose, self.origin) for i in range(2)], axis=1)
        want = self.grasp.points
        tip_err = float(max(math.hypot(*(pts_c[k, i] - want[i]), tips[k, i, 2] - CONTACT_HEIGHT) for i in range(2)))
        # the jaw axis is the gripper's x axis (yaw q1 + q2 + q4), turned into the contour frame
        yaw = float(q[k, 0] + q[k, 1] + q[k, 3]) - self.pose.theta
        chord = want[1] - want[0]
        jaw_err = abs(math.remainder(math.atan2(float(chord[1]), float(chord[0])) - yaw, 2 * math.pi))
        lo, hi = self.geometry.limit_arrays(self.gripper)
        margin = {name: float(np.min(np.minimum(q[:, j] - lo[j], hi[j] - q[:, j]))) for j, name in enumerate(JOINTS)}
        clear = self.clearance(q[: k + 1])
        before = clear[:k]
        return PathChecks(
            tip_error=tip_err,
            jaw_error=jaw_err,
            limit_margin=margin,
            min_clearance=float(np.min(before)) if before.size else math.inf,
            contact_clearance=float(clear[k]),
        )

    def clearance(self, q: FloatArray) -> FloatArray:
        """Smallest clearance (m) of either finger from the body, per configuration (k,);
        +inf where the fingers are above the object's top."""
        contour = self.contour
        axes = finger_points(q, self.axes_local, self.geometry)
        bottom = axes[:, :, 2] - self.geometry.tip_up
        low = bottom < OBJECT_HEIGHT
        out = np.full(q.shape[0], np.inf)
        rows = np.flatnonzero(low.any(axis=1))
        if rows.size == 0:
            return out
        g = self.gripper
        for i in range(2):
            sel = rows[low[rows, i]]
            if sel.size == 0:
                continue
            c = to_contour(axes[sel, i, :2], self.pose, self.origin)
            if g.thin:
                dist = curve_distance(contour, c, search=4.0 * g.radius)
                inside = inside_body(contour, c)
                val = np.where(inside, -np.inf, np.where(np.isfinite(dist), dist, 4.0 * g.radius) - g.radius)
            else:
                val = self._plate_clearance(contour, q[sel], c, i)
            out[sel] = np.minimum(out[sel], val)
        return out

    def _plate_clearance(self, contour: Contour, q: FloatArray, centre: FloatArray, i: int) -> FloatArray:
        """Plates: how far the body stays from plate ``i``'s slab (negative: inside it)."""
        yaw = q[:, 0] + q[:, 1] + q[:, 3] - self.pose.theta
        e = np.stack([np.cos(yaw), np.sin(yaw)], axis=1)  # jaw axis in the contour frame
        perp = np.stack([-e[:, 1], e[:, 0]], axis=1)
        out_dir = e * (-1.0 if i == 0 else 1.0)
        pts = np.asarray(contour.dense_points)
        rel = pts[None, :, :] - centre[:, None, :]
        depth = np.einsum("kmi,ki->km", rel, out_dir)  # > 0: beyond the face, into the plate
        side = np.abs(np.einsum("kmi,ki->km", rel, perp)) <= 0.5 * self.gripper.plate_width
        thick = depth <= self.gripper.plate_thickness
        pen = np.where(side & thick, depth, -np.inf).max(axis=1)
        return -pen

    def to_json(self, rate: float = SAMPLE_RATE) -> dict[str, Any]:
        """The ``plan-reach`` JSON: times, joints by name, fingertip points in the contour frame
        (metres, z above the table) and the closing index, plus the inputs and the verdicts."""
        g = self.grasp
        base: dict[str, Any] = {
            "reachable": self.reachable,
            "reason": self.reason,
            "holds": self.holds,
            "slip": self.slip,
            "grasp": {
                "s": [float(x) for x in g.s],
                "u": [float(x) for x in g.u],
                "points": g.points.tolist(),
                "S": float(g.friction) if math.isfinite(g.friction) else None,
                "chord": float(g.length),
                "contact_height": CONTACT_HEIGHT,
            },
            "mu": self.mu,
            "pose": {"x": self.pose.x, "y": self.pose.y, "theta": self.pose.theta, "origin": self.origin.tolist()},
            "gripper": {
                "finger": self.gripper.finger,
                "radius": self.gripper.radius,
                "plate_width": self.gripper.plate_width,
                "plate_thickness": self.gripper.plate_thickness,
                "max_opening": self.gripper.max_opening,
                "stroke": self.gripper.stroke,
                "clearance": self.gripper.clearance,
            },
            "object_height": OBJECT_HEIGHT,
            "limits": {k: list(v) for k, v in self.geometry.limits(self.gripper).items()},
            "rate_hz": rate,
        }
        if self.trajectory is None:
            return {"t": [], "joints": {j: [] for j in JOINTS}, "fingertips": [], "close_index": None, **base}
        t, q, k, spans = self.sample(rate)
        tips = finger_points(q, self.tips_local, self.geometry)
        out_tips = np.empty_like(tips)
        for i in range(2):
            out_tips[:, i, :2] = to_contour(tips[:, i, :2], self.pose, self.origin)
            out_tips[:, i, 2] = tips[:, i, 2]
        chk = self.checks()
        pl = self.reach.placement
        return {
            "t": t.tolist(),
            "joints": {name: q[:, j].tolist() for j, name in enumerate(JOINTS)},
            "fingertips": out_tips.tolist(),
            "close_index": int(k),
            **base,
            "phases": [{"name": n, "start": a, "end": b} for n, (a, b) in spans.items()],
            "jaw_tilt_deg": None if pl is None else math.degrees(pl.tilt),
            "checks": {
                "tip_error_m": chk.tip_error,
                "jaw_error_deg": math.degrees(chk.jaw_error),
                "limit_margin": chk.limit_margin,
                "min_clearance_before_contact_m": chk.min_clearance if math.isfinite(chk.min_clearance) else None,
                "contact_clearance_m": chk.contact_clearance,
            },
        }


def finger_local_points(
    pl: JawPlacement, gripper: GripperModel, geo: ScaraGeometry = DEFAULT_GEOMETRY
) -> tuple[FloatArray, FloatArray]:
    """Each finger's contact point and its centre (thin: axis; plates: face centre), (2, 3) each,
    in the finger frames (see :func:`app.arm.scara.finger_points`)."""
    z = -(geo.finger_length - geo.tip_up)
    tips = np.array([[pl.offsets[i, 0], pl.offsets[i, 1], z] for i in range(2)])
    if gripper.thin:
        axes = np.array([[-gripper.radius, 0.0, z], [gripper.radius, 0.0, z]])
    else:
        axes = np.array([[0.0, 0.0, z], [0.0, 0.0, z]])
    return tips, axes


def grasp_target(
    pl: JawPlacement, pose: ObjectPose, origin: FloatArray, geo: ScaraGeometry = DEFAULT_GEOMETRY
) -> tuple[FloatArray, float, float]:
    """Palm centre (2,) in the cell, jaw yaw ψ and flange height at the closing instant."""
    centre = to_cell(pl.centre, pose, origin)[0]
    yaw = pose.theta + math.atan2(float(pl.axis[1]), float(pl.axis[0]))
    return centre, yaw, CONTACT_HEIGHT + geo.tip_drop


def arm_reach(
    pl: JawPlacement | None, pose: ObjectPose, origin: FloatArray, geo: ScaraGeometry = DEFAULT_GEOMETRY
) -> tuple[bool, str]:
    """Whether the arm itself reaches the grasp (closed-form IK within the limits, at the
    contact and above it); the reason if not."""
    if pl is None:
        return False, "the grasp has no finger placement"
    centre, yaw, z = grasp_target(pl, pose, origin, geo)
    for height in (z, z + APPROACH_HEIGHT, z + LIFT_HEIGHT):
        ik = inverse_kinematics(float(centre[0]), float(centre[1]), height, yaw, geo)
        if not ik.ok:
            return False, f"The arm cannot reach the grasp: {ik.reason}."
    return True, ""


def arm_mask(
    mask: ReachMask, pose: ObjectPose, origin: FloatArray, geo: ScaraGeometry = DEFAULT_GEOMETRY
) -> NDArray[np.bool_]:
    """Which pairs of a gripper :class:`ReachMask` the arm reaches (palm centre within the
    shoulder and elbow limits; the wrist and the quill always reach), shape (n, n)."""
    n = mask.n
    c = mask.centre.reshape(-1, 2)
    ok = np.isfinite(c).all(axis=1)
    out = np.zeros(n * n, dtype=bool)
    if ok.any():
        cell = to_cell(c[ok], pose, origin)
        out[ok] = reachable_xy(cell[:, 0], cell[:, 1], geo)
    return out.reshape(n, n)


def _transfer_time(q0: FloatArray, q1: FloatArray) -> float:
    dq = np.abs(q1 - q0)
    effort = max(dq[0], dq[1], dq[3] / 2.0, 10.0 * dq[2], 20.0 * max(dq[4], dq[5]))
    return float(np.clip(0.9 + 0.6 * effort, 1.2, 3.5))


def plan_reach(
    contour: Contour,
    grasp: Grasp,
    gripper: GripperModel,
    pose: ObjectPose | None = None,
    mu: float = 0.3,
    geo: ScaraGeometry = DEFAULT_GEOMETRY,
    start: ArrayLike | None = None,
) -> ArmPlan:
    """Plan the reach for ``grasp`` (see the module docstring).

    Parameters
    ----------
    contour : the object outline (contour frame, metres).
    grasp : the grasp (finger 1 at ``grasp.u[0]``).
    gripper : finger model, opening and stroke.
    pose : where the object lies in the cell (default: 0.55 m in front of the arm).
    mu : friction coefficient (decides whether the lift holds).
    geo : the arm.
    start : initial configuration (default: the home configuration).
    """
    pose = ObjectPose() if pose is None else pose
    origin = object_origin(contour)
    reach = reachability(contour, grasp, gripper)
    holds = bool(grasp.feasible and grasp.friction < mu)
    common: dict[str, Any] = {
        "contour": contour,
        "grasp": grasp,
        "reach": reach,
        "holds": holds,
        "slip": slip_explanation(grasp, mu),
        "gripper": gripper,
        "pose": pose,
        "origin": origin,
        "mu": float(mu),
        "geometry": geo,
    }
    if not reach.reachable or reach.placement is None:
        return ArmPlan(reachable=False, reason=reach.reason, **common)
    ok, why = arm_reach(reach.placement, pose, origin, geo)
    if not ok:
        return ArmPlan(reachable=False, reason=why, **common)
    pl = reach.placement
    q_start = geo.home(gripper) if start is None else np.asarray(start, dtype=np.float64)
    lo, hi = geo.limit_arrays(gripper)
    q_start = np.clip(q_start, lo, hi)
    centre, yaw, z_grasp = grasp_target(pl, pose, origin, geo)
    ik = inverse_kinematics(float(centre[0]), float(centre[1]), z_grasp + APPROACH_HEIGHT, yaw, geo, q_start)
    assert ik.ok, ik.reason  # arm_reach has checked it
    open_half = 0.5 * min(pl.width + gripper.clearance, gripper.max_opening)
    close_half = 0.5 * pl.width
    q_above = np.concatenate([ik.q, [open_half, open_half]])
    q_down = q_above.copy()
    q_down[2] = geo.flange_z0 - z_grasp
    q_closed = q_down.copy()
    q_closed[4:] = close_half
    q_lift = q_closed.copy()
    q_lift[2] = geo.flange_z0 - (z_grasp + LIFT_HEIGHT)
    traj = Trajectory.chain(
        q_start,
        [
            ("transfer", q_above, _transfer_time(q_start, q_above)),
            ("descend", q_down, DURATIONS["descend"]),
            ("close", q_closed, DURATIONS["close"]),
            ("lift", q_lift, DURATIONS["lift"]),
            ("hold", q_lift, DURATIONS["hold"]),
        ],
    )
    tips, axes = finger_local_points(pl, gripper, geo)
    shift, turn = _slip_motion(grasp, mu, pose) if not holds else (np.zeros(2), 0.0)
    plan = ArmPlan(
        reachable=True,
        reason="",
        trajectory=traj,
        tips_local=tips,
        axes_local=axes,
        contact_time=traj.segment("close").t1,
        slip_shift=shift,
        slip_turn=turn,
        **common,
    )
    return plan


def plan_summary(plan: ArmPlan) -> str:
    """A few markdown lines for the panel."""
    g = plan.grasp
    head = f"grasp s = ({g.s[0] * 1e3:.1f}, {g.s[1] * 1e3:.1f}) mm, chord {g.length * 1e3:.1f} mm"
    if not plan.reachable:
        return f"**Unreachable** — {head}  \n{plan.reason}"
    pl = plan.reach.placement
    tilt = "" if pl is None or pl.tilt < 1e-6 else f", jaw axis {math.degrees(pl.tilt):.2f}° off the chord"
    lines = [
        f"**Reachable** — {head}{tilt}  ",
        f"opening {plan.reach.opening * 1e3:.1f} mm → {0 if pl is None else pl.width * 1e3:.1f} mm at contact, "
        f"{plan.duration:.1f} s  ",
    ]
    if plan.holds:
        lines.append(f"Holds: S = {g.friction:.3f} < μ = {plan.mu:.2f} (force closure); the object is lifted.")
    else:
        lines.append(plan.slip)
    return "\n".join(lines)
