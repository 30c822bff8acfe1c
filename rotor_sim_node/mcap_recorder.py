"""A rosbag2-compatible MCAP writer for ROS 2 messages: a bare ``.mcap`` file or a rosbag2 bag
directory.

Files carry profile ``ros2``, ``ros2msg`` schemas (the text rosbag2 writes, see
:func:`rotor_sim_node.interfaces.ros2msg_schema`) and CDR messages serialized by rclpy itself,
so ``ros2 bag``, the ``rosbags`` library and Foxglove read them. Every message is stamped with
the caller's time in nanoseconds, simulation time in rotor-sim: never the wall clock, so that a
recording of the same run is the same file.

rosbag2 metadata, as Jazzy's rosbag2 (metadata version 9) writes it: each channel carries
``offered_qos_profiles`` (the topic's QoS list as a YAML string, policies by name:
``keep_last``, ``reliable``, ...; durations as ``sec``/``nsec``) and ``topic_type_hash`` (the
REP-2011 ``RIHS01_...`` hash from the type's installed description, '' if none is found); the
finished file holds a ``rosbag2`` metadata record with ``serialized_metadata``, the bag's
metadata. :meth:`McapRecorder.bag` writes a bag directory instead of a bare file: ``NAME/``
holding ``NAME_0.mcap`` and ``metadata.yaml`` (``rosbag2_bagfile_information``: version 9,
storage ``mcap``, start and duration of the log times (ns), message counts per topic, each
topic's type, ``cdr`` and its QoS list, the file), which ``ros2 bag play NAME`` and
``ros2 bag info NAME`` read. The QoS of a topic is the one given for it (``qos``), else
`DEFAULT_QOS`; it is recorded as the publisher was created (a zero duration stays 0,
"unspecified"), not as DDS discovery would report it.

Crash safety (a path as output): everything written reaches the file at :meth:`McapRecorder.flush`,
which the recorder also calls itself whenever a chunk's worth of messages (``chunk_size``) is
buffered, and each time the file is left ending in a Data End record and a Footer with no
summary (``summary_start`` 0), so the file on disk is a complete MCAP file between flushes: a
process killed with SIGKILL leaves every chunk flushed before the kill readable, by ``rosbags``'
``AnyReader`` (which then scans the data section; it needs the messages in log-time order, as
a recording stamped with a running simulation time is) and by ``mcap``'s readers. The next
write overwrites that trailer; :meth:`McapRecorder.finish` writes the full summary (chunk
indexes, statistics) and footer in its place. Each flush is one ``pwrite`` of the new data and
the trailer together: a SIGKILL that lands inside that system call (a write is short only if a
fatal signal arrives between its pages) leaves a file without a valid end, the one window in
which the recovery fails. A bag directory's ``metadata.yaml`` is rewritten (a new file renamed
over the old) after every flush, so that after a SIGKILL it lists what the file holds (but for a
kill between the two writes, when it lags by the last flush) and ``ros2 bag play`` still plays
the bag (rosbag2's MCAP reader scans a file without summary).

"""

from __future__ import annotations

import copy
import json
import os
import struct
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import yaml
from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message

from rotor_sim_node.interfaces import _prefixes, _split_type_name, ros2msg_schema, type_name_of

MCAP_MAGIC = b"\x89MCAP0\r\n"
NO_SUMMARY_TRAILER = (
    struct.pack("<BQI", Opcode.DATA_END, 4, 0)  # data section CRC 0: not computed
    + struct.pack("<BQQQI", Opcode.FOOTER, 20, 0, 0, 0)  # no summary, no summary offsets
    + MCAP_MAGIC
)
"""What ends the file between flushes: Data End, a Footer without summary, the magic."""

ROSBAG2_VERSION = 9
"""The rosbag2 metadata version Jazzy's rosbag2 writes (QoS policies by name, per topic a
list in ``metadata.yaml``, a YAML string in the MCAP channel)."""
ROS_DISTRO = "jazzy"
"""The ``ros_distro`` of the metadata: rotor-sim's messages are built against ROS 2 Jazzy."""
METADATA_FILE = "metadata.yaml"
CUSTOM_DATA = {"log_time": "simulation time, ns since the start of the simulation"}
"""rosbag2 ``custom_data``: what the log times are (``starting_time`` is not a wall-clock
date)."""
_MESSAGE_RECORD_BYTES = 31
"""A Message record's bytes besides its data (opcode, length, channel, sequence, two times)."""
_INFINITE_NS = 9_223_372_036_854_775_807
_QOS_FIELDS = (
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
)
_POLICIES = {
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown", "best_available"),
    "liveliness": (
        "system_default",
        "automatic",
        "manual_by_node",
        "manual_by_topic",
        "unknown",
        "best_available",
    ),
}
"""rmw's names of the QoS policies (``rmw_qos_*_policy_to_str``), as rosbag2 version 9 writes
them, indexed by the rmw enum value."""

DEFAULT_QOS: dict[str, Any] = {
    "history": "keep_last",
    "depth": 10,
    "reliability": "reliable",
    "durability": "volatile",
    "deadline": {"sec": 0, "nsec": 0},
    "lifespan": {"sec": 0, "nsec": 0},
    "liveliness": "system_default",
    "liveliness_lease_duration": {"sec": 0, "nsec": 0},
    "avoid_ros_namespace_conventions": False,
}
"""The QoS recorded for a topic none was given for: rclpy's default profile
(``rclpy.qos.qos_profile_default``, what ``create_publisher(T, topic, 10)`` offers): keep last
10, reliable, volatile, the rest unspecified."""


def _duration_entry(value: Any, name: str) -> dict[str, int]:
    """``{"sec", "nsec"}`` of an rclpy Duration (``nanoseconds``), an int of ns, or a dict."""
    if isinstance(value, Mapping):
        sec, nsec = value.get("sec"), value.get("nsec")
        if not (isinstance(sec, int) and isinstance(nsec, int) and sec >= 0 and nsec >= 0):
            raise ValueError(f"QoS {name}: needs non-negative integers sec and nsec, got {value!r}")
        return {"sec": sec, "nsec": nsec}
    ns = getattr(value, "nanoseconds", value)
    if isinstance(ns, bool) or not isinstance(ns, int) or ns < 0:
        raise ValueError(f"QoS {name}: not a duration (ns >= 0), got {value!r}")
    ns = min(ns, _INFINITE_NS)  # rmw's infinite: 9223372036 s 854775807 ns
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _policy_entry(value: Any, name: str) -> str:
    """An rmw policy name from an rclpy policy enum, its int value or its name."""
    names = _POLICIES[name]
    if isinstance(value, str):
        key = value.lower()
    elif isinstance(value, int) and not isinstance(value, bool) and 0 <= value < len(names):
        key = names[value]  # an rclpy enum (IntEnum) is an int of the rmw value
    else:
        key = ""
    if key not in names:
        raise ValueError(f"QoS {name}: must be one of {', '.join(names)}, got {value!r}")
    return key


def qos_entry(profile: Any) -> dict[str, Any]:
    """One rosbag2 (version 9) QoS entry from an ``rclpy.qos.QoSProfile`` or a mapping with
    the same keys (policies as names, enums or ints; durations as rclpy Durations, ns, or
    ``{"sec", "nsec"}``). Raises ValueError naming the field."""
    get = profile.get if isinstance(profile, Mapping) else lambda key: getattr(profile, key, None)
    missing = [key for key in _QOS_FIELDS if get(key) is None]
    if missing:
        raise ValueError(f"QoS profile {profile!r} lacks {', '.join(missing)}")
    depth = get("depth")
    if isinstance(depth, bool) or not isinstance(depth, int) or depth < 0:
        raise ValueError(f"QoS depth: must be an integer >= 0, got {depth!r}")
    return {
        "history": _policy_entry(get("history"), "history"),
        "depth": depth,
        "reliability": _policy_entry(get("reliability"), "reliability"),
        "durability": _policy_entry(get("durability"), "durability"),
        "deadline": _duration_entry(get("deadline"), "deadline"),
        "lifespan": _duration_entry(get("lifespan"), "lifespan"),
        "liveliness": _policy_entry(get("liveliness"), "liveliness"),
        "liveliness_lease_duration": _duration_entry(
            get("liveliness_lease_duration"), "liveliness_lease_duration"
        ),
        "avoid_ros_namespace_conventions": bool(get("avoid_ros_namespace_conventions")),
    }


def offered_qos_profiles(spec: Any) -> list[dict[str, Any]]:
    """A topic's QoS list (rosbag2 ``offered_qos_profiles``, one entry per publisher) from
    ``spec``: None (`DEFAULT_QOS`), one profile (`qos_entry`) or a sequence of them."""
    if spec is None:
        return [copy.deepcopy(DEFAULT_QOS)]
    if isinstance(spec, Sequence) and not isinstance(spec, str | bytes):
        return [qos_entry(item) for item in spec]
    return [qos_entry(spec)]


def qos_yaml(profiles: list[dict[str, Any]]) -> str:
    """The channel metadata ``offered_qos_profiles``: the list as a YAML block sequence, as
    rosbag2 dumps it."""
    return _dump_yaml(profiles) if profiles else ""


@cache
def type_description_hash(type_name: str) -> str:
    """The REP-2011 type hash (``RIHS01_<sha256>``) of ``pkg/msg/Name``, read from the type
    description that rosidl installs beside the ``.msg`` (``share/pkg/msg/Name.json``, the
    hash rcl reports for the type); '' if not found."""
    package, name = _split_type_name(type_name)
    full = f"{package}/msg/{name}"
    for prefix in _prefixes():
        path = prefix / "share" / package / "msg" / f"{name}.json"
        try:
            hashes = json.loads(path.read_text())["type_hashes"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        for entry in hashes:
            if isinstance(entry, dict) and entry.get("type_name") == full:
                return str(entry.get("hash_string", ""))
    return ""


_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's: 5x faster


def _dump_yaml(data: Any) -> str:
    """Block-style YAML, keys in the order given (as rosbag2 writes its metadata); a copy
    through JSON first, so that shared objects are written out, not as YAML aliases."""
    plain = json.loads(json.dumps(data))
    text = yaml.dump(
        plain, Dumper=_DUMPER, sort_keys=False, default_flow_style=False, allow_unicode=True
    )
    return str(text)


def _ns_entry(ns: int) -> dict[str, int]:
    return {"nanoseconds": ns}


class _TrailerFile:
    """A write-only stream over a file that keeps the file a complete MCAP file.

    ``write`` buffers; ``flush`` writes the buffer and `NO_SUMMARY_TRAILER` at the end of the
    data written so far, in one ``pwrite`` (the next flush overwrites the trailer). After
    ``finishing()`` the trailer is left off: the writer's own summary and footer end the file.
    """

    AUTO_FLUSH_BYTES = 64 * 1024

    def __init__(self, path: str | Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self._position = 0  # bytes of MCAP data on the file (the trailer not counted)
        self._buffer = bytearray()
        self._trailer = True

    def write(self, data: bytes | bytearray | memoryview) -> int:
        self._buffer += data
        if len(self._buffer) >= self.AUTO_FLUSH_BYTES:
            self.flush()
        return len(data)

    def tell(self) -> int:
        return self._position + len(self._buffer)

    def flush(self) -> None:
        data = bytes(self._buffer) + (NO_SUMMARY_TRAILER if self._trailer else b"")
        done = 0
        while done < len(data):  # a short write (a signal between pages): write the rest
            done += os.pwrite(self._fd, data[done:], self._position + done)
        self._position += len(self._buffer)
        self._buffer.clear()

    def finishing(self) -> None:
        self._trailer = False

    def close(self) -> None:
        if self._fd < 0:
            return
        self.flush()
        if not self._trailer:
            os.ftruncate(self._fd, self._position)
        os.close(self._fd)
        self._fd = -1


class McapRecorder:
    """Write ROS 2 messages to an MCAP file, one channel per topic; :meth:`bag` for a rosbag2
    bag directory.

    Parameters
    ----------
    output : str, Path or binary file object
        Where to write. A path is opened (and closed by :meth:`finish`).
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Bytes of messages in a chunk (about); a chunk is closed (and so survives a crash) when
        it fills, or at :meth:`flush`.
    qos : mapping of topic name to QoS, optional
        The QoS each topic was offered with (the channel's ``offered_qos_profiles``): an
        ``rclpy.qos.QoSProfile``, a mapping of the same keys, or a list of them (one per
        publisher); see `qos_entry`. A topic not in it gets `DEFAULT_QOS`.

    Use as a context manager, or call :meth:`finish` to write the summary and footer. With a
    path as output the file stays readable after a crash up to the last flush (module
    docstring).
    """

    def __init__(
        self,
        output: str | Path | IO[bytes],
        *,
        compression: str = "zstd",
        chunk_size: int = 1024 * 1024,
        qos: Mapping[str, Any] | None = None,
    ) -> None:
        compressions = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        if compression not in compressions:
            raise ValueError(
                f"compression must be one of {sorted(compressions)}, not {compression!r}"
            )
        self._qos = {topic: offered_qos_profiles(spec) for topic, spec in (qos or {}).items()}
        self._owned: _TrailerFile | None = None
        stream: Any
        if isinstance(output, str | Path):
            self._owned = _TrailerFile(output)  # closed in finish()
            stream = self._owned
            self.file_name = Path(output).name
        else:
            stream = output
            self.file_name = str(getattr(output, "name", ""))
        self.bag_directory: Path | None = None
        """The bag directory (:meth:`bag`), None for a bare file."""
        # The recorder closes chunks itself (``_unflushed`` bytes), so that every change of
        # the file passes through flush() and metadata.yaml follows it.
        self._chunk_size = chunk_size
        self._unflushed = 0
        self._writer = Writer(stream, chunk_size=1 << 62, compression=compressions[compression])
        self._writer.start(profile="ros2", library="rotor-sim")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._topics: dict[str, tuple[str, list[dict[str, Any]]]] = {}
        self._sequence: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns = 0
        self._finished = False

    @classmethod
    def bag(cls, directory: str | Path, **options: Any) -> McapRecorder:
        """A recorder writing the rosbag2 bag directory ``directory`` (created with its
        parents; it must not exist or be empty): ``<name>_0.mcap`` inside and
        ``metadata.yaml``, written now and after every flush (module docstring). ``options``
        as for the constructor. Raises OSError if the directory cannot be made or is not empty.
        """
        path = Path(directory)
        path.mkdir(parents=True, exist_ok=True)
        if any(path.iterdir()):
            raise OSError(f"{str(path)!r} is not empty: a bag directory must be new or empty")
        recorder = cls(path / f"{path.name}_0.mcap", **options)
        recorder.bag_directory = path
        recorder._write_bag_metadata()
        return recorder

    def declare_topic(self, topic: str, type_name: str, qos: Any = None) -> None:
        """Make the channel of ``topic`` (``pkg/msg/Name``) with its QoS (as a value of the
        constructor's ``qos``; None: the constructor's for the topic, else `DEFAULT_QOS`)
        before its first message. Raises ValueError for a topic already carrying another
        type."""
        if qos is not None and topic not in self._channels:
            self._qos[topic] = offered_qos_profiles(qos)
        self._channel(topic, type_name)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record ``name`` with the text pairs ``data`` (e.g. the node's run
        description, `rotor_sim_node.resimulate.run_metadata`)."""
        self._writer.add_metadata(name, dict(data))

    def _channel(self, topic: str, type_name: str) -> int:
        known = self._channels.get(topic)
        if known is not None:
            if known[1] != type_name:
                raise ValueError(
                    f"topic {topic!r} already carries {known[1]}, cannot also carry {type_name}"
                )
            return known[0]
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=ros2msg_schema(type_name).encode()
            )
            self._schemas[type_name] = schema_id
        profiles = self._qos.get(topic) or offered_qos_profiles(None)
        channel_id = self._writer.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={
                "offered_qos_profiles": qos_yaml(profiles),
                "topic_type_hash": type_description_hash(type_name),
            },
        )
        self._channels[topic] = (channel_id, type_name)
        self._topics[topic] = (type_name, profiles)
        self._sequence[topic] = 0
        return channel_id

    def write(self, topic: str, message: Any, log_time_ns: int) -> None:
        """Append one message.

        Parameters
        ----------
        topic : str
            ROS topic name, e.g. ``/rotor/loads``.
        message : ROS 2 message instance
        log_time_ns : int
            Time stamp of the record (ns), simulation time; also used as publish time.
        """
        self.write_serialized(topic, type_name_of(message), serialize_message(message), log_time_ns)

    def write_serialized(self, topic: str, type_name: str, data: bytes, log_time_ns: int) -> None:
        """Append one message already serialized (CDR, as ``rclpy.serialization`` gives it).

        Parameters
        ----------
        topic : str
            ROS topic name.
        type_name : str
            ``pkg/msg/Name`` of the message (the channel's schema).
        data : bytes
            The CDR bytes, encapsulation header included.
        log_time_ns : int
            Time stamp of the record (ns), simulation time; also used as publish time.
        """
        if self._finished:
            raise RuntimeError("the recording is finished; open a new McapRecorder")
        if log_time_ns < 0:
            raise ValueError(f"log_time_ns must be >= 0, got {log_time_ns}")
        channel_id = self._channel(topic, type_name)
        sequence = self._sequence[topic]
        self._sequence[topic] = sequence + 1
        t = int(log_time_ns)
        self._writer.add_message(
            channel_id=channel_id, log_time=t, publish_time=t, data=data, sequence=sequence
        )
        if self._first_ns is None or t < self._first_ns:
            self._first_ns = t
        self._last_ns = max(self._last_ns, t)
        self._unflushed += len(data) + _MESSAGE_RECORD_BYTES
        if self._unflushed >= self._chunk_size:
            self.flush()

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self._sequence.values())

    def metadata(self) -> dict[str, Any]:
        """The rosbag2 bag metadata of what is written so far (``rosbag2_bagfile_information``,
        version `ROSBAG2_VERSION`): log-time start and duration (ns), counts, the topics with
        their types and QoS lists, the file."""
        start = self._first_ns if self._first_ns is not None else 0
        duration = self._last_ns - start if self._first_ns is not None else 0
        count = self.message_count
        return {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": _ns_entry(duration),
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": topic,
                        "type": type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": profiles,
                        "type_description_hash": type_description_hash(type_name),
                    },
                    "message_count": self._sequence[topic],
                }
                for topic, (type_name, profiles) in self._topics.items()
            ],
            # rosbag2-level (file or message) compression: none; the chunks are compressed
            # inside the MCAP storage, as rosbag2's own mcap presets do
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [
                {
                    "path": self.file_name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": _ns_entry(duration),
                    "message_count": count,
                }
            ],
            "custom_data": dict(CUSTOM_DATA),
            "ros_distro": ROS_DISTRO,
        }

    def _write_bag_metadata(self) -> None:
        if self.bag_directory is None:
            return
        text = _dump_yaml({"rosbag2_bagfile_information": self.metadata()})
        final = self.bag_directory / METADATA_FILE
        temporary = self.bag_directory / f".{METADATA_FILE}.tmp"
        temporary.write_text(text)
        os.replace(temporary, final)  # a reader sees the old file or the new one

    def flush(self) -> None:
        """Close the chunk in progress and write everything so far; with a path as output the
        file is then a complete MCAP file without summary, and a bag's metadata.yaml lists it
        (module docstring)."""
        if self._finished:
            return
        self._writer.flush()
        self._unflushed = 0
        self._write_bag_metadata()

    def finish(self) -> None:
        """Write the ``rosbag2`` metadata record, the summary and footer, close a file opened
        by this recorder, and write a bag's final metadata.yaml."""
        if self._finished:
            return
        self._writer.flush()
        self._writer.add_metadata("rosbag2", {"serialized_metadata": _dump_yaml(self.metadata())})
        self._finished = True
        if self._owned is not None:
            self._owned.finishing()
        try:
            self._writer.finish()
        finally:
            if self._owned is not None:
                self._owned.close()
        self._write_bag_metadata()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.finish()
