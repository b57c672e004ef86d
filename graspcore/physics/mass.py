"""Mass properties of an extruded outline, exactly from its curve (Green's theorem).

The object is the contour extruded to a slab of ``thickness`` with uniform ``density``. Its
area moments are line integrals around the outline (``docs/MATH.md``, "Physics"):

    A   = ½ ∮ (x dy − y dx)        ∫x dA  = ½ ∮ x² dy      ∫y dA  = −½ ∮ y² dx
    ∫x² dA = ⅓ ∮ x³ dy             ∫y² dA = −⅓ ∮ y³ dx     ∫xy dA = ½ ∮ x² y dy

On a B-spline segment of degree k each integrand is a polynomial of degree at most 4k − 1 in
the local parameter, so a 16-point Gauss–Legendre rule per segment integrates it exactly (k ≤ 7).
On a polygon the same integrals have the classical closed forms (:func:`polygon_moments`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from graspcore._types import FloatArray
from graspcore.contour import Contour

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


def contour_moments(contour: Contour) -> AreaMoments:
    """Exact area moments of the region a contour encloses (Gauss–Legendre on each piece: exact
    for polynomial pieces of degree k ≤ 7, to round-off for arcs)."""
    n = contour.n_pieces  # piece i spans u in [i/n, (i+1)/n); a B-spline's pieces are its segments
    t = 0.5 * (_GL16_NODES + 1.0)
    w = 0.5 * _GL16_WEIGHTS
    u = (np.arange(n)[:, None] + t[None, :]).ravel() / n
    r, r1 = contour.derivatives(u, order=1)
    ww = np.tile(w, n) / n  # du = dt / n; r1 is dr/du
    x, y = r[:, 0], r[:, 1]
    dx, dy = r1[:, 0] * ww, r1[:, 1] * ww
    area = 0.5 * float(np.sum(x * dy - y * dx))
    first = np.array([0.5 * np.sum(x * x * dy), -0.5 * np.sum(y * y * dx)])
    second = np.array([np.sum(x**3 * dy) / 3.0, -np.sum(y**3 * dx) / 3.0, 0.5 * np.sum(x * x * y * dy)])
    return AreaMoments(area=area, first=first, second=second)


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
