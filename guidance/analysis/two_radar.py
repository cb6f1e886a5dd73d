"""Two radars: go between or go around? (Hebert Sec. 6.3.1, App. C; Lemma 6.3.1, Theorem 6.3.1, Table 6.1.)

**Equal powers.** Two radars of power 1 at ``(0, +a)`` and ``(0, -a)``; the Voronoi edge is the
``x`` axis, an extremal of the exposure (App. C; by symmetry the curvature ``d ln G / dn``
vanishes on it). A point ``x = a tan(theta)`` on it is seen from either radar at ``theta`` from the
radar axis. Going *between* from ``A`` (``x = -a tan theta_o``) to ``B`` (``x = a tan theta_f``)
costs (Eq. 6.27)

    J_between = 2 int dx / (a**2 + x**2)**2 = (theta_o + theta_f + sin(2 theta_o)/2 + sin(2 theta_f)/2) / a**3,

going *around* (out to infinity along the edge and back from the other end) costs the rest of
the whole line's ``pi / a**3`` (Eq. 6.28), and ``D = J_between / J_around`` (Eq. 6.30) decides:
between when ``D < 1``. In the symmetric case ``theta_o = theta_f`` the break-even total angle
``x = theta_o + theta_f`` solves ``x + sin x = pi / 2`` (Eq. 6.29): ``x = 0.831700 rad =
47.6535 deg`` (Lemma 6.3.1, checked).

**Unequal powers** (Sec. 6.3.1.2). Radar 1 of power ``alpha > 1`` at the origin, radar 2 of power
1 at ``(d, 0)``. Equal rates ``alpha / R1**4 = 1 / R2**4`` hold on the Apollonius circle
``R2**2 = c R1**2``, ``c = alpha**-1/2`` (Eq. 6.31-6.33): centre ``(d / (1 - c), 0)``, radius
``r = sqrt(c) d / (1 - c)``; it encloses the weaker radar, whose distance from the centre is
``c d / (1 - c)`` (Eq. 6.37). With ``theta`` the angle at the centre from the ``+x`` axis (so
``theta = pi`` is the point between the radars), Eq. 6.40 is right:

    R2(theta) = r sqrt(1 + c + 2 sqrt(c) cos(theta)).

The arc-length element on the circle is ``ds = r dtheta`` (the radius is constant). The
transcript instead writes ``sqrt(R2**2 + R2'**2) dtheta``, the element of a curve in polar
coordinates *about radar 2*, but ``theta`` is the angle at the circle's centre, so its cost
integral and Table 6.1 are wrong. On the circle both radars contribute equally, so

    J(theta_A -> theta_B) = 2 int r dtheta / R2**4 = (2 / r**3) int dtheta / (1 + c + 2 sqrt(c) cos(theta))**2,

in closed form below; the whole circle costs ``4 pi (1 + c) / (r**3 (1 - c)**3)``. ``D =
J_between / J_around`` with the between arc from ``theta_A`` counter-clockwise through ``pi``
to ``theta_B``. The symmetric break-even angle ``theta_B - theta_A`` (Table 6.1), recomputed
(every integral checked by quadrature of the two radars' rates along the circle in Cartesian
coordinates, tests/test_two_radar.py):

========  ===================  ==========================================
alpha     theta_C recomputed   transcript (reproduced with its wrong element)
========  ===================  ==========================================
2         8.8211 deg           14.37 deg (14.3734)
3         14.1028 deg          21.91 deg (21.9056)
4         17.9424 deg          27.05 deg (27.0502)
10        30.8626 deg          43.40 deg (43.4041)
========  ===================  ==========================================

The transcript's column is exactly what the element ``sqrt(R2**2 + R2'**2) dtheta`` gives (the
figures in brackets), which is how the error was traced.

**The Apollonius circle is not an extremal.** For equal powers the Voronoi edge is an extremal;
for unequal ones it is not: on the circle ``d ln G / dn = -2 / r`` along the outward normal
(both radars' ranges satisfy ``d ln(R1 R2) / dn = 1 / r`` on any Apollonius circle), while the
circle's curvature is ``1 / r``: the Euler-Lagrange equation ``kappa = -d ln G / dn`` fails by a
factor of 2 (the transcript's App. C proves extremality for equal powers only). The extremal
between two points of the circle leaves it and costs less (tests/test_two_radar.py). The arcs'
``D`` still compares the two ways along the equal-rate locus, which is what Sec. 6.3.1.2
computes; :func:`class_cost_length_curve` gives the cost of the true extremals of each class.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from ..errors import PlanningError
from ..plan import Plan
from ..planners.extremal import plan_extremal
from ..threats import Radar, Threat

__all__ = ["bisector_costs", "decision_variable", "ApolloniusCircle", "apollonius_circle", "arc_cost",
           "decision_variable_unequal", "critical_angle", "break_even_angle", "ClassCurve",
           "class_cost_length_curve"]


def _check_angle(value: float, name: str, low: float, high: float) -> float:
    x = float(value)
    if not (math.isfinite(x) and low <= x <= high):
        raise PlanningError(f"{name} must be an angle in [{low:.6g}, {high:.6g}] rad, got {value!r}")
    return x


def bisector_costs(theta_o: float, theta_f: float, a: float = 0.5) -> tuple[float, float]:
    """Between and around costs of two radars of power 1 at ``(0, +-a)`` for end points on the bisector.

    Parameters
    ----------
    theta_o, theta_f : float
        Angles at a radar from the radar axis to the start ``x = -a tan(theta_o)`` and the goal
        ``x = a tan(theta_f)``, rad, in [0, pi/2).
    a : float
        Half the radar separation, m.

    Returns
    -------
    between, around : float
        Eq. 6.27 and Eq. 6.28 (m**-3 for radars of power 1); they sum to ``pi / a**3``.
    """
    to = _check_angle(theta_o, "theta_o", 0.0, math.pi / 2)
    tf = _check_angle(theta_f, "theta_f", 0.0, math.pi / 2)
    if not (math.isfinite(a) and a > 0.0):
        raise PlanningError(f"a must be a half-separation > 0 m, got {a!r}")
    between = (to + tf + 0.5 * math.sin(2.0 * to) + 0.5 * math.sin(2.0 * tf)) / a**3
    return between, math.pi / a**3 - between


def decision_variable(theta_o: float, theta_f: float) -> float:
    """``D = J_between / J_around`` for equal powers and end points on the bisector (Eq. 6.30).

    ``D < 1``: go between; ``D > 1``: go around (Theorem 6.3.1). Angles as :func:`bisector_costs`.
    """
    between, around = bisector_costs(theta_o, theta_f)
    return math.inf if around == 0.0 else between / around


@dataclass(frozen=True)
class ApolloniusCircle:
    """The equal-rate circle of radar 1 (power ``alpha``, origin) and radar 2 (power 1, at ``(d, 0)``).

    Attributes
    ----------
    power_ratio : float
        ``alpha > 1``.
    separation : float
        ``d``, m.
    c : float
        ``alpha**-1/2``: ``R2**2 = c R1**2`` on the circle.
    centre : float
        ``x`` of the centre, ``d / (1 - c)`` (``y = 0``), m.
    radius : float
        ``sqrt(c) d / (1 - c)``, m.
    """

    power_ratio: float
    separation: float
    c: float
    centre: float
    radius: float

    def point(self, theta: ArrayLike) -> np.ndarray:
        """Points at angle ``theta`` (rad, at the centre from ``+x``), shape (..., 2), m."""
        t = np.asarray(theta, dtype=float)
        return np.stack([self.centre + self.radius * np.cos(t), self.radius * np.sin(t)], axis=-1)

    def range_to_weaker(self, theta: ArrayLike) -> np.ndarray:
        """``R2(theta) = r sqrt(1 + c + 2 sqrt(c) cos(theta))``, m (Eq. 6.40)."""
        t = np.asarray(theta, dtype=float)
        return self.radius * np.sqrt(1.0 + self.c + 2.0 * math.sqrt(self.c) * np.cos(t))

    def threats(self) -> tuple[Threat, Threat]:
        """The two radars."""
        return Radar(0.0, 0.0, power=self.power_ratio), Radar(self.separation, 0.0, power=1.0)


def apollonius_circle(power_ratio: float, separation: float = 1.0) -> ApolloniusCircle:
    """The equal-rate circle of two radars of power ratio ``alpha > 1`` a distance ``d`` apart (Eq. 6.31-6.33).

    Raises
    ------
    PlanningError
        ``power_ratio`` not above 1 (equal powers: the bisector, see :func:`bisector_costs`), or a
        separation that is not > 0.
    """
    alpha = float(power_ratio)
    if not (math.isfinite(alpha) and alpha > 1.0):
        raise PlanningError(f"power_ratio must be > 1 for an Apollonius circle (equal powers give the "
                            f"perpendicular bisector), got {power_ratio!r}")
    if not (math.isfinite(separation) and separation > 0.0):
        raise PlanningError(f"separation must be > 0 m, got {separation!r}")
    c = 1.0 / math.sqrt(alpha)
    return ApolloniusCircle(power_ratio=alpha, separation=float(separation), c=c,
                            centre=separation / (1.0 - c), radius=math.sqrt(c) * separation / (1.0 - c))


def _f1(theta: float, a: float, b: float) -> float:
    """Continuous antiderivative of ``1 / (a + b cos theta)`` (a > |b|), via the half angle."""
    m = math.sqrt(a * a - b * b)
    k = math.sqrt((a - b) / (a + b))
    half = 0.5 * theta
    n = round(half / math.pi)
    psi = half - n * math.pi            # in [-pi/2, pi/2]: tan(psi) finite but for the end points
    return 2.0 / m * (math.atan(k * math.tan(psi)) + n * math.pi)


def _f2(theta: float, a: float, b: float) -> float:
    """Antiderivative of ``1 / (a + b cos theta)**2``: ``(a F1 - b sin / (a + b cos)) / (a**2 - b**2)``."""
    return (a * _f1(theta, a, b) - b * math.sin(theta) / (a + b * math.cos(theta))) / (a * a - b * b)


def arc_cost(theta_a: float, theta_b: float, power_ratio: float, separation: float = 1.0) -> float:
    """Exposure along the Apollonius circle from ``theta_a`` counter-clockwise to ``theta_b`` (rad at the centre).

    ``(2 / r**3) int dtheta / (1 + c + 2 sqrt(c) cos theta)**2`` with ``ds = r dtheta`` (see the
    module notes: the transcript's element is wrong), for radar 1 of power ``alpha`` and radar 2
    of power 1, m**-3. ``theta_b`` may exceed ``theta_a`` by up to ``2 pi``.
    """
    circle = apollonius_circle(power_ratio, separation)
    ta, tb = float(theta_a), float(theta_b)
    if not (math.isfinite(ta) and math.isfinite(tb) and ta <= tb <= ta + 2.0 * math.pi):
        raise PlanningError(f"theta_b must lie in [theta_a, theta_a + 2 pi] rad, got theta_a = {theta_a!r}, "
                            f"theta_b = {theta_b!r}")
    a, b = 1.0 + circle.c, 2.0 * math.sqrt(circle.c)
    return 2.0 / circle.radius**3 * (_f2(tb, a, b) - _f2(ta, a, b))


def decision_variable_unequal(theta_a: float, theta_b: float, power_ratio: float) -> float:
    """``D = J_between / J_around`` on the Apollonius circle (Sec. 6.3.1.2, Fig. 6.15).

    Parameters
    ----------
    theta_a : float
        Start angle at the centre, rad, in [0, pi).
    theta_b : float
        Goal angle, rad, in (pi, 2 pi]. Between is the arc from ``theta_a`` counter-clockwise
        through ``pi`` (between the radars), around the rest of the circle.
    power_ratio : float
        ``alpha > 1``.
    """
    ta = _check_angle(theta_a, "theta_a", 0.0, math.pi)
    tb = _check_angle(theta_b, "theta_b", math.pi, 2.0 * math.pi)
    between = arc_cost(ta, tb, power_ratio)
    around = arc_cost(ta, ta + 2.0 * math.pi, power_ratio) - between
    return math.inf if around <= 0.0 else between / around


def critical_angle(power_ratio: float) -> float:
    """Break-even angle of the symmetric two-radar problem, rad: between and around cost the same.

    Parameters
    ----------
    power_ratio : float
        Ratio of the radars' powers (> 0; a ratio below 1 is its inverse, the radars swapped).

    Returns
    -------
    float
        For ``power_ratio = 1`` (to 1e-12) the total angle ``theta_o + theta_f`` seen from either
        radar of Lemma 6.3.1, the root of ``x + sin x = pi / 2``, 0.8317 rad (47.65 deg). Above
        1, the angle ``theta_B - theta_A`` subtended at the centre of the Apollonius circle by
        end points symmetric about the point between the radars (Table 6.1 recomputed: 8.821,
        14.103, 17.942, 30.863 deg for 2, 3, 4, 10; the transcript's 14.37-43.40 deg are wrong). The two are measured at different points and
        do not join as the ratio tends to 1 (the circle's centre runs off to infinity).
    """
    alpha = float(power_ratio)
    if not (math.isfinite(alpha) and alpha > 0.0):
        raise PlanningError(f"power_ratio must be a finite ratio of powers > 0, got {power_ratio!r}")
    alpha = max(alpha, 1.0 / alpha)
    if alpha - 1.0 <= 1e-12:
        return brentq(lambda x: x + math.sin(x) - math.pi / 2.0, 0.0, math.pi / 2.0, xtol=1e-15, rtol=1e-15)
    half = arc_cost(0.0, 2.0 * math.pi, alpha) / 2.0

    def excess(phi: float) -> float:
        return arc_cost(math.pi - phi, math.pi + phi, alpha) - half

    phi = brentq(excess, 0.0, math.pi, xtol=1e-15, rtol=1e-15)
    return 2.0 * phi


def break_even_angle(theta_b: float, power_ratio: float) -> float:
    """The start angle ``theta_A`` (rad) at which ``D = 1`` for a goal at ``theta_b`` (Fig. 6.17).

    Between costs less for ``theta_A`` above it (closer to ``pi``). ``theta_b`` in (pi, 2 pi), rad.
    """
    tb = _check_angle(theta_b, "theta_b", math.pi, 2.0 * math.pi)
    if tb in (math.pi, 2.0 * math.pi):
        raise PlanningError(f"theta_b must lie strictly between pi and 2 pi rad, got {theta_b!r}")
    full = arc_cost(0.0, 2.0 * math.pi, power_ratio)

    def excess(ta: float) -> float:
        return arc_cost(ta, tb, power_ratio) - full / 2.0

    low = max(0.0, tb - 2.0 * math.pi)
    if excess(low) <= 0.0:
        return low
    return brentq(excess, low, math.pi, xtol=1e-14, rtol=1e-14)


@dataclass(frozen=True)
class ClassCurve:
    """Cost against exact length of the extremals of one homotopy class (Figs. 6.11, 6.12).

    Attributes
    ----------
    lengths : numpy.ndarray
        Exact path lengths, m, increasing.
    costs : numpy.ndarray
        Exposure of each extremal (exact, of its polyline).
    lambdas : numpy.ndarray
        Multiplier ``-dJ/dL`` at each length, exposure per m.
    plans : tuple of Plan
        The extremals.
    """

    lengths: np.ndarray
    costs: np.ndarray
    lambdas: np.ndarray
    plans: tuple[Plan, ...]


def class_cost_length_curve(start: ArrayLike, goal: ArrayLike, threats: Iterable[Threat], guess: ArrayLike,
                            lengths: Sequence[float] | np.ndarray) -> ClassCurve:
    """Extremals of exact lengths in the homotopy class of ``guess``, each warm-started from the last.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        East/north end points, m.
    threats : iterable of Threat
    guess : array_like, shape (N, 2)
        A path from start to goal in the class wanted (e.g. passing between the radars).
    lengths : array_like
        Exact lengths, m (sorted; each above the distance).

    Returns
    -------
    ClassCurve

    Raises
    ------
    PlanningError
        An extremal not found at some length (the message names it).
    """
    wanted = np.sort(np.asarray(lengths, dtype=float).ravel())
    if wanted.size == 0 or not np.all(np.isfinite(wanted)):
        raise PlanningError("class_cost_length_curve needs at least one finite length in m")
    threats = tuple(threats)
    plans: list[Plan] = []
    path = np.asarray(guess, dtype=float)
    # Start from the length nearest the guess's own and continue outwards both ways.
    own = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    first = int(np.argmin(np.abs(wanted - own)))
    result: dict[int, Plan] = {}
    for order in (range(first, wanted.size), range(first - 1, -1, -1)):
        current = path if order.start == first else result[first].path
        for i in order:
            p = plan_extremal(start, goal, threats, guess=current, length=float(wanted[i]))
            result[i] = p
            current = p.path
    plans = [result[i] for i in range(wanted.size)]
    costs = np.array([p.cost for p in plans])
    lambdas = np.array([p.details.get("lambda", math.inf) for p in plans])
    for arr in (wanted, costs, lambdas):
        arr.setflags(write=False)
    return ClassCurve(lengths=wanted, costs=costs, lambdas=lambdas, plans=tuple(plans))
