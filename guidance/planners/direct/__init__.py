"""The direct method: minimum-exposure paths as optimised polylines (Hebert chapter V).

The path from start to goal is cut into ``N`` pieces at knots that move along fixed lines, so a
path is a vector ``x`` of ``N - 1`` numbers:

* one threat (``theta_f >= 10 deg``): knots equally spaced in polar angle about the threat, the
  unknowns their ranges (Sec. 5.2, Fig. 2.1);
* one threat almost in line with start and goal: knots at equal fractions of the start-goal
  line, the unknowns their lateral offsets from it ("lateral"). Such a path crosses every
  perpendicular of the start-goal line once; it cannot double back.
* several threats: the lateral family (from several initial guesses, both sides of the threats
  near the line) *and* the polar family about each threat that sees start and goal at least
  10 deg apart, the exposure of every threat summed in each. The family of least cost at the
  coarsest ``N`` is refined. The polar family about a dominant threat follows optima the
  lateral one cannot: for ``r0 = rf`` the single-threat optimum leaves at ``2 theta_f`` to the
  start-goal line, so beyond 45 deg it bends back past the perpendicular.

Every exposure is exact: each straight segment is integrated in closed form
(:func:`~rosefly.guidance.exposure.segment_exposure_gradient`), and SciPy's SLSQP minimises it with the
analytic gradient. Two path families share this machinery:

* ``smooth=False``, Hebert's piecewise-linear path: the ``N`` straight segments between the
  knots (Eq. 5.1). Its discrete minima converge to the optimum from above with order 2 in
  ``N`` (Table 5.1).
* ``smooth=True`` (plans): the not-a-knot cubic spline through the knots (in ``r(theta)`` or in
  the lateral offset), sampled at ``samples + 1`` points; the polyline through the samples is
  the path, and the cost and the constraints are evaluated exactly on it. A path follower flies
  it without corners, and its cost converges much faster in ``N``.

``N`` is doubled, each solve warm-started from the last by cubic interpolation, until the cost
changes by less than a relative tolerance (Eq. 5.2). A smooth free optimum settles at ``N`` near
16 (cost within 1e-7 of the closed form); an active range limit leaves a jump in curvature where
the path meets the circle, and those plans need ``N`` of 64-128.

Constraints: ``max_length`` (fuel), ``length`` (exact length, i.e. arrival time) and
``max_range`` (Sec. 5.2.2): every sample stays within ``max_range`` of *every* threat. The
intersection of the disks is convex, so the straight segments between the samples stay inside

The modules, one concept each: :mod:`.transcription` (normalised problem, path families),
:mod:`.objective` (exposure, length and range with gradients), :mod:`.slsqp` (the solve at fixed
``N``, with feasibility restoration), :mod:`.polish` (Newton on the KKT conditions),
:mod:`.screening` (families and initial guesses) and :mod:`.plan` (the planner's entries).
"""

from .plan import (DEFAULT_SAMPLES, DEFAULT_TOLERANCE, ENTRY, GUIDE_POINTS, MAX_SAMPLES, MAX_SEGMENTS, METHOD, SIGNATURE_SEGMENTS,
                   DirectSolution, accepts, plan_along, plan_direct, solve, solve_direct)

__all__ = ["DirectSolution", "solve_direct", "plan_direct", "plan_along", "GUIDE_POINTS", "SIGNATURE_SEGMENTS", "DEFAULT_TOLERANCE", "DEFAULT_SAMPLES", "METHOD",
           "ENTRY", "accepts", "solve", "MAX_SEGMENTS", "MAX_SAMPLES"]
