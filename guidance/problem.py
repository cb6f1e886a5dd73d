"""A planning problem as one validated value, the checks of whether it is well posed, and what a planner declares.

:class:`PlanningProblem` holds the end points, the threats and the constraints; it is validated
once, at construction, with errors that name the offending field. :func:`check_well_posed` says
whether *any* path can solve it (a length not below the distance, end points within a keep-in
range, an optimum that exists: Theorems 3.3.1 and 4.2.1, Remark 5.3.1), without solving anything.
:class:`PlannerEntry` is what a planner module declares: its name, which problems it solves and
how (the registry of :mod:`rosefly.guidance.planners` holds them).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import KW_ONLY, dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from . import checks
from .closed_form import go_around_cost
from .errors import InfeasiblePlanError, LengthBoundError, NoOptimalPathError, PlanningError, PlanningTypeError
from .checks import finite
from .frame import ThreatFrame
from .line_of_sight import STANDARD_REFRACTION
from .masking import TerrainMasking
from .signature import Signature
from .terrain import Terrain
from .threats import Threat

if TYPE_CHECKING:  # annotations only: plan.py does not depend on problems
    from .plan import Plan

__all__ = ["PlanningProblem", "PlannerEntry", "as_problem", "check_well_posed", "one_threat_refusal", "unsupported_option_refusal", "signature_refusal", "terrain_refusal", "require", "optimum_exists",
           "STRAIGHT_ONLY",
           "no_optimum", "EXISTENCE_MARGIN"]

# A start or goal within this fraction of the start-goal distance (at least 1 m) of a threat lies on it.
_ON_THREAT = 1e-9
# A length this far below the straight-line distance (relative) is below it, not round-off.
_BELOW_DISTANCE = 1e-12
# A start or goal this far beyond max_range (relative) is outside it.
_BEYOND_RANGE = 1e-12

STRAIGHT_ONLY = 1e-9
"""A length limit within this fraction above the start-goal distance leaves only the straight segment
(the planners fly it: minimax does, and SLSQP cannot tell a path 1e-9 longer from it)."""

EXISTENCE_MARGIN = 1e-6
"""A goal within this angle (rad) of the existence limit about a threat counts as at it.

Coordinates to a millimetre at 10 km carry ~1e-7 rad, so such a problem cannot be told from one at
the limit; and just inside it the optimum runs out to ``r0 / sin(phi)**(1/k)``, a hundred start
ranges at 1e-6 rad (Eq. 3.46): no planner should be asked for it without a length constraint.
"""


def optimum_exists(theta_f: float, exponent: int) -> bool:
    """Whether the unconstrained optimum exists about one threat: ``theta_f`` (rad) below ``pi / k``.

    Theorems 3.3.1 (radar, 60 deg) and 4.2.1 (passive sensor, 180 deg), less :data:`EXISTENCE_MARGIN`.
    """
    return theta_f < math.pi / (exponent - 1) - EXISTENCE_MARGIN


def _point(value: ArrayLike, name: str) -> tuple[float, float]:
    return checks.east_north(value, name)


def _length(value: float | None, name: str) -> float | None:
    """A length constraint (m) as a float, None kept (:func:`~rosefly.guidance.checks.distance`)."""
    return None if value is None else checks.distance(value, name)


def _positive(value: float | None, name: str, what: str) -> float | None:
    """``value`` as a float, None kept; a PlanningError on ``name`` unless finite and > 0 (``what``
    is the allowed value in words, e.g. ``"a finite length > 0 m"``)."""
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise PlanningError(f"{name} must be {what}, got {value!r}", field=name)
    return number


@dataclass(frozen=True)
class PlanningProblem:
    """A minimum-exposure planning problem: from ``start`` to ``goal`` past ``threats``.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m (stored as tuples of float).
    threats : Threat or iterable of Threat
        The sensors to avoid (stored as a tuple).
    max_length : float, optional
        Fuel limit: the path is no longer than this, m.
    length : float, optional
        Exact path length (arrival time times speed), m. At most one of ``max_length`` and
        ``length``.
    max_range : float, optional
        Keep-in: the path stays within this distance of every threat, m (Sec. 5.2.2). The three
        lengths are at most :data:`~rosefly.guidance.checks.MAX_LENGTH` (1e8 m), the end points within
        :data:`~rosefly.guidance.checks.MAX_COORDINATE` (1e7 m) of the origin.
    length_weight : float, optional
        A weight on length, exposure per metre (m**-4 for radars of power 1): the problem is then
        ``min integral (G + length_weight) ds``, which is also time-weighted exposure at constant
        speed. ``plan.cost`` stays the exposure alone.
    signature : Signature, optional
        The aircraft's radar cross-section by aspect
        (:mod:`rosefly.guidance.signature`): the problem is then the signature-weighted exposure
        ``integral sigma(aspect) P / r**4 ds`` of level, unbanked flight with the heading along the
        path (:mod:`rosefly.guidance.signature_exposure`), at slant range. None (default): the
        isotropic planar problem of the dissertation, unchanged.
    altitude : float, optional
        Flight height, m, in the frame of the threats' ``up`` (required with ``signature``, finite,
        above every threat's ``up``). With ``terrain``: the flight's height above sea level. Not
        allowed without either.
    terrain : Terrain, optional
        The ground under the flight (issue 24): the exposure then counts a threat only while the
        terrain does not hide the aircraft from it (:mod:`rosefly.guidance.masking`), at the 3D range.
        Needs the flight height: ``altitude`` (above sea level) or ``above_ground``; the threats'
        ``up`` are heights above sea level. Planned by ``"global"`` only.
    above_ground : float, optional
        With ``terrain``: the flight's height above the terrain under it, m (> 0).
    refraction : float
        With ``terrain``: the effective-Earth factor ``k`` of the threats' line of sight (4/3).

    Raises
    ------
    PlanningError
        A field that is not allowed; ``error.field`` names it (``"start"``, ``"goal"``,
        ``"threats"``, ``"max_length"``, ``"length"``, ``"max_range"``, ``"length_weight"``, ``"signature"``,
        ``"altitude"``, ``"terrain"``, ``"above_ground"`` or ``"refraction"``).
    PlanningTypeError
        A threat that is not a :class:`~rosefly.guidance.threats.Threat` (also a ``TypeError``).

    Notes
    -----
    Constraints to come (an arrival time, a speed) are further
    keyword fields with a default of None: a problem that does not use them is unchanged.
    """

    start: tuple[float, float]
    goal: tuple[float, float]
    threats: tuple[Threat, ...]
    _: KW_ONLY
    max_length: float | None = None
    length: float | None = None
    max_range: float | None = None
    length_weight: float | None = None
    signature: Signature | None = None
    altitude: float | None = None
    terrain: Terrain | None = None
    above_ground: float | None = None
    refraction: float = STANDARD_REFRACTION

    def __post_init__(self) -> None:
        start, goal = _point(self.start, "start"), _point(self.goal, "goal")
        threats = (self.threats,) if isinstance(self.threats, Threat) else self.threats
        try:
            threats = tuple(threats)
        except TypeError:
            raise PlanningTypeError(f"threats must be a Threat or an iterable of Radar or PassiveSensor "
                                    f"objects, got {type(self.threats).__name__}", field="threats") from None
        if not threats:
            raise PlanningError("a planning problem needs at least one threat", field="threats")
        for t in threats:
            if not isinstance(t, Threat):
                raise PlanningTypeError(f"threats must be Radar or PassiveSensor objects, got {type(t).__name__}",
                                        field="threats")
        distance = math.hypot(goal[0] - start[0], goal[1] - start[1])
        if distance == 0.0:
            raise PlanningError(f"start and goal are the same point {start} m: nothing to plan", field="goal")
        for name, point in (("start", start), ("goal", goal)):
            _check_clear_of_threats(point, name, threats, distance)
        constraints = {name: _length(getattr(self, name), name) for name in ("max_length", "length", "max_range")}
        if constraints["max_length"] is not None and constraints["length"] is not None:
            raise PlanningError("give either max_length (a fuel limit) or length (an exact length), not both",
                                field="length")
        constraints["length_weight"] = _positive(self.length_weight, "length_weight",
                                                 "a finite exposure per metre > 0")
        if self.terrain is None:
            constraints["altitude"] = _altitude(self.signature, self.altitude, threats)
            if self.above_ground is not None:
                raise PlanningError(f"above_ground = {self.above_ground!r} is given without terrain: a height above "
                                    "the terrain needs terrain= (a Terrain)", field="above_ground")
            if self.refraction != STANDARD_REFRACTION:
                raise PlanningError(f"refraction = {self.refraction!r} is given without terrain: the line of sight "
                                    "over terrain needs terrain= (a Terrain)", field="refraction")
        else:
            constraints.update(_terrain_fields(self, threats, start, goal))
        for name, value in (("start", start), ("goal", goal), ("threats", threats), *constraints.items()):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_polar", {})  # frames computed so far, by threat index (not a field)

    @property
    def masking(self) -> TerrainMasking | None:
        """What the terrain hides of the flight from each threat (its masking rasters, made once); None
        without terrain."""
        if self.terrain is None:
            return None
        if "_masking" not in self.__dict__:
            object.__setattr__(self, "_masking", TerrainMasking(self.terrain, self.threats, altitude=self.altitude,
                                                                above_ground=self.above_ground,
                                                                refraction=self.refraction))
        return self.__dict__["_masking"]

    @property
    def distance(self) -> float:
        """Straight-line distance from start to goal, m."""
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])

    @property
    def bounded(self) -> bool:
        """Whether any constraint bounds the path (``max_length``, ``length`` or ``max_range``)."""
        return self.max_length is not None or self.length is not None or self.max_range is not None

    @property
    def has_length_term(self) -> bool:
        """Whether the problem prices or limits length: ``max_length``, ``length`` or ``length_weight``."""
        return self.max_length is not None or self.length is not None or self.length_weight is not None

    @property
    def signature_weighted(self) -> bool:
        """Whether the exposure is weighted by the aircraft's cross-section (``signature`` given)."""
        return self.signature is not None

    @property
    def length_limit(self) -> tuple[str, float] | None:
        """The length constraint as ``(name, value in m)``: ``max_length`` or ``length``; None without one."""
        if self.length is not None:
            return "length", self.length
        if self.max_length is not None:
            return "max_length", self.max_length
        return None

    def polar(self, index: int = 0) -> tuple[ThreatFrame, float, float, float]:
        """The polar frame of ``threats[index]`` with the start range, goal range (m) and goal angle (rad).

        See :meth:`rosefly.guidance.frame.ThreatFrame.from_points` (computed once per threat).
        """
        if index not in self._polar:
            self._polar[index] = ThreatFrame.from_points(self.threats[index].position, self.start, self.goal)
        return self._polar[index]


def _altitude(signature: object, altitude: object, threats: tuple[Threat, ...]) -> float | None:
    """The validated flight height (m) of a signature-weighted problem; None without a signature."""
    if signature is None:
        if altitude is not None:
            raise PlanningError(f"altitude = {altitude!r} is given without a signature: the isotropic problem is "
                                "planar (give signature= too, or leave altitude out)", field="altitude")
        return None
    if not isinstance(signature, Signature):
        raise PlanningTypeError(f"signature must be a Signature (SphereRCS, EllipsoidRCS, TabulatedRCS or any "
                                f"object with .rcs(los_body)), got {type(signature).__name__}", field="signature")
    if altitude is None:
        raise PlanningError("a signature-weighted problem needs altitude (the flight height in m, in the frame of "
                            "the threats' up): the aspect the aircraft shows a radar depends on it",
                            field="altitude")
    try:
        height = float(altitude)
    except (TypeError, ValueError):
        height = math.nan
    if isinstance(altitude, bool) or not math.isfinite(height):
        raise PlanningError(f"altitude must be a finite height in m, got {altitude!r}", field="altitude")
    for j, threat in enumerate(threats):
        if not height > threat.up:
            raise PlanningError(f"altitude = {height:.9g} m must lie above every threat's up: the {threat.label} "
                                f"threats[{j}] is at up = {threat.up:.9g} m (the plan assumes level flight above "
                                "the threats)", field="altitude")
    return height


def _terrain_fields(problem: PlanningProblem, threats: tuple[Threat, ...], start: tuple[float, float],
                    goal: tuple[float, float]) -> dict[str, object]:
    """The validated terrain, flight height and refraction of a problem over terrain."""
    if not isinstance(problem.terrain, Terrain):
        raise PlanningTypeError(f"terrain must be a Terrain (rosefly.guidance.Terrain), got "
                                f"{type(problem.terrain).__name__}", field="terrain")
    if problem.signature is not None:
        raise PlanningError("a signature-weighted problem over terrain is not planned: give signature or terrain, "
                            "not both", field="signature")
    if (problem.altitude is None) == (problem.above_ground is None):
        raise PlanningError("a problem over terrain needs the flight height as exactly one of altitude (m above sea "
                            f"level) and above_ground (m above the terrain), got altitude={problem.altitude!r}, "
                            f"above_ground={problem.above_ground!r}", field="altitude")
    out: dict[str, object] = {"refraction": _positive(problem.refraction, "refraction",
                                                      "a finite effective-Earth factor > 0 (4/3: standard)")}
    if problem.altitude is not None:
        if isinstance(problem.altitude, bool):
            raise PlanningError(f"altitude must be a finite height in m, got {problem.altitude!r}", field="altitude")
        out["altitude"] = finite(problem.altitude, "altitude", "m above sea level")
        for name, (east, north) in (("start", start), ("goal", goal)):
            ground = float(problem.terrain.elevation(east, north))
            if out["altitude"] < ground:
                raise PlanningError(f"altitude = {out['altitude']:.9g} m lies below the terrain at the {name} "
                                    f"({ground:.1f} m above sea level): the flight would start or end underground",
                                    field="altitude")
    else:
        out["above_ground"] = _positive(problem.above_ground, "above_ground", "a finite height > 0 m above the terrain")
    return out


def _check_clear_of_threats(point: tuple[float, float], name: str, threats: Iterable[Threat], scale: float) -> None:
    """A start or goal within 1e-9 of the problem's size (``scale``, m) of a threat is on it."""
    for j, threat in enumerate(threats):
        if math.hypot(point[0] - threat.east, point[1] - threat.north) <= _ON_THREAT * max(scale, 1.0):
            raise PlanningError(
                f"the {name} ({point[0]:.9g}, {point[1]:.9g}) m lies on a {threat.label} at ({threat.east:.9g}, "
                f"{threat.north:.9g}) m (threats[{j}]): a path whose {name} lies on the {threat.label} has "
                "infinite exposure", field=name)


def _check_segment_clear(problem: PlanningProblem, name: str) -> None:
    """Raise when the straight segment, the only path a length limit ``name`` at the distance leaves, runs
    through a threat (within :data:`_ON_THREAT` of the distance): its exposure is infinite (found by
    fuzzing: minimax returned a plan of infinite cost, issue 30)."""
    s, f = np.asarray(problem.start), np.asarray(problem.goal)
    d = problem.distance
    for j, threat in enumerate(problem.threats):
        u = min(max(float((threat.position - s) @ (f - s)) / d**2, 0.0), 1.0)
        if math.hypot(*(s + u * (f - s) - threat.position)) <= _ON_THREAT * max(d, 1.0):
            raise InfeasiblePlanError(
                f"{name} = {problem.length_limit[1]:.9g} m leaves only the straight segment from start to goal "  # type: ignore[index]
                f"({d:.9g} m), and it runs through the {threat.label} at ({threat.east:.9g}, {threat.north:.9g}) m "
                f"(threats[{j}]): its exposure is infinite; allow a longer path", field=name)


def as_problem(start: PlanningProblem | ArrayLike, goal: ArrayLike | None = None,
               threats: Threat | Iterable[Threat] | None = None, **constraints: float | None) -> PlanningProblem:
    """A :class:`PlanningProblem` given as one, or as its fields (what every planner function accepts).

    Parameters
    ----------
    start : PlanningProblem or array_like
        A problem (then nothing else is given), or the start, m.
    goal, threats : optional
        The rest of the problem when ``start`` is a point.
    **constraints
        ``max_length``, ``length``, ``max_range`` (m or None), ``length_weight`` (exposure per m or None).
    """
    if isinstance(start, PlanningProblem):
        if goal is not None or threats is not None or any(v is not None for v in constraints.values()):
            raise PlanningError("give either a PlanningProblem or start, goal, threats and constraints, not both")
        return start
    if goal is None or threats is None:
        raise PlanningError("a planning problem needs start, goal and threats (or one PlanningProblem)",
                            field="goal" if goal is None else "threats")
    return PlanningProblem(start, goal, threats, **constraints)


def one_threat_refusal(problem: PlanningProblem, method: str) -> str | None:
    """Why a planner of one isotropic threat in the open plane (``method``: the closed form, the
    constrained planner) cannot take ``problem``: a signature (:func:`signature_refusal`), several
    threats, a keep-in range or a length weight; else None."""
    signature = signature_refusal(problem, method)
    if signature is not None:
        return signature
    if len(problem.threats) != 1:
        return (f"method {method!r} handles exactly one threat, got {len(problem.threats)}; use method 'direct' "
                "(or 'auto') for several threats")
    return unsupported_option_refusal(problem, method)


def signature_refusal(problem: PlanningProblem, method: str) -> str | None:
    """Why ``method``, a planner derived for an isotropic target, cannot take a signature-weighted
    problem; None for an isotropic one.

    The closed form (Eq. 3.4 / 4.4), the constrained extremals (ch. V), the keep-in pieces and the
    Euler-Lagrange extremals (Eq. 6.21-6.22) all integrate ``P / r**n``, a rate of position alone; with a
    signature the rate ``sigma(aspect) P / r**4`` depends on the heading too, and none of those
    derivations holds.
    """
    if problem.signature is None:
        return None
    return (f"method {method!r} does not apply to a signature-weighted problem: the integrand sigma(aspect) P / r**4 "
            "depends on the heading, and its Euler-Lagrange derivation assumes an isotropic target; use method "
            "'direct' or 'global' (or 'auto')")


def unsupported_option_refusal(problem: PlanningProblem, method: str, *, auto: bool = True) -> str | None:
    """Why ``method`` cannot take ``problem``'s keep-in range or length weight (it takes neither); else None.

    ``auto=False`` for a planner that "auto" never picks: the message then does not offer "auto".
    """
    alternative = " (or 'auto')" if auto else ""
    if problem.max_range is not None:
        return f"method {method!r} does not take max_range; use method 'direct'{alternative}"
    if problem.length_weight is not None:
        return f"method {method!r} does not take length_weight; use method 'global' or 'direct'{alternative}"
    return None

def check_well_posed(problem: PlanningProblem, *, local: bool = False) -> None:
    """Raise when no path at all solves ``problem``; cheap (no planner runs).

    ``local=True`` is for planners that refine a given guess to a local extremal (the
    Euler-Lagrange boundary-value problem): they need no global minimiser, so several threats
    without a length term or bound are allowed.

    Raises
    ------
    LengthBoundError
        ``max_length`` or ``length`` below the straight-line distance (Remark 5.3.1); ``field``
        names it.
    InfeasiblePlanError
        A start or goal farther than ``max_range`` from a threat (``field = "max_range"``).
    NoOptimalPathError
        One threat at ``theta_f >= 60 deg`` (radar) or ``180 deg`` (passive sensor), or within
        :data:`EXISTENCE_MARGIN` of it, and no constraint at all: only an infimum exists
        (Theorems 3.3.1, 4.2.1).
    PlanningError
        Several threats and neither a length term (``max_length``, ``length``, ``length_weight``)
        nor a bound (``max_range``): whether a minimiser exists is then a global question, and for
        the dissertation's two radars at (0, 0) and (1, 0), start (-0.5, -0.5) and goal (0.5, 0.5)
        none does (ever wider detours lower the cost towards an infimum at infinity); ``field``
        None.
    """
    limit = problem.length_limit
    d = problem.distance
    if limit is not None and limit[1] < d * (1.0 - _BELOW_DISTANCE):
        name, value = limit
        raise LengthBoundError(
            f"{name} = {value:.9g} m is shorter than the straight line from start to goal: below the "
            f"straight-line distance {d:.9g} m no path exists (Remark 5.3.1)",
            length=value, bound=d, which="distance", field=name)
    if limit is not None and limit[1] <= d * (1.0 + STRAIGHT_ONLY):
        _check_segment_clear(problem, limit[0])
    if problem.max_range is not None:
        for t in problem.threats:
            for name, (east, north) in (("start", problem.start), ("goal", problem.goal)):
                r = math.hypot(east - t.east, north - t.north)
                if r > problem.max_range * (1.0 + _BEYOND_RANGE):
                    raise InfeasiblePlanError(
                        f"the {name} is {r:.6g} m from the {t.label} at ({t.east:g}, {t.north:g}) m, beyond "
                        f"max_range = {problem.max_range:.6g} m (the path must stay within max_range of every "
                        "threat)", field="max_range")
    if len(problem.threats) > 1 and not (problem.bounded or problem.has_length_term or local):
        raise PlanningError(
            f"{len(problem.threats)} threats and no length term or bound: a minimum-exposure path need not exist "
            "(for two radars at (0, 0) and (1, 0), start (-0.5, -0.5) and goal (0.5, 0.5) ever wider detours "
            "lower the cost towards an infimum at infinity, Sec. 6.3). Add a length term (max_length, length or "
            "length_weight) or a bound (max_range)")
    if len(problem.threats) == 1 and not (problem.bounded or problem.has_length_term):
        error = no_optimum(problem)
        if error is not None:
            raise error


def no_optimum(problem: PlanningProblem) -> NoOptimalPathError | None:
    """For a one-threat problem, the error that says no unconstrained optimum exists; None when one does."""
    threat = problem.threats[0]
    _, r0, rf, theta_f = problem.polar()
    if optimum_exists(theta_f, threat.exponent):
        return None
    return NoOptimalPathError(theta_f=theta_f, exponent=threat.exponent,
                              infimum_cost=threat.power * go_around_cost(r0, rf, threat.exponent))


@dataclass(frozen=True)
class PlannerEntry:
    """What a planner module declares for the registry.

    Attributes
    ----------
    name : str
        The method name :func:`rosefly.guidance.plan` takes.
    accepts : callable
        ``accepts(problem) -> str | None``: None when the planner solves ``problem`` as posed,
        else why not (and what to use instead). Cheap: no solve.
    solve : callable
        ``solve(problem, **options) -> Plan`` for a problem it accepts.
    options : tuple of str
        The keyword options ``solve`` takes besides the problem (``plan(..., options=)``), e.g.
        minimax's re-planning ``step``; none by default.
    terrain : bool
        Whether the planner plans over terrain (a problem with ``terrain``: the exposure counts only
        what the hills do not hide); False by default, and such a problem is then refused for it
        (:func:`terrain_refusal`) before its ``accepts`` is asked.
    """

    name: str
    accepts: Callable[[PlanningProblem], str | None]
    solve: Callable[..., "Plan"]
    options: tuple[str, ...] = ()
    terrain: bool = False


def terrain_refusal(problem: PlanningProblem, entry: PlannerEntry) -> str | None:
    """Why ``entry``'s planner cannot take ``problem``'s terrain (it plans over open ground); else None."""
    if problem.terrain is None or entry.terrain:
        return None
    return (f"method {entry.name!r} plans over open ground: it does not know what the terrain hides; a problem with "
            "terrain is planned by method 'global' (or 'auto')")


def require(problem: PlanningProblem, entry: PlannerEntry) -> None:
    """Raise unless ``problem`` is well posed and ``entry``'s planner accepts it.

    Raises
    ------
    PlanningError
        From :func:`check_well_posed`, or the planner's reason with ``field = "method"``.
    """
    check_well_posed(problem)
    reason = terrain_refusal(problem, entry) or entry.accepts(problem)
    if reason is not None:
        raise PlanningError(reason, field="method")
