"""rosefly.sim.gym.vector: ParallelVectorEnv against Gymnasium's SyncVectorEnv over the same environments.

Real JSBSim flights of a copy of radar_symmetric cut short by its timeout (episodes of 40 steps), real worker
processes (spawned: about 2 s each to import rosefly), a real SIGKILL.
"""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="rosefly.sim.gym needs the gym extra (pip install 'rosefly[gym]')")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

from rosefly.sim.flight import FlightResult  # noqa: E402
from rosefly.sim.gym import ParallelVectorEnv, RoseflyEnv, make_parallel  # noqa: E402
from rosefly.sim.logs.reader import read_flight_log  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def short(tmp_path_factory) -> Path:
    """radar_symmetric with a timeout of 8 s: every episode is 40 steps, truncated."""
    text = (SCENARIOS / "radar_symmetric.toml").read_text(encoding="utf-8")
    text = text.replace("timeout = 400.0", "timeout = 8.0").replace("# check_feasibility = false",
                                                                    "check_feasibility = false")
    assert "timeout = 8.0" in text and "\ncheck_feasibility = false" in text
    path = tmp_path_factory.mktemp("vector") / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _same(a, b, where: str = "") -> None:
    """``a`` equals ``b``: arrays value for value (and dtype), dicts key for key in order, a flight by its records."""
    if isinstance(a, tuple):  # what reset and step return
        assert isinstance(b, tuple) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for key in a:
            _same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        if a.dtype == object:
            for k, (x, y) in enumerate(zip(a, b)):
                _same(x, y, f"{where}[{k}]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=where)  # bit for bit: the same flights
    elif isinstance(a, FlightResult):  # the loop's wall and CPU times differ from run to run, and the log's name
        assert isinstance(b, FlightResult)
        strip = [dataclasses.replace(v, log_path=None) for v in a.vehicles]
        assert strip == [dataclasses.replace(v, log_path=None) for v in b.vehicles], where
        assert a.fdm_steps == b.fdm_steps, where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def _compare(parallel, sync, steps: int, seed: int = 3) -> int:
    """Reset both with one seed and step both with the same random actions; returns the episodes that ended."""
    _same(parallel.reset(seed=seed), sync.reset(seed=seed), "reset")
    actions = np.random.default_rng(seed).uniform(-1.2, 1.2, (steps, parallel.num_envs, 1)).astype(np.float32)
    ended = 0
    for k, batch in enumerate(actions):
        got, expected = parallel.step(batch), sync.step(batch)
        _same(got, expected, f"step {k}")
        ended += int(np.count_nonzero(got[2] | got[3]))
    return ended


def test_three_environments_step_as_sync_vector_env_does(short):
    # num_envs 3 over one worker: this process steps sub-environments 0 and 1, the worker 2; 90 steps cross two
    # episode ends of each (autoreset at the next step, Gymnasium's default)
    parallel = ParallelVectorEnv(short, 3, workers=1)
    sync = SyncVectorEnv([lambda: RoseflyEnv(short)] * 3)
    try:
        assert len(parallel.worker_pids) == 1
        assert parallel.single_observation_space == sync.single_observation_space
        assert parallel.action_space == sync.action_space and parallel.observation_space == sync.observation_space
        assert _compare(parallel, sync, 90) == 6
        assert parallel.get_attr("optimum") == sync.get_attr("optimum")
        mask = np.array([False, True, True])  # the mask of Gymnasium's reset options: only these start again
        _same(parallel.reset(seed=7, options={"reset_mask": mask}), sync.reset(seed=7, options={"reset_mask": mask}),
              "masked reset")
    finally:
        parallel.close()
        sync.close()
    with pytest.raises(RuntimeError, match="closed"):
        parallel.step(np.zeros((3, 1)))


def test_same_step_autoreset_and_logs(short, tmp_path):
    parallel = ParallelVectorEnv(short, 2, autoreset_mode="SameStep", logs_dir=tmp_path)
    sync = SyncVectorEnv([lambda: RoseflyEnv(short)] * 2, autoreset_mode=AutoresetMode.SAME_STEP)
    try:
        assert _compare(parallel, sync, 45) == 2  # final_obs and final_info of the step that ends each episode
    finally:
        parallel.close()
        sync.close()
    for i in range(2):  # each sub-environment logs into its own folder: the worker's episodes too, replayable
        (log,) = sorted((tmp_path / f"env-{i}").glob("*-1.mcap"))
        states = read_flight_log(log).vehicles["c172"].states
        assert len(states["time"]) == 41 and states["time"][-1] == pytest.approx(8.0, abs=1e-9)  # 40 steps of 0.2 s


def test_make_parallel_makes_it_of_an_id_and_make_vec_stays_gymnasiums():
    assert isinstance(gymnasium.make_vec("rosefly/radar_symmetric-v0", num_envs=2), SyncVectorEnv)
    vector = make_parallel("rosefly/radar_symmetric-v0", 2, action="course")
    try:
        assert isinstance(vector, ParallelVectorEnv) and vector.num_envs == 2
        observations, infos = vector.reset(seed=0)
        assert observations.shape == (2, 9) and infos["method"].tolist() == ["closed-form"] * 2
        assert vector.get_attr("action") == ("course", "course")
        vector.set_attr("miss_penalty", [3.0, 4.0])  # one value each, this process's and the worker's
        assert vector.get_attr("miss_penalty") == (3.0, 4.0)
    finally:
        vector.close()
    with pytest.raises(ValueError, match="takes its scenario file as scenario="):
        make_parallel("rosefly/Scenario-v0", 2)
    with pytest.raises(ValueError, match="'CartPole-v1' is not a rosefly environment"):
        make_parallel("CartPole-v1", 2)


class _CountingEnv(gymnasium.Env):
    """A float32 environment that counts its steps (a desynchronised worker shows), made by a factory in each process.

    An action of 7 raises KeyboardInterrupt (what a Ctrl-C raises), 9 a ValueError; ``reset(options={"fail": True})``
    raises a ValueError."""

    observation_space = gymnasium.spaces.Box(0.0, 1e6, (2,), np.float32)
    action_space = gymnasium.spaces.Box(-10.0, 10.0, (1,), np.float32)

    def __init__(self) -> None:
        self.count = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options and options.get("fail"):
            raise ValueError(f"no reset today (pid {os.getpid()})")
        self.count = 0
        return np.array([0.0, os.getpid() % 1000], dtype=np.float32), {"count": 0}

    def step(self, action):
        if action[0] == 7.0:
            raise KeyboardInterrupt
        if action[0] == 9.0:
            raise ValueError("nine")
        self.count += 1
        observation = np.array([self.count, os.getpid() % 1000], dtype=np.float32)
        return observation, 0.5, False, False, {"count": self.count}


def test_an_interrupted_step_leaves_no_worker_behind_and_a_factory_keeps_its_types():
    parallel = ParallelVectorEnv(_CountingEnv, 2, workers=1)
    try:
        observations, _ = parallel.reset(seed=0)
        assert observations.dtype == np.float32  # the observation space's type, as SyncVectorEnv returns it
        parallel.step(np.zeros((2, 1)))
        with pytest.raises(KeyboardInterrupt):  # caught by a training loop, which steps on
            parallel.step(np.array([[7.0], [0.0]]))  # sub-environment 0 (here) interrupted, 1 (the worker) stepped
        observations, rewards, _, _, infos = parallel.step(np.zeros((2, 1)))
        assert observations[:, 0].tolist() == [2.0, 3.0]  # each its own count: the worker's answer was read first
        assert infos["count"].tolist() == [2, 3] and infos["count"].dtype == np.int64 and rewards.tolist() == [0.5, 0.5]
        with pytest.raises(ValueError, match=r"no reset today") as raised:  # both fail: this process's error first,
            parallel.reset(options={"fail": True})
        assert "sub-environment 1 (worker pid" in " ".join(raised.value.__notes__)  # the worker's noted on it
        with pytest.raises(TypeError, match="must be a numpy array"):  # as SyncVectorEnv says it
            parallel.reset(options={"reset_mask": [True, False]})
        assert parallel.reset(seed=1)[0][:, 0].tolist() == [0.0, 0.0]
    finally:
        parallel.close()


class _GhostModuleEnv(_CountingEnv):
    """Defined in a module only this process has (a factory a spawned worker cannot import)."""


def test_a_factory_a_worker_cannot_make_or_pickle_is_said():
    ghost = types.ModuleType("rosefly_ghost_module")
    ghost.Env = type("Env", (_CountingEnv,), {"__module__": "rosefly_ghost_module"})
    sys.modules["rosefly_ghost_module"] = ghost
    try:
        with pytest.raises(RuntimeError, match=r"ended with exit status 1 while making its environments.*module-level"):
            ParallelVectorEnv(ghost.Env, 2, workers=1)
    finally:
        del sys.modules["rosefly_ghost_module"]
    with pytest.raises(ValueError, match="must pickle.*not a lambda"):
        ParallelVectorEnv(lambda: _CountingEnv(), 2, workers=1)
    with pytest.raises(ValueError, match="Box spaces through shared memory; the environments' observation space is Dict"):
        ParallelVectorEnv(_DictEnv, 2, workers=1)


class _DictEnv(_CountingEnv):
    observation_space = gymnasium.spaces.Dict({"count": gymnasium.spaces.Box(0.0, 1.0, (1,))})


def test_leaving_without_close_leaves_no_folder(short, tmp_path):
    # the interpreter's exit ends the workers before multiprocessing ends its daemonic processes: each
    # sub-environment's JSBSim folder (rosefly-gym-*) is removed, the workers' too
    script = tmp_path / "leave.py"
    script.write_text(f"from rosefly.sim.gym import ParallelVectorEnv\n"
                      "if __name__ == '__main__':\n"
                      f"    vector = ParallelVectorEnv({str(short)!r}, 2, workers=1)\n"
                      "    vector.reset(seed=0)\n", encoding="utf-8")
    folder = tmp_path / "tmp"
    folder.mkdir()
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "TMPDIR": str(folder)})
    assert run.returncode == 0, run.stderr
    assert not list(folder.iterdir())  # nor any other temporary file of theirs (rosefly-holds-*)


def test_a_worker_error_and_a_killed_worker_are_said(short):
    parallel = ParallelVectorEnv(short, 2, workers=1)
    try:
        parallel.reset(seed=0)
        (pid,) = parallel.worker_pids
        with pytest.raises(RuntimeError, match=rf"sub-environment 1 \(worker pid {pid}\) raised ValueError: the action "
                                               "must be finite"):
            parallel.step(np.array([[0.0], [np.nan]]))  # sub-environment 1, in the worker, refuses it
        parallel.step(np.zeros((2, 1)))  # the worker serves on after an error
        os.kill(pid, signal.SIGKILL)
        with pytest.raises(RuntimeError, match=rf"\(pid {pid}\) ended with exit status -9"):
            parallel.step(np.zeros((2, 1)))
        for call in (lambda: parallel.step(np.zeros((2, 1))), lambda: parallel.reset(), lambda: parallel.get_attr("optimum")):
            with pytest.raises(RuntimeError, match=rf"\(pid {pid}\) ended with exit status -9"):
                call()  # said again at every call after it
    finally:
        parallel.close()


class _StubbornError(Exception):
    """An exception that pickles but does not unpickle (its __init__ takes two arguments, its args hold one)."""

    def __init__(self, what: str, why: str) -> None:
        super().__init__(f"{what}: {why}")


class _FailingEnv(gymnasium.Env):
    """An environment (made by a factory in each process) whose step raises :class:`_StubbornError`."""

    observation_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(2), {}

    def step(self, action):
        raise _StubbornError("the rotor", "it fell off")


def test_a_factory_an_exception_that_does_not_unpickle_and_sigint():
    parallel = ParallelVectorEnv(_FailingEnv, 2, workers=1)
    try:
        (pid,) = parallel.worker_pids
        os.kill(pid, signal.SIGINT)  # a Ctrl-C reaches the process group: the worker leaves it to this process
        assert parallel.reset(seed=0)[0].shape == (2, 2)
        worker_said = rf"sub-environment 1 \(worker pid {pid}\) raised _StubbornError: the rotor: it fell off"
        with pytest.raises(_StubbornError) as raised:
            parallel.step(np.zeros((2, 1)))  # both fail: this process's sub-environment 0 first, as it is
        assert re.search(worker_said, " ".join(raised.value.__notes__))  # and the worker's, noted on it
        parallel._local.envs[0].step = lambda action: (np.zeros(2), 0.0, False, False, {})
        with pytest.raises(RuntimeError, match=worker_said):  # the worker's alone, which cannot come back whole
            parallel.step(np.zeros((2, 1)))
    finally:
        parallel.close()


def test_an_error_in_this_process_leaves_no_worker_a_step_behind(short):
    # sub-environment 0 (this process's) refuses a NaN while the worker steps sub-environment 1: its answer is read
    # before the error is raised, so the next reset and steps are SyncVectorEnv's again
    parallel = ParallelVectorEnv(short, 2, workers=1)
    sync = SyncVectorEnv([lambda: RoseflyEnv(short)] * 2)
    try:
        parallel.reset(seed=0)
        with pytest.raises(ValueError, match="the action must be finite"):
            parallel.step(np.array([[np.nan], [0.0]]))
        with pytest.raises(ValueError, match=r"actions must be \(2, 1\) \(a row per sub-environment\), got shape \(3,\)"):
            parallel.step(np.zeros(3))
        assert _compare(parallel, sync, 5) == 0
    finally:
        parallel.close()
        sync.close()


@pytest.mark.parametrize("arguments, match", [
    ({"num_envs": 0}, "num_envs must be an int >= 1"),
    ({"num_envs": 2, "workers": 2}, r"workers must be an int in \[0, num_envs - 1 = 1\]"),
    ({"num_envs": 2, "spin": -1.0}, "spin must be a finite number"),
    ({"num_envs": 2, "autoreset_mode": "sometimes"}, "autoreset_mode must be one of"),
])
def test_bad_arguments_are_refused(arguments, match):
    with pytest.raises(ValueError, match=match):
        ParallelVectorEnv(SCENARIOS / "radar_symmetric.toml", **arguments)


def test_a_scenario_the_environment_refuses_is_refused_before_any_worker_starts():
    with pytest.raises(ValueError, match="has 2 vehicles"):
        ParallelVectorEnv(SCENARIOS / "two_vehicles.toml", 2)
