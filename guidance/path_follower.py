"""Moved to :mod:`rosefly.guidance.laws.path_follower`; this path re-exports it for one release."""

from .laws.path_follower import *  # noqa: F403
from .laws.path_follower import __all__  # noqa: F401
