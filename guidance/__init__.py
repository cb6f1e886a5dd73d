"""Threat-aware path planning: threats, signatures and detection, exposure, problems, planners, plans, guidance laws.

Pure NumPy/SciPy. SI units throughout: metres, seconds, radians; courses are true courses over
ground, clockwise from north.
"""

# The old module paths rendezvous and decision_map (re-exports for one release) share their names with
# functions exported here: loading a submodule binds its name in this package, so they are loaded first and
# the functions bound after them (a later `import rosefly.guidance.rendezvous` then finds it loaded and
# leaves rosefly.guidance.rendezvous the function, as before the move).
from . import decision_map as _decision_map_path, rendezvous as _rendezvous_path  # noqa: F401  isort: skip
from .analysis.decision_map import DecisionMap, best_in_class, decision_map
from .analysis.two_radar import (ApolloniusCircle, ClassCurve, apollonius_circle, arc_cost, bisector_costs,
                                 break_even_angle, class_cost_length_curve, critical_angle, decision_variable,
                                 decision_variable_unequal)
from .closed_form import SingleThreatSolution, go_around_cost, single_threat
from .detection import DETECTION_MODELS, Detector, combine, probability_of_detection
from .errors import (InfeasiblePlanError, KinematicsError, LengthBoundError, NoOptimalPathError, PlanningError,
                     PlanningTypeError, PlanningWarning)
from .exposure import (arc_length, chord_exposure, cumulative_exposure, path_exposure, path_length, segment_exposure,
                       segment_exposure_gradient)
from .frame import ThreatFrame, wrap_angle
from .goal_curves import GoalCircle, GoalCurve, GoalLine
from .laws import LAW_NAMES, GuidanceLaw, LawState, build_law, law_names, register_law, unregister_law
from .laws.course_control import TurnRateCommand, turn_rate_command
from .laws.heading_laws import CourseCommand, FeedbackHeadingLaw, OpenLoopHeadingLaw, heading_law
from .laws.path_follower import FollowerCommand, PathFollower
from .laws.waypoint_law import WaypointLaw
from .missions.rendezvous import RendezvousError, RendezvousPlan, rendezvous
from .plan import CONSTRAINT_TOLERANCE, HomotopyClass, Plan
from .planners import METHODS, check_problem, plan, planner_names, register_planner, unregister_planner
from .planners.closed_form_plan import plan_closed_form
from .planners.constrained import (ConstrainedSolution, CostLengthCurve, constrained_extremal, cost_length_curve,
                                   length_bounds, plan_constrained)
from .planners.direct import DirectSolution, plan_direct, solve_direct
from .planners.extremal import ExtremalSolution, plan_extremal, solve_extremal
from .planners.global_planner import GlobalSolution, homotopy_class, plan_global
from .planners.keep_in import plan_keep_in
from .planners.minimax import plan_minimax
from .planners.voronoi import VoronoiGraph, VoronoiSolution, plan_voronoi, voronoi_graph
from .problem import PlannerEntry, PlanningProblem
from .signature import (EllipsoidRCS, Signature, SphereRCS, TabulatedRCS, azimuth_elevation, example_table,
                        line_of_sight_body)
from .signature_exposure import signature_cumulative_exposure, signature_path_exposure, signature_segment_exposures
from .terrain import Terrain, TerrainError
from .line_of_sight import (EARTH_RADIUS, STANDARD_REFRACTION, clearance, line_of_sight, masking_altitude,
                            radar_horizon)
from .masking import TerrainMasking, masked_path_exposure
from .threats import PassiveSensor, Radar, Threat

__all__ = [
    "Threat", "Radar", "PassiveSensor",
    "segment_exposure", "chord_exposure", "segment_exposure_gradient", "path_exposure", "cumulative_exposure",
    "path_length", "arc_length",
    "SingleThreatSolution", "single_threat", "go_around_cost",
    "PlanningError", "PlanningTypeError", "NoOptimalPathError", "InfeasiblePlanError", "LengthBoundError",
    "PlanningWarning",
    "ThreatFrame", "wrap_angle",
    "PlanningProblem", "check_problem", "PlannerEntry", "register_planner", "unregister_planner", "planner_names",
    "Plan", "plan", "METHODS",
    "CourseCommand", "OpenLoopHeadingLaw", "FeedbackHeadingLaw", "heading_law",
    "LawState", "GuidanceLaw", "build_law", "register_law", "unregister_law", "law_names", "LAW_NAMES",
    "FollowerCommand", "PathFollower", "WaypointLaw", "TurnRateCommand", "turn_rate_command",
    "plan_closed_form", "plan_constrained", "constrained_extremal", "cost_length_curve", "length_bounds",
    "ConstrainedSolution", "CostLengthCurve", "plan_direct", "solve_direct", "DirectSolution",
    "rendezvous", "RendezvousPlan", "RendezvousError",
    "plan_global", "GlobalSolution", "HomotopyClass", "CONSTRAINT_TOLERANCE", "homotopy_class",
    "ExtremalSolution", "plan_extremal", "solve_extremal", "plan_minimax", "plan_keep_in",
    "bisector_costs", "decision_variable", "ApolloniusCircle", "apollonius_circle", "arc_cost",
    "decision_variable_unequal", "critical_angle", "break_even_angle", "ClassCurve", "class_cost_length_curve",
    "DecisionMap", "decision_map", "best_in_class",
    "KinematicsError",
    "Signature", "SphereRCS", "EllipsoidRCS", "TabulatedRCS", "line_of_sight_body", "azimuth_elevation",
    "example_table", "DETECTION_MODELS", "probability_of_detection", "Detector", "combine",
    "signature_path_exposure", "signature_cumulative_exposure", "signature_segment_exposures",
    "Terrain", "TerrainError", "EARTH_RADIUS", "STANDARD_REFRACTION", "clearance", "line_of_sight", "masking_altitude",
    "radar_horizon", "TerrainMasking", "masked_path_exposure",
    "plan_voronoi", "voronoi_graph", "VoronoiGraph", "VoronoiSolution", "GoalCurve", "GoalLine", "GoalCircle",
]
