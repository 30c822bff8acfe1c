"""Every rotor_sim_msgs type written to MCAP (profile ros2) reads back equal with rosbags."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from rotor_sim_node.interfaces import ROTOR_SIM_MESSAGE_TYPES, ros2msg_schema
from rotor_sim_node.mcap_recorder import McapRecorder
from tests.node.samples import assert_same_message, sample_message


def _topic(type_name: str) -> str:
    return "/test/" + type_name.rsplit("/", 1)[1].lower()


def test_every_message_type_round_trips_through_mcap_and_rosbags(tmp_path: Path) -> None:
    path = tmp_path / "all_types.mcap"
    sent = {}
    with McapRecorder(path) as recorder:
        for index, type_name in enumerate(ROTOR_SIM_MESSAGE_TYPES):
            for k in range(3):
                message = sample_message(type_name, seed=100 * index + k)
                stamp_ns = 1_000_000_000 * k + 250_000 * index  # simulation time
                recorder.write(_topic(type_name), message, stamp_ns)
                sent[(type_name, stamp_ns)] = message

    # The independent reader: rosbags, with only the schemas found in the file.
    got = {}
    with AnyReader([path]) as reader:
        assert {c.msgtype for c in reader.connections} == set(ROTOR_SIM_MESSAGE_TYPES)
        for connection, timestamp, raw in reader.messages():
            assert connection.topic == _topic(connection.msgtype)
            got[(connection.msgtype, timestamp)] = reader.deserialize(raw, connection.msgtype)
    assert got.keys() == sent.keys()
    for key, message in sent.items():
        assert_same_message(message, got[key])


def test_file_is_rosbag2_style(tmp_path: Path) -> None:
    path = tmp_path / "one.mcap"
    with McapRecorder(path) as recorder:
        recorder.write("/loads", sample_message("rotor_sim_msgs/msg/RotorLoads"), 42)
    with path.open("rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2"
    assert summary is not None
    (schema,) = summary.schemas.values()
    (channel,) = summary.channels.values()
    assert (schema.name, schema.encoding) == ("rotor_sim_msgs/msg/RotorLoads", "ros2msg")
    assert channel.message_encoding == "cdr"
    text = schema.data.decode()
    # rosbag2 writes dependencies as "MSG: pkg/Name", without "/msg/"
    assert "\nMSG: std_msgs/Header\n" in text
    assert "\nMSG: builtin_interfaces/Time\n" in text
    assert "/msg/" not in text


def test_schema_lists_each_dependency_once_after_the_main_definition() -> None:
    text = ros2msg_schema("rotor_sim_msgs/msg/BladeDeflection")
    blocks = text.split("=" * 80 + "\n")
    assert blocks[0].lstrip().startswith("#")  # the main .msg file, comments kept
    assert [b.splitlines()[0] for b in blocks[1:]] == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
    ]
