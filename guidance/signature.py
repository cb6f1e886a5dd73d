"""Radar cross-section by aspect: what the aircraft shows a radar, in body axes.

Conventions (issue 23)
----------------------
* Body axes: x forward (the nose), y right (the right wing), z down.
* The **line of sight** is the unit vector from the aircraft to the radar, in body axes, shape
  ``(..., 3)``; the models normalise what they are given.
* NED -> body is the 3-2-1 (yaw-pitch-roll) rotation with yaw = heading, pitch = pitch and
  roll = bank (Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, the Euler-angle DCM);
  positions come in the local east-north-up frame and ENU -> NED is ``(north, east, -up)``.
* **Azimuth and elevation** of a body-axis line of sight ``(u, v, w)``:
  ``azimuth = atan2(v, u)``, in (-180, 180] deg, 0 on the nose, positive to the right (the right
  wing at +90, the tail at 180); ``elevation = atan2(-w, hypot(u, v))``, in [-90, 90] deg, positive
  above the body x-y plane (a radar straight below the belly is at -90).
* Cross-sections are in m^2.

Models: :class:`SphereRCS` (isotropic), :class:`EllipsoidRCS` (the optical-region ellipsoid) and
:class:`TabulatedRCS` (a table over azimuth and elevation, read from CSV). :func:`example_table`
loads the table shipped with the package, an illustrative model computed by this module (see
:func:`example_table` for what it is and is not).

Pure NumPy.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Signature", "SphereRCS", "EllipsoidRCS", "TabulatedRCS", "line_of_sight_body", "example_table",
           "azimuth_elevation"]

EXAMPLE_TABLE = "c172_like_rcs.csv"
"""The file name of the shipped table, in the package's ``data`` folder."""

_COLUMNS = ("azimuth_deg", "elevation_deg", "rcs_m2")
# Two grid values closer than this (deg) are the same angle: the seam at +-180 and the poles at +-90.
_ANGLE_TOLERANCE = 1e-9
# Two values of one direction (the azimuth seam, a pole) must agree to this relative tolerance: a
# table written with 6 significant digits agrees to 5e-7 with itself.
_SAME_DIRECTION_RTOL = 1e-6


@runtime_checkable
class Signature(Protocol):
    """What the detection layer needs of an aircraft: its cross-section along lines of sight."""

    def rcs(self, los_body: ArrayLike) -> np.ndarray:
        """Radar cross-section (m^2) along body-axis lines of sight of shape ``(..., 3)``; result shape ``(...)``."""


def _unit_los(los_body: ArrayLike, name: str = "los_body") -> np.ndarray:
    """Body-axis lines of sight as unit vectors, shape ``(..., 3)``, or a clear error naming ``name``."""
    try:
        los = np.asarray(los_body, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of numbers of shape (..., 3), got {los_body!r}") from error
    if los.ndim == 0 or los.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3) (body x, y, z), got shape {los.shape}")
    if not np.all(np.isfinite(los)):
        raise ValueError(f"{name} must be finite, got {los_body!r}")
    norm = np.linalg.norm(los, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError(f"{name} must be non-zero vectors (a line of sight has a direction)")
    return los / norm


def azimuth_elevation(los_body: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth and elevation of body-axis lines of sight.

    Parameters
    ----------
    los_body : array_like, shape (..., 3)
        Lines of sight from the aircraft to the radar in body axes (any non-zero length).

    Returns
    -------
    azimuth, elevation : numpy.ndarray, shape (...)
        ``atan2(v, u)`` in (-180, 180] deg (positive right of the nose) and
        ``atan2(-w, hypot(u, v))`` in [-90, 90] deg (positive above the body x-y plane).
    """
    los = _unit_los(los_body)
    u, v, w = los[..., 0], los[..., 1], los[..., 2]
    return np.degrees(np.arctan2(v, u)), np.degrees(np.arctan2(-w, np.hypot(u, v)))


@dataclass(frozen=True)
class SphereRCS:
    """An isotropic target: the same cross-section from every aspect.

    ``SphereRCS(1.0)`` with a radar's power scaling is rosefly's exposure model before issue 23.

    Parameters
    ----------
    area : float
        Cross-section, m^2 (> 0).
    """

    area: float = 1.0

    def __post_init__(self) -> None:
        if isinstance(self.area, bool) or not isinstance(self.area, (int, float, np.integer, np.floating)):
            raise TypeError(f"SphereRCS.area must be a number (m^2), got {self.area!r}")
        if not math.isfinite(self.area) or self.area <= 0.0:
            raise ValueError(f"SphereRCS.area must be finite and > 0 (m^2), got {self.area!r}")

    def rcs(self, los_body: ArrayLike) -> np.ndarray:
        """Cross-section along lines of sight (``los_body`` shape (..., 3)), m^2, shape (...)."""
        los = _unit_los(los_body)
        return np.full(los.shape[:-1], float(self.area))


@dataclass(frozen=True)
class EllipsoidRCS:
    """The optical-region (physical-optics) cross-section of an ellipsoid aligned with the body axes.

    ``sigma = pi a^2 b^2 c^2 / (a^2 u^2 + b^2 v^2 + c^2 w^2)^2`` with ``(u, v, w)`` the unit line of
    sight in body axes (Mahafza, *Radar Systems Analysis and Design Using MATLAB*, the ellipsoid's RCS
    in the optical region; Knott, Shaeffer & Tuley, *Radar Cross Section*, the specular return of doubly
    curved surfaces). It is ``pi R_1 R_2``, the product of the principal radii of curvature at the specular
    point: along body x, ``pi b^2 c^2 / a^2``; a sphere (a = b = c = r) gives ``pi r^2``.

    Parameters
    ----------
    semi_axes : sequence of 3 floats
        Semi-axes ``(a, b, c)`` along body x, y, z, m (> 0).
    """

    semi_axes: tuple[float, float, float]

    def __post_init__(self) -> None:
        try:
            axes = np.asarray(self.semi_axes, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError(f"EllipsoidRCS.semi_axes must be three numbers (a, b, c) in m, "
                            f"got {self.semi_axes!r}") from error
        if axes.shape != (3,):
            raise ValueError(f"EllipsoidRCS.semi_axes must be three numbers (a, b, c) along body x, y, z in m, "
                             f"got {self.semi_axes!r}")
        if not np.all(np.isfinite(axes)) or np.any(axes <= 0.0):
            raise ValueError(f"EllipsoidRCS.semi_axes must be finite and > 0 (m), got {self.semi_axes!r}")
        object.__setattr__(self, "semi_axes", tuple(float(x) for x in axes))

    def rcs(self, los_body: ArrayLike) -> np.ndarray:
        """Cross-section along lines of sight (``los_body`` shape (..., 3)), m^2, shape (...)."""
        los = _unit_los(los_body)
        a, b, c = self.semi_axes
        q = (a * los[..., 0]) ** 2 + (b * los[..., 1]) ** 2 + (c * los[..., 2]) ** 2
        return math.pi * (a * b * c) ** 2 / q ** 2


def _angles_text(azimuth: float, elevation: float) -> str:
    """A grid point named by its angles (the default for :class:`TabulatedRCS`'s messages)."""
    return f"azimuth {azimuth:g} deg, elevation {elevation:g} deg"


class TabulatedRCS:
    """Cross-section tabulated over azimuth and elevation in body axes.

    Interpolation is bilinear in (azimuth, elevation) on **log sigma** (linear in dBsm), periodic in
    azimuth. Log, because a cross-section spans decades within a few degrees (specular lobes of the
    wings are 30-40 dB above the fuselage): interpolating sigma itself would smear a lobe's peak
    linearly into its neighbours, whereas the log keeps the dB shape the tables are read in, keeps
    every value positive and makes a factor between nodes a factor in between. It is exact at the
    nodes (up to the exp-log round trip, ~1 ulp). Hence every value must be > 0. At the poles
    (elevation +-90 deg, where azimuth is undefined) the table must give one value for all azimuths.

    Parameters
    ----------
    azimuth_deg : array_like, shape (n_az,)
        Strictly increasing azimuths, deg (``atan2(v, u)``: 0 on the nose, + right). They must cover
        one period: either exactly 360 deg from first to last (the seam given twice, with equal values),
        or less, with the step across the seam (last -> first + 360) no wider than the widest step of
        the grid.
    elevation_deg : array_like, shape (n_el,)
        Strictly increasing elevations from -90 to 90 deg (``atan2(-w, hypot(u, v))``: + above the body
        x-y plane).
    rcs_m2 : array_like, shape (n_az, n_el)
        Cross-section at the grid points, m^2 (finite, > 0).
    source : str, optional
        Where the table came from (a file name), for ``repr``.
    where : callable, optional
        ``where(i, j)`` names grid point ``(i, j)`` in error messages (:meth:`from_csv` gives its line);
        by default its angles.
    """

    def __init__(self, azimuth_deg: ArrayLike, elevation_deg: ArrayLike, rcs_m2: ArrayLike, *,
                 source: str = "", where: Callable[[int, int], str] | None = None) -> None:
        az = self._grid(azimuth_deg, "azimuth_deg")
        el = self._grid(elevation_deg, "elevation_deg")
        try:
            rcs = np.asarray(rcs_m2, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError(f"TabulatedRCS.rcs_m2 must be an array of numbers, got {rcs_m2!r}") from error
        if rcs.shape != (az.size, el.size):
            raise ValueError(f"TabulatedRCS.rcs_m2 must have shape (len(azimuth_deg), len(elevation_deg)) = "
                             f"{(az.size, el.size)}, got {rcs.shape}")
        if where is None:
            def where(i: int, j: int) -> str:
                return _angles_text(az[i], el[j])
        bad = np.argwhere(~np.isfinite(rcs) | (rcs <= 0.0))
        if bad.size:
            i, j = bad[0]
            raise ValueError(f"rcs_m2 must be finite and > 0 m^2 (the table is interpolated in log sigma), "
                             f"got {float(rcs[i, j]):g} at {where(i, j)}")
        if abs(el[0] + 90.0) > _ANGLE_TOLERANCE or abs(el[-1] - 90.0) > _ANGLE_TOLERANCE:
            raise ValueError(f"elevation_deg must run from -90 to 90 deg (every line of sight), "
                             f"got {el[0]:g} to {el[-1]:g} deg")
        span = az[-1] - az[0]
        if span > 360.0 + _ANGLE_TOLERANCE:
            raise ValueError(f"azimuth_deg must cover one period (360 deg), got {az[0]:g} to {az[-1]:g} deg "
                             f"({span:g} deg: a direction given twice)")
        for j in (0, el.size - 1):  # one direction at each pole
            k = int(np.argmax(np.abs(rcs[:, j] - rcs[0, j])))
            if not np.isclose(rcs[k, j], rcs[0, j], rtol=_SAME_DIRECTION_RTOL, atol=0.0):
                raise ValueError(f"at elevation {el[j]:g} deg (a pole) every azimuth is the same direction: "
                                 f"rcs_m2 must not depend on azimuth there, got {float(rcs[0, j]):g} at {where(0, j)} "
                                 f"and {float(rcs[k, j]):g} at {where(k, j)}")
        if abs(span - 360.0) <= _ANGLE_TOLERANCE:  # the seam given twice: one direction
            j = int(np.argmax(np.abs(rcs[-1] - rcs[0])))
            if not np.isclose(rcs[-1, j], rcs[0, j], rtol=_SAME_DIRECTION_RTOL, atol=0.0):
                raise ValueError(f"azimuths {az[0]:g} and {az[-1]:g} deg are the same direction: rcs_m2 must "
                                 f"agree there, got {float(rcs[0, j]):g} at {where(0, j)} and {float(rcs[-1, j]):g} at "
                                 f"{where(az.size - 1, j)}")
            az, rcs = az[:-1], rcs[:-1]
        elif az.size < 2 or az[0] + 360.0 - az[-1] > np.max(np.diff(az)) + _ANGLE_TOLERANCE:
            raise ValueError(f"azimuth_deg must cover one period (360 deg): {az[0]:g} to {az[-1]:g} deg leaves "
                             f"{az[0] + 360.0 - az[-1]:g} deg across the seam, more than the grid's widest step; "
                             f"give azimuths all round (e.g. -180 to 180 deg)")
        self._source = source
        self._azimuth = az.copy()
        self._elevation = el.copy()
        self._rcs = rcs.copy()
        for array in (self._azimuth, self._elevation, self._rcs):
            array.setflags(write=False)
        # periodic closure: the first column again at first + 360 deg
        self._az_nodes = np.append(az, az[0] + 360.0)
        self._log_rcs = np.log(np.concatenate([rcs, rcs[:1]], axis=0))

    @staticmethod
    def _grid(values: ArrayLike, name: str) -> np.ndarray:
        try:
            grid = np.asarray(values, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError(f"TabulatedRCS.{name} must be a 1-D array of numbers (deg), got {values!r}") from error
        if grid.ndim != 1 or grid.size < 2:
            raise ValueError(f"TabulatedRCS.{name} must be a 1-D array of at least 2 angles (deg), "
                             f"got shape {grid.shape}")
        if not np.all(np.isfinite(grid)):
            raise ValueError(f"TabulatedRCS.{name} must be finite, got {values!r}")
        steps = np.diff(grid)
        if np.any(steps <= 0.0):
            k = int(np.argmax(steps <= 0.0))
            raise ValueError(f"TabulatedRCS.{name} must be strictly increasing, got {grid[k]:g} then "
                             f"{grid[k + 1]:g} deg")
        return grid

    @property
    def azimuth_deg(self) -> np.ndarray:
        """The azimuth nodes (one period, the seam once), deg (read-only)."""
        return self._azimuth

    @property
    def elevation_deg(self) -> np.ndarray:
        """The elevation nodes, -90 to 90 deg (read-only)."""
        return self._elevation

    @property
    def rcs_m2(self) -> np.ndarray:
        """The tabulated cross-section, shape (len(azimuth_deg), len(elevation_deg)), m^2 (read-only)."""
        return self._rcs

    def __repr__(self) -> str:
        source = f", source={self._source!r}" if self._source else ""
        return (f"TabulatedRCS({self._azimuth.size} azimuths x {self._elevation.size} elevations, "
                f"{self._rcs.min():.3g} to {self._rcs.max():.3g} m^2{source})")

    def __reduce__(self):  # pickles as its arrays (a campaign sends signatures to its workers)
        return (_rebuild_table, (self._azimuth, self._elevation, self._rcs, self._source))

    def rcs_at(self, azimuth_deg: ArrayLike, elevation_deg: ArrayLike) -> np.ndarray:
        """Interpolated cross-section at body-axis angles (deg, broadcastable; elevation clipped to [-90, 90]), m^2."""
        az = np.asarray(azimuth_deg, dtype=float)
        el = np.clip(np.asarray(elevation_deg, dtype=float), -90.0, 90.0)
        nodes, elevations = self._az_nodes, self._elevation
        a = nodes[0] + np.mod(az - nodes[0], 360.0)  # into [first, first + 360)
        i = np.clip(np.searchsorted(nodes, a, side="right") - 1, 0, nodes.size - 2)
        j = np.clip(np.searchsorted(elevations, el, side="right") - 1, 0, elevations.size - 2)
        s = (a - nodes[i]) / (nodes[i + 1] - nodes[i])
        t = (el - elevations[j]) / (elevations[j + 1] - elevations[j])
        g = self._log_rcs
        log_rcs = ((1.0 - s) * ((1.0 - t) * g[i, j] + t * g[i, j + 1])
                   + s * ((1.0 - t) * g[i + 1, j] + t * g[i + 1, j + 1]))
        return np.exp(log_rcs)

    def rcs(self, los_body: ArrayLike) -> np.ndarray:
        """Cross-section along lines of sight (``los_body`` shape (..., 3)), m^2, shape (...)."""
        azimuth, elevation = azimuth_elevation(los_body)
        return self.rcs_at(azimuth, elevation)

    @classmethod
    def from_csv(cls, path: str | Path) -> TabulatedRCS:
        """Read a table from CSV.

        The file: lines starting with ``#`` are comments (blank lines are skipped); the first other line
        is the header ``azimuth_deg,elevation_deg,rcs_m2``; then one line per grid point, every
        (azimuth, elevation) pair of the grid exactly once, in any order. Angles in deg, cross-section
        in m^2; see the class for what the grid must cover.

        Parameters
        ----------
        path : str or pathlib.Path

        Raises
        ------
        ValueError
            A malformed table, naming the file, the line and the column (a value that is not a number,
            a non-finite or non-positive cross-section, a duplicate or missing grid point, azimuths not
            covering a period, elevations not from -90 to 90 deg).
        """
        path = Path(path)
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except OSError as error:
            raise ValueError(f"{path}: cannot read the RCS table: {error.strerror or error}") from error
        header_seen = False
        points: dict[tuple[float, float], tuple[float, int]] = {}
        for number, raw in enumerate(lines, start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            cells = [cell.strip() for cell in line.split(",")]
            if not header_seen:
                if tuple(cells) != _COLUMNS:
                    raise ValueError(f"{path}, line {number}: the header must be {','.join(_COLUMNS)}, got {line!r}")
                header_seen = True
                continue
            if len(cells) != len(_COLUMNS):
                raise ValueError(f"{path}, line {number}: expected {len(_COLUMNS)} columns "
                                 f"({','.join(_COLUMNS)}), got {len(cells)}: {line!r}")
            values = []
            for column, (name, cell) in enumerate(zip(_COLUMNS, cells), start=1):
                try:
                    value = float(cell)
                except ValueError:
                    raise ValueError(f"{path}, line {number}, column {column} ({name}): not a number: "
                                     f"{cell!r}") from None
                if not math.isfinite(value):
                    raise ValueError(f"{path}, line {number}, column {column} ({name}): must be finite, "
                                     f"got {cell!r}")
                values.append(value)
            azimuth, elevation, rcs = values
            if rcs <= 0.0:
                raise ValueError(f"{path}, line {number}, column 3 (rcs_m2): must be > 0 m^2 (the table is "
                                 f"interpolated in log sigma), got {cells[2]!r}")
            if not -90.0 - _ANGLE_TOLERANCE <= elevation <= 90.0 + _ANGLE_TOLERANCE:
                raise ValueError(f"{path}, line {number}, column 2 (elevation_deg): must be in [-90, 90] deg, "
                                 f"got {cells[1]!r}")
            if (azimuth, elevation) in points:
                raise ValueError(f"{path}, line {number}: duplicate grid point azimuth {azimuth:g} deg, "
                                 f"elevation {elevation:g} deg (first on line {points[azimuth, elevation][1]})")
            points[azimuth, elevation] = (rcs, number)
        if not header_seen:
            raise ValueError(f"{path}: no header line {','.join(_COLUMNS)} (an empty table)")
        if not points:
            raise ValueError(f"{path}: the table has a header but no grid points")
        az = np.array(sorted({a for a, _ in points}))
        el = np.array(sorted({e for _, e in points}))
        line_of = np.zeros((az.size, el.size), dtype=int)
        rcs = np.zeros((az.size, el.size))
        az_index = {a: i for i, a in enumerate(az)}
        el_index = {e: j for j, e in enumerate(el)}
        for (a, e), (value, number) in points.items():
            rcs[az_index[a], el_index[e]] = value
            line_of[az_index[a], el_index[e]] = number
        missing = np.argwhere(line_of == 0)
        if missing.size:
            i, j = missing[0]
            raise ValueError(f"{path}: the grid of {az.size} azimuths x {el.size} elevations misses "
                             f"{len(missing)} point(s), the first azimuth {az[i]:g} deg, elevation {el[j]:g} deg "
                             f"(every pair must be given once)")

        def where(i: int, j: int) -> str:
            return f"line {line_of[i, j]} (azimuth {az[i]:g} deg, elevation {el[j]:g} deg)"

        try:
            return cls(az, el, rcs, source=path.name, where=where)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None


def _rebuild_table(azimuth: np.ndarray, elevation: np.ndarray, rcs: np.ndarray, source: str) -> TabulatedRCS:
    return TabulatedRCS(azimuth, elevation, rcs, source=source)


def example_table() -> TabulatedRCS:
    """The table shipped with rosefly: ``rosefly/guidance/data/c172_like_rcs.csv``.

    An **illustrative model, not a measured aircraft**: computed by rosefly (:func:`_c172_like_rcs`,
    ``signature._write_example_table()`` rewrites it) for a light aircraft of roughly Cessna 172
    proportions, on a 5 deg grid in azimuth (-180 to 180) and elevation (-90 to 90). It is the
    incoherent sum (powers add, no interference between parts) of

    * the fuselage as :class:`EllipsoidRCS` with semi-axes (4.1, 0.55, 0.7) m;
    * the wing as a flat rectangular plate in the body x-y plane, chord 1.5 m (x) by span 11.0 m (y);
    * the fin as a flat plate in the body x-z plane, chord 1.2 m (x) by height 1.5 m (z);

    each plate by physical optics, ``sigma = 4 pi A^2 / lambda^2`` at normal incidence, falling off as
    ``n^2 sinc^2(k l_1 p) sinc^2(k l_2 q)`` (``sinc x = sin x / x``, ``k = 2 pi / lambda``, ``(p, q, n)``
    the line of sight along the plate's sides and normal; Knott, Shaeffer & Tuley, *Radar Cross
    Section*, the flat plate by physical optics; Balanis, *Advanced Engineering Electromagnetics*, the
    rectangular plate's scattering), at the
    wavelength 2 m (150 MHz, a VHF surveillance radar): long enough that the wing's specular lobe
    (first null 5.2 deg off the normal across the span) is resolved by the 5 deg grid. At this
    wavelength the smaller parts are in the resonance region, where neither formula is accurate, and
    the engine, propeller, struts and tailplane are left out: the table has the structure of a real
    one (a nose-on minimum, broadside and belly lobes), not its values.
    """
    with resources.as_file(resources.files(__package__) / "data" / EXAMPLE_TABLE) as path:
        return TabulatedRCS.from_csv(path)


# The example table's model (example_table's docstring).
_EXAMPLE_WAVELENGTH = 2.0  # m
_EXAMPLE_FUSELAGE = (4.1, 0.55, 0.7)  # m, semi-axes along body x, y, z
_EXAMPLE_WING = (1.5, 11.0)  # m, chord along body x, span along body y; normal along z
_EXAMPLE_FIN = (1.2, 1.5)  # m, chord along body x, height along body z; normal along y
_EXAMPLE_STEP = 5  # deg, the grid step in azimuth and elevation


def _plate_rcs(p: np.ndarray, q: np.ndarray, n: np.ndarray, side_p: float, side_q: float,
               wavelength: float) -> np.ndarray:
    """Physical-optics monostatic cross-section (m^2) of a flat rectangular plate ``side_p`` x ``side_q`` (m).

    ``(p, q, n)`` are the unit line of sight's components along the plate's two sides and its normal.
    ``4 pi (side_p side_q)^2 / lambda^2 * n^2 * sinc^2(k side_p p) * sinc^2(k side_q q)`` (Knott et al.,
    the flat plate): the phase across the plate is ``2 k`` times the position along the line of sight, and
    ``np.sinc(x) = sin(pi x) / (pi x)``, hence the argument ``2 side p / lambda``.
    """
    peak = 4.0 * math.pi * (side_p * side_q) ** 2 / wavelength ** 2
    return (peak * n ** 2 * np.sinc(2.0 * side_p * p / wavelength) ** 2
            * np.sinc(2.0 * side_q * q / wavelength) ** 2)


def _c172_like_rcs(los_body: ArrayLike) -> np.ndarray:
    """The example table's model (see :func:`example_table`), m^2, along body-axis lines of sight."""
    los = _unit_los(los_body)
    u, v, w = los[..., 0], los[..., 1], los[..., 2]
    fuselage = EllipsoidRCS(_EXAMPLE_FUSELAGE).rcs(los)
    wing = _plate_rcs(u, v, w, *_EXAMPLE_WING, _EXAMPLE_WAVELENGTH)
    fin = _plate_rcs(u, w, v, *_EXAMPLE_FIN, _EXAMPLE_WAVELENGTH)
    return fuselage + wing + fin


def _los_from_angles(azimuth_deg: ArrayLike, elevation_deg: ArrayLike) -> np.ndarray:
    """Unit body-axis lines of sight at azimuth and elevation (deg): the inverse of :func:`azimuth_elevation`."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.stack(np.broadcast_arrays(np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)), axis=-1)


def _example_grid() -> tuple[np.ndarray, np.ndarray]:
    return (np.arange(-180, 181, _EXAMPLE_STEP, dtype=float), np.arange(-90, 91, _EXAMPLE_STEP, dtype=float))


def _write_example_table(path: str | Path | None = None) -> None:
    """Write the example table (:func:`example_table`) to ``path``, by default over the shipped file."""
    path = Path(__file__).resolve().parent / "data" / EXAMPLE_TABLE if path is None else path
    az, el = _example_grid()
    sigma = _c172_like_rcs(_los_from_angles(az[:, None], el[None, :]))
    sigma[:, 0] = sigma[0, 0]  # the poles: one direction (cos(90 deg) leaves ~1e-17 of azimuth in the vector)
    sigma[:, -1] = sigma[0, -1]
    header = [
        "# Radar cross-section of a light aircraft of roughly Cessna 172 proportions: an ILLUSTRATIVE MODEL,",
        "# NOT A MEASURED AIRCRAFT. Computed by rosefly (rosefly.guidance.signature._c172_like_rcs;",
        "# rosefly.guidance.signature._write_example_table() rewrites this file) as the incoherent sum of",
        f"#   the fuselage: optical-region ellipsoid, semi-axes {_EXAMPLE_FUSELAGE} m along body x, y, z",
        "#     (sigma = pi a^2 b^2 c^2 / (a^2 u^2 + b^2 v^2 + c^2 w^2)^2);",
        f"#   the wing: flat plate in the body x-y plane, {_EXAMPLE_WING[0]} m chord (x) by "
        f"{_EXAMPLE_WING[1]} m span (y);",
        f"#   the fin: flat plate in the body x-z plane, {_EXAMPLE_FIN[0]} m chord (x) by "
        f"{_EXAMPLE_FIN[1]} m height (z);",
        "#   each plate by physical optics: sigma = 4 pi A^2 / lambda^2 at normal incidence, times",
        "#   n^2 sinc^2(k l1 p) sinc^2(k l2 q) off it (Knott, Shaeffer & Tuley, Radar Cross Section),",
        f"#   at the wavelength {_EXAMPLE_WAVELENGTH} m (150 MHz, VHF), so that the 5 deg grid resolves "
        "the wing's lobe.",
        "# The smaller parts are in the resonance region at this wavelength, where these formulas are not accurate;",
        "# engine, propeller, struts and tailplane are left out.",
        "# Body axes: x forward, y right, z down; (u, v, w) the unit line of sight from the aircraft to the radar.",
        "# azimuth_deg = atan2(v, u) (+ right of the nose), elevation_deg = atan2(-w, hypot(u, v)) (+ above the",
        "# body x-y plane); rcs_m2 in m^2. rosefly interpolates log(rcs) bilinearly, periodic in azimuth.",
        ",".join(_COLUMNS),
    ]
    rows = [f"{a:g},{e:g},{s:.6g}" for i, a in enumerate(az) for j, e in enumerate(el) for s in [sigma[i, j]]]
    Path(path).write_text("\n".join(header + rows) + "\n", encoding="utf-8")


def line_of_sight_body(aircraft_enu: ArrayLike, radar_enu: ArrayLike, heading: ArrayLike, pitch: ArrayLike,
                       bank: ArrayLike) -> np.ndarray:
    """Unit line of sight from the aircraft to the radar in body axes.

    The ENU offset ``radar - aircraft`` becomes NED as ``(north, east, -up)`` and body axes by the 3-2-1
    rotation ``C = R_x(bank) R_y(pitch) R_z(heading)`` (frame rotations; Stevens, Lewis & Johnson,
    *Aircraft Control and Simulation*): ``los_body = C @ d_ned / |d_ned|``.

    Parameters
    ----------
    aircraft_enu, radar_enu : array_like, shape (..., 3)
        Positions east, north, up, m (broadcastable against each other).
    heading, pitch, bank : array_like
        Attitude, rad: heading clockwise from north, pitch nose up, bank right wing down (broadcastable
        against the positions' leading shape).

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        The unit line of sight ``(u, v, w)`` along body x (forward), y (right), z (down).

    Raises
    ------
    ValueError
        Positions not of shape (..., 3), non-finite values, or the aircraft on the radar (no direction).
    """
    arrays = {}
    for name, value in (("aircraft_enu", aircraft_enu), ("radar_enu", radar_enu)):
        try:
            arrays[name] = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError(f"{name} must be an array of numbers of shape (..., 3) (east, north, up in m), "
                            f"got {value!r}") from error
        if arrays[name].ndim == 0 or arrays[name].shape[-1] != 3:
            raise ValueError(f"{name} must have shape (..., 3) (east, north, up in m), got shape "
                             f"{arrays[name].shape}")
    for name, value in (("heading", heading), ("pitch", pitch), ("bank", bank)):
        try:
            arrays[name] = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError(f"{name} must be a number or an array of numbers (rad), got {value!r}") from error
    for name, array in arrays.items():
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} must be finite, got {array!r}")
    d = arrays["radar_enu"] - arrays["aircraft_enu"]
    north, east, down = d[..., 1], d[..., 0], -d[..., 2]
    norm = np.sqrt(north ** 2 + east ** 2 + down ** 2)
    if np.any(norm == 0.0):
        raise ValueError("aircraft_enu and radar_enu coincide: the line of sight has no direction")
    north, east, down = north / norm, east / norm, down / norm
    cy, sy = np.cos(arrays["heading"]), np.sin(arrays["heading"])
    cp, sp = np.cos(arrays["pitch"]), np.sin(arrays["pitch"])
    cr, sr = np.cos(arrays["bank"]), np.sin(arrays["bank"])
    # heading: NED -> intermediate frame 1 (about down)
    x1 = cy * north + sy * east
    y1 = -sy * north + cy * east
    # pitch: frame 1 -> frame 2 (about y1)
    x2 = cp * x1 - sp * down
    z2 = sp * x1 + cp * down
    # bank: frame 2 -> body (about x2)
    y3 = cr * y1 + sr * z2
    z3 = -sr * y1 + cr * z2
    return np.stack(np.broadcast_arrays(x2, y3, z3), axis=-1)

