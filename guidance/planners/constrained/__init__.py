"""Minimum-exposure paths of given length around one threat (Hebert Sec. 4.6 and Sec. 5.3.2).

The modules, one concept each: :mod:`.extremal` (the length-constrained extremals as a Chebyshev
collocation system, continued in the length, and the fold of the multiplier that bounds the
minimising paths; the mathematics is described there), :mod:`.plan` (the planner's entry and
:func:`length_bounds`) and :mod:`.length_family` (``J*(L)``: :func:`cost_length_curve` and
:class:`LengthFamily`) and :mod:`.passive_elliptic` (the passive sensor's optimum in closed form,
Sec. 4.6's elliptic integrals, independent of the collocation).
"""

from ...errors import LengthBoundError
from .extremal import FOLD_TOLERANCE, ConstrainedSolution, constrained_extremal
from .length_family import CostLengthCurve, LengthFamily, cost_length_curve  # noqa: F401 (LengthFamily: not in __all__, imported from here)
from .passive_elliptic import PassiveEllipticSolution, passive_elliptic_extremal
from .plan import ENTRY, METHOD, accepts, length_bounds, plan_constrained, solve

__all__ = ["ConstrainedSolution", "CostLengthCurve", "LengthBoundError", "constrained_extremal",
           "length_bounds", "plan_constrained", "cost_length_curve", "METHOD", "ENTRY", "accepts", "solve",
           "FOLD_TOLERANCE", "PassiveEllipticSolution", "passive_elliptic_extremal"]
