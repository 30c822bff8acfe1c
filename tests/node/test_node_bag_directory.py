"""The recording as a rosbag2 bag directory (``recording:=NAME``), and rosbag2's QoS metadata.

Recorded through `BackgroundRecorder` (writer process, pipe frames) without the node, then read
by independent readers: ``rosbags.rosbag2.Reader`` on the directory (it parses metadata.yaml
and opens the MCAP file it names: topics, types, counts, start, duration, QoS, type hashes),
``rosbags``' AnyReader for the messages, and ``mcap``'s reader for the channel metadata and the
``rosbag2`` metadata record. The type hash is checked against the one rclpy reports for a live
publisher. A bag whose writer process is killed (SIGKILL) after a flush still reads in full. The
single-file form (``NAME.mcap``) stays a bare MCAP file, now with the QoS on its channels. One
node test: the ``recording`` parameter takes the directory form.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from mcap.reader import make_reader
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rosbags.highlevel import AnyReader
from rosbags.interfaces import (
    ConnectionExtRosbag2,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
)
from rosbags.interfaces import QosTime as T
from rosbags.rosbag2 import Reader

from rotor_sim_node.mcap_recorder import type_description_hash
from rotor_sim_node.recording import BackgroundRecorder, is_bag_path, recording_path_problem
from tests.node.samples import assert_same_message, sample_message

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
COMMAND = QoSProfile(depth=10)
QOS = {
    "/trim_state": LATCHED,
    "/pitch_controls": COMMAND,
    "/blade_deflection": qos_profile_sensor_data,  # keep last 5, best effort
    "/rotor_loads": [COMMAND, LATCHED],  # two publishers on one topic
}
"""The QoS given per topic; /clock gets none (the default)."""
ZERO = T(0, 0)


def _rosbags_qos(
    history: QosHistory, depth: int, reliability: QosReliability, durability: QosDurability
) -> Qos:
    """What rosbags parses for an rclpy profile: the policies, unspecified durations and
    liveliness as rclpy leaves them."""
    return Qos(
        history,
        depth,
        reliability,
        durability,
        ZERO,
        ZERO,
        QosLiveliness.SYSTEM_DEFAULT,
        ZERO,
        False,
    )


RELIABLE_10 = _rosbags_qos(
    QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE
)
LATCHED_1 = _rosbags_qos(
    QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL
)
SENSOR_5 = _rosbags_qos(QosHistory.KEEP_LAST, 5, QosReliability.BEST_EFFORT, QosDurability.VOLATILE)
EXPECTED_QOS = {
    "/trim_state": [LATCHED_1],
    "/pitch_controls": [RELIABLE_10],
    "/blade_deflection": [SENSOR_5],
    "/rotor_loads": [RELIABLE_10, LATCHED_1],
    "/clock": [RELIABLE_10],  # DEFAULT_QOS
}
TYPES = {
    "/rotor_loads": "rotor_sim_msgs/msg/RotorLoads",
    "/blade_deflection": "rotor_sim_msgs/msg/BladeDeflection",
    "/trim_state": "rotor_sim_msgs/msg/TrimState",
    "/pitch_controls": "rotor_sim_msgs/msg/PitchControl",
    "/clock": "rosgraph_msgs/msg/Clock",
}
T0_NS = 2_222_222  # the first step's end at 4 deg, 300 rpm
DT_NS = 2_222_222


def _record(path: Path, *, qos: Any = QOS, close: bool = True) -> tuple[BackgroundRecorder, list]:
    """Record a fixed set through a BackgroundRecorder; the recorder and what was sent as
    (topic, log time ns, message)."""
    from rosgraph_msgs.msg import Clock

    recorder = BackgroundRecorder(path, flush_interval_s=0.1, qos=qos)
    sent: list[tuple[str, int, Any]] = []
    msg = sample_message(TYPES["/trim_state"], seed=1)
    recorder.put_message("/trim_state", msg, 0)  # the start-up trim at t = 0
    sent.append(("/trim_state", 0, msg))
    for k in range(40):
        t = T0_NS + k * DT_NS
        for topic in ("/rotor_loads", "/blade_deflection"):
            msg = sample_message(TYPES[topic], seed=100 * k + len(topic))
            recorder.put_message(topic, msg, t)
            sent.append((topic, t, msg))
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(t, 1_000_000_000)
        recorder.put_message("/clock", clock, t)
        sent.append(("/clock", t, clock))
        if k == 20:
            pitch = sample_message(TYPES["/pitch_controls"], seed=7)
            recorder.put_message("/pitch_controls", pitch, t)
            sent.append(("/pitch_controls", t, pitch))
        recorder.hand_over()  # one batch per "tick"
    if close:
        recorder.close()
        assert not recorder.error, recorder.error
        assert recorder.written == len(sent)
    return recorder, sent


def _ext(connection: Any) -> ConnectionExtRosbag2:
    """The rosbag2 part of a rosbags connection."""
    ext = connection.ext
    assert isinstance(ext, ConnectionExtRosbag2), ext
    return ext


def _counts(sent: list) -> dict[str, int]:
    counts: dict[str, int] = {}
    for topic, _, _ in sent:
        counts[topic] = counts.get(topic, 0) + 1
    return counts


def _assert_messages(path: Path, sent: list) -> None:
    with AnyReader([path]) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
    key = lambda item: (item[1], item[0])  # noqa: E731 - log time, then topic
    assert [key(g) for g in sorted(got, key=key)] == [key(s) for s in sorted(sent, key=key)]
    for (_, _, want), (_, _, have) in zip(sorted(sent, key=key), sorted(got, key=key), strict=True):
        assert_same_message(want, have)


def test_bag_directory_reads_back_with_its_metadata(tmp_path: Path) -> None:
    bag = tmp_path / "runs" / "flight_1"  # the parent is created too
    _, sent = _record(bag)
    assert sorted(p.name for p in bag.iterdir()) == ["flight_1_0.mcap", "metadata.yaml"]

    times = [t for _, t, _ in sent]
    with Reader(bag) as reader:  # reads metadata.yaml, opens the file it lists
        assert reader.message_count == len(sent)
        assert reader.start_time == min(times)
        assert reader.duration == max(times) - min(times) + 1  # rosbags' end is exclusive
        assert reader.ros_distro == "jazzy"
        connections = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in connections.items()} == TYPES
        assert {t: c.msgcount for t, c in connections.items()} == _counts(sent)
        for topic, connection in connections.items():
            assert _ext(connection).serialization_format == "cdr"
            assert _ext(connection).offered_qos_profiles == EXPECTED_QOS[topic], topic
            assert connection.digest.startswith("RIHS01_") and len(connection.digest) == 71
    _assert_messages(bag, sent)

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["flight_1_0.mcap"]
    (file_info,) = meta["files"]
    assert file_info["path"] == "flight_1_0.mcap" and file_info["message_count"] == len(sent)
    assert file_info["duration"]["nanoseconds"] == max(times) - min(times)
    assert meta["compression_format"] == "" and meta["compression_mode"] == ""


def test_channels_carry_rosbag2_qos_and_type_hash_and_the_file_its_metadata(
    tmp_path: Path,
) -> None:
    bag = tmp_path / "bag"
    _, sent = _record(bag)
    with (bag / "bag_0.mcap").open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    assert channels.keys() == TYPES.keys()
    for topic, channel in channels.items():
        profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        # Jazzy's rosbag2 (version 9): the policies by name
        assert [p["reliability"] for p in profiles] == [
            q.reliability.name.lower() for q in EXPECTED_QOS[topic]
        ]
        assert [p["durability"] for p in profiles] == [
            q.durability.name.lower() for q in EXPECTED_QOS[topic]
        ]
        assert [p["depth"] for p in profiles] == [q.depth for q in EXPECTED_QOS[topic]]
        assert channel.metadata["topic_type_hash"] == type_description_hash(TYPES[topic])
    serialized = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert serialized["version"] == 9 and serialized["message_count"] == len(sent)
    assert {
        t["topic_metadata"]["name"]: t["message_count"]
        for t in serialized["topics_with_message_count"]
    } == _counts(sent)


@pytest.mark.ros
def test_type_hash_is_the_one_rclpy_reports(ros_context: Context) -> None:
    from rosgraph_msgs.msg import Clock
    from rotor_sim_msgs.msg import RotorLoads

    node = Node("type_hash_probe", context=ros_context)
    try:
        for msg_type, topic in ((RotorLoads, "probe_loads"), (Clock, "probe_clock")):
            node.create_publisher(msg_type, topic, 10)
            (info,) = node.get_publishers_info_by_topic(f"/{topic}")
            type_name = f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"
            assert type_description_hash(type_name) == str(info.topic_type_hash)
    finally:
        node.destroy_node()


def test_bag_reads_in_full_after_its_writer_is_killed_past_a_flush(tmp_path: Path) -> None:
    bag = tmp_path / "killed"
    recorder, sent = _record(bag, close=False)
    metadata = bag / "metadata.yaml"
    end = time.monotonic() + 15.0
    count = -1
    while time.monotonic() < end:  # the writer flushes every 0.1 s, then rewrites the yaml
        count = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]["message_count"]
        if count == len(sent):
            break
        time.sleep(0.05)
    assert count == len(sent)
    os.kill(recorder._process.pid, signal.SIGKILL)
    recorder._process.wait(10)
    recorder.close()
    assert recorder.error  # the writer did not finish: says so

    with (bag / "killed_0.mcap").open("rb") as stream:
        assert make_reader(stream).get_summary() is None  # no summary: scanned
    with Reader(bag) as reader:
        assert reader.message_count == len(sent)
        assert {c.topic: c.msgcount for c in reader.connections} == _counts(sent)
        assert {c.topic: _ext(c).offered_qos_profiles for c in reader.connections} == EXPECTED_QOS
    _assert_messages(bag, sent)


def test_single_file_form_stays_a_bare_mcap_with_the_qos_on_its_channels(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    _, sent = _record(path)
    assert [p.name for p in tmp_path.iterdir()] == ["run.mcap"]  # no directory, no yaml
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        assert {c.topic: _ext(c).offered_qos_profiles for c in reader.connections} == EXPECTED_QOS
    _assert_messages(path, sent)


def test_qos_that_is_not_one_is_refused_naming_topic_and_field(tmp_path: Path) -> None:
    bad = {"history": "keep_last", "depth": -1}
    with pytest.raises(ValueError, match=r"qos of '/x'.*lacks"):
        BackgroundRecorder(tmp_path / "a", qos={"/x": bad})
    bad = {  # every key, one policy wrong
        "history": "keep_last",
        "depth": 10,
        "reliability": "sometimes",
        "durability": "volatile",
        "deadline": 0,
        "lifespan": 0,
        "liveliness": "automatic",
        "liveliness_lease_duration": 0,
        "avoid_ros_namespace_conventions": False,
    }
    with pytest.raises(ValueError, match=r"qos of '/x': QoS reliability: must be one of"):
        BackgroundRecorder(tmp_path / "b", qos={"/x": bad})
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.parametrize(
    "name, bag",
    [("run.mcap", False), ("RUN.MCAP", False), ("run", True), ("run.bag", True), ("run/", True)],
)
def test_which_values_are_bags(name: str, bag: bool) -> None:
    assert is_bag_path(name) is bag


def test_recording_path_forms(tmp_path: Path) -> None:
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "something").write_text("x")
    (tmp_path / "empty").mkdir()
    (tmp_path / "dir.mcap").mkdir()
    (tmp_path / "a_file").write_text("x")
    for value in ("new_bag", "new/deeper/bag", "empty", "run.mcap", "new/run.mcap"):
        assert recording_path_problem(str(tmp_path / value)) == "", value
    refused = {
        "full": "is a directory that is not empty",
        "a_file": "is a file",
        "a_file/bag": "is a file",
        "a_file/run.mcap": "is a file",
        "dir.mcap": "is a directory; give a file path",
        "dir.mcap/": "a bag directory is named without .mcap",
    }
    for value, reason in refused.items():
        slash = "/" if value.endswith("/") else ""  # (a Path drops it)
        problem = recording_path_problem(str(tmp_path / value) + slash)
        assert problem.startswith("recording: ") and reason in problem, (value, problem)


def test_writer_refuses_a_directory_that_is_not_empty(tmp_path: Path) -> None:
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "old.mcap").write_text("x")
    with pytest.raises(OSError, match="not empty"):
        BackgroundRecorder(tmp_path / "used")
    assert [p.name for p in (tmp_path / "used").iterdir()] == ["old.mcap"]  # left alone


@pytest.mark.ros
def test_node_records_a_bag_directory(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    from rotor_sim_msgs.srv import Advance

    from rotor_sim_node.ros_node import RotorSimNode
    from tests.node.ros_helpers import spin_until

    bag = tmp_path / "node_bag"
    params = {
        "preset": "stiff-inplane-baseline",
        "azimuth_step_deg": 4.0,
        "air_loads": False,
        "control_mode": "external",
        "lockstep": True,
        "recording": str(bag),
    }
    sim_node = RotorSimNode(
        context=ros_context,
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
    )
    client = Node("bag_client", context=ros_context)
    executor.add_node(sim_node)
    executor.add_node(client)
    steps = 30
    try:
        from rotor_sim_msgs.msg import PitchControl

        pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
        service = client.create_client(Advance, "advance")
        assert spin_until(
            executor, lambda: service.service_is_ready() and pitch.get_subscription_count() > 0
        )
        pitch.publish(PitchControl(collective_rad=0.05))  # recorded as an accepted input
        future = service.call_async(Advance.Request(steps=steps))
        assert spin_until(executor, future.done, 30.0)
        assert future.result().success
        sim_node.close_recording()
        recording = sim_node.recording
        assert recording is not None and not recording.error, recording
        dt = sim_node.sim.dt
        offered = {e.topic_name: e.qos_profile for e in sim_node.publishers}
        offered["/pitch_controls"] = next(
            s.qos_profile for s in sim_node.subscriptions if s.topic_name == "/pitch_controls"
        )
    finally:
        sim_node.destroy_node()
        client.destroy_node()
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert reader.message_count == recording.written
        assert reader.end_time - 1 == round(steps * dt * 1e9)  # the last step's outputs
        recorded = {c.topic: _ext(c).offered_qos_profiles for c in reader.connections}
    for topic in ("/rotor_loads", "/blade_deflection", "/root_wrench", "/clock"):
        assert counts[topic] == steps, topic
    assert counts["/pitch_controls"] == 1
    for topic, (qos,) in recorded.items():  # the QoS the node offers (subscribes) with
        want = offered[topic]
        assert (qos.history.value, qos.depth) == (int(want.history), want.depth), topic
        assert qos.reliability.value == int(want.reliability), topic
        assert qos.durability.value == int(want.durability), topic
