"""Moved to :mod:`rosefly.guidance.planners.keep_in`; this path re-exports it for one release."""

from .planners.keep_in import *  # noqa: F403
from .planners.keep_in import __all__  # noqa: F401
