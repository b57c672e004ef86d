"""Physics check of two-finger and thumb-and-pair grasps with MuJoCo (imported lazily).

- :mod:`~graspcore.physics.mass`: exact mass properties of the extruded outline.
- :mod:`~graspcore.physics.decompose`: convex decomposition of the outline for collisions.
- :mod:`~graspcore.physics.model`: the MuJoCo model, built once, grasps set in place.
- :mod:`~graspcore.physics.trial`: settle, squeeze, lift, hold; held, slipped or dropped.
- :mod:`~graspcore.physics.three`: the same check for a thumb against a pair of fingers.
"""

from graspcore.physics.decompose import Decomposition, decompose, outline_polyline
from graspcore.physics.explain import LoadLimits, explain, load_limits
from graspcore.physics.mass import AreaMoments, MassProperties, contour_moments, mass_properties, polygon_moments
from graspcore.physics.model import ContactSettings, GraspModel, GraspSetup, PhysicsParams, SimulationError, build_model
from graspcore.physics.three import (
    ThreeFingerModel,
    ThreeGrasp,
    ThreeTrialResult,
    build_three_model,
    run_three_trial,
    three_grasp,
)
from graspcore.physics.trial import TrialPlan, TrialResult, least_holding_force, run_trial

__all__ = [
    "AreaMoments",
    "ContactSettings",
    "Decomposition",
    "GraspModel",
    "GraspSetup",
    "LoadLimits",
    "MassProperties",
    "PhysicsParams",
    "SimulationError",
    "ThreeFingerModel",
    "ThreeGrasp",
    "ThreeTrialResult",
    "TrialPlan",
    "TrialResult",
    "build_model",
    "build_three_model",
    "contour_moments",
    "decompose",
    "explain",
    "least_holding_force",
    "load_limits",
    "mass_properties",
    "outline_polyline",
    "polygon_moments",
    "run_three_trial",
    "run_trial",
    "three_grasp",
]
