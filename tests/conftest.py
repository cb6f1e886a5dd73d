"""Shared fixtures of the test suite."""

import pytest

from rosefly.guidance import laws
from rosefly.sim import meters
from rosefly.sim.missions import registry as missions


@pytest.fixture(autouse=True, scope="module")
def _plug_in_registries_as_each_module_found_them():
    """Tests register meters, laws and missions of their own (the extension points): each test module
    leaves those registries as it found them, so that no other module's flights depend on which
    modules ran before in the same process."""
    saved = [(r, list(r)) for r in (meters._registered, laws._registered, missions._registered)]
    yield
    for registry, entries in saved:
        registry[:] = entries
