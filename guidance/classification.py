"""Moved to :mod:`rosefly.guidance.missions.classification`; this path re-exports it for one release."""

from .missions.classification import *  # noqa: F403
from .missions.classification import __all__  # noqa: F401
