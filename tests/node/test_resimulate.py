"""``replay --resimulate``: a node recording's inputs fed to the solver again reproduce its
outputs, and a recording that was changed (an output value, a dropped command) is caught.

The run: the 1/rev absorber preset at 4 deg with air loads, in lockstep; the start-up trim,
an absorber retune, a FlightState that asks for a new trim (run in flight), a switch to
external control (a parameter change, recorded on /parameter_events), a pitch command and a
refused (NaN) one, ``publish_every`` 2. Reference: the recording itself; the resimulation
shares no state with the node (a fresh FlightSession from the file's metadata).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import SeekingReader, make_reader
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from rotor_sim_node.interfaces import message_class
from rotor_sim_node.mcap_recorder import McapRecorder
from rotor_sim_node.resimulate import ResimulationError, resimulate
from rotor_sim_node.ros_node import RotorSimNode
from tests.node.ros_helpers import spin_until
from tests.node.test_node_lockstep import advance
from tests.node.test_sample_recording import SAMPLE

pytestmark = [pytest.mark.ros, pytest.mark.slow]

from rotor_sim_msgs.msg import AbsorberCommand, FlightState, PitchControl  # noqa: E402
from rotor_sim_msgs.srv import Advance  # noqa: E402

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def _fly_and_record(context: Context, executor: SingleThreadedExecutor, path: Path) -> int:
    """The run of the module docstring, recorded to ``path``; the commands it took."""
    values = {
        "preset": "stiff-inplane-1rev-absorber",
        "azimuth_step_deg": 4.0,
        "air_loads": True,
        "control_mode": "trim",
        "lockstep": True,
        "publish_every": 2,
        "recording": str(path),
    }
    sim_node = RotorSimNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()]
    )
    client = Node("experiment", context=context)
    executor.add_node(sim_node)
    executor.add_node(client)
    try:
        service = client.create_client(Advance, "advance")
        publishers: dict[str, Any] = {
            name: client.create_publisher(cls, name, RELIABLE)
            for name, cls in (
                ("absorber_command", AbsorberCommand),
                ("flight_state", FlightState),
                ("pitch_controls", PitchControl),
            )
        }
        assert spin_until(
            executor, lambda: all(p.get_subscription_count() for p in publishers.values())
        )

        def send(topic: str, msg: Any, steps: int) -> None:
            publishers[topic].publish(msg)
            assert advance(executor, service, steps).success

        assert advance(executor, service, 45).success
        send("absorber_command", AbsorberCommand(natural_frequency_hz=7.0, damping_ratio=0.02), 60)
        flight = sim_node.sim.model.flight
        retrim = FlightState(
            advance_ratio=0.12,
            shaft_angle_rad=flight.shaft_angle_rad,
            rotor_speed_rad_s=sim_node.sim.model.rotor.rotor_speed_rad_s,
            air_density_kg_m3=flight.air_density_kg_m3,
            trim_enabled=True,
            thrust_coefficient_target=0.0055,
        )
        send("flight_state", retrim, 10)
        assert sim_node.counters.trim_converged
        sim_node.set_parameters([Parameter("control_mode", value="external")])
        send("pitch_controls", PitchControl(collective_rad=0.11), 30)
        send("pitch_controls", PitchControl(collective_rad=math.nan), 5)
        assert sim_node.counters.rejected["pitch_controls"] == 1
        sim_node.close_recording()
        return 4
    finally:
        executor.remove_node(sim_node)
        executor.remove_node(client)
        sim_node.destroy_node()
        client.destroy_node()


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import rclpy

    from tests.node.conftest import _test_domain_id

    path = tmp_path_factory.mktemp("resim") / "run.mcap"
    context = Context()
    rclpy.init(context=context, domain_id=_test_domain_id())
    executor = SingleThreadedExecutor(context=context)
    try:
        _fly_and_record(context, executor, path)
    finally:
        executor.shutdown()
        context.try_shutdown()
    return path


def _rewrite(source: Path, target: Path, change: Any, chunk_size: int = 1024 * 1024) -> None:
    """Copy a recording, each message through ``change(topic, msg) -> msg or None (drop)``,
    in chunks of ``chunk_size`` bytes."""
    with source.open("rb") as stream:
        reader = make_reader(stream)
        with McapRecorder(target, chunk_size=chunk_size) as out:
            for m in reader.iter_metadata():
                out.add_metadata(m.name, dict(m.metadata))
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                assert schema is not None
                msg = deserialize_message(message.data, message_class(schema.name))
                msg = change(channel.topic, msg)
                if msg is not None:
                    data = serialize_message(msg)
                    out.write_serialized(channel.topic, schema.name, data, message.log_time)


def test_resimulation_reproduces_the_recording(
    recording: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
    report = resimulate(recording)
    assert report.matches, report.to_json()
    assert report.inputs == 4  # absorber, flight, the control_mode change, one pitch (not NaN)
    expected = {
        "absorber_state", "blade_deflection", "clock", "load_harmonics", "root_wrench",
        "rotor_loads", "trim_state",
    }  # fmt: skip
    assert set(report.topics) == expected
    for name, topic in report.topics.items():
        assert topic.compared > 0 and topic.identical == topic.compared, name
        assert topic.max_relative_deviation == 0.0
    # two trims (start-up and in flight) each published per revolution and at the end
    assert report.topics["trim_state"].compared > 10
    # publish_every 2: half the 150 steps of the run, plus the step before the in-flight trim
    assert report.topics["rotor_loads"].compared in (75, 76)


def test_a_changed_output_is_reported_with_its_field(recording: Path, tmp_path: Path) -> None:
    changed = {"n": 0}

    def nudge(topic: str, msg: Any) -> Any:
        if topic == "/rotor_loads" and changed["n"] == 10:
            msg.root_lag_moment_blade_nm *= 1.0 + 1e-6
        changed["n"] += topic == "/rotor_loads"
        return msg

    tampered = tmp_path / "tampered.mcap"
    _rewrite(recording, tampered, nudge)
    report = resimulate(tampered)
    assert not report.matches
    loads = report.topics["rotor_loads"]
    assert loads.worst_field == "root_lag_moment_blade_nm"
    assert 1e-9 < loads.max_relative_deviation <= 1e-6
    assert loads.identical == loads.compared - 1
    others = {k: v for k, v in report.topics.items() if k != "rotor_loads"}
    assert all(not t.differs(1e-9) for t in others.values())
    assert resimulate(tampered, tolerance=1e-5).matches


def test_a_dropped_command_changes_the_outputs(recording: Path, tmp_path: Path) -> None:
    dropped = tmp_path / "dropped.mcap"
    _rewrite(recording, dropped, lambda t, m: None if t == "/absorber_command" else m)
    report = resimulate(dropped)
    assert not report.matches
    assert report.inputs == 3
    assert report.topics["absorber_state"].max_relative_deviation > 1e-3  # retuned or not


def test_a_file_without_run_metadata_is_refused(tmp_path: Path) -> None:
    plain = tmp_path / "plain.mcap"
    with McapRecorder(plain) as out:
        out.write("/pitch_controls", PitchControl(collective_rad=0.1), 0)
    with pytest.raises(ResimulationError, match="no 'rotor_sim' metadata"):
        resimulate(plain)
    not_mcap = tmp_path / "text.mcap"
    not_mcap.write_text("hello")
    with pytest.raises(ResimulationError, match="is not an MCAP file"):
        resimulate(not_mcap)
    whole = SAMPLE.read_bytes()
    with SAMPLE.open("rb") as stream:  # a chunk's compression name made unreadable
        chunks = SeekingReader(stream).get_summary().chunk_indexes  # type: ignore[union-attr]
    # a Chunk record: opcode 1, length 8, start and end time 8 + 8, size 8, CRC 4, then the
    # compression name (a uint32 length and its bytes)
    start = chunks[0].chunk_start_offset + 1 + 8 + 8 + 8 + 8 + 4
    damaged = bytearray(whole)
    damaged[start + 4 : start + 8] = b"\xff" * 4
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(bytes(damaged))
    with pytest.raises(ResimulationError, match="is a corrupt MCAP file"):
        resimulate(broken)
    with pytest.raises(ResimulationError, match="no such file"):
        resimulate(tmp_path / "missing.mcap")


def test_a_truncated_recording_is_compared_up_to_its_last_complete_message(
    tmp_path: Path,
) -> None:
    """As a killed writer leaves it: without its summary (the last 500 bytes), and cut inside
    its data (at 70 %: the chunk being written lost). Each resimulates up to the last complete
    message and matches the recording there; the full file's comparison covers the cut one's."""
    chunked = tmp_path / "chunked.mcap"  # the sample in 64 kB chunks: a cut loses only one
    _rewrite(SAMPLE, chunked, lambda topic, msg: msg, chunk_size=64 * 1024)
    whole = chunked.read_bytes()
    full = resimulate(chunked)
    assert full.matches and full.truncated_at_s is None
    compared = []
    for keep in (len(whole) - 500, len(whole) * 7 // 10):
        cut = tmp_path / f"cut-{keep}.mcap"
        cut.write_bytes(whole[:keep])
        report = resimulate(cut)
        assert report.matches, report.to_json()
        assert report.truncated_at_s is not None
        assert report.truncated_at_s <= full.simulated_s + 1e-9
        assert report.topics.keys() <= full.topics.keys()
        for topic, deviation in report.topics.items():
            assert 0 < deviation.compared <= full.topics[topic].compared, topic
        compared.append(report.topics["rotor_loads"].compared)
    assert compared[0] == full.topics["rotor_loads"].compared  # only the summary was cut
    assert compared[1] < compared[0]
    # a file cut before the run's description: nothing to resimulate
    head = tmp_path / "head.mcap"
    head.write_bytes(whole[:64])
    with pytest.raises(ResimulationError, match="no 'rotor_sim' metadata"):
        resimulate(head)


def test_the_cli_exits_1_when_the_outputs_differ(recording: Path, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from rotor_sim_node.cli import app

    runner = CliRunner()
    same = runner.invoke(app, ["replay", str(recording), "--resimulate"])
    assert same.exit_code == 0, same.output
    assert "matches the recording" in same.output
    dropped = tmp_path / "dropped.mcap"
    _rewrite(recording, dropped, lambda t, m: None if t == "/pitch_controls" else m)
    differs = runner.invoke(app, ["replay", str(dropped), "--resimulate", "--json"])
    assert differs.exit_code == 1, differs.output
    report = json.loads(differs.output)
    assert report["matches"] is False and report["inputs_replayed"] == 3
    wide = {"COLUMNS": "200"}  # the error box would wrap the message
    bad = runner.invoke(app, ["replay", str(tmp_path / "none.mcap"), "--resimulate"], env=wide)
    assert bad.exit_code == 2 and "no such file" in bad.output
