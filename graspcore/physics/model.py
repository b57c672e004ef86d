"""A MuJoCo model of a two-finger grasp: the extruded object, the fingers, the hand, the table.

Built once per contour and gripper (:func:`build_model`); a grasp and a friction coefficient
are then set by editing the compiled model in place (:meth:`GraspModel.set_grasp`): the hand's
position and yaw, the fingers' positions on it and the fingers' friction. That gives the same
trials as rebuilding (tested) at a fraction of the cost.

Layout (``docs/MATH.md``, "Physics"): world z is up from the table, world x, y are the
contour's frame. The object is a free body whose frame is the contour frame on the table
(its underside at z = 0), so its body pose *is* the object's pose in the contour frame. Its
mass and inertia come exactly from the outline (:mod:`graspcore.physics.mass`); it collides
with the fingers through convex pieces (:mod:`graspcore.physics.decompose`) and with the table
through one invisible hull. The hand sits on a vertical slide joint held by a stiff position
servo (gravity compensated); each finger sits on a slide joint along the squeeze direction,
driven by a force actuator.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.grasp import Grasp
from graspcore.gripper import GripperModel, placement
from graspcore.physics.decompose import DEFAULT_TOL, Decomposition, decompose
from graspcore.physics.mass import MassProperties, mass_properties

LINE_PAD_HALF_HEIGHT = 0.001  # m: half the height of a finger's contact pad
FINGER_CONTACTS = ("soft", "line", "mesh")


# the carry's yaw servo (N m/rad, N m s/rad): stiff for the hand's ~1e-3 kg m² without
# ringing at the 1 ms step (natural frequency ~70 rad/s)
CARRY_YAW_KP = 5.0
CARRY_YAW_KV = 0.15


class SimulationError(RuntimeError):
    """A trial could not be simulated (the model does not compile, or the simulation diverged):
    one sentence saying why, never a silent "dropped"."""


def mujoco_module(name: str = "mujoco") -> Any:
    """MuJoCo (or one of its submodules), imported on first use so ``import graspcore`` stays
    light; typed Any because its compiled bindings carry no stubs the type checker reads."""
    return importlib.import_module(name)


@dataclass(frozen=True)
class ContactSettings:
    """Solver and contact settings that make Coulomb friction crisp (measured in docs/MATH.md).

    Attributes
    ----------
    timestep : s.
    cone : "elliptic" or "pyramidal" friction cone.
    impratio : ratio of frictional to normal constraint impedance (> 1: stiffer friction).
    solref : (time constant s, damping ratio) of contacts.
    solimp : MuJoCo's solimp (dmin, dmax, width, midpoint, power).
    noslip : noslip iterations (0: off).
    integrator : "implicitfast", "Euler", "implicit" or "RK4".
    torsion : torsional friction of the finger contacts (m) when they are not "soft" (which use μ h/4).
    multiccd : multi-point contacts for convex pairs (a cylinder on a flat face touches along a line).
    """

    timestep: float = 0.001
    cone: str = "elliptic"
    impratio: float = 10.0
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.0005, 0.5, 2.0)
    noslip: int = 3
    integrator: str = "implicitfast"
    torsion: float = 0.001
    multiccd: bool = True


MUJOCO_DEFAULTS = ContactSettings(
    timestep=0.002, cone="pyramidal", impratio=1.0, solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
    noslip=0, integrator="Euler",
)  # fmt: skip


@dataclass(frozen=True)
class PhysicsParams:
    """Physical parameters of the object, the fingers and the table.

    Attributes
    ----------
    thickness : the object's height (m).
    density : the object's density (kg/m³).
    finger_mass : each finger's mass (kg; 20–50 g: light fingers chatter).
    finger_damping : viscous damping of the finger slides (N s/m).
    hand_mass : kg (gravity compensated).
    hand_kp, hand_kv : the hand's vertical position servo (N/m, N s/m).
    table_mu : friction between the object and the table.
    gap : how far each finger starts back from its contact along its slide (m).
    polyline_tol : chord-to-curve tolerance of the collision outline (m).
    finger_contact : how a finger touches the slab along its height h (docs/MATH.md, "Physics"):
        "soft" (default): one contact at mid-height whose torsional friction is that of uniform
        pressure on the line of contact, μ h/4 (a soft-finger contact); "line": four frictional
        points at the centres of the height's quarters (the same line, discretised); "mesh":
        MuJoCo's own collision of the whole finger (one point on a curved piece, two at the
        edges of a flat one), torsional friction ``settings.torsion``.
    settings : solver and contact settings.
    """

    thickness: float = 0.02
    density: float = 1000.0
    finger_mass: float = 0.03
    finger_damping: float = 20.0
    hand_mass: float = 0.5
    hand_kp: float = 20000.0
    hand_kv: float = 330.0
    table_mu: float = 0.5
    gap: float = 0.001
    polyline_tol: float = DEFAULT_TOL
    finger_contact: str = "soft"
    settings: ContactSettings = field(default_factory=ContactSettings)

    def __post_init__(self) -> None:
        for name in ("thickness", "density", "finger_mass", "hand_mass", "hand_kp", "polyline_tol"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if self.finger_contact not in FINGER_CONTACTS:
            raise ValueError(f"finger_contact must be one of {', '.join(FINGER_CONTACTS)}, got {self.finger_contact!r}")
        for name in ("finger_damping", "hand_kv", "table_mu", "gap"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {v!r}")


@dataclass(frozen=True, eq=False)
class GraspSetup:
    """Where the hand and the fingers are put for one grasp (contour frame, metres).

    Attributes
    ----------
    axis : (2,) unit squeeze direction of finger 1 (finger 2 squeezes along -axis).
    hand : (2,) the hand's position (midway between the fingers' touching positions).
    touch : (2, 2) the finger bodies' positions when touching.
    contacts : (2, 2) the grasp points.
    """

    axis: FloatArray
    hand: FloatArray
    touch: FloatArray
    contacts: FloatArray


def contact_heights(params: PhysicsParams) -> FloatArray:
    """Heights (m, from the object's mid-height) of the fingers' contact pads: one at mid-height
    ("soft"), four at the centres of the height's quarters ("line"), none ("mesh": the whole
    finger collides)."""
    h = params.thickness
    if params.finger_contact == "soft":
        return np.zeros(1)
    if params.finger_contact == "line":
        return ((np.arange(4) + 0.5) / 4 - 0.5) * h
    return np.zeros(0)


def contact_torsion(params: PhysicsParams, mu: float) -> float:
    """The finger contacts' torsional friction (m): μ h/4 for the soft line contact ("soft"),
    the settings' own value otherwise."""
    if params.finger_contact == "soft":
        return max(0.25 * mu * params.thickness, 1e-6)
    return params.settings.torsion


def _f(v: Any) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.ravel(v))


def _f17(v: Any) -> str:
    return " ".join(f"{float(x):.17g}" for x in np.ravel(v))


def _prism(points: FloatArray, thickness: float) -> str:
    verts = np.concatenate([np.c_[points, np.zeros(len(points))], np.c_[points, np.full(len(points), thickness)]])
    return _f(verts)


def mjcf(
    contour: Contour,
    gripper: GripperModel,
    params: PhysicsParams,
    dec: Decomposition,
    mass: MassProperties,
    placed: tuple[FloatArray, FloatArray, FloatArray, float] | None = None,
    carry: bool = False,
) -> str:
    """The MJCF text of the model.

    ``placed`` = (hand position (3,), hand quaternion (4,), finger positions (2, 3), μ) writes a
    grasp into the text; None leaves placeholders for :meth:`GraspModel.set_grasp`. ``carry``
    gives the hand three more servoed joints, a slide along its own x and y axes and a turn about
    the vertical through its centre (``carry_x``, ``carry_y``, ``carry_yaw``), so that a trial can
    carry the object horizontally (:func:`graspcore.physics.trial.run_trial`).
    """
    s = params.settings
    if placed is None:
        placed = (np.array([0.0, 0.0, 0.5 * params.thickness]), np.array([1.0, 0, 0, 0]), np.zeros((2, 3)), 0.5)
    hand_pos, hand_quat, finger_pos, mu = placed
    h = params.thickness
    half_len = 0.5 * h + 0.014  # the fingers reach above and below the object (never touch the table)
    heights = contact_heights(params)
    pad = min(LINE_PAD_HALF_HEIGHT, 0.25 * h / max(1, heights.size))
    if gripper.thin:
        finger_geom = f'type="cylinder" size="{gripper.radius:.9g} {half_len:.9g}"'
        pad_geom = f'type="cylinder" size="{gripper.radius:.9g} {pad:.9g}"'
    else:
        t2, w2 = 0.5 * gripper.plate_thickness, 0.5 * gripper.plate_width
        finger_geom = f'type="box" size="{t2:.9g} {w2:.9g} {half_len:.9g}"'
        pad_geom = f'type="box" size="{t2:.9g} {w2:.9g} {pad:.9g}"'
    fingers = []
    behind = 0.0 if gripper.thin else 0.5 * gripper.plate_thickness  # a plate's face is its contact side
    n_line = heights.size
    condim = 3 if params.finger_contact == "line" else 4
    torsion = contact_torsion(params, mu)
    for i, sign in ((1, 1), (2, -1)):
        x = f"{-sign * behind:.9g}"
        solid = 'contype="0" conaffinity="0" group="2"' if n_line else 'contype="1" conaffinity="1" condim="4"'
        geoms = [
            f'<geom name="finger{i}" {finger_geom} pos="{x} 0 0" {solid} priority="1" '
            f'friction="{mu:.17g} {s.torsion:.9g} 0" rgba="0.3 0.3 0.35 1"/>'
        ]
        if n_line:
            # short pads of the finger's section where it touches (contact_heights); the rest only shows
            geoms += [
                f'<geom name="finger{i}_{k}" {pad_geom} pos="{x} 0 {z:.9g}" contype="1" conaffinity="1" '
                f'condim="{condim}" priority="1" friction="{mu:.17g} {torsion:.9g} 0" rgba="0.3 0.3 0.35 1" group="3"/>'
                for k, z in enumerate(heights)
            ]
        fingers.append(
            f'<body name="finger{i}" pos="{_f17(finger_pos[i - 1])}">'
            f'<inertial pos="0 0 0" mass="{params.finger_mass:.9g}" diaginertia="1e-5 1e-5 1e-5"/>'
            f'<joint name="slide{i}" type="slide" axis="{sign} 0 0" damping="{params.finger_damping:.9g}" '
            f'limited="true" range="-0.05 0.05"/>' + "".join(geoms) + "</body>"
        )
    carry_joints = carry_servos = ""
    if carry:
        carry_joints = (
            '<joint name="carry_x" type="slide" axis="1 0 0"/><joint name="carry_y" type="slide" axis="0 1 0"/>'
            '<joint name="carry_yaw" type="hinge" axis="0 0 1"/>'
        )
        kp, kv = params.hand_kp, params.hand_kv
        carry_servos = (
            f'<position name="carry_x" joint="carry_x" kp="{kp:.9g}" kv="{kv:.9g}"/>'
            f'<position name="carry_y" joint="carry_y" kp="{kp:.9g}" kv="{kv:.9g}"/>'
            f'<position name="carry_yaw" joint="carry_yaw" kp="{CARRY_YAW_KP:.9g}" kv="{CARRY_YAW_KV:.9g}"/>'
        )
    return f"""{_world_head("grasp", params, mass, dec)}
<body name="hand" pos="{_f17(hand_pos)}" quat="{_f17(hand_quat)}" gravcomp="1">
<inertial pos="0 0 0" mass="{params.hand_mass:.9g}" diaginertia="1e-3 1e-3 1e-3"/>
{carry_joints}<joint name="lift" type="slide" axis="0 0 1"/>
{"".join(fingers)}
</body>
</worldbody>
<contact><exclude body1="finger1" body2="finger2"/><exclude body1="hand" body2="object"/></contact>
<actuator>
<motor name="squeeze1" joint="slide1" gear="1"/>
<motor name="squeeze2" joint="slide2" gear="1"/>
<position name="lift" joint="lift" kp="{params.hand_kp:.9g}" kv="{params.hand_kv:.9g}"/>
{carry_servos}</actuator>
</mujoco>"""


def _world_head(model: str, params: PhysicsParams, mass: MassProperties, dec: Decomposition) -> str:
    """The MJCF shared by every gripper's model: the solver options, the table and the object
    (the convex pieces of ``dec`` as prisms for contacts, its hull mesh for the table, its exact
    mass properties), up to where the gripper's bodies begin inside ``<worldbody>``."""
    s = params.settings
    h = params.thickness
    assets = [f'<mesh name="piece{k}" vertex="{_prism(p, h)}"/>' for k, p in enumerate(dec.piece_points())]
    assets.append(f'<mesh name="hull" vertex="{_prism(dec.vertices[list(dec.hull)], h)}"/>')
    pieces = "\n".join(
        f'<geom name="piece{k}" type="mesh" mesh="piece{k}" contype="1" conaffinity="1" condim="4" '
        f'rgba="0.77 0.59 0.38 1" group="1"/>'
        for k in range(len(dec.pieces))
    )
    flags = "" if s.multiccd else ' <flag multiccd="disable"/>'
    return f"""<mujoco model="{model}">
<compiler angle="radian" boundmass="1e-6" boundinertia="1e-12"/>
<option timestep="{s.timestep:.9g}" cone="{s.cone}" impratio="{s.impratio:.9g}" integrator="{s.integrator}"
  noslip_iterations="{int(s.noslip)}">{flags}</option>
<default><geom solref="{_f(s.solref)}" solimp="{_f(s.solimp)}"/></default>
<asset>{"".join(assets)}</asset>
<worldbody>
<geom name="table" type="plane" size="1 1 0.01" contype="2" conaffinity="2" condim="3" priority="2"
  friction="{params.table_mu:.9g} 0.001 0" rgba="0.84 0.81 0.75 1"/>
<body name="object" pos="0 0 0">
<freejoint name="object"/>
<inertial pos="{_f17(mass.com)}" mass="{mass.mass:.17g}" fullinertia="{_f17(mass.full_inertia())}"/>
{pieces}
<geom name="hull" type="mesh" mesh="hull" contype="2" conaffinity="2" condim="3" rgba="0 0 0 0" group="3"/>
</body>"""


class GraspModel:
    """A compiled MuJoCo model of one contour and gripper; grasps are set in place.

    Attributes
    ----------
    contour, gripper, params : the inputs.
    decomposition : the convex pieces of the collision outline.
    mass : the object's exact mass properties.
    model, data : MuJoCo's ``MjModel`` and ``MjData``.
    setup : the current grasp's placement (None before :meth:`set_grasp`).
    """

    def __init__(
        self,
        contour: Contour,
        gripper: GripperModel | None = None,
        params: PhysicsParams | None = None,
        decomposition: Decomposition | None = None,
        xml: str | None = None,
        carry: bool = False,
    ) -> None:
        """Build (``xml``: compile this text of :func:`mjcf` instead, e.g. :meth:`placed_xml`;
        ``carry``: with the hand's horizontal joints, see :func:`mjcf`)."""
        mujoco = mujoco_module()

        self.contour = contour
        self.gripper = gripper if gripper is not None else GripperModel()
        self.params = params if params is not None else PhysicsParams()
        self.decomposition = (
            decomposition if decomposition is not None else decompose(contour, self.params.polyline_tol)
        )
        self.mass = mass_properties(contour, self.params.thickness, self.params.density)
        self.carry = carry
        if xml is None:
            xml = mjcf(contour, self.gripper, self.params, self.decomposition, self.mass, None, carry)
        self.xml = xml
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:  # e.g. "XML contains a 'NaN'": say so, never simulate a guess
            raise SimulationError(f"the MuJoCo model does not compile: {str(exc).splitlines()[0]}") from exc
        self.data = mujoco.MjData(self.model)
        m = self.model
        name = mujoco.mjtObj
        self.body_object = mujoco.mj_name2id(m, name.mjOBJ_BODY, "object")
        self.body_hand = mujoco.mj_name2id(m, name.mjOBJ_BODY, "hand")
        self.body_fingers = [mujoco.mj_name2id(m, name.mjOBJ_BODY, f"finger{i}") for i in (1, 2)]
        self.geom_fingers = [mujoco.mj_name2id(m, name.mjOBJ_GEOM, f"finger{i}") for i in (1, 2)]
        parts = [f"_{k}" for k in range(contact_heights(self.params).size)] or [""]
        self.geom_contacts = [
            np.array([mujoco.mj_name2id(m, name.mjOBJ_GEOM, f"finger{i}{p}") for p in parts]) for i in (1, 2)
        ]
        self.joint_slides = [mujoco.mj_name2id(m, name.mjOBJ_JOINT, f"slide{i}") for i in (1, 2)]
        self.joint_lift = mujoco.mj_name2id(m, name.mjOBJ_JOINT, "lift")
        # the carry joints (x, y, yaw; -1 without them)
        self.joint_carry = [mujoco.mj_name2id(m, name.mjOBJ_JOINT, f"carry_{a}") for a in ("x", "y", "yaw")]
        self.geom_pieces = np.array(
            [mujoco.mj_name2id(m, name.mjOBJ_GEOM, f"piece{k}") for k in range(len(self.decomposition.pieces))]
        )
        self.setup: GraspSetup | None = None
        self.mu = math.nan

    @property
    def n_pieces(self) -> int:
        return len(self.decomposition.pieces)

    def grasp_setup(self, grasp: Grasp) -> GraspSetup:
        """Where the fingers touch for ``grasp`` (thin: axes at r + ρ n, squeezing along the
        chord; plates: faces on the jaw line, squeezing along the jaw axis)."""
        r = np.asarray(grasp.points, dtype=np.float64)
        if self.gripper.thin:
            d = r[1] - r[0]
            axis = d / float(np.hypot(d[0], d[1]))
            touch = r + self.gripper.radius * np.asarray(grasp.normals, dtype=np.float64)
        else:
            pl = placement(self.contour, grasp, self.gripper)
            axis = np.asarray(pl.axis, dtype=np.float64)
            touch = np.asarray(pl.faces, dtype=np.float64)
        return GraspSetup(axis=axis, hand=0.5 * (touch[0] + touch[1]), touch=touch, contacts=r)

    def _placement(self, st: GraspSetup) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Hand position (3,), hand quaternion (4,) (yaw: its x axis along the squeeze) and the
        finger bodies' positions in the hand (2, 3), each ``gap`` back from touching."""
        yaw = math.atan2(float(st.axis[1]), float(st.axis[0]))
        hand_pos = np.array([st.hand[0], st.hand[1], 0.5 * self.params.thickness])
        hand_quat = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
        c, s = math.cos(yaw), math.sin(yaw)
        rot_t = np.array([[c, s], [-s, c]])
        finger_pos = np.zeros((2, 3))
        for i, sign in ((0, 1.0), (1, -1.0)):
            local = rot_t @ (st.touch[i] - st.hand)
            local[0] -= sign * self.params.gap
            finger_pos[i, :2] = local
        return hand_pos, hand_quat, finger_pos

    def placed_xml(self, grasp: Grasp, mu: float) -> str:
        """The MJCF text with ``grasp`` and ``mu`` written in (compiling it is a rebuild)."""
        st = self.grasp_setup(grasp)
        placed = (*self._placement(st), mu)
        return mjcf(self.contour, self.gripper, self.params, self.decomposition, self.mass, placed, self.carry)

    def set_grasp(self, grasp: Grasp, mu: float) -> GraspSetup:
        """Put the hand and the fingers on ``grasp`` with finger friction ``mu``; reset the state.

        Edits ``body_pos`` and ``body_quat`` of the hand (position and yaw), ``body_pos`` of the
        fingers (each ``gap`` back from touching along its slide) and ``geom_friction`` of the
        fingers, then resets the data.
        """
        mujoco = mujoco_module()

        if not (math.isfinite(mu) and mu >= 0):
            raise ValueError(f"the friction coefficient must be a non-negative number, got {mu!r}")
        st = self.grasp_setup(grasp)
        if not np.all(np.isfinite(st.touch)) or not np.all(np.isfinite(st.axis)):
            raise ValueError("the grasp has no finger placement (the fingers coincide)")
        hand_pos, hand_quat, finger_pos = self._placement(st)
        m = self.model
        m.body_pos[self.body_hand] = hand_pos
        m.body_quat[self.body_hand] = hand_quat
        for i in range(2):
            m.body_pos[self.body_fingers[i]] = finger_pos[i]
            m.geom_friction[self.geom_fingers[i], 0] = mu
            m.geom_friction[self.geom_contacts[i], 0] = mu
            m.geom_friction[self.geom_contacts[i], 1] = contact_torsion(self.params, mu)
        self.setup = st
        self.mu = float(mu)
        mujoco.mj_resetData(m, self.data)
        mujoco.mj_forward(m, self.data)
        return st


def build_model(
    contour: Contour, gripper: GripperModel | None = None, params: PhysicsParams | None = None, carry: bool = False
) -> GraspModel:
    """Build the model of ``contour`` held by ``gripper`` (see :class:`GraspModel`; ``carry``:
    with the hand's horizontal joints)."""
    return GraspModel(contour, gripper, params, carry=carry)
