"""``rotor-sim replay FILE --publish``: a recording republished with its timing and QoS.

In process (private Context, explicit executor, the player in a thread of its own): synthetic
recordings with known log times, written here with ``mcap``'s plain writer (with and without
rosbag2's ``offered_qos_profiles``), and a recording made by the node itself. Checked: every
message arrives with the recorded bytes in order (against the messages written, or against
``rosbags``' independent reader for the node's file); arrival times follow log time / rate
(loose tolerances: 2 shared cores); the latched trim_state and a recorded transient-local QoS
reach a late subscriber; ``topics``; the generated /clock; ``loop`` with ``max_loops``; stop.
Errors: missing, non-MCAP, truncated and non-CDR files, unknown topics and bad options, and
the CLI's exit status 2 for them; Ctrl-C of the CLI process exits 0.
"""

from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from typer.testing import CliRunner

from rotor_sim_node.cli import app
from rotor_sim_node.interfaces import message_class, ros2msg_schema, type_name_of
from rotor_sim_node.replay import (
    MCAP_MAGIC,
    Player,
    Recording,
    RecordingError,
    default_qos,
    qos_from_offered,
)
from tests.node.ros_helpers import spin_until
from tests.node.samples import sample_message

pytestmark = pytest.mark.ros

from rosgraph_msgs.msg import Clock  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
START_NS = 5_000_000_000
LOADS_GAPS_MS = (5, 20, 45)  # irregular spacing, so that timing errors show
RELIABLE_ALL = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT_ALL = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
LATE_LATCHED = QoSProfile(
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
QOS_V9 = """- history: keep_last
  depth: 5
  reliability: reliable
  durability: transient_local
  deadline: {sec: 9223372036, nsec: 854775807}
  lifespan: {sec: 9223372036, nsec: 854775807}
  liveliness: automatic
  liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}
  avoid_ros_namespace_conventions: false
"""
"""rosbag2 (metadata version 9) form: policies by name."""
QOS_V8 = """- history: 3
  depth: 0
  reliability: 2
  durability: 2
  deadline: {sec: 2147483647, nsec: 4294967295}
  lifespan: {sec: 2147483647, nsec: 4294967295}
  liveliness: 1
  liveliness_lease_duration: {sec: 2147483647, nsec: 4294967295}
  avoid_ros_namespace_conventions: false
"""
"""rosbag2 before version 9: policies as integers, history and depth unknown (discovery)."""

Records = list[tuple[str, int, bytes]]


def _clock(ns: int) -> Any:
    from builtin_interfaces.msg import Time

    return Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000))


def _synthetic_records(with_clock: bool = True) -> tuple[Records, dict[str, str]]:
    """(topic, log time ns, CDR bytes) in log-time order, and the topic types."""
    records: list[tuple[str, int, Any]] = []
    t = START_NS
    for i in range(40):
        records.append(("/rotor_loads", t, sample_message("rotor_sim_msgs/msg/RotorLoads", i)))
        if with_clock:
            records.append(("/clock", t, _clock(t)))
        t += LOADS_GAPS_MS[i % 3] * 1_000_000
    for i in range(20):
        message = sample_message("rotor_sim_msgs/msg/AbsorberState", 100 + i)
        records.append(("/absorber_state", START_NS + 10_000_000 + 40_000_000 * i, message))
    for i, offset_ms in enumerate((0, 100)):  # the first trim revolution, then the final state
        message = sample_message("rotor_sim_msgs/msg/TrimState", 200 + i)
        records.append(("/trim_state", START_NS + offset_ms * 1_000_000, message))
    for i, offset_ms in enumerate((200, 500, 800)):
        message = sample_message("rotor_sim_msgs/msg/PitchControl", 300 + i)
        records.append(("/pitch_controls", START_NS + offset_ms * 1_000_000, message))
    records.sort(key=lambda r: r[1])  # stable: /rotor_loads before /clock at equal times
    types = {topic: type_name_of(message) for topic, _, message in records}
    return [(topic, t, serialize_message(m)) for topic, t, m in records], types


def _write_mcap(
    path: Path,
    records: Records,
    types: dict[str, str],
    qos: dict[str, str] | None = None,
    summary: bool = True,
) -> Path:
    """A rosbag2-style MCAP file (profile ros2, ros2msg, CDR), optionally with channel
    ``offered_qos_profiles``; ``summary=False`` leaves the file as a crash would (no index)."""
    with path.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD, chunk_size=4096)
        writer.start(profile="ros2", library="test")
        channels = {}
        for topic, type_name in types.items():
            schema = writer.register_schema(
                name=type_name, encoding="ros2msg", data=ros2msg_schema(type_name).encode()
            )
            metadata = {"offered_qos_profiles": qos[topic]} if qos and topic in qos else {}
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schema, metadata=metadata
            )
        for topic, t, data in records:
            writer.add_message(channels[topic], log_time=t, data=data, publish_time=t)
        writer.finish()
    if not summary:  # cut the summary off: Data End + a footer without summary, as a crash
        whole = path.read_bytes()
        footer_start = len(whole) - len(MCAP_MAGIC) - 29  # opcode, length, 2 x u64, crc
        (summary_start,) = struct.unpack_from("<Q", whole, footer_start + 9)
        data_end = summary_start - 13  # the Data End record before the summary: 1 + 8 + 4
        assert whole[data_end] == Opcode.DATA_END
        trailer = struct.pack("<BQI", Opcode.DATA_END, 4, 0)
        trailer += struct.pack("<BQQQI", Opcode.FOOTER, 20, 0, 0, 0) + MCAP_MAGIC
        path.write_bytes(whole[:data_end] + trailer)
    return path


class _Listener:
    """Raw subscriptions (CDR bytes) on named topics, with the wall arrival time (s,
    monotonic) of each message."""

    def __init__(
        self,
        context: Context,
        types: dict[str, str],
        qos: QoSProfile = RELIABLE_ALL,
        name: str = "replay_listener",
    ) -> None:
        self.node = Node(name, context=context)
        self.received: dict[str, list[tuple[float, bytes]]] = {topic: [] for topic in types}
        for topic, type_name in types.items():
            self.node.create_subscription(
                message_class(type_name), topic, self._keeper(topic), qos, raw=True
            )

    def _keeper(self, topic: str) -> Any:
        arrivals = self.received[topic]
        return lambda data: arrivals.append((time.monotonic(), data))

    def data(self, topic: str) -> list[bytes]:
        return [data for _, data in self.received[topic]]


def _play(executor: SingleThreadedExecutor, player: Player, settle_s: float = 0.3) -> dict:
    """Run ``player`` in a thread while spinning ``executor`` here; then spin ``settle_s``
    more for the last messages. The player's summary."""
    summary: dict[str, Any] = {}
    failure: list[BaseException] = []

    def target() -> None:
        try:
            summary.update(player.run())
        except BaseException as error:  # surfaced in the test thread
            failure.append(error)

    thread = threading.Thread(target=target, name="player")
    thread.start()
    while thread.is_alive():
        executor.spin_once(timeout_sec=0.005)
    end = time.monotonic() + settle_s
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
    if failure:
        raise failure[0]
    return summary


def _wait_matched(executor: SingleThreadedExecutor, player: Player, topics: list[str]) -> None:
    assert spin_until(
        executor, lambda: all(player.publisher(t).get_subscription_count() > 0 for t in topics)
    ), "the listener did not match the player's publishers"


def _expected(records: Records, topic: str) -> list[bytes]:
    return [data for name, _, data in records if name == topic]


def test_every_message_arrives_in_order_with_the_recorded_bytes_and_timing(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records()
    path = _write_mcap(tmp_path / "run.mcap", records, types)
    rate = 2.0
    listener = _Listener(ros_context, types)
    executor.add_node(listener.node)
    with Player(path, context=ros_context, rate=rate) as player:
        _wait_matched(executor, player, list(types))
        summary = _play(executor, player)

    assert summary["published"] == {t: len(_expected(records, t)) for t in sorted(types)}
    assert not summary["interrupted"] and summary["passes"] == 1
    for topic in types:
        assert listener.data(topic) == _expected(records, topic), topic
    # timing: each arrival at (log time - first log time) / rate after the first message's
    first_arrival = min(arrivals[0][0] for arrivals in listener.received.values())
    deviations = []
    for topic, arrivals in listener.received.items():
        log_times = [t for name, t, _ in records if name == topic]
        for (arrival, _), log_ns in zip(arrivals, log_times, strict=True):
            deviations.append((arrival - first_arrival) - (log_ns - START_NS) * 1e-9 / rate)
    assert max(abs(d) for d in deviations) < 0.05, f"worst timing deviation {max(deviations)} s"
    span_s = (records[-1][1] - START_NS) * 1e-9
    assert summary["recorded_span_s"] == pytest.approx(span_s)
    # a whole pass takes span / rate: not span (rate ignored), not less (no pacing)
    assert summary["wall_time_s"] == pytest.approx(span_s / rate, abs=0.1)


def test_latched_trim_state_and_a_recorded_transient_local_qos_reach_a_late_subscriber(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records(with_clock=False)
    qos = {"/rotor_loads": QOS_V9, "/absorber_state": QOS_V8, "/pitch_controls": "{not: [yaml"}
    path = _write_mcap(tmp_path / "qos.mcap", records, types, qos=qos)
    recording = Recording(path)
    assert recording.topics["/rotor_loads"].qos_source == "recorded"
    assert recording.topics["/absorber_state"].qos_source == "recorded"
    assert recording.topics["/trim_state"].qos_source == "default"  # no metadata
    assert recording.topics["/pitch_controls"].qos_source == "default"  # unreadable metadata
    assert any("/pitch_controls" in note for note in recording.notes)

    early = _Listener(ros_context, {"/absorber_state": types["/absorber_state"]}, BEST_EFFORT_ALL)
    executor.add_node(early.node)
    with Player(recording, context=ros_context, rate=8.0) as player:
        _wait_matched(executor, player, ["/absorber_state"])
        _play(executor, player)
        # what the graph shows of the publishers' QoS
        info = {
            topic: player.node.get_publishers_info_by_topic(topic)[0].qos_profile for topic in types
        }
        assert info["/trim_state"].durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert info["/rotor_loads"].durability == DurabilityPolicy.TRANSIENT_LOCAL  # recorded
        assert info["/absorber_state"].reliability == ReliabilityPolicy.BEST_EFFORT  # recorded
        assert info["/pitch_controls"].durability == DurabilityPolicy.VOLATILE
        assert info["/pitch_controls"].reliability == ReliabilityPolicy.RELIABLE
        # unknown history/depth in the v8 offer: the node's default depth
        assert recording.topics["/absorber_state"].qos.depth == default_qos("absorber_state").depth

        late = _Listener(
            ros_context,
            {t: types[t] for t in ("/trim_state", "/rotor_loads", "/pitch_controls")},
            LATE_LATCHED,
            name="late_listener",
        )
        executor.add_node(late.node)
        assert spin_until(
            executor,
            lambda: (
                len(late.received["/trim_state"]) >= 1 and len(late.received["/rotor_loads"]) >= 5
            ),
        )
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
    assert early.data("/absorber_state") == _expected(records, "/absorber_state")
    assert late.data("/trim_state") == _expected(records, "/trim_state")[-1:]  # depth 1
    assert late.data("/rotor_loads") == _expected(records, "/rotor_loads")[-5:]  # depth 5
    assert late.data("/pitch_controls") == []  # volatile: nothing for a late subscriber


def test_qos_from_offered_reads_both_rosbag2_forms() -> None:
    fallback = default_qos("/x/trim_state")
    v9 = qos_from_offered(QOS_V9, fallback)
    assert v9 is not None
    assert (v9.reliability, v9.durability, v9.depth) == (
        ReliabilityPolicy.RELIABLE,
        DurabilityPolicy.TRANSIENT_LOCAL,
        5,
    )
    v8 = qos_from_offered(QOS_V8, fallback)
    assert v8 is not None
    assert (v8.reliability, v8.durability) == (
        ReliabilityPolicy.BEST_EFFORT,
        DurabilityPolicy.VOLATILE,
    )
    assert v8.depth == fallback.depth == 1
    # two different offers: only what both give
    mixed = qos_from_offered(QOS_V9 + QOS_V8, fallback)
    assert mixed is not None
    assert (mixed.reliability, mixed.durability) == (
        ReliabilityPolicy.BEST_EFFORT,
        DurabilityPolicy.VOLATILE,
    )
    assert qos_from_offered("", fallback) is None
    with pytest.raises(ValueError, match="reliability"):
        qos_from_offered("- {history: keep_last, depth: 1, reliability: sometimes}", fallback)


def test_topics_filter_replays_only_the_chosen_topics_at_their_recorded_offset(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records()
    path = _write_mcap(tmp_path / "run.mcap", records, types)
    listener = _Listener(ros_context, types)
    executor.add_node(listener.node)
    rate = 4.0
    with Player(path, context=ros_context, rate=rate, topics=["pitch_controls"]) as player:
        assert player.topics == ["/pitch_controls"]  # the leading / may be left out
        _wait_matched(executor, player, ["/pitch_controls"])
        started = time.monotonic()
        summary = _play(executor, player)
    assert summary["published"] == {"/pitch_controls": 3}
    assert listener.data("/pitch_controls") == _expected(records, "/pitch_controls")
    assert all(not listener.received[t] for t in types if t != "/pitch_controls")
    # the first pitch command was recorded 0.2 s after the start of the recording
    first = listener.received["/pitch_controls"][0][0] - started
    assert first == pytest.approx(0.2 / rate, abs=0.04)

    with pytest.raises(RecordingError, match=r"no topic '/nope'.*/absorber_state, /clock"):
        Player(path, context=ros_context, topics=["/rotor_loads", "/nope"])


def test_clock_publishes_the_recorded_time_and_replaces_the_recorded_clock(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records()
    path = _write_mcap(tmp_path / "run.mcap", records, types)
    clocks: list[tuple[float, int]] = []
    node = Node("clock_listener", context=ros_context)

    def on_clock(message: Any) -> None:
        stamp = message.clock
        clocks.append((time.monotonic(), stamp.sec * 1_000_000_000 + stamp.nanosec))

    node.create_subscription(Clock, "/clock", on_clock, RELIABLE_ALL)
    executor.add_node(node)
    rate, clock_hz = 2.0, 50.0
    with Player(path, context=ros_context, rate=rate, clock=True, clock_hz=clock_hz) as player:
        assert "/clock" not in player.topics
        assert any("recorded /clock is not replayed" in n for n in player.notes)
        assert spin_until(executor, lambda: player.node.count_subscribers("/clock") > 0)
        summary = _play(executor, player)
    assert "/clock" not in summary["published"]
    assert len(clocks) == summary["clock_published"]
    values = [v for _, v in clocks]
    assert values == sorted(values)  # never backwards
    assert values[0] == START_NS and values[-1] == records[-1][1]
    # a fixed wall-clock rate, not one per recorded /clock message (40 of them)
    span_wall = (records[-1][1] - START_NS) * 1e-9 / rate
    assert len(clocks) == pytest.approx(span_wall * clock_hz + 2, abs=6)
    # each value the recording's time at its arrival: start + (wall - wall0) * rate
    wall0 = clocks[0][0]
    for arrival, value in clocks[1:-1]:
        assert (value - START_NS) * 1e-9 == pytest.approx((arrival - wall0) * rate, abs=0.1)

    # without clock=True the recorded /clock is replayed as it is
    clocks.clear()
    with Player(path, context=ros_context, rate=8.0, topics=["/clock"]) as player:
        _wait_matched(executor, player, ["/clock"])
        _play(executor, player)
    assert [v for _, v in clocks] == [t for name, t, _ in records if name == "/clock"]


def test_loop_repeats_the_recording_and_stop_ends_it(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records(with_clock=False)
    path = _write_mcap(tmp_path / "run.mcap", records, types)
    listener = _Listener(ros_context, types)
    executor.add_node(listener.node)
    with Player(path, context=ros_context, rate=8.0, loop=True, max_loops=2) as player:
        _wait_matched(executor, player, list(types))
        summary = _play(executor, player)
    assert summary["passes"] == 2 and not summary["interrupted"]
    for topic in types:
        assert listener.data(topic) == 2 * _expected(records, topic), topic

    # loop without max_loops: until stop()
    with Player(path, context=ros_context, rate=8.0, loop=True) as player:
        stopper = threading.Timer(0.4, player.stop)
        stopper.start()
        started = time.monotonic()
        summary = player.run()
        stopper.join()
    assert summary["interrupted"]
    assert time.monotonic() - started < 1.0
    assert 2 <= summary["passes"] <= 5  # about 0.12 s a pass at rate 8


def test_a_recording_without_summary_replays_in_file_order(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    records, types = _synthetic_records(with_clock=False)
    path = _write_mcap(tmp_path / "crashed.mcap", records, types, summary=False)
    recording = Recording(path)
    assert not recording.indexed
    assert recording.message_count == len(records)
    assert {t: recording.topics[t].message_count for t in types} == {
        t: len(_expected(records, t)) for t in types
    }
    listener = _Listener(ros_context, types)
    executor.add_node(listener.node)
    with Player(recording, context=ros_context, rate=8.0) as player:
        _wait_matched(executor, player, list(types))
        _play(executor, player)
    for topic in types:
        assert listener.data(topic) == _expected(records, topic), topic


def test_a_recording_of_the_node_replays_byte_for_byte(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    from rotor_sim_node.ros_node import RotorSimNode

    path = tmp_path / "node.mcap"
    params = {
        "preset": "stiff-inplane-1rev-absorber",
        "azimuth_step_deg": 4.0,
        "air_loads": True,
        "control_mode": "external",
        "real_time_factor": 0.0,
        "publish_every": 3,
        "duration_s": 0.3,
        "recording": str(path),
    }
    sim_node = RotorSimNode(
        context=ros_context,
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
    )
    executor.add_node(sim_node)
    try:
        assert spin_until(executor, lambda: sim_node.finished, timeout_s=60.0)
        assert sim_node.recording is not None and sim_node.recording.closed
    finally:
        executor.remove_node(sim_node)
        sim_node.destroy_node()

    with AnyReader([path]) as reader:  # the independent reader
        types = {c.topic: c.msgtype for c in reader.connections}
        expected: dict[str, list[bytes]] = {topic: [] for topic in types}
        for connection, _, raw in reader.messages():
            expected[connection.topic].append(bytes(raw))
    assert "/rotor_loads" in types and len(expected["/rotor_loads"]) > 10

    listener = _Listener(ros_context, types)
    executor.add_node(listener.node)
    with Player(path, context=ros_context, rate=1.0) as player:
        _wait_matched(executor, player, list(types))
        summary = _play(executor, player)
    assert summary["published"] == {t: len(expected[t]) for t in sorted(types)}
    for topic in types:
        assert listener.data(topic) == expected[topic], topic


def test_bad_files_and_options_are_refused_with_the_reason(
    ros_context: Context, tmp_path: Path
) -> None:
    with pytest.raises(RecordingError, match="no such file"):
        Recording(tmp_path / "missing.mcap")
    with pytest.raises(RecordingError, match=r"directory with 0 \.mcap files"):
        Recording(tmp_path)
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording\n")
    with pytest.raises(RecordingError, match="not an MCAP file"):
        Recording(text)
    records, types = _synthetic_records()
    whole = _write_mcap(tmp_path / "run.mcap", records, types).read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(RecordingError, match="is truncated: its"):
        Recording(cut)
    json_file = tmp_path / "json.mcap"
    with json_file.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        channel = writer.register_channel(topic="/x", message_encoding="json", schema_id=0)
        writer.add_message(channel, log_time=0, data=b"{}", publish_time=0)
        writer.finish()
    with pytest.raises(RecordingError, match="'/x' is encoded as 'json'"):
        Recording(json_file)

    good = tmp_path / "run.mcap"
    bad_options: list[tuple[dict[str, Any], str]] = [
        ({"rate": 0.0}, "--rate"),
        ({"rate": math.nan}, "--rate"),
        ({"clock_hz": -1.0}, "--clock-hz"),
        ({"loop": True, "max_loops": 0}, "max_loops"),
        ({"remap": {"/nope": "/x"}}, "--remap: the recording has no topic '/nope'"),
        ({"remap": {"/rotor_loads": "/absorber_state"}}, "two topics would publish"),
        ({"remap": {"/rotor_loads": "bad name!"}}, "--remap/--namespace"),
    ]
    for options, message in bad_options:
        with pytest.raises(ValueError, match=message):
            Player(good, context=ros_context, **options)


def _cli(*args: str) -> Any:
    return CliRunner().invoke(app, ["replay", *args])


def test_cli_errors_exit_2_with_the_reason(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
    records, types = _synthetic_records()
    path = str(_write_mcap(tmp_path / "run.mcap", records, types))
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording\n")
    for args, message in [
        ((str(tmp_path / "missing.mcap"), "--publish"), "no such file"),
        ((str(text), "--publish"), "not an MCAP file"),
        ((path, "--publish", "--topics", "/rotor_loads,/nope"), "no topic '/nope'"),
        ((path, "--publish", "--rate", "-2"), "--rate"),
        ((path, "--publish", "--remap", "rotor_loads"), "--remap: expected FROM:=TO"),
        ((path,), "one of --publish and --resimulate"),
        ((path, "--publish", "--resimulate"), "one of --publish and --resimulate"),
        ((path, "--resimulate", "--rate", "2", "--loop"), "--rate, --loop: only with --publish"),
        ((path, "--publish", "--tolerance", "1e-6"), "--tolerance: only with --resimulate"),
    ]:
        result = _cli(*args)
        assert result.exit_code == 2, (args, result.output)
        assert message in " ".join(result.output.split()), (args, result.output)
        assert "Traceback" not in result.output

    result = _cli(path, "--resimulate")  # a file without the node's run description
    assert result.exit_code == 2
    assert "before the node described its run" in result.output


def test_cli_publish_prints_the_summary(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
    records, types = _synthetic_records()
    path = str(_write_mcap(tmp_path / "run.mcap", records, types))
    fast = ["--publish", "--rate", "20", "--delay", "0"]
    result = _cli(path, *fast, "--topics", "/rotor_loads", "--topics", "trim_state", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["published"] == {"/rotor_loads": 40, "/trim_state": 2}
    assert data["topics"]["/trim_state"]["qos"]["durability"] == "transient_local"
    result = _cli(path, *fast, "--clock", "--namespace", "/replay")
    assert result.exit_code == 0, result.output
    assert "/rotor_loads -> /replay/rotor_loads: 40 messages" in result.stdout
    assert "/clock: " in result.stdout and "(generated)" in result.stdout
    assert "done: " in result.stdout


def test_cli_process_stops_on_sigint_with_exit_0(tmp_path: Path) -> None:
    records, types = _synthetic_records()
    path = str(_write_mcap(tmp_path / "run.mcap", records, types))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF", PYTHONUNBUFFERED="1")
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rotor_sim_node.cli",
            "replay",
            path,
            "--publish",
            "--loop",
            "--delay",
            "0",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        cwd=REPO,
        env=env,
        text=True,
    )
    try:
        assert process.stdout is not None
        first = process.stdout.readline()  # the start line: the handlers are in place
        assert "Ctrl-C stops" in first, first
        time.sleep(0.3)
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, out
    assert "interrupted: " in out, out
    assert "Traceback" not in out


def test_cli_remap_takes_no_deprecated_rcl_syntax(tmp_path: Path) -> None:
    """rcl reads sys.argv unless given args: `--remap FROM:=TO` made it warn of its deprecated
    remap syntax (issue 20); the remapping is the Player's own."""
    records, types = _synthetic_records()
    path = str(_write_mcap(tmp_path / "run.mcap", records, types))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    command = [sys.executable, "-m", "rotor_sim_node.cli", "replay", path, "--publish"]
    command += ["--remap", "/rotor_loads:=/other", "--delay", "0", "--rate", "50"]
    done = subprocess.run(
        command, capture_output=True, cwd=REPO, env=env, text=True, timeout=60, check=False
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "/rotor_loads -> /other: 40 messages" in done.stdout
    assert "deprecated" not in done.stdout + done.stderr
