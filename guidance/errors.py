"""Errors raised by planning problems and planners; each names the offending field of the problem."""

from __future__ import annotations

import math

__all__ = ["PlanningError", "PlanningTypeError", "NoOptimalPathError", "InfeasiblePlanError",
           "LengthBoundError", "PlanningWarning", "KinematicsError", "FIELDS", "PicklableError"]

FIELDS = ("start", "goal", "threats", "max_length", "length", "max_range", "length_weight", "method")
"""The fields of a planning problem (and the planner choice) an error may name."""


def _rebuilt(cls: type[BaseException], args: tuple, state: dict) -> BaseException:
    """An exception of ``cls`` with these ``args`` and attributes, made without calling its ``__init__``."""
    error = cls.__new__(cls, *args)
    error.args = args
    error.__dict__.update(state)
    return error


class PicklableError:
    """Mixin (first among the bases) of an exception whose ``__init__`` takes other arguments than its
    ``args``: it pickles by its ``args`` and attributes, not by calling ``__init__`` again.

    Python pickles an exception as ``type(e)(*e.args)``, which fails for ``ScenarioError(source, field,
    reason)`` (its ``args`` is the one message): a process pool's worker that raised one broke the pool
    (``BrokenProcessPool``) instead of handing the parent the error and its message. The same mechanism
    as :class:`rosefly.aircraft.errors.PicklableError`, which the sim package uses: guidance imports nothing
    of the aircraft package.
    """

    def __reduce__(self):
        return _rebuilt, (type(self), self.args, dict(self.__dict__))


class PlanningError(PicklableError, ValueError):
    """A planning problem that cannot be solved as posed (a ``ValueError``).

    Parameters
    ----------
    message : str
        What is wrong and what is allowed.
    field : str, optional
        The offending field, one of :data:`FIELDS`; None when no one field is at fault.

    Attributes
    ----------
    field : str or None
    """

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class PlanningTypeError(PlanningError, TypeError):
    """A field of a planning problem of the wrong type (also a ``TypeError``)."""


class NoOptimalPathError(PlanningError):
    """No minimum-exposure path exists, only an infimum (Theorem 3.3.1, Theorem 4.2.1).

    ``field`` is None: it is the problem as a whole (no length limit) that has no optimum.

    Attributes
    ----------
    theta_f : float
        Polar angle between start and goal about the threat, rad.
    exponent : int
        4 for a radar, 2 for a passive sensor.
    infimum_cost : float
        The go-around value (Eq. 3.45), approached by ever longer paths but never attained.
    """

    def __init__(self, theta_f: float, exponent: int, infimum_cost: float) -> None:
        self.theta_f = theta_f
        self.exponent = exponent
        self.infimum_cost = infimum_cost
        k = exponent - 1
        limit = 180.0 / k
        sensor = "radar" if exponent == 4 else "passive sensor"
        theorem = "Theorem 3.3.1" if exponent == 4 else "Theorem 4.2.1"
        # Within EXISTENCE_MARGIN (1e-6 rad) below the limit counts as at it (guidance.problem): say so
        # rather than print "60.000 deg >= 60 deg" for 59.99997 deg.
        below = theta_f < math.pi / k * (1.0 - 1e-12)
        at = (f"{math.degrees(theta_f):.7f} deg, within 1e-6 rad of {limit:.0f} deg" if below
              else f"{math.degrees(theta_f):.3f} deg >= {limit:.0f} deg")
        super().__init__(
            f"no optimal path exists around a {sensor} for theta_f = {at} ({theorem}: the extremal only spans angles below {limit:.0f} deg; "
            f"longer and longer paths that run out towards infinite range and back approach the "
            f"infimum cost {infimum_cost:.6g} (Eq. 3.45) without attaining it). "
            f"Add a path-length constraint (max_length) to make the problem well posed.")


class InfeasiblePlanError(PlanningError):
    """The constraints of a planning problem cannot all be met (e.g. a length below the distance)."""


class LengthBoundError(InfeasiblePlanError):
    """The requested length lies outside the lengths of minimising paths.

    Attributes
    ----------
    length : float
        The requested length, m.
    bound : float
        The bound that was hit, m.
    which : str
        ``"distance"`` (below the straight-line distance, Remark 5.3.1) or ``"longest"`` (above
        the longest minimising path, Proposition 5.3.1).
    """

    def __init__(self, message: str, *, length: float, bound: float, which: str,
                 field: str | None = None) -> None:
        super().__init__(message, field=field)
        self.length = length
        self.bound = bound
        self.which = which


class KinematicsError(ValueError):
    """No path of the vehicle's kinematics does it: a wind as strong as the airspeed, an unreachable leg.

    Raised by the minimum-time paths (:mod:`rosefly.guidance.kinematics.min_time`) and the missions
    built on them (:mod:`rosefly.guidance.missions.classification`), and by the wind triangle
    (:class:`~rosefly.guidance.geometry.WindTriangleError`). A ``ValueError``, as these raised before
    it existed, so ``except ValueError`` still catches it. Invalid arguments (a turn radius that is
    not a positive number) remain plain ``ValueError``.
    """


class PlanningWarning(UserWarning):
    """A plan was returned but may be worse than the optimum (e.g. a numerical planner stopped early)."""
