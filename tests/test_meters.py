"""The meters of the flight loop: the built-in ones against hand-counted values, the registry, and the
loop's checks of what a meter gives back (a real flight with a meter that misbehaves)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rosefly import guidance
from rosefly.aircraft import AircraftState
from rosefly.guidance import CourseCommand, TurnRateCommand
from rosefly.sim.meters.exposure import ExposureMeter
from rosefly.sim.flight import fly, meter_context
from rosefly.sim.logs.schema import FlightLogError
from rosefly.sim.meters import (BUILT_IN_METERS, DetectionMeter, HoldsMeter, Meter, MeterContext, NullMeter, Sample,
                                SampleBlock, SaturationMeter, build_meters, meter_factories, register_meter,
                                unregister_meter)
from rosefly.sim.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _state(altitude: float, airspeed: float) -> AircraftState:
    """An aircraft state at the origin with the given altitude (m) and true airspeed (m/s)."""
    return AircraftState(time=0.0, east=0.0, north=0.0, up=altitude, altitude=altitude, altitude_agl=altitude,
                         latitude=0.0, longitude=0.0, course=0.0, heading=0.0, bank=0.0, pitch=0.0,
                         airspeed=airspeed, calibrated_airspeed=airspeed, ground_speed=airspeed,
                         vertical_speed=0.0, turn_rate=0.0, failed=None, ecef=(6378137.0 + altitude, 0.0, 0.0))


def _sample(*, altitude: float = 1500.0, airspeed: float = 52.0, saturated: bool = False) -> Sample:
    return Sample(0.0, 0.0, 0.0, altitude, _state(altitude, airspeed), CourseCommand(0.0, 0.0),
                  TurnRateCommand(0.1, saturated))


def test_the_holds_meter_keeps_the_largest_deviations():
    meter = HoldsMeter(1500.0, 52.0)
    first = SampleBlock.from_samples([_sample(altitude=1501.5, airspeed=51.9), _sample(altitude=1497.0, airspeed=52.3)])
    assert meter.columns == () and meter.measure(first) == {}
    assert meter.measure(SampleBlock.from_samples([_sample(altitude=1499.0, airspeed=52.0)])) == {}
    assert meter.measure(SampleBlock.from_samples([])) == {}  # an empty block changes nothing
    assert meter.report() == pytest.approx({"max_altitude_error": 3.0, "max_airspeed_error": 0.3}, rel=1e-12, abs=0.0)


def _longest_run(flags: list[bool]) -> int:
    """The longest run of True, counted one flag at a time."""
    best = run = 0
    for flag in flags:
        run = run + 1 if flag else 0
        best = max(best, run)
    return best


def test_the_saturation_meter_times_the_longest_run_of_saturated_ticks():
    meter = SaturationMeter(0.2)
    flags = (True, True, False, True, True, True, False, True)
    assert meter.columns == () and meter.measure(SampleBlock.from_samples([_sample(saturated=f) for f in flags])) == {}
    assert meter.report() == {"max_saturation_time": 3 * 0.2}


@pytest.mark.parametrize("seed", range(6))
def test_a_saturated_run_goes_on_across_blocks(seed):
    """Runs that start in one block and end in a later one (through blocks all saturated, and empty
    ones) are counted whole: the same as counting tick by tick."""
    rng = np.random.default_rng(seed)
    flags = list(rng.random(300) < rng.uniform(0.5, 0.97))
    cuts = sorted(rng.choice(np.arange(1, 300), size=12, replace=False).tolist()) + [300, 300]
    meter, start = SaturationMeter(0.2), 0
    for cut in cuts:
        meter.measure(SampleBlock.from_samples([_sample(saturated=f) for f in flags[start:cut]]))
        start = cut
    assert meter.report() == {"max_saturation_time": _longest_run(flags) * 0.2}


def test_a_block_made_of_samples_gives_them_back():
    samples = [_sample(altitude=1500.0 + i, airspeed=50.0 + i, saturated=i % 2 == 1) for i in range(3)]
    block = SampleBlock.from_samples(samples)
    assert len(block) == 3 and len(block.state) == 3
    assert list(block.samples()) == samples
    bare = SampleBlock.from_samples([Sample(1.0, 2.0, 3.0, 4.0)])  # no state, no commands
    assert bare.state is None and bare.saturated is None and list(bare.samples()) == [Sample(1.0, 2.0, 3.0, 4.0)]
    with pytest.raises(ValueError, match="needs the turn-rate commands"):
        SaturationMeter(0.2).measure(bare)
    with pytest.raises(ValueError, match="needs the aircraft states"):
        HoldsMeter(1500.0, 52.0).measure(bare)


def test_the_built_in_meters_of_a_vehicle():
    scenario = load_scenario(SCENARIOS / "radar_symmetric.toml")
    plan = guidance.plan(scenario.vehicles[0].start, scenario.vehicles[0].goal, scenario.threats)
    context = meter_context(scenario, 0, plan)
    assert context == MeterContext(vehicle="c172", threats=scenario.threats, plan=plan, goal=(7071.068, 7071.068),
                                   altitude=1500.0, airspeed=52.0, tick=0.2, origin=(39.78, -84.05))
    meters = build_meters(context)
    # the detection and terrain meters record nothing in a scenario without a signature, a detector or terrain
    assert [type(m) for m in meters] == [ExposureMeter, HoldsMeter, SaturationMeter, NullMeter, NullMeter]
    assert all(isinstance(m, Meter) for m in meters) and meter_factories() == BUILT_IN_METERS
    detection = load_scenario(SCENARIOS / "radar_detection.toml")
    sensed = build_meters(meter_context(detection, 0, plan))
    assert [type(m) for m in sensed] == [ExposureMeter, HoldsMeter, SaturationMeter, DetectionMeter, NullMeter]
    assert sensed[-2].columns == ("rcs_0", "pd_0", "detection_probability", "signature_exposure")


class _Constant:
    """A meter that logs a constant column and reports it: whatever the loop is given back."""

    def __init__(self, columns: tuple[str, ...], block: dict, report: dict) -> None:
        self.columns, self._block, self._report = columns, block, report

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        return {k: np.full(len(block), v) for k, v in self._block.items()}

    def report(self) -> dict[str, float]:
        return dict(self._report)


def test_registration_is_undone_and_a_factory_must_make_a_meter():
    def factory(context):
        return object()

    assert register_meter(factory) is factory
    try:
        assert meter_factories() == (*BUILT_IN_METERS, factory)
        with pytest.raises(TypeError, match="lacks columns, measure or report"):
            build_meters(meter_context(load_scenario(SCENARIOS / "radar_symmetric.toml"), 0, None))
    finally:
        unregister_meter(factory)
    assert meter_factories() == BUILT_IN_METERS
    with pytest.raises(ValueError):
        unregister_meter(factory)
    with pytest.raises(TypeError, match="callable"):
        register_meter("not a factory")


@pytest.mark.parametrize(("columns", "block", "report", "error", "match"), [
    # a column the log already has
    (("arc_length",), {"arc_length": 1.0}, {}, FlightLogError, "'arc_length' is given twice"),
    # a column name protobuf cannot take
    (("Goal range",), {"Goal range": 1.0}, {}, FlightLogError, "lower-case letters"),
    # measured columns other than it declares
    (("goal_range",), {"range": 1.0}, {}, ValueError, r"_Constant measured \['range'\], its columns are \['goal_range'\]"),
    # a report field the loop reports itself, or another meter does
    ((), {}, {"status": 1.0}, ValueError, r"meters report \['status'\], which the flight loop reports itself"),
    ((), {}, {"realised_planar": 1.0}, ValueError,
     r"^_Constant reports \['realised_planar'\], which another meter reports"),  # naming the meter
])
def test_the_loop_rejects_a_meter_that_does_not_fit(tmp_path, columns, block, report, error, match):
    def factory(context):
        return _Constant(columns, block, report)

    register_meter(factory)
    try:
        with pytest.raises(error, match=match):
            fly(load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml"), logs_dir=tmp_path)
    finally:
        unregister_meter(factory)


def test_a_meter_with_a_column_and_a_field_adds_both(tmp_path):
    def factory(context):
        return _Constant(("constant",), {"constant": 2.5}, {"constant_total": 7.0})

    register_meter(factory)
    try:
        (v,) = fly(load_scenario(SCENARIOS / "radar_asymmetric_ov10.toml"), logs_dir=tmp_path).vehicles
    finally:
        unregister_meter(factory)
    assert v.status == "arrived" and v.extra == {"constant_total": 7.0}
    assert v.value("constant_total") == 7.0 and v.value("realised_planar") == v.realised_planar
