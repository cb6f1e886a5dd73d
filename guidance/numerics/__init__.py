"""Numerics shared by planners: Chebyshev collocation, tie-breaking among candidates, one BLAS thread.

A module here is a numerical tool with no notion of a threat or a plan: the collocation, Newton
and continuation machinery of the boundary-value planners, the cost ranking with ties decided by a
rule rather than by rounding, and the context that plans with one BLAS thread so that plans do
not depend on the machine. Numerics import nothing from guidance but its errors.
"""
