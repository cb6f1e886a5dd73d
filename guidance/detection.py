"""Probability of detection: single-pulse Swerling models, a scanning radar, and its cumulative chance.

The detector is a single-pulse square-law detector with a fixed threshold in complex Gaussian
noise: the noise-normalised detection statistic ``z = |s + n|^2`` with ``E|n|^2 = 1`` exceeds the
threshold ``T = ln(1 / Pfa)`` on noise alone with probability ``exp(-T) = Pfa``. With ``S`` the mean
signal-to-noise ratio (linear, ``S = 10^(snr_db / 10)``):

* ``"swerling0"`` (steady target, Rice statistic): ``Pd = Q_1(sqrt(2 S), sqrt(2 T))``, Marcum's Q
  function, evaluated as the survival function of a non-central chi-square with 2 degrees of freedom
  and non-centrality ``2 S`` at ``2 T`` (Richards, *Fundamentals of Radar Signal Processing*, the chapter
  on threshold detection; Mahafza, *Radar Systems Analysis and Design Using MATLAB*, Pd of a steady target);
* ``"swerling1"`` (Rayleigh amplitude, ``|s|^2`` exponential with mean ``S``, constant over a pulse):
  ``Pd = Pfa^(1 / (1 + S))`` (Richards, ibid.; ``z`` is then exponential with mean ``1 + S``);
* ``"swerling3"`` (``|s|^2`` chi-square with 4 degrees of freedom, mean ``S``: one dominant scatterer
  and many small ones): ``Pd = exp(-2 T / (2 + S)) (1 + 2 S T / (2 + S)^2)``. This is the single-pulse
  case of Mahafza's Swerling III result for ``n_p <= 2`` pulses (Mahafza, the section on detecting
  Swerling III targets, after Meyer & Mayer, *Radar Target Detection*, 1973),
  ``K_0 = exp(-V_T / (1 + n_p S / 2)) (1 + 2 / (n_p S))^(n_p - 2) (1 + V_T / (1 + n_p S / 2)
  - 2 (n_p - 2) / (n_p S))``: with ``n_p = 1`` and ``V_T = T``,
  ``(S / (2 + S)) ((2 + S) / S + 2 T / (2 + S)) = 1 + 2 S T / (2 + S)^2``. Richards lists the same
  single-sample expression among the Swerling models' Pd. ``tests/test_detection.py`` checks it
  against the quadrature of the steady-target Pd over the chi-square-4 fluctuation and against a Monte
  Carlo of the detector.

A radar scans: :class:`Detector` has one look per ``scan_period`` and the looks are independent, so the
chance of at least one detection along a track is ``1 - prod_k (1 - Pd(t_k))``; several radars
combine the same way (:func:`combine`).

SNR is in dB only at the interface; ranges in m, cross-sections in m^2, times in s, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import ncx2

from .signature import Signature, line_of_sight_body

__all__ = ["DETECTION_MODELS", "probability_of_detection", "Detector", "combine"]

DETECTION_MODELS = ("swerling0", "swerling1", "swerling3")
"""The target models :func:`probability_of_detection` knows (single pulse, square-law detector)."""

TRACK_COLUMNS = ("time", "east", "north", "up", "heading", "pitch", "bank")
"""What :meth:`Detector.cumulative` reads of a track: time (s), position east, north, up (m), attitude (rad)."""

# A scan at k * scan_period counts when it is at most this many scan periods past the track's end
# (a log ending at 10.0 s has its scan at 10.0 s with a 0.1 s period, though 10.0 / 0.1 < 100 in floats).
_SCAN_TOLERANCE = 1e-9


def _check_pfa(pfa: ArrayLike, name: str = "pfa") -> np.ndarray:
    if isinstance(pfa, (bool, str, bytes)):
        raise TypeError(f"{name} must be a probability of false alarm in (0, 1), got {pfa!r}")
    try:
        value = np.asarray(pfa, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be a probability of false alarm in (0, 1), got {pfa!r}") from error
    if not np.all((value > 0.0) & (value < 1.0)):  # also refuses NaN
        raise ValueError(f"{name} must be in (0, 1) (a probability of false alarm, e.g. 1e-6), got {pfa!r}")
    return value


def _check_model(model: Any) -> str:
    if not isinstance(model, str):
        raise TypeError(f"model must be one of {', '.join(DETECTION_MODELS)}, got {model!r}")
    if model not in DETECTION_MODELS:
        raise ValueError(f"model must be one of {', '.join(DETECTION_MODELS)}, got {model!r}")
    return model


def probability_of_detection(snr_db: ArrayLike, pfa: ArrayLike, model: str) -> np.ndarray:
    """Single-pulse probability of detection of a square-law detector with a fixed threshold.

    Parameters
    ----------
    snr_db : array_like
        Mean signal-to-noise ratio, dB (``-inf`` is no signal: ``Pd = Pfa``; ``+inf`` gives 1; NaN is
        refused).
    pfa : float or array_like
        Probability of false alarm, in (0, 1) (broadcast against ``snr_db``).
    model : {"swerling0", "swerling1", "swerling3"}
        The target's fluctuation (see the module docstring for the formulas and their sources).

    Returns
    -------
    numpy.ndarray
        Pd in [Pfa, 1], the broadcast shape of ``snr_db`` and ``pfa``.
    """
    model = _check_model(model)
    pfa = _check_pfa(pfa)
    if isinstance(snr_db, (bool, str, bytes)):
        raise TypeError(f"snr_db must be a number or an array of numbers (dB), got {snr_db!r}")
    try:
        snr_db = np.asarray(snr_db, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"snr_db must be a number or an array of numbers (dB), got {snr_db!r}") from error
    if np.any(np.isnan(snr_db)):
        raise ValueError(f"snr_db must not be NaN, got {snr_db!r}")
    snr_db, pfa = np.broadcast_arrays(snr_db, pfa)
    snr = 10.0 ** (snr_db / 10.0)
    threshold = -np.log(pfa)  # T = ln(1 / Pfa), the threshold on |s + n|^2 / noise power
    infinite = np.isinf(snr)
    finite_snr = np.where(infinite, 0.0, snr)
    if model == "swerling0":
        pd = ncx2.sf(2.0 * threshold, 2.0, 2.0 * finite_snr)
    elif model == "swerling1":
        pd = pfa ** (1.0 / (1.0 + finite_snr))
    else:  # swerling3, written in a = 1 / (2 + S) so that S -> inf gives 1 without inf / inf
        a = 1.0 / (2.0 + finite_snr)
        pd = np.exp(-2.0 * threshold * a) * (1.0 + 2.0 * threshold * a * (1.0 - 2.0 * a))
    return np.clip(np.where(infinite, 1.0, pd), 0.0, 1.0)


def _positive(value: Any, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"Detector.{name} must be a number ({unit}), got {value!r}")
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"Detector.{name} must be finite and > 0 ({unit}), got {value!r}")
    return float(value)


def _track_column(track: Any, name: str) -> np.ndarray:
    """A track's column: ``track[name]`` of a mapping (or a table that has no such attribute), else ``track.name``."""
    if isinstance(track, Mapping):
        if name not in track:
            raise ValueError(f"track has no column {name!r} (a track has {', '.join(TRACK_COLUMNS)})")
        value = track[name]
    elif hasattr(track, name):
        value = getattr(track, name)
    else:
        try:
            value = track[name]
        except (KeyError, IndexError, TypeError, ValueError):
            raise ValueError(f"track has no column {name!r} (a track has {', '.join(TRACK_COLUMNS)})") from None
    try:
        column = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"track.{name} must be an array of numbers, got {value!r}") from error
    if column.ndim != 1:
        raise ValueError(f"track.{name} must be one-dimensional (one value per sample), got shape {column.shape}")
    if not np.all(np.isfinite(column)):
        raise ValueError(f"track.{name} must be finite")
    return column


def _radar_position(radar: Any) -> np.ndarray:
    values = []
    for name in ("east", "north", "up"):
        if not hasattr(radar, name):
            raise TypeError(f"radar must have east, north and up (m), like rosefly's Radar; {radar!r} has no {name}")
        value = getattr(radar, name)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not math.isfinite(value):
            raise ValueError(f"radar.{name} must be a finite number (m), got {value!r}")
        values.append(float(value))
    return np.array(values)


class Detector:
    """A scanning radar's detection law: one independent look every ``scan_period``.

    The mean signal-to-noise ratio of a target of cross-section ``sigma`` at slant range ``r`` is the
    radar equation scaled from a reference (Skolnik, *Introduction to Radar Systems*, the simple form of
    the radar equation; the range enters as 1 / r^4):
    ``SNR(sigma, r) = snr_db + 10 log10(sigma / 1 m^2) + 40 log10(range_ref / r)`` dB.

    Parameters
    ----------
    snr_db : float
        SNR of a 1 m^2 target at ``range_ref``, dB (finite). Kept as :attr:`reference_snr_db`: the name
        ``snr_db`` is the method giving the SNR of a target.
    range_ref : float
        Reference slant range, m (> 0).
    pfa : float
        Probability of false alarm per look, in (0, 1).
    model : {"swerling0", "swerling1", "swerling3"}
        Target fluctuation (:func:`probability_of_detection`).
    scan_period : float
        Time between looks, s (> 0). Looks are at ``t_k = k * scan_period``, k = 0, 1, ...

    Notes
    -----
    Detectors are immutable, compare equal by their parameters and pickle.
    """

    __slots__ = ("_reference_snr_db", "_range_ref", "_pfa", "_model", "_scan_period")

    def __init__(self, snr_db: float, range_ref: float, pfa: float, model: str, scan_period: float) -> None:
        if isinstance(snr_db, bool) or not isinstance(snr_db, (int, float, np.integer, np.floating)):
            raise TypeError(f"Detector.snr_db must be a number (dB), got {snr_db!r}")
        if not math.isfinite(snr_db):
            raise ValueError(f"Detector.snr_db must be finite (dB), got {snr_db!r}")
        if isinstance(pfa, bool) or not isinstance(pfa, (int, float, np.integer, np.floating)):
            raise TypeError(f"Detector.pfa must be a number in (0, 1), got {pfa!r}")
        try:
            _check_model(model)
        except (TypeError, ValueError) as error:
            raise type(error)(f"Detector.{error}") from None
        set_ = object.__setattr__
        set_(self, "_reference_snr_db", float(snr_db))
        set_(self, "_range_ref", _positive(range_ref, "range_ref", "m"))
        set_(self, "_pfa", float(_check_pfa(pfa, "Detector.pfa")))
        set_(self, "_model", model)
        set_(self, "_scan_period", _positive(scan_period, "scan_period", "s"))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Detector is immutable (cannot set {name})")

    def _key(self) -> tuple:
        return (self._reference_snr_db, self._range_ref, self._pfa, self._model, self._scan_period)

    def __eq__(self, other: object) -> bool:
        return self._key() == other._key() if isinstance(other, Detector) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        return (f"Detector(snr_db={self._reference_snr_db!r}, range_ref={self._range_ref!r}, pfa={self._pfa!r}, "
                f"model={self._model!r}, scan_period={self._scan_period!r})")

    def __reduce__(self):
        return (Detector, self._key())

    @property
    def reference_snr_db(self) -> float:
        """SNR of a 1 m^2 target at :attr:`range_ref`, dB (the constructor's ``snr_db``)."""
        return self._reference_snr_db

    @property
    def range_ref(self) -> float:
        """Reference slant range, m."""
        return self._range_ref

    @property
    def pfa(self) -> float:
        """Probability of false alarm per look."""
        return self._pfa

    @property
    def model(self) -> str:
        """Target fluctuation model, one of :data:`DETECTION_MODELS`."""
        return self._model

    @property
    def scan_period(self) -> float:
        """Time between looks, s."""
        return self._scan_period

    def snr_db(self, rcs: ArrayLike, r: ArrayLike) -> np.ndarray:
        """Mean SNR of a target, dB: ``reference_snr_db + 10 log10(rcs) + 40 log10(range_ref / r)``.

        Parameters
        ----------
        rcs : array_like
            Cross-section, m^2 (finite, >= 0; 0 gives -inf dB).
        r : array_like
            Slant range, m (finite, > 0; broadcast against ``rcs``).

        Returns
        -------
        numpy.ndarray
            SNR, dB.
        """
        try:
            rcs = np.asarray(rcs, dtype=float)
            r = np.asarray(r, dtype=float)
        except (TypeError, ValueError) as error:
            raise TypeError("rcs (m^2) and r (m) must be numbers or arrays of numbers") from error
        if np.any(~np.isfinite(rcs) | (rcs < 0.0)):
            raise ValueError(f"rcs must be finite and >= 0 (m^2), got {rcs!r}")
        if np.any(~np.isfinite(r) | (r <= 0.0)):
            raise ValueError(f"r must be finite and > 0 (slant range, m), got {r!r}")
        with np.errstate(divide="ignore"):  # rcs = 0: no echo, -inf dB
            return self._reference_snr_db + 10.0 * np.log10(rcs) + 40.0 * np.log10(self._range_ref / r)

    def pd(self, rcs: ArrayLike, r: ArrayLike) -> np.ndarray:
        """Probability of detection in one look at cross-section ``rcs`` (m^2) and slant range ``r`` (m)."""
        return probability_of_detection(self.snr_db(rcs, r), self._pfa, self._model)

    def scans(self, track: Any, radar: Any, signature: Signature) -> tuple[np.ndarray, np.ndarray]:
        """The looks at a track and their probabilities of detection.

        Parameters
        ----------
        track : mapping or object
            Arrays (one value per sample) ``time`` (s, strictly increasing), ``east, north, up`` (m) and
            ``heading, pitch, bank`` (rad): the flight log's state columns.
        radar : object
            With ``east, north, up`` (m), e.g. :class:`rosefly.guidance.Radar`.
        signature : Signature
            The aircraft's cross-section by body-axis line of sight.

        Returns
        -------
        times, pd : numpy.ndarray
            The look times ``k * scan_period`` within [first, last] time of the track (within
            1e-9 scan periods), s, and Pd at each. The track's state at a look is interpolated
            linearly in time, the angles unwrapped first.
        """
        columns = {name: _track_column(track, name) for name in TRACK_COLUMNS}
        time = columns["time"]
        if time.size == 0:
            raise ValueError("track has no samples")
        for name, column in columns.items():
            if column.shape != time.shape:
                raise ValueError(f"track.{name} has {column.size} samples, track.time {time.size}")
        if np.any(np.diff(time) <= 0.0):
            raise ValueError("track.time must be strictly increasing (s)")
        if not callable(getattr(signature, "rcs", None)):
            raise TypeError(f"signature must have rcs(los_body) (a Signature), got {signature!r}")
        position = _radar_position(radar)
        first = math.ceil(time[0] / self.scan_period - _SCAN_TOLERANCE)
        last = math.floor(time[-1] / self.scan_period + _SCAN_TOLERANCE)
        looks = np.arange(first, last + 1) * self.scan_period
        if looks.size == 0:
            return looks, np.zeros(0)
        state = {name: np.interp(looks, time, np.unwrap(columns[name]) if name in ("heading", "pitch", "bank")
                                 else columns[name]) for name in TRACK_COLUMNS[1:]}
        aircraft = np.stack([state["east"], state["north"], state["up"]], axis=-1)
        los = line_of_sight_body(aircraft, position, state["heading"], state["pitch"], state["bank"])
        slant = np.linalg.norm(position - aircraft, axis=-1)
        return looks, self.pd(signature.rcs(los), slant)

    def cumulative(self, track: Any, radar: Any, signature: Signature) -> float:
        """Chance of at least one detection along a track: ``1 - prod_k (1 - Pd(t_k))`` over its looks.

        See :meth:`scans` for the arguments. A track with no look (shorter than a scan period and not
        starting on one) gives 0.
        """
        _, pd = self.scans(track, radar, signature)
        return float(combine(pd)) if pd.size else 0.0


def combine(probabilities: ArrayLike, axis: int = 0) -> np.ndarray:
    """Chance of at least one of independent detections: ``1 - prod (1 - P)`` along ``axis``.

    Parameters
    ----------
    probabilities : array_like
        Probabilities in [0, 1], e.g. one per radar (from :meth:`Detector.cumulative`).
    axis : int, optional
        The axis combined (default 0: the radars first).

    Returns
    -------
    numpy.ndarray
        The combined probability (0-d for a 1-D input; 0 for none).
    """
    try:
        p = np.asarray(probabilities, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"probabilities must be numbers in [0, 1], got {probabilities!r}") from error
    if not np.all((p >= 0.0) & (p <= 1.0)):
        raise ValueError(f"probabilities must be in [0, 1], got {probabilities!r}")
    if p.ndim == 0:
        return p
    with np.errstate(divide="ignore"):  # P = 1: log(0) = -inf, and the result 1
        return -np.expm1(np.sum(np.log1p(-p), axis=axis))
