"""A four-axis SCARA in the style of the ADEPT One, with a two-finger parallel gripper.

Frames (all right-handed, z up, metres): the **cell** frame has its origin on the table top
under the shoulder axis. Joints, in order (:data:`JOINTS`):

- ``shoulder`` (q1) and ``elbow`` (q2): revolute about vertical axes; links of length
  :attr:`ScaraGeometry.link1`, :attr:`ScaraGeometry.link2`;
- ``quill`` (q3): prismatic, moving the flange *down* from ``flange_z0``;
- ``wrist`` (q4): revolute about the quill axis. The gripper yaw is ψ = q1 + q2 + q4;
- ``finger_1``, ``finger_2``: prismatic, each the distance from the palm centre to that
  finger's contact face along the jaw axis (so the opening between the faces is their sum).

The gripper frame sits at the flange, x along the jaw axis (finger 1 at -x, finger 2 at +x).
The finger frames are on the jaw line at the palm's underside; a finger's contact point lies
``finger_length - tip_up`` below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore._types import FloatArray
from graspcore.gripper import GripperModel

JOINTS = ("shoulder", "elbow", "quill", "wrist", "finger_1", "finger_2")
ARM_JOINTS = JOINTS[:4]
# joint limits kept free when choosing a configuration (rad for revolute, m for prismatic)
IK_MARGIN = (1e-3, 1e-3, 1e-4, 1e-3)


@dataclass(frozen=True)
class ScaraGeometry:
    """Dimensions and limits of the arm (defaults after the ADEPT One).

    Attributes
    ----------
    link1, link2 : inner and outer link lengths (axis to axis).
    shoulder_z : height of link 1's underside (the shoulder joint) above the table.
    link_height : thickness of each link (link 2 sits on top of link 1).
    flange_z0 : flange height with the quill fully up (q3 = 0).
    wrist_drop : flange to the palm's underside (where the finger frames sit).
    finger_length : length of the fingers below the palm.
    tip_up : height of the contact point above a finger's lower end.
    shoulder_limit, elbow_limit, wrist_limit : symmetric revolute limits (rad).
    quill_stroke : quill travel (m), q3 in [0, quill_stroke].
    camera_offset : wrist camera position in the gripper frame.
    camera_tilt : the wrist camera looks down, tilted this much (rad) towards the quill axis.
    camera_fov : wrist camera vertical field of view (rad).
    """

    link1: float = 0.425
    link2: float = 0.375
    shoulder_z: float = 0.33
    link_height: float = 0.04
    flange_z0: float = 0.26
    wrist_drop: float = 0.05
    finger_length: float = 0.05
    tip_up: float = 0.005
    shoulder_limit: float = math.radians(150.0)
    elbow_limit: float = math.radians(147.0)
    wrist_limit: float = math.radians(277.0)
    quill_stroke: float = 0.195
    camera_offset: tuple[float, float, float] = (0.0, 0.058, -0.022)
    camera_tilt: float = math.radians(28.0)
    camera_fov: float = math.radians(62.0)

    @property
    def reach(self) -> float:
        """Largest horizontal distance of the flange from the shoulder axis."""
        return self.link1 + self.link2

    @property
    def min_reach(self) -> float:
        """Smallest horizontal distance (the elbow folded to its limit)."""
        a, b = self.link1, self.link2
        return math.sqrt(a * a + b * b + 2 * a * b * math.cos(self.elbow_limit))

    @property
    def tip_drop(self) -> float:
        """Flange height above a fingertip contact point."""
        return self.wrist_drop + self.finger_length - self.tip_up

    def limits(self, gripper: GripperModel) -> dict[str, tuple[float, float]]:
        """Joint limits by name (the finger limits follow the gripper's opening and stroke)."""
        return {
            "shoulder": (-self.shoulder_limit, self.shoulder_limit),
            "elbow": (-self.elbow_limit, self.elbow_limit),
            "quill": (0.0, self.quill_stroke),
            "wrist": (-self.wrist_limit, self.wrist_limit),
            "finger_1": (0.5 * gripper.min_opening, 0.5 * gripper.max_opening),
            "finger_2": (0.5 * gripper.min_opening, 0.5 * gripper.max_opening),
        }

    def limit_arrays(self, gripper: GripperModel) -> tuple[FloatArray, FloatArray]:
        """Lower and upper limits (6,) in :data:`JOINTS` order."""
        lim = self.limits(gripper)
        lo = np.array([lim[j][0] for j in JOINTS])
        hi = np.array([lim[j][1] for j in JOINTS])
        return lo, hi

    def home(self, gripper: GripperModel) -> FloatArray:
        """The parked configuration: arm folded to the side, quill near the top, fingers nearly open."""
        w = 0.5 * (gripper.max_opening - 0.1 * gripper.stroke)
        return np.array([math.radians(90.0), math.radians(-120.0), 0.01, 0.0, w, w])


DEFAULT_GEOMETRY = ScaraGeometry()


@dataclass(frozen=True)
class Pose:
    """Flange pose: position (x, y, z) in the cell and gripper yaw ψ (rad)."""

    x: float
    y: float
    z: float
    yaw: float


def flange_pose(q: ArrayLike, geo: ScaraGeometry = DEFAULT_GEOMETRY) -> Pose:
    """Forward kinematics of the flange for joints ``q`` (at least the 4 arm joints)."""
    qq = np.asarray(q, dtype=np.float64)
    q1, q2, q3, q4 = (float(v) for v in qq[:4])
    x = geo.link1 * math.cos(q1) + geo.link2 * math.cos(q1 + q2)
    y = geo.link1 * math.sin(q1) + geo.link2 * math.sin(q1 + q2)
    return Pose(x, y, geo.flange_z0 - q3, q1 + q2 + q4)


def flange_batch(q: ArrayLike, geo: ScaraGeometry = DEFAULT_GEOMETRY) -> tuple[FloatArray, FloatArray]:
    """Flange positions (k, 3) and yaws (k,) for configurations (k, ≥ 4)."""
    qq = np.atleast_2d(np.asarray(q, dtype=np.float64))
    q1, q2, q3, q4 = qq[:, 0], qq[:, 1], qq[:, 2], qq[:, 3]
    x = geo.link1 * np.cos(q1) + geo.link2 * np.cos(q1 + q2)
    y = geo.link1 * np.sin(q1) + geo.link2 * np.sin(q1 + q2)
    return np.stack([x, y, geo.flange_z0 - q3], axis=1), q1 + q2 + q4


def finger_points(q: ArrayLike, local: ArrayLike, geo: ScaraGeometry = DEFAULT_GEOMETRY) -> FloatArray:
    """Points fixed to the fingers, in the cell frame.

    Parameters
    ----------
    q : (k, 6) configurations (or (6,)).
    local : (2, 3) one point per finger in its finger frame (x along the jaw axis, z up,
        origin on the jaw line at the palm's underside).

    Returns
    -------
    (k, 2, 3) cell coordinates of each finger's point.
    """
    qq = np.atleast_2d(np.asarray(q, dtype=np.float64))
    loc = np.asarray(local, dtype=np.float64).reshape(2, 3)
    pos, yaw = flange_batch(qq, geo)
    c, s = np.cos(yaw), np.sin(yaw)
    out = np.empty((qq.shape[0], 2, 3))
    for i, sign in enumerate((-1.0, 1.0)):
        gx = sign * qq[:, 4 + i] + loc[i, 0]
        gy = np.full_like(gx, loc[i, 1])
        out[:, i, 0] = pos[:, 0] + c * gx - s * gy
        out[:, i, 1] = pos[:, 1] + s * gx + c * gy
        out[:, i, 2] = pos[:, 2] - geo.wrist_drop + loc[i, 2]
    return out


def camera_pose(q: ArrayLike, geo: ScaraGeometry = DEFAULT_GEOMETRY) -> tuple[FloatArray, FloatArray]:
    """Wrist camera centre (3,) and rotation (3, 3) camera-to-cell (OpenCV axes: z forward,
    down and tilted towards the quill axis; x along the jaw axis; y = z × x)."""
    p = flange_pose(q, geo)
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    off = rz @ np.asarray(geo.camera_offset)
    return np.array([p.x, p.y, p.z]) + off, rz @ camera_mount_rotation(geo)


def camera_mount_rotation(geo: ScaraGeometry = DEFAULT_GEOMETRY) -> FloatArray:
    """Rotation (3, 3) of the camera frame in the gripper frame: about x by π - tilt."""
    a = math.pi - geo.camera_tilt
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@dataclass(frozen=True)
class IKResult:
    """A closed-form IK solution.

    Attributes
    ----------
    ok : a solution within the joint limits exists.
    q : (4,) arm joints (NaN if not ok).
    reason : why not (empty if ok).
    """

    ok: bool
    q: FloatArray
    reason: str = ""


def _wrap(a: float) -> float:
    return math.remainder(a, 2 * math.pi)


def inverse_kinematics(
    x: float,
    y: float,
    z: float,
    yaw: float,
    geo: ScaraGeometry = DEFAULT_GEOMETRY,
    ref: ArrayLike | None = None,
) -> IKResult:
    """Joints (q1..q4) that put the flange at (x, y, z) with gripper yaw ``yaw``.

    Both elbow branches are solved in closed form (law of cosines); q3 = flange_z0 - z; the
    wrist takes ψ - q1 - q2 plus the multiple of 2π that keeps it within its limits. Of the
    solutions within the limits (less :data:`IK_MARGIN`), the one nearest ``ref`` (default:
    zeros) is returned.
    """
    a, b = geo.link1, geo.link2
    r2 = x * x + y * y
    r = math.sqrt(r2)
    q3 = geo.flange_z0 - z
    reference = np.zeros(4) if ref is None else np.asarray(ref, dtype=np.float64)[:4]
    nan = np.full(4, np.nan)
    if not IK_MARGIN[2] <= q3 <= geo.quill_stroke - IK_MARGIN[2]:
        return IKResult(
            False,
            nan,
            f"the flange would have to be at height {z * 1e3:.0f} mm, outside the quill's "
            f"{(geo.flange_z0 - geo.quill_stroke) * 1e3:.0f}–{geo.flange_z0 * 1e3:.0f} mm",
        )
    c2 = (r2 - a * a - b * b) / (2 * a * b)
    if c2 > 1.0:
        return IKResult(
            False, nan, f"{r * 1e3:.0f} mm from the shoulder axis, beyond the arm's reach ({geo.reach * 1e3:.0f} mm)"
        )
    if c2 < -1.0 or r < geo.min_reach:
        return IKResult(
            False,
            nan,
            f"{r * 1e3:.0f} mm from the shoulder axis, inside the arm's inner limit ({geo.min_reach * 1e3:.0f} mm)",
        )
    best: FloatArray | None = None
    best_cost = math.inf
    why = ""
    for sign in (1.0, -1.0):
        q2 = sign * math.acos(max(-1.0, min(1.0, c2)))
        q1 = math.atan2(y, x) - math.atan2(b * math.sin(q2), a + b * math.cos(q2))
        q1 = _wrap(q1)
        if abs(q2) > geo.elbow_limit - IK_MARGIN[1]:
            why = (
                why or f"the elbow would need {math.degrees(q2):.0f}°, beyond its ±{math.degrees(geo.elbow_limit):.0f}°"
            )
            continue
        if abs(q1) > geo.shoulder_limit - IK_MARGIN[0]:
            lim1 = math.degrees(geo.shoulder_limit)
            why = why or f"the shoulder would need {math.degrees(q1):.0f}°, beyond its ±{lim1:.0f}°"
            continue
        base = yaw - q1 - q2
        lim = geo.wrist_limit - IK_MARGIN[3]
        cands = [base + 2 * math.pi * k for k in range(-3, 4)]
        cands = [w for w in cands if abs(w) <= lim]
        if not cands:
            why = why or "the wrist cannot turn to the jaw angle"
            continue
        q4 = min(cands, key=lambda w: abs(w - reference[3]))
        q = np.array([q1, q2, q3, q4])
        cost = float(np.sum(np.abs(q[[0, 1, 3]] - reference[[0, 1, 3]])))
        if cost < best_cost:
            best, best_cost = q, cost
    if best is None:
        return IKResult(False, nan, why or "no joint solution within the limits")
    return IKResult(True, best)


def reachable_xy(x: ArrayLike, y: ArrayLike, geo: ScaraGeometry = DEFAULT_GEOMETRY) -> NDArray[np.bool_]:
    """Whether the flange can be at horizontal positions (x, y) (arrays) within the shoulder and
    elbow limits (either elbow branch); the wrist and the quill always can (vectorised IK)."""
    xx = np.asarray(x, dtype=np.float64)
    yy = np.asarray(y, dtype=np.float64)
    a, b = geo.link1, geo.link2
    r2 = xx * xx + yy * yy
    c2 = (r2 - a * a - b * b) / (2 * a * b)
    inside = (c2 <= 1.0) & (c2 >= -1.0)
    q2 = np.arccos(np.clip(c2, -1.0, 1.0))
    ok = np.zeros(xx.shape, dtype=bool)
    for sign in (1.0, -1.0):
        s2 = sign * q2
        q1 = np.arctan2(yy, xx) - np.arctan2(b * np.sin(s2), a + b * np.cos(s2))
        q1 = np.remainder(q1 + np.pi, 2 * np.pi) - np.pi
        ok |= (np.abs(s2) <= geo.elbow_limit - IK_MARGIN[1]) & (np.abs(q1) <= geo.shoulder_limit - IK_MARGIN[0])
    return ok & inside
