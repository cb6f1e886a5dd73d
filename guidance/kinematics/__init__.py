"""Kinematics: how a constant-speed vehicle with a minimum turn radius can move, in still air or in wind.

A module here answers "how fast can the vehicle get there" without any threat: minimum-time
(Dubins-like) paths to a pose, a point or a target circle, with a steady wind. Its public
functions take :class:`~rosefly.guidance.geometry.Pose`, :class:`~rosefly.guidance.geometry.Point`
and :class:`~rosefly.guidance.geometry.Wind` values (the vectorised ones arrays), and raise
:class:`~rosefly.guidance.errors.KinematicsError` for what no such vehicle can fly. Kinematics
uses the core only.
"""
