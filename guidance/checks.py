"""The checks of arguments at rosefly.guidance's public entry points: one vocabulary, one message format.

Each check returns the value as the type the entry point computes with, or raises naming the
argument and what is allowed: a :class:`~rosefly.guidance.errors.PlanningTypeError` (a ``TypeError``
and a ``ValueError``) for a value that is not a number at all, a non-finite number or the wrong
type, a ``ValueError`` for a number out of range or arrays of mismatched lengths. The geometry types
(:mod:`rosefly.guidance.geometry`: Point, Pose, Wind) check themselves with these when they are made.

Scalar entry points check everything here; vectorised kernels (``dubins_lengths``, ``look_times``,
``wind_times`` and the like) take arrays as NumPy does, NaN in, NaN out, and say so.
"""

from __future__ import annotations

import math
from collections.abc import Sized

import numpy as np

from .errors import PlanningError, PlanningTypeError

__all__ = ["MAX_COORDINATE", "MAX_LENGTH", "POWER_RANGE", "finite", "positive", "non_negative", "coordinate",
           "distance", "power", "east_north", "integer", "relative_tolerance", "same_length", "instance", "place"]

MAX_COORDINATE = 1e7
"""Largest east or north coordinate the planners take, m (10 000 km: beyond it the local plane means
nothing, and squared distances near 1e300 overflow)."""

MAX_LENGTH = 1e8
"""Longest path length, fuel limit or keep-in range the planners take, m (100 000 km, ten times
:data:`MAX_COORDINATE`: a limit beyond it bounds nothing a planner can represent; the global planner's
grid and the direct planner's squared ranges of 1e300 m overflowed, and minimax re-planned for minutes
along a 1e7 m detour; found by fuzzing, issue 30)."""

POWER_RANGE = (1e-100, 1e100)
"""The powers a threat may have (its exposure rate at unit range, m**(exponent - 1) per m of path).

Exposures, their gradients and the solvers' squared residuals stay normal floats inside it: a power of
1e300 overflowed the direct planner's gradient, and 1e-300 left exposures subnormal (5e-317), below
which relative tolerances mean nothing (fuzzing, issue 30). The shipped scenarios use 1-3, the tests
1e-30 to 4."""


def finite(value: object, field: str, unit: str) -> float:
    """``value`` as a float, or a :class:`PlanningTypeError` naming ``field`` and its unit."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__float__"):
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {value!r}", field=field)
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):  # an array of several numbers, say
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {value!r}", field=field) from None
    if not math.isfinite(number):
        raise PlanningTypeError(f"{field} must be a finite number ({unit}), got {number!r}", field=field)
    return number


def positive(value: object, field: str, unit: str) -> float:
    """A finite number > 0 (``unit``), or a ValueError naming ``field``."""
    number = _number(value, field, unit, "> 0")
    if not number > 0.0:
        raise ValueError(f"{field} must be finite and > 0 {unit}, got {number!r}")
    return number


def non_negative(value: object, field: str, unit: str) -> float:
    """A finite number >= 0 (``unit``), or a ValueError naming ``field``."""
    number = _number(value, field, unit, ">= 0")
    if not number >= 0.0:
        raise ValueError(f"{field} must be finite and >= 0 {unit}, got {number!r}")
    return number


def coordinate(value: object, field: str) -> float:
    """An east or north coordinate: finite and within +-:data:`MAX_COORDINATE` m."""
    number = finite(value, field, "m")
    if abs(number) > MAX_COORDINATE:
        raise ValueError(f"{field} must lie within +-{MAX_COORDINATE:.0e} m of the origin, got {number!r}")
    return number


def east_north(value: object, field: str) -> tuple[float, float]:
    """An (east, north) pair in m, finite and within +-:data:`MAX_COORDINATE` m; else a
    :class:`~rosefly.guidance.errors.PlanningError` naming ``field`` (a planning problem's start and goal)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = np.empty(0)
    east, north = (float(a[0]), float(a[1])) if a.shape == (2,) else (math.nan, math.nan)
    if not (math.isfinite(east) and math.isfinite(north)):  # scalar checks: np.all costs microseconds
        raise PlanningError(f"{field} must be a finite (east, north) pair in m, got {value!r}", field=field)
    if max(abs(east), abs(north)) > MAX_COORDINATE:  # a start at 1e300 m overflowed the planners
        raise PlanningError(f"{field} must lie within +-{MAX_COORDINATE:.0e} m of the origin, got "
                            f"({east!r}, {north!r})", field=field)
    return east, north


def distance(value: object, field: str) -> float:
    """A length in m (a fuel limit, an exact length, a keep-in range): finite, > 0 and at most
    :data:`MAX_LENGTH`; else a :class:`~rosefly.guidance.errors.PlanningError` naming ``field``."""
    try:
        number = finite(value, field, "m")
    except PlanningTypeError:
        number = math.nan
    if not number > 0.0:
        raise PlanningError(f"{field} must be a finite length > 0 m, got {value!r}", field=field)
    if number > MAX_LENGTH:
        raise PlanningError(f"{field} must be at most {MAX_LENGTH:.0e} m (checks.MAX_LENGTH), got {value!r}",
                            field=field)
    return number


def power(value: object, field: str) -> float:
    """A threat's power: finite and within :data:`POWER_RANGE`; else a ValueError naming ``field``."""
    low, high = POWER_RANGE
    number = _number(value, field, "", f"in [{low:.0e}, {high:.0e}]")
    if not low <= number <= high:
        raise ValueError(f"{field} must be finite and in [{low:.0e}, {high:.0e}] (the exposure rate at unit range), "
                         f"got {number!r}")
    return number


def integer(value: object, field: str, *, minimum: int, maximum: int | None = None) -> int:
    """An integer >= ``minimum`` and <= ``maximum`` if given (not a bool, not a float), or a
    :class:`~rosefly.guidance.errors.PlanningError` (a ValueError) naming ``field``."""
    allowed = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise PlanningError(f"{field} must be an integer {allowed}, got {value!r}", field=field)
    number = int(value.__index__())  # type: ignore[attr-defined]
    if number < minimum or maximum is not None and number > maximum:
        raise PlanningError(f"{field} must be an integer {allowed}, got {value!r}", field=field)
    return number


def relative_tolerance(value: object, field: str = "tolerance") -> float:
    """A solver's relative tolerance (a real number > 0, finite), or a :class:`PlanningError` naming ``field``."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise PlanningError(f"{field} must be a relative change > 0, got {value!r}")
    return value


def same_length(first: tuple[str, Sized], *others: tuple[str, Sized]) -> int:
    """The common length of named sequences, or a ValueError naming the first that differs."""
    name, seq = first
    n = len(seq)
    for other, items in others:
        if len(items) != n:
            raise ValueError(f"{other} has {len(items)} entries for {n} {name}: one per vehicle")
    return n


def instance(value: object, kind: type, field: str) -> object:
    """``value`` if it is a ``kind``, else a PlanningTypeError naming ``field`` and the type wanted."""
    if not isinstance(value, kind):
        raise PlanningTypeError(f"{field} must be a {kind.__name__}, got {value!r}", field=field)
    return value


def place(value: object, kind: type, field: str) -> object:
    """A Point or Pose (``kind``) whose east and north lie within +-:data:`MAX_COORDINATE` m."""
    instance(value, kind, field)
    coordinate(value.east, f"{field} east")  # type: ignore[attr-defined]
    coordinate(value.north, f"{field} north")  # type: ignore[attr-defined]
    return value


def _number(value: object, field: str, unit: str, allowed: str) -> float:
    """``value`` as a float, or a ValueError (a PlanningTypeError for a non-number) saying what is allowed."""
    try:
        return finite(value, field, unit)
    except PlanningTypeError as exc:
        raise PlanningTypeError(f"{field} must be finite and {allowed} {unit}, got {value!r}", field=field) from exc
