"""The plan every planner returns: a path, what it costs, and the planner's own result."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from .exposure import arc_length, cumulative_exposure
from .frame import course_of_direction
from .masking import TerrainMasking
from .signature import Signature
from .threats import Threat

__all__ = ["Plan", "HomotopyClass", "polyline_plan", "CONSTRAINT_TOLERANCE"]

CONSTRAINT_TOLERANCE = 1e-8
"""Relative margin within which a plan meets its problem's ``max_length``, ``length`` and
``max_range`` unless it states another (:attr:`Plan.constraint_tolerance`). SLSQP and the
collocation solvers hold an active constraint to 1e-10-1e-9 relative, and where they stop varies
with the BLAS kernel (a keep-in range met to 3.0e-9 on one kernel, to 1e-12 on another); the
direct method accepts a solution as feasible within this margin."""

Detail = float | int | bool
"""A planner's scalar result: a number, a count or a flag."""


def _frozen(a: ArrayLike) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class HomotopyClass:
    """Which side of each threat a path passes: the class of paths that can be deformed into it.

    Attributes
    ----------
    left, right : tuple of int
        Indices (in the plan's threats) of the threats the path leaves on its left (it turns
        counter-clockwise about them, seen from above) and on its right.
    """

    left: tuple[int, ...]
    right: tuple[int, ...]


@dataclass(frozen=True)
class Plan:
    """A planned path and what it costs.

    Attributes
    ----------
    start, goal : tuple of float
        East/north end points, m.
    threats : tuple of Threat
        The threats the plan was made against.
    path : numpy.ndarray, shape (N, 2)
        East/north vertices, m (read-only).
    cost : float
        Planned exposure, m**-3 for radars of power 1 (m**-1 for passive sensors).
    length : float
        Path length, m.
    method : str
        The planner that made it, e.g. ``"closed-form"``.
    departure_course, arrival_course : float
        True course at the start and at the goal, rad clockwise from north.
    arc_length : numpy.ndarray, shape (N,)
        Distance along the path to each vertex, m.
    cumulative_exposure : numpy.ndarray, shape (N,)
        Planned exposure accumulated to each vertex.
    course : numpy.ndarray, shape (N,)
        True course at each vertex, rad (the course profile path followers feed forward).
    solution : object
        The planner's own result: a :class:`~rosefly.guidance.closed_form.SingleThreatSolution` for a
        closed-form plan, a :class:`~rosefly.guidance.planners.constrained.ConstrainedSolution` for a constrained
        one, a :class:`~rosefly.guidance.planners.direct.DirectSolution` for a direct one, a
        :class:`~rosefly.guidance.planners.global_planner.GlobalSolution` (grid, through-cost, region) for a
        global one; None where there is none (the straight segment of a length equal to the
        distance).
    converged : bool
        False when the planner stopped before meeting its tolerance (the plan may be sub-optimal).
    message : str
        Why it stopped early ("" when it converged).
    details : Mapping[str, float | int | bool]
        The planner's scalar results in their own types (e.g. ``segments`` an int, ``polar`` a
        bool), for JSON.
    candidates : tuple of Plan
        A global planner's refined plan in every homotopy class it found, cheapest first (the
        plan itself is the first); empty for other planners.
    homotopy : HomotopyClass or None
        The side of each threat the path passes, where the planner reports it.
    constraint_tolerance : float
        Relative margin within which ``length`` and the path's range from each threat meet the
        problem's ``max_length``, ``length`` and ``max_range``: ``length <= max_length * (1 +
        constraint_tolerance)`` (default :data:`CONSTRAINT_TOLERANCE`).
    diagnostics : Mapping[str, float]
        ``details`` as floats (what a flight log stores), read-only: e.g. ``phi``, ``theta_f``,
        ``r_max``, a multiplier ``lambda``.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    threats: tuple[Threat, ...]
    path: np.ndarray
    cost: float
    length: float
    method: str
    departure_course: float
    arrival_course: float
    arc_length: np.ndarray
    cumulative_exposure: np.ndarray
    course: np.ndarray
    solution: object = None
    converged: bool = True
    message: str = ""
    details: Mapping[str, Detail] = field(default_factory=dict)
    candidates: tuple["Plan", ...] = ()
    homotopy: HomotopyClass | None = None
    constraint_tolerance: float = CONSTRAINT_TOLERANCE
    diagnostics: Mapping[str, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        details = dict(self.details)
        object.__setattr__(self, "details", MappingProxyType(details))
        object.__setattr__(self, "diagnostics", MappingProxyType({k: float(v) for k, v in details.items()}))

    def __getstate__(self) -> dict[str, object]:
        """What pickling keeps (a campaign sends its plans to its workers): the fields, ``details`` as a
        plain dict (a read-only mapping view does not pickle); ``diagnostics`` is made again from it."""
        state = dict(self.__dict__)
        state["details"] = dict(self.details)
        del state["diagnostics"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        """The unpickled plan: its arrays read-only again and its details a read-only mapping, as made."""
        for name, value in state.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)
        self.__post_init__()

    def exposure_at(self, s: ArrayLike) -> np.ndarray:
        """Planned exposure accumulated over the first ``s`` metres of path (clipped to the ends)."""
        return np.interp(s, self.arc_length, self.cumulative_exposure)

    def point_at(self, s: ArrayLike) -> np.ndarray:
        """East/north point ``s`` metres along the path, shape (..., 2)."""
        return np.stack([np.interp(s, self.arc_length, self.path[:, 0]),
                         np.interp(s, self.arc_length, self.path[:, 1])], axis=-1)

    def summary(self) -> dict[str, Detail | str]:
        """Scalar description for tables and JSON (SI units, courses in rad), ``converged`` included."""
        return {"method": self.method, "cost": self.cost, "length": self.length,
                "departure_course": self.departure_course, "arrival_course": self.arrival_course,
                **dict(self.details), "converged": self.converged}


def polyline_plan(path: ArrayLike, threats: tuple[Threat, ...], method: str, *,
                  course: ArrayLike | None = None, length: float | None = None,
                  details: Mapping[str, Detail] | None = None, solution: object = None,
                  converged: bool = True, message: str = "", signature: Signature | None = None,
                  altitude: float | None = None, masking: TerrainMasking | None = None) -> Plan:
    """Build a :class:`Plan` from its vertices: cost, arc length and exposure profile are exact.

    Parameters
    ----------
    path : array_like, shape (N, 2)
        East/north vertices, m, from start to goal.
    threats : tuple of Threat
    method : str
        Planner name.
    course : array_like, shape (N,), optional
        True course at each vertex, rad; by default from the polyline (central differences).
    length : float, optional
        Exact length of the curve the vertices sample, m; by default the polyline length.
    details : mapping, optional
        The planner's scalar results (see :attr:`Plan.details`).
    solution : object, optional
        The planner's own result object.
    converged : bool
    message : str
        See :class:`Plan`.
    signature, altitude : optional
        A signature-weighted problem's (issue 23): the cost and the exposure profile are then
        ``integral sigma(aspect) P / r**4 ds`` (:func:`~rosefly.guidance.exposure.cumulative_exposure`).
    masking : TerrainMasking, optional
        A problem over terrain's (issue 24): the cost and the exposure profile are then the masked
        exposure (:meth:`~rosefly.guidance.masking.TerrainMasking.cumulative`: only what the terrain
        does not hide, at the 3D range).
    """
    p = _frozen(path)
    s = _frozen(arc_length(p))
    if masking is not None:
        e = _frozen(masking.cumulative(p))
    else:
        e = _frozen(cumulative_exposure(p, threats) if signature is None else
                    cumulative_exposure(p, threats, signature, altitude))
    if course is None:
        d = np.gradient(p, s, axis=0)
        course = course_of_direction(d[:, 0], d[:, 1])
    c = _frozen(course)
    return Plan(start=(float(p[0, 0]), float(p[0, 1])), goal=(float(p[-1, 0]), float(p[-1, 1])),
                threats=tuple(threats), path=p, cost=float(e[-1]),
                length=float(s[-1] if length is None else length), method=method,
                departure_course=float(c[0]), arrival_course=float(c[-1]), arc_length=s,
                cumulative_exposure=e, course=c, solution=solution, converged=converged, message=message,
                details=details or {})
