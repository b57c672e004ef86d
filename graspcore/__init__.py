"""graspcore: exact analysis of the configuration space of two-finger planar grasps.

The public API, re-exported here: contours (:class:`Contour`, :func:`fit_points`), grasps
(:func:`evaluate_grasp`), the C-space map (:func:`friction_map`), and the one-call analysis
(:func:`analyze`, returning an immutable :class:`Analysis`; :func:`analyze_fingers` for disc
fingers of radius R, judged at their contacts); exact piecewise outlines of lines,
arcs and Béziers (:class:`Path`, :func:`fit_outline` for samples, :func:`finger_offset` for
disc fingers) with their families of grasps (:class:`FamilySeed`, :class:`CornerSeed`) and the
parallel-jaw squeeze function (:func:`squeeze_orientations`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from graspcore.analysis import Analysis, analyze, analyze_fingers
    from graspcore.contour import Contour, FitResult, Frame, fit_points
    from graspcore.cspace import CSpaceMap, friction_map
    from graspcore.curves import CurveSets
    from graspcore.errors import ContourError
    from graspcore.families import CornerSeed, FamilySeed, finger_offset
    from graspcore.grasp import Grasp, evaluate_grasp, grasp_at_s
    from graspcore.jaws import JawProfile, jaw_profile, squeeze_orientations
    from graspcore.outline_fit import OutlineFit, fit_outline
    from graspcore.path import Arc, Bezier, Line, Path
    from graspcore.regions import MergeTree, merge_tree
    from graspcore.seeds import Seed
    from graspcore.stability import safe_interval

# Re-exports load on first use (PEP 562), so that ``graspcore --help`` and the subpackages do
# not pay for scipy and the compiled kernels they do not use.
_WHERE = {
    "MergeTree": "regions",
    "merge_tree": "regions",
    "Analysis": "analysis",
    "analyze": "analysis",
    "analyze_fingers": "analysis",
    "Contour": "contour",
    "FitResult": "contour",
    "Frame": "contour",
    "fit_points": "contour",
    "CSpaceMap": "cspace",
    "friction_map": "cspace",
    "CurveSets": "curves",
    "ContourError": "errors",
    "Grasp": "grasp",
    "evaluate_grasp": "grasp",
    "grasp_at_s": "grasp",
    "JawProfile": "jaws",
    "jaw_profile": "jaws",
    "squeeze_orientations": "jaws",
    "CornerSeed": "families",
    "FamilySeed": "families",
    "finger_offset": "families",
    "OutlineFit": "outline_fit",
    "fit_outline": "outline_fit",
    "Arc": "path",
    "Bezier": "path",
    "Line": "path",
    "Path": "path",
    "Seed": "seeds",
    "safe_interval": "stability",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        value = getattr(importlib.import_module(f"graspcore.{_WHERE[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'graspcore' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "Analysis",
    "Arc",
    "Bezier",
    "CSpaceMap",
    "Contour",
    "ContourError",
    "CornerSeed",
    "CurveSets",
    "FamilySeed",
    "FitResult",
    "Frame",
    "Grasp",
    "JawProfile",
    "Line",
    "MergeTree",
    "OutlineFit",
    "Path",
    "Seed",
    "analyze",
    "analyze_fingers",
    "evaluate_grasp",
    "finger_offset",
    "fit_outline",
    "fit_points",
    "friction_map",
    "grasp_at_s",
    "jaw_profile",
    "merge_tree",
    "safe_interval",
    "squeeze_orientations",
]
