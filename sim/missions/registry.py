"""Which scenario table declares which mission: the built-in missions and those registered by users.

A mission is declared in a scenario file by one table of its own (``[rendezvous]``,
``[classification]``): a :class:`MissionKind` names the table, its file format (a
:class:`~rosefly.sim.file_schema.FileStruct`) and the function that makes the mission from the decoded
table and the scenario loaded without it. The built-in kinds' tables are part of the scenario file
format (:class:`rosefly.sim.scenario.file_format.ScenarioFile`, so that the schema and FORMAT.md show
them); :func:`register_mission` adds a kind whose table the loader then accepts and decodes, naming the
table in its errors. A file declares at most one mission.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..file_schema import FileStruct
from ..scenario.file_format import ScenarioFile
from ..scenario.model import MissionSpec, Scenario
from .classification import ClassificationTable, classification_spec
from .rendezvous import RendezvousTable, rendezvous_spec

__all__ = ["MissionKind", "BUILT_IN_MISSIONS", "register_mission", "unregister_mission", "mission_kinds",
           "registered_missions"]

MissionBuilder = Callable[[Any, Scenario], MissionSpec]
"""``build(table, scenario) -> MissionSpec``: the mission of a decoded table, for the scenario loaded
without it; raises :class:`~rosefly.sim.scenario.model.ScenarioError` naming the field."""


@dataclass(frozen=True)
class MissionKind:
    """A mission as a scenario file declares it.

    Attributes
    ----------
    table : str
        The table's name in the file (a bare TOML key, not one of the scenario's own tables).
    struct : type
        The table's file format, a :class:`~rosefly.sim.file_schema.FileStruct` subclass.
    build : callable
        ``build(table, scenario) -> MissionSpec`` (see :data:`MissionBuilder`).
    """

    table: str
    struct: type
    build: MissionBuilder


BUILT_IN_MISSIONS: tuple[MissionKind, ...] = (
    MissionKind("rendezvous", RendezvousTable, rendezvous_spec),
    MissionKind("classification", ClassificationTable, classification_spec),
)
"""The missions rosefly ships; their tables are fields of the scenario file format."""

_registered: list[MissionKind] = []


def register_mission(table: str, struct: type, build: MissionBuilder) -> MissionKind:
    """Accept a new mission table in scenario files, from now on in this process.

    Parameters
    ----------
    table : str
        The table's name: a lower-case identifier that is no table of the scenario format.
    struct : type
        Its file format, a :class:`~rosefly.sim.file_schema.FileStruct` subclass.
    build : callable
        ``build(table, scenario) -> MissionSpec``: the mission (its ``plan(scenario)`` gives one
        :class:`~rosefly.sim.missions.task.VehicleTask` per vehicle).

    Returns
    -------
    MissionKind

    Raises
    ------
    ValueError
        A name that is not an identifier or is taken (a table of the format or a registered mission).
    TypeError
        A struct that is not a FileStruct, or a build that is not callable.
    """
    if not (isinstance(table, str) and table.isidentifier() and table == table.lower()):
        raise ValueError(f"a mission table's name is a lower-case identifier, got {table!r}")
    taken = set(ScenarioFile.__struct_fields__) | {k.table for k in _registered}
    if table in taken:
        raise ValueError(f"[{table}] is already a table of the scenario format or a registered mission; "
                         f"taken: {', '.join(sorted(taken))}")
    if not (isinstance(struct, type) and issubclass(struct, FileStruct)):
        raise TypeError(f"a mission table's format is a FileStruct subclass, got {struct!r}")
    if not callable(build):
        raise TypeError(f"build is a callable build(table, scenario) -> MissionSpec, got {build!r}")
    kind = MissionKind(table, struct, build)
    _registered.append(kind)
    return kind


def unregister_mission(table: str) -> None:
    """Stop accepting a table added by :func:`register_mission` (ValueError if it was not registered)."""
    kept = [k for k in _registered if k.table != table]
    if len(kept) == len(_registered):
        raise ValueError(f"no registered mission table [{table}]")
    _registered[:] = kept


def registered_missions() -> tuple[MissionKind, ...]:
    """The kinds added by :func:`register_mission`, in order."""
    return tuple(_registered)


def mission_kinds() -> tuple[MissionKind, ...]:
    """The built-in kinds, then the registered ones."""
    return BUILT_IN_MISSIONS + tuple(_registered)
