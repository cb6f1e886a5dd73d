"""The in-flight exposure meter against hand-derivable integrals.

Every expected value here comes from a closed-form antiderivative or from arithmetic on a few
samples, never from the straight-segment integrals of ``guidance.exposure`` that the meter uses
for the planar exposure.
"""

import math

import numpy as np
import pytest

from rosefly.guidance import PassiveSensor, Radar
from rosefly.sim.meters.exposure import ExposureMeter
from rosefly.sim.meters import Meter, Sample, SampleBlock


def _measure(meter: ExposureMeter, samples: list[Sample]) -> dict[str, np.ndarray]:
    """Give the meter one block made of ``samples``; its columns."""
    return meter.measure(SampleBlock.from_samples(samples))


def _radar_line(x: float, d: float) -> float:
    """Antiderivative of 1 / (x**2 + d**2)**2 in x (d > 0)."""
    return x / (2.0 * d**2 * (x**2 + d**2)) + math.atan(x / d) / (2.0 * d**3)


def _passive_line(x: float, d: float) -> float:
    """Antiderivative of 1 / (x**2 + d**2) in x (d > 0)."""
    return math.atan(x / d) / d


def _straight_line(meter: ExposureMeter, x: np.ndarray, d: float, speed: float, up: float = 0.0,
                   blocks: int = 1) -> None:
    """Fly the line north = d, east = x (m), at ``speed`` m/s, measured in ``blocks`` blocks."""
    for chunk in np.array_split(np.arange(len(x)), blocks):
        _measure(meter, [Sample(float(x[i] - x[0]) / speed, float(x[i]), d, up) for i in chunk])


@pytest.mark.parametrize("blocks", [1, 3, 40])
def test_planar_exposure_of_a_straight_pass_is_the_closed_form(blocks):
    # a radar of power 2 and a passive sensor of power 2e-7 (rates of one size 3 km away), both at
    # the origin; the line passes 3 km from them, from 8 km before to 5 km after abeam, sampled
    # unevenly (each chord is integrated exactly)
    radar, passive = Radar(0.0, 0.0, power=2.0), PassiveSensor(0.0, 0.0, power=2e-7)
    x = np.concatenate([np.linspace(-8000.0, -500.0, 17), np.linspace(-480.0, 5000.0, 23)])
    meter = ExposureMeter((radar, passive))
    _straight_line(meter, x, 3000.0, 50.0, blocks=blocks)
    expected = (2.0 * (_radar_line(5000.0, 3000.0) - _radar_line(-8000.0, 3000.0))
                + 2e-7 * (_passive_line(5000.0, 3000.0) - _passive_line(-8000.0, 3000.0)))
    # observed 0 (and <= 1.1e-16 with other samplings); a wide margin for other platforms' libm
    assert meter.planar == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert meter.flown == pytest.approx(13000.0, rel=1e-14, abs=0.0)    # observed 1.4e-16


def test_blocks_are_cumulative_and_keep_the_chord_between_blocks():
    radar = Radar(0.0, 0.0)
    x = np.linspace(-2000.0, 2000.0, 9)
    meter = ExposureMeter((radar,))
    cumulative = []
    for first, last in ((0, 1), (1, 5), (5, 9)):
        block = _measure(meter, [Sample(0.0, float(xi), 1000.0, 0.0) for xi in x[first:last]])
        assert set(block) == set(meter.columns) and len(block["exposure_planar"]) == last - first
        cumulative.extend(block["exposure_planar"])
    expected = [_radar_line(xi, 1000.0) - _radar_line(-2000.0, 1000.0) for xi in x]
    assert cumulative == pytest.approx(expected, rel=1e-12, abs=0.0)  # observed 1.1e-15
    assert cumulative[0] == 0.0  # the first sample is where the flight starts
    empty = _measure(meter, [])
    assert set(empty) == set(meter.columns) and all(len(column) == 0 for column in empty.values())


def test_rates_are_the_threats_rates_at_the_samples():
    radar, passive = Radar(100.0, -50.0, power=3.0), PassiveSensor(-200.0, 400.0, power=0.25)
    meter = ExposureMeter((radar, passive))
    points = [(0.0, 1000.0, 2000.0), (1.0, 1040.0, 2030.0), (2.0, 1080.0, 2060.0)]
    block = _measure(meter, [Sample(t, e, n, 1500.0) for t, e, n in points])
    for (_, e, n), rate in zip(points, block["exposure_rate"]):
        r_radar2 = (e - 100.0) ** 2 + (n + 50.0) ** 2
        r_passive2 = (e + 200.0) ** 2 + (n - 400.0) ** 2
        assert rate == pytest.approx(3.0 / r_radar2**2 + 0.25 / r_passive2, rel=1e-14, abs=0.0)


def test_time_exposure_is_the_rate_integrated_over_time_not_path():
    # Loitering: three samples at one point over 30 s. Nothing is flown, so the planar and slant
    # exposure (per metre of path) stay zero; the time exposure is the rate times 30 s.
    radar = Radar(0.0, 0.0)
    meter = ExposureMeter((radar,))
    timed = []
    for t in (0.0, 10.0, 30.0):
        _measure(meter, [Sample(t, 3000.0, 4000.0, 1000.0)])
        timed.append(meter.report()["realised_time"])
    assert meter.time == pytest.approx(30.0 / 5000.0**4, rel=1e-14, abs=0.0)
    assert timed == pytest.approx([0.0, 10.0 / 5000.0**4, 30.0 / 5000.0**4], rel=1e-14, abs=0.0)
    assert meter.planar == meter.slant == meter.flown == 0.0


def test_time_exposure_of_two_samples_is_the_trapezoid_in_time():
    # 6 km flown in 200 s (30 m/s): the time exposure is the trapezoid of the rate over 200 s,
    # the planar exposure the exact integral over 6 km
    passive = PassiveSensor(0.0, 0.0, power=4.0)
    meter = ExposureMeter((passive,))
    _measure(meter, [Sample(5.0, -3000.0, 2000.0, 0.0), Sample(205.0, 3000.0, 2000.0, 0.0)])
    rate = 4.0 / (3000.0**2 + 2000.0**2)  # the same at both ends
    assert meter.time == pytest.approx(rate * 200.0, rel=1e-14, abs=0.0)
    assert meter.planar == pytest.approx(4.0 * 2.0 * math.atan(1.5) / 2000.0, rel=1e-13, abs=0.0)
    assert meter.flown == pytest.approx(6000.0, rel=1e-15, abs=0.0)


def test_slant_exposure_uses_the_threats_height_and_the_3d_path():
    # One chord, climbing 300 m over 400 m of ground: the slant exposure is the trapezoid of the
    # 3D-range rate over the 500 m of 3D path; the threat stands 200 m above sea level.
    radar = Radar(0.0, 0.0, up=200.0)
    meter = ExposureMeter((radar,))
    _measure(meter, [Sample(0.0, 1000.0, 0.0, 1200.0), Sample(10.0, 1000.0, 400.0, 1500.0)])
    rate_a = 1.0 / (1000.0**2 + 1000.0**2) ** 2
    rate_b = 1.0 / (1000.0**2 + 400.0**2 + 1300.0**2) ** 2
    assert meter.slant == pytest.approx(0.5 * (rate_a + rate_b) * 500.0, rel=1e-14, abs=0.0)
    assert meter.flown == pytest.approx(400.0, rel=1e-15, abs=0.0)  # ground track only
    # the planar exposure ignores height: the exact integral along the ground chord
    assert meter.planar == pytest.approx(_radar_line(400.0, 1000.0) - _radar_line(0.0, 1000.0), rel=1e-12, abs=0.0)


def test_slant_exposure_of_a_level_pass_converges_to_the_closed_form():
    # Level 1500 m above a radar on the ground, 2 km abeam: the 3D range is that of a planar
    # pass at sqrt(2000**2 + 1500**2) = 2500 m. The trapezoid converges at second order.
    radar = Radar(0.0, 0.0)
    exact = _radar_line(6000.0, 2500.0) - _radar_line(-6000.0, 2500.0)
    errors = []
    for samples in (601, 1201):
        meter = ExposureMeter((radar,))
        _straight_line(meter, np.linspace(-6000.0, 6000.0, samples), 2000.0, 52.0, up=1500.0)
        errors.append(meter.slant / exact - 1.0)
    assert abs(errors[1]) < 5e-7                                # observed 5.4e-8; 10x margin
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=1e-4, abs=0.0)  # observed 3.99999 (2.7e-6 off)


def test_a_meter_needs_a_threat():
    with pytest.raises(ValueError, match="at least one threat"):
        ExposureMeter(())


def test_the_meter_is_a_plug_in_whose_report_and_columns_are_its_totals():
    # two samples 4 km apart on a line 3 km abeam a passive sensor: the columns at the second
    # sample are the totals the report gives
    passive = PassiveSensor(0.0, 0.0)
    meter = ExposureMeter((passive,))
    assert isinstance(meter, Meter)
    assert meter.columns == ("exposure_rate", "exposure_planar", "exposure_slant", "arc_length")
    block = _measure(meter, [Sample(0.0, -2000.0, 3000.0, 0.0), Sample(80.0, 2000.0, 3000.0, 0.0)])
    report = meter.report()
    assert report == {"realised_planar": meter.planar, "realised_slant": meter.slant, "realised_time": meter.time,
                      "flown_length": meter.flown}
    assert report["realised_planar"] == pytest.approx(2.0 * math.atan(2.0 / 3.0) / 3000.0, rel=1e-13, abs=0.0)
    assert block["exposure_planar"][-1] == report["realised_planar"]
    assert block["exposure_slant"][-1] == report["realised_slant"]
    assert block["arc_length"][-1] == report["flown_length"] == pytest.approx(4000.0, rel=1e-15, abs=0.0)


@pytest.mark.parametrize("blocks", [1, 2, 5])
def test_slant_and_time_exposure_of_two_threats_are_trapezoids_whatever_the_blocks(blocks):
    # A climbing, accelerating track past a radar and a passive sensor, neither at the origin and
    # both above the ground: the slant and time exposures are the trapezoids, written out here, of
    # the summed 3D-range and planar rates over 3D path and over time; measuring in blocks changes
    # nothing (the chord between blocks keeps the last sample's rates).
    radar, passive = Radar(700.0, -300.0, up=150.0, power=3.0), PassiveSensor(-900.0, 500.0, up=80.0, power=2e-7)
    t = np.array([0.0, 4.0, 7.0, 9.5, 15.0, 16.0])
    east = np.array([-1500.0, -1000.0, -400.0, 300.0, 1100.0, 1600.0])
    north = np.array([1200.0, 1300.0, 1250.0, 1400.0, 1500.0, 1450.0])
    up = np.array([1000.0, 1040.0, 1100.0, 1130.0, 1180.0, 1200.0])
    meter = ExposureMeter((radar, passive))
    for chunk in np.array_split(np.arange(len(t)), blocks):
        _measure(meter, [Sample(float(t[i]), float(east[i]), float(north[i]), float(up[i])) for i in chunk])
    planar_rate = (3.0 / ((east - 700.0) ** 2 + (north + 300.0) ** 2) ** 2
                   + 2e-7 / ((east + 900.0) ** 2 + (north - 500.0) ** 2))
    slant_rate = (3.0 / ((east - 700.0) ** 2 + (north + 300.0) ** 2 + (up - 150.0) ** 2) ** 2
                  + 2e-7 / ((east + 900.0) ** 2 + (north - 500.0) ** 2 + (up - 80.0) ** 2))
    chord = np.sqrt(np.diff(east) ** 2 + np.diff(north) ** 2 + np.diff(up) ** 2)
    slant = float(np.sum(0.5 * (slant_rate[:-1] + slant_rate[1:]) * chord))
    timed = float(np.sum(0.5 * (planar_rate[:-1] + planar_rate[1:]) * np.diff(t)))
    assert meter.slant == pytest.approx(slant, rel=1e-14, abs=0.0)  # sums in another order: observed 2e-16
    assert meter.time == pytest.approx(timed, rel=1e-14, abs=0.0)
    assert meter.flown == pytest.approx(float(np.sum(np.hypot(np.diff(east), np.diff(north)))), rel=1e-14, abs=0.0)


def test_the_meter_without_a_threat_says_so_exactly():
    with pytest.raises(ValueError, match=r"^an exposure meter needs at least one threat$"):
        ExposureMeter(())


@pytest.mark.parametrize("blocks", [1, 4])
def test_a_pop_up_radar_counts_from_its_switch_on_and_half_the_chord_before(blocks):
    # A known radar and a pop-up one (switches on at t = 50 s), both 3 km off the line north = 3000 m
    # flown east at 50 m/s, sampled every 100 m (2 s) from -8 km to 5 km: the known radar's exposure is
    # the closed form over the whole line; the pop-up's starts at the tick of t = 50 s (x = -5500 m) and
    # the chord ending there counts half (its ends are off and on: the trapezoid of the indicator).
    from rosefly.sim.meters.visibility import Visibility
    from rosefly.sim.scenario.model import Appearance

    known, pop_up = Radar(0.0, 0.0, power=2.0), Radar(0.0, 6000.0, power=3.0)
    gate = Visibility((known, pop_up), appearances=(Appearance(), Appearance(at=50.0)))
    meter = ExposureMeter((known, pop_up), visibility=gate)
    x = np.linspace(-8000.0, 5000.0, 131)
    blocks_of = np.array_split(np.arange(len(x)), blocks)
    rates = []
    for chunk in blocks_of:
        block = SampleBlock.from_samples([Sample(float(x[i] + 8000.0) / 50.0, float(x[i]), 3000.0, 0.0) for i in chunk])
        rates.extend(meter.measure(block)["exposure_rate"])
    on = -5500.0
    expected = (2.0 * (_radar_line(5000.0, 3000.0) - _radar_line(-8000.0, 3000.0))
                + 3.0 * (_radar_line(5000.0, 3000.0) - _radar_line(on, 3000.0))
                + 0.5 * 3.0 * (_radar_line(on, 3000.0) - _radar_line(on - 100.0, 3000.0)))
    assert meter.planar == pytest.approx(expected, rel=1e-12, abs=0.0)
    r4 = (x**2 + 3000.0**2) ** 2
    assert rates == pytest.approx(2.0 / r4 + np.where(x >= on, 3.0 / r4, 0.0), rel=1e-14, abs=0.0)
    # the time exposure: the trapezoid of the gated rate over time
    gated = 2.0 / r4 + np.where(x >= on, 3.0 / r4, 0.0)
    assert meter.time == pytest.approx(float(np.sum(0.5 * (gated[:-1] + gated[1:]) * 2.0)), rel=1e-14, abs=0.0)
    np.testing.assert_array_equal(gate.seen(block)[1], x[blocks_of[-1]] >= on)  # the gate of the last block


def test_a_gate_over_other_threats_is_refused():
    from rosefly.sim.meters.visibility import Visibility

    with pytest.raises(ValueError, match="the visibility gate has 2 threats, the exposure meter 1"):
        ExposureMeter((Radar(0.0, 0.0),), visibility=Visibility((Radar(0.0, 0.0), Radar(1.0, 0.0))))
