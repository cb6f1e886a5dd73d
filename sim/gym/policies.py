"""Reference policies of a :class:`~rosefly.sim.gym.env.RoseflyEnv`: a guidance law as a policy, and a straight line.

A policy maps an observation to an action (a fraction of the maximum turn rate, or of pi for a
course). :class:`LawPolicy` reads the aircraft's position, course and ground speed back from the
observation and asks a guidance law of :mod:`rosefly.guidance` for its command, turned into a turn rate by
:func:`rosefly.guidance.turn_rate_command` as the flight loop turns it: it flies what
:func:`rosefly.sim.flight.fly` flies, and scores the plan's regret (a reference point for learned
policies, and a check of the environment's scale).
"""

from __future__ import annotations

import math

import numpy as np

from rosefly import guidance

from .env import RoseflyEnv

__all__ = ["LawPolicy", "straight_policy"]


class LawPolicy:
    """A guidance law flying an environment's plan, as a policy.

    Parameters
    ----------
    env : RoseflyEnv
        Reset (the turn limits are the aircraft's, known from its start); the policy flies the plan of
        the episode begun (a drawn task's own: make one per episode).
    law : str
        A law name of :func:`rosefly.guidance.build_law` (``"feedback"``: the feedback heading law of a
        closed-form plan, the path follower of a polyline).
    """

    def __init__(self, env: RoseflyEnv, law: str = "feedback") -> None:
        if not env.max_turn_rate > 0.0:
            raise ValueError("reset the environment before making a LawPolicy of it (its turn limits are the aircraft's)")
        self.law = guidance.build_law(env.plan, law, turn_radius=env.turn_radius)
        self.goal = np.asarray(env.plan.goal, dtype=float)
        self.max_turn_rate = env.max_turn_rate
        self._course = 2 + 2 * len(env.scenario.threats)
        self.course_action = env.action == "course"

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action for one observation, float32 of shape (1,): the law's turn rate / the maximum turn
        rate, or for an environment whose action is a course its course command / pi (the curvature
        feed-forward of the law is then lost: the loop turns to the course by the course error alone)."""
        east, north = self.goal - observation[:2]
        course, ground_speed, _, _, time = observation[self._course:self._course + 5]
        command = self.law(guidance.LawState(float(east), float(north), float(time), float(course), float(ground_speed)))
        if self.course_action:
            return np.array([guidance.wrap_angle(command.course) / math.pi], dtype=np.float32)
        turn = guidance.turn_rate_command(command.course, command.curvature, float(course), float(ground_speed),
                                          self.max_turn_rate)
        return np.array([turn.turn_rate / self.max_turn_rate], dtype=np.float32)


def straight_policy(observation: np.ndarray) -> np.ndarray:
    """No turn: the aircraft flies on along its departure course (the action 0)."""
    return np.zeros(1, dtype=np.float32)
