"""Moved to :mod:`rosefly.guidance.missions.atr`; this path re-exports it for one release."""

from .missions.atr import *  # noqa: F403
from .missions.atr import __all__  # noqa: F401
