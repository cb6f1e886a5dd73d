"""Moved to :mod:`rosefly.guidance.laws.heading_laws`; this path re-exports it for one release."""

from .laws.heading_laws import *  # noqa: F403
from .laws.heading_laws import __all__  # noqa: F401
