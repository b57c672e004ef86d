"""A MuJoCo model and trial of the thumb-and-pair gripper (docs/MATH.md, "Three fingers in MuJoCo").

The thumb touches at arc length s1, the pair's two fingers at s2 ± d/2 (:mod:`graspcore.three`).
The thumb sits on a slide joint of the hand and squeezes along the axis a from its contact to
the midpoint of the pair's contacts; the pair's two fingers stand on one jaw, a second slide
joint squeezing along −a, so the jaw's force F splits between them as the object's equilibrium
needs (the hand holds the jaw square). Each actuator pushes with F. Everything else (the object,
its convex pieces and exact mass, the soft line contacts, the solver settings, settle, squeeze,
lift, hold and the outcome) is the two-finger check's (:mod:`graspcore.physics.model`,
:mod:`graspcore.physics.trial`); Blake's first-order prediction is μ* < μ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError
from graspcore.gripper import GripperModel, contact_fit
from graspcore.physics.decompose import Decomposition, decompose
from graspcore.physics.mass import MassProperties, mass_properties
from graspcore.physics.model import (
    LINE_PAD_HALF_HEIGHT,
    PhysicsParams,
    SimulationError,
    _world_head,
    contact_heights,
    contact_torsion,
    mujoco_module,
)
from graspcore.physics.trial import DEFAULT_FORCE, Outcome, TrialPlan, simulate_setup

FINGERS = ("thumb", "fingerA", "fingerB")
SIGNS = (1.0, -1.0, -1.0)  # the thumb squeezes along the axis, the pair against it
# the fingers' sections may not overlap: centres at least this many radii apart
MIN_CENTRE_GAP = 2.2
JAW_MASS_SHARE = 0.1  # the jaw's own mass, of a finger's
# held needs the object to turn by less than this while the squeeze comes on (deg): the soft
# contacts' give turns it by at most 0.52° on held grasps (853 trials, benchmarks.three_physics);
# the grasps that turned by more (0.88–5°) had slid into another grasp
HELD_SETTLE_DEG = 1.0


@dataclass(frozen=True, eq=False)
class ThreeGrasp:
    """A thumb-and-pair grasp, thumb first.

    Attributes
    ----------
    s : (3,) arc lengths of the thumb and the pair's fingers A (s2 − d/2) and B (s2 + d/2).
    u : (3,) their spline parameters.
    points : (3, 2) contact points.
    normals : (3, 2) outward unit normals.
    mu_star : the least friction that closes the grasp (+inf if none does).
    """

    s: FloatArray
    u: FloatArray
    points: FloatArray
    normals: FloatArray
    mu_star: float

    @property
    def axis(self) -> FloatArray:
        """(2,) the unit squeeze axis, from the thumb's contact to the pair's midpoint."""
        v = 0.5 * (self.points[1] + self.points[2]) - self.points[0]
        return v / float(np.hypot(v[0], v[1]))

    def pushes(self) -> bool:
        """Whether each finger pushes into the object along its slide: the thumb's inward normal
        along the axis, the pair's against it."""
        a = self.axis
        return bool(-(self.normals[0] @ a) > 0 and self.normals[1] @ a > 0 and self.normals[2] @ a > 0)


def three_grasp(contour: Contour, s1: float, s2: float, spacing: float) -> ThreeGrasp:
    """The thumb at ``s1``, the pair centred at ``s2`` with spacing ``spacing`` (arc lengths, m)."""
    from graspcore.three.grid import mu_star_at, thumb_pair_contacts

    p, t = thumb_pair_contacts(contour, np.array([s1]), np.array([s2]), spacing)
    L = contour.perimeter
    s = np.mod(np.array([s1, s2 - 0.5 * spacing, s2 + 0.5 * spacing], dtype=np.float64), L)
    ms = float(mu_star_at(contour, [s1], [s2], spacing)[0])
    return ThreeGrasp(s=s, u=contour.u_of_s(s), points=p[0], normals=np.c_[t[0, :, 1], -t[0, :, 0]], mu_star=ms)


def fit_problem(contour: Contour, grasp: ThreeGrasp, gripper: GripperModel) -> str | None:
    """Why thin fingers of ``gripper`` cannot sit on ``grasp`` (None if they can): a finger in
    a dent too tight or colliding with the outline, two fingers' sections overlapping, or a
    finger that would not push into the object along its slide."""
    if not gripper.thin:
        return "the thumb and pair are modelled with thin fingers only"
    fit = contact_fit(contour, grasp.u, gripper)
    for name, ok, code in zip(("thumb", "pair finger A", "pair finger B"), fit.ok, fit.code, strict=True):
        if not ok:
            return f"the {name} does not fit there ({code})"
    centres = grasp.points + gripper.radius * grasp.normals
    for i, j in ((0, 1), (0, 2), (1, 2)):
        if float(np.hypot(*(centres[i] - centres[j]))) < MIN_CENTRE_GAP * gripper.radius:
            return "two fingers overlap (their sections meet)"
    if not grasp.pushes():
        return "a finger would not push into the object along the squeeze axis"
    return None


def three_mjcf(
    contour: Contour, gripper: GripperModel, params: PhysicsParams, dec: Decomposition, mass: MassProperties
) -> str:
    """The MJCF text of the thumb-and-pair model (grasp placeholders; see :class:`ThreeFingerModel`)."""
    s = params.settings
    h = params.thickness
    half_len = 0.5 * h + 0.014
    heights = contact_heights(params)
    pad = min(LINE_PAD_HALF_HEIGHT, 0.25 * h / max(1, heights.size))
    finger_geom = f'type="cylinder" size="{gripper.radius:.9g} {half_len:.9g}"'
    pad_geom = f'type="cylinder" size="{gripper.radius:.9g} {pad:.9g}"'
    condim = 3 if params.finger_contact == "line" else 4
    mu = 0.5
    torsion = contact_torsion(params, mu)

    def inertial(mass: float) -> str:
        return f'<inertial pos="0 0 0" mass="{mass:.9g}" diaginertia="1e-5 1e-5 1e-5"/>'

    # the thumb weighs what the jaw and its two fingers weigh together, so that, pushed alike,
    # both close their gaps together (else the lighter side shoves the object along the table)
    jaw_mass = JAW_MASS_SHARE * params.finger_mass
    thumb_mass = 2.0 * params.finger_mass + jaw_mass

    def geoms(name: str) -> str:
        solid = 'contype="0" conaffinity="0" group="2"' if heights.size else 'contype="1" conaffinity="1" condim="4"'
        out = [
            f'<geom name="{name}" {finger_geom} {solid} priority="1" friction="{mu:.17g} {s.torsion:.9g} 0" '
            f'rgba="0.3 0.3 0.35 1"/>'
        ]
        out += [
            f'<geom name="{name}_{k}" {pad_geom} pos="0 0 {z:.9g}" contype="1" conaffinity="1" condim="{condim}" '
            f'priority="1" friction="{mu:.17g} {torsion:.9g} 0" rgba="0.3 0.3 0.35 1" group="3"/>'
            for k, z in enumerate(heights)
        ]
        return "".join(out)

    slide = f'damping="{params.finger_damping:.9g}" limited="true" range="-0.05 0.05"'
    thumb = (
        f'<body name="thumb" pos="0 0 0">{inertial(thumb_mass)}'
        f'<joint name="slide_thumb" type="slide" axis="1 0 0" {slide}/>'
        f"{geoms('thumb')}</body>"
    )
    pair = "".join(f'<body name="{n}" pos="0 0 0">{inertial(params.finger_mass)}{geoms(n)}</body>' for n in FINGERS[1:])
    jaw = (
        f'<body name="jaw" pos="0 0 0">{inertial(jaw_mass)}<joint name="slide_jaw" type="slide" axis="-1 0 0" {slide}/>'
        f"{pair}</body>"
    )
    excludes = "".join(
        f'<exclude body1="{a}" body2="{b}"/>'
        for a, b in (("thumb", "fingerA"), ("thumb", "fingerB"), ("fingerA", "fingerB"), ("hand", "object"))
    )
    return f"""{_world_head("thumb_pair", params, mass, dec)}
<body name="hand" pos="0 0 {0.5 * h:.9g}" gravcomp="1">
<inertial pos="0 0 0" mass="{params.hand_mass:.9g}" diaginertia="1e-3 1e-3 1e-3"/>
<joint name="lift" type="slide" axis="0 0 1"/>
{thumb}{jaw}
</body>
</worldbody>
<contact>{excludes}</contact>
<actuator>
<motor name="squeeze_thumb" joint="slide_thumb" gear="1"/>
<motor name="squeeze_jaw" joint="slide_jaw" gear="1"/>
<position name="lift" joint="lift" kp="{params.hand_kp:.9g}" kv="{params.hand_kv:.9g}"/>
</actuator>
</mujoco>"""


class ThreeFingerModel:
    """A compiled MuJoCo model of one contour held by a thumb and a pair; grasps are set in place.

    Attributes
    ----------
    contour, gripper, params : the inputs (thin fingers only).
    decomposition, mass : the object's convex pieces and exact mass properties.
    model, data : MuJoCo's ``MjModel`` and ``MjData``.
    """

    carry = False
    joint_carry: list[int] = []  # noqa: RUF012 (no carry joints: read only)

    def __init__(self, contour: Contour, gripper: GripperModel | None = None, params: PhysicsParams | None = None):
        mujoco = mujoco_module()

        self.contour = contour
        self.gripper = gripper if gripper is not None else GripperModel()
        if not self.gripper.thin:
            raise ValueError("the thumb and pair are modelled with thin fingers only")
        self.params = params if params is not None else PhysicsParams()
        self.decomposition = decompose(contour, self.params.polyline_tol)
        self.mass = mass_properties(contour, self.params.thickness, self.params.density)
        self.xml = three_mjcf(contour, self.gripper, self.params, self.decomposition, self.mass)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:
            raise SimulationError(f"the MuJoCo model does not compile: {str(exc).splitlines()[0]}") from exc
        self.data = mujoco.MjData(self.model)
        m, name = self.model, mujoco.mjtObj
        self.body_hand = mujoco.mj_name2id(m, name.mjOBJ_BODY, "hand")
        self.body_fingers = [mujoco.mj_name2id(m, name.mjOBJ_BODY, f) for f in FINGERS]
        self.geom_fingers = [mujoco.mj_name2id(m, name.mjOBJ_GEOM, f) for f in FINGERS]
        parts = [f"_{k}" for k in range(contact_heights(self.params).size)] or [""]
        self.geom_contacts = [
            np.array([mujoco.mj_name2id(m, name.mjOBJ_GEOM, f"{f}{p}") for p in parts]) for f in FINGERS
        ]
        slide_thumb = mujoco.mj_name2id(m, name.mjOBJ_JOINT, "slide_thumb")
        slide_jaw = mujoco.mj_name2id(m, name.mjOBJ_JOINT, "slide_jaw")
        self.joint_slides = [slide_thumb, slide_jaw, slide_jaw]  # per finger: the pair shares the jaw
        self.joint_lift = mujoco.mj_name2id(m, name.mjOBJ_JOINT, "lift")
        self.geom_pieces = np.array(
            [mujoco.mj_name2id(m, name.mjOBJ_GEOM, f"piece{k}") for k in range(len(self.decomposition.pieces))]
        )

    def set_grasp(self, grasp: ThreeGrasp, mu: float) -> tuple[FloatArray, FloatArray]:
        """Put the hand, the thumb and the jaw's fingers on ``grasp`` with finger friction ``mu``
        (each finger ``gap`` back from touching along its slide) and reset the state.

        Returns
        -------
        hand : (2,) the hand's position (the midpoint of the thumb's and the pair's touching
            positions).
        touch : (3, 2) the fingers' axes when touching (r + ρ n).
        """
        mujoco = mujoco_module()

        if not (math.isfinite(mu) and mu >= 0):
            raise ValueError(f"the friction coefficient must be a non-negative number, got {mu!r}")
        touch = grasp.points + self.gripper.radius * grasp.normals
        axis = grasp.axis
        if not (np.all(np.isfinite(touch)) and np.all(np.isfinite(axis))):
            raise ValueError("the grasp has no finger placement (the thumb sits on the pair)")
        hand = 0.5 * (touch[0] + 0.5 * (touch[1] + touch[2]))
        yaw = math.atan2(float(axis[1]), float(axis[0]))
        c, s = math.cos(yaw), math.sin(yaw)
        rot_t = np.array([[c, s], [-s, c]])
        m = self.model
        m.body_pos[self.body_hand] = [hand[0], hand[1], 0.5 * self.params.thickness]
        m.body_quat[self.body_hand] = [math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)]
        for i, sign in enumerate(SIGNS):
            local = rot_t @ (touch[i] - hand)
            local[0] -= sign * self.params.gap
            m.body_pos[self.body_fingers[i]] = [local[0], local[1], 0.0]  # the jaw sits at the hand's origin
            m.geom_friction[self.geom_fingers[i], 0] = mu
            m.geom_friction[self.geom_contacts[i], 0] = mu
            m.geom_friction[self.geom_contacts[i], 1] = contact_torsion(self.params, mu)
        mujoco.mj_resetData(m, self.data)
        mujoco.mj_forward(m, self.data)
        return hand, touch


@dataclass(frozen=True, eq=False)
class ThreeTrialResult:
    """What a thumb-and-pair trial did (the fields of :class:`graspcore.physics.TrialResult`,
    per finger for three: thumb, pair A, pair B).

    Attributes
    ----------
    outcome : "held", "slipped" or "dropped".
    mu_star, mu, force : the grasp's μ*, the finger friction and each actuator's squeeze (N).
    predicted_hold : μ* < μ.
    rise, rotation : at the end (m, rad).
    settle_rotation : the object's turn from the start at the end of the squeeze (rad; held
        needs < 1°).
    slip : (3,) contact slip per finger at the end (m).
    penetration : the deepest finger penetration at the end of the squeeze (m).
    touching : (3,) whether each finger still touches at the end.
    t, pose : (k,) sample times and (k, 7) object poses x, y, z, qw, qx, qy, qz.
    slip_t : (k, 3) contact slip per finger over time, from where it sat at the end of the
        squeeze (zero before).
    """

    outcome: Outcome
    mu_star: float
    mu: float
    force: float
    predicted_hold: bool
    rise: float
    rotation: float
    slip: FloatArray
    penetration: float
    touching: tuple[bool, ...]
    t: FloatArray
    pose: FloatArray
    slip_t: FloatArray
    settle_rotation: float

    @property
    def held(self) -> bool:
        return self.outcome == "held"

    def to_dict(self) -> dict[str, object]:
        """JSON data (lengths in mm where the key says so)."""
        return {
            "held": self.held,
            "outcome": self.outcome,
            "mu_star": self.mu_star if math.isfinite(self.mu_star) else None,
            "mu": self.mu,
            "force": self.force,
            "predicted_hold": self.predicted_hold,
            "rise_mm": float(self.rise * 1e3),
            "rotation_deg": float(math.degrees(self.rotation)),
            "slip_mm": [float(x * 1e3) for x in self.slip],
            "penetration_mm": float(self.penetration * 1e3),
            "touching": list(self.touching),
            "t": [round(float(x), 6) for x in self.t],
            "object_pose": [[round(float(v), 9) for v in row] for row in self.pose],
        }


def build_three_model(
    contour: Contour, gripper: GripperModel | None = None, params: PhysicsParams | None = None
) -> ThreeFingerModel:
    """Build the thumb-and-pair model of ``contour`` (see :class:`ThreeFingerModel`)."""
    return ThreeFingerModel(contour, gripper, params)


def run_three_trial(
    tm: ThreeFingerModel, grasp: ThreeGrasp, mu: float, force: float = DEFAULT_FORCE, plan: TrialPlan | None = None
) -> ThreeTrialResult:
    """Squeeze ``grasp`` with the thumb and the jaw (``force`` N each), lift and hold; the
    outcome as for two fingers (:func:`graspcore.physics.run_trial`), except that each contact's
    slip is measured from where it sits at the end of the squeeze: three contacts are statically
    indeterminate, and the object turns a little on the table (< 1° measured) while the jaw's
    force splits between its two fingers, moving the far thumb's contact up to ~1 mm before the
    lift. That settling must turn the object by less than 1° (``HELD_SETTLE_DEG``: the contacts'
    give; more means it slid into another grasp than the one planned), else the trial "slipped".

    Raises
    ------
    ContourError
        If the fingers cannot sit on the grasp (:func:`fit_problem`).
    SimulationError
        If the simulation diverged.
    """
    if not (math.isfinite(force) and force > 0):
        raise ValueError(f"the squeeze force must be a positive number of newtons, got {force!r}")
    why = fit_problem(tm.contour, grasp, tm.gripper)
    if why is not None:
        raise ContourError(f"the thumb and pair cannot sit on this grasp: {why}")
    plan = plan if plan is not None else TrialPlan()
    hand, touch = tm.set_grasp(grasp, mu)
    meas = simulate_setup(
        tm, grasp.axis, hand, touch, grasp.points, grasp.normals, tm.joint_slides, SIGNS, force, plan,
        slip_from_squeeze=True,
    )  # fmt: skip
    settle = float(np.interp(plan.lift_start, meas.t, meas.rotation_t))
    outcome: Outcome = meas.outcome
    if outcome == "held" and settle >= math.radians(HELD_SETTLE_DEG):
        outcome = "slipped"
    return ThreeTrialResult(
        outcome=outcome,
        mu_star=grasp.mu_star,
        mu=float(mu),
        force=float(force),
        predicted_hold=bool(grasp.mu_star < mu),
        rise=meas.rise,
        rotation=meas.rotation,
        slip=meas.slip,
        penetration=meas.penetration,
        touching=meas.touching,
        t=meas.t,
        pose=meas.pose,
        slip_t=meas.slip_t,
        settle_rotation=settle,
    )
