"""n rosefly environments stepped in parallel: this process steps its share, worker processes the rest.

:class:`ParallelVectorEnv` is a Gymnasium vector environment (:class:`gymnasium.vector.VectorEnv`) of
one scenario's :class:`~rosefly.sim.gym.env.RoseflyEnv`, made for what Gymnasium's
:class:`~gymnasium.vector.AsyncVectorEnv` cannot do at a rosefly step's cost. A step of a rosefly
environment is one guidance tick, about 300 us of JSBSim; AsyncVectorEnv's own round trip (actions
pickled down a pipe, every worker woken from its sleep, the infos pickled back and batched key by
key) costs 150-210 us a step on this project's 2-core machine with an environment that does nothing
(``python -m benchmarks gym``), so two of its workers step two rosefly environments at about one
environment's speed. Here:

* the calling process steps the first share of the sub-environments itself, while the workers step
  theirs: n environments on n cores need n - 1 worker processes, and nothing waits for a process to
  be scheduled to step share 0;
* the actions, observations, rewards, ends and the infos of the steps in between (an environment's
  ``optimum``, ``exposure``, ``regret`` and ``status`` None) pass through shared memory; a step's
  message down each worker's pipe is one byte, and so is its answer, unless a sub-environment's
  episode ended or began (its whole info is then pickled, the final ``flight`` among it);
* between steps a worker, and the calling process waiting for it, poll their pipe for up to
  ``spin`` seconds (default 2 ms) before they sleep in it, yielding the core at each poll: a worker
  stays on its core between two steps of a training loop, with its caches warm, instead of being
  woken for each. (That is CPU time: a worker idles busily for at most ``spin`` s at a time, then sleeps.)

``ParallelVectorEnv(scenario, n, workers=0)`` steps every sub-environment in the calling process: a
SyncVectorEnv whose infos of the steps in between are made from the shared scalars, not batched key by key.

The pipe's system calls order the shared memory's writes and reads between the processes (a write
before the byte is sent is seen after it is received, on every architecture), so no lock is needed.

What it returns is what :class:`~gymnasium.vector.SyncVectorEnv` over the same environments returns,
value for value and key for key, in each of Gymnasium's autoreset modes (tests: ``tests/test_gym_vector.py``).
:func:`make_parallel` makes one of a registered id (``make_parallel("rosefly/radar_symmetric-v0", 4)``); it is
not the ids' ``vector_entry_point``, so that ``gymnasium.make_vec(id, n)`` stays Gymnasium's SyncVectorEnv,
with its wrappers and options.
"""

from __future__ import annotations

import math
import multiprocessing
import multiprocessing.util
import os
import pickle
import signal
import threading
import time
import traceback
from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..scenario.model import Scenario
from .env import RoseflyEnv
from .registration import ENTRY_POINT

__all__ = ["ParallelVectorEnv", "make_parallel"]

_STEP, _CLOSE = b"s", b"c"  # a step's and a close's one-byte messages; every other message is pickled
_QUIET = b""  # a worker's answer to a step at which no sub-environment's episode ended or began
_FAST_KEYS = ("optimum", "exposure", "regret", "status")  # the info of a step in between, status None
_SCALARS = 6  # a sub-environment's row of shared memory: reward, terminated, truncated, then _FAST_KEYS' floats


def _shares(num_envs: int, processes: int) -> list[range]:
    """The sub-environments of each process, as even as can be, the calling process's first."""
    bounds = np.linspace(0, num_envs, processes + 1).round().astype(int)
    return [range(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def _wait(conn: Connection, spin: float) -> bytes:
    """The next message of ``conn``: polled for up to ``spin`` s, then waited for asleep.

    Each poll yields the core (``sched_yield``): a process woken from its sleep is often placed on the core
    of the process that woke it, and a poll that did not yield would keep it from running there until the
    scheduler's next tick (4 ms a step, measured, in place of 0.3 ms)."""
    if not conn.poll():
        deadline = time.perf_counter() + spin
        while not conn.poll():
            if time.perf_counter() >= deadline:
                break  # recv_bytes sleeps until it comes
            _yield()
    return conn.recv_bytes()


_yield = getattr(os, "sched_yield", lambda: time.sleep(0))


class _Share:
    """The sub-environments one process steps, over the shared arrays (in either process)."""

    def __init__(self, envs: Sequence[gymnasium.Env], first: int, actions: np.ndarray, observations: np.ndarray,
                 scalars: np.ndarray, autoreset_mode: AutoresetMode) -> None:
        self.envs, self.first, self.mode = list(envs), first, autoreset_mode
        self.actions, self.observations, self.scalars = actions, observations, scalars
        self.autoreset = [False] * len(self.envs)

    def step(self) -> dict[int, list[dict]] | None:
        """Step every sub-environment with its row of the shared actions; the infos that are not a step in
        between's (index -> the dicts SyncVectorEnv batches for it, in order), None when all are."""
        infos: dict[int, list[dict]] | None = None
        observations, rows = [], []
        first, actions, next_step = self.first, self.actions, self.mode == AutoresetMode.NEXT_STEP
        for k, env in enumerate(self.envs):
            if next_step and self.autoreset[k]:
                obs, info = env.reset()
                reward, terminated, truncated = 0.0, False, False
                parts = [info]
            else:
                obs, reward, terminated, truncated, info = env.step(actions[first + k].copy())
                parts = [info]
                if self.mode == AutoresetMode.SAME_STEP and (terminated or truncated):
                    parts = [{"final_obs": obs, "final_info": info}]
                    obs, reset_info = env.reset()
                    parts.append(reset_info)
            if next_step:
                self.autoreset[k] = bool(terminated or truncated)
            observations.append(obs)
            if (len(parts) == 1 and tuple(info) == _FAST_KEYS and info["status"] is None and type(info["optimum"])
                    is float and type(info["exposure"]) is float and type(info["regret"]) is float):
                rows.append((reward, terminated, truncated, info["optimum"], info["exposure"], info["regret"]))
            else:
                rows.append((reward, terminated, truncated, math.nan, math.nan, math.nan))
                if infos is None:
                    infos = {}
                infos[first + k] = parts
        # one write of each array for the share (a row's writes one by one cost more than the step's own Python)
        self.observations[first:first + len(rows)] = observations
        self.scalars[first:first + len(rows)] = rows
        return infos

    def reset(self, seeds: Sequence[int | None], options: dict | None, mask: Sequence[bool]) -> dict[int, dict]:
        """Reset the sub-environments of ``mask`` (one flag and one seed each); their infos by index."""
        infos = {}
        for k, env in enumerate(self.envs):
            if mask[k]:
                i = self.first + k
                self.observations[i], infos[i] = env.reset(seed=seeds[k], options=options)
                self.scalars[i, 1:3] = 0.0
                self.autoreset[k] = False
        return infos

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _make_envs(scenario, indices: range, logs_dir: Path | None, env_kwargs: dict) -> list[gymnasium.Env]:
    """The sub-environments ``indices`` (each logging into its own folder ``env-<i>``, if it logs); ``scenario``
    called with ``env_kwargs`` when it is a callable."""
    if callable(scenario):
        return [scenario(**env_kwargs) for _ in indices]
    return [RoseflyEnv(scenario, logs_dir=None if logs_dir is None else logs_dir / f"env-{i}", **env_kwargs)
            for i in indices]


def _worker(conn: Connection, scenario, indices: range, logs_dir: Path | None, env_kwargs: dict,
            buffers: tuple, layout: tuple, autoreset_mode: str, spin: float) -> None:
    """A worker process: make its share, answer ``ready`` (or the error), then serve until ``close``.

    It ignores SIGINT: a Ctrl-C reaches the whole process group, and the calling process decides (its
    KeyboardInterrupt is raised there; ``close`` then ends the workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    share = None
    try:
        arrays = [np.frombuffer(b, dtype=t, count=int(np.prod(shape))).reshape(shape)
                  for b, (t, shape) in zip(buffers, layout)]
        share = _Share(_make_envs(scenario, indices, logs_dir, env_kwargs), indices.start, *arrays,
                       AutoresetMode(autoreset_mode))
        conn.send_bytes(pickle.dumps(("ready", None)))
        while True:
            message = _wait(conn, spin)
            try:
                if message == _STEP:
                    infos = share.step()
                    conn.send_bytes(_QUIET if infos is None else pickle.dumps(("infos", infos)))
                    continue
                if message == _CLOSE:
                    break
                command, arguments = pickle.loads(message)
                if command == "reset":
                    conn.send_bytes(pickle.dumps(("infos", share.reset(*arguments))))
                elif command == "call":
                    conn.send_bytes(pickle.dumps(("values", _call(share.envs, *arguments))))
                elif command == "setattr":
                    name, values = arguments
                    for env, value in zip(share.envs, values):
                        setattr(env, name, value)
                    conn.send_bytes(pickle.dumps(("values", [])))
            except Exception as error:  # the parent raises it, naming the sub-environments of this worker
                conn.send_bytes(_pickled_error(error))
    except (EOFError, BrokenPipeError):
        pass  # the calling process has gone: nothing to answer
    except Exception as error:  # making the environments failed
        try:
            conn.send_bytes(_pickled_error(error))
        except (BrokenPipeError, OSError):
            pass
    finally:
        if share is not None:
            share.close()
        conn.close()


def _call(envs: Sequence[gymnasium.Env], name: str, args: tuple, kwargs: dict) -> list:
    """Each environment's attribute ``name``, called with the arguments when it is a method."""
    values = []
    for env in envs:
        attribute = getattr(env, name)
        values.append(attribute(*args, **kwargs) if callable(attribute) else attribute)
    return values


def _shutdown(conns: Sequence[Connection], processes: Sequence, share: _Share | None) -> None:
    """End the workers (each closes its environments) and close this process's share: ``close``, and at the
    interpreter's exit before multiprocessing ends its daemonic processes (``multiprocessing.util.Finalize``)."""
    for conn in conns:
        try:
            conn.send_bytes(_CLOSE)
        except (BrokenPipeError, OSError):
            pass
    for process in processes:
        process.join(10.0)
        if process.is_alive():
            process.terminate()
            process.join(1.0)
    for conn in conns:
        conn.close()
    if share is not None:
        share.close()


def _pickled_error(error: Exception) -> bytes:
    """An exception as a worker's answer: the exception pickled on its own (None if it does not pickle), its
    type's name and text, and the traceback (an exception that pickles may still not unpickle)."""
    try:
        blob = pickle.dumps(error)
    except Exception:
        blob = None
    return pickle.dumps(("error", (blob, type(error).__name__, str(error), "".join(traceback.format_exception(error)))))


def _unpickled_error(blob: bytes | None) -> BaseException | None:
    """A worker's exception, or None when it does not come back whole."""
    if blob is None:
        return None
    try:
        return pickle.loads(blob)
    except Exception:
        return None


class ParallelVectorEnv(VectorEnv):
    """``num_envs`` :class:`~rosefly.sim.gym.env.RoseflyEnv` of one scenario, stepped in parallel (see the module).

    Parameters
    ----------
    scenario : str, Path, Scenario or callable
        The scenario every sub-environment flies (each its own episodes); or a callable that makes one
        environment (of Box observation and action spaces), called with ``env_kwargs`` in each process
        (picklable, and importable by a spawned process: a module-level function or class, or a
        ``functools.partial`` of one; not a lambda, nor one defined under ``if __name__ == "__main__"``).
    num_envs : int
        Sub-environments (>= 1).
    workers : int, optional
        Worker processes (0 to ``num_envs - 1``); default one fewer than this machine's cores
        (``os.sched_getaffinity``), at most ``num_envs - 1``: this process steps a share too.
    spin : float
        s that a worker polls its pipe between two steps (and this process a worker's answer)
        before it sleeps (>= 0; default 2 ms).
    autoreset_mode : AutoresetMode or str
        Gymnasium's autoreset mode, or its value (``"NextStep"``, the default as SyncVectorEnv's; ``"SameStep"``,
        ``"Disabled"``).
    context : str, optional
        The :mod:`multiprocessing` start method of the workers (default ``spawn``: a worker imports
        rosefly anew, whatever threads this process runs).
    logs_dir : str or Path, optional
        Each sub-environment ``i`` logs its episodes into ``logs_dir/env-<i>`` (default: no logs; not with a callable).
    **env_kwargs
        The other options of :class:`~rosefly.sim.gym.env.RoseflyEnv` (``action``, ``miss_penalty``).

    Raises
    ------
    ValueError
        Bad arguments, spaces that are not Box, a factory that does not pickle, or a scenario the environment
        refuses (this process makes its own share first: the environment's own ValueError).
    RuntimeError
        A worker that failed or died (named by its sub-environments, process id and exit status); after a
        worker has died, every call says so again.

    Notes
    -----
    A call interrupted in this process (a KeyboardInterrupt caught by a training loop) leaves the workers'
    answers unread; the next call reads them first, so that no worker is left a step behind. The
    sub-environments stepped before the interruption have made that step.
    """

    def __init__(self, scenario: str | Path | Scenario, num_envs: int = 2, *, workers: int | None = None,
                 spin: float = 0.002, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 context: str | None = None, logs_dir: str | Path | None = None, **env_kwargs: Any) -> None:
        self.closed = True  # until there is something to close
        self._conns: list[Connection] = []
        self._processes: list[multiprocessing.process.BaseProcess] = []
        self._pending: list[bool] = []  # each worker's answer to the last message, still to be read
        self._dead: str | None = None  # a dead worker's error, said again at every call
        self._ready = False  # every worker has made its environments
        self._finalizer = None
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        workers = min(num_envs, max(1, cores)) - 1 if workers is None else workers
        if isinstance(workers, bool) or not isinstance(workers, int) or not 0 <= workers < num_envs:
            raise ValueError(f"workers must be an int in [0, num_envs - 1 = {num_envs - 1}], got {workers!r}")
        if not (isinstance(spin, (int, float)) and math.isfinite(spin) and spin >= 0.0):
            raise ValueError(f"spin must be a finite number of seconds >= 0, got {spin!r}")
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                             f"got {autoreset_mode!r}") from None
        self.metadata = {"autoreset_mode": self.autoreset_mode}
        self.num_envs, self.spin = num_envs, float(spin)
        if callable(scenario) and logs_dir is not None:
            raise ValueError("logs_dir is an option of a scenario's environments; a callable makes its own environments")
        shares = _shares(num_envs, workers + 1)
        self._shares = shares
        logs = None if logs_dir is None else Path(logs_dir)
        local = _make_envs(scenario, shares[0], logs, env_kwargs)
        share = None
        try:
            first = local[0]
            for what, space in (("observation", first.observation_space), ("action", first.action_space)):
                if not isinstance(space, gymnasium.spaces.Box):
                    raise ValueError(f"a ParallelVectorEnv passes Box spaces through shared memory; the environments' "
                                     f"{what} space is {space}")
            self.single_observation_space, self.single_action_space = first.observation_space, first.action_space
            self.observation_space = batch_space(self.single_observation_space, num_envs)
            self.action_space = batch_space(self.single_action_space, num_envs)
            # actions in float64 (any float a caller gives reaches the environment as it was given, as
            # SyncVectorEnv's rows do) or the space's own integer type; observations in the space's type
            action_type = np.float64 if np.issubdtype(first.action_space.dtype, np.floating) else first.action_space.dtype
            layout = ((action_type, (num_envs, *first.action_space.shape)),
                      (first.observation_space.dtype, (num_envs, *first.observation_space.shape)),
                      (np.float64, (num_envs, _SCALARS)))
            ctx = multiprocessing.get_context(context or "spawn")
            buffers = tuple(ctx.RawArray("b", max(1, np.dtype(t).itemsize * int(np.prod(shape)))) for t, shape in layout)
            self._layout = layout
            arrays = [np.frombuffer(b, dtype=t, count=int(np.prod(shape))).reshape(shape)
                      for b, (t, shape) in zip(buffers, layout)]
            self._actions, self._observations, self._scalars = arrays
            share = self._local = _Share(local, 0, *arrays, self.autoreset_mode)
            self._every, self._nobody = np.ones(num_envs, dtype=bool), np.full(num_envs, None, dtype=object)
            self._finalizer = multiprocessing.util.Finalize(self, _shutdown, args=(self._conns, self._processes, share),
                                                            exitpriority=10)
            self.closed = False
            self._start_workers(ctx, scenario, logs, env_kwargs, buffers)
        except BaseException:
            if share is None:
                for env in local:
                    env.close()
            self.close()
            raise

    def _start_workers(self, ctx, scenario, logs: Path | None, env_kwargs: dict, buffers: tuple) -> None:
        """Start a worker per share but the first, SIGINT ignored (a Ctrl-C while they import is this process's to
        take, and a spawned interpreter keeps an ignored SIGINT ignored); wait until each is ready."""
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            for indices in self._shares[1:]:
                parent, child = ctx.Pipe()
                process = ctx.Process(target=_worker, name=f"rosefly-vector-{indices.start}", daemon=True,
                                      args=(child, scenario, indices, logs, env_kwargs, buffers, self._layout,
                                            self.autoreset_mode.value, self.spin))
                try:
                    process.start()
                except (pickle.PicklingError, AttributeError, TypeError) as error:
                    child.close()
                    parent.close()
                    raise ValueError(f"what the worker processes are given must pickle (the environments' maker or "
                                     f"scenario {scenario!r}: a module-level function or class, or a functools.partial "
                                     f"of one, not a lambda): {error}") from None
                child.close()
                self._conns.append(parent)
                self._processes.append(process)
                self._pending.append(True)  # its "ready"
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        self._gather(lambda: None)  # every worker "ready", or a worker's error raised here
        self._ready = True

    def _answer(self, w: int) -> tuple[str, Any] | None:
        """Worker ``w``'s answer (None: a quiet step); its error raised here, its death said (and remembered)."""
        try:
            message = _wait(self._conns[w], self.spin)
        except (EOFError, ConnectionResetError, OSError):
            self._pending[w] = False
            raise self._died(w) from None
        self._pending[w] = False
        if message == _QUIET:
            return None
        kind, value = pickle.loads(message)
        if kind == "error":
            blob, name, text, trace = value
            raise RuntimeError(f"{self._named(w)} (worker pid {self._processes[w].pid}) raised {name}: {text}\n"
                               f"{trace}") from _unpickled_error(blob)
        return kind, value

    def _died(self, w: int) -> RuntimeError:
        """The error of worker ``w`` found dead, remembered: every later call raises it again."""
        process = self._processes[w]
        process.join(1.0)
        said = f"the worker of {self._named(w)} (pid {process.pid}) ended with exit status {process.exitcode}"
        if not self._ready:
            said += (" while making its environments (its error, if any, is on standard error above): a spawned "
                     "worker imports the environments' maker by name and runs the calling script's module again, so "
                     "the maker must be a module-level function or class (not one made in a notebook or under "
                     "`if __name__ == '__main__':`) and the script's own work must be under that guard")
        else:
            said += ": its environments are lost; close this vector environment and make a new one"
        self._dead = self._dead or said
        return RuntimeError(self._dead)

    def _named(self, w: int) -> str:
        """Worker ``w``'s sub-environments, in words."""
        indices = self._shares[w + 1]
        if len(indices) == 1:
            return f"sub-environment {indices.start}"
        return f"sub-environments {indices.start}-{indices.stop - 1}"

    def _send(self, messages: Sequence[bytes]) -> None:
        """Message ``messages[w]`` to each worker ``w``, the answers of an interrupted call read (and dropped) first."""
        for w, waiting in enumerate(self._pending):
            if waiting:
                try:
                    self._answer(w)
                except RuntimeError:
                    if self._dead is not None:
                        raise RuntimeError(self._dead) from None  # the interrupted call's error was an answer, read
        for w, (conn, message) in enumerate(zip(self._conns, messages)):
            try:
                conn.send_bytes(message)
            except (BrokenPipeError, ConnectionResetError, OSError):
                raise self._died(w) from None
            self._pending[w] = True

    def _gather(self, local):
        """``local()`` (this process's share of a call) while the workers make theirs; every worker's answer read
        whatever happens, then this process's error raised first (a worker's noted on it), else a worker's."""
        failure, mine = None, None
        try:
            mine = local()
        except BaseException as error:  # an interruption too: the answers are read before it goes on
            failure = error
        answers, theirs = [], None
        for w in range(len(self._conns)):
            try:
                answers.append(self._answer(w) if self._pending[w] else None)
            except RuntimeError as error:
                theirs = theirs or error
                answers.append(None)
        if failure is not None:
            if theirs is not None:
                failure.add_note(str(theirs).split("\n", 1)[0])
            raise failure
        if theirs is not None:
            raise theirs
        return mine, answers

    def _check_open(self) -> None:
        if self.closed:
            raise RuntimeError("this ParallelVectorEnv is closed: make a new one")
        if self._dead is not None:
            raise RuntimeError(self._dead)

    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the sub-environments (as SyncVectorEnv: ``seed`` an int gives ``seed + i`` to sub-environment ``i``,
        a list one each; ``options`` to every one, its ``reset_mask`` choosing which)."""
        self._check_open()
        n = self.num_envs
        seeds = [None] * n if seed is None else [seed + i for i in range(n)] if isinstance(seed, int) else list(seed)
        if len(seeds) != n:
            raise ValueError(f"If seeds are passed as a list the length must match num_envs={n} but got length={len(seeds)}.")
        mask = np.ones(n, dtype=bool)
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = _reset_mask(options.pop("reset_mask"), n)
        self._send([pickle.dumps(("reset", ([seeds[i] for i in part], options, list(mask[part.start:part.stop]))))
                    for part in self._shares[1:]])
        count = len(self._local.envs)
        mine, answers = self._gather(lambda: self._local.reset(seeds[:count], options, list(mask[:count])))
        for answer in answers:
            mine.update(answer[1])
        infos: dict[str, Any] = {}
        for i in sorted(mine):
            infos = self._add_info(infos, mine[i], i)
        return self._observations.copy(), infos

    def step(self, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-environment with its row of ``actions`` (shape ``(num_envs, 1)``), this process's share
        while the workers step theirs."""
        self._check_open()
        batch = np.asarray(actions)
        if batch.size != self._actions.size:
            raise ValueError(f"actions must be {self._actions.shape} (a row per sub-environment), got shape {batch.shape}")
        self._send([])  # an interrupted call's answers read before the actions are written
        self._actions[:] = batch.reshape(self._actions.shape)
        self._send([_STEP] * len(self._conns))
        slow, answers = self._gather(self._local.step)
        for answer in answers:
            if answer is not None:
                slow = {**(slow or {}), **answer[1]}
        columns = self._scalars.T.copy()
        rewards, terminations, truncations = columns[0], columns[1] > 0.5, columns[2] > 0.5
        if slow is None:  # every sub-environment in the middle of its episode: its four scalars, as _add_info batches them
            every = self._every
            infos = {"optimum": columns[3], "_optimum": every.copy(), "exposure": columns[4], "_exposure": every.copy(),
                     "regret": columns[5], "_regret": every.copy(), "status": self._nobody.copy(),
                     "_status": every.copy()}
        else:
            infos = {}
            for i in range(self.num_envs):
                parts = slow.get(i) or [dict(zip(_FAST_KEYS, (float(columns[3, i]), float(columns[4, i]),
                                                               float(columns[5, i]), None)))]
                for part in parts:
                    infos = self._add_info(infos, part, i)
        return self._observations.copy(), rewards, terminations, truncations, infos

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Each sub-environment's attribute ``name``, called with the arguments when it is a method."""
        self._check_open()
        self._send([pickle.dumps(("call", (name, args, kwargs)))] * len(self._conns))
        mine, answers = self._gather(lambda: _call(self._local.envs, name, args, kwargs))
        for answer in answers:
            mine += answer[1]
        return tuple(mine)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Each sub-environment's attribute ``name`` (e.g. ``optimum``)."""
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set attribute ``name`` of every sub-environment: to ``values[i]`` for sub-environment ``i`` given a list or
        tuple of ``num_envs`` values, else to ``values`` itself (as SyncVectorEnv)."""
        self._check_open()
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"values must be a list or tuple of num_envs = {self.num_envs} values, got {len(values)}")
        self._send([pickle.dumps(("setattr", (name, list(values[part.start:part.stop])))) for part in self._shares[1:]])

        def mine() -> None:
            for env, value in zip(self._local.envs, values):
                setattr(env, name, value)
        self._gather(mine)

    def close_extras(self, **kwargs: Any) -> None:
        """End the workers (each closes its sub-environments) and close this process's."""
        if self._finalizer is not None:
            self._finalizer()  # _shutdown, once

    @property
    def worker_pids(self) -> tuple[int, ...]:
        """The worker processes' ids."""
        return tuple(p.pid for p in self._processes)

    def __del__(self) -> None:
        if not getattr(self, "closed", True):
            self.close()


def _reset_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]`` checked as SyncVectorEnv checks it (a TypeError for its type, a ValueError for its values)."""
    if not isinstance(mask, np.ndarray):
        raise TypeError(f"`options['reset_mask']` must be a numpy array, got {type(mask)}")
    if mask.shape != (n,):
        raise ValueError(f"`options['reset_mask']` must have shape `({n},)`, got {mask.shape}")
    if mask.dtype != np.bool_:
        raise TypeError(f"`options['reset_mask']` must have `dtype=np.bool_`, got {mask.dtype}")
    if not np.any(mask):
        raise ValueError(f"`options['reset_mask']` must contain a boolean array with at least one True value, got "
                         f"reset_mask={mask}")
    return mask


def make_parallel(env_id: str, num_envs: int = 2, **kwargs: Any) -> ParallelVectorEnv:
    """A :class:`ParallelVectorEnv` of a registered rosefly id: the id's registered options (its scenario file)
    updated by ``kwargs`` (``workers``, ``spin``, the environment's options; ``scenario=`` for ``rosefly/Scenario-v0``).

    Raises
    ------
    gymnasium.error.Error
        An id that is not registered.
    ValueError
        An id that is not a rosefly environment, or ``rosefly/Scenario-v0`` without ``scenario``.
    """
    spec = gymnasium.spec(env_id)
    if spec.entry_point != ENTRY_POINT:
        raise ValueError(f"{env_id!r} is not a rosefly environment (its entry point is {spec.entry_point!r}); allowed: "
                         "the ids rosefly.sim.gym registers, rosefly/<scenario>-v0 and rosefly/Scenario-v0")
    arguments = {**spec.kwargs, **kwargs}
    if "scenario" not in arguments:
        raise ValueError(f"{env_id!r} takes its scenario file as scenario=... (make_parallel({env_id!r}, "
                         f"{num_envs}, scenario='my.toml'))")
    return ParallelVectorEnv(num_envs=num_envs, **arguments)
