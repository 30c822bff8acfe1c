"""A rosbag2-compatible MCAP writer for ROS 2 messages.

Files carry profile ``ros2``, ``ros2msg`` schemas (the text rosbag2 writes, see
:func:`rotor_sim_node.interfaces.ros2msg_schema`) and CDR messages serialized by rclpy itself,
so ``ros2 bag``, the ``rosbags`` library and Foxglove read them. Every message is stamped with
the caller's time in nanoseconds, simulation time in rotor-sim: never the wall clock, so that a
recording of the same run is the same file.

Crash safety (a path as output): everything written reaches the file at :meth:`McapRecorder.flush`
(or when 64 KiB are buffered), and each time the file is left ending in a Data End record and
a Footer with no summary (``summary_start`` 0), so the file on disk is a complete MCAP file
between flushes: a process killed with SIGKILL leaves every chunk flushed before the kill
readable, by ``rosbags``' ``AnyReader`` (which then scans the data section; it needs the
messages in log-time order, as a recording stamped with a running simulation time is) and by
``mcap``'s readers. The next write overwrites that trailer; :meth:`McapRecorder.finish` writes
the full summary (chunk indexes, statistics) and footer in its place. Each flush is one
``pwrite`` of the new data and the trailer together: a SIGKILL that lands inside that system
call (a write is short only if a fatal signal arrives between its pages) leaves a file
without a valid end, the one window in which the recovery fails.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.opcode import Opcode
from mcap.writer import CompressionType, Writer
from rclpy.serialization import serialize_message

from rotor_sim_node.interfaces import ros2msg_schema, type_name_of

MCAP_MAGIC = b"\x89MCAP0\r\n"
NO_SUMMARY_TRAILER = (
    struct.pack("<BQI", Opcode.DATA_END, 4, 0)  # data section CRC 0: not computed
    + struct.pack("<BQQQI", Opcode.FOOTER, 20, 0, 0, 0)  # no summary, no summary offsets
    + MCAP_MAGIC
)
"""What ends the file between flushes: Data End, a Footer without summary, the magic."""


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
    """Write ROS 2 messages to an MCAP file, one channel per topic.

    Parameters
    ----------
    output : str, Path or binary file object
        Where to write. A path is opened (and closed by :meth:`finish`).
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    chunk_size : int
        Chunk size in bytes; a chunk is closed (and so survives a crash) when it fills, or at
        :meth:`flush`.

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
        self._owned: _TrailerFile | None = None
        stream: Any
        if isinstance(output, str | Path):
            self._owned = _TrailerFile(output)  # closed in finish()
            stream = self._owned
        else:
            stream = output
        self._writer = Writer(stream, chunk_size=chunk_size, compression=compressions[compression])
        self._writer.start(profile="ros2", library="rotor-sim")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._sequence: dict[str, int] = {}
        self._finished = False

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record ``name`` with the text pairs ``data`` (e.g. the run's description)."""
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
        self._writer.add_message(
            channel_id=channel_id,
            log_time=int(log_time_ns),
            publish_time=int(log_time_ns),
            data=data,
            sequence=sequence,
        )

    def flush(self) -> None:
        """Close the chunk in progress and write everything so far; with a path as output the
        file is then a complete MCAP file without summary (module docstring)."""
        if self._finished:
            return
        self._writer.flush()

    def finish(self) -> None:
        """Write the summary and footer and close a file opened by this recorder."""
        if self._finished:
            return
        self._finished = True
        if self._owned is not None:
            self._owned.finishing()
        try:
            self._writer.finish()
        finally:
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
