"""Moved to :mod:`rosefly.guidance.planners.extremal`; this path re-exports it for one release."""

from .planners.extremal import *  # noqa: F403
from .planners.extremal import __all__  # noqa: F401
