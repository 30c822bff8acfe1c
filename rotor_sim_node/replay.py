"""Replay of a rotor_sim MCAP recording onto ROS 2 topics, like ``ros2 bag play``.

`Recording` reads a recording the node made (`rotor_sim_node.recording`: profile ``ros2``,
``ros2msg`` schemas, CDR; log time = simulation time in ns) with ``mcap``'s reader and yields
each record's CDR bytes. `Player` creates one publisher per replayed topic and publishes those
bytes unchanged (``Publisher.publish`` takes serialized messages), so a subscriber receives
exactly what the node published.

Timing: a message recorded at log time ``t`` goes out at wall time
``w0 + (t - t_start) / rate`` on the steady clock (``time.monotonic``), with ``t_start`` the
recording's first log time (of all topics, so a filtered topic keeps its offset) and ``w0``
the start of the pass. Every due time is computed from the start, never as a sleep after the
previous message: a late message (a slow publish, a busy machine) goes out at once and the
ones after it are back on schedule, with no drift accumulated. Records out of log-time order
(possible only in a recording without summary, read in file order) go out at once.

QoS per topic: the channel's rosbag2 ``offered_qos_profiles`` metadata (YAML, the policies as
integers or as the short names) when present: reliability, durability, history and depth of
the recorded publishers (several different offers: reliable only if all were, transient local
only if all were, the largest depth); deadline, lifespan and liveliness stay at their defaults
(the node sets none). Without that metadata, or where history or depth is unknown (DDS
discovery does not carry them), the node's own QoS by topic: ``trim_state`` latched
(`rotor_sim_node.qos.LATCHED_QOS`), the inputs ``pitch_controls``, ``flight_state``,
``absorber_command`` `COMMAND_QOS`, every other topic `STREAM_QOS`.

Clock (``clock=True``): ``rosgraph_msgs/Clock`` on ``/clock`` at a fixed wall-clock rate
(``clock_hz``, 100 Hz by default; ``ros2 bag play --clock`` does the same at 40 Hz), the time
being ``t_start + (wall - w0) * rate``, held at the log time of the next message still to be
published (so /clock never runs ahead of the data), plus one tick at the start and one at the
last message of each pass. A recorded ``/clock`` topic is then not replayed (two clocks on one
topic would contradict each other). With ``loop`` the clock starts again at ``t_start`` on each
pass, as in ``ros2 bag play --loop``.

Stopping: `Player.stop` (any thread; the CLI's SIGINT/SIGTERM) ends the run after the message
in progress; the summary says ``interrupted``. The CLI then exits 0, as ``ros2 bag play`` does.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType, TracebackType
from typing import IO, Any

import rclpy
import yaml
from builtin_interfaces.msg import Time
from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rclpy.context import Context
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from rotor_sim_node.interfaces import message_class
from rotor_sim_node.qos import COMMAND_QOS, LATCHED_QOS, STREAM_QOS

REPLAY_NODE_NAME = "rotor_sim_replay"
CLOCK_TOPIC = "/clock"
DEFAULT_CLOCK_HZ = 100.0
"""Rate of the generated /clock (Hz, wall clock)."""
MAX_CLOCK_HZ = 10_000.0
PROGRESS_PERIOD_S = 0.5
"""Wall-clock seconds between progress reports."""
MCAP_MAGIC = b"\x89MCAP0\r\n"


def magic_bytes(path: Path) -> tuple[bool, bool]:
    """Whether the file starts and whether it ends with the MCAP magic bytes (a finished MCAP
    file does both; one its writer did not finish only starts with them). Raises OSError."""
    size = path.stat().st_size
    with path.open("rb") as stream:
        starts_well = stream.read(len(MCAP_MAGIC)) == MCAP_MAGIC
        stream.seek(max(0, size - len(MCAP_MAGIC)))
        return starts_well, stream.read() == MCAP_MAGIC


def damage_description(path: Path, error: Exception) -> str:
    """What is wrong with a file the mcap reader failed on: not MCAP (no opening magic bytes),
    truncated (no closing ones: the writer never finished, e.g. it was killed or the disk
    filled) or corrupt, with its size and the reader's error."""
    try:
        size = path.stat().st_size
        starts_well, ends_well = magic_bytes(path)
    except OSError as problem:
        return f"recording: cannot read {str(path)!r}: {problem}"
    reason = f"{type(error).__name__}: {error}"
    if not starts_well:
        return (
            f"recording: {str(path)!r} is not an MCAP file"
            " (it does not start with the MCAP magic bytes)"
        )
    if not ends_well:
        return (
            f"recording: {str(path)!r} is truncated: its {size} bytes end without the MCAP"
            " footer and closing magic bytes (the writer did not finish: killed, or the disk"
            f" filled); the reader stopped at: {reason}"
        )
    return f"recording: {str(path)!r} is a corrupt MCAP file ({size} bytes; {reason})"


INPUT_TOPICS = ("pitch_controls", "flight_state", "absorber_command")
LATCHED_TOPICS = ("trim_state",)
OFFERED_QOS_KEY = "offered_qos_profiles"


class RecordingError(ValueError):
    """A recording that cannot be replayed (missing, not MCAP, corrupt, not ROS 2 CDR) or a
    replay option that does not fit it (an unknown topic)."""


# --- QoS ---------------------------------------------------------------------------------


def _copy_qos(qos: QoSProfile) -> QoSProfile:
    return QoSProfile(
        history=qos.history,
        depth=qos.depth,
        reliability=qos.reliability,
        durability=qos.durability,
    )


def default_qos(topic: str) -> QoSProfile:
    """The node's QoS for a topic, by its last name component (module docstring)."""
    leaf = topic.rstrip("/").rsplit("/", 1)[-1]
    if leaf in LATCHED_TOPICS:
        return _copy_qos(LATCHED_QOS)
    if leaf in INPUT_TOPICS:
        return _copy_qos(COMMAND_QOS)
    return _copy_qos(STREAM_QOS)


def _policy(enum: Any, value: Any, field: str) -> Any:
    """A QoS policy from rosbag2's YAML: an integer (rosbag2 before version 9) or a short name
    such as ``reliable``."""
    if isinstance(value, bool):
        raise ValueError(f"{field}: {value!r} is not a policy")
    try:
        if isinstance(value, int):
            return enum(value)
        if isinstance(value, str):
            return enum.get_from_short_key(value.strip().lower())
    except (KeyError, ValueError):
        pass
    raise ValueError(f"{field}: {value!r} is not a policy")


def qos_from_offered(text: str, fallback: QoSProfile) -> QoSProfile | None:
    """A publisher QoS from rosbag2's ``offered_qos_profiles`` YAML; None if it holds no profile.

    Reliability is reliable only if every offer was, durability transient local only if every
    offer was (what all recorded subscribers could have matched); history and depth from the
    offers, or from ``fallback`` where unknown (history unknown or system default, depth 0).
    Raises ValueError for text that is not such a list.
    """
    offers = yaml.safe_load(text) if text.strip() else None
    if offers is None or offers == []:
        return None
    if not isinstance(offers, list) or not all(isinstance(o, dict) for o in offers):
        raise ValueError("not a list of QoS profiles")
    reliabilities = {
        _policy(ReliabilityPolicy, o.get("reliability"), "reliability") for o in offers
    }
    durabilities = {_policy(DurabilityPolicy, o.get("durability"), "durability") for o in offers}
    histories = {_policy(HistoryPolicy, o.get("history", "unknown"), "history") for o in offers}
    depths = [int(o.get("depth", 0)) for o in offers]
    reliability = (
        ReliabilityPolicy.RELIABLE
        if reliabilities == {ReliabilityPolicy.RELIABLE}
        else ReliabilityPolicy.BEST_EFFORT
    )
    durability = (
        DurabilityPolicy.TRANSIENT_LOCAL
        if durabilities == {DurabilityPolicy.TRANSIENT_LOCAL}
        else DurabilityPolicy.VOLATILE
    )
    if histories == {HistoryPolicy.KEEP_ALL}:
        history, depth = HistoryPolicy.KEEP_ALL, max(max(depths), 1)
    elif histories == {HistoryPolicy.KEEP_LAST} and max(depths) > 0:
        history, depth = HistoryPolicy.KEEP_LAST, max(depths)
    else:  # not carried by discovery: the node's own
        history, depth = fallback.history, fallback.depth
    return QoSProfile(history=history, depth=depth, reliability=reliability, durability=durability)


def qos_summary(qos: QoSProfile) -> dict[str, Any]:
    """A QoS profile as short names, for printing."""
    return {
        "reliability": qos.reliability.short_key,
        "durability": qos.durability.short_key,
        "history": qos.history.short_key,
        "depth": qos.depth,
    }


# --- the recording -------------------------------------------------------------------------


@dataclass(frozen=True)
class RecordedTopic:
    """One topic (channel) of a recording."""

    name: str
    """Resolved topic name as recorded, e.g. ``/rotor_loads``."""
    type_name: str
    """``pkg/msg/Name``."""
    message_count: int
    qos: QoSProfile
    """The QoS a replay publishes it with (module docstring)."""
    qos_source: str
    """``recorded`` (offered_qos_profiles metadata) or ``default`` (the node's, by name)."""


class Recording:
    """An MCAP recording of the node, opened for replay.

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file, or a rosbag2 bag directory holding one.

    Attributes: ``topics`` (name -> `RecordedTopic`, sorted by name), ``start_ns`` and
    ``end_ns`` (first and last log time over all topics, ns, simulation time; None if the file
    holds no message), ``message_count``, ``indexed`` (the file has a summary; a recording cut
    short by a crash may not, and is then scanned once and read in file order), ``notes``.

    Raises `RecordingError` naming the file and the problem.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path).expanduser()
        self.notes: list[str] = []
        if not self.path.exists():
            raise RecordingError(f"recording: no such file: {str(self.path)!r}")
        if self.path.is_dir():  # a rosbag2 bag directory: its one MCAP file
            files = sorted(self.path.glob("*.mcap"))
            if len(files) != 1:
                raise RecordingError(
                    f"recording: {str(self.path)!r} is a directory with {len(files)} .mcap"
                    " files; give one .mcap file"
                )
            self.path = files[0]
        try:
            with self.path.open("rb") as stream:
                magic = stream.read(len(MCAP_MAGIC))
                if magic != MCAP_MAGIC:
                    raise RecordingError(
                        f"recording: {str(self.path)!r} is not an MCAP file"
                        " (it does not start with the MCAP magic bytes)"
                    )
                self._read_summary(stream)
        except RecordingError:
            raise
        except OSError as error:
            raise RecordingError(f"recording: cannot read {str(self.path)!r}: {error}") from None
        except Exception as error:  # the mcap reader on a damaged file: any of its errors
            raise RecordingError(damage_description(self.path, error)) from None

    def _read_summary(self, stream: IO[bytes]) -> None:
        stream.seek(0)
        reader = SeekingReader(stream)
        header = reader.get_header()
        if header.profile not in ("ros2", ""):
            self.notes.append(f"profile {header.profile!r}, not ros2")
        summary = reader.get_summary()
        counts: dict[int, int] = {}
        if summary is not None and summary.statistics is not None:
            self.indexed = bool(summary.chunk_indexes)
            channels, schemas = dict(summary.channels), dict(summary.schemas)
            counts = dict(summary.statistics.channel_message_counts)
            self.message_count = summary.statistics.message_count
            self.start_ns: int | None = (
                summary.statistics.message_start_time if self.message_count else None
            )
            self.end_ns: int | None = (
                summary.statistics.message_end_time if self.message_count else None
            )
        else:  # no summary (a crash): scan every record once
            self.indexed = False
            self.notes.append("the file has no summary: scanned, replayed in file order")
            stream.seek(0)
            channels, schemas = {}, {}
            self.message_count = 0
            self.start_ns = self.end_ns = None
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                    self.message_count += 1
                    t = record.log_time
                    self.start_ns = t if self.start_ns is None else min(self.start_ns, t)
                    self.end_ns = t if self.end_ns is None else max(self.end_ns, t)
        topics: dict[str, RecordedTopic] = {}
        for channel in channels.values():
            if channel.message_encoding != "cdr":
                raise RecordingError(
                    f"recording: topic {channel.topic!r} is encoded as"
                    f" {channel.message_encoding!r}, not ROS 2 CDR"
                )
            schema = schemas.get(channel.schema_id)
            if schema is None or schema.encoding != "ros2msg":
                raise RecordingError(
                    f"recording: topic {channel.topic!r} has no ros2msg schema"
                    " (its type is unknown)"
                )
            if channel.topic in topics:
                raise RecordingError(f"recording: topic {channel.topic!r} has two channels")
            fallback = default_qos(channel.topic)
            qos, source = fallback, "default"
            offered = channel.metadata.get(OFFERED_QOS_KEY, "")
            try:
                recorded = qos_from_offered(offered, fallback)
            except (ValueError, yaml.YAMLError) as error:
                self.notes.append(f"{channel.topic}: unreadable {OFFERED_QOS_KEY} ({error})")
                recorded = None
            if recorded is not None:
                qos, source = recorded, "recorded"
            topics[channel.topic] = RecordedTopic(
                name=channel.topic,
                type_name=schema.name,
                message_count=counts.get(channel.id, 0),
                qos=qos,
                qos_source=source,
            )
        self.topics: dict[str, RecordedTopic] = dict(sorted(topics.items()))

    def select(self, topics: Sequence[str] | None) -> list[str]:
        """Recorded names of ``topics`` (all if None); a name may omit the leading ``/``.

        Raises `RecordingError` for a name the recording does not hold, listing those it does.
        """
        if topics is None:
            return list(self.topics)
        chosen: list[str] = []
        for name in topics:
            found = name if name in self.topics else "/" + name.lstrip("/")
            if found not in self.topics:
                raise RecordingError(
                    f"--topics: the recording has no topic {name!r}; it has: "
                    + ", ".join(self.topics)
                )
            if found not in chosen:
                chosen.append(found)
        if not chosen:
            raise RecordingError("--topics: no topic given")
        return chosen

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """``(topic, log_time_ns, cdr_bytes)`` of the records of ``topics`` (all if None), in
        log-time order (file order for a recording without summary).

        Raises `RecordingError` if the file turns out damaged while reading.
        """
        wanted = None if topics is None else list(topics)
        try:
            with self.path.open("rb") as stream:
                reader = SeekingReader(stream)
                for _schema, channel, message in reader.iter_messages(
                    topics=wanted, log_time_order=self.indexed
                ):
                    yield channel.topic, message.log_time, message.data
        except OSError as error:
            raise RecordingError(f"recording: cannot read {str(self.path)!r}: {error}") from None
        except Exception as error:  # the mcap reader on a damaged file
            raise RecordingError(
                f"recording: {str(self.path)!r} is corrupt ({type(error).__name__}: {error})"
            ) from None


# --- the player ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ReplayProgress:
    """What a progress callback gets (about every `PROGRESS_PERIOD_S`)."""

    pass_index: int
    """0-based pass (``loop``)."""
    published: int
    """Messages published in this pass so far."""
    total: int
    """Messages a pass publishes."""
    sim_time_s: float
    """Log time of the last message published, relative to the recording's start (s)."""


def parse_remap(text: str) -> tuple[str, str]:
    """``FROM:=TO`` (ROS remapping syntax) -> ``(FROM, TO)``; ValueError names ``--remap``."""
    source, sep, target = text.partition(":=")
    if not sep or not source.strip() or not target.strip():
        raise ValueError(f"--remap: expected FROM:=TO, got {text!r}")
    return source.strip(), target.strip()


class Player:
    """Publishes a recording's topics with their recorded timing and QoS (module docstring).

    Parameters
    ----------
    recording : Recording, str or Path
    context : rclpy Context, optional
        The context of the player's node (default: the global one, which must be initialized).
    rate : float
        Playback speed: ``rate`` times faster than recorded (> 0).
    topics : sequence of str, optional
        Recorded topics to replay (default: all).
    clock : bool
        Publish /clock from the log time at ``clock_hz`` (Hz, wall clock); a recorded /clock
        is then not replayed.
    loop, max_loops : bool, int or None
        Repeat the recording until stopped, or ``max_loops`` passes (>= 1) in all.
    namespace : str
        Prefix for every replayed topic except /clock, e.g. ``/replay``.
    remap : mapping of str to str
        Recorded topic -> topic to publish it on (wins over ``namespace``).
    start_delay_s : float
        Wall-clock seconds between creating the publishers and the first message of the first
        pass (>= 0), so that subscribers discover the publishers first.
    progress : callable, optional
        Called with a `ReplayProgress` about every `PROGRESS_PERIOD_S`.

    The node and its publishers exist from construction on (subscribers can match before
    `run`); `close` (or leaving a ``with`` block) destroys them. Bad options raise ValueError
    (`RecordingError` for the recording and ``topics``) naming the option.
    """

    def __init__(
        self,
        recording: Recording | str | Path,
        *,
        context: Context | None = None,
        rate: float = 1.0,
        topics: Sequence[str] | None = None,
        clock: bool = False,
        clock_hz: float = DEFAULT_CLOCK_HZ,
        loop: bool = False,
        max_loops: int | None = None,
        namespace: str = "",
        remap: Mapping[str, str] | None = None,
        start_delay_s: float = 0.0,
        node_name: str = REPLAY_NODE_NAME,
        progress: Callable[[ReplayProgress], None] | None = None,
    ) -> None:
        if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0):
            raise ValueError(f"--rate: must be a finite number > 0, got {rate!r}")
        if not (math.isfinite(clock_hz) and 0 < clock_hz <= MAX_CLOCK_HZ):
            raise ValueError(f"--clock-hz: must be in (0, {MAX_CLOCK_HZ:g}] Hz, got {clock_hz!r}")
        if max_loops is not None and max_loops < 1:
            raise ValueError(f"max_loops: must be >= 1, got {max_loops!r}")
        if not (math.isfinite(start_delay_s) and start_delay_s >= 0):
            raise ValueError(f"--delay: must be a finite number >= 0 (s), got {start_delay_s!r}")
        if namespace and not namespace.startswith("/"):
            namespace = "/" + namespace
        self.recording = recording if isinstance(recording, Recording) else Recording(recording)
        self.rate = float(rate)
        self.clock = clock
        self.clock_hz = float(clock_hz)
        self.passes: int | None = max_loops if loop else 1
        """Passes to play (None: until stopped)."""
        self.start_delay_s = float(start_delay_s)
        self._progress = progress
        self._stop = threading.Event()
        self._clock_state = [0, 0]  # last /clock of the pass (ns), ticks of the pass done
        self._clock_count = 0
        self._late_max = self._late_sum = 0.0
        self.notes = list(self.recording.notes)

        selected = self.recording.select(topics)
        if clock and CLOCK_TOPIC in selected:
            selected.remove(CLOCK_TOPIC)
            self.notes.append("the recorded /clock is not replayed: --clock publishes /clock")
        self.topics = selected
        """Recorded names of the replayed topics."""
        remap = dict(remap or {})
        for source in remap:
            if source not in self.recording.topics:
                raise RecordingError(
                    f"--remap: the recording has no topic {source!r}; it has: "
                    + ", ".join(self.recording.topics)
                )
        self.output_names: dict[str, str] = {}
        """Recorded topic -> topic published on."""
        for name in selected:
            if name in remap:
                self.output_names[name] = remap[name]
            elif namespace and name != CLOCK_TOPIC:
                self.output_names[name] = namespace.rstrip("/") + name
            else:
                self.output_names[name] = name
        outputs = Counter(self.output_names.values())
        if clock:
            outputs[CLOCK_TOPIC] += 1
        clash = [name for name, n in outputs.items() if n > 1]
        if clash:
            raise ValueError(f"--remap/--namespace: two topics would publish on {clash[0]!r}")

        classes = {}
        for name in selected:
            type_name = self.recording.topics[name].type_name
            try:
                classes[name] = message_class(type_name)
            except (ImportError, ValueError) as error:
                raise RecordingError(
                    f"recording: topic {name!r} has type {type_name}, which is not installed"
                    f" ({error})"
                ) from None

        self.node = Node(node_name, context=context)
        self._publishers: dict[str, Publisher] = {}
        try:
            for name in selected:
                self._publishers[name] = self.node.create_publisher(
                    classes[name], self.output_names[name], self.recording.topics[name].qos
                )
            self._clock_publisher = (
                self.node.create_publisher(ClockMsg, CLOCK_TOPIC, _copy_qos(STREAM_QOS))
                if clock
                else None
            )
        except Exception as error:  # an invalid remapped name (rclpy's own check)
            self.node.destroy_node()
            raise ValueError(f"--remap/--namespace: {error}") from None
        self._started = time.monotonic()

    def publisher(self, topic: str) -> Publisher:
        """The publisher of a recorded topic."""
        return self._publishers[topic]

    def stop(self) -> None:
        """Ask `run` to stop after the message in progress (any thread, signal handlers)."""
        self._stop.set()

    def run(self) -> dict[str, Any]:
        """Play the recording (``passes`` times or until `stop`); return a summary.

        Summary keys: ``file``, ``rate``, ``passes`` (completed or started), ``interrupted``,
        ``wall_time_s`` (s), ``recorded_span_s`` (s of log time from the start to the last
        replayed message), ``published`` (recorded topic -> messages over all passes),
        ``clock_published`` (generated /clock messages), ``max_lateness_s`` and
        ``mean_lateness_s`` (s: how long after its due time a message went out),
        ``topics`` (recorded topic -> output name, type, QoS and its source), ``notes``.
        """
        if self.start_delay_s:
            self._stop.wait(max(0.0, self._started + self.start_delay_s - time.monotonic()))
        published: Counter[str] = Counter()
        self._clock_count = 0
        self._late_max = self._late_sum = 0.0
        span_ns = 0
        wall_start = time.monotonic()
        passes = 0
        # nothing to publish: one (empty) pass even with loop, not a busy loop
        wanted = self.passes
        if sum(self.recording.topics[name].message_count for name in self.topics) == 0:
            wanted = 1
        while not self._stop.is_set() and (wanted is None or passes < wanted):
            span_ns = max(span_ns, self._play_once(passes, published))
            passes += 1
        wall = time.monotonic() - wall_start
        total = sum(published.values())
        return {
            "file": str(self.recording.path),
            "rate": self.rate,
            "passes": passes,
            "interrupted": self._stop.is_set(),
            "wall_time_s": wall,
            "recorded_span_s": span_ns * 1e-9,
            "published": {name: published[name] for name in self.topics},
            "clock_published": self._clock_count,
            "max_lateness_s": self._late_max,
            "mean_lateness_s": self._late_sum / total if total else 0.0,
            "topics": {
                name: {
                    "output": self.output_names[name],
                    "type": self.recording.topics[name].type_name,
                    "qos": qos_summary(self.recording.topics[name].qos),
                    "qos_source": self.recording.topics[name].qos_source,
                }
                for name in self.topics
            },
            "notes": self.notes,
        }

    def _play_once(self, pass_index: int, published: Counter[str]) -> int:
        """One pass; returns the log time span replayed (ns)."""
        start_ns = self.recording.start_ns
        if start_ns is None or not self.topics:
            return 0
        total = sum(self.recording.topics[name].message_count for name in self.topics)
        scale = 1e-9 / self.rate  # wall s per ns of log time
        w0 = time.monotonic()
        self._clock_state = [start_ns, 0]  # last clock published (ns), ticks done
        self._publish_clock(start_ns)
        done = 0
        last_ns = start_ns
        next_report = w0 + PROGRESS_PERIOD_S
        publishers = self._publishers
        for topic, log_ns, data in self.recording.messages(self.topics):
            due = w0 + (log_ns - start_ns) * scale
            if not self._wait_until(due, w0, start_ns, log_ns):
                break
            publishers[topic].publish(data)
            late = time.monotonic() - due
            if late > 0:
                self._late_sum += late
                self._late_max = max(self._late_max, late)
            published[topic] += 1
            done += 1
            last_ns = max(last_ns, log_ns)
            if self._progress is not None and time.monotonic() >= next_report:
                next_report += PROGRESS_PERIOD_S
                self._progress(ReplayProgress(pass_index, done, total, (last_ns - start_ns) * 1e-9))
        if not self._stop.is_set():
            self._publish_clock(last_ns)
        if self._progress is not None:
            self._progress(ReplayProgress(pass_index, done, total, (last_ns - start_ns) * 1e-9))
        return last_ns - start_ns

    def _wait_until(self, due: float, w0: float, start_ns: int, hold_ns: int) -> bool:
        """Wait for wall time ``due`` (s, monotonic), publishing /clock ticks meanwhile (held at
        ``hold_ns``, the next message's log time); False if stopped."""
        while True:
            if self._stop.is_set():
                return False
            now = time.monotonic()
            if self._clock_publisher is not None:
                ticks = int((now - w0) * self.clock_hz)
                if ticks > self._clock_state[1]:  # a tick is due (missed ones are skipped)
                    self._clock_state[1] = ticks
                    sim_ns = start_ns + int((now - w0) * self.rate * 1e9)
                    self._publish_clock(min(sim_ns, hold_ns))
                next_tick = w0 + (self._clock_state[1] + 1) / self.clock_hz
            else:
                next_tick = math.inf
            if now >= due:
                return True
            self._stop.wait(min(due, next_tick) - now)

    def _publish_clock(self, sim_ns: int) -> None:
        if self._clock_publisher is None:
            return
        sim_ns = max(sim_ns, self._clock_state[0])  # never backwards within a pass
        self._clock_state[0] = sim_ns
        seconds, nanoseconds = divmod(sim_ns, 1_000_000_000)
        self._clock_publisher.publish(ClockMsg(clock=Time(sec=seconds, nanosec=nanoseconds)))
        self._clock_count += 1

    def close(self) -> None:
        """Destroy the publishers and the node."""
        self.node.destroy_node()

    def __enter__(self) -> Player:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


# --- the command -----------------------------------------------------------------------------


def publish_command(
    path: str | Path,
    *,
    rate: float = 1.0,
    topics: Sequence[str] | None = None,
    clock: bool = False,
    clock_hz: float = DEFAULT_CLOCK_HZ,
    loop: bool = False,
    max_loops: int | None = None,
    namespace: str = "",
    remap: Sequence[str] = (),
    start_delay_s: float = 0.5,
    progress: Callable[[ReplayProgress], None] | None = None,
    on_start: Callable[[Player], None] | None = None,
) -> dict[str, Any]:
    """``rotor-sim replay FILE --publish``: replay in a context of its own; the summary of
    `Player.run`. SIGINT and SIGTERM stop the replay cleanly (``interrupted`` true) from the
    moment ``on_start(player)`` is called (the publishers exist, the first pass is about to
    begin).

    ``remap`` holds ``FROM:=TO`` strings. The recording and the options are checked before
    ROS starts (ValueError / `RecordingError` naming the option).
    """
    recording = Recording(path)
    recording.select(topics)
    mapping = dict(parse_remap(text) for text in remap)
    context = Context()
    # rclpy's handlers would shut the context down inside a publish: ours only stop the player
    # args=[]: rcl would read the command line (sys.argv) and warn that --remap's FROM:=TO is
    # its deprecated remap syntax; the remapping is the Player's own (output_names)
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    player: Player | None = None
    previous: dict[signal.Signals, Any] = {}

    def on_signal(_signum: int, _frame: FrameType | None) -> None:
        if player is not None:
            player.stop()

    try:
        player = Player(
            recording,
            context=context,
            rate=rate,
            topics=topics,
            clock=clock,
            clock_hz=clock_hz,
            loop=loop,
            max_loops=max_loops,
            namespace=namespace,
            remap=mapping,
            start_delay_s=start_delay_s,
            progress=progress,
        )
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                previous[signum] = signal.signal(signum, on_signal)
        if on_start is not None:
            on_start(player)
        return player.run()
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if player is not None:
            player.close()
        context.try_shutdown()
