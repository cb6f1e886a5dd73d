"""Meters: plug-ins of the flight loop that measure each vehicle's flight, a block of ticks at a time.

Every few guidance ticks (512, and at the end) the loop hands each meter of a vehicle a
:class:`SampleBlock`: the ticks since the last block as arrays (the loop's time, the position, the
aircraft states, the commands), in time order. The meter returns its log columns for those ticks,
which the loop writes into the vehicle's state messages after its own fields. When the vehicle is
done, each meter's :meth:`Meter.report` gives its fields of the vehicle's report. Blocks keep the
per-tick cost of metering at nothing (a meter works with NumPy on the block); a meter that must see
the ticks one by one iterates :meth:`SampleBlock.samples`.

A meter is made per vehicle by a factory, ``factory(context) -> Meter``, from a
:class:`MeterContext`. The built-in meters, in this order:

* the exposure meter (:class:`rosefly.sim.meters.exposure.ExposureMeter`): the log columns
  ``exposure_rate``, ``exposure_planar``, ``exposure_slant``, ``arc_length`` and the report fields
  ``realised_planar``, ``realised_slant``, ``realised_time``, ``flown_length``;
* :class:`HoldsMeter`: ``max_altitude_error``, ``max_airspeed_error`` (no log columns);
* :class:`SaturationMeter`: ``max_saturation_time`` (no log columns);
* the detection meter (:mod:`rosefly.sim.meters.detection`), with a signature or a detector only;
* the visibility meter (:mod:`rosefly.sim.meters.visibility`), with ``[terrain]`` or a pop-up threat only:
  ``visible_<j>`` per threat and ``ground_clearance``; its gate (:class:`Visibility`, the context's
  ``visibility``) is what the exposure and detection meters count a threat through.

:func:`register_meter` adds a factory after them: its meter's columns and report fields then
appear in every flight's log and report (``VehicleRecord.extra``) until
:func:`unregister_meter` removes it.
"""

from __future__ import annotations

from collections.abc import Sequence

from .detection import DetectionMeter, detection_meter
from .exposure import ExposureMeter
from .inner_loop import HoldsMeter, SaturationMeter
from .samples import Gate, Meter, MeterContext, MeterFactory, NullMeter, Sample, SampleBlock
from .visibility import Visibility, VisibilityMeter, visibility_meter

__all__ = ["Sample", "SampleBlock", "Gate", "MeterContext", "Meter", "MeterFactory", "NullMeter", "HoldsMeter",
           "SaturationMeter", "ExposureMeter", "DetectionMeter", "Visibility", "VisibilityMeter", "BUILT_IN_METERS",
           "register_meter", "unregister_meter", "meter_factories", "build_meters"]


BUILT_IN_METERS: tuple[MeterFactory, ...] = (
    lambda c: ExposureMeter(c.threats, origin=c.origin, visibility=c.visibility),
    lambda c: HoldsMeter(c.altitude, c.airspeed),
    lambda c: SaturationMeter(c.tick),
    detection_meter,
    visibility_meter,
)
"""The factories of the meters every flight has, in column and report order."""

_registered: list[MeterFactory] = []


def register_meter(factory: MeterFactory) -> MeterFactory:
    """Add a meter to every vehicle of every later flight, after the built-in ones.

    Parameters
    ----------
    factory : callable
        ``factory(context: MeterContext) -> Meter``.

    Returns
    -------
    callable
        ``factory`` (so that this works as a decorator).
    """
    if not callable(factory):
        raise TypeError(f"a meter factory is a callable factory(context) -> Meter, got {factory!r}")
    _registered.append(factory)
    return factory


def unregister_meter(factory: MeterFactory) -> None:
    """Remove a factory added by :func:`register_meter` (ValueError if it was not registered)."""
    _registered.remove(factory)


def meter_factories() -> tuple[MeterFactory, ...]:
    """The built-in factories, then the registered ones, in order."""
    return BUILT_IN_METERS + tuple(_registered)


def build_meters(context: MeterContext, extra: Sequence[MeterFactory] = ()) -> tuple[Meter, ...]:
    """A vehicle's meters, one per factory of :func:`meter_factories`, then one per factory of ``extra``
    (its mission's: :attr:`rosefly.sim.missions.VehicleTask.meters`).

    Raises
    ------
    TypeError
        A factory that made something that is not a :class:`Meter`.
    """
    meters = tuple(factory(context) for factory in (*meter_factories(), *extra))
    for m in meters:
        if not isinstance(m, Meter):
            raise TypeError(f"a meter factory made {m!r}, which lacks columns, measure or report")
    return meters
