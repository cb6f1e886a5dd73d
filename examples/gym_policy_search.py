"""A policy search on a rosefly Gymnasium environment, scored as regret against the exact optimum.

No RL library: a two-parameter steering policy (aim at the goal, swung out by an angle that shrinks
as the goal nears) searched by the cross-entropy method on ``rosefly/radar_symmetric-v0``, episode
by episode; regret against episodes is plotted, with the reference points of the feedback heading
law (the plan flown as a policy), the straight line to the goal and a random policy.

    python examples/gym_policy_search.py [--episodes N] [--out DIR] [--seed S] [--no-references]

Units: m, s, rad; regret = realised exposure / optimum - 1 (an episode that does not arrive scores inf).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

ENV_ID = "rosefly/radar_symmetric-v0"
POPULATION = 4  # policies per generation
ELITE = 2  # the best of a generation, which the next is drawn around


class SwingPolicy:
    """Aim at the goal, swung out by ``swing * range / start_range`` rad, with a course gain of ``gain`` 1/s.

    Parameters
    ----------
    swing : float
        rad, + to the right of the bearing to the goal.
    gain : float
        1/s: turn rate = gain * course error (limited by the environment to the aircraft's turn limit).
    max_turn_rate : float
        rad/s, the environment's action scale.
    """

    def __init__(self, swing: float, gain: float, max_turn_rate: float) -> None:
        self.swing, self.gain, self.max_turn_rate = swing, gain, max_turn_rate
        self.start_range: float | None = None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        to_goal_east, to_goal_north = obs[0], obs[1]
        course = obs[-5]  # the observation's course, rad (rosefly.sim.gym.env)
        here = math.hypot(to_goal_east, to_goal_north)
        if self.start_range is None:
            self.start_range = here
        wanted = math.atan2(to_goal_east, to_goal_north) + self.swing * here / self.start_range
        error = math.remainder(wanted - course, 2.0 * math.pi)
        return np.array([np.clip(self.gain * error / self.max_turn_rate, -1.0, 1.0)], dtype=np.float32)


def episode(env, policy, seed: int | None = None) -> float:
    """One episode's regret (inf when it did not arrive)."""
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated
    return info["regret"] if info["status"] == "arrived" else math.inf


def search(episodes: int, seed: int = 0, references: bool = True):
    """Cross-entropy search over (swing, gain); returns the regrets, episode by episode, the best
    (regret, parameters) and the reference policies' regrets (none when not ``references``)."""
    import gymnasium

    import rosefly.sim.gym  # noqa: F401  (registers the ids)
    from rosefly.sim.gym import LawPolicy, straight_policy

    env = gymnasium.make(ENV_ID).unwrapped
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    mean, sd = np.array([0.3, 0.2]), np.array([0.3, 0.1])  # swing rad, gain 1/s
    regrets, best = [], (math.inf, None)
    while len(regrets) < episodes:
        generation = []
        for _ in range(min(POPULATION, episodes - len(regrets))):
            swing, gain = mean + sd * rng.standard_normal(2)
            gain = abs(gain) + 1e-3
            regret = episode(env, SwingPolicy(swing, gain, env.max_turn_rate))
            regrets.append(regret)
            generation.append((regret, (swing, gain)))
            best = min(best, (regret, (swing, gain)), key=lambda r: r[0])
        elite = np.array([p for _, p in sorted(generation, key=lambda r: r[0])[:ELITE]])
        if len(elite) >= 2:
            mean, sd = elite.mean(axis=0), np.maximum(elite.std(axis=0), [0.02, 0.01])
    if not references:
        env.close()
        return regrets, best, {}
    aim = episode(env, SwingPolicy(0.0, 0.2, env.max_turn_rate))
    env.reset()
    law = episode(env, LawPolicy(env))
    straight = episode(env, straight_policy)
    random_rng = np.random.default_rng(seed + 1)
    random = episode(env, lambda obs: random_rng.uniform(-1.0, 1.0, 1).astype(np.float32))
    env.close()
    return regrets, best, {"feedback heading law": law, "aim at the goal": aim, "straight on": straight,
                           "random": random}


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--out", type=Path, default=Path("logs/gym_policy_search"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-references", action="store_true", help="skip the reference policies' episodes")
    args = parser.parse_args(argv)
    regrets, (best_regret, best_params), references = search(args.episodes, args.seed, not args.no_references)
    if best_params is None:
        print(f"{ENV_ID}: {len(regrets)} episodes; none arrived")
    else:
        print(f"{ENV_ID}: {len(regrets)} episodes; best regret {100 * best_regret:.3f} % "
              f"(swing {best_params[0]:.3f} rad, gain {best_params[1]:.3f} 1/s)")
    for name, regret in references.items():
        print(f"  {name:22s} regret {100 * regret:8.3f} %" if math.isfinite(regret) else
              f"  {name:22s} did not arrive")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args.out.mkdir(parents=True, exist_ok=True)
    figure, axes = plt.subplots(figsize=(7, 4))
    finite = [(i + 1, 100 * r) for i, r in enumerate(regrets) if math.isfinite(r)]
    if finite:
        axes.plot(*zip(*finite), "o", label="cross-entropy search (arrived)")
        axes.plot(*zip(*[(i, min(r for j, r in finite if j <= i)) for i, _ in finite]), "-", label="best so far")
    for name, regret in references.items():
        if math.isfinite(regret) and regret < 1.0:
            axes.axhline(100 * regret, linestyle="--", linewidth=0.8, label=f"{name} ({100 * regret:.2f} %)")
    axes.set_xlabel("episode")
    axes.set_ylabel("regret, % of the optimum J*")
    axes.set_yscale("symlog", linthresh=0.1)
    axes.set_title(ENV_ID)
    axes.legend(fontsize=7)
    figure.tight_layout()
    path = args.out / "regret.png"
    figure.savefig(path, dpi=100)
    plt.close(figure)
    print(f"wrote {path}")
    return path


if __name__ == "__main__":
    main()
