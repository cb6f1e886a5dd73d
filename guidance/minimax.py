"""Moved to :mod:`rosefly.guidance.planners.minimax`; this path re-exports it for one release."""

from .planners.minimax import *  # noqa: F403
from .planners.minimax import __all__  # noqa: F401
