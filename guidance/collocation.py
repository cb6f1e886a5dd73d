"""Moved to :mod:`rosefly.guidance.numerics.collocation`; this path re-exports it for one release."""

from .numerics.collocation import *  # noqa: F403
from .numerics.collocation import __all__  # noqa: F401
