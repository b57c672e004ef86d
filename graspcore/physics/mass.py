"""Mass properties of an extruded outline, exactly from its curve (Green's theorem).

The object is the contour extruded to a slab of ``thickness`` with uniform ``density``. Its
area moments are line integrals around the outline (``docs/MATH.md``, "Physics"):

    A   = ½ ∮ (x dy − y dx)        ∫x dA  = ½ ∮ x² dy      ∫y dA  = −½ ∮ y² dx
    ∫x² dA = ⅓ ∮ x³ dy             ∫y² dA = −⅓ ∮ y³ dx     ∫xy dA = ½ ∮ x² y dy

The integrals run over the contour's piece table, one path for B-splines and piecewise
outlines: on a POLY piece of degree k each integrand is a polynomial of degree at most 4k − 1 in
the local parameter, so a 16-point Gauss–Legendre rule per piece integrates it exactly (k ≤ 7);
on an ARC piece it is a trigonometric polynomial of degree at most 4, integrated in closed form.
On a polygon the same integrals have the classical closed forms (:func:`polygon_moments`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore import pieces as _pieces
from graspcore._types import FloatArray
from graspcore.contour import Contour
from graspcore.errors import ContourError

_GL16_NODES, _GL16_WEIGHTS = np.polynomial.legendre.leggauss(16)


@dataclass(frozen=True)
class AreaMoments:
    """Area moments of a planar region (contour frame, metres).

    Attributes
    ----------
    area : A (m²), positive for a counter-clockwise outline.
    first : (2,) ∫x dA, ∫y dA (m³).
    second : (3,) ∫x² dA, ∫y² dA, ∫xy dA (m⁴), about the origin.
    """

    area: float
    first: FloatArray
    second: FloatArray

    @property
    def centroid(self) -> FloatArray:
        """(2,) the area centroid."""
        return self.first / self.area


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass and inertia of the extruded slab.

    The slab occupies the outline × [0, thickness] (z up from the underside).

    Attributes
    ----------
    mass : kg.
    com : (3,) centre of mass (contour frame x, y; z = thickness / 2).
    inertia : (3, 3) inertia tensor about the centre of mass (kg m²), axes of the contour frame.
    thickness, density : the inputs (m, kg/m³).
    """

    mass: float
    com: FloatArray
    inertia: FloatArray
    thickness: float
    density: float

    def full_inertia(self) -> tuple[float, float, float, float, float, float]:
        """MuJoCo's ``fullinertia`` order: Ixx, Iyy, Izz, Ixy, Ixz, Iyz."""
        i = self.inertia
        return (float(i[0, 0]), float(i[1, 1]), float(i[2, 2]), float(i[0, 1]), float(i[0, 2]), float(i[1, 2]))


def _poly_moments(rows: FloatArray) -> FloatArray:
    """The six line integrals (A, ∫x, ∫y, ∫x², ∫y², ∫xy dA) of POLY rows (p, W), summed.

    16-point Gauss–Legendre per piece: the integrands are polynomials of degree at most
    4k − 1 in t (k ≤ 7 the piece's degree), which the rule integrates exactly.
    """
    nc = _pieces.poly_terms(rows)
    cx, cy = rows[:, 1 : 1 + nc], rows[:, 1 + nc : 1 + 2 * nc]
    t = 0.5 * (_GL16_NODES + 1.0)
    w = 0.5 * _GL16_WEIGHTS
    e = np.arange(nc)
    tp = t[:, None] ** e[None, :]  # (16, nc)
    dtp = np.zeros_like(tp)
    dtp[:, 1:] = e[1:] * t[:, None] ** (e[1:] - 1)
    x, y = cx @ tp.T, cy @ tp.T  # (p, 16)
    dx, dy = (cx @ dtp.T) * w, (cy @ dtp.T) * w
    return _integrands(x, y, dx, dy)


def _integrands(x: FloatArray, y: FloatArray, dx: FloatArray, dy: FloatArray) -> FloatArray:
    """The six Green integrals of weighted samples (dx, dy already times the rule's weights)."""
    return np.array(
        [
            0.5 * np.sum(x * dy - y * dx),
            0.5 * np.sum(x * x * dy),
            -0.5 * np.sum(y * y * dx),
            np.sum(x**3 * dy) / 3.0,
            -np.sum(y**3 * dx) / 3.0,
            0.5 * np.sum(x * x * y * dy),
        ]
    )


_ARC_SAMPLES = 16  # DFT size: exact for trigonometric polynomials of degree < 8


def _arc_moments(rows: FloatArray) -> FloatArray:
    """The six line integrals of ARC rows (a, W), summed, in closed form.

    On ``c + R (cos θ, sin θ)`` each integrand ``f(θ)`` (e.g. ``x² dy/dθ``) is a trigonometric
    polynomial of degree at most 4; its Fourier coefficients are read exactly off 16 equally
    spaced samples (a DFT), and ``∫ cos kθ``, ``∫ sin kθ`` over the sweep are closed forms.
    """
    c_x, c_y, rad = rows[:, _pieces.ARC_CX], rows[:, _pieces.ARC_CY], rows[:, _pieces.ARC_R]
    th0, dth = rows[:, _pieces.ARC_THETA0], rows[:, _pieces.ARC_DTHETA]
    q = _ARC_SAMPLES
    phi = 2.0 * np.pi * np.arange(q) / q
    cos, sin = np.cos(phi)[None, :], np.sin(phi)[None, :]
    x, y = c_x[:, None] + rad[:, None] * cos, c_y[:, None] + rad[:, None] * sin
    dx, dy = -rad[:, None] * sin, rad[:, None] * cos  # d/dθ
    f = np.stack(
        [
            0.5 * (x * dy - y * dx),
            0.5 * x * x * dy,
            -0.5 * y * y * dx,
            x**3 * dy / 3.0,
            -(y**3) * dx / 3.0,
            0.5 * x * x * y * dy,
        ]
    )  # (6, a, q)
    coef = np.fft.rfft(f, axis=2) / q  # f = Re Σ_k c_k e^{ikθ} (k > 0 doubled)
    k = np.arange(coef.shape[2])
    a_k = np.where(k == 0, 1.0, 2.0) * coef.real  # f = Σ a_k cos kθ + b_k sin kθ
    b_k = -2.0 * coef.imag
    th1 = th0 + dth
    kk = np.maximum(k, 1)[None, :]
    int_cos = np.where(k[None, :] == 0, dth[:, None], (np.sin(kk * th1[:, None]) - np.sin(kk * th0[:, None])) / kk)
    int_sin = np.where(k[None, :] == 0, 0.0, (np.cos(kk * th0[:, None]) - np.cos(kk * th1[:, None])) / kk)
    return np.sum(a_k * int_cos[None] + b_k * int_sin[None], axis=(1, 2))


def pieces_moments(pieces: FloatArray) -> AreaMoments:
    """Exact area moments of the region a piece table (:mod:`graspcore.pieces`) encloses.

    POLY rows by Gauss–Legendre per piece (exact), ARC rows in closed form; one path for
    B-splines and piecewise contours alike.

    Raises
    ------
    ContourError
        If the moments are not finite or the area is not positive (not a CCW outline).
    """
    tab = np.asarray(pieces, dtype=np.float64)
    arc = tab[:, _pieces.KIND] == _pieces.PieceKind.ARC
    total = np.zeros(6)
    if np.any(~arc):
        total += _poly_moments(tab[~arc])
    if np.any(arc):
        total += _arc_moments(tab[arc])
    if not np.all(np.isfinite(total)) or not total[0] > 0:
        raise ContourError(
            f"the outline's mass properties cannot be computed (area {total[0]:.3g} m²): "
            "it must enclose a positive area counter-clockwise"
        )
    return AreaMoments(area=float(total[0]), first=total[1:3].copy(), second=total[3:6].copy())


def contour_moments(contour: Contour) -> AreaMoments:
    """Exact area moments of the region a contour encloses (:func:`pieces_moments` of its table)."""
    return pieces_moments(contour.pieces)


def polygon_moments(points: ArrayLike) -> AreaMoments:
    """Exact area moments of a simple polygon (m, 2) (counter-clockwise gives A > 0)."""
    p = np.asarray(points, dtype=np.float64)
    x0, y0 = p[:, 0], p[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    c = x0 * y1 - x1 * y0
    area = 0.5 * float(np.sum(c))
    first = np.array([np.sum((x0 + x1) * c) / 6.0, np.sum((y0 + y1) * c) / 6.0])
    ixx = np.sum((x0 * x0 + x0 * x1 + x1 * x1) * c) / 12.0  # ∫x² dA
    iyy = np.sum((y0 * y0 + y0 * y1 + y1 * y1) * c) / 12.0  # ∫y² dA
    ixy = np.sum((x0 * y1 + 2 * x0 * y0 + 2 * x1 * y1 + x1 * y0) * c) / 24.0
    return AreaMoments(area=area, first=first, second=np.array([ixx, iyy, ixy]))


def slab_mass_properties(moments: AreaMoments, thickness: float, density: float) -> MassProperties:
    """Mass properties of the region of ``moments`` extruded to ``thickness`` (m) at ``density``
    (kg/m³).

    About the centroid: Ixx = ρh(∫y² dA − A ȳ²) + m h²/12, Iyy likewise with x,
    Izz = ρh(∫(x² + y²) dA − A |c|²), Ixy = −ρh(∫xy dA − A x̄ ȳ); Ixz = Iyz = 0 (mid-plane
    symmetry).
    """
    a = moments.area
    cx, cy = moments.centroid
    sxx = moments.second[0] - a * cx * cx  # central ∫x² dA
    syy = moments.second[1] - a * cy * cy
    sxy = moments.second[2] - a * cx * cy
    rho_h = density * thickness
    mass = rho_h * a
    slab = mass * thickness * thickness / 12.0
    inertia = np.array(
        [
            [rho_h * syy + slab, -rho_h * sxy, 0.0],
            [-rho_h * sxy, rho_h * sxx + slab, 0.0],
            [0.0, 0.0, rho_h * (sxx + syy)],
        ]
    )
    return MassProperties(
        mass=float(mass),
        com=np.array([cx, cy, 0.5 * thickness]),
        inertia=inertia,
        thickness=float(thickness),
        density=float(density),
    )


def mass_properties(contour: Contour, thickness: float, density: float) -> MassProperties:
    """Mass properties of ``contour`` extruded to ``thickness`` (m) at ``density`` (kg/m³), exact."""
    return slab_mass_properties(contour_moments(contour), thickness, density)
