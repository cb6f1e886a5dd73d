"""Threat-aware path planning: threats, exposure, planners, plans and guidance laws.

Pure NumPy/SciPy. SI units throughout: metres, seconds, radians; courses are true courses over
ground, clockwise from north.
"""

from .constrained import (ConstrainedSolution, CostLengthCurve, LengthBoundError, constrained_extremal,
                          cost_length_curve, length_bounds, plan_constrained)
from .course_control import TurnRateCommand, turn_rate_command
from .closed_form import SingleThreatSolution, go_around_cost, single_threat
from .errors import InfeasiblePlanError, NoOptimalPathError, PlanningError, PlanningWarning
from .direct import DirectSolution, plan_direct, solve_direct
from .exposure import (arc_length, cumulative_exposure, path_exposure, path_length, segment_exposure,
                       segment_exposure_gradient)
from .frame import ThreatFrame, wrap_angle
from .heading_laws import CourseCommand, FeedbackHeadingLaw, OpenLoopHeadingLaw, heading_law
from .path_follower import FollowerCommand, PathFollower
from .plan import METHODS, ClosedFormGeometry, Plan, plan
from .threats import PassiveSensor, Radar, Threat

__all__ = [
    "Threat", "Radar", "PassiveSensor",
    "segment_exposure", "segment_exposure_gradient", "path_exposure", "cumulative_exposure", "path_length", "arc_length",
    "SingleThreatSolution", "single_threat", "go_around_cost",
    "PlanningError", "NoOptimalPathError", "InfeasiblePlanError", "PlanningWarning",
    "ThreatFrame", "wrap_angle",
    "Plan", "ClosedFormGeometry", "plan", "METHODS",
    "CourseCommand", "OpenLoopHeadingLaw", "FeedbackHeadingLaw", "heading_law",
    "FollowerCommand", "PathFollower", "TurnRateCommand", "turn_rate_command",
    "plan_constrained", "constrained_extremal", "cost_length_curve", "length_bounds", "ConstrainedSolution",
    "CostLengthCurve", "LengthBoundError", "plan_direct", "solve_direct", "DirectSolution",
]
