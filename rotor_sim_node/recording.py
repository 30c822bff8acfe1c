"""The node's MCAP recording, off the stepping thread and out of its process.

Forms of the ``recording`` value: a path ending in ``.mcap`` (any case) is one bare MCAP file
(its directory is created if missing; an existing file is overwritten); any other path is a
rosbag2 bag directory (`rotor_sim_node.mcap_recorder.McapRecorder.bag`), which must not exist
yet or be an empty directory (rosbag2 does not write into an existing bag): ``NAME/NAME_0.mcap``
and ``NAME/metadata.yaml``, rewritten after every flush and at the end: the layout ``ros2 bag
play NAME`` reads, also after a SIGKILL. Each topic's channel carries the QoS it was offered with
(``qos`` of :class:`BackgroundRecorder`, else `rotor_sim_node.mcap_recorder.DEFAULT_QOS`).

Hot path: the node serializes each message it publishes once
(``rclpy.serialization.serialize_message``), publishes those bytes (``Publisher.publish`` takes
serialized messages) and gives the same bytes to :class:`BackgroundRecorder`, which frames
them into a batch (a few hundred ns a message). Once per tick the batch goes to a queue; a
feeder thread writes the queue into a pipe (``os.write`` releases the GIL) to a writer process
(``python -m rotor_sim_node.recording``), which builds the MCAP file
(`rotor_sim_node.mcap_recorder.McapRecorder`: chunks, compression, indexes) on the other core.
So recording costs the step a queue put per tick and no GIL time for the MCAP encoding
(measured in a thread of the node's own process, the encoding slowed the step by 20-35 %).

Crash safety: the writer process flushes every ``flush_interval_s`` (wall clock); each flush
leaves the file a complete MCAP file without summary (see `rotor_sim_node.mcap_recorder`). If
the node is killed (SIGKILL), the writer reads the end of the pipe, writes what it got and
the summary, and exits: the file loses only the node's last unsent batch (one tick, <= 20 ms).
If both are killed at once (the process group), the file reads up to the writer's last flush.
The writer ignores SIGINT and SIGTERM (a Ctrl-C reaches the whole process group): it stops when
the pipe closes, so the node's clean shutdown still gets its last messages in.
"""

from __future__ import annotations

import json
import os
import queue
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rclpy.serialization import serialize_message

from rotor_sim_node.interfaces import type_name_of
from rotor_sim_node.mcap_recorder import offered_qos_profiles
from rotor_sim_node.paths import directory_problem

FLUSH_INTERVAL_S = 0.5
"""Wall-clock seconds between flushes of the recording to the file."""
WRITER_MODULE = "rotor_sim_node.recording"

# Frames on the pipe: a kind byte, then
#   CHANNEL: u16 channel id, u16 topic length, u16 type length, u32 QoS length, topic, type,
#            QoS (the offered_qos_profiles list as JSON) (utf-8)
#   MESSAGE: u16 channel id, u64 log time (ns), u32 data length, data
_CHANNEL = 1
_MESSAGE = 2
_CHANNEL_HEAD = struct.Struct("<BHHHI")
_MESSAGE_HEAD = struct.Struct("<BHQI")
_STOP = object()


def is_bag_path(value: str | Path) -> bool:
    """Whether a ``recording`` value names a rosbag2 bag directory (module docstring): every
    path but one ending in ``.mcap`` (any case), the single-file form."""
    text = str(value)
    return text.endswith(("/", os.sep)) or not Path(text).name.lower().endswith(".mcap")


def recording_path_problem(value: Any) -> str:
    """Why ``value`` cannot be the ``recording`` parameter ('' if fine): empty (no
    recording); ``NAME.mcap``, a file path whose directory exists and is writable, or can be
    created; or ``NAME`` (no ``.mcap``), a bag directory that does not exist and can be
    created, or an empty writable directory (module docstring)."""
    if not isinstance(value, str):
        return f"recording: must be a path (string), got {value!r}"
    if not value:
        return ""
    path = Path(value).expanduser()
    if is_bag_path(value):
        if path.name.lower().endswith(".mcap"):
            return (
                f"recording: {value!r}: a bag directory is named without .mcap; give "
                "NAME.mcap for one MCAP file or NAME for a rosbag2 bag directory"
            )
        if path.is_dir():
            try:
                empty = not any(path.iterdir())
            except OSError as error:
                return f"recording: cannot read the directory {value!r}: {error.strerror}"
            if not empty:
                return (
                    f"recording: {value!r} is a directory that is not empty; a bag directory "
                    "must be new or empty (or give NAME.mcap for one MCAP file)"
                )
            if not os.access(path, os.W_OK | os.X_OK):
                return f"recording: {value!r} is not writable"
            return ""
        if path.exists():
            return (
                f"recording: {value!r} is a file; a bag directory (a path without .mcap) must "
                "be new or an empty directory, NAME.mcap is one MCAP file"
            )
    elif path.is_dir():
        return (
            f"recording: {value!r} is a directory; give a file path such as run.mcap, or a "
            "new bag directory name without .mcap"
        )
    elif path.exists() and not os.access(path, os.W_OK):
        return f"recording: {value!r} exists and is not writable"
    return directory_problem("recording", path)


class BackgroundRecorder:
    """An MCAP recording written by a writer process (module docstring).

    The producer (one thread) adds messages with :meth:`put_serialized` and :meth:`put_message`
    and hands each batch over with :meth:`hand_over` (once per tick; a full batch goes by
    itself).

    Parameters
    ----------
    path : str or Path
        ``NAME.mcap``: the MCAP file, its directory created if missing; any other path: the
        rosbag2 bag directory, created (it must not exist or be empty).
    flush_interval_s : float
        Wall-clock seconds between flushes.
    metadata : dict of str to dict of str to str, optional
        MCAP metadata records ``{name: {key: value}}`` written at the start (e.g. the node's
        run description, `rotor_sim_node.resimulate.run_metadata`).
    qos : mapping of topic name to QoS, optional
        The QoS each topic is offered with, for the channels' and metadata.yaml's
        ``offered_qos_profiles`` (e.g. ``{pub.topic_name: pub.qos_profile}`` of a node's
        publishers): an ``rclpy.qos.QoSProfile``, a mapping of its keys, or a list of them
        (`rotor_sim_node.mcap_recorder.qos_entry`). Topics not in it get
        `rotor_sim_node.mcap_recorder.DEFAULT_QOS`.

    Raises OSError if the file or directory cannot be created (the writer process says why),
    ValueError for a QoS that is not one (naming the topic and the field).
    """

    BATCH = 512
    """Messages in a batch at most (handed over when full)."""

    def __init__(
        self,
        path: str | Path,
        *,
        flush_interval_s: float = FLUSH_INTERVAL_S,
        metadata: dict[str, dict[str, str]] | None = None,
        qos: Mapping[str, Any] | None = None,
    ) -> None:
        self.bag = is_bag_path(path)
        """True: a rosbag2 bag directory at ``path``; False: one MCAP file."""
        self.path = Path(path).expanduser().absolute()
        self._qos: dict[str, list[dict[str, Any]]] = {}
        for topic, spec in (qos or {}).items():
            try:
                self._qos[topic] = offered_qos_profiles(spec)
            except ValueError as error:
                raise ValueError(f"qos of {topic!r}: {error}") from None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        package_root = str(Path(__file__).resolve().parents[1])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (package_root, env.get("PYTHONPATH", "")) if p
        )
        self._process = subprocess.Popen(
            [
                sys.executable,
                "-m",
                WRITER_MODULE,
                str(self.path),
                str(flush_interval_s),
                json.dumps(metadata or {}),
                "bag" if self.bag else "file",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
        )
        assert self._process.stdin is not None and self._process.stdout is not None
        ready = self._process.stdout.readline().decode(errors="replace").strip()
        if ready != "ok":
            self._process.stdin.close()
            self._process.stdout.close()
            self._process.wait(10)
            raise OSError(ready or f"the writer process exited with {self._process.returncode}")
        self._pipe = self._process.stdin.fileno()
        self._channels: dict[str, int] = {}
        self._frames: list[bytes] = []
        self._count = 0
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.sent = 0
        """Messages handed to the writer process (the pipe) so far."""
        self.given = 0
        """Messages given to the recorder so far."""
        self.written: int | None = None
        """Messages in the file, as the writer process reports it when it is done."""
        self.error: str = ""
        """Why the recording failed, if it did (then nothing more is written)."""
        self.closed = False
        self._feeder = threading.Thread(
            target=self._feed, name=f"mcap-feeder {self.path.name}", daemon=True
        )
        self._feeder.start()

    # --- the producer's side (the stepping thread) -----------------------------------------
    def put_serialized(self, topic: str, type_name: str, data: bytes, log_time_ns: int) -> None:
        """Add a serialized message (CDR bytes) for ``topic``, stamped ``log_time_ns``."""
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channel(topic, type_name)
        self._frames.append(_MESSAGE_HEAD.pack(_MESSAGE, channel, log_time_ns, len(data)) + data)
        self._count += 1
        if self._count >= self.BATCH:
            self.hand_over()

    def put_message(self, topic: str, message: Any, log_time_ns: int) -> None:
        """Add a message object (serialized here: meant for the rare inputs)."""
        self.put_serialized(topic, type_name_of(message), serialize_message(message), log_time_ns)

    def _channel(self, topic: str, type_name: str) -> int:
        channel = len(self._channels) + 1
        self._channels[topic] = channel
        t, n = topic.encode(), type_name.encode()
        q = json.dumps(self._qos.get(topic) or offered_qos_profiles(None)).encode()
        head = _CHANNEL_HEAD.pack(_CHANNEL, channel, len(t), len(n), len(q))
        self._frames.append(head + t + n + q)
        return channel

    def hand_over(self) -> None:
        """Queue the batch for the feeder thread."""
        if self._frames:
            self._queue.put((b"".join(self._frames), self._count))
            self.given += self._count
            self._frames, self._count = [], 0

    @property
    def backlog(self) -> int:
        """Messages given and not yet in the pipe."""
        return self.given + self._count - self.sent

    def close(self, timeout_s: float = 30.0) -> None:
        """Send what is left, close the pipe and wait for the writer process to write the
        summary and exit."""
        if self.closed:
            return
        self.hand_over()
        self.closed = True
        self._queue.put(_STOP)
        self._feeder.join(timeout_s)
        try:
            self._process.wait(timeout_s)
        except subprocess.TimeoutExpired:  # pragma: no cover - a stuck disk
            self.error = self.error or f"the writer process did not finish in {timeout_s} s"
            return
        assert self._process.stdout is not None
        with self._process.stdout:
            report = self._process.stdout.read().decode(errors="replace").split()
        if self._process.returncode == 0 and report[:1] == ["written"]:
            self.written = int(report[1])
        elif not self.error:
            self.error = (
                f"the writer process exited with {self._process.returncode}: {' '.join(report)}"
            )

    # --- the feeder thread -----------------------------------------------------------------
    def _feed(self) -> None:
        try:
            while True:
                item = self._queue.get()
                if item is _STOP:
                    break
                data, count = item
                if self.error:
                    continue
                view, done = memoryview(data), 0
                try:
                    while done < len(data):
                        done += os.write(self._pipe, view[done:])
                    self.sent += count
                except OSError as error:  # the writer process is gone
                    self.error = f"writing to the writer process: {error}"
        finally:
            try:
                assert self._process.stdin is not None
                self._process.stdin.close()
            except OSError:
                pass


# --- the writer process ---------------------------------------------------------------------
def _writer_main(argv: list[str]) -> int:
    """``python -m rotor_sim_node.recording PATH FLUSH_INTERVAL_S [METADATA_JSON [file|bag]]``:
    frames on stdin to the MCAP file or bag directory PATH (by `is_bag_path` if not said; after
    the metadata records ``{name: {key: value}}``); says ``ok`` (or the error) on stdout once
    the file is open, ``written N`` at the end."""
    from rotor_sim_node.mcap_recorder import McapRecorder

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # stop at the end of the pipe, not before
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    path, interval = argv[0], float(argv[1])
    bag = argv[3] == "bag" if len(argv) > 3 else is_bag_path(path)
    out = sys.stdout
    try:
        recorder = McapRecorder.bag(path) if bag else McapRecorder(path)
        for name, data in json.loads(argv[2] if len(argv) > 2 else "{}").items():
            recorder.add_metadata(name, data)
    except OSError as error:
        out.write(f"cannot create {path}: {error.strerror or error}\n")
        out.flush()
        return 1
    out.write("ok\n")
    out.flush()
    fd = sys.stdin.fileno()
    buffer = bytearray()
    channels: dict[int, tuple[str, str]] = {}
    written = 0
    next_flush = time.monotonic() + interval
    eof = False
    try:
        while not eof:
            timeout = max(0.0, next_flush - time.monotonic())
            readable, _, _ = select.select([fd], [], [], timeout)
            if readable:
                chunk = os.read(fd, 1 << 20)
                if chunk:
                    buffer += chunk
                else:
                    eof = True
            pos, end = 0, len(buffer)
            while pos < end:
                kind = buffer[pos]
                if kind == _MESSAGE:
                    if pos + _MESSAGE_HEAD.size > end:
                        break
                    _, channel, log_time, size = _MESSAGE_HEAD.unpack_from(buffer, pos)
                    start = pos + _MESSAGE_HEAD.size
                    if start + size > end:
                        break
                    topic, type_name = channels[channel]
                    recorder.write_serialized(
                        topic, type_name, bytes(buffer[start : start + size]), log_time
                    )
                    written += 1
                    pos = start + size
                elif kind == _CHANNEL:
                    if pos + _CHANNEL_HEAD.size > end:
                        break
                    _, channel, nt, nn, nq = _CHANNEL_HEAD.unpack_from(buffer, pos)
                    start = pos + _CHANNEL_HEAD.size
                    if start + nt + nn + nq > end:
                        break
                    topic = bytes(buffer[start : start + nt]).decode()
                    type_name = bytes(buffer[start + nt : start + nt + nn]).decode()
                    qos = json.loads(bytes(buffer[start + nt + nn : start + nt + nn + nq]))
                    recorder.declare_topic(topic, type_name, qos)
                    channels[channel] = (topic, type_name)
                    pos = start + nt + nn + nq
                else:
                    raise ValueError(f"bad frame kind {kind} at {pos}")
            del buffer[:pos]
            if time.monotonic() >= next_flush:
                recorder.flush()
                next_flush = time.monotonic() + interval
    finally:
        recorder.finish()
    out.write(f"written {written}\n")
    out.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(_writer_main(sys.argv[1:]))
