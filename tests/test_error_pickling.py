"""Every rosefly exception crosses a process boundary whole: a process pool's worker that raises one hands
the parent the same error (type, message, attributes) instead of breaking the pool.

Python pickles an exception as ``type(e)(*e.args)``; ours take other arguments than their ``args``
(``ScenarioError(source, field, reason)``), which failed to unpickle in the parent: ``BrokenProcessPool``.
"""

from __future__ import annotations

import importlib
import inspect
import pickle
import pkgutil
from concurrent.futures import ProcessPoolExecutor

import pytest

import rosefly.aircraft
import rosefly.guidance
import rosefly.sim

# Arguments to build one of each exception class with its own __init__ (a new one must be added here).
SAMPLES = {
    "PlanningError": (("no path",), {"field": "goal"}),
    "NoOptimalPathError": ((1.2, 4, 3e-9), {}),
    "LengthBoundError": (("too short",), {"length": 1.0, "bound": 2.0, "which": "distance", "field": "length"}),
    "RendezvousError": (("no common time",), {"vehicles": [0, 2], "intervals": [(1.0, 2.0)], "field": None}),
    "UnknownAircraftError": (("c999", ("c172x", "OV10"), "not a JSBSim model"), {}),
    "TrimError": (("c172x", 1500.0, 52.0, "did not converge"), {}),
    "DispersionError": (("dispersions.vary[0].sd", "must be > 0"), {}),
    "FieldError": (("vehicles[0].speed", "out of range"), {}),
    "SummaryError": (("summary.json", "vehicles", "missing"), {}),
    "RegressError": (("baseline.json", "tolerances", "unknown metric"), {}),
    "ScenarioError": (("a.toml", "vehicles[0].goal", "missing required key"), {}),
}


def _exception_classes() -> dict[str, type[BaseException]]:
    found = {}
    for package in (rosefly.guidance, rosefly.aircraft, rosefly.sim):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name.startswith("rosefly.sim.gym"):  # the optional gym extra
                continue
            module = importlib.import_module(info.name)
            for name, obj in vars(module).items():
                if inspect.isclass(obj) and issubclass(obj, BaseException) and obj.__module__ == info.name:
                    found[name] = obj
    return found


CLASSES = _exception_classes()


def _sample(name: str) -> BaseException:
    cls = CLASSES[name]
    args, kwargs = SAMPLES.get(name, (("what went wrong",), {}))
    return cls(*args, **kwargs)


def test_every_exception_with_its_own_init_has_a_sample():
    own = {name for name, cls in CLASSES.items() if "__init__" in vars(cls)}
    assert own <= set(SAMPLES), f"add a sample for {sorted(own - set(SAMPLES))}"


@pytest.mark.parametrize("name", sorted(n for n, c in CLASSES.items() if not issubclass(c, Warning)))
def test_an_exception_pickles_whole(name):
    error = _sample(name)
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is type(error)
    assert str(again) == str(error) and again.args == error.args
    assert vars(again) == vars(error)


def _raise_scenario_error(source: str) -> None:
    from rosefly.sim.scenario import ScenarioError

    raise ScenarioError(source, "threats.file", "no such file")


def test_a_worker_process_hands_its_scenario_error_to_the_parent():
    from rosefly.sim.scenario import ScenarioError

    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(_raise_scenario_error, "mission.toml")
        with pytest.raises(ScenarioError, match="mission.toml: threats.file: no such file") as caught:
            future.result(timeout=60)
    assert caught.value.field == "threats.file" and caught.value.source == "mission.toml"
