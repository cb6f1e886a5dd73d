"""What a radar sees, as a scenario file declares it: a threat's ``detection`` and a vehicle's ``signature``.

A radar threat may carry ``detection = { snr_db, range_ref, pfa, model, scan_period }``: its
single-scan signal-to-noise ratio on 1 m^2 at ``range_ref``, its false-alarm probability, the
Swerling model of the target's fluctuation and its scan period (a :class:`rosefly.guidance.Detector`).
A vehicle may carry ``signature = { kind = "sphere", area }``, ``{ kind = "ellipsoid", semi_axes =
[a, b, c] }`` or ``{ kind = "table", file }`` (its radar cross-section by aspect,
:mod:`rosefly.guidance.signature`; a table's file is a CSV relative to the scenario file). Neither
changes how a scenario is planned unless a planner is asked to use them; in flight the detection
meter (:mod:`rosefly.sim.meters.detection`) evaluates both.
"""

# No `from __future__ import annotations`: the file format's annotations are evaluated when its classes are
# made (as in sim/scenario/file_format.py), so that a field's metadata can use the names of this module.

from pathlib import Path
from typing import Annotated

import msgspec

from rosefly.guidance.detection import Detector
from rosefly.guidance.signature import EllipsoidRCS, SphereRCS, TabulatedRCS

from ..file_schema import FileStruct, number, part, text
from .model import ScenarioError

__all__ = ["DETECTION_MODELS", "SIGNATURE_KINDS", "DetectionTable", "SignatureTable", "detector_of", "signature_of"]

DETECTION_MODELS = ("swerling0", "swerling1", "swerling3")
"""Values of ``detection.model``: a steady target, or Swerling's slow Rayleigh (1) and chi-square-4 (3) fluctuations."""
SIGNATURE_KINDS = ("sphere", "ellipsoid", "table")
"""Values of ``signature.kind``."""


class DetectionTable(FileStruct, kw_only=True):
    """A radar's detector: what it sees of a target, scan by scan."""

    snr_db: Annotated[float, number("dB", "Single-scan signal-to-noise ratio of a 1 m^2 target at range_ref",
                                    ge=-50.0, le=100.0)]
    range_ref: Annotated[float, number("m", "The range at which the SNR is snr_db; it falls as (range_ref / r)^4",
                                       gt=0.0, le=1.0e7)]
    pfa: Annotated[float, number("(probability)", "False-alarm probability of one detection decision",
                                 gt=0.0, lt=1.0)] = 1.0e-6
    model: Annotated[str, text("the target model", "'swerling0' (steady), 'swerling1' or 'swerling3' (fluctuating, "
                               "scan to scan)", choices=lambda: DETECTION_MODELS)] = "swerling1"
    scan_period: Annotated[float, number("s", "Time between scans (the first at t = 0); a whole number of "
                                         "guidance periods", gt=0.0, le=3600.0)]


class SignatureTable(FileStruct, kw_only=True):
    """A vehicle's radar cross-section by aspect, in body axes (x forward, y right, z down)."""

    kind: Annotated[str, text("the signature kind", "'sphere' (area), 'ellipsoid' (semi_axes) or 'table' (file)",
                              choices=lambda: SIGNATURE_KINDS)]
    area: Annotated[float, number("m^2", "kind 'sphere': the radar cross-section from every aspect",
                                  gt=0.0, le=1.0e4)] | msgspec.UnsetType = msgspec.UNSET
    semi_axes: Annotated[list[Annotated[float, number("m", "A semi-axis", gt=0.0, le=1.0e3)]],
                         part("three semi-axes [a, b, c] in m", "kind 'ellipsoid': semi-axes along body x, y and z, "
                              "m", min_length=3, max_length=3)] | msgspec.UnsetType = msgspec.UNSET
    file: Annotated[str, text("a CSV file", "kind 'table': the RCS table (azimuth_deg, elevation_deg, rcs_m2), "
                              "relative to the scenario file", pattern=r"\S")] | msgspec.UnsetType = msgspec.UNSET


def detector_of(table: DetectionTable) -> Detector:
    """The :class:`rosefly.guidance.Detector` of a decoded ``detection`` table."""
    return Detector(snr_db=table.snr_db, range_ref=table.range_ref, pfa=table.pfa, model=table.model,
                    scan_period=table.scan_period)


_NEEDS = {"sphere": "area", "ellipsoid": "semi_axes", "table": "file"}


def signature_of(table: SignatureTable, source: str, field: str, folder: Path | None):
    """The signature model of a decoded ``signature`` table.

    Parameters
    ----------
    table : SignatureTable
    source, field : str
        The scenario (file) and the table's path in it, for errors (``vehicles[0].signature``).
    folder : Path or None
        The scenario file's folder, where a table's ``file`` is found (None for a scenario parsed from
        a string: then the file is found from the working directory).

    Raises
    ------
    ScenarioError
        The field the kind needs is missing, another kind's field is given, or the table file cannot
        be read (naming the file and what is wrong).
    """
    needed = _NEEDS[table.kind]
    for name in _NEEDS.values():
        given = not isinstance(getattr(table, name), msgspec.UnsetType)
        if name == needed and not given:
            raise ScenarioError(source, f"{field}.{name}", f"missing: kind {table.kind!r} needs {name}")
        if name != needed and given:
            raise ScenarioError(source, f"{field}.{name}", f"kind {table.kind!r} takes {needed}, not {name}; "
                                f"allowed: {name} with kind {next(k for k, n in _NEEDS.items() if n == name)!r}")
    if table.kind == "sphere":
        return SphereRCS(table.area)
    if table.kind == "ellipsoid":
        return EllipsoidRCS(tuple(table.semi_axes))
    path = Path(table.file)
    if not path.is_absolute() and folder is not None:
        path = folder / path
    if not path.is_file():
        raise ScenarioError(source, f"{field}.file", f"no such RCS table {str(path)!r} (a file is found relative "
                            "to the scenario file's folder)")
    try:
        return TabulatedRCS.from_csv(path)
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # the table's message names its file, line and column
        raise ScenarioError(source, f"{field}.file", str(exc)) from None
