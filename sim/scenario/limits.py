"""The limits of the scenario file format's values, in one place: the core tables
(:mod:`rosefly.sim.scenario.file_format`) and the missions' tables (:mod:`rosefly.sim.missions`) share
them. A leaf module: the missions' tables import it without the file format, which imports them.
"""

__all__ = ["MAX_COORDINATE", "ALTITUDE_RANGE", "THREAT_UP_RANGE", "MAX_SPEED", "MAX_WIND", "MAX_BANK_DEG",
           "MAX_LENGTH", "NAME_PATTERN", "NAME_RULE", "COORDINATE", "DIRECTION", "PLAN_LENGTH"]

# Limits on values (FORMAT.md documents them; tests keep it in step).
MAX_COORDINATE = 1.0e6  # m: a sanity bound of the file format; the real limit is checks.check_extent's
ALTITUDE_RANGE = (100.0, 20_000.0)  # m above sea level
THREAT_UP_RANGE = (-500.0, 20_000.0)  # m above sea level
MAX_SPEED = 1000.0  # m/s true airspeed
MAX_WIND = 100.0  # m/s
MAX_BANK_DEG = 60.0
MAX_LENGTH = 1.0e7  # m: bound of the planner's length options
# The whole value: `$` also matches before a final newline (in Python and in editors' regexes), hence (?!\n).
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$(?!\n)"
NAME_RULE = "1 to 64 letters, digits, '_' or '-', starting with a letter or digit"

COORDINATE = {"ge": -MAX_COORDINATE, "le": MAX_COORDINATE}
DIRECTION = {"ge": 0.0, "le": 360.0}
PLAN_LENGTH = {"gt": 0.0, "le": MAX_LENGTH}
