"""Moved to :mod:`rosefly.guidance.numerics.ranking`; this path re-exports it for one release."""

from .numerics.ranking import *  # noqa: F403
from .numerics.ranking import __all__  # noqa: F401
