"""Moved to :mod:`rosefly.guidance.planners.global_planner`; this path re-exports it for one release."""

from .planners.global_planner import *  # noqa: F403
from .planners.global_planner import __all__  # noqa: F401
