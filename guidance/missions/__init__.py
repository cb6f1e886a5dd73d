"""Mission mathematics: several vehicles or several looks, built on the planners and the kinematics.

A module here solves a mission rather than a path: the isochronous rendezvous of several
vehicles (and the least exposure per homotopy class as a function of length that it needs), and
the minimum-time classification of a target by looks from chosen aspects (with the automatic
target recognition model that rates a look). Missions use the core, the planners and the
kinematics; nothing below them imports a mission.
"""
