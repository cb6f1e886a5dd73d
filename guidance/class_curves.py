"""Moved to :mod:`rosefly.guidance.missions.class_curves`; this path re-exports it for one release."""

from .missions.class_curves import *  # noqa: F403
from .missions.class_curves import __all__  # noqa: F401
