"""Three fingers: a thumb against a pair (MATH.md, "Three fingers").

The thumb at arc length s1 and a pair of fingers at s2 ± d/2 share the two-finger C-space
torus; :func:`three_map` gives μ*, the least friction that closes the grasp, on a grid
(compiled), :func:`mu_star` one grasp from its contacts (numpy, the reference).
"""

from __future__ import annotations

from graspcore.three.grid import ThreeMap, mu_star_at, three_map, thumb_pair_contacts
from graspcore.three.mu import ThreeContacts, mu_star
from graspcore.three.seeds import SpacingTrace, ThreeSeed, three_seeds, trace_spacing

__all__ = [
    "SpacingTrace",
    "ThreeContacts",
    "ThreeMap",
    "ThreeSeed",
    "mu_star",
    "mu_star_at",
    "three_map",
    "three_seeds",
    "thumb_pair_contacts",
    "trace_spacing",
]
