"""Moved to :mod:`rosefly.guidance.planners.constrained`; this path re-exports it for one release."""

from .planners.constrained import *  # noqa: F403
from .planners.constrained import __all__  # noqa: F401
