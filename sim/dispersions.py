"""Dispersions: the ``[dispersions]`` section of a scenario file, and the draws of one campaign run.

A campaign (:mod:`rosefly.sim.runs.campaign`) flies a scenario many times, each time in a world
drawn from the distributions its ``[dispersions]`` section names: the wind, JSBSim turbulence
(seeded per run), the vehicles' initial position, heading and airspeed errors, and the threats'
true positions. Every vehicle still plans against the *nominal* threats of the file; the exposure it
receives is metered against the *true* (dispersed) ones: planning under uncertainty of where the
radar is.

Reproducibility. Run ``i`` of master seed ``s`` draws from ``numpy.random.SeedSequence(s,
spawn_key=(i,))``, the ``i``-th child of ``SeedSequence(s).spawn(n)`` for any ``n > i``, and each
quantity from its own grandchild (``spawn_key=(i, k)``, ``k`` fixed per quantity by
:data:`QUANTITIES`): a run's world depends on ``(s, i)`` alone, never on the backend, the number of
workers or the chunking, and adding a quantity to the file does not change the draws of the others.

The section is declared here as msgspec structs (the file format of :mod:`rosefly.sim.scenario`);
:func:`dispersions_of` checks what spans fields (each quantity once, the parameters its
distribution takes, a wind the aircraft can fly) and :func:`realise` draws a run.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Annotated, Any, NamedTuple

import msgspec
import numpy as np

from rosefly import guidance
from rosefly.aircraft.errors import PicklableError
from rosefly.aircraft.turbulence import MAX_SEED, SEVERITIES, TURBULENCE_MODELS, Turbulence

from .file_schema import FileStruct, number, part, text

# No `from __future__ import annotations`: the structs' annotations are evaluated (see sim.scenario).

__all__ = ["DISTRIBUTIONS", "QUANTITIES", "Distribution", "Dispersions", "Realisation", "StartState", "RunWorldError",
           "CLEARANCE", "DispersionsTable",
           "dispersions_of", "run_seed_sequence", "realise", "MAX_RUNS"]

MAX_RUNS = 10_000_000
"""Largest number of runs a file may ask for (a sanity bound)."""

DISTRIBUTIONS = {"normal": ("mean", "sd"), "uniform": ("low", "high"),
                 "truncated-normal": ("mean", "sd", "low", "high")}
"""Distribution name -> the parameters it takes (all required, no others)."""

QUANTITIES = {
    # name: (stream index, unit, what it is)
    "wind.speed": (0, "m/s", "the wind speed, replacing [environment].wind.speed"),
    "wind.from": (1, "deg", "the direction the wind blows from, replacing [environment].wind.from"),
    "start.east": (2, "m", "each vehicle's error of start position east (the plan starts at the nominal start)"),
    "start.north": (3, "m", "each vehicle's error of start position north"),
    "heading": (4, "deg", "each vehicle's error of initial heading"),
    "airspeed": (5, "m/s", "each vehicle's error of initial true airspeed (the commanded airspeed is the nominal)"),
    "threats.east": (6, "m", "each threat's true position error east (the plan uses the nominal position; over "
                             "terrain the threat keeps its height above the ground)"),
    "threats.north": (7, "m", "each threat's true position error north"),
    "popups.east": (9, "m", "each pop-up threat's (appears_at, appears_within) true position error east, added to "
                    "threats.east; the threats known from take-off are not moved"),
    "popups.north": (10, "m", "each pop-up threat's true position error north"),
}
"""The quantities a file may disperse: name -> (its random stream within a run, unit, meaning)."""

_TURBULENCE_STREAM = 8  # the stream of the JSBSim turbulence seed (the pop-up quantities, added later, take 9 and 10)


# --- the file format -------------------------------------------------------------------------------

class VaryTable(FileStruct, kw_only=True):
    """One dispersed quantity and its distribution."""

    quantity: Annotated[str, text("a dispersed quantity", "What is drawn: " + "; ".join(
        f"'{k}' ({u}): {w}" for k, (_, u, w) in QUANTITIES.items()), choices=lambda: tuple(QUANTITIES))]
    distribution: Annotated[str, text("a distribution", "'normal' (mean, sd), 'uniform' (low, high) or "
                                      "'truncated-normal' (mean, sd, low, high)", choices=lambda: tuple(DISTRIBUTIONS))]
    mean: Annotated[float, number("the quantity's unit", "Mean (normal, truncated-normal: of the normal before "
                                  "truncation)")] | msgspec.UnsetType = msgspec.UNSET
    sd: Annotated[float, number("the quantity's unit", "Standard deviation (normal, truncated-normal: of the normal "
                                "before truncation)", ge=0.0)] | msgspec.UnsetType = msgspec.UNSET
    low: Annotated[float, number("the quantity's unit", "Lower bound (uniform, truncated-normal)")] | \
        msgspec.UnsetType = msgspec.UNSET
    high: Annotated[float, number("the quantity's unit", "Upper bound (uniform, truncated-normal)")] | \
        msgspec.UnsetType = msgspec.UNSET


class TurbulenceTable(FileStruct, kw_only=True):
    """JSBSim's turbulence, the same setting in every run, with a seed drawn per run."""

    model: Annotated[str, text("a turbulence model", "JSBSim's 'milspec' (Dryden, MIL-F-8785C) or 'tustin' "
                               "(its Tustin discretisation)", choices=lambda: tuple(TURBULENCE_MODELS))]
    severity: Annotated[str, text("a severity", "MIL-F-8785C exceedance probability above 2000 ft: 'light' (2e-2), "
                                  "'moderate' (1e-3), 'severe' (1e-5)", choices=lambda: tuple(SEVERITIES))]
    wind_at_20ft: Annotated[float, number("m/s", "Wind speed 20 ft above ground: the intensity below 1000 ft",
                                          ge=0.0, le=100.0)] = 0.0


class DispersionsTable(FileStruct, kw_only=True):
    """A Monte Carlo campaign: how many runs, the master seed, and what is dispersed."""

    runs: Annotated[int, number("runs", "Number of runs of the campaign (rosefly campaign --runs overrides it)",
                                ge=1, le=MAX_RUNS)]
    seed: Annotated[int, number("", "Master seed: run i draws from numpy SeedSequence(seed, spawn_key=(i,))",
                                ge=0, le=2**32 - 1)]
    turbulence: Annotated[TurbulenceTable, part("the [dispersions.turbulence] table",
                                                "JSBSim turbulence in every run; none when absent")] | \
        msgspec.UnsetType = msgspec.UNSET
    vary: Annotated[list[VaryTable], part("a dispersed quantity", "The dispersed quantities, one "
                                          "[[dispersions.vary]] table each")] = msgspec.field(default_factory=list)


# --- validated, in SI ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Distribution:
    """A named distribution with its parameters (in the quantity's file unit: m, m/s or deg).

    Attributes
    ----------
    name : str
        A key of :data:`DISTRIBUTIONS`.
    mean, sd, low, high : float
        The parameters it takes (nan for the others).
    """

    name: str
    mean: float = math.nan
    sd: float = math.nan
    low: float = math.nan
    high: float = math.nan

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` independent draws (file units).

        Parameters
        ----------
        rng : numpy.random.Generator
        size : int
            >= 0.
        """
        if self.name == "normal":
            return rng.normal(self.mean, self.sd, size)
        if self.name == "uniform":
            return rng.uniform(self.low, self.high, size)
        if self.name == "truncated-normal":
            from scipy import stats  # here: loading a scenario file need not import scipy.stats

            if self.sd == 0.0:
                return np.full(size, min(max(self.mean, self.low), self.high))
            a, b = (self.low - self.mean) / self.sd, (self.high - self.mean) / self.sd
            return stats.truncnorm.rvs(a, b, loc=self.mean, scale=self.sd, size=size, random_state=rng)
        raise ValueError(f"unknown distribution {self.name!r}; allowed: {', '.join(DISTRIBUTIONS)}")

    @property
    def bounds(self) -> tuple[float, float]:
        """The smallest and largest value a draw can take (infinite for a normal with sd > 0)."""
        if self.name == "normal":
            return (self.mean, self.mean) if self.sd == 0.0 else (-math.inf, math.inf)
        return self.low, self.high


@dataclass(frozen=True)
class Dispersions:
    """A scenario's ``[dispersions]``, validated.

    Attributes
    ----------
    runs : int
        Number of runs.
    seed : int
        Master seed.
    turbulence : tuple of (model, severity, wind_at_20ft m/s), or None
    vary : mapping of str to Distribution
        Dispersed quantity (a key of :data:`QUANTITIES`) -> its distribution.
    """

    runs: int
    seed: int
    turbulence: tuple[str, str, float] | None
    vary: dict[str, Distribution]


class DispersionError(PicklableError, ValueError):
    """A ``[dispersions]`` section that cannot be drawn from: ``field`` is its path, ``reason`` what is allowed."""

    def __init__(self, field: str, reason: str) -> None:
        self.field, self.reason = field, reason
        super().__init__(f"{field}: {reason}")


def _distribution(i: int, v: VaryTable) -> Distribution:
    where = f"dispersions.vary[{i}]"
    takes = DISTRIBUTIONS[v.distribution]
    given = {k: getattr(v, k) for k in ("mean", "sd", "low", "high") if not isinstance(getattr(v, k),
                                                                                        msgspec.UnsetType)}
    missing = [k for k in takes if k not in given]
    if missing:
        raise DispersionError(f"{where}.{missing[0]}", f"a {v.distribution!r} distribution needs "
                              f"{', '.join(takes)}; allowed: give {', '.join(missing)}")
    extra = [k for k in given if k not in takes]
    if extra:
        raise DispersionError(f"{where}.{extra[0]}", f"a {v.distribution!r} distribution takes "
                              f"{', '.join(takes)} only; allowed: remove {', '.join(extra)}")
    if "low" in takes and not given["low"] <= given["high"]:
        raise DispersionError(f"{where}.high", f"high = {given['high']:g} is below low = {given['low']:g}; "
                              "allowed: high >= low")
    if v.distribution == "truncated-normal" and given["sd"] > 0.0:
        a = (given["low"] - given["mean"]) / given["sd"]
        b = (given["high"] - given["mean"]) / given["sd"]
        if a > 8.0 or b < -8.0:  # SciPy's truncnorm loses all accuracy this far in a tail
            raise DispersionError(f"{where}.mean", f"[low, high] = [{given['low']:g}, {given['high']:g}] lies more "
                                  f"than 8 sd from the mean {given['mean']:g}; allowed: bounds within 8 sd of the mean")
    return Distribution(v.distribution, **given)


def dispersions_of(table: DispersionsTable, airspeeds: Sequence[float], max_wind: float,
                   airspeed_ranges: Sequence[tuple[float, float]] | None = None) -> Dispersions:
    """Validate a decoded ``[dispersions]`` table.

    Parameters
    ----------
    table : DispersionsTable
    airspeeds : sequence of float
        The vehicles' true airspeeds, m/s.
    max_wind : float
        Largest wind speed the file format allows, m/s.
    airspeed_ranges : sequence of (float, float), optional
        Each vehicle's flyable true airspeeds, m/s (its aircraft's measured envelope at its altitude and
        bank limit, the interval holding its speed): an airspeed error must keep every vehicle inside.

    Raises
    ------
    DispersionError
        A quantity given twice, the wrong parameters for a distribution, a wind speed that can be
        negative or too strong for a vehicle (it must stay below 0.8 x every vehicle's airspeed).
    """
    vary: dict[str, Distribution] = {}
    for i, v in enumerate(table.vary):
        if v.quantity in vary:
            raise DispersionError(f"dispersions.vary[{i}].quantity", f"{v.quantity!r} is dispersed twice; "
                                  "allowed: each quantity once")
        vary[v.quantity] = _distribution(i, v)
    speed = vary.get("wind.speed")
    if speed is not None:
        where = f"dispersions.vary[{list(vary).index('wind.speed')}]"
        low, high = speed.bounds
        limit = min(max_wind, 0.8 * min(airspeeds))
        if not (low >= 0.0 and high <= limit):
            raise DispersionError(f"{where}.distribution", f"the wind speed can be drawn in [{low:g}, {high:g}] m/s; "
                                  f"allowed: a bounded distribution ('uniform' or 'truncated-normal') within "
                                  f"[0, {limit:g}] m/s (0.8 x the slowest vehicle's airspeed)")
    error = vary.get("airspeed")
    if error is not None and airspeed_ranges is not None:
        where = f"dispersions.vary[{list(vary).index('airspeed')}]"
        low, high = error.bounds
        allowed_low = max(lo - v for v, (lo, _) in zip(airspeeds, airspeed_ranges))
        allowed_high = min(hi - v for v, (_, hi) in zip(airspeeds, airspeed_ranges))
        if not (low >= allowed_low and high <= allowed_high):
            raise DispersionError(f"{where}.distribution", f"the initial airspeed error can be drawn in "
                                  f"[{low:g}, {high:g}] m/s, which takes a vehicle outside the airspeeds its "
                                  "aircraft was measured to fly at its altitude and bank limit; allowed: a bounded "
                                  "distribution ('uniform' or 'truncated-normal') within "
                                  f"[{allowed_low:.6g}, {allowed_high:.6g}] m/s")
    turbulence = None
    if not isinstance(table.turbulence, msgspec.UnsetType):
        t = table.turbulence
        turbulence = (t.model, t.severity, t.wind_at_20ft)
    return Dispersions(runs=table.runs, seed=table.seed, turbulence=turbulence, vary=vary)


# --- one run ---------------------------------------------------------------------------------------

def run_seed_sequence(seed: int, index: int) -> np.random.SeedSequence:
    """The seed sequence of run ``index`` (>= 0) of master seed ``seed``: ``SeedSequence(seed).spawn(n)[index]``."""
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValueError(f"run index must be an int >= 0, got {index!r}")
    return np.random.SeedSequence(seed, spawn_key=(index,))


def _stream(run: np.random.SeedSequence, k: int) -> np.random.Generator:
    """Stream ``k`` of a run: its ``k``-th child, ``run.spawn(k + 1)[k]`` (computed without spawning)."""
    return np.random.default_rng(np.random.SeedSequence(run.entropy, spawn_key=(*run.spawn_key, k)))


CLEARANCE = 1.0
"""m: a true threat this close to a vehicle's start or goal makes the run's world unflyable (the
scenario's own start and goal must be farther than this from every threat, sim.scenario.checks)."""


class RunWorldError(ValueError):
    """A run's drawn world that cannot be flown (a threat on a start or goal), in words."""


class StartState(NamedTuple):
    """Where and how a vehicle starts its flight: what :meth:`rosefly.aircraft.Aircraft.initialise` is given."""

    east: float
    """m, in the planning plane."""
    north: float
    """m."""
    airspeed: float
    """m/s true."""
    heading: float
    """rad clockwise from the plane's north axis."""


@dataclass(frozen=True)
class Realisation:
    """The world of one campaign run (what :func:`rosefly.sim.flight.fly` flies in).

    Attributes
    ----------
    index : int
        The run.
    threats : tuple of guidance.Threat
        The true threats (exposure is metered against them; plans use the scenario's nominal ones).
    wind_from, wind_speed : float
        The true wind: the direction it blows from (rad) and its speed (m/s).
    start_errors : tuple of (east m, north m, heading rad, airspeed m/s)
        Each vehicle's initial errors.
    turbulence : Turbulence or None
        JSBSim's turbulence with this run's seed.
    draws : mapping of str to float
        What was drawn, by column name, for the campaign's records (file units: m, m/s, deg).
    """

    index: int
    threats: tuple[guidance.Threat, ...]
    wind_from: float
    wind_speed: float
    start_errors: tuple[tuple[float, float, float, float], ...]
    turbulence: Turbulence | None
    draws: dict[str, float]

    def world(self, scenario: Any) -> Any:
        """``scenario`` with the true threats and wind (its vehicles and plans options unchanged).

        Raises
        ------
        RunWorldError
            A true threat drawn onto a vehicle's true start or its goal (within :data:`CLEARANCE`):
            the exposure there is infinite, which no flight can meter; the run fails with these words.
        """
        for i, v in enumerate(scenario.vehicles):
            de, dn, _, _ = self.start_errors[i]
            start = (v.start[0] + de, v.start[1] + dn)
            for j, t in enumerate(self.threats):
                for where, (e, n) in (("start", start), ("goal", v.goal)):
                    d = math.hypot(e - t.east, n - t.north)
                    if d <= CLEARANCE:
                        raise RunWorldError(f"run {self.index}: the true {t.label} threats[{j}] at "
                                            f"({t.east:.6g}, {t.north:.6g}) m is {d:.3g} m from vehicle {v.name!r}'s "
                                            f"true {where} ({e:.6g}, {n:.6g}) m, where the exposure is infinite; the "
                                            "run cannot be flown (narrow the threats' or the starts' dispersion)")
        wind = replace(scenario.wind, from_direction=self.wind_from, speed=self.wind_speed)
        return replace(scenario, threats=self.threats, wind=wind)

    def initial(self, index: int, nominal: StartState) -> StartState:
        """Vehicle ``index``'s true initial state from its nominal one (its start errors added)."""
        de, dn, dh, dv = self.start_errors[index]
        return StartState(nominal.east + de, nominal.north + dn, nominal.airspeed + dv,
                          guidance.wrap_angle(nominal.heading + dh))


def _moved(scenario: Any, threat: guidance.Threat, de: float, dn: float) -> guidance.Threat:
    """The threat moved by (de, dn) m; over terrain it keeps its height above the ground (a radar on its mast
    stands on the ground where it truly is), where both places lie over the terrain's grid."""
    moved = replace(threat, east=threat.east + de, north=threat.north + dn)
    terrain = getattr(scenario, "terrain", None)
    if terrain is None or (de == 0.0 and dn == 0.0):
        return moved
    here = float(terrain.terrain.elevation(threat.east, threat.north))
    there = float(terrain.terrain.elevation(moved.east, moved.north))
    if math.isnan(here) or math.isnan(there):
        return moved
    return replace(moved, up=threat.up - here + there)


def realise(scenario: Any, dispersions: Dispersions, index: int, seed: int | None = None) -> Realisation:
    """Draw run ``index`` of a campaign of ``scenario``.

    Parameters
    ----------
    scenario : rosefly.sim.scenario.Scenario
        The nominal scenario.
    dispersions : Dispersions
    index : int
        The run, >= 0.
    seed : int, optional
        Master seed (default the file's).

    Returns
    -------
    Realisation
        A function of (seed, index) and the file alone.
    """
    run = run_seed_sequence(dispersions.seed if seed is None else seed, index)
    n_vehicles, n_threats = len(scenario.vehicles), len(scenario.threats)

    def draw(quantity: str, size: int) -> np.ndarray:
        distribution = dispersions.vary.get(quantity)
        if distribution is None:
            return np.zeros(size)
        return distribution.sample(_stream(run, QUANTITIES[quantity][0]), size)

    draws: dict[str, float] = {}
    wind = scenario.wind
    wind_speed, wind_from = wind.speed, wind.from_direction
    if "wind.speed" in dispersions.vary:
        wind_speed = float(draw("wind.speed", 1)[0])
        draws["wind_speed"] = wind_speed
    if "wind.from" in dispersions.vary:
        from_deg = float(draw("wind.from", 1)[0]) % 360.0
        wind_from = guidance.wrap_angle(math.radians(from_deg))
        draws["wind_from"] = from_deg
    east, north = draw("start.east", n_vehicles), draw("start.north", n_vehicles)
    heading, airspeed = draw("heading", n_vehicles), draw("airspeed", n_vehicles)
    errors = tuple((float(e), float(n), math.radians(float(h)), float(a))
                   for e, n, h, a in zip(east, north, heading, airspeed))
    for quantity, values, column in (("start.east", east, "start_east_error"), ("start.north", north,
                                     "start_north_error"), ("heading", heading, "heading_error"),
                                     ("airspeed", airspeed, "airspeed_error")):
        if quantity in dispersions.vary:
            for v, value in zip(scenario.vehicles, values):
                draws[f"{column}.{v.name}"] = float(value)
    threat_east, threat_north = draw("threats.east", n_threats), draw("threats.north", n_threats)
    # a pop-up's own error (its stream drawn for every threat, so that the draws do not depend on which
    # threats pop up; the known ones' values are not used)
    pops = [j for j, a in enumerate(getattr(scenario, "appearances", ()) or ()) if a.pops_up]
    popup_east, popup_north = draw("popups.east", n_threats), draw("popups.north", n_threats)
    keep = np.zeros(n_threats, dtype=bool)
    keep[pops] = True
    threats = tuple(_moved(scenario, t, float(de) + float(pe * k), float(dn) + float(pn * k))
                    for t, de, dn, pe, pn, k in zip(scenario.threats, threat_east, threat_north, popup_east,
                                                    popup_north, keep))
    for quantity, values, column in (("threats.east", threat_east, "threat_east_error"),
                                     ("threats.north", threat_north, "threat_north_error")):
        if quantity in dispersions.vary:
            for j, value in enumerate(values):
                draws[f"{column}.{j}"] = float(value)
    for quantity, values, column in (("popups.east", popup_east, "popup_east_error"),
                                     ("popups.north", popup_north, "popup_north_error")):
        if quantity in dispersions.vary:
            for j in pops:
                draws[f"{column}.{j}"] = float(values[j])
    turbulence = None
    if dispersions.turbulence is not None:
        model, severity, wind_at_20ft = dispersions.turbulence
        jsbsim_seed = int(_stream(run, _TURBULENCE_STREAM).integers(0, MAX_SEED, endpoint=True))
        turbulence = Turbulence(model, severity, wind_at_20ft, jsbsim_seed)
        draws["turbulence_seed"] = float(jsbsim_seed)
    return Realisation(index=index, threats=threats, wind_from=wind_from, wind_speed=wind_speed,
                       start_errors=errors, turbulence=turbulence, draws=draws)
