"""Exact quantities of two-finger grasps (MATH.md, "A grasp").

``pair_fields`` is the one kernel: the C-space grid, the curve refinement, the Newton solvers
and the readouts all evaluate grasps through it, so their signs cannot drift apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from graspcore import _kernels
from graspcore._types import FloatArray
from graspcore.contour import Contour, Frame

T = TypeVar("T")


def frozen_instance(cls: type[T], **fields: object) -> T:
    """An instance of the frozen dataclass ``cls`` from every one of its fields.

    The generated ``__init__`` of a frozen dataclass sets each field through
    ``object.__setattr__``: 1.9 µs for a 12-field :class:`Grasp` against 0.56 µs here, and an
    analysis builds a few hundred result objects. The caller passes all fields (tested).
    """
    return frozen_from(cls, fields)


def frozen_from(cls: type[T], fields: dict[str, object]) -> T:
    """:func:`frozen_instance` from a dict of every field, for loops over many objects (a dict
    literal, without packing keyword arguments: ~1 µs less an object)."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


@dataclass(frozen=True)
class PairFields:
    """Grasp quantities for broadcast arrays of finger pairs (all arrays share one shape).

    Attributes
    ----------
    cos_b1, sin_b1, cos_b2, sin_b2 : cosines and sines of β1 (from -n1 to d) and β2 (from
        -n2 to -d). ``alpha1 = β1``, ``alpha2 = -β2``.
    length : chord length l = |r2 - r1|.
    a1, a2 : ``t_i . d⊥`` with d⊥ = d rotated +90°.
    kappa1, kappa2 : curvatures at the fingers.
    """

    cos_b1: FloatArray
    sin_b1: FloatArray
    cos_b2: FloatArray
    sin_b2: FloatArray
    length: FloatArray
    a1: FloatArray
    a2: FloatArray
    kappa1: FloatArray
    kappa2: FloatArray
    cross_n: FloatArray
    dot_n: FloatArray

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Both fingers push into the body (cos β1 > 0 and cos β2 > 0) and l > 0."""
        return (self.cos_b1 > 0) & (self.cos_b2 > 0) & (self.length > 0)

    @property
    def alpha1(self) -> FloatArray:
        return np.arctan2(self.sin_b1, self.cos_b1)

    @property
    def alpha2(self) -> FloatArray:
        return -np.arctan2(self.sin_b2, self.cos_b2)

    @property
    def friction(self) -> FloatArray:
        """S = max(|tan α1|, |tan α2|) on feasible pairs, +inf elsewhere."""
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.abs(self.sin_b1) / self.cos_b1
            t2 = np.abs(self.sin_b2) / self.cos_b2
            s = np.maximum(t1, t2)
        return np.where(self.feasible, s, np.inf)

    @property
    def symmetry(self) -> FloatArray:
        """sin(α1 - α2): zero on the symmetry (mirror) set."""
        # α1 - α2 = β1 + β2
        return self.sin_b1 * self.cos_b2 + self.cos_b1 * self.sin_b2

    @property
    def anti_symmetry(self) -> FloatArray:
        """n1 × n2: zero on the anti-symmetry set where also n1·n2 < 0."""
        return self.cross_n

    @property
    def critical(self) -> FloatArray:
        """l² det J = -(κ1 κ2 l² + l (a1 κ2 - a2 κ1)): zero on the critical set."""
        ell = self.length
        return -(self.kappa1 * self.kappa2 * ell * ell + ell * (self.a1 * self.kappa2 - self.a2 * self.kappa1))

    def jacobian(self) -> FloatArray:
        """J = ∂(α1, α2)/∂(s1, s2), shape ``(..., 2, 2)``."""
        ell = self.length
        with np.errstate(divide="ignore", invalid="ignore"):
            j11 = -self.a1 / ell - self.kappa1
            j12 = self.a2 / ell
            j21 = self.a1 / ell
            j22 = -self.a2 / ell + self.kappa2
        return np.stack([np.stack([j11, j12], -1), np.stack([j21, j22], -1)], -2)


def pair_fields(
    f1: Frame, f2: Frame, i1: Any = slice(None), i2: Any = slice(None), contact_radius: float = 0.0
) -> PairFields:
    """Grasp quantities for finger 1 at ``f1[i1]`` and finger 2 at ``f2[i2]``.

    ``i1`` and ``i2`` index the frames and broadcast against each other, so
    ``pair_fields(f, f, idx[:, None], idx[None, :])`` is the full grid. ``contact_radius`` R > 0:
    the frames are of disc centres and the chord runs between the contacts p = r - R n, with
    a_i scaled by λ_i = 1 - R κ_i (MATH.md, "Disc fingers: S at the contact points"); the
    compiled kernels take R from the contour (:attr:`Contour.contact_radius`).
    """
    r1, t1, n1, k1 = f1.r[i1], f1.t[i1], f1.n[i1], f1.kappa[i1]
    r2, t2, n2, k2 = f2.r[i2], f2.t[i2], f2.n[i2], f2.kappa[i2]
    if contact_radius:
        r1, r2 = r1 - contact_radius * n1, r2 - contact_radius * n2
    dx = r2[..., 0] - r1[..., 0]
    dy = r2[..., 1] - r1[..., 1]
    ell = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(ell > 0, 1.0 / ell, 0.0)
    dx = dx * inv
    dy = dy * inv
    n1x, n1y, n2x, n2y = n1[..., 0], n1[..., 1], n2[..., 0], n2[..., 1]
    # cos β1 = -n1·d, sin β1 = (-n1) × d ; cos β2 = n2·d, sin β2 = (-n2) × (-d) = n2 × d
    cos_b1 = -(n1x * dx + n1y * dy)
    sin_b1 = -(n1x * dy - n1y * dx)
    cos_b2 = n2x * dx + n2y * dy
    sin_b2 = n2x * dy - n2y * dx
    # a_i = t_i · d⊥ = d × t_i
    a1 = dx * t1[..., 1] - dy * t1[..., 0]
    a2 = dx * t2[..., 1] - dy * t2[..., 0]
    if contact_radius:  # the contact moves at λ = 1 - R κ per unit length of the centre's path
        a1 = (1.0 - contact_radius * k1) * a1
        a2 = (1.0 - contact_radius * k2) * a2
    cross_n = n1x * n2y - n1y * n2x
    dot_n = n1x * n2x + n1y * n2y
    k1b, k2b = np.broadcast_arrays(k1, k2)
    return PairFields(cos_b1, sin_b1, cos_b2, sin_b2, ell, a1, a2, k1b * 1.0, k2b * 1.0, cross_n, dot_n)


def fields_at(contour: Contour, u1: ArrayLike, u2: ArrayLike) -> PairFields:
    """Grasp quantities at parameter pairs ``(u1, u2)`` (1-D arrays of equal length).

    Compiled (``_kernels.pair_fields_at``); the formulas are :func:`pair_fields`', which the
    kernel tests hold it to.
    """
    a = np.ascontiguousarray(np.atleast_1d(np.asarray(u1, dtype=np.float64)))
    b = np.ascontiguousarray(np.atleast_1d(np.asarray(u2, dtype=np.float64)))
    rows = _kernels.pair_fields_at(contour.pieces, a, b)
    return PairFields(*rows)


@dataclass(frozen=True, eq=False)
class Grasp:
    """One grasp evaluated exactly on the spline.

    Attributes
    ----------
    u, s : (2,) spline parameters and arc lengths of fingers 1 and 2.
    points : (2, 2) finger contact points.
    normals : (2, 2) outward unit normals there.
    kappa : (2,) curvatures (> 0 convex).
    length : chord length l.
    alpha : (2,) paper angles α1, α2 in radians (MATH.md signs).
    friction : S = max(|tan α1|, |tan α2|), +inf if infeasible.
    feasible : both fingers push into the body.
    jacobian : (2, 2) J = ∂(α1, α2)/∂(s1, s2).
    det_j : det J.
    centres : (2, 2) osculating-circle centres ``r - n / κ`` (NaN where κ = 0).
    """

    u: FloatArray
    s: FloatArray
    points: FloatArray
    normals: FloatArray
    kappa: FloatArray
    length: float
    alpha: FloatArray
    friction: float
    feasible: bool
    jacobian: FloatArray
    det_j: float
    centres: FloatArray

    @property
    def convex(self) -> tuple[bool, bool]:
        """Whether each finger sits at a convex point (κ > 0)."""
        return bool(self.kappa[0] > 0), bool(self.kappa[1] > 0)

    @property
    def alpha_deg(self) -> FloatArray:
        return np.degrees(self.alpha)

    def swapped(self) -> Grasp:
        """The same grasp with the finger labels exchanged.

        S and det J are unchanged; the chord reverses, so ``α' = (-α2, -α1)`` and
        ``J' = -J[::-1, ::-1]``.
        """
        jac = -self.jacobian[::-1, ::-1]
        return Grasp(
            u=self.u[::-1].copy(),
            s=self.s[::-1].copy(),
            points=self.points[::-1].copy(),
            normals=self.normals[::-1].copy(),
            kappa=self.kappa[::-1].copy(),
            length=self.length,
            alpha=-self.alpha[::-1],
            friction=self.friction,
            feasible=self.feasible,
            jacobian=jac,
            det_j=float(np.linalg.det(jac)),
            centres=self.centres[::-1].copy(),
        )


def evaluate_grasp(contour: Contour, u1: float, u2: float) -> Grasp:
    """Evaluate the grasp with fingers at spline parameters ``u1`` and ``u2``."""
    return evaluate_grasps(contour, np.array([u1]), np.array([u2]))[0]


@dataclass(frozen=True, eq=False)
class GraspArrays:
    """The fields of ``m`` grasps as stacked arrays (see :class:`Grasp` for their meaning).

    Attributes
    ----------
    u, s : (m, 2) parameters (in [0, 1)) and arc lengths.
    points, normals, centres : (m, 2, 2) per finger.
    kappa, alpha : (m, 2).
    length, friction, det_j : (m,).
    feasible : (m,) bool.
    jacobian : (m, 2, 2).
    """

    u: FloatArray
    s: FloatArray
    points: FloatArray
    normals: FloatArray
    kappa: FloatArray
    length: FloatArray
    alpha: FloatArray
    friction: FloatArray
    feasible: NDArray[np.bool_]
    jacobian: FloatArray
    det_j: FloatArray
    centres: FloatArray

    def grasps(self) -> list[Grasp]:
        """One :class:`Grasp` per row; its arrays are views of these."""
        lengths, frictions, dets = self.length.tolist(), self.friction.tolist(), self.det_j.tolist()
        feas = self.feasible.tolist()
        # list(a) makes the row views in C: half the cost of indexing a[i] in the loop
        rows = zip(
            list(self.u), list(self.s), list(self.points), list(self.normals), list(self.kappa), list(self.alpha),
            list(self.jacobian), list(self.centres), strict=True,
        )  # fmt: skip
        out = []
        for i, (u, s, pts, nrm, kap, alpha, jac, ctr) in enumerate(rows):
            g = frozen_from(
                Grasp,
                {
                    "u": u,
                    "s": s,
                    "points": pts,
                    "normals": nrm,
                    "kappa": kap,
                    "length": lengths[i],
                    "alpha": alpha,
                    "friction": frictions[i],
                    "feasible": feas[i],
                    "jacobian": jac,
                    "det_j": dets[i],
                    "centres": ctr,
                },
            )
            out.append(g)
        return out


def grasp_arrays(contour: Contour, u1: FloatArray, u2: FloatArray) -> GraspArrays:
    """The fields of the grasps at ``(u1, u2)`` (arrays of shape (m,)), compiled
    (``_kernels.grasp_readouts``, held to :func:`pair_fields` by the kernel tests)."""
    m = u1.size
    uu = np.mod(np.stack([u1, u2], axis=1).astype(np.float64), 1.0)  # (m, 2)
    fingers, pairs = _kernels.grasp_readouts(
        contour.pieces, np.ascontiguousarray(uu[:, 0]),
        np.ascontiguousarray(uu[:, 1]),
    )  # fmt: skip
    return GraspArrays(
        u=uu,
        s=contour.s_of_u(uu.ravel()).reshape(m, 2),
        points=fingers[:, :, 0:2],
        normals=fingers[:, :, 2:4],
        kappa=fingers[:, :, 4],
        length=pairs[:, 0],
        alpha=pairs[:, 1:3],
        friction=pairs[:, 3],
        feasible=pairs[:, 4] > 0,
        jacobian=pairs[:, 5:9].reshape(m, 2, 2),
        det_j=pairs[:, 9],
        centres=fingers[:, :, 5:7],
    )


def evaluate_grasps(contour: Contour, u1: FloatArray, u2: FloatArray) -> list[Grasp]:
    """:func:`evaluate_grasp` for many pairs at once (arrays of shape (m,))."""
    if u1.size == 0:
        return []
    return grasp_arrays(contour, u1, u2).grasps()


def grasp_at_s(contour: Contour, s1: float, s2: float) -> Grasp:
    """Evaluate the grasp with fingers at arc lengths ``s1`` and ``s2``."""
    u = contour.u_of_s(np.array([s1, s2]))
    return evaluate_grasp(contour, float(u[0]), float(u[1]))


def wrap_angle(x: float) -> float:
    """Angle wrapped to (-π, π]."""
    y = math.remainder(x, 2 * math.pi)
    return math.pi if y == -math.pi else y
