"""The parallel-jaw gripper's C-space: the anti-symmetry set on the convex hull.

Plates perpendicular to the closing direction ``e(θ) = (cos θ, sin θ)`` touch the contour at
its support points ``argmax e·r`` (finger 1, outward normal e) and ``argmin e·r`` (finger 2,
normal -e). One jaw angle θ ∈ [0, π) is one grasp; S(θ) is the friction that grasp needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from graspcore.contour import Contour
from graspcore.grasp import fields_at

FloatArray = NDArray[np.floating[Any]]


@dataclass(frozen=True, eq=False)
class JawProfile:
    """S and jaw opening against jaw angle.

    Attributes
    ----------
    theta : (m,) jaw angles in [0, π).
    width : (m,) jaw opening e·(r1 - r2).
    friction : (m,) S of the grasp at each angle.
    u : (m, 2) spline parameters of the two contacts.
    points : (m, 2, 2) contact points.
    """

    theta: FloatArray
    width: FloatArray
    friction: FloatArray
    u: FloatArray
    points: FloatArray

    def stability(self) -> list[tuple[float, str]]:
        """Squeeze stability at the local extrema of the opening: a minimum of the width is
        stable for closing jaws, a maximum unstable. Returns ``(theta, class)`` pairs."""
        w = self.width
        out = []
        for i in range(w.size):
            a, b, c = w[i - 1], w[i], w[(i + 1) % w.size]
            if b < a and b <= c:
                out.append((float(self.theta[i]), "stable"))
            elif b > a and b >= c:
                out.append((float(self.theta[i]), "unstable"))
        return out

    def type1_starts(self) -> FloatArray:
        """Contact parameters (m, 2) at the local minima of S(θ): starts for hull type 1 seeds."""
        f = self.friction
        is_min = (f <= np.roll(f, 1)) & (f <= np.roll(f, -1)) & np.isfinite(f)
        return self.u[is_min]


def jaw_profile(contour: Contour, m: int = 180) -> JawProfile:
    """Sample the parallel-jaw C-space at ``m`` jaw angles (see module docstring)."""
    theta = np.arange(m) * (np.pi / m)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    h, u_both, p_both = contour.support_points(np.concatenate([e, -e]))
    h_plus, h_minus = h[:m], h[m:]
    u_plus, u_minus = u_both[:m], u_both[m:]
    pf = fields_at(contour, u_plus, u_minus)
    pts = np.stack([p_both[:m], p_both[m:]], axis=1)
    return JawProfile(
        theta=theta,
        width=h_plus + h_minus,
        friction=pf.friction,
        u=np.stack([u_plus, u_minus], axis=1),
        points=pts,
    )
