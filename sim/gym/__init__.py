"""Gymnasium environments of rosefly's scenarios, scored as regret against the exact plan (the ``gym`` extra).

``import rosefly.sim.gym`` registers ``rosefly/<scenario>-v0`` for every shipped single-vehicle
scenario (the ``scenarios/`` folder of a checkout) and ``rosefly/Scenario-v0``, which takes any
scenario file: ``gymnasium.make("rosefly/Scenario-v0", scenario="my.toml")``. The environment,
its spaces and its reward: :mod:`rosefly.sim.gym.env`; several stepped in parallel
(``make_parallel("rosefly/radar_symmetric-v0", 4)``): :mod:`rosefly.sim.gym.vector`.
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401  (the one place rosefly imports it)
except ImportError as error:  # pragma: no cover - exercised without the extra
    raise ImportError("rosefly.sim.gym needs Gymnasium, the optional extra `gym`: "
                      "pip install 'rosefly[gym]' (or pip install 'gymnasium>=1.1')") from error

from .env import RoseflyEnv
from .policies import LawPolicy, straight_policy
from .registration import ENTRY_POINT, register_environments, shipped_scenarios
from .vector import ParallelVectorEnv, make_parallel

__all__ = ["RoseflyEnv", "ParallelVectorEnv", "make_parallel", "LawPolicy", "straight_policy", "ENTRY_POINT",
           "register_environments", "shipped_scenarios"]

register_environments()
