"""The seed systems of MATH.md in polynomial form, for balls and duals alike.

Each finger i has r_i, r_i', r_i'' (and r_i''' through duals) in the knot coordinate g; with
w = r_2 - r_1, N_i = (y_i', -x_i') (the outward normal times the speed), v_i = |r_i'| and
c_i = r_i' x r_i'' (so κ_i = c_i / v_i³), every field of MATH.md is a positive multiple of a
polynomial in these (MATH.md, "Certified seeds"):

- type 1: F1 = w · r_1', F2 = w · r_2' (sin β_i times l v_i, up to sign);
- 2a: r_1' x r_2' (= N_1 x N_2) and the critical polynomial G;
- 2s: X1 Y2 + Y1 X2 (l² v1 v2 sin(α1 - α2)) and G;

with X1 = (-N_1) x w, Y1 = (-N_1) · w (l v1 sin β1, l v1 cos β1), X2 = N_2 x w, Y2 = N_2 · w,
and G = -(c1 c2 w·w + c2 v1² (r_1' · w⊥) - c1 v2² (r_2' · w⊥)) = v1³ v2³ l² det J.
"""

from __future__ import annotations

from typing import Any

SYSTEMS = ("1", "2s", "2a")
# jets each system needs beyond r (type 2 reads r'', its Jacobian r''')
ORDER = {"1": 1, "2s": 2, "2a": 2}


def dot(a: Any, b: Any) -> Any:
    return a[0] * b[0] + a[1] * b[1]


def cross(a: Any, b: Any) -> Any:
    return a[0] * b[1] - a[1] * b[0]


def angles(j1: Any, j2: Any) -> tuple[Any, Any, Any, Any]:
    """(X1, Y1, X2, Y2): l v_i sin β_i and l v_i cos β_i of both fingers."""
    w = (j2[0][0] - j1[0][0], j2[0][1] - j1[0][1])
    mn1 = (-j1[1][1], j1[1][0])  # -N_1 = r_1' turned by +90°
    n2 = (j2[1][1], -j2[1][0])
    return cross(mn1, w), dot(mn1, w), cross(n2, w), dot(n2, w)


def critical(j1: Any, j2: Any) -> Any:
    w = (j2[0][0] - j1[0][0], j2[0][1] - j1[0][1])
    wp = (-w[1], w[0])
    d1, d2 = j1[1], j2[1]
    c1, c2 = cross(d1, j1[2]), cross(d2, j2[2])
    return -(c1 * c2 * dot(w, w) + c2 * dot(d1, d1) * dot(d1, wp) - c1 * dot(d2, d2) * dot(d2, wp))


def system(name: str, j1: Any, j2: Any) -> tuple[Any, Any]:
    """The two fields of seed system ``name`` at fingers with jets ``j1``, ``j2``
    (sequences r, r', r'', ... of 2-vectors of balls or duals)."""
    if name == "1":
        w = (j2[0][0] - j1[0][0], j2[0][1] - j1[0][1])
        return dot(w, j1[1]), dot(w, j2[1])
    if name == "2a":
        return cross(j1[1], j2[1]), critical(j1, j2)
    if name == "2s":
        x1, y1, x2, y2 = angles(j1, j2)
        return x1 * y2 + y1 * x2, critical(j1, j2)
    raise ValueError(f"unknown seed system {name!r}")
