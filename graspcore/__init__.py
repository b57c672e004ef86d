"""graspcore: exact analysis of the configuration space of two-finger planar grasps.

The public API, re-exported here: contours (:class:`Contour`, :func:`fit_points`), grasps
(:func:`evaluate_grasp`), the C-space map (:func:`friction_map`), and the one-call analysis
(:func:`analyze`, returning an immutable :class:`Analysis`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from graspcore.analysis import Analysis, analyze
    from graspcore.contour import Contour, FitResult, Frame, fit_points
    from graspcore.cspace import CSpaceMap, friction_map
    from graspcore.curves import CurveSets
    from graspcore.errors import ContourError
    from graspcore.grasp import Grasp, evaluate_grasp, grasp_at_s
    from graspcore.jaws import JawProfile, jaw_profile
    from graspcore.seeds import Seed
    from graspcore.stability import safe_interval

# Re-exports load on first use (PEP 562), so that ``graspcore --help`` and the subpackages do
# not pay for scipy and the compiled kernels they do not use.
_WHERE = {
    "Analysis": "analysis",
    "analyze": "analysis",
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
    "CSpaceMap",
    "Contour",
    "ContourError",
    "CurveSets",
    "FitResult",
    "Frame",
    "Grasp",
    "JawProfile",
    "Seed",
    "analyze",
    "evaluate_grasp",
    "fit_points",
    "friction_map",
    "grasp_at_s",
    "jaw_profile",
    "safe_interval",
]
