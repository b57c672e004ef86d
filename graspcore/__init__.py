"""graspcore: exact analysis of the configuration space of two-finger planar grasps.

The public API, re-exported here: contours (:class:`Contour`, :func:`fit_points`), grasps
(:func:`evaluate_grasp`), the C-space map (:func:`friction_map`), and the one-call analysis
(:func:`analyze`, returning an immutable :class:`Analysis`).
"""

from graspcore.analysis import Analysis, analyze
from graspcore.contour import Contour, FitResult, Frame, fit_points
from graspcore.cspace import CSpaceMap, friction_map
from graspcore.curves import CurveSets
from graspcore.errors import ContourError
from graspcore.grasp import Grasp, evaluate_grasp, grasp_at_s
from graspcore.jaws import JawProfile, jaw_profile
from graspcore.regions import MergeTree, merge_tree
from graspcore.seeds import Seed
from graspcore.stability import safe_interval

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
    "MergeTree",
    "Seed",
    "analyze",
    "evaluate_grasp",
    "fit_points",
    "friction_map",
    "grasp_at_s",
    "jaw_profile",
    "merge_tree",
    "safe_interval",
]
