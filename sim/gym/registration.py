"""Which scenarios are Gymnasium environments, and their ids (``rosefly/<scenario>-v0``).

A shipped scenario is a ``.toml`` file of the ``scenarios/`` folder beside the packages (a
checkout's, or an editable install's); it is an environment when it has one vehicle and at least
one threat: over open ground, over terrain and with pop-up threats alike (the reward follows the
flight's visibility gate: :mod:`rosefly.sim.gym.env`). Registration reads only the files' TOML (no
planning): an environment plans its scenario when it is made.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import gymnasium

__all__ = ["ENTRY_POINT", "SCENARIOS", "shipped_scenarios", "register_environments"]

ENTRY_POINT = "rosefly.sim.gym.env:RoseflyEnv"
"""What every rosefly id makes."""

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
"""The shipped scenarios' folder (absent from a wheel: then only ``rosefly/Scenario-v0`` is registered)."""


def shipped_scenarios(folder: Path = SCENARIOS) -> dict[str, Path]:
    """The single-vehicle scenarios with threats of ``folder``: name -> file, sorted by name."""
    found: dict[str, Path] = {}
    for path in sorted(folder.glob("*.toml")) if folder.is_dir() else ():
        try:
            table = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            continue  # not a scenario this can read: loading it would say why
        name = table.get("name")
        if isinstance(name, str) and len(table.get("vehicles", ())) == 1 and table.get("threats"):
            found[name] = path
    return found


def register_environments(folder: Path = SCENARIOS) -> list[str]:
    """Register ``rosefly/Scenario-v0`` and ``rosefly/<name>-v0`` for every scenario of :func:`shipped_scenarios`
    (an id registered already is left as it is); returns the ids of the shipped ones."""
    ids = []
    registry = gymnasium.envs.registration.registry
    if "rosefly/Scenario-v0" not in registry:
        gymnasium.register("rosefly/Scenario-v0", entry_point=ENTRY_POINT)
    for name, path in shipped_scenarios(folder).items():
        env_id = f"rosefly/{name}-v0"
        if env_id not in registry:
            gymnasium.register(env_id, entry_point=ENTRY_POINT, kwargs={"scenario": str(path)})
        ids.append(env_id)
    return ids
