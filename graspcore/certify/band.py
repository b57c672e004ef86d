"""2s seeds inside the type 2 band, proven by the mirror lemmas (MATH.md, "Certified seeds",
"Seeds in the band").

The solver leaves the band of :data:`graspcore.certify.solver.TYPE2_BAND` knot spans about the
diagonal unexamined, while the analysis reports type 2 points down to 1% of the perimeter
from it. On an exactly mirror-symmetric contour a 2s seed there may sit on a mirror-pair line
(the wedges' seed at (g1, g2) = (0.75, 61.25), 1.5 spans from the diagonal across the seam):
the mirror lemmas need no distance from the diagonal, so a region D about the seed that they
prove to hold exactly one root gives the seed its unique box. The rest of the band stays
unexamined (no claim is made there); only the reported seed is proven.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from graspcore._types import FloatArray
from graspcore.certify.mirror import MirrorLemma, Proven

REACH = 1e-9  # spans: a seed this close to a mirror line is tried (the analysis puts it on it)
HALF_WIDTHS = tuple(2.0**-k for k in range(4, 30))  # spans: regions tried about the seed, widest first


def band_seed_boxes(
    lemma: MirrorLemma, seeds: Sequence[object], held: set[int], n: int
) -> list[tuple[int, FloatArray]]:
    """For each 2s seed outside every unique box and on a mirror line: the seed's index and a
    (2, 2) g box holding it and the one root of a proven region about it, no wider than
    1e-9 spans (both finger orders: two entries per seed)."""
    out: list[tuple[int, FloatArray]] = []
    for i, sd in enumerate(seeds):
        if i in held or getattr(sd, "type", None) != "2s":
            continue
        g = np.asarray(sd.grasp.u, dtype=np.float64) * n  # type: ignore[attr-defined]
        for pair in (g, g[::-1]):
            box = _prove_about(lemma, float(pair[0]), float(pair[1]), n)
            if box is not None:
                out.append((i, box))
    return out


def _prove_about(lemma: MirrorLemma, p: float, q: float, n: int) -> FloatArray | None:
    for c in lemma.lines:
        for k in range(-1, 3):
            line = c + k * n
            if abs(p + q - line) > REACH:
                continue
            tau = (p - q) / 2
            for h in HALF_WIDTHS:
                reg = lemma.prove(line, tau - h, tau + h, h)
                if reg is not None and reg.p_lo is not None:
                    return _hull(reg, p, q)
    return None


def _hull(reg: Proven, p: float, q: float) -> FloatArray | None:
    """The root's box with the seed, or None if the seed lies outside the proven region."""
    if not reg.covers((p, p, q, q)):
        return None
    r = reg.root_box()
    box = np.array([[min(r[0], p), max(r[1], p)], [min(r[2], q), max(r[3], q)]])
    if float(np.max(box[:, 1] - box[:, 0])) > 1e-9:
        return None
    return box
