"""Mirror symmetries of a uniform periodic B-spline, and the line of mirror pairs on the
torus along which the 2s system vanishes (MATH.md, "Certified seeds", "Mirror symmetry").

If the control points satisfy P_{(k - i) mod n} = σ(P_i) for a reflection σ, then, with the
uniform basis' symmetry w_m(t) = w_{deg - m}(1 - t), σ(r(g)) = r(c - g) with c = k - deg + 1:
the finger pairs (r(g), σ(r(g))) are the line g1 + g2 = c (mod n) of the torus. The map
(g1, g2) -> (c - g2, c - g1) (mirror and swap the fingers) fixes that line pointwise; the
symmetric field is odd under it and vanishes identically on the line (α1 = α2; measured
~1e-24 against ~1e-9 half a span off it on the screwdriver), G is even, so its derivative
across the line is 0 there. The 2s roots on the line are the zeros of G along it, and J there
is [[0, ∂f1/∂ν], [∂G/∂τ, 0]] (ν across, τ along): a box where those enclosures hold 0 cannot
be isolated by Krawczyk on (f1, G); :mod:`graspcore.certify.mirror` proves such roots (and
regions free of roots) by the mirror lemmas instead.
"""

from __future__ import annotations

import numpy as np

from graspcore.contour import Contour

TOL = 1e-12  # of the size: control points this close to their mirror images are symmetric


def mirror_lines(contour: Contour) -> list[float]:
    """The constants c (in the knot coordinate g = n u) of the contour's mirror-pair lines
    g1 + g2 = c (mod n), one per mirror symmetry of its control polygon (none: [])."""
    if contour.control_points is None:
        return []
    pts = np.asarray(contour.control_points, dtype=np.float64)
    n, size = len(pts), float(contour.size)
    out = []
    for k in range(n):
        q = pts[(k - np.arange(n)) % n]
        d = pts - q
        big = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
        if float(np.hypot(*d[big])) <= TOL * size:
            continue  # P_i = P_{k-i} throughout: not a reflection
        nrm = d[big] / np.hypot(*d[big])
        mid = 0.5 * (pts + q)
        # every P_i - P_{k-i} along the axis' normal, every midpoint on the axis
        off = np.abs(d[:, 0] * nrm[1] - d[:, 1] * nrm[0])
        on_axis = np.abs((mid - mid.mean(axis=0)) @ nrm)
        if max(float(off.max()), float(on_axis.max())) > TOL * size:
            continue
        c = float(k - contour.degree + 1)
        g = np.array([0.3183, 1.7071, 0.5 * n + 0.4142])
        centre = mid.mean(axis=0)
        r = contour.point(np.mod(g / n, 1.0))
        mirrored = r - 2.0 * ((r - centre) @ nrm)[:, None] * nrm
        if float(np.max(np.abs(mirrored - contour.point(np.mod((c - g) / n, 1.0))))) <= 1e-9 * size:
            out.append(c % n)
    return out


def meets_line(box: tuple[float, float, float, float], c: float, n: int) -> bool:
    """The g box [p0, p1] x [q0, q1] meets the line p + q = c (mod n)."""
    lo, hi = box[0] + box[2], box[1] + box[3]
    return any(lo <= c + t * n <= hi for t in range(int(np.floor((lo - c) / n)), int(np.ceil((hi - c) / n)) + 1))


def knot_point(box: tuple[float, float, float, float], c: float, n: int) -> tuple[int, int] | None:
    """A point (j, k) of whole knots on the line p + q = c (mod n) inside the g box, if any."""
    p0, p1, q0, q1 = box
    for j in range(int(np.ceil(p0)), int(np.floor(p1)) + 1):
        for k in range(int(np.ceil(q0)), int(np.floor(q1)) + 1):
            if (j + k - c) % n == 0:
                return (j, k)
    return None
