"""Moved to :mod:`rosefly.guidance.analysis.decision_map`; this path re-exports it for one release."""

from .analysis.decision_map import *  # noqa: F403
from .analysis.decision_map import __all__  # noqa: F401
