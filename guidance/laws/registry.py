"""One interface for every guidance law: ``law(state) -> CourseCommand``, built for a plan by name.

A flight loop asks :func:`build_law` for the law that flies a plan and then calls it once per
guidance tick with a :class:`LawState`, without knowing its kind. Each law keeps whatever memory
it needs inside itself (the path follower keeps its progress along the path).

* Closed-form plans are flown by the heading law named by the preference: ``"feedback"``
  (:class:`~rosefly.guidance.laws.heading_laws.FeedbackHeadingLaw`) or ``"open-loop"``
  (:class:`~rosefly.guidance.laws.heading_laws.OpenLoopHeadingLaw`).
* Polyline plans (constrained, direct, ...) are flown by ``"path-follower"``
  (:class:`~rosefly.guidance.laws.path_follower.PathFollower`) with an approach distance of
  ``max(2 * turn_radius, 100 m)``.
* :func:`register_law` adds a law: when a preference names it and it flies the plan, it wins.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

from ..closed_form import SingleThreatSolution
from ..plan import Plan
from ..registry import LiveNames
from .heading_laws import CourseCommand, FeedbackHeadingLaw, OpenLoopHeadingLaw
from .path_follower import PathFollower

__all__ = ["LawState", "CourseCommand", "GuidanceLaw", "LawEntry", "HeadingLaw", "PathFollowerLaw", "build_law",
           "register_law", "unregister_law", "law_names", "is_closed_form", "LAW_NAMES", "FOLLOWER",
           "MIN_APPROACH_DISTANCE"]

FOLLOWER = "path-follower"
"""Name of the law that flies polyline plans."""

MIN_APPROACH_DISTANCE = 100.0
"""Least approach distance of the path follower, m (it is twice the turn radius otherwise)."""

_new_command = tuple.__new__


class LawState(NamedTuple):
    """What a guidance law sees of the vehicle at one tick (SI; immutable: a named tuple, made at
    every guidance tick, in less than half the time of a frozen dataclass).

    Attributes
    ----------
    east, north : float
        Position in the local plane, m.
    time : float
        Time since the start of the flight, s.
    course : float
        True course over ground, rad clockwise from north.
    ground_speed : float
        m/s.
    """

    east: float
    north: float
    time: float
    course: float
    ground_speed: float


@runtime_checkable
class GuidanceLaw(Protocol):
    """A guidance law: a function of the vehicle's state, with a name for reports."""

    name: str

    def __call__(self, state: LawState) -> CourseCommand:
        """The course to fly (rad true) and its rate along the path (rad/m) at ``state``."""
        ...


@dataclass(frozen=True)
class LawEntry:
    """A registered law.

    Attributes
    ----------
    name : str
        What a preference names it by.
    flies : callable
        ``flies(plan) -> bool``: whether the law can fly the plan.
    build : callable
        ``build(plan, turn_radius) -> GuidanceLaw``; ``turn_radius`` is the vehicle's minimum turn
        radius, m.
    """

    name: str
    flies: Callable[[Plan], bool]
    build: Callable[[Plan, float], GuidanceLaw]


class HeadingLaw:
    """A heading law of a closed-form plan behind the law interface (it needs the position only).

    Parameters
    ----------
    law : FeedbackHeadingLaw or OpenLoopHeadingLaw
    name : str
    """

    def __init__(self, law: FeedbackHeadingLaw | OpenLoopHeadingLaw, name: str) -> None:
        self.law = law
        self.name = name

    def __call__(self, state: LawState) -> CourseCommand:
        """Course command at the state's position."""
        return self.law(state.east, state.north)


class PathFollowerLaw:
    """The path follower behind the law interface; it keeps its progress along the path.

    Parameters
    ----------
    plan : Plan
        Any plan with a path.
    approach_distance : float
        See :class:`~rosefly.guidance.laws.path_follower.PathFollower`, m.

    Attributes
    ----------
    along : float
        Arc length of the closest point found by the last call, m (0 before the first).
    cross_track : float
        Signed distance from the path at the last call, m (positive: right of it).
    """

    name = FOLLOWER

    def __init__(self, plan: Plan, *, approach_distance: float) -> None:
        self.follower = PathFollower(plan, approach_distance=approach_distance)
        self.along = 0.0
        self.cross_track = 0.0
        # The position of the last call, m: NaN before the first, so that the distance flown is
        # NaN and the first search covers the follower's whole window (as search_reach's None).
        self._last_east = self._last_north = math.nan
        self._bounded = self.follower.bounded  # looked up once: it runs at every guidance tick

    def __call__(self, state: LawState) -> CourseCommand:
        """Course command at the state's position; the closest point is searched near the last one,
        within the reach of the distance flown since (:func:`~rosefly.guidance.laws.path_follower.search_reach`)."""
        east = state.east
        north = state.north
        course, curvature, self.along, self.cross_track = self._bounded(
            east, north, self.along, math.hypot(east - self._last_east, north - self._last_north), self.cross_track)
        self._last_east = east
        self._last_north = north
        return _new_command(CourseCommand, (course, curvature))  # CourseCommand(...) less its Python-level __new__


def is_closed_form(plan: Plan) -> bool:
    """Whether a plan is a closed-form optimum (what the heading laws fly)."""
    return isinstance(plan.solution, SingleThreatSolution)


def _follower(plan: Plan, turn_radius: float) -> PathFollowerLaw:
    return PathFollowerLaw(plan, approach_distance=max(2.0 * turn_radius, MIN_APPROACH_DISTANCE))


def _has_path(plan: Plan) -> bool:
    return len(plan.path) >= 2


_BUILT_IN = (
    LawEntry("feedback", is_closed_form, lambda plan, _: HeadingLaw(FeedbackHeadingLaw(plan), "feedback")),
    LawEntry("open-loop", is_closed_form, lambda plan, _: HeadingLaw(OpenLoopHeadingLaw(plan), "open-loop")),
    LawEntry(FOLLOWER, _has_path, _follower),
)
# The preferences a scenario may name among the built-in laws (the path follower is what
# polylines get, whatever the preference).
_BUILT_IN_PREFERENCES = tuple(e.name for e in _BUILT_IN if e.name != FOLLOWER)  # feedback, open-loop
# The laws tried, in order, when the preferred one cannot fly a plan.
_FALLBACK = ("feedback", FOLLOWER)
_registered: list[LawEntry] = []


def law_names() -> tuple[str, ...]:
    """The preferences a scenario may name: the built-in heading laws, then registered laws."""
    extra = [e.name for e in _registered if e.name not in _BUILT_IN_PREFERENCES]
    return _BUILT_IN_PREFERENCES + tuple(dict.fromkeys(extra))


LAW_NAMES: Sequence[str] = LiveNames(law_names)
"""The guidance-law preferences a scenario may name (``"feedback"``, ``"open-loop"``, then registered laws)."""


def register_law(name: str, flies: Callable[[Plan], bool], build: Callable[[Plan, float], GuidanceLaw]) -> LawEntry:
    """Add a guidance law: :func:`build_law` uses it when the preference names it and it flies the plan.

    Parameters
    ----------
    name : str
        The preference that selects it (a later registration under the same name wins).
    flies : callable
        ``flies(plan) -> bool``.
    build : callable
        ``build(plan, turn_radius) -> GuidanceLaw``, ``turn_radius`` in m.

    Returns
    -------
    LawEntry
        What was registered.
    """
    if not (isinstance(name, str) and name):
        raise ValueError(f"a guidance law needs a non-empty name, got {name!r}")
    entry = LawEntry(name, flies, build)
    _registered.append(entry)
    return entry


def unregister_law(name: str) -> None:
    """Remove the laws :func:`register_law` added under ``name`` (the built-in laws stay).

    Raises
    ------
    ValueError
        No law was registered under ``name``.
    """
    kept = [e for e in _registered if e.name != name]
    if len(kept) == len(_registered):
        raise ValueError(f"no guidance law named {name!r} was registered")
    _registered[:] = kept


def build_law(plan: Plan, preference: str = "feedback", *, turn_radius: float = 0.0) -> GuidanceLaw:
    """The guidance law that flies ``plan``.

    Parameters
    ----------
    plan : Plan
    preference : str
        A name of :data:`LAW_NAMES` (or ``"path-follower"``). Closed-form plans are flown by the
        heading law it names; a registered law of that name wins when it flies the plan; a plan
        the preferred law cannot fly gets the feedback law (closed form) or the path follower.
    turn_radius : float
        The vehicle's minimum turn radius, m (the path follower approaches the path over
        ``max(2 * turn_radius, 100 m)``).

    Returns
    -------
    GuidanceLaw
        ``law.name`` says which law it is.

    Raises
    ------
    ValueError
        An unknown preference or a negative turn radius.
    """
    if not (math.isfinite(turn_radius) and turn_radius >= 0.0):
        raise ValueError(f"turn_radius must be a finite distance >= 0 m, got {turn_radius!r}")
    known = law_names()
    if preference not in known and preference != FOLLOWER:
        raise ValueError(f"unknown guidance law {preference!r}; allowed: {', '.join(map(repr, known))}")
    # the preferred law (registered ones first, the latest first), then the fallbacks in order
    wanted = [(preference, [*reversed(_registered), *_BUILT_IN]), *((name, _BUILT_IN) for name in _FALLBACK)]
    for name, entries in wanted:
        for entry in entries:
            if entry.name == name and entry.flies(plan):
                return entry.build(plan, turn_radius)
    raise ValueError(f"no guidance law flies this {plan.method!r} plan (its path has {len(plan.path)} vertices)")
