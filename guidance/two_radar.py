"""Moved to :mod:`rosefly.guidance.analysis.two_radar`; this path re-exports it for one release."""

from .analysis.two_radar import *  # noqa: F403
from .analysis.two_radar import __all__  # noqa: F401
