"""Shared fixtures of the test suite."""

import pytest

from rosefly.guidance import laws
from rosefly.sim import meters


@pytest.fixture(autouse=True, scope="module")
def _plug_in_registries_as_each_module_found_them():
    """Planning a rendezvous registers the arrival meter, and planning a classification mission the look
    meter and the mission's law, for the rest of the process (sim.arrival_meter, sim.classification):
    each test module leaves the meter and law registries as it found them, so that no other module's
    flights depend on which modules ran before."""
    saved_meters, saved_laws = list(meters._registered), list(laws._registered)
    yield
    meters._registered[:] = saved_meters
    laws._registered[:] = saved_laws
