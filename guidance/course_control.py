"""Moved to :mod:`rosefly.guidance.laws.course_control`; this path re-exports it for one release."""

from .laws.course_control import *  # noqa: F403
from .laws.course_control import __all__  # noqa: F401
