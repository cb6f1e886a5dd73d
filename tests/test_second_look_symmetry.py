"""Issue 25 item 8: is the optimal change of aspect for the second look symmetric in the sides a and b?

Brute force over the first aspect (a midpoint rule with 20000 aspects uniform on [0, pi/2], and on the whole
circle), independent of atr's Gauss-Legendre pieces, shows:
* J(Delta; b, a) = J(-Delta; a, b): relabelling the sides reverses the sense of the change;
* so with Delta >= 0 only (Sec. 7.3, atr.second_look_angle) the optimum is not symmetric (the best change for
  a > b is negative: the model's restriction, documented in second_look_angle);
* with the sign free, Delta*(b, a) = -Delta*(a, b) (atr.signed_second_look_angle), and with the first aspect
  uniform on the whole circle J is even in Delta and |Delta*| is the same for (a, b) and (b, a).
"""

import math

import numpy as np
import pytest

from rosefly.guidance.missions import atr


def _brute_cost(delta, a, b, span=math.pi / 2, n=20000):
    theta = (np.arange(n) + 0.5) * span / n
    r1 = (a * np.abs(np.cos(theta)) + b * np.abs(np.sin(theta))) / (a + b)
    r2 = (a * np.abs(np.cos(theta + delta)) + b * np.abs(np.sin(theta + delta))) / (a + b)
    return float(np.mean(r1 + r2 - r1 * r2)) * (math.pi / 2)


DELTAS = np.linspace(-math.pi / 2, math.pi / 2, 721)


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (5.0, 10.0), (1.0, 1.3), (3.0, 1.0)])
def test_relabelling_the_sides_reverses_the_change_of_aspect(a, b):
    for d in (-1.2, -0.4, 0.0, 0.3, 1.1):
        assert _brute_cost(d, b, a) == pytest.approx(_brute_cost(-d, a, b), rel=1e-12)
    # the brute force and atr's piecewise model agree
    for d in (0.0, 0.3, 1.1, math.pi / 2):
        assert _brute_cost(d, a, b) == pytest.approx(float(atr.two_look_cost(d, a, b, model="piecewise")), rel=1e-7)


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (5.0, 10.0), (1.0, 1.3)])
def test_the_signed_optimum_is_antisymmetric_and_the_restricted_one_is_not(a, b):
    brute = DELTAS[np.argmax([_brute_cost(d, a, b) for d in DELTAS])]
    brute_swapped = DELTAS[np.argmax([_brute_cost(d, b, a) for d in DELTAS])]
    step = DELTAS[1] - DELTAS[0]
    signed, swapped = atr.signed_second_look_angle(a, b), atr.signed_second_look_angle(b, a)
    assert signed == pytest.approx(brute, abs=step) and swapped == pytest.approx(brute_swapped, abs=step)
    assert swapped == pytest.approx(-signed, abs=1e-7)
    assert signed == pytest.approx(atr.second_look_angle(a, b, model="piecewise"), abs=1e-7)
    # the restricted optimum (Delta >= 0) of the swapped target is an end of [0, pi/2], not |signed|
    assert atr.second_look_angle(b, a, model="piecewise") == pytest.approx(math.pi / 2)
    assert atr.second_look_angle(b, a) == 0.0 and atr.second_look_angle(a, b) > 0.0


@pytest.mark.accept  # a brute force over the first aspect, 3 s: make accept
def test_with_the_first_aspect_uniform_on_the_circle_the_optimum_is_symmetric():
    a, b = 1.0, 2.0
    full = [_brute_cost(d, a, b, span=2 * math.pi, n=40000) for d in DELTAS]
    full_swapped = [_brute_cost(d, b, a, span=2 * math.pi, n=40000) for d in DELTAS]
    assert np.allclose(full, full[::-1], rtol=1e-9)          # even in Delta
    assert np.allclose(full, full_swapped, rtol=1e-9)         # the same for (a, b) and (b, a)
    best = abs(DELTAS[int(np.argmax(full))])
    assert best == pytest.approx(abs(DELTAS[int(np.argmax(full_swapped))]))
