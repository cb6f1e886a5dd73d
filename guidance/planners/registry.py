"""The registry of planners and ``plan()``, the one entry point to them.

Each planner module declares a :class:`~rosefly.guidance.problem.PlannerEntry` (its name, which problems
it accepts, how it solves them); the registry lists them in the order ``method="auto"`` tries
them, and a planner is added with one more module and one more entry (or, from a test or a
notebook, :func:`register_planner`). The built-in order reproduces the dispatch of the
dissertation's planners:

1. ``"closed-form"``: one threat, no constraint active (Theorems 3.3.1 and 4.2.1);
2. ``"constrained"``: one threat with an active fuel limit or an exact length (ch. V);
3. ``"global"``: several threats (or a length weight) with a length term or a keep-in range: the
   cheapest homotopy class, found on a grid and refined (:mod:`rosefly.guidance.planners.global_planner`);
4. ``"keep-in"``: one threat with a binding keep-in range, in closed form (extremal, circle,
   extremal: :mod:`rosefly.guidance.planners.keep_in`);
5. ``"direct"``: anything else (Sec. 5.2).

``"minimax"`` (Sec. 6.4, :mod:`rosefly.guidance.planners.minimax`) and ``"voronoi"`` (Fig. 6.5, the
Voronoi-graph baseline, :mod:`rosefly.guidance.planners.voronoi`) follow ``"direct"``, which accepts every
well-posed problem: they are reached by name only.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import checks
from ..errors import PlanningError
from ..numerics.blas_threads import single_blas_thread
from ..plan import Plan
from ..problem import PlannerEntry, PlanningProblem, as_problem, check_well_posed, terrain_refusal
from ..registry import LiveNames
from ..signature import Signature
from ..line_of_sight import STANDARD_REFRACTION
from ..terrain import Terrain
from ..threats import Threat
from ..goal_curves import GoalCurve
from ..threats import threat_list
from . import closed_form_plan, constrained, direct, global_planner, keep_in, minimax, variable_end, voronoi

__all__ = ["PlannerEntry", "METHODS", "AUTO", "planner_names", "register_planner", "unregister_planner", "planner",
           "check_problem", "check_options", "plan"]

AUTO = "auto"
"""The method name that lets :func:`plan` choose."""

_BUILT_IN = (closed_form_plan.ENTRY, constrained.ENTRY, global_planner.ENTRY, keep_in.ENTRY, direct.ENTRY, minimax.ENTRY,
              voronoi.ENTRY)
_REGISTRY: list[PlannerEntry] = list(_BUILT_IN)


def planner_names() -> tuple[str, ...]:
    """``"auto"`` and the names of the registered planners, in the order ``"auto"`` tries them."""
    return (AUTO, *(e.name for e in _REGISTRY))


METHODS: Sequence[str] = LiveNames(planner_names)
"""Planner names accepted by :func:`plan`: ``"auto"``, ``"closed-form"``, ``"constrained"``, ``"global"``,
``"keep-in"``, ``"direct"``, ``"minimax"``, ``"voronoi"`` and any registered later."""


def register_planner(entry: PlannerEntry) -> PlannerEntry:
    """Add a planner at the end of the registry: :func:`plan` takes its name as ``method``.

    ``"auto"`` tries it after the built-in planners; since ``"direct"`` accepts every well-posed
    problem, it is reached by name (a planner that ``"auto"`` should prefer goes into the static
    registry of this module, before ``"direct"``).

    Parameters
    ----------
    entry : PlannerEntry

    Returns
    -------
    PlannerEntry
        ``entry``.

    Raises
    ------
    ValueError
        A name already registered, or ``"auto"``.
    """
    if not isinstance(entry, PlannerEntry):
        raise TypeError(f"register_planner takes a PlannerEntry, got {type(entry).__name__}")
    if entry.name in planner_names():
        raise ValueError(f"a planner named {entry.name!r} is already registered")
    _REGISTRY.append(entry)
    return entry


def unregister_planner(name: str) -> PlannerEntry:
    """Remove a planner added by :func:`register_planner` (the built-in ones stay).

    Returns
    -------
    PlannerEntry
        What was removed.

    Raises
    ------
    ValueError
        No such registered planner, or a built-in one.
    """
    for i, entry in enumerate(_REGISTRY):
        if entry.name == name and i >= len(_BUILT_IN):
            return _REGISTRY.pop(i)
    raise ValueError(f"no planner named {name!r} was registered (built-in planners cannot be removed)")


def planner(name: str) -> PlannerEntry:
    """The registered planner ``name``.

    Raises
    ------
    PlanningError
        An unknown name (``field = "method"``).
    """
    for entry in _REGISTRY:
        if entry.name == name:
            return entry
    raise PlanningError(f"unknown planning method {name!r}; available: {', '.join(planner_names())}",
                        field="method")


def check_problem(problem: PlanningProblem, method: str = AUTO) -> str:
    """The planner :func:`plan` would use for ``problem``, or why none can solve it; no solve is run.

    Parameters
    ----------
    problem : PlanningProblem
    method : str
        ``"auto"`` or a registered planner name.

    Returns
    -------
    str
        The name of the planner.

    Raises
    ------
    LengthBoundError
        A length constraint below the straight-line distance (``field`` names it).
    InfeasiblePlanError
        End points beyond ``max_range`` of a threat (``field = "max_range"``).
    NoOptimalPathError
        One threat beyond the existence limit and no constraint (``field`` None).
    PlanningError
        An unknown method, or a method that does not solve the problem as posed (``field =
        "method"``); with ``"auto"``, no planner that does (``field`` None).
    """
    if not isinstance(problem, PlanningProblem):
        raise TypeError(f"check_problem takes a PlanningProblem, got {type(problem).__name__}")
    if method != AUTO:
        entry = planner(method)
    check_well_posed(problem)
    if method != AUTO:
        reason = terrain_refusal(problem, entry) or entry.accepts(problem)
        if reason is not None:
            raise PlanningError(reason, field="method")
        return entry.name
    reasons = []
    for entry in _REGISTRY:
        reason = terrain_refusal(problem, entry) or entry.accepts(problem)
        if reason is None:
            return entry.name
        reasons.append(f"{entry.name}: {reason}")
    raise PlanningError("no registered planner solves this problem (" + "; ".join(reasons) + ")")


@single_blas_thread()  # the same plan whatever BLAS threads the caller runs (.blas_threads)
def plan(start: PlanningProblem | ArrayLike, goal: ArrayLike | GoalCurve | None = None,
         threats: Threat | Iterable[Threat] | None = None, *, method: str = AUTO,
         max_length: float | None = None, length: float | None = None,
         max_range: float | None = None, length_weight: float | None = None,
         signature: Signature | None = None, altitude: float | None = None,
         terrain: Terrain | None = None, above_ground: float | None = None,
         refraction: float = STANDARD_REFRACTION, options: Mapping[str, Any] | None = None) -> Plan:
    """Plan a minimum-exposure path: ``plan(problem, method=...)`` or ``plan(start, goal, threats, ...)``.

    Parameters
    ----------
    start : PlanningProblem or array_like, shape (2,)
        A :class:`~rosefly.guidance.problem.PlanningProblem` (then no goal, threats or constraints), or
        the east/north start, m.
    goal : array_like, shape (2,), or GoalCurve, optional
        East/north goal, m; or a :class:`~rosefly.guidance.goal_curves.GoalLine` (a border) or
        :class:`~rosefly.guidance.goal_curves.GoalCircle` (leave a lethality circle): the variable end
        point of Sec. 8.3, the best point of the curve for the chosen method
        (:func:`~rosefly.guidance.planners.variable_end.plan_to_curve`: ``plan.details`` gains
        ``end_parameter`` and ``transversality``, 0 where the path meets the curve orthogonally).
    threats : Threat or iterable of Threat, optional
        The sensors to avoid.
    method : str
        ``"auto"`` picks the first registered planner that accepts the problem: the closed form
        for one threat when no constraint is active, ``"constrained"`` for one threat with an
        active length constraint, ``"global"`` for several threats, ``"keep-in"`` for one threat
        with a binding keep-in range, ``"direct"`` for the rest. Any other name of
        :data:`METHODS` forces that planner.
    max_length : float, optional
        Fuel limit: the plan is no longer than this, m (the direct method holds it to 1e-8
        relative, its solver's feasibility tolerance).
    length : float, optional
        Exact path length (arrival time times speed), m.
    max_range : float, optional
        Keep-in: the path stays within this distance of every threat, m (Sec. 5.2.2).
    length_weight : float, optional
        Exposure per metre: minimise ``integral (G + length_weight) ds`` (``plan.cost`` stays the
        exposure).
    signature : Signature, optional
        The aircraft's radar cross-section by aspect (issue 23): minimise the signature-weighted
        exposure ``integral sigma(aspect) P / r**4 ds`` at slant range, in level unbanked flight with
        the heading along the path at ``altitude``. The closed form, constrained, keep-in, minimax and
        extremal planners assume an isotropic target and refuse it; ``"auto"`` then picks
        ``"direct"`` (one threat) or ``"global"`` (several). ``plan.cost`` is the weighted exposure
        (m^-1 for a radar of power 1 and sigma in m^2), ``plan.details["signature_weighted"]`` True.
    altitude : float, optional
        Flight height, m, in the frame of the threats' ``up``; required with ``signature`` (above
        every threat's ``up``); with ``terrain`` the flight's height above sea level; refused without
        either.
    terrain : Terrain, optional
        The ground under the flight (issue 24): the exposure counts a threat only while the terrain
        does not hide the aircraft from it (3D range, the threats' ``up`` above sea level), so the plan
        uses valleys and ridges. Needs ``altitude`` (m above sea level) or ``above_ground``; planned by
        ``"global"`` (``"auto"`` picks it, also for one threat); every other planner refuses it.
        ``plan.cost`` is the masked exposure with the masking-altitude rasters' visibility
        (:class:`~rosefly.guidance.masking.TerrainMasking`); score a path by the ray test with
        :func:`~rosefly.guidance.masking.masked_path_exposure`.
    above_ground : float, optional
        With ``terrain``: the flight's height above the terrain under it, m (> 0).
    refraction : float
        With ``terrain``: the effective-Earth factor of the line of sight (4/3).
    options : mapping, optional
        Options of the chosen planner (its :attr:`PlannerEntry.options`), e.g. ``{"step": 2400.0}``
        for ``"minimax"``'s re-planning step (m).

    Returns
    -------
    Plan
        ``plan.cost`` is the exact exposure of ``plan.path`` (power-weighted, m**-3 for a radar
        of power 1); for closed-form plans it equals the analytic optimum to about 1e-7
        (``plan.diagnostics["exact_cost"]``). ``plan.solution`` is the planner's own result.

    Raises
    ------
    NoOptimalPathError
        A radar with ``theta_f >= 60 deg`` (or a passive sensor at 180 deg) and no length limit.
    PlanningError
        Start or goal on a threat, start equal to goal, bad options, or a method that cannot
        solve the problem as posed (see :func:`check_problem`); ``error.field`` names the field.

    Notes
    -----
    The iterative planners' iterates depend on the order in which BLAS sums, so on its number of
    threads (the direct planner may converge with two and stop short with one): :mod:`rosefly.sim`
    plans with one (``threadpoolctl.threadpool_limits(1, "blas")``, set in the main thread after this
    package is imported: a limit covers the BLAS libraries loaded when it is set), and so should a
    caller who wants the same plan on every machine.

    Examples
    --------
    >>> from rosefly import guidance as g
    >>> radar = g.Radar(east=0.0, north=0.0)
    >>> p = g.plan((10000.0, 0.0), (7071.07, 7071.07), [radar])
    >>> p.method, f"{p.cost:.4e}", round(p.length)
    ('closed-form', '6.1592e-13', 13229)
    >>> g.plan((10000.0, 0.0), (7071.07, 7071.07), [radar], length=17198.0).method
    'constrained'
    """
    if isinstance(goal, GoalCurve):
        return _plan_to_curve(start, goal, threats, method=method, max_length=max_length, length=length,
                              max_range=max_range, length_weight=length_weight, signature=signature,
                              altitude=altitude, terrain=terrain, above_ground=above_ground,
                              refraction=refraction, options=options)
    over = {} if terrain is None and above_ground is None and refraction == STANDARD_REFRACTION else {"terrain": terrain, "above_ground": above_ground,
                                                                 "refraction": refraction}
    problem = as_problem(start, goal, threats, max_length=max_length, length=length, max_range=max_range,
                         length_weight=length_weight, signature=signature, altitude=altitude, **over)
    entry = planner(check_problem(problem, method))
    options = dict(options or {})
    check_options(entry, options)
    return entry.solve(problem, **options)


def check_options(entry: PlannerEntry, options: Mapping[str, Any]) -> None:
    """Raise unless every name of ``options`` is one of ``entry``'s options (no solve is run).

    Raises
    ------
    PlanningError
        Naming the first unknown option (``field``) and what the planner takes.
    """
    unknown = [name for name in options if name not in entry.options]
    if unknown:
        takes = ", ".join(repr(o) for o in entry.options) or "none"
        raise PlanningError(f"method {entry.name!r} takes no option {unknown[0]!r}; its options: {takes}",
                            field=unknown[0])


CURVE_REFUSALS = {
    "length": "a path of an exact length longer than the best one may cross the curve before its end, where "
              "the flight would end (the best path to the curve is the shorter one that stops there)",
    "max_range": "a keep-in range is checked against each end point, and the search over the curve has no "
                 "bound on how long that takes",
}
"""Problem fields :func:`plan` refuses with a goal curve, and why."""


def _plan_to_curve(start: PlanningProblem | ArrayLike, curve: GoalCurve, threats: Threat | Iterable[Threat] | None,
                   **kwargs: Any) -> Plan:
    """:func:`plan` to the best point of a goal curve (Sec. 8.3's variable end point)."""
    if isinstance(start, PlanningProblem) or threats is None:
        raise PlanningError("a goal curve needs start and threats, not a PlanningProblem", field="goal")
    origin = np.asarray(checks.east_north(start, "start"))  # (a start at inf reached the curve's maths before)
    for field, why in CURVE_REFUSALS.items():
        if kwargs.get(field) is not None:
            raise PlanningError(f"{field} with a goal curve: {why}; allowed: max_length (a fuel limit) or "
                                "length_weight", field=field)
    scale = max([float(np.hypot(*(t.position - origin))) for t in threat_list(threats)] + [curve.distance_to(origin)])
    return variable_end.plan_to_curve(lambda end: plan(start, end, threats, **kwargs), origin, curve, scale,
                                      length_weight=kwargs.get("length_weight"))
