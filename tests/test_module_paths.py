"""The regrouped guidance package: old module paths still import, the public names are unchanged, no import circles.

guidance/ was one flat package of 31 modules; it is now grouped by role (planners, laws,
kinematics, numerics, missions, analysis) with the core concepts at the top. The old module paths
re-export the moved modules for one release.
"""

import ast
import importlib
from pathlib import Path

import pytest

import rosefly.guidance

GUIDANCE = Path(rosefly.guidance.__file__).resolve().parent

# old module path -> its new one (the two old modules whose names are now packages: the package)
MOVED = {
    "closed_form_plan": "planners.closed_form_plan", "constrained": "planners.constrained",
    "keep_in": "planners.keep_in", "direct": "planners.direct", "global_planner": "planners.global_planner",
    "minimax": "planners.minimax", "extremal": "planners.extremal", "planners": "planners.registry",
    "laws": "laws.registry", "heading_laws": "laws.heading_laws", "path_follower": "laws.path_follower",
    "course_control": "laws.course_control",
    "min_time": "kinematics.min_time",
    "ranking": "numerics.ranking", "blas_threads": "numerics.blas_threads", "collocation": "numerics.collocation",
    "rendezvous": "missions.rendezvous", "classification": "missions.classification", "atr": "missions.atr",
    "class_curves": "missions.class_curves",
    "decision_map": "analysis.decision_map", "two_radar": "analysis.two_radar",
}

# rosefly.guidance.__all__ before the regrouping, KinematicsError (added with it, issue 22 part 6), and the
# signature and detection names (issue 23 items 1 and 2), the signature-weighted evaluator (item 5) and the
# Voronoi-graph planner (issue 25 item 1) and the goal curves of variable end points (item 3)
PUBLIC = [
    "Threat", "Radar", "PassiveSensor", "segment_exposure", "chord_exposure", "segment_exposure_gradient",
    "path_exposure", "cumulative_exposure", "path_length", "arc_length", "SingleThreatSolution", "single_threat", "go_around_cost",
    "PlanningError", "PlanningTypeError", "NoOptimalPathError", "InfeasiblePlanError", "LengthBoundError",
    "PlanningWarning", "ThreatFrame", "wrap_angle", "PlanningProblem", "check_problem", "PlannerEntry",
    "register_planner", "unregister_planner", "planner_names", "Plan", "plan", "METHODS", "CourseCommand",
    "OpenLoopHeadingLaw", "FeedbackHeadingLaw", "heading_law", "LawState", "GuidanceLaw", "build_law", "register_law",
    "unregister_law", "law_names", "LAW_NAMES", "FollowerCommand", "PathFollower", "WaypointLaw", "TurnRateCommand",
    "turn_rate_command", "plan_closed_form", "plan_constrained", "constrained_extremal", "cost_length_curve",
    "length_bounds", "ConstrainedSolution", "CostLengthCurve", "plan_direct", "solve_direct", "DirectSolution",
    "rendezvous", "RendezvousPlan", "RendezvousError", "plan_global", "GlobalSolution", "HomotopyClass",
    "CONSTRAINT_TOLERANCE", "homotopy_class", "ExtremalSolution", "plan_extremal", "solve_extremal", "plan_minimax",
    "plan_keep_in", "bisector_costs", "decision_variable", "ApolloniusCircle", "apollonius_circle", "arc_cost",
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

SUBPACKAGES = ("planners", "laws", "kinematics", "numerics", "missions", "analysis")


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_module_path_re_exports_exactly_the_new_modules_public_names(old):
    before = importlib.import_module(f"rosefly.guidance.{old}")
    after = importlib.import_module(f"rosefly.guidance.{MOVED[old]}")
    assert before is not after
    assert list(before.__all__) == list(after.__all__)
    for name in after.__all__:
        assert getattr(before, name) is getattr(after, name), name
    if old not in ("planners", "laws"):  # a re-export module: nothing but the names
        assert {n for n in vars(before) if not n.startswith("_")} == set(after.__all__)


def test_the_public_names_of_rosefly_guidance_are_unchanged():
    assert list(rosefly.guidance.__all__) == PUBLIC
    for name in PUBLIC:
        assert hasattr(rosefly.guidance, name), name


def test_an_old_path_named_like_a_public_function_leaves_the_function_in_place():
    # importing the module rosefly.guidance.rendezvous must not rebind the function rosefly.guidance.rendezvous
    from rosefly.guidance import rendezvous as rendezvous_module_or_function  # noqa: F401
    importlib.import_module("rosefly.guidance.rendezvous")
    importlib.import_module("rosefly.guidance.decision_map")
    assert callable(rosefly.guidance.rendezvous) and rosefly.guidance.rendezvous.__module__.endswith("missions.rendezvous")
    assert callable(rosefly.guidance.decision_map)


def test_the_law_and_planner_packages_keep_the_old_modules_private_registers():
    from rosefly.guidance import laws
    from rosefly.guidance.laws import registry
    assert laws._registered is registry._registered


def _imports(path: Path) -> set[str]:
    """The guidance modules (dotted, relative to rosefly.guidance) that a file imports at any level."""
    package = path.parent.relative_to(GUIDANCE).parts
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = list(package[:len(package) - (node.level - 1)])
            if node.module:
                found.add(".".join(base + node.module.split(".")))
            else:
                found.update(".".join(base + [alias.name]) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("rosefly.guidance."):
            found.add(node.module.removeprefix("rosefly.guidance."))
    return found


def _group(module: str) -> str:
    """The subpackage a module belongs to, or "core" for the modules at the top."""
    head = module.split(".")[0]
    return head if head in SUBPACKAGES else "core"


def test_the_subpackages_import_each_other_without_a_circle():
    edges: dict[str, set[str]] = {g: set() for g in SUBPACKAGES + ("core",)}
    for path in GUIDANCE.rglob("*.py"):
        relative = path.relative_to(GUIDANCE).with_suffix("").parts
        if len(relative) == 1 and (relative[0] in MOVED or relative[0] == "__init__"):
            continue  # an old path's re-export, or the package's public face: imported by no module inside
        source = _group(relative[0]) if len(relative) > 1 else "core"
        for target in _imports(path):
            if _group(target) != source:
                edges[source].add(_group(target))
    assert edges["core"] == set(), "the core imports only the core"
    assert edges["numerics"] <= {"core"}, "numerics import only the core"
    done: set[str] = set()

    def visit(group: str, path: tuple[str, ...]) -> None:
        assert group not in path, f"import circle: {' -> '.join(path + (group,))}"
        if group not in done:
            for target in edges[group]:
                visit(target, path + (group,))
            done.add(group)

    for group in edges:
        visit(group, ())
