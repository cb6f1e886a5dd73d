"""Moved to :mod:`rosefly.guidance.planners.closed_form_plan`; this path re-exports it for one release."""

from .planners.closed_form_plan import *  # noqa: F403
from .planners.closed_form_plan import __all__  # noqa: F401
