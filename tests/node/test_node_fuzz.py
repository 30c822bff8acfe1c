"""Property-based fuzzing (hypothesis) of every topic the node subscribes: pitch_controls,
flight_state, absorber_command.

Level 1 (fast, no ROS graph): every generated PitchControl, FlightState and AbsorberCommand
goes through the node's conversions (`rotor_sim_node.conversions`). Floats are anything:
NaN, +-inf, huge, negative, subnormal, -0.0, the limits and the next float past them, values
inside the ranges; ``tuning_mode`` every uint8 (and, for a duck-typed message, any int). Each
message must give valid Inputs or raise `solver.simulation.InputError`, never another
exception, and the oracle, written here from the documented ranges (`INPUT_LIMITS`;
`solver.params.Flight` for the trim targets), says which: accepted exactly when every field
used is a finite number in its closed range, the values passed unchanged; refused naming the
first bad field in the order `Inputs` checks them, with the value sent.

Level 2 (in-process node, lockstep): a fresh `RotorSimNode` per example (stiff-inplane-baseline,
or the 1/rev absorber preset for absorber_command, at 4 deg, air loads off, control_mode
external, lockstep) gets a burst of fuzzed messages through real publishers, then one
``advance`` request. The node must answer success and take the steps (time advances), its
loads must be finite, every refusal must be counted (``counters.rejected`` and
``diagnostics_values()``: at reception by the oracle above, and at the step for a rotor speed
the simulation refuses: tip beyond the speed of sound), and the last accepted command of each
topic must be in force after the request (a flight state whose rotor speed the step refused
dropped, the other topics' commands kept, as `FlightSession.step` documents).

Two bugs found here are fixed and keep their reproducers at the end: a positive rotor speed
however small passed every check and its azimuth step's time ``dt = dpsi / Omega`` overflowed
the step and the stamps (now refused at the step: `solver.simulation.MAX_TIME_STEP_S`), and a
Python int beyond the float range raised OverflowError (now InputError).

The hypothesis database is off, and hypothesis' other files (a cache of the constants in the
source) go to the temporary directory, not ``.hypothesis/`` in the repository.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import HealthCheck, currently_in_test_context, event, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rotor_sim_msgs.msg import AbsorberCommand, FlightState, PitchControl
from rotor_sim_msgs.srv import Advance

from rotor_sim_node import conversions as cv
from rotor_sim_node.flight_session import TOPIC_FIELDS
from solver.params import Flight
from solver.simulation import (
    INPUT_LIMITS,
    MAX_TIME_STEP_S,
    SPEED_OF_SOUND_M_S,
    InputError,
    Inputs,
)
from tests.node.ros_helpers import spin_until

set_hypothesis_home_dir(os.path.join(tempfile.gettempdir(), f"rotor-sim-hypothesis-{os.getuid()}"))

INPUT_ORDER = tuple(INPUT_LIMITS)
"""The order in which `Inputs` checks its fields (its dataclass order)."""
assert INPUT_ORDER == tuple(Inputs.__dataclass_fields__)
PITCH_FIELDS = {
    "collective_rad": "collective_rad",
    "lateral_cyclic_rad": "lateral_cyclic_rad",
    "longitudinal_cyclic_rad": "longitudinal_cyclic_rad",
}
FLIGHT_FIELDS = {
    "advance_ratio": "advance_ratio",
    "shaft_angle_rad": "shaft_angle_rad",
    "rotor_speed_rad_s": "rotor_speed_rad_s",
    "air_density_kg_m3": "air_density_kg_m3",
}
"""Message field -> `Inputs` field."""
TARGET_FIELDS = {
    "advance_ratio": "advance_ratio",
    "thrust_coefficient_target": "thrust_coefficient",
    "beta_1c_target_rad": "beta_1c_rad",
    "beta_1s_target_rad": "beta_1s_rad",
    "shaft_angle_rad": "shaft_angle_rad",
    "air_density_kg_m3": "air_density_kg_m3",
}
"""FlightState field -> `Flight` field (the trim targets, FlightState.msg)."""
ABSORBER_SPRING = {
    0: ("natural_frequency_hz", "absorber_natural_frequency_hz"),  # TUNE_BY_FREQUENCY
    1: ("stiffness_n_m", "absorber_stiffness_n_m"),  # TUNE_BY_STIFFNESS
}
"""tuning_mode -> (AbsorberCommand field, `Inputs` field) of the spring."""
PLAUSIBLE = {"rotor_speed_rad_s": (1.0, 56.0)}
"""Narrower ranges drawn often, so that accepted commands are common (the tip reaches the
speed of sound at 56.7 rad/s on the 6 m rotors)."""
BASE = settings(database=None, deadline=None)
"""No example database (nothing written into the repository), no per-example deadline."""
NAN = math.nan


# --- strategies --------------------------------------------------------------------------
def _specials(low: float, high: float) -> list[float]:
    return [
        low,
        high,
        math.nextafter(low, -math.inf),
        math.nextafter(high, math.inf),
        0.0,
        -0.0,
        5e-324,
        -5e-324,
        2.2250738585072014e-308,
        1.7976931348623157e308,
        -1.7976931348623157e308,
        NAN,
        math.inf,
        -math.inf,
    ]


def any_float(low: float = -1e3, high: float = 1e3, plausible: tuple | None = None) -> Any:
    """Any float (NaN, +-inf, subnormal, huge, negative), the limits and the next float
    past them, and values inside ``[low, high]`` (and ``plausible``)."""
    options = [
        st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
        st.sampled_from(_specials(low, high)),
        st.floats(min_value=low, max_value=high),
    ]
    if plausible is not None:
        options.append(st.floats(min_value=plausible[0], max_value=plausible[1]))
    return st.one_of(*options)


def input_float(name: str) -> Any:
    low, high = INPUT_LIMITS[name]
    return any_float(low, high, PLAUSIBLE.get(name))


def pitch_values() -> Any:
    return st.fixed_dictionaries({f: input_float(f) for f in PITCH_FIELDS})


def flight_values() -> Any:
    targets = {
        "thrust_coefficient_target": any_float(0.0, 0.05),
        "beta_1c_target_rad": any_float(-0.2, 0.2),
        "beta_1s_target_rad": any_float(-0.2, 0.2),
    }
    return st.fixed_dictionaries(
        {**{f: input_float(f) for f in FLIGHT_FIELDS}, "trim_enabled": st.booleans(), **targets}
    )


def absorber_values(modes: Any = None) -> Any:
    return st.fixed_dictionaries(
        {
            "tuning_mode": st.one_of(st.sampled_from([0, 1]), st.integers(0, 255))
            if modes is None
            else modes,
            "natural_frequency_hz": input_float("absorber_natural_frequency_hz"),
            "stiffness_n_m": input_float("absorber_stiffness_n_m"),
            "damping_ratio": input_float("absorber_damping_ratio"),
        }
    )


def duck_number() -> Any:
    """What a Python caller might put in a float field: floats, ints in the float range,
    bools (refused: not a number)."""
    return st.one_of(
        any_float(),
        st.integers(min_value=-(2**1000), max_value=2**1000),
        st.integers(-5, 1500),
        st.booleans(),
    )


# --- the oracle --------------------------------------------------------------------------
def _valid(name: str, value: object) -> bool:
    """A finite real number (not a bool) in ``INPUT_LIMITS[name]`` (closed)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    low, high = INPUT_LIMITS[name]
    v = float(value)
    return math.isfinite(v) and low <= v <= high


def first_bad(given: dict[str, object]) -> str | None:
    """The first `Inputs` field of ``given`` that is not valid, in `INPUT_ORDER`."""
    return next((n for n in INPUT_ORDER if n in given and not _valid(n, given[n])), None)


def _same(a: object, b: object) -> bool:
    """Equal, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _event(name: str) -> None:
    """Tell hypothesis' statistics what an example did (when run by hypothesis)."""
    if currently_in_test_context():
        event(name)


def target_refusal(values: dict[str, Any]) -> bool:
    """Whether `solver.params.Flight` refuses the trim targets of a FlightState."""
    try:
        Flight(**{TARGET_FIELDS[f]: values[f] for f in TARGET_FIELDS})
    except ValueError:
        return True
    return False


def expected_reception(topic: str, values: dict[str, Any], has_absorber: bool) -> Any:
    """The `Inputs` fields the node takes from a message (a dict), or the field it must name
    when it refuses it (a str)."""
    if topic == "pitch_controls":
        given = {PITCH_FIELDS[f]: values[f] for f in PITCH_FIELDS}
        return first_bad(given) or given
    if topic == "flight_state":
        given = {FLIGHT_FIELDS[f]: values[f] for f in FLIGHT_FIELDS}
        bad = first_bad(given)
        if bad:
            return bad
        if values["trim_enabled"] and target_refusal(values):
            return "trim targets"
        return given
    mode = values["tuning_mode"]
    if not has_absorber or mode not in ABSORBER_SPRING:
        return "tuning_mode"
    message_field, input_field = ABSORBER_SPRING[mode]
    given = {
        input_field: values[message_field],
        "absorber_damping_ratio": values["damping_ratio"],
    }
    return first_bad(given) or given


# --- level 1: the conversions ------------------------------------------------------------
def _sent(msg: Any) -> dict[str, Any]:
    """A message's values by `Inputs` field name (and ``tuning_mode``)."""
    names = {**PITCH_FIELDS, **FLIGHT_FIELDS, "damping_ratio": "absorber_damping_ratio"}
    names |= {m: i for m, i in ABSORBER_SPRING.values()} | {"tuning_mode": "tuning_mode"}
    return {i: getattr(msg, m) for m, i in names.items() if hasattr(msg, m)}


def _check_conversion(convert: Callable[[Any], Inputs], msg: Any, expected: Any) -> None:
    """``convert(msg)`` gives the ``expected`` fields (a dict), or refuses naming the
    ``expected`` field (a str) and the value sent; no other exception."""
    try:
        inputs = convert(msg)
    except InputError as error:
        assert isinstance(expected, str), f"refused a valid message: {error}"
        assert error.field == expected, (error.field, expected, str(error))
        assert str(error).startswith(f"{expected}: ")
        assert _same(error.value, _sent(msg)[expected]), (error.value, msg)
        _event("refused")
        return
    assert isinstance(expected, dict), f"accepted, but {expected} is bad: {inputs}"
    got = inputs.given()
    assert got.keys() == expected.keys()
    assert all(_same(got[k], expected[k]) for k in got), (got, expected)
    _event("accepted")


def _message(cls: Any, values: dict[str, Any]) -> Any:
    msg = cls()
    for name, value in values.items():
        setattr(msg, name, value)
    return msg


@settings(BASE, max_examples=1500)
@given(values=pitch_values())
def test_pitch_controls_convert_or_name_the_bad_field(values: dict[str, Any]) -> None:
    msg = _message(PitchControl, values)
    expected = expected_reception("pitch_controls", values, has_absorber=True)
    _check_conversion(cv.pitch_inputs, msg, expected)


@settings(BASE, max_examples=1500)
@given(values=flight_values())
def test_flight_state_converts_or_names_the_bad_field(values: dict[str, Any]) -> None:
    msg = _message(FlightState, values)
    given = {FLIGHT_FIELDS[f]: values[f] for f in FLIGHT_FIELDS}
    _check_conversion(cv.flight_inputs, msg, first_bad(given) or given)
    # the trim targets: a Flight, or an InputError naming a FlightState field that Flight
    # refuses on its own
    try:
        flight = cv.flight_targets(msg)
    except InputError as error:
        assert target_refusal(values), f"refused valid targets: {error}"
        assert error.field in TARGET_FIELDS, error.field
        assert _same(error.value, values[error.field])
        with pytest.raises(ValueError):
            Flight(**{TARGET_FIELDS[error.field]: values[error.field]})
        return
    assert not target_refusal(values)
    assert flight == Flight(**{TARGET_FIELDS[f]: values[f] for f in TARGET_FIELDS})


@settings(BASE, max_examples=1500)
@given(values=absorber_values())
def test_absorber_command_converts_or_names_the_bad_field(values: dict[str, Any]) -> None:
    msg = _message(AbsorberCommand, values)
    expected = expected_reception("absorber_command", values, has_absorber=True)
    _check_conversion(cv.absorber_inputs, msg, expected)


@settings(BASE, max_examples=1000)
@given(
    pitch=st.fixed_dictionaries({f: duck_number() for f in PITCH_FIELDS}),
    flight=st.fixed_dictionaries({f: duck_number() for f in FLIGHT_FIELDS}),
    absorber=absorber_values(st.integers(min_value=-(2**70), max_value=2**70)),
)
def test_duck_typed_messages_of_any_numbers_convert_or_raise_input_error(
    pitch: dict[str, Any], flight: dict[str, Any], absorber: dict[str, Any]
) -> None:
    """Objects with the messages' attributes holding ints, bools or floats (what Python code,
    not the wire, can hand over); tuning_mode any int."""
    _check_conversion(
        cv.pitch_inputs, SimpleNamespace(**pitch), expected_reception("pitch_controls", pitch, True)
    )
    given = {FLIGHT_FIELDS[f]: flight[f] for f in FLIGHT_FIELDS}
    _check_conversion(cv.flight_inputs, SimpleNamespace(**flight), first_bad(given) or given)
    expected = expected_reception("absorber_command", absorber, True)
    _check_conversion(cv.absorber_inputs, SimpleNamespace(**absorber), expected)


# --- level 2: the node -------------------------------------------------------------------
NODE = {
    "azimuth_step_deg": 4.0,
    "air_loads": False,
    "control_mode": "external",
    "lockstep": True,
}
TYPES = {
    "pitch_controls": PitchControl,
    "flight_state": FlightState,
    "absorber_command": AbsorberCommand,
}
MAX_PER_TOPIC = 8
"""At most this many messages of a topic in a burst (the node's subscriptions keep 10)."""


def node_rotor_speed() -> Any:
    return input_float("rotor_speed_rad_s")


def in_range(name: str, plausible: tuple[float, float] | None = None) -> Any:
    """A valid value of an `Inputs` field: its closed range, often ``plausible``."""
    low, high = INPUT_LIMITS[name]
    options = [st.floats(min_value=low, max_value=high), st.sampled_from([low, high])]
    if plausible is not None:
        options.append(st.floats(min_value=plausible[0], max_value=plausible[1]))
    return st.one_of(*options)


def valid_values(topic: str) -> Any:
    """Messages the node takes at reception (a FlightState's rotor speed may still be one
    the step refuses: tip at the speed of sound, or 0)."""
    if topic == "pitch_controls":
        return st.fixed_dictionaries({f: in_range(f) for f in PITCH_FIELDS})
    if topic == "flight_state":
        return st.fixed_dictionaries(
            {
                "advance_ratio": in_range("advance_ratio"),
                "shaft_angle_rad": in_range("shaft_angle_rad"),
                "rotor_speed_rad_s": in_range("rotor_speed_rad_s", (1.0, 56.0)),
                "air_density_kg_m3": in_range("air_density_kg_m3"),
                "trim_enabled": st.booleans(),
                "thrust_coefficient_target": st.floats(0.0, 0.05),
                "beta_1c_target_rad": st.floats(-0.2, 0.2),
                "beta_1s_target_rad": st.floats(-0.2, 0.2),
            }
        )
    return st.fixed_dictionaries(
        {
            "tuning_mode": st.sampled_from([0, 1]),
            "natural_frequency_hz": in_range("absorber_natural_frequency_hz", (1.0, 20.0)),
            "stiffness_n_m": in_range("absorber_stiffness_n_m", (1e3, 1e5)),
            "damping_ratio": in_range("absorber_damping_ratio", (0.0, 0.5)),
        }
    )


def bursts(topics: tuple[str, ...]) -> Any:
    """Bursts of (topic, field values): valid messages and fuzzed ones, mixed."""
    flight = flight_values().flatmap(
        lambda v: node_rotor_speed().map(lambda w: {**v, "rotor_speed_rad_s": w})
    )
    fuzzed = {
        "pitch_controls": pitch_values(),
        "flight_state": flight,
        "absorber_command": absorber_values(),
    }
    strategies = {t: st.one_of(valid_values(t), fuzzed[t]) for t in topics}
    one = st.one_of(*(st.tuples(st.just(t), strategies[t]) for t in topics))
    return st.lists(one, min_size=1, max_size=12).filter(
        lambda burst: max(Counter(t for t, _ in burst).values()) <= MAX_PER_TOPIC
    )


@dataclass
class Client:
    """The test's side of the graph: a publisher per command topic and the advance client."""

    node: Node
    publishers: dict[str, Any] = field(default_factory=dict)
    advance: Any = None


@pytest.fixture
def client(ros_context: Context, executor: SingleThreadedExecutor) -> Iterator[Client]:
    node = Node("fuzz_client", context=ros_context)
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    c = Client(node)
    for topic, cls in TYPES.items():
        c.publishers[topic] = node.create_publisher(cls, topic, reliable)
    c.advance = node.create_client(Advance, "advance")
    executor.add_node(node)
    yield c
    node.destroy_node()


def _count_callbacks(sim_node: Any) -> Counter:
    """Wrap the node's command callbacks to count the messages it handled, by topic."""
    handled: Counter = Counter()
    for sub in sim_node.subscriptions:
        topic = sub.topic_name.lstrip("/")
        if topic in TYPES:
            inner = sub.callback

            def counted(msg: Any, inner: Any = inner, topic: str = topic) -> None:
                handled[topic] += 1
                inner(msg)

            sub.callback = counted
    return handled


def _inputs_in_force(sim_node: Any) -> dict[str, float]:
    inputs = sim_node.sim.inputs
    return {name: getattr(inputs, name) for name in INPUT_ORDER}


def run_burst(
    context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    preset: str,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    """One example: a fresh node, the burst, one advance request; the properties."""
    from rotor_sim_node.ros_node import RotorSimNode

    params = {**NODE, "preset": preset}
    sim_node = RotorSimNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
    )
    executor.add_node(sim_node)
    try:
        has_absorber = sim_node.sim.model.absorber is not None
        radius = sim_node.sim.model.rotor.radius_m
        handled = _count_callbacks(sim_node)
        assert spin_until(
            executor,
            lambda: (
                all(p.get_subscription_count() > 0 for p in client.publishers.values())
                and client.advance.service_is_ready()
            ),
        )
        before = _inputs_in_force(sim_node)
        rejected_before = dict(sim_node.counters.rejected)
        failed_before = sim_node.counters.failed_steps

        # what the node must make of the burst (the oracle), then the burst itself
        refused: Counter = Counter()
        last: dict[str, dict[str, Any]] = {}
        for topic, values in burst:
            outcome = expected_reception(topic, values, has_absorber)
            if isinstance(outcome, str):
                refused[topic] += 1
            else:
                last[topic] = outcome
            client.publishers[topic].publish(_message(TYPES[topic], values))
        sent = Counter(topic for topic, _ in burst)
        assert spin_until(executor, lambda: handled == sent), (handled, sent)
        for topic in TYPES:
            got = sim_node.counters.rejected[topic] - rejected_before[topic]
            assert got == refused[topic], (topic, got, refused[topic], burst)

        pending = {k: v for given in last.values() for k, v in given.items()}
        omega = pending.get("rotor_speed_rad_s")
        dpsi = math.radians(float(NODE["azimuth_step_deg"]))  # type: ignore[arg-type]
        refused_at_step = omega is not None and (
            not omega * MAX_TIME_STEP_S >= dpsi or omega * radius >= SPEED_OF_SOUND_M_S
        )
        time_before = sim_node.sim.time_s
        future = client.advance.call_async(Advance.Request(steps=steps))
        # ms, but minutes for the first step of a cold numba cache
        assert spin_until(executor, future.done, 300.0), "advance did not answer"
        reply = future.result()

        # it keeps stepping, its loads finite
        assert reply.success, reply.message
        assert reply.step_count == steps
        assert reply.time_s > time_before and reply.time_s == sim_node.sim.time_s
        for name, value in vars_of(reply.loads).items():
            assert math.isfinite(value), (name, value)

        # every refusal counted, in the counters and in /diagnostics' values
        counters = sim_node.counters
        if refused_at_step:
            refused["flight_state"] += 1
            _event("refused at the step")
        for topic in TYPES:
            assert counters.rejected[topic] - rejected_before[topic] == refused[topic], topic
        values = sim_node.diagnostics_values()
        for topic in TYPES:
            assert values[f"rejected_{topic}"] == str(counters.rejected[topic])
        assert values["rejected_inputs"] == str(sum(counters.rejected.values()))
        if sum(refused.values()):
            assert values["last_rejected_input"].split(": ")[0] in TYPES

        # the last accepted command of each topic in force (the flight state's fields dropped
        # if the step refused its rotor speed, the others kept; if a step failed, either)
        now = _inputs_in_force(sim_node)
        expected = dict(before)
        dropped = TOPIC_FIELDS["flight_state"] if refused_at_step else ()
        expected.update({k: float(v) for k, v in pending.items() if k not in dropped})
        spring = {"absorber_natural_frequency_hz", "absorber_stiffness_n_m"}
        derived = spring - pending.keys() if pending.keys() & spring else set()
        candidates = [expected] if counters.failed_steps == failed_before else [expected, before]
        if counters.failed_steps != failed_before:
            _event("a step failed")
        assert any(
            all(_same(now[k], want[k]) for k in INPUT_ORDER if k not in derived)
            for want in candidates
        ), (now, candidates, burst)
        _event(f"accepted {len(last)} of {len(sent)} topics")
    finally:
        executor.remove_node(sim_node)
        sim_node.destroy_node()


def vars_of(msg: Any) -> dict[str, float]:
    """The float fields of a message."""
    return {
        name: getattr(msg, name)
        for name, kind in msg.get_fields_and_field_types().items()
        if kind == "double"
    }


NODE_SETTINGS = settings(
    BASE, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)


@pytest.mark.ros
@settings(NODE_SETTINGS, max_examples=40)
@given(
    burst=bursts(("pitch_controls", "flight_state", "absorber_command")),
    steps=st.integers(1, 20),
)
def test_node_takes_fuzzed_pitch_and_flight_bursts_and_keeps_stepping(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    """The fixtures (context, executor, client) are shared by the examples; each example
    makes its own node."""
    run_burst(ros_context, executor, client, "stiff-inplane-baseline", burst, steps)


@pytest.mark.ros
@settings(NODE_SETTINGS, max_examples=30)
@given(burst=bursts(("absorber_command", "pitch_controls")), steps=st.integers(1, 20))
def test_node_with_an_absorber_takes_fuzzed_absorber_bursts_and_keeps_stepping(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    run_burst(ros_context, executor, client, "stiff-inplane-1rev-absorber", burst, steps)


# --- bugs found by the fuzz, fixed: their reproducers -------------------------------------
@pytest.mark.ros
@pytest.mark.parametrize("omega", [5e-324, 1e-160, 5.8e-94, 1e-11])
def test_a_tiny_rotor_speed_is_refused(
    ros_context: Context, executor: SingleThreadedExecutor, client: Client, omega: float
) -> None:
    """Minimal reproducer: one FlightState with a tiny positive rotor speed (in (0, 1000]:
    taken at reception), then ``advance``. Fixed means: refused (counted) at reception or at
    the step, the node steps on at the rotor speed it had, its stamps the simulation time."""
    from rotor_sim_node.ros_node import RotorSimNode

    params = {**NODE, "preset": "stiff-inplane-baseline"}
    sim_node = RotorSimNode(
        context=ros_context,
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()],
    )
    executor.add_node(sim_node)
    try:
        nominal = sim_node.sim.inputs.rotor_speed_rad_s
        assert spin_until(
            executor,
            lambda: (
                client.publishers["flight_state"].get_subscription_count() > 0
                and client.advance.service_is_ready()
            ),
        )
        msg = FlightState(rotor_speed_rad_s=omega, air_density_kg_m3=1.225)
        client.publishers["flight_state"].publish(msg)
        future = client.advance.call_async(Advance.Request(steps=3))
        assert spin_until(executor, future.done, 300.0)  # raises here while the bug is in
        reply = future.result()
        assert reply.success and reply.step_count == 3
        assert sim_node.counters.rejected["flight_state"] == 1
        assert sim_node.sim.inputs.rotor_speed_rad_s == nominal
        assert sim_node.sim.system.rotor_speed_rad_s == nominal
        assert reply.time_s == pytest.approx(3 * sim_node.sim.dt)
        assert cv.stamp_seconds(reply.loads.header) == pytest.approx(reply.time_s, abs=1e-9)
    finally:
        executor.remove_node(sim_node)
        sim_node.destroy_node()


def test_an_int_beyond_the_float_range_raises_input_error() -> None:
    msg = SimpleNamespace(
        collective_rad=10**400, lateral_cyclic_rad=0.0, longitudinal_cyclic_rad=0.0
    )
    with pytest.raises(InputError, match="collective_rad"):
        cv.pitch_inputs(msg)


# --- level 2 in air: the trimmed rotor, fuzzed flight states, and back --------------------
AIR_NODE = {"azimuth_step_deg": 4.0, "air_loads": True, "control_mode": "trim", "lockstep": True}
REVOLUTION_STEPS = 90  # at 4 deg


def air_bursts(other: str) -> Any:
    """Bursts of flight states (valid ones, which reach the aerodynamics and, with
    ``trim_enabled``, the trim, and fuzzed ones) and ``other`` messages (pitch controls,
    ignored in trim mode, or absorber commands, valid and fuzzed)."""
    flight = flight_values().flatmap(
        lambda v: node_rotor_speed().map(lambda w: {**v, "rotor_speed_rad_s": w})
    )
    fuzzed = {"pitch_controls": pitch_values(), "absorber_command": absorber_values()}
    one = st.one_of(
        st.tuples(st.just("flight_state"), st.one_of(valid_values("flight_state"), flight)),
        st.tuples(st.just(other), st.one_of(valid_values(other), fuzzed[other])),
    )
    return st.lists(one, min_size=1, max_size=6)


def _baseline_flight_state(sim_node: Any) -> FlightState:
    """The preset's flight state as a trim request, at the model's rotor speed."""
    flight, model = sim_node.session.model.flight, sim_node.session.model
    return FlightState(
        advance_ratio=flight.advance_ratio,
        shaft_angle_rad=flight.shaft_angle_rad,
        rotor_speed_rad_s=model.rotor.rotor_speed_rad_s,
        air_density_kg_m3=flight.air_density_kg_m3,
        trim_enabled=True,
        thrust_coefficient_target=flight.thrust_coefficient,
        beta_1c_target_rad=flight.beta_1c_rad,
        beta_1s_target_rad=flight.beta_1s_rad,
    )


def _one_per_rev(trimmed: Any) -> float:
    return float(trimmed.to_json()["root_lag_moment_harmonics"]["1"])


@pytest.mark.ros
@pytest.mark.slow
@settings(NODE_SETTINGS, max_examples=10)
@given(burst=air_bursts("pitch_controls"), steps=st.integers(1, 2 * REVOLUTION_STEPS))
def test_node_in_air_takes_fuzzed_flight_states_and_comes_back(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    run_air_burst(ros_context, executor, client, "stiff-inplane-baseline", burst, steps)


@pytest.mark.ros
@pytest.mark.slow
@settings(NODE_SETTINGS, max_examples=10)
@given(burst=air_bursts("absorber_command"), steps=st.integers(1, 2 * REVOLUTION_STEPS))
def test_node_with_an_absorber_in_air_takes_fuzzed_commands_and_comes_back(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    """As above with the 1/rev absorber preset and fuzzed absorber commands (a tuning below
    the rotor speed runs away: the envelope returns the node); back with its preset tuning."""
    run_air_burst(ros_context, executor, client, "stiff-inplane-1rev-absorber", burst, steps)


def run_air_burst(
    ros_context: Context,
    executor: SingleThreadedExecutor,
    client: Client,
    preset: str,
    burst: list[tuple[str, dict[str, Any]]],
    steps: int,
) -> None:
    """The baseline rotor with the air loads on, trimmed at start (control_mode trim): a burst
    of flight states (advance ratio, shaft angle, density and rotor speed reach the
    aerodynamics; ``trim_enabled`` ones the trim, targets in reach or not) and pitch controls,
    then ``advance``. It answers, with finite loads; every refusal is counted as at level 2; a
    step it cannot take or a flight beyond the envelope returns it to a good flight (counted),
    never a crash. Then the preset's flight state as a trim request (and the preset's absorber
    tuning): the node comes back, the trim on target (converged, or still settling when its
    revolutions ran out: a torsion transient at 13/rev the burst excited decays by only 1.6 %
    a revolution at 4 deg, `FlightSession.trim` flies on) and the 1/rev root lag moment the
    start-up trim's within 2 %: the trim's periodicity test bounds the change per revolution
    by 1e-3, and 1L (1 % damping) shrinks a transient by only 1.1 a revolution, so up to
    1e-3 / (1 - 1 / 1.1) = 1.1 % of one may remain (seen: 1.1 %), plus 0.2 % between trims."""
    from rotor_sim_node.ros_node import RotorSimNode

    params = {**AIR_NODE, "preset": preset}
    sim_node = RotorSimNode(
        context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]
    )
    executor.add_node(sim_node)
    try:
        session = sim_node.session
        has_absorber = session.has_absorber
        assert session.last_trim is not None and session.last_trim.converged
        start_nm = _one_per_rev(session.last_trim)
        handled = _count_callbacks(sim_node)
        assert spin_until(
            executor,
            lambda: (
                all(p.get_subscription_count() > 0 for p in client.publishers.values())
                and client.advance.service_is_ready()
            ),
        )
        rejected_before = dict(sim_node.counters.rejected)
        refused: Counter = Counter()
        for topic, values in burst:
            if isinstance(expected_reception(topic, values, has_absorber), str):
                refused[topic] += 1
            client.publishers[topic].publish(_message(TYPES[topic], values))
        sent = Counter(topic for topic, _ in burst)
        assert spin_until(executor, lambda: handled == sent), (handled, sent)
        for topic in TYPES:
            got = sim_node.counters.rejected[topic] - rejected_before[topic]
            assert got == refused[topic], (topic, got, refused[topic], burst)

        future = client.advance.call_async(Advance.Request(steps=steps))
        assert spin_until(executor, future.done, 300.0), "advance did not answer"
        reply = future.result()
        assert reply.success or reply.message, reply
        for name, value in vars_of(reply.loads).items():
            assert math.isfinite(value), (name, value)
        counters = sim_node.counters
        if counters.recoveries:
            _event("returned to a good flight")
        if session.last_trim is not None and not session.last_trim.converged:
            _event("a trim that did not converge")

        # sane inputs again: the node comes back
        client.publishers["flight_state"].publish(_baseline_flight_state(sim_node))
        sane = Counter({"flight_state": 1})
        absorber = session.model.absorber
        if absorber is not None:
            tuning = AbsorberCommand(
                tuning_mode=AbsorberCommand.TUNE_BY_FREQUENCY,
                natural_frequency_hz=absorber.natural_frequency_hz,
                damping_ratio=absorber.damping_ratio,
            )
            client.publishers["absorber_command"].publish(tuning)
            sane["absorber_command"] = 1
        assert spin_until(executor, lambda: handled == sent + sane), (handled, sent + sane)
        future = client.advance.call_async(Advance.Request(steps=REVOLUTION_STEPS))
        assert spin_until(executor, future.done, 300.0), "advance did not answer"
        reply = future.result()
        assert reply.success, reply.message
        assert session.last_trim is not None and session.last_trim.on_target, (
            session.last_trim.message if session.last_trim else None
        )
        if not session.last_trim.converged:
            _event("back on target, not yet periodic")
        flight = session.model.flight
        inputs = sim_node.sim.inputs
        assert inputs.advance_ratio == flight.advance_ratio
        assert inputs.shaft_angle_rad == flight.shaft_angle_rad
        assert inputs.air_density_kg_m3 == flight.air_density_kg_m3
        assert inputs.rotor_speed_rad_s == session.model.rotor.rotor_speed_rad_s
        if absorber is not None:
            assert inputs.absorber_natural_frequency_hz == absorber.natural_frequency_hz
            assert inputs.absorber_damping_ratio == absorber.damping_ratio
        assert _one_per_rev(session.last_trim) == pytest.approx(start_nm, rel=0.02)
        for name, value in vars_of(reply.loads).items():
            assert math.isfinite(value), (name, value)
    finally:
        executor.remove_node(sim_node)
        sim_node.destroy_node()
