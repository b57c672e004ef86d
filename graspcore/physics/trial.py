"""A grasp trial in MuJoCo: settle, squeeze, hold, lift, hold; and its outcome.

Outcome (``docs/MATH.md``, "Physics"): **held** if at the end the object has risen by at least
90 % of the lift, turned by less than 5° and neither contact has slipped by 0.5 mm or more;
**dropped** if it rose by less than half the lift; **slipped** otherwise. The rotation is
measured from the start (the pose the grasp was planned on), the slip once the squeeze has
settled: the finger point that touches the grasp point when the finger reaches it, expressed
in the object's frame, and its distance from the grasp point along the surface (the normal
part, the contacts' penetration, left out). Sliding is permanent; the soft contacts' elastic
give while the hand accelerates recovers, so the slip is read at the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from graspcore._types import FloatArray
from graspcore.grasp import Grasp
from graspcore.physics.model import GraspModel, PhysicsParams, SimulationError, mujoco_module

Outcome = Literal["held", "slipped", "dropped"]
HELD_RISE = 0.9  # of the lift
HELD_ROTATION_DEG = 5.0
HELD_SLIP = 0.0005  # m
DROPPED_RISE = 0.5  # of the lift
DEFAULT_FORCE = 10.0  # N
SHAKE_AMPLITUDE = 0.01  # m
SHAKE_FREQUENCY = 2.0  # Hz
SHAKE_TIME = 1.0  # s
MIN_JERK_PEAK_ACC = 10.0 / math.sqrt(3.0)  # peak of s''(τ) for s = 10τ³ − 15τ⁴ + 6τ⁵


@dataclass(frozen=True)
class TrialPlan:
    """Timing of a trial (s) and what it does.

    Attributes
    ----------
    settle : the object rests on the table, the fingers back.
    ramp : the squeeze force ramps up linearly.
    squeeze_hold : the squeeze holds before the lift (the reference pose is taken at its end).
    lift_time : the hand rises by ``lift`` (minimum jerk).
    hold : the hand holds at the top.
    lift : lift height (m).
    record_every : steps between recorded samples.
    shake_amplitude : after the hold the hand shakes vertically by ± this (m; 0: no shake),
    shake_frequency : at this frequency (Hz),
    shake_time : for this long (s, rounded to whole cycles so the hand ends where it began),
    shake_hold : then holds still for this long before the outcome is read.
    """

    settle: float = 0.1
    ramp: float = 0.1
    squeeze_hold: float = 0.15
    lift_time: float = 0.4
    hold: float = 0.35
    lift: float = 0.05
    record_every: int = 5
    shake_amplitude: float = 0.0
    shake_frequency: float = SHAKE_FREQUENCY
    shake_time: float = SHAKE_TIME
    shake_hold: float = 0.2

    def __post_init__(self) -> None:
        for name in ("settle", "ramp", "squeeze_hold", "hold", "shake_amplitude", "shake_hold"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {v!r}")
        for name in ("lift_time", "lift", "shake_frequency", "shake_time"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")

    @property
    def lift_start(self) -> float:
        return self.settle + self.ramp + self.squeeze_hold

    @property
    def shaking(self) -> bool:
        return self.shake_amplitude > 0

    @property
    def shake_start(self) -> float:
        return self.lift_start + self.lift_time + self.hold

    @property
    def shake_cycles(self) -> int:
        return max(1, round(self.shake_time * self.shake_frequency))

    @property
    def shake_duration(self) -> float:
        """The shake's length (s): whole cycles."""
        return self.shake_cycles / self.shake_frequency if self.shaking else 0.0

    @property
    def duration(self) -> float:
        return self.shake_start + (self.shake_duration + self.shake_hold if self.shaking else 0.0)

    @property
    def peak_acceleration(self) -> float:
        """The hand's largest vertical acceleration (m/s²): the lift's, 10/√3 h/T² for minimum
        jerk, or the shake's, A (2π f)²."""
        lift = MIN_JERK_PEAK_ACC * self.lift / self.lift_time**2
        shake = self.shake_amplitude * (2.0 * math.pi * self.shake_frequency) ** 2 if self.shaking else 0.0
        return max(lift, shake)

    def with_shake(self, amplitude: float = SHAKE_AMPLITUDE, frequency: float = SHAKE_FREQUENCY,
                   time: float = SHAKE_TIME) -> TrialPlan:  # fmt: skip
        """This plan with a vertical shake after the hold (default ±10 mm at 2 Hz for 1 s)."""
        return replace(self, shake_amplitude=amplitude, shake_frequency=frequency, shake_time=time)


@dataclass(frozen=True, eq=False)
class TrialResult:
    """What a trial did.

    Attributes
    ----------
    outcome : "held", "slipped" or "dropped".
    held : outcome == "held".
    S : the grasp's friction function S (inf if infeasible).
    mu, force : finger friction and squeeze force (N).
    predicted_hold : Blake's first-order test, S < μ.
    rise, rotation, slip : at the end: rise (m), rotation from the start (rad) and contact slip
        per finger (2,) (m): how far each finger's contact point lies from the grasp point over
        the object's surface (its tangential part; the soft contacts' give while the hand
        accelerates, ~0.3 mm, recovers and is not counted).
    t : (k,) sample times (s).
    pose : (k, 7) object pose x, y, z, qw, qx, qy, qz in the contour frame (z up from the table).
    rise_t, rotation_t : (k,) rise and rotation over time.
    slip_t : (k, 2) contact slip per finger over time (zero before the squeeze has settled).
    penetration : deepest finger penetration at the end of the squeeze (m).
    touching : (2,) whether each finger still touches the object at the end.
    plan : the trial's timing (its shake, if any).
    lift_outcome : with a shake, the outcome at its start (the lift alone); else None.
    """

    outcome: Outcome
    S: float
    mu: float
    force: float
    predicted_hold: bool
    rise: float
    rotation: float
    slip: FloatArray
    t: FloatArray
    pose: FloatArray
    rise_t: FloatArray
    rotation_t: FloatArray
    slip_t: FloatArray
    penetration: float
    touching: tuple[bool, bool]
    plan: TrialPlan
    lift_outcome: Outcome | None = None

    @property
    def held(self) -> bool:
        return self.outcome == "held"

    def to_dict(self) -> dict[str, object]:
        """The ``graspcore simulate`` JSON (lengths in mm where the key says so)."""
        return {
            "held": self.held,
            "outcome": self.outcome,
            "S": float(self.S) if math.isfinite(self.S) else None,
            "mu": self.mu,
            "force": self.force,
            "predicted_hold": self.predicted_hold,
            "rise_mm": float(self.rise * 1e3),
            "rotation_deg": float(math.degrees(self.rotation)),
            "slip_mm": [float(x * 1e3) for x in self.slip],
            "penetration_mm": float(self.penetration * 1e3),
            "touching": list(self.touching),
            "shake": (
                {
                    "amplitude_mm": self.plan.shake_amplitude * 1e3,
                    "frequency_hz": self.plan.shake_frequency,
                    "duration_s": self.plan.shake_duration,
                    "lift_outcome": self.lift_outcome,
                }
                if self.plan.shaking
                else None
            ),
            "t": [round(float(x), 6) for x in self.t],
            "object_pose": [[round(float(v), 9) for v in row] for row in self.pose],
        }


def finger_contacts(gm: SimulatedModel) -> tuple[bool, ...]:
    """Whether each finger touches an object piece now."""
    d = gm.data
    n = d.ncon
    if n == 0:
        return (False,) * len(gm.geom_contacts)
    g = np.asarray(d.contact.geom[:n])
    pieces = np.isin(g, gm.geom_pieces)
    out = []
    for f in gm.geom_contacts:
        hit = (np.isin(g[:, 0], f) & pieces[:, 1]) | (np.isin(g[:, 1], f) & pieces[:, 0])
        out.append(bool(hit.any()))
    return tuple(out)


def _penetration(gm: SimulatedModel) -> float:
    d = gm.data
    n = d.ncon
    if n == 0:
        return 0.0
    g = np.asarray(d.contact.geom[:n])
    fing = np.isin(g, np.concatenate(gm.geom_contacts)).any(axis=1)
    dist = np.asarray(d.contact.dist[:n])[fing]
    return float(max(0.0, -dist.min())) if dist.size else 0.0


def trial_controls(plan: TrialPlan, force: float, dt: float) -> FloatArray:
    """Controls of every step, shape (k, 3): the two squeeze forces (N) and the hand's height
    target (m). The force ramps linearly; the lift follows a minimum-jerk profile."""
    n = round(plan.duration / dt)
    t = np.arange(1, n + 1) * dt  # the control applied during the step that ends at t
    t0 = t - dt
    ramp = np.clip((t0 - plan.settle) / plan.ramp, 0.0, 1.0) if plan.ramp > 0 else (t0 >= plan.settle) * 1.0
    tau = np.clip((t0 - plan.lift_start) / plan.lift_time, 0.0, 1.0)
    out = np.empty((n, 3))
    out[:, 0] = out[:, 1] = force * ramp
    out[:, 2] = plan.lift * tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    if plan.shaking:
        ts = t0 - plan.shake_start
        on = (ts >= 0) & (ts < plan.shake_duration)
        out[on, 2] += plan.shake_amplitude * np.sin(2.0 * math.pi * plan.shake_frequency * ts[on])
    return out


def _outcome(rise: float, rotation: float, slip: FloatArray, lift: float) -> Outcome:
    if rise >= HELD_RISE * lift and rotation < math.radians(HELD_ROTATION_DEG) and np.all(slip < HELD_SLIP):
        return "held"
    return "dropped" if rise < DROPPED_RISE * lift else "slipped"


def _quat_matrices(q: FloatArray) -> FloatArray:
    """Rotation matrices (k, 3, 3) of unit quaternions (k, 4) (w, x, y, z)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def run_trial(
    gm: GraspModel,
    grasp: Grasp,
    mu: float,
    force: float = DEFAULT_FORCE,
    plan: TrialPlan | None = None,
    carry: FloatArray | None = None,
) -> TrialResult:
    """Simulate one grasp on the built model ``gm`` (see the module docstring).

    The whole trial is one open-loop ``mujoco.rollout`` (every step in C); the figures are
    read from the states afterwards.

    With ``carry`` (k, 3), after the hold the hand moves horizontally, one row per time step:
    its offset along its own initial x and y axes (m) and its turn about the vertical through
    its centre (rad), from (0, 0, 0); then it holds still at the last row for ``plan.hold``. The
    outcome is read at the end; the rotation is the object's relative to the hand and the slip
    is measured on the moving fingers. ``gm`` must have the carry joints (``build_model(...,
    carry=True)``) and the plan no shake.

    Parameters
    ----------
    gm : a model of the grasp's contour (reused: the grasp is set in place).
    grasp : the grasp (finger 1 at ``grasp.u[0]``).
    mu : Coulomb friction at the finger contacts.
    force : squeeze force of each finger (N).
    plan : the trial's timing and lift.

    Raises
    ------
    SimulationError
        If the simulation diverged (MuJoCo warned of NaN, infinite or huge values): it would
        otherwise restart from the initial state and read as "dropped".
    """
    if not (math.isfinite(force) and force > 0):
        raise ValueError(f"the squeeze force must be a positive number of newtons, got {force!r}")
    plan = plan if plan is not None else TrialPlan()
    if carry is not None and (not gm.carry or plan.shaking):
        raise ValueError("a carry needs a model with the carry joints (build_model(..., carry=True)) and no shake")
    st = gm.set_grasp(grasp, mu)
    normals = np.asarray(grasp.normals, dtype=np.float64)
    meas = simulate_setup(gm, st.axis, st.hand, st.touch, st.contacts, normals, gm.joint_slides, (1.0, -1.0),
                          force, plan, carry)  # fmt: skip
    s = float(grasp.friction)
    return TrialResult(
        outcome=meas.outcome,
        S=s,
        mu=float(mu),
        force=float(force),
        predicted_hold=bool(grasp.feasible and s < mu),
        rise=meas.rise,
        rotation=meas.rotation,
        slip=meas.slip,
        t=meas.t,
        pose=meas.pose,
        rise_t=meas.rise_t,
        rotation_t=meas.rotation_t,
        slip_t=meas.slip_t,
        penetration=meas.penetration,
        touching=(meas.touching[0], meas.touching[1]),
        plan=plan,
        lift_outcome=meas.lift_outcome,
    )


class SimulatedModel(Protocol):
    """What :func:`simulate_setup` reads of a built model (two fingers or a thumb and a pair)."""

    model: Any
    data: Any
    params: PhysicsParams
    carry: bool
    joint_lift: int
    joint_carry: list[int]
    geom_contacts: list[NDArray[np.intp]]
    geom_pieces: NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class Measured:
    """The figures of one simulated trial, for k fingers (see :class:`TrialResult`)."""

    outcome: Outcome
    rise: float
    rotation: float
    slip: FloatArray
    t: FloatArray
    pose: FloatArray
    rise_t: FloatArray
    rotation_t: FloatArray
    slip_t: FloatArray
    penetration: float
    touching: tuple[bool, ...]
    lift_outcome: Outcome | None


def simulate_setup(
    gm: SimulatedModel,
    axis: FloatArray,
    hand: FloatArray,
    touch: FloatArray,
    contacts: FloatArray,
    normals: FloatArray,
    slides: list[int],
    signs: tuple[float, ...],
    force: float,
    plan: TrialPlan,
    carry: FloatArray | None = None,
    slip_from_squeeze: bool = False,
) -> Measured:
    """Run the trial on a model whose grasp is already set (see :func:`run_trial`).

    Parameters
    ----------
    axis : (2,) the unit squeeze direction (of the fingers whose sign is +1).
    hand : (2,) the hand's position.
    touch, contacts, normals : (k, 2) each finger's body position when touching, its grasp point
        and the outward normal there.
    slides : (k,) the slide joint that carries each finger (one joint may carry several).
    signs : (k,) +1 for a finger squeezing along ``axis``, -1 against it.
    force : the squeeze force of each actuator (N); the model's first two actuators squeeze.
    slip_from_squeeze : measure each contact's slip from where it sits at the end of the squeeze
        (the lift's start) instead of from its grasp point.
    """
    mujoco = mujoco_module()
    rollout = mujoco_module("mujoco.rollout")

    k_f = len(slides)
    m, d = gm.model, gm.data
    dt = float(m.opt.timestep)
    ctrl = trial_controls(plan, force, dt)
    if gm.carry:
        ctrl = np.column_stack([ctrl, np.zeros((ctrl.shape[0], 3))])
    if carry is not None:
        path = np.asarray(carry, dtype=np.float64).reshape(-1, 3)
        tail = np.vstack([path, np.tile(path[-1], (round(plan.hold / dt), 1))])
        more = np.column_stack([np.full((tail.shape[0], 2), force), np.full(tail.shape[0], plan.lift), tail])
        ctrl = np.vstack([ctrl, more])
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    states, _ = rollout.rollout(m, d, state0, ctrl[None], skip_checks=False)
    states = np.asarray(states)[0]
    bad = [w for w in _UNSTABLE if int(d.warning[int(getattr(mujoco.mjtWarning, f"mjWARN_BAD{w}"))].number)]
    if bad or not np.all(np.isfinite(states)):
        # MuJoCo resets a diverged state to the start: that would read as "dropped"
        what = ", ".join(bad) if bad else "the state"
        raise SimulationError(f"the simulation diverged (NaN, infinite or huge values in {what})")
    qpos = np.concatenate([state0[None, 1 : 1 + m.nq], states[:, 1 : 1 + m.nq]])  # (k + 1, nq)
    n = ctrl.shape[0]
    k_ref = round(plan.lift_start / dt)
    every = max(1, int(plan.record_every))
    k_shake = round(plan.shake_start / dt)
    idx = np.unique(np.r_[np.arange(0, n + 1, every), k_ref, min(k_shake, n), n])
    q = qpos[idx]
    tt = idx * dt
    a_obj = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "object")])
    pose = q[:, a_obj : a_obj + 7]
    # fingers in the world: hand position + lift + slide along each finger's axis (no rotation)
    h = 0.5 * gm.params.thickness
    lift = q[:, int(m.jnt_qposadr[gm.joint_lift])]
    axis3 = np.array([axis[0], axis[1], 0.0])
    rot = _quat_matrices(pose[:, 3:])
    contacts3 = np.c_[contacts, np.full(k_f, h)]
    nrm3 = np.c_[normals, np.zeros(k_f)]
    # carried: the hand's horizontal offset (its own initial axes, turned into the contour frame)
    # and its turn about its centre; none without the carry joints
    cq = np.stack([q[:, int(m.jnt_qposadr[j])] for j in gm.joint_carry], axis=1) if gm.carry else None
    hand0 = np.array([hand[0], hand[1], 0.0])
    slip_t = np.zeros((tt.size, k_f))
    for i, sign in enumerate(signs):
        slide = q[:, int(m.jnt_qposadr[slides[i]])]
        # the finger point that touches the grasp point when the finger is at its touching position
        touching = np.array([touch[i, 0], touch[i, 1], h])
        point = (
            touching[None, :]
            + (slide - gm.params.gap)[:, None] * (sign * axis3)[None, :]
            + lift[:, None] * np.array([0.0, 0.0, 1.0])
            + (contacts3[i] - touching)[None, :]
        )
        if cq is not None:
            point = _carried(point, hand0, axis, cq)
        local = np.einsum("kji,kj->ki", rot, point - pose[:, :3])  # R^T (p - x)
        diff = local - contacts3[i]
        tangential = diff - (diff @ nrm3[i])[:, None] * nrm3[i][None, :]
        if slip_from_squeeze:
            tangential = tangential - tangential[int(np.searchsorted(idx, k_ref))]
        slip_t[:, i] = np.sqrt(np.einsum("ki,ki->k", tangential, tangential))
    slip_t[tt < plan.lift_start - 1e-12] = 0.0
    rise_t = pose[:, 2] - pose[0, 2]
    w = pose[:, 3]
    if cq is not None:  # the object's turn relative to the hand's: the w of conj(q_hand) ⊗ q_object
        w = np.cos(0.5 * cq[:, 2]) * pose[:, 3] + np.sin(0.5 * cq[:, 2]) * pose[:, 6]
    rot_t = 2.0 * np.arccos(np.clip(np.abs(w), 0.0, 1.0))
    # contacts and penetration at the end of the squeeze and at the end
    penetration = _state_penetration(gm, states[k_ref - 1], spec)
    _set_state(gm, states[-1], spec)
    touching_end = finger_contacts(gm)
    rise = float(rise_t[-1])
    rotation = float(rot_t[-1])
    slip = slip_t[-1].copy()
    outcome = _outcome(rise, rotation, slip, plan.lift)
    lift_outcome: Outcome | None = None
    if plan.shaking:
        j = int(np.searchsorted(idx, k_shake))
        lift_outcome = _outcome(float(rise_t[j]), float(rot_t[j]), slip_t[j], plan.lift)
    return Measured(
        outcome=outcome,
        rise=rise,
        rotation=rotation,
        slip=slip,
        t=tt,
        pose=pose.copy(),
        rise_t=rise_t,
        rotation_t=rot_t,
        slip_t=slip_t,
        penetration=penetration,
        touching=touching_end,
        lift_outcome=lift_outcome,
    )


def _carried(point: FloatArray, hand: FloatArray, axis: FloatArray, cq: FloatArray) -> FloatArray:
    """Points (k, 3) fixed to the hand, moved by the carry joints ``cq`` (k, 3): the offset along
    the hand's initial axes (its x along ``axis``) and the turn about its centre ``hand``."""
    c0, s0 = float(axis[0]), float(axis[1])
    n = math.hypot(c0, s0)
    c0, s0 = c0 / n, s0 / n
    shift = np.stack([c0 * cq[:, 0] - s0 * cq[:, 1], s0 * cq[:, 0] + c0 * cq[:, 1], np.zeros(cq.shape[0])], axis=1)
    rel = point - hand
    ct, sn = np.cos(cq[:, 2]), np.sin(cq[:, 2])
    turned = np.stack([ct * rel[:, 0] - sn * rel[:, 1], sn * rel[:, 0] + ct * rel[:, 1], rel[:, 2]], axis=1)
    return hand + shift + turned


_UNSTABLE = ("QACC", "QVEL", "QPOS", "CTRL")  # MuJoCo's warnings of an unstable simulation


def _set_state(gm: SimulatedModel, state: FloatArray, spec: int) -> None:
    mujoco = mujoco_module()

    mujoco.mj_setState(gm.model, gm.data, state, spec)
    mujoco.mj_forward(gm.model, gm.data)


def _state_penetration(gm: SimulatedModel, state: FloatArray, spec: int) -> float:
    _set_state(gm, state, spec)
    return _penetration(gm)


def least_holding_force(
    gm: GraspModel,
    grasp: Grasp,
    mu: float,
    lo: float = 0.25,
    hi: float = 100.0,
    rel_tol: float = 0.05,
    plan: TrialPlan | None = None,
) -> float:
    """The least squeeze force (N) that holds ``grasp`` at ``mu``, by bisection on ``[lo, hi]``.

    Returns inf if even ``hi`` does not hold, ``lo`` if ``lo`` already holds. Assumes holding
    is monotone in the force (a firmer squeeze never drops a grasp that a lighter one held).
    """
    if not run_trial(gm, grasp, mu, hi, plan).held:
        return math.inf
    if run_trial(gm, grasp, mu, lo, plan).held:
        return lo
    a, b = lo, hi
    while b - a > rel_tol * b:
        mid = math.sqrt(a * b)
        if run_trial(gm, grasp, mu, mid, plan).held:
            b = mid
        else:
            a = mid
    return b
