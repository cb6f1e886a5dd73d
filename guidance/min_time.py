"""Moved to :mod:`rosefly.guidance.kinematics.min_time`; this path re-exports it for one release."""

from .kinematics.min_time import *  # noqa: F403
from .kinematics.min_time import __all__  # noqa: F401
