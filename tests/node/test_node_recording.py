"""The node's MCAP recording (``recording:=FILE.mcap``), read back with rosbags' AnyReader.

In process (private Context, explicit executor): every published topic with its type, counts
from publish_every and the simulated time, log times equal to the headers' simulation time,
the loads in the file equal (==) to what a subscriber received, the accepted inputs recorded
and the refused ones not; a bad path refused at start, the parameter read-only. As its own
process, in air (the 1/rev absorber preset trimmed at its flight state, then flown at 1x): a
node killed with SIGKILL leaves a file rosbags reads (the writer process completes it), and so
does killing the node and its writer process together (the file then ends at the writer's last
flush); in both, every message the file holds, the last second's included, is identical field
by field to a resimulation of the recorded inputs.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import pytest
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader

from rotor_sim_node.ros_node import RotorSimNode
from tests.node.ros_helpers import spin_until
from tests.node.samples import assert_same_message

pytestmark = pytest.mark.ros

from rotor_sim_msgs.msg import AbsorberCommand, PitchControl, RotorLoads  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
RELIABLE = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
PUBLISH_EVERY = 3
DURATION_S = 1.5


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _read(path: Path) -> tuple[dict[str, str], list[tuple[str, int, Any]]]:
    with AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        records = [
            (c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()
        ]
    return types, records


def test_recording_holds_every_topic_stamped_with_simulation_time_and_the_loads_sent(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    path = tmp_path / "new" / "dir" / "run.mcap"  # the directories are created
    params = {
        "preset": "stiff-inplane-1rev-absorber",
        "azimuth_step_deg": 4.0,
        "air_loads": True,
        "control_mode": "external",
        "real_time_factor": 3.0,  # paced: the test's subscriber keeps up
        "publish_every": PUBLISH_EVERY,
        "duration_s": DURATION_S,
        "recording": str(path),
    }
    sim_node = RotorSimNode(
        context=ros_context,
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
    )
    client = Node("test_recording_client", context=ros_context)
    received: list[RotorLoads] = []
    client.create_subscription(RotorLoads, "rotor_loads", received.append, RELIABLE)
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    absorber = client.create_publisher(AbsorberCommand, "absorber_command", 10)
    executor.add_node(client)
    executor.add_node(sim_node)
    try:
        assert spin_until(
            executor,
            lambda: (
                pitch.get_subscription_count() > 0
                and absorber.get_subscription_count() > 0
                and bool(received)
            ),
        )
        good_pitch = PitchControl(collective_rad=math.radians(6.0))
        pitch.publish(good_pitch)
        pitch.publish(PitchControl(collective_rad=math.nan))  # refused: not recorded
        assert spin_until(executor, lambda: sim_node.counters.rejected["pitch_controls"] == 1)
        good_absorber = AbsorberCommand(natural_frequency_hz=6.5, damping_ratio=0.02)
        absorber.publish(good_absorber)
        assert spin_until(
            executor, lambda: sim_node.sim.inputs.absorber_damping_ratio == pytest.approx(0.02)
        )
        assert spin_until(executor, lambda: sim_node.finished, timeout_s=20.0)
        recording = sim_node.recording
        assert recording is not None and recording.closed  # closed at the end of duration_s
        assert not recording.error, recording.error
        steps = sim_node.counters.steps
        sent = recording.given
        assert recording.written == sent
    finally:
        sim_node.destroy_node()
        client.destroy_node()

    types, records = _read(path)
    assert types == {
        "/rotor_loads": "rotor_sim_msgs/msg/RotorLoads",
        "/absorber_state": "rotor_sim_msgs/msg/AbsorberState",
        "/blade_deflection": "rotor_sim_msgs/msg/BladeDeflection",
        "/root_wrench": "geometry_msgs/msg/WrenchStamped",
        "/load_harmonics": "rotor_sim_msgs/msg/LoadHarmonics",
        "/clock": "rosgraph_msgs/msg/Clock",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
        "/pitch_controls": "rotor_sim_msgs/msg/PitchControl",
        "/absorber_command": "rotor_sim_msgs/msg/AbsorberCommand",
    }
    assert len(records) == sent
    counts = Counter(topic for topic, _, _ in records)
    dt = sim_node.sim.dt
    assert steps == round(DURATION_S / dt)  # the duration flown, step by step
    per_step = steps // PUBLISH_EVERY
    for topic in ("/rotor_loads", "/absorber_state", "/blade_deflection", "/root_wrench"):
        assert counts[topic] == per_step, topic
    assert counts["/clock"] == per_step
    assert counts["/load_harmonics"] == steps // round(360.0 / 4.0)  # whole revolutions
    assert counts["/diagnostics"] >= 1
    assert counts["/pitch_controls"] == 1 and counts["/absorber_command"] == 1

    # log time = simulation time of the header (the clock's own time for /clock)
    last = -1
    for topic, log_ns, msg in records:
        assert log_ns >= last, "in log-time order"
        last = log_ns
        if topic == "/clock":
            assert log_ns == msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        elif topic in ("/pitch_controls", "/absorber_command"):
            pass  # an input: logged at the simulation time it was received, its header as sent
        else:
            assert log_ns == _stamp_ns(msg.header), topic
    stamps = sorted(log_ns for topic, log_ns, _ in records if topic == "/rotor_loads")
    expected = [round(k * PUBLISH_EVERY * dt * 1e9) for k in range(1, per_step + 1)]
    assert [abs(a - b) <= 1000 for a, b in zip(stamps, expected, strict=True)] == [True] * per_step

    # the inputs as received, the refused NaN not among them
    inputs = {topic: msg for topic, _, msg in records if topic.endswith(("_controls", "_command"))}
    assert_same_message(good_pitch, inputs["/pitch_controls"])
    assert_same_message(good_absorber, inputs["/absorber_command"])

    # the loads in the file are those a subscriber got, bit for bit
    in_file = {_stamp_ns(m.header): m for topic, _, m in records if topic == "/rotor_loads"}
    assert len(received) > per_step // 2
    for msg in received:
        assert_same_message(msg, in_file[_stamp_ns(msg.header)])


@pytest.mark.parametrize(
    "make_path, reason",
    [
        (lambda tmp: tmp, "is a directory"),
        (lambda tmp: tmp / "a_file" / "run.mcap", "is a file"),
        (lambda tmp: tmp / "a_file" / "deeper" / "run.mcap", "is a file"),
    ],
)
def test_bad_recording_path_refused_at_start_with_its_reason(
    ros_context: Context, tmp_path: Path, make_path: Any, reason: str
) -> None:
    (tmp_path / "a_file").write_text("not a directory")
    bad = str(make_path(tmp_path))
    with pytest.raises(InvalidParameterValueException, match=f"recording: .*{reason}"):
        RotorSimNode(
            context=ros_context,
            parameter_overrides=[
                Parameter("preset", value="stiff-inplane-baseline"),
                Parameter("azimuth_step_deg", value=4.0),
                Parameter("air_loads", value=False),
                Parameter("control_mode", value="external"),
                Parameter("recording", value=bad),
            ],
        )


def test_recording_is_read_only(ros_context: Context, tmp_path: Path) -> None:
    node = RotorSimNode(
        context=ros_context,
        parameter_overrides=[
            Parameter("preset", value="stiff-inplane-baseline"),
            Parameter("azimuth_step_deg", value=4.0),
            Parameter("air_loads", value=False),
            Parameter("control_mode", value="external"),
        ],
    )
    try:
        [result] = node.set_parameters([Parameter("recording", value=str(tmp_path / "x.mcap"))])
        assert not result.successful and "read-only" in result.reason
        assert node.recording is None
    finally:
        node.destroy_node()


# --- SIGKILL, the node as its own process -------------------------------------------------------
def _start_node(path: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}
    env.setdefault("ROS_LOG_DIR", str(REPO / "build" / "ros_log"))
    args = [
        "--ros-args",
        "-p", "preset:=stiff-inplane-1rev-absorber",
        "-p", "azimuth_step_deg:=4.0",
        "-p", "air_loads:=true",  # in air: trimmed at the preset's flight state, then flown
        "-p", "control_mode:=trim",
        "-p", "real_time_factor:=1.0",
        "-p", f"recording:={path}",
    ]  # fmt: skip
    return subprocess.Popen(
        [sys.executable, "-m", "rotor_sim_node.ros_node", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,  # its own process group: the node and its writer process
    )


def _run_then_kill(path: Path, *, whole_group: bool) -> float:
    """Start the node, let it fly ~2.5 s at 1x, SIGKILL it (and its writer process if
    ``whole_group``); return the wall time flown (s), about the simulated time at the kill."""
    process = _start_node(path)
    try:
        assert process.stdout is not None
        seen = []
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            line = process.stdout.readline()
            seen.append(line)
            if "stepping stiff-inplane-1rev-absorber" in line or not line:
                break
        assert "recording to" in seen[-1], "".join(seen)
        started = time.monotonic()
        time.sleep(2.5)
        if whole_group:
            os.killpg(process.pid, signal.SIGKILL)
        else:
            process.send_signal(signal.SIGKILL)
        flown = time.monotonic() - started
        process.wait(10)
        assert process.returncode == -signal.SIGKILL
        return flown
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(10)
        if process.stdout is not None:
            process.stdout.close()


def _clock_times_s(path: Path) -> list[float]:
    _, records = _read(path)
    by_topic: dict[str, list[int]] = defaultdict(list)
    for topic, log_ns, _ in records:
        by_topic[topic].append(log_ns)
    assert {"/rotor_loads", "/blade_deflection", "/root_wrench", "/clock"} <= by_topic.keys()
    return [1e-9 * t for t in by_topic["/clock"]]


def _summary_written(path: Path) -> bool:
    from mcap.reader import make_reader

    try:
        with path.open("rb") as stream:
            return make_reader(stream).get_summary() is not None
    except Exception:
        return False


def _check_resimulated(path: Path) -> None:
    """Every message the file holds, the last second's included, compared field by field with
    a resimulation of its recorded inputs (`rotor_sim_node.resimulate`): identical, none
    missing or extra; what rosbags reads of each output topic is what was compared. The file
    is never truncated: between flushes the recorder leaves it ending in a footer."""
    from rotor_sim_node.resimulate import resimulate

    report = resimulate(path)
    assert report.matches, report.to_json()
    assert report.truncated_at_s is None
    _, records = _read(path)
    counts = Counter(topic.lstrip("/") for topic, _, _ in records)
    end_s = max(1e-9 * log_ns for _, log_ns, _ in records)
    last_second = Counter(
        topic.lstrip("/") for topic, log_ns, _ in records if 1e-9 * log_ns >= end_s - 1.0
    )
    for topic in ("rotor_loads", "absorber_state", "blade_deflection", "root_wrench", "clock"):
        deviation = report.topics[topic]
        assert deviation.compared == deviation.identical == counts[topic], topic
        assert deviation.missing == deviation.extra == 0, topic
        assert last_second[topic] > 0, topic
    trims = [msg for topic, _, msg in records if topic == "/trim_state"]
    assert trims and trims[-1].converged  # it flew trimmed, in air


def test_node_killed_with_sigkill_leaves_a_complete_recording(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    flown = _run_then_kill(path, whole_group=False)
    # the writer process reads the rest of the pipe, writes the summary and exits
    end = time.monotonic() + 15.0
    while not _summary_written(path) and time.monotonic() < end:
        time.sleep(0.1)
    assert _summary_written(path)
    clock = _clock_times_s(path)
    flown_s = clock[-1] - clock[0]  # after the start-up trim
    assert flown_s >= flown - 0.3, (flown_s, flown)  # all but the last tick's batch
    assert flown_s <= flown + 0.3
    _check_resimulated(path)


def test_node_and_writer_killed_together_leave_a_recording_up_to_the_last_flush(
    tmp_path: Path,
) -> None:
    path = tmp_path / "group_killed.mcap"
    flown = _run_then_kill(path, whole_group=True)
    assert not _summary_written(path)  # no summary: rosbags scans the chunks
    clock = _clock_times_s(path)
    flown_s = clock[-1] - clock[0]  # after the start-up trim
    assert flown_s >= flown - 1.0, (flown_s, flown)  # flushed every 0.5 s
    assert flown_s <= flown + 0.3
    _check_resimulated(path)
