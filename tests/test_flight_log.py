"""MCAP flight logs: round trip (read back independently too), reproducibility, failed flights, file naming,
a close that fails (disk full), damaged files."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter
from mcap_protobuf.decoder import DecoderFactory
from scipy.spatial.transform import Rotation
from log_display import displayed_rows

from rosefly import guidance
from rosefly.sim.logs.reader import read_flight_log
from rosefly.sim.logs.schema import STATE_FIELDS, FlightLogError, partial_path
from rosefly.sim.logs.writer import FlightLogWriter, attitude_quaternion

SCENARIO_TEXT = 'name = "two-ship"\n[[vehicles]]\nname = "uav1"\n'
RADAR = guidance.Radar(0.0, 0.0, power=1.5, up=120.0)
PASSIVE = guidance.PassiveSensor(-3000.0, 8000.0, power=2.0)


@pytest.fixture(scope="module")
def plans() -> dict[str, guidance.Plan]:
    return {"uav1": guidance.plan((10000.0, 0.0), (7071.07, 7071.07), [RADAR]),
            "uav2": guidance.plan((9000.0, -1000.0), (-2000.0, 9000.0), [PASSIVE])}


def _states(seed: int, steps: int) -> np.ndarray:
    """Plausible-looking but arbitrary state rows (the log must not care), times 0.1 s apart."""
    rng = np.random.default_rng(seed)
    rows = rng.normal(0.0, 1000.0, size=(steps, len(STATE_FIELDS)))
    rows[:, 0] = 0.1 * np.arange(steps)
    rows[::7, 5] = 0.0  # zeros are not serialised by proto3 but must still read back as 0.0
    rows[-1, 4] = -0.0
    if steps > 5:  # a diverging flight is logged as it was (not in the columns the foxglove messages use)
        rows[3, 6], rows[4, 13], rows[5, 15] = math.nan, math.inf, -math.inf
    return rows


def _write(path: Path, plans: dict[str, guidance.Plan], steps: int = 40, *, fail_at: int | None = None,
           scenario_file: Path | None = Path("scenarios/two-ship.toml")) -> dict[str, np.ndarray]:
    """Write a two-vehicle flight; uav1 as mappings, uav2 as sequences. Returns the rows written."""
    rows = {"uav1": _states(1, steps), "uav2": _states(2, steps)}
    with FlightLogWriter(path, scenario_name="two-ship", scenario_file=scenario_file,
                         scenario_text=SCENARIO_TEXT, metadata={"aircraft": "c172x"}) as log:
        log.log_threats([RADAR, PASSIVE])
        for name, p in plans.items():
            log.log_plan(name, p)
        for i in range(steps):
            if i == fail_at:
                log.set_status("uav1", "flying")
                raise RuntimeError("engine out over the radar")
            log.log_state("uav1", dict(zip(STATE_FIELDS, rows["uav1"][i].tolist())))
            log.log_state("uav2", rows["uav2"][i])
        log.set_status("uav1", "arrived")
        log.set_status("uav2", "timeout")
    return rows


def _file_messages(path: Path) -> tuple[dict[str, list[Any]], dict[str, Any], Any]:
    """Every message of a log decoded with protobuf from the schemas in the file, per topic.

    Independent of the project's reader and of mcap_protobuf's decoder: the raw records of the
    ``mcap`` reader, the FileDescriptorSet each schema carries, a fresh descriptor pool.
    Returns the messages, the message classes by schema name and the summary.
    """
    classes: dict[str, Any] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema in summary.schemas.values():
            assert schema.encoding == "protobuf"
            pool = descriptor_pool.DescriptorPool()
            for file_proto in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                pool.Add(file_proto)
            classes[schema.name] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
        by_topic: dict[str, list[Any]] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert channel.message_encoding == "protobuf"
            by_topic.setdefault(channel.topic, []).append(classes[schema.name].FromString(message.data))
    return by_topic, classes, summary


def _bits(values: Any) -> np.ndarray:
    """The float64 bit patterns: equality here keeps -0.0, NaN and infinities apart."""
    return np.asarray(values, dtype=np.float64).view(np.uint64)


def test_state_fields_are_the_agreed_contract(tmp_path, plans):
    """The names other tools read (Rerun columns, Foxglove panels), as the file's schema has them."""
    path = tmp_path / "flight.mcap"
    _write(path, plans, steps=2)
    _, classes, _ = _file_messages(path)
    fields = classes["rosefly.VehicleState"].DESCRIPTOR.fields
    assert tuple(f.name for f in fields) == STATE_FIELDS == (
        "time", "east", "north", "up", "latitude", "longitude", "course", "course_command",
        "course_rate_command", "heading", "bank", "pitch", "airspeed", "ground_speed", "vertical_speed",
        "exposure_rate", "exposure_planar", "exposure_slant", "arc_length")
    assert [f.number for f in fields] == list(range(1, len(STATE_FIELDS) + 1))
    assert {f.type for f in fields} == {descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE}


def test_every_field_reads_back_with_the_mcap_library(tmp_path, plans):
    """All that was written, bit for bit, decoded without the project's reader."""
    path = tmp_path / "flight.mcap"
    steps = 30
    rows = _write(path, plans, steps=steps)
    by_topic, _, summary = _file_messages(path)
    for name in plans:
        states = by_topic[f"/vehicles/{name}/state"]
        decoded = np.array([[getattr(m, f) for f in STATE_FIELDS] for m in states])
        np.testing.assert_array_equal(_bits(decoded), _bits(rows[name]))
        (plan_message,) = by_topic[f"/vehicles/{name}/plan"]
        p = plans[name]
        assert (plan_message.vehicle, plan_message.method) == (name, p.method)
        assert (plan_message.cost, plan_message.length) == (p.cost, p.length)
        assert (plan_message.departure_course, plan_message.arrival_course) == (p.departure_course,
                                                                                p.arrival_course)
        for field_name, expected in (("path_east", p.path[:, 0]), ("path_north", p.path[:, 1]),
                                     ("arc_length", p.arc_length), ("cumulative_exposure", p.cumulative_exposure),
                                     ("course", p.course)):
            np.testing.assert_array_equal(_bits(list(getattr(plan_message, field_name))), _bits(expected),
                                          err_msg=field_name)
        assert dict(zip(plan_message.diagnostic_names, plan_message.diagnostic_values)) == dict(p.diagnostics)
        shown = len(displayed_rows(rows[name][:, 0]))
        assert shown == 4  # at 0, 1 and 2 s, and the last state
        assert len(by_topic[f"/vehicles/{name}/location"]) == len(by_topic[f"/vehicles/{name}/transform"]) == shown
    (threats,) = by_topic["/threats"]
    assert [(t.kind, t.east, t.north, t.up, t.power, t.exponent) for t in threats.threats] == [
        ("radar", 0.0, 0.0, 120.0, 1.5, 4), ("passive", -3000.0, 8000.0, 0.0, 2.0, 2)]
    # the summary counts what is there: per vehicle a state per step and two display messages per
    # shown state, and the 2 plans and the threats
    assert summary.statistics.message_count == 2 * (steps + 2 * shown) + 3
    assert sorted(c.topic for c in summary.channels.values()) == sorted(by_topic)


# --- a log that cannot be finished keeps its .partial name ------------------------------------

def _open_descriptors(path: Path) -> list[int]:
    """This process's file descriptors open on ``path`` (Linux /proc)."""
    fd_dir = Path("/proc/self/fd")
    if not fd_dir.is_dir():
        pytest.skip("needs /proc/self/fd to find the writer's file")
    target = str(path.resolve())
    found = []
    for entry in os.listdir(fd_dir):
        try:
            if os.readlink(fd_dir / entry) == target:
                found.append(int(entry))
        except OSError:  # the descriptor of the listing itself is gone by now
            continue
    return found


def _disk_full_under(writer: FlightLogWriter) -> None:
    """Make the writer's open file /dev/full: from now on every write fails with ENOSPC."""
    descriptors = _open_descriptors(writer.partial_path)
    assert len(descriptors) == 1, descriptors
    full = os.open("/dev/full", os.O_WRONLY)
    try:
        os.dup2(full, descriptors[0])
    finally:
        os.close(full)


def _check_failed_close(writer: FlightLogWriter, error: pytest.ExceptionInfo) -> None:
    """What a failed close must leave: no file of the final name, the data under .partial, an error."""
    assert not os.path.lexists(writer.path)
    assert writer.partial_path.exists()
    assert str(writer.partial_path) in str(error.value) and str(writer.path) in str(error.value)
    with pytest.raises(FlightLogError, match="an earlier close failed; the data are in .*flight.mcap.partial"):
        writer.close()
    assert not os.path.lexists(writer.path)
    with pytest.raises(FlightLogError, match="after the log was closed"):
        writer.log_state("uav1", _states(3, 1)[0])


def _writer_with_states(path: Path, plans: dict[str, guidance.Plan] | None, steps: int) -> FlightLogWriter:
    writer = FlightLogWriter(path, scenario_name="s", scenario_file=None, scenario_text=SCENARIO_TEXT,
                             metadata={})
    if plans is not None:
        writer.log_plan("uav1", plans["uav1"])
    for row in _states(4, steps):
        writer.log_state("uav1", row)
    return writer


def test_disk_full_at_close_is_an_error_and_no_final_name(tmp_path, plans):
    writer = _writer_with_states(tmp_path / "flight.mcap", plans, steps=50)
    _disk_full_under(writer)
    with pytest.raises(OSError, match="could not be finished") as error:
        writer.close()
    _check_failed_close(writer, error)


def test_disk_full_after_a_failed_flight_keeps_both_errors(tmp_path, plans):
    path = tmp_path / "flight.mcap"
    with pytest.raises(OSError, match="could not be finished") as error:
        with _writer_with_states(path, plans, steps=20) as writer:
            _disk_full_under(writer)
            raise RuntimeError("engine out over the radar")
    assert isinstance(error.value.__context__, RuntimeError)  # the flight's own error is in the chain
    _check_failed_close(writer, error)


@pytest.fixture
def tiny_tmpfs(tmp_path):
    """A 16 KiB tmpfs (needs root and a mount(8) that may mount; skipped otherwise)."""
    mount_point = tmp_path / "tiny"
    mount_point.mkdir()
    mount = shutil.which("mount")
    if mount is None or os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    done = subprocess.run([mount, "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(mount_point)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield mount_point
    finally:  # lazily if a failed test still holds the file open
        if subprocess.run(["umount", str(mount_point)], capture_output=True).returncode != 0:
            subprocess.run(["umount", "-l", str(mount_point)], capture_output=True)


def test_file_system_full_at_close_is_an_error_and_no_final_name(tiny_tmpfs):
    # 120 steps of random doubles (~36 kB) stay in the open chunk (64 KiB) until close, which then finds
    # 16 KiB of room
    writer = _writer_with_states(tiny_tmpfs / "flight.mcap", None, steps=120)
    assert writer.partial_path.stat().st_size < 1024  # nothing failed yet
    with pytest.raises(OSError, match="could not be finished") as error:
        writer.close()
    _check_failed_close(writer, error)


def test_round_trip(tmp_path, plans):
    path = tmp_path / "flight.mcap"
    rows = _write(path, plans)
    log = read_flight_log(path)
    assert log.path == path and log.scenario_name == "two-ship" and log.scenario_text == SCENARIO_TEXT
    assert not log.failed and log.metadata["flight_status"] == "complete" and log.metadata["error"] == ""
    assert log.metadata["aircraft"] == "c172x"
    assert log.statuses == {"uav1": "arrived", "uav2": "timeout"}
    assert [t.to_threat() for t in log.threats] == [RADAR, PASSIVE]
    assert [t.exponent for t in log.threats] == [4, 2]
    assert set(log.vehicles) == {"uav1", "uav2"}
    for name, p in plans.items():
        track = log.vehicles[name]
        assert track.name == name
        for i, field_name in enumerate(STATE_FIELDS):
            np.testing.assert_array_equal(track.states[field_name], rows[name][:, i], err_msg=field_name)
        record = track.plan
        assert record.method == p.method and record.cost == p.cost and record.length == p.length
        assert record.departure_course == p.departure_course and record.arrival_course == p.arrival_course
        np.testing.assert_array_equal(record.path, p.path)
        np.testing.assert_array_equal(record.arc_length, p.arc_length)
        np.testing.assert_array_equal(record.cumulative_exposure, p.cumulative_exposure)
        np.testing.assert_array_equal(record.course, p.course)
        assert record.diagnostics == dict(p.diagnostics)


def test_times_are_simulation_time(tmp_path, plans):
    path = tmp_path / "flight.mcap"
    rows = _write(path, plans, steps=25)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        seen, stamped = {}, 0
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert message.publish_time == message.log_time
            seen.setdefault(channel.topic, []).append(message.log_time)
            if channel.topic.endswith(("/location", "/transform")):  # foxglove messages carry the time too
                assert type(decoded).DESCRIPTOR.full_name in ("foxglove.LocationFix", "foxglove.FrameTransform")
                stamp = decoded.timestamp.seconds * 1_000_000_000 + decoded.timestamp.nanos
                assert stamp == message.log_time
                stamped += 1
    expected = [round(t * 1e9) for t in rows["uav1"][:, 0]]
    shown = displayed_rows(rows["uav1"][:, 0])
    assert stamped == 2 * (len(shown) + len(displayed_rows(rows["uav2"][:, 0])))
    assert seen["/vehicles/uav1/state"] == expected
    for topic in ("location", "transform"):
        assert seen[f"/vehicles/uav1/{topic}"] == [expected[i] for i in shown]
    assert seen["/threats"] == [0] and seen["/vehicles/uav2/plan"] == [0]


def test_same_inputs_give_identical_bytes(tmp_path, plans):
    first, second = tmp_path / "a" / "flight.mcap", tmp_path / "b" / "flight.mcap"
    _write(first, plans)
    _write(second, plans)
    assert first.read_bytes() == second.read_bytes()


def test_failed_flight_still_gets_a_complete_log(tmp_path, plans):
    path = tmp_path / "failed.mcap"
    with pytest.raises(RuntimeError, match="engine out"):
        _write(path, plans, steps=40, fail_at=13)
    assert path.exists() and not partial_path(path).exists()
    log = read_flight_log(path)
    assert log.failed and log.metadata["flight_status"] == "failed"
    assert log.metadata["error"] == "RuntimeError: engine out over the radar"
    assert log.statuses == {"uav1": "flying", "uav2": "failed"}
    expected = _states(1, 40)[:13]
    np.testing.assert_array_equal(log.vehicles["uav1"].states["east"], expected[:, 1])
    assert log.vehicles["uav2"].plan is not None


def test_partial_name_only_while_open(tmp_path, plans):
    path = tmp_path / "logs" / "run" / "flight.mcap"  # parent directories are created
    writer = FlightLogWriter(path, scenario_name="s", scenario_file=None, scenario_text="",
                             metadata={})
    assert writer.partial_path == path.with_name("flight.mcap.partial")
    writer.log_plan("uav1", plans["uav1"])
    writer.log_state("uav1", _states(3, 1)[0])
    assert writer.partial_path.exists() and not path.exists()
    with pytest.raises(FlightLogError, match=r"an unfinished flight log .*; recover its complete chunks with "
                                             r"rosefly\.sim\.logs\.reader\.recover_partial_log$"):
        read_flight_log(writer.partial_path)  # what a crash would leave behind
    assert writer.close() == path
    assert path.exists() and not writer.partial_path.exists()
    assert writer.close() == path  # idempotent
    with pytest.raises(FlightLogError, match="after the log was closed"):
        writer.log_state("uav1", _states(3, 1)[0])
    log = read_flight_log(path)
    assert log.statuses == {"uav1": "unknown"} and len(log.vehicles["uav1"].states["time"]) == 1


def test_attachment_and_metadata_in_the_file(tmp_path, plans):
    path = tmp_path / "flight.mcap"
    _write(path, plans, steps=3)
    with open(path, "rb") as f:
        reader = make_reader(f)
        attachments = list(reader.iter_attachments())
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert len(attachments) == 1
    (a,) = attachments
    assert (a.name, a.media_type, a.data) == ("two-ship.toml", "application/toml", SCENARIO_TEXT.encode())
    assert a.log_time == 0 and a.create_time == 0
    rosefly = metadata["rosefly"]
    assert rosefly["scenario"] == "two-ship"
    assert rosefly["rosefly_version"] == _version("rosefly")
    assert rosefly["jsbsim_version"] == _version("jsbsim")
    assert rosefly["status.uav1"] == "arrived" and rosefly["status.uav2"] == "timeout"


def _version(package: str) -> str:
    import importlib.metadata

    return importlib.metadata.version(package)


def test_attitude_quaternion_matches_aircraft_axes():
    def axes(heading, pitch, bank):
        return Rotation.from_quat(attitude_quaternion(heading, pitch, bank)).as_matrix()

    np.testing.assert_allclose(axes(0.0, 0.0, 0.0)[:, :2], [[0, -1], [1, 0], [0, 0]], atol=1e-15)  # nose N, left W
    np.testing.assert_allclose(axes(math.pi / 2, 0.0, 0.0)[:, :2], [[1, 0], [0, 1], [0, 0]], atol=1e-15)
    rng = np.random.default_rng(7)
    for heading, pitch, bank in zip(rng.uniform(-4, 4, 20), rng.uniform(-1.4, 1.4, 20), rng.uniform(-3, 3, 20)):
        m = axes(heading, pitch, bank)
        nose = [math.cos(pitch) * math.sin(heading), math.cos(pitch) * math.cos(heading), math.sin(pitch)]
        np.testing.assert_allclose(m[:, 0], nose, atol=1e-12)
        # positive bank = right wing down = left wing (body y) up; body z tilts with it
        assert m[2, 1] == pytest.approx(math.cos(pitch) * math.sin(bank), abs=1e-12)
        assert m[2, 2] == pytest.approx(math.cos(pitch) * math.cos(bank), abs=1e-12)


def test_transform_and_location_follow_the_state(tmp_path, plans):
    path = tmp_path / "flight.mcap"
    rows = _write(path, plans, steps=25)["uav2"]
    rows = rows[displayed_rows(rows[:, 0])]
    assert len(rows) == 4  # at 0, 1 and 2 s, and the last state at 2.4 s
    col = {name: i for i, name in enumerate(STATE_FIELDS)}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        fixes = [m for *_, m in reader.iter_decoded_messages(topics=["/vehicles/uav2/location"])]
        tfs = [m for *_, m in reader.iter_decoded_messages(topics=["/vehicles/uav2/transform"])]
    assert len(fixes) == len(tfs) == len(rows)
    for row, fix, tf in zip(rows, fixes, tfs):
        assert (fix.latitude, fix.longitude, fix.altitude) == (row[col["latitude"]], row[col["longitude"]],
                                                               row[col["up"]])
        assert (tf.parent_frame_id, tf.child_frame_id) == ("enu", "uav2")
        assert (tf.translation.x, tf.translation.y, tf.translation.z) == (row[1], row[2], row[3])
        q = tf.rotation
        nose = Rotation.from_quat([q.x, q.y, q.z, q.w]).apply([1.0, 0.0, 0.0])
        h, p = row[col["heading"]], row[col["pitch"]]
        np.testing.assert_allclose(nose, [math.cos(p) * math.sin(h), math.cos(p) * math.cos(h), math.sin(p)],
                                   atol=1e-12)


def test_garbage_truncated_and_foreign_files_are_rejected(tmp_path, plans):
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"this is not an MCAP file at all" * 10)
    with pytest.raises(FlightLogError, match="garbage.mcap"):
        read_flight_log(garbage)
    good = tmp_path / "good.mcap"
    _write(good, plans, steps=20)
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(FlightLogError, match="truncated.mcap"):
        read_flight_log(truncated)
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        writer = McapWriter(f)
        writer.start()
        writer.finish()
    with pytest.raises(FlightLogError, match="foreign.mcap.*not a rosefly flight log"):
        read_flight_log(foreign)
    with pytest.raises(FlightLogError, match="no such flight log"):
        read_flight_log(tmp_path / "missing.mcap")
    assert issubclass(FlightLogError, ValueError)


@pytest.mark.parametrize("call, message", [
    (lambda w: w.log_state("uav1", {"time": 0.0}), "missing fields"),
    (lambda w: w.log_state("uav1", {**dict.fromkeys(STATE_FIELDS, 0.0), "altitude": 1.0}),
     r"unknown fields \['altitude'\]"),
    (lambda w: w.log_state("uav1", [0.0] * 5), "needs 19 values"),
    (lambda w: w.log_state("uav1", [-1.0] + [0.0] * 18), "time must be a finite"),
    (lambda w: w.log_state("uav1", [math.nan] + [0.0] * 18), "time must be a finite"),
    (lambda w: w.log_state("uav1", ["fast"] + [0.0] * 18), "must be numbers"),
    (lambda w: w.log_state("uav/1", [0.0] * 19), "vehicle name"),
    (lambda w: (w.log_state("uav1", [1.0] + [0.0] * 18), w.log_state("uav1", [0.5] + [0.0] * 18)),
     "times must not decrease"),
    (lambda w: (w.log_threats([]), w.log_threats([])), "already logged"),
    (lambda w: w.log_threats(["radar"]), "Radar or PassiveSensor"),
    (lambda w: w.log_plan("uav1", "a plan"), "guidance.Plan"),
    (lambda w: w.set_status("uav1", ""), "non-empty string"),
])
def test_bad_input_is_a_clear_error(tmp_path, call, message):
    with FlightLogWriter(tmp_path / "f.mcap", scenario_name="s", scenario_file=None, scenario_text="",
                         metadata={}) as writer:
        with pytest.raises(FlightLogError, match=message):
            call(writer)


def test_reserved_metadata_keys_are_refused(tmp_path):
    with pytest.raises(FlightLogError, match="'flight_status' is reserved"):
        FlightLogWriter(tmp_path / "f.mcap", scenario_name="s", scenario_file=None, scenario_text="",
                        metadata={"flight_status": "fine"})
    assert not list(tmp_path.iterdir())  # nothing opened


def test_plan_twice_is_refused(tmp_path, plans):
    with FlightLogWriter(tmp_path / "f.mcap", scenario_name="s", scenario_file=None, scenario_text="",
                         metadata={}) as writer:
        writer.log_plan("uav1", plans["uav1"])
        with pytest.raises(FlightLogError, match="already logged"):
            writer.log_plan("uav1", plans["uav1"])


def _rerun_cli() -> str | None:
    return shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


@pytest.mark.skipif(_rerun_cli() is None, reason="the rerun command-line tool is not installed")
def test_rerun_decodes_the_log(tmp_path, plans):
    path, rrd = tmp_path / "flight.mcap", tmp_path / "flight.rrd"
    rows = _write(path, plans, steps=12)
    env = {**os.environ, "CI": "1"}  # no usage analytics; `mcap convert` opens no ports
    subprocess.run([_rerun_cli(), "mcap", "convert", str(path), "-o", str(rrd)], env=env, check=True,
                   capture_output=True, timeout=60)
    import rerun.chunk

    columns: dict[str, list] = {}
    for chunk in rerun.chunk.RrdReader(rrd).store().stream().to_chunks():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            columns.setdefault(f"{chunk.entity_path}:{name}", []).extend(batch.column(name).to_pylist())
    states = [cell[0] for cell in columns["/vehicles/uav1/state:rosefly.VehicleState:message"]]
    decoded = np.array([[s[name] for name in STATE_FIELDS] for s in states])
    np.testing.assert_array_equal(decoded[np.argsort(decoded[:, 0])], rows["uav1"])
    positions = np.array([cell[0] for cell in columns["/vehicles/uav1/location:GeoPoints:positions"]])
    shown = rows["uav1"][displayed_rows(rows["uav1"][:, 0])]
    assert sorted(map(tuple, positions)) == sorted(map(tuple, shown[:, 4:6]))
    translations = columns["/vehicles/uav2/transform:Transform3D:translation"]
    assert len(translations) == len(displayed_rows(rows["uav2"][:, 0])) == 3 and "/vehicles/uav2/plan:rosefly.Plan:message" in columns


def test_state_field_errors_list_exactly_what_is_missing_unknown_and_allowed(tmp_path):
    with FlightLogWriter(tmp_path / "f.mcap", scenario_name="s", scenario_file=None, scenario_text="",
                         metadata={}) as writer:
        values = {**dict.fromkeys(STATE_FIELDS[2:], 0.0), "altitude": 1.0}  # the first two left out
        expected = (f"{writer.path}: state of 'uav1': missing fields {list(STATE_FIELDS[:2])}, unknown fields "
                    f"['altitude']; allowed: {', '.join(STATE_FIELDS)}")
        with pytest.raises(FlightLogError) as error:
            writer.log_state("uav1", values)
        assert str(error.value) == expected


def test_a_failure_is_stored_as_given_and_not_after_close(tmp_path):
    path = tmp_path / "f.mcap"
    with FlightLogWriter(path, scenario_name="s", scenario_file=None, scenario_text="", metadata={}) as writer:
        writer.mark_failed("engine out: over the radar")  # a string is the reason itself
    assert read_flight_log(path).metadata["error"] == "engine out: over the radar"
    with pytest.raises(FlightLogError) as error:
        writer.mark_failed("too late")
    assert str(error.value) == f"{path}: mark_failed after the log was closed"


def test_every_call_after_close_and_bad_metadata_say_exactly_what(tmp_path):
    path = tmp_path / "f.mcap"
    with pytest.raises(FlightLogError) as error:
        FlightLogWriter(path, scenario_name="s", scenario_file=None, scenario_text="", metadata={"runs": 3})
    assert str(error.value) == f"{path}: metadata must map str to str, got 'runs': 3"
    writer = FlightLogWriter(path, scenario_name="s", scenario_file=None, scenario_text="", metadata={})
    writer.close()
    for call, name in ((lambda: writer.log_state("uav1", _states(3, 1)[0]), "log_state"),
                       (lambda: writer.set_status("uav1", "arrived"), "set_status")):
        with pytest.raises(FlightLogError) as error:
            call()
        assert str(error.value) == f"{path}: {name} after the log was closed"
