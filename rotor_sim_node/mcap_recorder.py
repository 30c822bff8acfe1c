"""A rosbag2-compatible MCAP writer for ROS 2 messages.

Files carry profile ``ros2``, ``ros2msg`` schemas (the text rosbag2 writes, see
:func:`rotor_sim_node.interfaces.ros2msg_schema`) and CDR messages serialized by rclpy itself,
so ``ros2 bag``, the ``rosbags`` library and Foxglove read them. Every message is stamped with
the caller's time in nanoseconds, simulation time in rotor-sim: never the wall clock, so that a
recording of the same run is the same file.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message

from rotor_sim_node.interfaces import ros2msg_schema, type_name_of


class McapRecorder:
    """Write ROS 2 messages to an MCAP file, one channel per topic.

    Parameters
    ----------
    output : str, Path or binary file object
        Where to write. A path is opened (and closed by :meth:`finish`).
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Chunk size in bytes; a chunk is closed (and so survives a crash) when it fills.

    Use as a context manager, or call :meth:`finish` to write the summary and footer.
    """

    def __init__(
        self,
        output: str | Path | IO[bytes],
        *,
        compression: str = "zstd",
        chunk_size: int = 1024 * 1024,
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
        self._owned: IO[bytes] | None = None
        if isinstance(output, str | Path):
            self._owned = open(output, "wb")  # closed in finish()
            stream: IO[bytes] = self._owned
        else:
            stream = output
        self._writer = Writer(stream, chunk_size=chunk_size, compression=compressions[compression])
        self._writer.start(profile="ros2", library="rotor-sim")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._sequence: dict[str, int] = {}
        self._finished = False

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
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=schema_id
        )
        self._channels[topic] = (channel_id, type_name)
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
        if self._finished:
            raise RuntimeError("the recording is finished; open a new McapRecorder")
        if log_time_ns < 0:
            raise ValueError(f"log_time_ns must be >= 0, got {log_time_ns}")
        channel_id = self._channel(topic, type_name_of(message))
        sequence = self._sequence[topic]
        self._sequence[topic] = sequence + 1
        self._writer.add_message(
            channel_id=channel_id,
            log_time=int(log_time_ns),
            publish_time=int(log_time_ns),
            data=serialize_message(message),
            sequence=sequence,
        )

    def finish(self) -> None:
        """Write the summary and footer and close a file opened by this recorder."""
        if self._finished:
            return
        self._finished = True
        self._writer.finish()
        if self._owned is not None:
            self._owned.close()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.finish()
