"""Moved to :mod:`rosefly.guidance.missions.rendezvous`; this path re-exports it for one release."""

from .missions.rendezvous import *  # noqa: F403
from .missions.rendezvous import __all__  # noqa: F401
