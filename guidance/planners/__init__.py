"""Planners: each turns a planning problem into a :class:`~rosefly.guidance.plan.Plan`, and the registry that picks one.

A module here is one planner (closed form, constrained, keep-in, direct, global, minimax,
extremal, voronoi) that declares a :class:`~rosefly.guidance.problem.PlannerEntry`, or the numerics only
that planner uses; ``variable_end`` turns any of them into a planner to a goal curve (Sec. 8.3). :mod:`rosefly.guidance.planners.registry` lists the entries in the order
``method="auto"`` tries them and holds :func:`plan`, the one entry point; this package re-exports
its public names, so ``rosefly.guidance.planners.plan`` is what the module ``guidance/planners.py``
was. Planners use the core (threats, exposure, problem, plan, closed form) and
:mod:`rosefly.guidance.numerics`; they import nothing from the laws, kinematics, missions or analyses.
"""

from .registry import *  # noqa: F403
from .registry import __all__  # noqa: F401
