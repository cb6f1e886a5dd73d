"""rosefly.sim.gym: the Gymnasium environment over the flight loop, scored against the optimum.

Real JSBSim flights of the shipped radar_symmetric scenario (a closed-form flight is ~255 s simulated,
about a second of CPU), or of a copy cut short by its timeout; and of the gated ones, popup_transit and
terrain_jacksboro_aware (a pop-up radar, a radar the hills hide: the reward follows the visibility gate).
"""

from __future__ import annotations

import importlib
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="rosefly.sim.gym needs the gym extra (pip install 'rosefly[gym]')")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from rosefly.sim.gym import LawPolicy, RoseflyEnv, register_environments, shipped_scenarios, straight_policy  # noqa: E402
from rosefly.sim.logs.reader import read_flight_log  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _short(tmp_path: Path, timeout: float = 20.0) -> Path:
    """radar_symmetric with a timeout of ``timeout`` s: an episode of timeout * 5 steps, truncated."""
    text = (SCENARIOS / "radar_symmetric.toml").read_text(encoding="utf-8")
    text = text.replace("timeout = 400.0", f"timeout = {timeout}")
    text = text.replace("# check_feasibility = false", "check_feasibility = false")  # a timeout shorter than the plan
    assert f"timeout = {timeout}" in text and "\ncheck_feasibility = false" in text
    path = tmp_path / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _episode(env, policy, seed=None, options=None):
    """(observations, rewards, last info, terminated, truncated) of one episode."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards = [obs], []
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards), info, terminated, truncated


@pytest.fixture(scope="module")
def law_episode():
    """radar_symmetric flown by the feedback heading law as a policy (the observation is all it sees)."""
    env = gymnasium.make("rosefly/radar_symmetric-v0")
    env.reset()
    policy = LawPolicy(env.unwrapped)
    episode = _episode(env, policy)
    env.close()
    return env.unwrapped, episode


def test_registered_ids_are_the_single_vehicle_scenarios():
    ids = register_environments()
    assert "rosefly/radar_symmetric-v0" in ids and "rosefly/two_radars_around-v0" in ids
    assert "rosefly/two_vehicles-v0" not in ids and not any("rendezvous" in i for i in ids)
    assert set(ids) == {f"rosefly/{name}-v0" for name in shipped_scenarios()}
    assert "rosefly/Scenario-v0" in gymnasium.envs.registration.registry


def test_check_env_passes_on_a_registered_id():
    env = gymnasium.make("rosefly/radar_symmetric-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded positions, exposure and time: warnings, not failures
        check_env(env.unwrapped)
    env.close()


# the cheap ones in make test (planned in well under a second each); every id under make accept
_CHEAP_IDS = ("rosefly/passive_90-v0", "rosefly/two_radars_unequal-v0", "rosefly/radar_crosswind-v0")


@pytest.mark.parametrize("env_id", _CHEAP_IDS)
def test_check_env_passes_on_other_registered_ids(env_id):
    _check_env_of(env_id, "course_rate")


@pytest.mark.accept  # every registered id with both actions: about 100 s of CPU (radar_field_direct plans for 24 s; the aware terrain plan 2 s a make)
@pytest.mark.parametrize("env_id", register_environments())
@pytest.mark.parametrize("action", ["course_rate", "course"])
def test_check_env_passes_on_every_registered_id(env_id, action):
    _check_env_of(env_id, action)


def _check_env_of(env_id: str, action: str) -> None:
    env = gymnasium.make(env_id, action=action)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded positions, exposure and time: warnings, not failures
        check_env(env.unwrapped)
    env.close()


def test_spaces_and_first_observation():
    env = RoseflyEnv(SCENARIOS / "radar_symmetric.toml")
    obs, info = env.reset(seed=3)
    assert env.action_space.shape == (1,) and env.action_space.low[0] == -1.0 and env.action_space.high[0] == 1.0
    assert obs.shape == (9,) and env.observation_space.contains(obs)
    np.testing.assert_allclose(obs[:2], (7071.068 - 10000.0, 7071.068), atol=1.0)  # goal minus aircraft, m
    np.testing.assert_allclose(obs[2:4], (-10000.0, 0.0), atol=1.0)  # the radar minus aircraft, m
    assert obs[4] == pytest.approx(math.radians(67.5), abs=0.01)  # the plan's departure course, rad
    assert obs[5] == pytest.approx(52.0, abs=0.5) and obs[6] == pytest.approx(52.0, abs=0.5)  # m/s
    assert obs[7] == 0.0 and obs[8] == 0.0
    assert info["method"] == "closed-form" and info["optimum"] == pytest.approx(6.1592e-13, rel=1e-4, abs=0.0)
    assert info["status"] is None
    assert set(info) == {"optimum", "exposure", "regret", "status", "method", "time", "run"}
    _, _, _, _, step_info = env.step(np.zeros(1, np.float32))  # a step in between: four keys
    assert set(step_info) == {"optimum", "exposure", "regret", "status"} and step_info["status"] is None
    # the turn limit: g tan(30 deg) / 52 m/s
    assert env.max_turn_rate == pytest.approx(9.80665 * math.tan(math.radians(30.0)) / 52.0, rel=1e-3)
    env.close()


def test_seeded_episodes_are_bit_identical(tmp_path):
    """Two episodes with the same seed and actions (of one environment and of a second one) observe the same bits."""
    scenario = _short(tmp_path)
    actions = np.sin(np.arange(200) / 7.0).astype(np.float32)

    def policy_of():
        steps = iter(actions)
        return lambda obs: np.array([next(steps)], dtype=np.float32)

    env, other = RoseflyEnv(scenario), RoseflyEnv(scenario)
    first = _episode(env, policy_of(), seed=7)
    second = _episode(env, policy_of(), seed=7)
    third = _episode(other, policy_of(), seed=7)
    for a, b in ((first, second), (first, third)):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert first[4] and not first[3] and first[2]["status"] == "timeout"  # the timeout truncates
    assert len(first[1]) == 100 and first[0][-1, -1] == pytest.approx(20.0, abs=1e-9)
    assert first[1][-1] < -9.0  # the timeout's penalty
    env.close()
    other.close()


def test_summed_exposure_is_the_flight_meters(law_episode):
    env, (observations, rewards, info, terminated, truncated) = law_episode
    assert terminated and not truncated and info["status"] == "arrived"
    realised = info["flight"].vehicles[0].realised_planar  # the exposure meter's, over the logged samples
    summed = (1.0 - rewards.sum()) * env.optimum  # every step's -exposure/J*, and +1 on arrival
    assert summed == pytest.approx(realised, rel=1e-12, abs=0.0)
    assert info["exposure"] == pytest.approx(realised, rel=1e-12, abs=0.0)
    assert observations[-1, 7] == pytest.approx(realised / env.optimum, rel=1e-12)


def test_the_feedback_heading_law_as_a_policy_scores_its_regret(law_episode):
    """radar_symmetric (closed form): within 0.2 % of the optimum (observed 0.149 %, as fly flies it)."""
    env, (_, rewards, info, _, _) = law_episode
    regret = info["flight"].vehicles[0].realised_planar / env.optimum - 1.0
    assert 0.0 < regret < 0.002
    assert info["regret"] == pytest.approx(regret, rel=1e-9)
    assert rewards.sum() == pytest.approx(-regret, rel=1e-9)  # an arrival's return is -regret
    assert info["time"] == pytest.approx(254.8, abs=2.0)


def test_a_logged_episode_is_a_flight_log(tmp_path):
    env = RoseflyEnv(_short(tmp_path, timeout=10.0), logs_dir=tmp_path / "logs")
    observations, _, info, _, _ = _episode(env, straight_policy)
    log = read_flight_log(info["flight"].log_path)
    states = log.vehicles["c172"].states
    assert len(states["time"]) == len(observations)  # one logged sample per observation
    np.testing.assert_array_equal(states["time"], observations[:, -1])
    assert states["exposure_planar"][-1] == pytest.approx(info["exposure"], rel=1e-12, abs=0.0)
    assert np.all(states["course_rate_command"] == 0.0)  # the straight policy's command
    env.close()


def test_the_course_action(tmp_path):
    """action="course": the action is the course to fly / pi, which the loop turns into a turn rate
    as it turns a law's course command (0.4 /s on the course error, limited to the turn limit)."""
    env = RoseflyEnv(_short(tmp_path, timeout=30.0), logs_dir=tmp_path / "logs", action="course")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded observation: warnings, not failures
        check_env(env)
    east = np.array([0.5], dtype=np.float32)  # fly east (the start flies 67.5 deg)
    observations, _, info, _, _ = _episode(env, lambda obs: east)
    assert observations[-1, 4] == pytest.approx(math.pi / 2, abs=0.01)  # turned to east and holds it
    states = read_flight_log(info["flight"].log_path).vehicles["c172"].states
    np.testing.assert_array_equal(states["course_command"], math.pi / 2)
    error = np.angle(np.exp(1j * (math.pi / 2 - states["course"])))  # wrapped, independently of guidance.wrap_angle
    wanted = np.clip(0.4 * error, -env.max_turn_rate, env.max_turn_rate)
    np.testing.assert_allclose(states["course_rate_command"], wanted, rtol=1e-12, atol=1e-15)
    assert np.any(np.abs(states["course_rate_command"]) == env.max_turn_rate)  # the first turn is at the limit
    env.close()
    # the feedback heading law's course command as a policy (no curvature feed-forward): observed 0.117 %
    law = RoseflyEnv(SCENARIOS / "radar_symmetric.toml", action="course")
    law.reset()
    _, rewards, info, terminated, _ = _episode(law, LawPolicy(law))
    assert terminated and info["status"] == "arrived" and 0.0 < info["regret"] < 0.002
    law.close()


def test_reset_mid_episode_and_step_after_the_end(tmp_path):
    env = RoseflyEnv(_short(tmp_path, timeout=1.0))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, np.float32))
    env.reset()
    env.step(np.ones(1, np.float32))
    assert env.reset()[1]["time"] == 0.0
    assert env.result.vehicles[0].status == "interrupted"  # the episode left behind
    _episode(env, straight_policy)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, np.float32))
    env.close()


def test_scenarios_it_cannot_fly():
    with pytest.raises(ValueError, match="2 vehicles"):
        RoseflyEnv(SCENARIOS / "two_vehicles.toml")
    with pytest.raises(ValueError, match="miss_penalty"):
        RoseflyEnv(SCENARIOS / "radar_symmetric.toml", miss_penalty=-1.0)
    with pytest.raises(ValueError, match="action must be one of 'course_rate', 'course', got 'bank'"):
        RoseflyEnv(SCENARIOS / "radar_symmetric.toml", action="bank")
    env = RoseflyEnv(SCENARIOS / "radar_symmetric.toml")
    env.reset()
    with pytest.raises(ValueError, match="the action must be finite"):
        env.step(np.array([np.nan], dtype=np.float32))
    env.step([2.0])  # a list, and clipped to the turn limit
    assert env._loop.vehicles[0].turn_rate == env.max_turn_rate
    env.close()


def test_without_gymnasium_the_import_names_the_extra(monkeypatch):
    for name in [m for m in sys.modules if m == "rosefly.sim.gym" or m.startswith("rosefly.sim.gym.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # what an import of an absent package finds
    with pytest.raises(ImportError, match=r"rosefly\[gym\]"):
        importlib.import_module("rosefly.sim.gym")


CAMPAIGNS = Path(__file__).resolve().parent.parent / "campaigns"


def _steps(env, n, seed=None, options=None):
    """The observations of the reset and of ``n`` steps turning at a third of the limit."""
    observations = [env.reset(seed=seed, options=options)[0]]
    for _ in range(n):
        observations.append(env.step(np.full(1, 1.0 / 3.0, np.float32))[0])
    return np.array(observations)


def test_drawn_tasks_are_reproducible_from_the_seed():
    """A task drawn from a campaign file's [dispersions]: the same seed draws the same task and flies it bit
    for bit; another seed draws another; the optimum is planned for the drawn threat position."""
    env = RoseflyEnv(CAMPAIGNS / "radar_threat_position_error.toml")
    first = _steps(env, 20, seed=11, options={"dispersed": True})
    run, optimum = env.run, env.optimum
    second = _steps(env, 20, seed=11, options={"dispersed": True})
    assert env.run == run and np.array_equal(first, second)
    _steps(env, 0, seed=12, options={"dispersed": True})
    assert env.run != run
    from rosefly.guidance import plan as plan_of
    from rosefly.sim.dispersions import realise
    nominal = env.scenario
    (threat,) = realise(nominal, nominal.dispersions, run).threats  # the campaign's run `run`, draw for draw
    observed = _steps(env, 0, options={"run": run})[0]
    assert env.run == run and np.array_equal(observed, first[0])
    spec = nominal.vehicles[0]
    np.testing.assert_allclose(observed[2:4] - observed[:2], (threat.east - spec.goal[0], threat.north - spec.goal[1]),
                               atol=1e-6)  # the threat observed is the drawn one
    assert optimum == pytest.approx(plan_of(spec.start, spec.goal, [threat]).cost, rel=1e-9, abs=0.0)
    assert optimum != pytest.approx(env.tasks[0].plan.cost, rel=1e-3, abs=0.0)  # not the nominal optimum
    assert _steps(env, 0)[0][2] == pytest.approx(nominal.threats[0].east - spec.start[0], abs=1.0)  # nominal again
    assert env.run is None
    env.close()


def test_reset_options_that_are_refused():
    env = RoseflyEnv(SCENARIOS / "radar_symmetric.toml")
    with pytest.raises(ValueError, match="no \\[dispersions\\]"):
        env.reset(options={"dispersed": True})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"runs": 1})
    campaign = RoseflyEnv(CAMPAIGNS / "radar_symmetric_turbulence.toml")
    with pytest.raises(ValueError, match="'run' must be an int"):
        campaign.reset(options={"run": -1})
    env.close()
    campaign.close()


# the scenarios whose reward follows the visibility gate: a pop-up radar (popup_transit), a radar the hills
# hide (terrain_jacksboro_aware: its plan hides behind them; the blind plan, flown by the law, is seen all the way)
def _gated_episode(name: str, logs: Path):
    """A gated scenario flown by the feedback heading law as a policy, logged: (name, env, episode, states)."""
    env = RoseflyEnv(SCENARIOS / f"{name}.toml", logs_dir=logs)
    env.reset()
    episode = _episode(env, LawPolicy(env))
    env.close()
    states = read_flight_log(episode[2]["flight"].log_path).vehicles["c172"].states
    return name, env, episode, states


@pytest.fixture(scope="module")
def popup_episode(tmp_path_factory):
    """popup_transit flown by the law: about 2 s (2490 steps)."""
    return _gated_episode("popup_transit", tmp_path_factory.mktemp("popup"))


@pytest.fixture(scope="module")
def terrain_episode(tmp_path_factory):
    """terrain_jacksboro_aware flown by the law: about 4 s (the aware plan, 2 s; the radar's masking raster
    over the terrain, made once in the process; 3462 steps)."""
    return _gated_episode("terrain_jacksboro_aware", tmp_path_factory.mktemp("terrain"))


def _chords(states, threat) -> np.ndarray:
    """Each logged chord's exact planar exposure to ``threat`` (guidance.segment_exposure: the meter's own
    integral, in NumPy; the reward takes guidance.chord_exposure's scalar one)."""
    from rosefly.guidance import segment_exposure

    points = np.column_stack([states["east"], states["north"]])
    return segment_exposure(points[:-1], points[1:], threat)


@pytest.mark.parametrize("episode", ["popup_episode", "terrain_episode"])
def test_gated_summed_exposure_is_the_flight_meters(episode, request):
    # over terrain or with a pop-up the meters count a threat only while it sees the aircraft: the reward
    # follows the same gate, so the episode's exposure is still the meter's, and step by step it is each
    # threat's chord exposure weighted by the mean of the logged visibility at the chord's ends
    name, env, (observations, rewards, info, terminated, truncated), states = request.getfixturevalue(episode)
    assert terminated and not truncated and info["status"] == "arrived"
    realised = info["flight"].vehicles[0].realised_planar
    summed = (1.0 - rewards.sum()) * env.optimum  # every step's -exposure/J*, and +1 on arrival
    # 1e-12: chord_exposure agrees with segment_exposure to a few ulp, and the sums run in other orders
    assert summed == pytest.approx(realised, rel=1e-12, abs=0.0)
    assert info["exposure"] == pytest.approx(realised, rel=1e-12, abs=0.0)
    assert states["exposure_planar"][-1] == pytest.approx(realised, rel=1e-12, abs=0.0)
    assert len(states["time"]) == len(observations)  # one logged sample per observation
    expected = np.zeros(len(rewards))
    ungated = np.zeros(len(rewards))
    for j, threat in enumerate(env.scenario.threats):
        seen = states[f"visible_{j}"]
        chords = _chords(states, threat)
        expected += 0.5 * (seen[:-1] + seen[1:]) * chords
        ungated += chords
    gained = -rewards * env.optimum
    gained[-1] += env.optimum  # the arrival's +1
    # rtol: the scalar and NumPy integrals agree to a few ulp; atol: the arrival's +1 taken off the last step
    np.testing.assert_allclose(gained, expected, rtol=1e-12, atol=1e-12 * env.optimum)
    # the gate matters: counting every threat everywhere gives more, by far more than the tolerances above
    # (observed: popup_transit 0.24 %, the pop-up before it switches on; terrain_jacksboro_aware 213 %)
    assert ungated.sum() > (1.0 + 1e-3) * realised, ungated.sum() / realised - 1.0
    assert all(env.observation_space.contains(obs) for obs in observations)


def test_a_pop_up_threat_counts_and_is_observed_only_once_it_switches_on(popup_episode):
    _, env, (observations, rewards, info, _, _), states = popup_episode
    known, popup = env.scenario.threats
    assert observations.shape[1] == 7 + 2 * 2 + 1  # the pop-up's flag last
    # the switch-on, found independently: the first tick within appears_within (5 km) of the second radar
    east, north = np.asarray(states["east"]), np.asarray(states["north"])
    on = int(np.argmax(np.hypot(east - popup.east, north - popup.north) <= 5000.0))
    assert 100 < on < len(east) - 100
    np.testing.assert_array_equal(states["visible_1"], np.arange(len(east)) >= on)
    # before it: the pop-up radar gives nothing (though it would: its ungated exposure there is not 0), and
    # its position and flag read 0
    before = -rewards[:on - 1] * env.optimum  # the chords ending before tick `on`
    np.testing.assert_allclose(before, _chords(states, known)[:on - 1], rtol=1e-12, atol=0.0)
    assert _chords(states, popup)[:on - 1].sum() > 1e-3 * before.sum(), _chords(states, popup)[:on - 1].sum() / before.sum()
    assert np.all(observations[:on, 4:6] == 0.0) and np.all(observations[:on, -1] == 0.0)
    # from it: the true relative position, and the flag 1; the chord across the switch-on counts half
    goal = np.asarray(env.scenario.vehicles[0].goal)
    aircraft = goal - observations[on:, :2]
    np.testing.assert_allclose(observations[on:, 4:6], np.array([popup.east, popup.north]) - aircraft, atol=1e-6)
    assert np.all(observations[on:, -1] == 1.0)
    across = 0.5 * _chords(states, popup)[on - 1] + _chords(states, known)[on - 1]
    assert -rewards[on - 1] * env.optimum == pytest.approx(across, rel=1e-12, abs=0.0)
    assert info["time"] == observations[-1, 10]  # the time: index 6 + 2n, before the flag


def test_over_terrain_the_reward_follows_the_line_of_sight(terrain_episode):
    _, env, (observations, rewards, _, _, _), states = terrain_episode
    seen = states["visible_0"]
    assert 0.05 < seen.mean() < 0.95  # the hills hide part of the crossing, not all of it
    hidden = (seen[:-1] == 0.0) & (seen[1:] == 0.0)
    assert hidden.any() and np.all(rewards[:-1][hidden[:-1]] == 0.0)  # nothing while both ends are hidden
    assert observations.shape[1] == 7 + 2  # no pop-up: no flag, the layout of open ground


@pytest.mark.parametrize("env_id", ["rosefly/popup_transit-v0", "rosefly/terrain_jacksboro_blind-v0"])
def test_check_env_passes_on_the_gated_ids(env_id):
    # about 0.6 s each once the terrain's raster is made (the blind plan 0.3 s; the aware one, 2 s, is
    # checked under make accept with every id)
    assert env_id in register_environments()
    _check_env_of(env_id, "course_rate")


def test_every_single_vehicle_scenario_is_registered():
    # over terrain and with a pop-up threat too: the reward follows the flight's visibility gate
    ids = register_environments()
    for name in ("terrain_jacksboro_aware", "terrain_jacksboro_blind", "popup_transit"):
        assert f"rosefly/{name}-v0" in ids and (SCENARIOS / f"{name}.toml") in shipped_scenarios().values()


@pytest.mark.accept  # a drawn task's plan and flight: about 5 s (terrain: the aware plan, then every tick ray-tested)
@pytest.mark.parametrize("campaign", ["terrain_jacksboro", "popup_transit"])
def test_a_drawn_gated_task_scores_the_flight_meters(campaign):
    # a drawn task's true threats: the reward's gate and the meters' are both over the realised world, and a
    # drawn task ray-tests every tick in both (no raster made per draw)
    env = RoseflyEnv(CAMPAIGNS / f"{campaign}.toml")
    env.reset(options={"run": 0})
    _, rewards, info, terminated, _ = _episode(env, LawPolicy(env), options={"run": 0})
    v = info["flight"].vehicles[0]
    assert terminated and info["status"] == "arrived"
    assert info["exposure"] == pytest.approx(v.realised_planar, rel=1e-12, abs=0.0)
    assert (1.0 - rewards.sum()) * env.optimum == pytest.approx(v.realised_planar, rel=1e-12, abs=0.0)
    if campaign == "terrain_jacksboro":
        assert 0.05 < v.extra["visible_fraction_0"] < 0.95  # the hills hide part of it
    env.close()
