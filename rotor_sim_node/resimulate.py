"""``rotor-sim replay FILE.mcap --resimulate``: the recorded inputs fed to the solver again,
the outputs compared with the recording.

A node recording carries the run's description as MCAP metadata ``rotor_sim``
(`run_metadata`: the model as preset TOML, the azimuth step, the control mode at start, the
node's namespace, the rotor-sim version). The resimulation builds the same
`rotor_sim_node.flight_session.FlightSession` the node drove, runs the start-up trim if the
node did, and steps in lockstep with the recording: before the step that starts at
simulation time t it hands over, in recorded order, every command recorded at t (the node
stamps a command with the simulation time at which it took it, and it applies from the next
step) and every change of ``control_mode`` (recorded as ``/parameter_events``); a requested
trim runs as in the node. The output messages come from `conversions.OutputMessages`, as the
node's do, and are compared with the recorded ones:

- per-step topics (rotor_loads, absorber_state, blade_deflection, root_wrench, /clock): by
  stamp, at the steps the recording has (``publish_every`` decimated them);
- load_harmonics and trim_state: in order.

The deviation of a topic is, over its messages and numeric fields, the largest
``|resimulated - recorded|`` divided by the largest ``|recorded|`` of that field over the
recording (a field that is zero throughout counts absolutely); a differing text, integer or
boolean field, a recorded message not reproduced or a reproduced one not recorded makes the
topic differ outright. Same preset, same version, same machine: identical (deviation 0);
``tolerance`` (default 1e-9) is the pass mark. /diagnostics (wall-clock figures) is not
compared. A file cut short (no closing magic bytes) is compared up to its last complete
message (`ResimulationReport.truncated_at_s`).
"""

from __future__ import annotations

import importlib.metadata
import math
import struct
import time
import tomllib
from collections import defaultdict, deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w
from rclpy.serialization import deserialize_message, serialize_message

from rotor_sim_node import conversions as cv
from rotor_sim_node.flight_session import INPUT_TOPICS, FlightSession, StepResult
from rotor_sim_node.interfaces import message_class
from rotor_sim_node.replay import damage_description, magic_bytes
from solver.overrides import model_to_dict
from solver.params import BladeModel, ParameterError, model_from_dict

METADATA_NAME = "rotor_sim"
METADATA_FORMAT = "rotor_sim run 1"
PER_STEP_TOPICS = ("rotor_loads", "absorber_state", "blade_deflection", "root_wrench", "clock")
SEQUENCE_TOPICS = ("load_harmonics", "trim_state")
PARAMETER_EVENTS = "/parameter_events"
NOT_COMPARED = ("/diagnostics", "/rosout", PARAMETER_EVENTS)


class ResimulationError(Exception):
    """The file cannot be resimulated (not an MCAP recording of the node, no run metadata,
    an unknown model); the message says why."""


def run_metadata(
    model: BladeModel, azimuth_step_deg: float, control_mode: str, namespace: str
) -> dict[str, str]:
    """The ``rotor_sim`` metadata record of a node recording (all values text)."""
    try:
        version = importlib.metadata.version("rotor-sim")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - always installed
        version = "unknown"
    return {
        "format": METADATA_FORMAT,
        "rotor_sim_version": version,
        "model_toml": tomli_w.dumps(model_to_dict(model)),
        "azimuth_step_deg": repr(float(azimuth_step_deg)),
        "control_mode": control_mode,
        "namespace": namespace,
    }


@dataclass
class TopicDeviation:
    """The comparison of one output topic (see the module docstring)."""

    topic: str
    compared: int = 0
    identical: int = 0
    """Messages equal field for field (NaN equal to NaN)."""
    missing: int = 0
    """Recorded messages the resimulation did not produce."""
    extra: int = 0
    """Resimulated messages the recording does not have."""
    max_relative_deviation: float = 0.0
    worst_field: str = ""
    mismatched_fields: set[str] = field(default_factory=set)
    """Non-numeric fields that differ."""

    def differs(self, tolerance: float) -> bool:
        return bool(
            self.missing
            or self.extra
            or self.mismatched_fields
            or not self.max_relative_deviation <= tolerance
        )

    def to_json(self, tolerance: float) -> dict[str, Any]:
        return {
            "compared": self.compared,
            "identical": self.identical,
            "missing": self.missing,
            "extra": self.extra,
            "max_relative_deviation": self.max_relative_deviation,
            "worst_field": self.worst_field,
            "mismatched_fields": sorted(self.mismatched_fields),
            "matches": not self.differs(tolerance),
        }


@dataclass
class ResimulationReport:
    """Per output topic, how far the resimulation is from the recording."""

    path: str
    tolerance: float
    topics: dict[str, TopicDeviation]
    steps: int
    inputs: int
    simulated_s: float
    wall_time_s: float
    metadata: dict[str, str]
    stalled_at_s: float | None = None
    truncated_at_s: float | None = None
    """The log time of the last message a truncated recording holds (s); None when whole."""

    @property
    def matches(self) -> bool:
        return self.stalled_at_s is None and not any(
            t.differs(self.tolerance) for t in self.topics.values()
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "file": self.path,
            "matches": self.matches,
            "tolerance": self.tolerance,
            "steps": self.steps,
            "inputs_replayed": self.inputs,
            "simulated_s": self.simulated_s,
            "wall_time_s": self.wall_time_s,
            "rotor_sim_version_recorded": self.metadata.get("rotor_sim_version", ""),
            "stalled_at_s": self.stalled_at_s,
            "truncated_at_s": self.truncated_at_s,
            "topics": {name: t.to_json(self.tolerance) for name, t in self.topics.items()},
        }


def _decode(data: bytes, cls: Any, path: Path, topic: str, log_time_ns: int | None) -> Any:
    """A recorded message, or `ResimulationError` when its bytes are not a CDR ``cls``."""
    try:
        return deserialize_message(data, cls)
    except Exception as error:  # rclpy's RMWError
        when = "" if log_time_ns is None else f" at log time {log_time_ns * 1e-9:.6f} s"
        raise ResimulationError(
            f"recording: {str(path)!r} is a corrupt MCAP file: a {topic} message{when} does"
            f" not decode as {cls.__name__} ({error})"
        ) from None


class _Recorded:
    """The recording's messages: inputs and parameter changes in order, outputs by topic.

    A truncated file (no closing magic bytes: the writer was killed, or the disk filled) is
    read up to its last complete record (`truncated_at_ns`, the last log time read): the
    chunk the writer had not finished is lost, everything before it is compared."""

    def __init__(self, path: Path) -> None:
        self.path = path
        from mcap.exceptions import McapError

        self.truncated_at_ns: int | None = None
        self.metadata: dict[str, str] = {}
        self.commands: list[tuple[int, str, Any]] = []
        self.per_step: dict[str, dict[int, bytes]] = defaultdict(dict)
        self.sequences: dict[str, deque[tuple[int, bytes]]] = defaultdict(deque)
        self.last_output_ns = 0
        try:
            starts_well, ends_well = magic_bytes(path)
            truncated = starts_well and not ends_well
            messages = self._read_truncated() if truncated else self._read()
        except (McapError, OSError, EOFError, ValueError, struct.error) as error:
            raise ResimulationError(damage_description(path, error)) from error
        if not self.metadata:
            raise ResimulationError(
                f"{path}: no {METADATA_NAME!r} metadata: not a recording of the "
                "rotor_sim node (or one made before the node described its run)"
            )
        if self.metadata.get("format") != METADATA_FORMAT:
            raise ResimulationError(
                f"{path}: run metadata format {self.metadata.get('format')!r}, "
                f"this version reads {METADATA_FORMAT!r}"
            )
        namespace = self.metadata.get("namespace", "/").rstrip("/")
        for schema_name, channel_topic, log_time, data in messages:
            topic = _relative(channel_topic, namespace)
            if topic in INPUT_TOPICS or channel_topic == PARAMETER_EVENTS:
                cls = message_class(schema_name)
                msg = _decode(data, cls, path, channel_topic, log_time)
                self.commands.append((log_time, topic, msg))
            elif channel_topic in NOT_COMPARED:
                continue
            elif topic in PER_STEP_TOPICS:
                self.per_step[topic][log_time] = data
                self.last_output_ns = max(self.last_output_ns, log_time)
            elif topic in SEQUENCE_TOPICS:
                self.sequences[topic].append((log_time, data))
                self.last_output_ns = max(self.last_output_ns, log_time)

    def _read(self) -> list[tuple[str, str, int, bytes]]:
        """A finished file, through its summary: ``(schema, topic, log time, data)`` in log
        time order."""
        from mcap.reader import make_reader

        with self.path.open("rb") as stream:
            reader = make_reader(stream)
            found = [m for m in reader.iter_metadata() if m.name == METADATA_NAME]
            if found:
                self.metadata = dict(found[0].metadata)
            return [
                (schema.name, channel.topic, message.log_time, bytes(message.data))
                for schema, channel, message in reader.iter_messages(log_time_order=True)
                if schema is not None
            ]

    def _read_truncated(self) -> list[tuple[str, str, int, bytes]]:
        """A file the writer did not finish, record by record up to the first incomplete one
        (`truncated_at_ns`), sorted by log time (stable: the recorded order within a time)."""
        from mcap.exceptions import McapError
        from mcap.records import Channel, Message, Metadata, Schema
        from mcap.stream_reader import StreamReader

        schemas: dict[int, str] = {}
        channels: dict[int, tuple[int, str]] = {}
        messages: list[tuple[str, str, int, bytes]] = []
        with self.path.open("rb") as stream:
            try:
                for record in StreamReader(stream).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record.name
                    elif isinstance(record, Channel):
                        channels[record.id] = (record.schema_id, record.topic)
                    elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                        self.metadata = dict(record.metadata)
                    elif isinstance(record, Message) and record.channel_id in channels:
                        schema_id, topic = channels[record.channel_id]
                        if schema_id in schemas:
                            messages.append(
                                (schemas[schema_id], topic, record.log_time, bytes(record.data))
                            )
            except (McapError, EOFError, struct.error):
                pass  # the unfinished record: everything before it was read
        messages.sort(key=lambda m: m[2])
        self.truncated_at_ns = messages[-1][2] if messages else 0
        return messages


def _relative(topic: str, namespace: str) -> str:
    """The node's relative name of a resolved topic (``/x/rotor_loads`` -> ``rotor_loads``);
    ``/clock`` -> ``clock``; other global names unchanged."""
    if topic == "/clock":
        return "clock"
    prefix = f"{namespace}/"
    if topic.startswith(prefix):
        return topic[len(prefix) :]
    return topic


def _fields(msg: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(path, value)`` of every leaf field of a ROS message, arrays element by element."""
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        path = f"{prefix}{name}"
        if hasattr(value, "get_fields_and_field_types"):
            yield from _fields(value, f"{path}.")
        elif isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
            for k, item in enumerate(value.tolist() if hasattr(value, "tolist") else value):
                if hasattr(item, "get_fields_and_field_types"):
                    yield from _fields(item, f"{path}[{k}].")
                else:
                    yield f"{path}[]", item
        else:
            yield path, value


class _Comparison:
    """Accumulates `TopicDeviation`s (numeric deviations relative to the field's scale)."""

    def __init__(self, recorded: _Recorded) -> None:
        self.recorded = recorded
        self.topics: dict[str, TopicDeviation] = {}
        self._abs: dict[tuple[str, str], float] = defaultdict(float)
        self._scale: dict[tuple[str, str], float] = defaultdict(float)

    def _topic(self, topic: str) -> TopicDeviation:
        if topic not in self.topics:
            self.topics[topic] = TopicDeviation(topic)
        return self.topics[topic]

    def recorded_step(self, time_ns: int) -> bool:
        """True if the recording has a per-step message at ``time_ns`` (``publish_every``
        decimated the others: those steps need no messages built)."""
        return any(time_ns in by_time for by_time in self.recorded.per_step.values())

    def produced(self, topic: str, msg: Any, time_ns: int) -> None:
        rec = self.recorded
        if topic in PER_STEP_TOPICS:
            data = rec.per_step.get(topic, {}).pop(time_ns, None)
            if data is None:
                return  # decimated by publish_every, or after the recording's end
        else:
            queue = rec.sequences.get(topic)
            if not queue:
                self._topic(topic).extra += 1
                return
            recorded_ns, data = queue.popleft()
            if recorded_ns != time_ns:
                self._topic(topic).mismatched_fields.add("(log time)")
        self._compare(topic, msg, data)

    def _compare(self, topic: str, msg: Any, data: bytes) -> None:
        t = self._topic(topic)
        t.compared += 1
        if serialize_message(msg) == data:
            t.identical += 1
            return
        # the bytes may differ in CDR alignment padding (not initialized): compare the fields
        recorded = _decode(data, type(msg), self.recorded.path, topic, None)
        same = True
        for (path, new), (_, old) in zip(_fields(msg), _fields(recorded), strict=True):
            key = (topic, path)
            if isinstance(old, float) and isinstance(new, float):
                self._scale[key] = max(self._scale[key], abs(old))
                if new == old or (math.isnan(new) and math.isnan(old)):
                    continue
                same = False
                deviation = abs(new - old)
                self._abs[key] = max(
                    self._abs[key], math.inf if math.isnan(deviation) else deviation
                )
            elif new != old:
                same = False
                t.mismatched_fields.add(path)
        t.identical += same

    def finish(self) -> dict[str, TopicDeviation]:
        for (topic, path), deviation in self._abs.items():
            scale = self._scale[(topic, path)]
            relative = deviation / scale if scale > 0.0 else deviation
            t = self.topics[topic]
            if relative > t.max_relative_deviation:
                t.max_relative_deviation, t.worst_field = relative, path
        rec = self.recorded
        for topic, left in rec.per_step.items():
            if left:
                self._topic(topic).missing += len(left)
        for topic, queue in rec.sequences.items():
            if queue:
                self._topic(topic).missing += len(queue)
        return dict(sorted(self.topics.items()))


def _parameter_changes(msg: Any) -> dict[str, Any]:
    """``{name: value}`` of a ParameterEvent's changed parameters (strings only: the
    resimulation replays ``control_mode``)."""
    return {p.name: p.value.string_value for p in msg.changed_parameters}


def resimulate(
    path: str | Path,
    *,
    tolerance: float = 1e-9,
    progress: Callable[[float, float], None] | None = None,
) -> ResimulationReport:
    """Resimulate the node recording ``path`` and compare (module docstring).

    ``progress(simulated_s, total_s)`` is called about every 0.1 simulated seconds.
    Raises `ResimulationError` when the file cannot be resimulated.
    """
    if not (isinstance(tolerance, float | int) and math.isfinite(tolerance) and tolerance >= 0):
        raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
    started = time.perf_counter()
    path = Path(path)
    if not path.is_file():
        raise ResimulationError(f"{path}: no such file")
    recorded = _Recorded(path)
    meta = recorded.metadata
    try:
        model = model_from_dict(tomllib.loads(meta["model_toml"]))
        azimuth_step_deg = float(meta["azimuth_step_deg"])
        session = FlightSession(model, azimuth_step_deg, meta["control_mode"])
    except (KeyError, ValueError, ParameterError, tomllib.TOMLDecodeError) as error:
        raise ResimulationError(f"{path}: run metadata not usable: {error}") from error

    messages = cv.OutputMessages(session.has_absorber, session.solidity)
    comparison = _Comparison(recorded)
    sim = session.sim

    def now_ns() -> int:
        return round(sim.time_s * 1e9)

    def on_step(result: StepResult) -> None:
        out = result.out
        if result.recovered:
            msg = messages.returned(
                sim.time_s, session.controls_rad, session.flight, result.problem
            )
            comparison.produced("trim_state", msg, now_ns())
        if out is None:
            return
        if result.summary is not None:
            summary = result.summary
            msg = messages.harmonics(summary)
            comparison.produced("load_harmonics", msg, round(summary.end_time_s * 1e9))
        stamp = round(out.time_s * 1e9)
        if comparison.recorded_step(stamp):
            for topic, msg in messages.per_step(out):
                comparison.produced(topic, msg, stamp)

    def trim(requested: bool) -> None:
        flight = session.pending_trim if requested else session.flight
        assert flight is not None

        def trim_progress(p: Any) -> None:
            msg = messages.trim_progress(sim.time_s, p, flight)
            comparison.produced("trim_state", msg, now_ns())

        result = (
            session.run_requested_trim(on_step, trim_progress)
            if requested
            else session.trim(flight, trim_progress)
        )
        if result is None:
            return  # the step refused the flight state that requested it
        controls, status = session.trim_outcome(result)
        final = messages.trim_result(sim.time_s, result, flight, controls, status)
        comparison.produced("trim_state", final, now_ns())

    if session.mode == "trim":
        trim(requested=False)
    commands = deque(recorded.commands)
    end_ns = recorded.last_output_ns
    total_s = end_ns * 1e-9
    half_ns = round(0.5 * sim.dt * 1e9)
    steps = inputs = 0
    stalled_at: float | None = None
    next_report = 0.0
    while now_ns() + half_ns <= end_ns:
        while commands and commands[0][0] <= now_ns() + half_ns:
            _, topic, msg = commands.popleft()
            inputs += 1
            if topic in INPUT_TOPICS:
                session.take(topic, msg)
            else:
                mode = _parameter_changes(msg).get("control_mode")
                if mode:
                    session.set_control_mode(mode)
        if session.pending_trim is not None:
            trim(requested=True)
            continue
        result = session.step()
        on_step(result)
        if result.out is None:
            if session.counters.stalled:
                stalled_at = sim.time_s
                break
            continue
        steps += 1
        if progress is not None and sim.time_s >= next_report:
            progress(sim.time_s, total_s)
            next_report = sim.time_s + 0.1
    return ResimulationReport(
        path=str(path),
        tolerance=float(tolerance),
        topics=comparison.finish(),
        steps=steps,
        inputs=inputs,
        simulated_s=sim.time_s,
        wall_time_s=time.perf_counter() - started,
        metadata=meta,
        stalled_at_s=stalled_at,
        truncated_at_s=(
            None if recorded.truncated_at_ns is None else recorded.truncated_at_ns * 1e-9
        ),
    )


def resimulate_command(path: str, tolerance: float = 1e-9, **kwargs: Any) -> dict[str, Any]:
    """`resimulate` as the plain dict ``rotor-sim replay --resimulate --json`` prints."""
    return resimulate(path, tolerance=tolerance, **kwargs).to_json()
