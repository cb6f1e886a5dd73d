"""Moved to :mod:`rosefly.guidance.numerics.blas_threads`; this path re-exports it for one release."""

from .numerics.blas_threads import *  # noqa: F403
from .numerics.blas_threads import __all__  # noqa: F401
