"""The dissertation's studies: questions answered over many problems rather than one plan.

A module here is a study of Hebert (2001) built on the planners: two radars, go between or go
around (Sec. 6.3.1, App. C), and the decision map of that question for end points off the
Voronoi edge (Sec. 8.3). Analyses use the core and the planners; nothing imports an analysis but
the package's public names, the reports and the benchmarks.
"""
