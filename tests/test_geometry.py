"""Geometry values (guidance.geometry): checked where they are made, and the one wind triangle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

from rosefly.guidance import PlanningTypeError

from rosefly.guidance.kinematics import min_time
from rosefly.guidance.geometry import CALM, Point, Pose, Wind, WindTriangleError, air_heading, crosswind


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "3", None, True, [1.0]])
def test_a_point_refuses_what_is_not_a_finite_number_naming_the_field(bad):
    with pytest.raises(PlanningTypeError, match=r"^north must be a finite number \(m\), got ") as info:
        Point(1.0, bad)
    assert info.value.field == "north"
    with pytest.raises(PlanningTypeError, match=r"^course must be a finite number \(rad clockwise from north\)"):
        Pose(0.0, 0.0, bad)


def test_values_convert_unpack_and_wrap():
    p = Point(np.float64(3.0), 4)  # NumPy scalars and ints are numbers
    assert (p.east, p.north) == (3.0, 4.0) and type(p.east) is float
    east, north = p
    assert (east, north) == (3.0, 4.0) and np.asarray(list(p)).shape == (2,)
    assert Point(0.0, 0.0).distance_to(p) == 5.0
    assert Pose(1.0, 2.0, 3 * math.pi).course == pytest.approx(math.pi, abs=1e-15) and Pose(1.0, 2.0, 0.5).point == Point(1.0, 2.0)


def test_a_wind_from_a_direction_blows_the_other_way():
    w = Wind.from_direction(0.0, 10.0)  # from the north: towards the south
    assert (w.east, w.north) == (pytest.approx(0.0, abs=1e-15), -10.0) and w.speed == 10.0
    w = Wind.from_direction(math.radians(270.0), 5.0)  # from the west: towards the east
    assert w.east == pytest.approx(5.0, rel=1e-15) and w.north == pytest.approx(0.0, abs=1e-14)
    assert CALM.speed == 0.0
    with pytest.raises(PlanningTypeError, match="wind speed must be >= 0 m/s, got -1.0"):
        Wind.from_direction(0.0, -1.0)


@example(course=-2.0, airspeed=20.0, we=0.0, wn=20.0)  # a ground speed of zero within rounding: refused
@given(st.floats(-math.pi, math.pi), st.floats(20.0, 120.0), st.floats(-30.0, 30.0), st.floats(-30.0, 30.0))
def test_the_ground_velocity_lies_along_the_course(course, airspeed, we, wn):
    wind = Wind(we, wn)
    assume(abs(crosswind(course, wind)) < airspeed)
    try:
        h = air_heading(course, airspeed, wind)
    except WindTriangleError:  # only a headwind that leaves no way along the course (1e-9 of the airspeed)
        assert airspeed * math.cos(math.asin(crosswind(course, wind) / airspeed)) + we * math.sin(course) \
            + wn * math.cos(course) <= 1e-9 * airspeed + 1e-12
        return
    ground = np.array([airspeed * math.sin(h) + we, airspeed * math.cos(h) + wn])
    along = ground @ [math.sin(course), math.cos(course)]
    across = ground @ [math.cos(course), -math.sin(course)]
    assert along > 0.0 and abs(across) <= 1e-12 * airspeed  # m/s: rounding of a few terms of ~100 m/s
    # the public wrappers are the same triangle, to the bit
    assert min_time.air_heading(course, airspeed, Wind(we, wn)) == h


def test_winds_no_heading_can_fly_are_refused_with_what_happened():
    with pytest.raises(WindTriangleError, match=r"^a crosswind of 52.0 m/s cannot be flown at 52.0 m/s airspeed$"):
        air_heading(0.0, 52.0, Wind(52.0, 0.0))  # course north, wind towards the east
    with pytest.raises(WindTriangleError, match="leaves no ground speed along course 0.0 deg at 52 m/s"):
        air_heading(0.0, 52.0, Wind(0.0, -60.0))  # a 60 m/s headwind
    assert isinstance(WindTriangleError("x"), ValueError)
