"""Minimum-time paths of a constant-speed vehicle with a minimum turn radius (Hebert 2001, Secs. 7.4-7.5).

At constant speed minimum time is minimum length. Three terminal conditions:

* a pose (position and course): the Dubins family, the shortest of the six words LSL, RSR, LSR,
  RSL, RLR, LRL (``L``/``R`` an arc of radius R turning left/right, ``S`` a straight segment);
  :func:`dubins_lengths` evaluates them for many queries at once with NumPy;
* a point with free final course: turn then dash (Prop. 7.4.1) when the point is outside the turn
  circle on its side, else a swerve, a turn away then a turn back (Theorem 7.4.1);
* a target circle of radius ``nu`` (the look range) entered orthogonally, i.e. heading at its centre
  (Sec. 7.5): turn then dash to the circle (Type 1, Prop. 7.5.1) when the target is outside the
  critical circle of radius ``sqrt(nu**2 + R**2)`` about the turn centre, else a swerve that puts the
  target on a new critical circle and a turn into it (Type 2, Theorem 7.5.1). The point is the case
  ``nu = 0``.

Both point and circle are solved over the same candidates, the words ``LS``, ``RS`` (tangent from the
first turn circle) and ``LR``, ``RL`` (the second circle tangent to the first and at ``sqrt(nu**2 + R**2)``
from the target: two constructions each), and the shortest feasible one is chosen; the transcript's
propositions say which wins, the tests check that against a search over the final course.

A steady wind (:func:`shortest_path_in_wind`): in the frame of the air mass the path is a Dubins
path at the airspeed to a goal that drifts with ``-wind``; the time ``T`` solves
``D(T) = V T`` with ``D`` the air-frame Dubins length to the goal's air position at ``T`` (smallest
root, bracketed on a grid and polished by the Illinois method), and the path over ground is the air
path plus ``wind * t`` (trochoidal arcs). At zero wind ``D`` is constant and the calm path results.

Frames: east/north metres, courses clockwise from north (rad), as everywhere in rosefly; internally
angles are counter-clockwise from east (``theta = pi/2 - course``), so ``L`` turns counter-clockwise.

The modules, one concept each: :mod:`.words` (the Dubins words' lengths), :mod:`.path` (the path
as flown, its plan and the pose problem), :mod:`.targets` (to a point or a look circle) and
:mod:`.wind` (in a steady wind).
"""

from .path import MinTimePath, air_heading, path_plan, shortest_path_to_pose
from .targets import critical_circle_type, point_lengths, shortest_path_to_circle, shortest_path_to_point
from .wind import shortest_path_in_wind, wind_times
from .words import POINT_WORDS, WORDS, dubins_length_scalar, dubins_lengths, shortest_word

__all__ = ["WORDS", "POINT_WORDS", "MinTimePath", "dubins_lengths", "shortest_word", "dubins_length_scalar",
           "shortest_path_to_pose",
           "point_lengths", "shortest_path_to_point", "shortest_path_to_circle", "critical_circle_type",
           "wind_times", "shortest_path_in_wind", "air_heading", "path_plan"]
