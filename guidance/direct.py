"""Moved to :mod:`rosefly.guidance.planners.direct`; this path re-exports it for one release."""

from .planners.direct import *  # noqa: F403
from .planners.direct import __all__  # noqa: F401
