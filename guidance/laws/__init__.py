"""Guidance laws: from where the vehicle is to the course it should fly, and on to a turn rate.

A module here turns a plan and the vehicle's state into a command once per guidance tick: the
closed-form heading laws, the vector-field path follower, the course-to-turn-rate controller, and
:mod:`rosefly.guidance.laws.registry`, the one interface ``law(state) -> CourseCommand`` and the
registry that builds a law for a plan by name. This package re-exports the registry's public
names (and its list of registered laws, ``_registered``), so ``rosefly.guidance.laws`` is what
the module ``guidance/laws.py`` was. Laws use the core only (plan, closed form, frame).
"""

from .registry import *  # noqa: F403
from .registry import __all__  # noqa: F401
from .registry import _registered  # noqa: F401  (the old module's list: sim.classification and the tests' fixture)
