"""The holds inside JSBSim (aircraft/holds.xml), run by run, against the loops' equations in Python.

The aircraft is flown frame by frame through a roll-in, a climb command and a speed change. At
every frame where the holds' channel ran, each of its outputs is recomputed here from what it
read in that frame: the intermediate properties it wrote, the attitude, rates and altitude of
the frame (JSBSim propagates them before its flight-control system runs) and the true airspeed
and heading rate of the frame before (computed after it). The flights themselves are checked in
tests/test_aircraft.py (turn rate, bank, turn radius, altitude and airspeed held, on every model).
"""

from __future__ import annotations

import math

import pytest

from rosefly.aircraft import SUPPORTED_MODELS, Aircraft
from rosefly.aircraft.holds import SYSTEM_FILE, aircraft_path, engine_count

G = 9.80665
FT = 0.3048
ORIGIN = (45.0, -100.0)
STARTS = {"c172x": (1500.0, 52.0), "OV10": (2000.0, 90.0), "J3Cub": (1000.0, 33.0), "787-8": (5000.0, 150.0)}


def _clip(x: float, low: float, high: float) -> float:
    return min(max(x, low), high)


def _expected(fdm, before: dict[str, float], prev: dict[str, float], tol_dt: float) -> dict[str, float]:
    """What each output of one run should be, from what the run read.

    ``before`` holds the properties as the previous frame left them (the states the run starts
    from, the airspeed and heading rate it reads), ``prev`` is the same for the states only.
    """
    h = lambda name: fdm[f"rosefly/holds/{name}"]  # noqa: E731 - the run's own outputs
    gain = lambda name: fdm[f"rosefly/holds/gains/{name}"]  # noqa: E731
    dt = fdm["rosefly/holds/dt-sec"]
    phi, theta, p, q, r = (fdm[n] for n in ("attitude/phi-rad", "attitude/theta-rad", "velocities/p-rad_sec",
                                             "velocities/q-rad_sec", "velocities/r-rad_sec"))
    altitude, v_down = fdm["position/h-sl-ft"] * FT, fdm["velocities/v-down-fps"] * FT
    v = before["velocities/vtrue-fps"] * FT
    floor_v = max(v, 1.0)
    out = {}
    cmd = fdm["rosefly/holds/turn-rate-cmd-rad_sec"]
    out["lateral-demand"] = floor_v * (cmd + gain("turn_rate_ki") * prev["turn-integral"])
    tan_max = math.tan(max_bank := math.atan(fdm["rosefly/holds/tan-max-bank"]))
    out["target-bank-rad"] = math.atan(_clip(out["lateral-demand"] / G, -tan_max, tan_max))
    error = cmd - before["velocities/psidot-rad_sec"]
    out["turn-rate-error"] = error
    saturated = abs(out["lateral-demand"]) >= G * tan_max
    integrate = abs(error) < math.radians(0.5) and (not saturated or (error > 0) != (out["lateral-demand"] > 0))
    out["turn-integral"] = _clip(prev["turn-integral"] + (error * dt if integrate else 0.0), -math.radians(10),
                                 math.radians(10))
    step = gain("max_roll_rate") * dt
    out["bank-ref-rad"] = prev["bank-ref-rad"] + _clip((out["target-bank-rad"] - prev["bank-ref-rad"])
                                                       * min(1.0, dt / gain("bank_time_constant")), -step, step)
    bank_error = out["bank-ref-rad"] - phi
    out["bank-error-rad"] = bank_error
    out["bank-integral"] = _clip(prev["bank-integral"] + (bank_error * dt if abs(bank_error) < math.radians(3) else 0.0),
                                 -0.2, 0.2)
    aileron = (fdm["rosefly/holds/trim/aileron"] + gain("bank_kp") * bank_error + gain("bank_ki") * out["bank-integral"]
               - gain("roll_rate_kd") * p)
    predicted = phi + 0.3 * p
    excess = abs(predicted) - (max_bank - math.radians(1.0))
    if excess > 0.0:
        aileron -= math.copysign(4.0 * gain("bank_kp") * excess, predicted)
    out["aileron-cmd"] = _clip(aileron, -1.0, 1.0)
    turn = G * math.tan(phi) / floor_v * math.cos(theta)
    out["rudder-cmd"] = _clip(fdm["rosefly/holds/trim/rudder"] + gain("yaw_damper") * (r - turn * math.cos(phi)), -1, 1)
    climb_cmd = _clip(gain("altitude_kp") * (fdm["rosefly/holds/altitude-cmd-m"] - altitude), -gain("max_climb_rate"),
                      gain("max_climb_rate"))
    climb_error = climb_cmd + v_down
    out["climb-error-mps"] = climb_error
    bound = gain("max_pitch_offset") / gain("climb_ki") if gain("climb_ki") > 0 else math.inf
    out["climb-integral"] = _clip(prev["climb-integral"] + climb_error * dt, -bound, bound)
    offset = _clip(gain("climb_kp") * climb_error + gain("climb_ki") * out["climb-integral"], -gain("max_pitch_offset"),
                   gain("max_pitch_offset"))
    out["elevator-cmd"] = _clip(fdm["rosefly/holds/trim/elevator"]
                                - gain("pitch_kp") * (fdm["rosefly/holds/trim/pitch-rad"] + offset - theta)
                                + gain("pitch_rate_kd") * (q - turn * math.sin(phi)), -1.0, 1.0)
    speed_error = fdm["rosefly/holds/airspeed-cmd-mps"] - v
    throttle = fdm["rosefly/holds/trim/throttle"] + gain("speed_kp") * speed_error + gain("speed_ki") * prev["speed-integral"]
    out["throttle-demand"] = throttle
    if 0.0 < throttle < 1.0 or (throttle >= 1.0) != (speed_error > 0.0):
        out["speed-integral"] = prev["speed-integral"] + speed_error * dt
    else:
        out["speed-integral"] = prev["speed-integral"]
    out["throttle-cmd"] = _clip(throttle, 0.0, 1.0)
    return out


_STATES = ("turn-integral", "bank-ref-rad", "bank-integral", "climb-integral", "speed-integral")


@pytest.mark.parametrize("model", list(SUPPORTED_MODELS))
def test_each_run_of_the_holds_computes_the_loops_equations(tmp_path, model):
    altitude, airspeed = STARTS[model]
    with Aircraft(model, *ORIGIN, tmp_path) as plane:
        plane.initialise(0.0, 0.0, altitude, airspeed, 0.3)
        fdm = plane._executive()
        runs, frames = 0, 0
        limit = plane.limits.max_turn_rate
        # a roll-in beyond the bank limit (the protection and the saturated integral), a climb, a speed change
        for turn_rate, climb, faster, seconds in ((2.0 * limit, 0.0, 0.0, 6.0), (-0.5 * limit, 30.0, 3.0, 6.0)):
            plane.step(turn_rate, altitude + climb, airspeed + faster, 1)
            for _ in range(round(seconds / plane.dt)):
                before = {n: fdm[n] for n in ("velocities/vtrue-fps", "velocities/psidot-rad_sec")}
                prev = {n: fdm[f"rosefly/holds/{n}"] for n in _STATES}
                marker = fdm["rosefly/holds/lateral-demand"], fdm["rosefly/holds/climb-error-mps"]
                fdm.run()
                frames += 1
                if (fdm["rosefly/holds/lateral-demand"], fdm["rosefly/holds/climb-error-mps"]) == marker:
                    continue  # the channel did not run in this frame
                runs += 1
                for name, value in _expected(fdm, before, prev, plane.dt).items():
                    # the same equations in double precision: observed below 1e-15 (different order)
                    assert fdm[f"rosefly/holds/{name}"] == pytest.approx(value, rel=1e-9, abs=1e-12), \
                        f"{model} frame {frames}: {name}"
                assert fdm["fcs/aileron-cmd-norm"] == fdm["rosefly/holds/aileron-cmd"]
                assert fdm["fcs/elevator-cmd-norm"] == fdm["rosefly/holds/elevator-cmd"]
                for engine in range(engine_count(model)):
                    assert fdm[f"fcs/throttle-cmd-norm[{engine}]"] == fdm["rosefly/holds/throttle-cmd"]
        # the channel runs every `decimation` frames: no more, no less
        assert runs == frames // plane.decimation


def test_the_holds_are_off_while_trimming_and_the_stock_model_is_untouched(tmp_path):
    """Trim sees the stock model: the same trimmed controls with and without the holds' system."""
    import jsbsim

    from rosefly.aircraft.loading import silence_jsbsim

    silence_jsbsim()
    trimmed = []
    for path in (None, aircraft_path("c172x", 12)):
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_output_path(str(tmp_path))
        if path is not None:
            fdm.set_aircraft_path(str(path))
        assert fdm.load_model("c172x")
        fdm.disable_output()
        for name, value in (("ic/h-sl-ft", 1500.0 / FT), ("ic/vt-fps", 52.0 / FT), ("ic/lat-geod-deg", 45.0),
                            ("ic/long-gc-deg", -100.0), ("ic/terrain-elevation-ft", 0.0)):
            fdm[name] = value
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        fdm["fcs/mixture-cmd-norm"] = 1.0
        fdm["fcs/throttle-cmd-norm"] = 0.6
        fdm.do_trim(1)
        trimmed.append([fdm[n] for n in ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm",
                                         "fcs/throttle-cmd-norm", "attitude/theta-rad")])
        if path is not None:
            assert fdm["rosefly/holds/on"] == 0.0 and fdm["rosefly/holds/lateral-demand"] == 0.0  # never ran
    assert trimmed[0] == trimmed[1]
    assert SYSTEM_FILE.is_file() and (aircraft_path("c172x", 12) / "c172x" / "rosefly_holds.xml").is_file()
