"""The dissertation's studies: questions answered over many problems rather than one plan.

A module here is a study of Hebert (2001) built on the planners: two radars, go between or go
around (Sec. 6.3.1, App. C), the decision map of that question for end points off the
Voronoi edge (Sec. 8.3), the comparison of the planners with the Voronoi-graph baseline (Sec. 8.3,
``planner_comparison``) and exposure maximisation (App. B, ``exposure_max``). Analyses use the core and the planners; nothing imports an analysis but
the package's public names, the reports and the benchmarks.
"""
