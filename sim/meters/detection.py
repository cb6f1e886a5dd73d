"""What the radars saw of a vehicle in flight: its radar cross-section by aspect and its detections.

At every guidance tick the meter takes the aircraft's attitude from JSBSim (heading, pitch, bank of
the tick's state) and, for every radar threat ``j``, the unit line of sight from the aircraft to the
radar in body axes (:func:`rosefly.guidance.signature.line_of_sight_body`; x forward, y right, z
down, NED -> body by the 3-2-1 rotation), the vehicle's radar cross-section toward it (its
``signature``; 1 m^2 from every aspect when the scenario gives it none) and the slant range. At each
scan of a radar with a ``detection`` table (t_k = k * scan_period, on guidance ticks) it evaluates
the single-scan probability of detection (:meth:`rosefly.guidance.detection.Detector.pd`), and
keeps the probability that some scan of some radar detected the vehicle so far,
``1 - prod_j prod_k (1 - Pd_jk)``.

Geometry: positions in the planning plane with geodetic heights (the state's east, north, up and the
threat's), as :meth:`rosefly.guidance.detection.Detector.cumulative` takes a logged track, so that a
log can be scored again exactly; the Earth's curvature then tilts a radar's elevation seen from the
aircraft by about r / (2 R) rad (0.045 deg at 10 km, 0.45 deg at 100 km).

Log columns (per vehicle, on its state topic: a Foxglove or Rerun user plots them like any state):
``rcs_<j>`` (m^2, toward threat j, for each radar), ``pd_<j>`` (the scan's Pd, NaN between scans,
for each radar with a detector), ``detection_probability`` (cumulative, all radars) and
``signature_exposure`` (cumulative ``sum_j integral sigma_j power_j / r_j^4 ds`` along the 3D
path, trapezoidal between ticks). Report fields: ``detection_probability`` (NaN without a detector)
and ``signature_exposure``. A scenario that declares no signature and no detector gets no columns
and no fields (its logs and reports unchanged).

With a visibility gate (:mod:`rosefly.sim.meters.visibility`: terrain or pop-up threats) a radar counts
only at the ticks it sees the vehicle: its signature-weighted rate is zero at the others, and a scan
made while it does not see the vehicle (switched off, or the terrain in the way) detects nothing
(``pd_<j>`` = 0 there). ``rcs_<j>`` is logged at every tick (the aspect does not depend on being seen).
"""

from __future__ import annotations

import math

import numpy as np

from rosefly.guidance.signature import line_of_sight_body

from .samples import MeterContext, NullMeter, SampleBlock

__all__ = ["DetectionMeter", "detection_meter", "SCAN_TOLERANCE"]

SCAN_TOLERANCE = 1e-6
"""A tick is a scan when its time is this close (in scan periods) to a whole number of them: tick
times are whole numbers of FDM steps times dt, so a scan period of whole guidance periods lands on
ticks to rounding."""


class DetectionMeter:
    """Radar cross-section, detections and signature-weighted exposure of one vehicle (see the module).

    Parameters
    ----------
    context : MeterContext
        Its ``signature`` (not None) and ``detectors`` (one per threat, or empty).
    """

    def __init__(self, context: MeterContext) -> None:
        threats = tuple(context.threats)
        detectors = tuple(context.detectors) or (None,) * len(threats)
        if len(detectors) != len(threats):
            raise ValueError(f"{len(detectors)} detectors for {len(threats)} threats; one per threat (None for none)")
        self._signature = context.signature
        self._visibility = context.visibility
        self._radars = [(j, t, detectors[j]) for j, t in enumerate(threats) if t.kind == "radar"]
        self._positions = np.array([(t.east, t.north, t.up) for _, t, _ in self._radars], dtype=float).reshape(-1, 3)
        self.columns = (tuple(f"rcs_{j}" for j, _, _ in self._radars)
                        + tuple(f"pd_{j}" for j, _, d in self._radars if d is not None)
                        + ("detection_probability", "signature_exposure"))
        self._detected = any(d is not None for _, _, d in self._radars)
        self._missed = 1.0  # probability that no scan so far detected the vehicle
        self._exposure = 0.0
        self._last: tuple[np.ndarray, float] | None = None  # the last tick's position and rate

    def measure(self, block: SampleBlock) -> dict[str, np.ndarray]:
        """The block's columns (see the module docstring); needs the ticks' aircraft states."""
        state = block.state
        if state is None:
            raise ValueError("the detection meter needs the aircraft states of the samples (their attitude)")
        here = np.column_stack((block.east, block.north, block.up)).astype(float).reshape(-1, 3)
        n = len(here)
        out: dict[str, np.ndarray] = {}
        rate = np.zeros(n)
        pd_columns = {}
        missed = np.ones(n)
        seen = None if self._visibility is None else self._visibility.seen(block)
        for k, (j, threat, detector) in enumerate(self._radars):
            radar = self._positions[k]
            los = line_of_sight_body(here, radar, state.heading, state.pitch, state.bank)
            sigma = np.asarray(self._signature.rcs(los), dtype=float).reshape(n)
            r = np.linalg.norm(here - radar, axis=1)
            out[f"rcs_{j}"] = sigma
            if seen is None:
                rate += sigma * threat.power / r**4
            else:  # nothing from a radar that does not see the vehicle
                rate += np.where(seen[j], sigma * threat.power / r**4, 0.0)
            if detector is not None:
                scans = block.time / detector.scan_period
                at_scan = np.abs(scans - np.round(scans)) <= SCAN_TOLERANCE
                pd = np.full(n, math.nan)
                if at_scan.any():
                    pd[at_scan] = detector.pd(sigma[at_scan], r[at_scan])
                    if seen is not None:  # a scan that cannot see the vehicle detects nothing
                        pd[at_scan & ~seen[j]] = 0.0
                pd_columns[f"pd_{j}"] = pd
                missed *= np.where(at_scan, 1.0 - np.nan_to_num(pd, nan=0.0), 1.0)
        out.update(pd_columns)
        cumulative_missed = self._missed * np.cumprod(missed)
        out["detection_probability"] = (1.0 - cumulative_missed) if self._detected else np.full(n, math.nan)
        if n:
            self._missed = float(cumulative_missed[-1])
        out["signature_exposure"] = self._integrate(here, rate)
        return out

    def _integrate(self, here: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """Cumulative signature-weighted exposure at each tick: trapezoids over the 3D chords."""
        if len(here) == 0:
            return np.zeros(0)
        previous, last_rate = (here[0], rate[0]) if self._last is None else self._last
        points = np.vstack([previous[None, :], here])
        rates = np.concatenate([[last_rate], rate])
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        cumulative = self._exposure + np.cumsum(0.5 * (rates[:-1] + rates[1:]) * chords)
        self._exposure = float(cumulative[-1])
        self._last = (here[-1], float(rate[-1]))
        return cumulative

    def report(self) -> dict[str, float]:
        """``detection_probability`` (NaN without a detector) and ``signature_exposure``."""
        return {"detection_probability": 1.0 - self._missed if self._detected else math.nan,
                "signature_exposure": self._exposure}


def detection_meter(context: MeterContext) -> DetectionMeter | NullMeter:
    """The built-in factory: a :class:`DetectionMeter` when the vehicle has a signature to evaluate
    (the scenario declares a signature or a detector), else a meter that records nothing."""
    return NullMeter() if context.signature is None else DetectionMeter(context)
