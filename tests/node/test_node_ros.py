"""The rotor_sim node in an in-process graph (private Context, explicit executor, no launch).

A small controller node commands pitch and reads the loads back; parameters are validated at
start and at run time; bad messages are refused while the node keeps stepping; the namespace
remap moves the relative topics; the root wrench carries RotorLoads' root moment; the trim
mode trims and latches TrimState; a failed step is reported and the node steps on.
Small model, coarse step: stiff-inplane-baseline at 4 deg (90 steps per revolution).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import pytest
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from rotor_sim_node import ros_node
from rotor_sim_node.conversions import stamp_seconds
from rotor_sim_node.ros_node import RotorSimNode
from solver.simulation import StepFailedError
from tests.node.ros_helpers import spin_until

pytestmark = pytest.mark.ros

from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rotor_sim_msgs.msg import LoadHarmonics, PitchControl, RotorLoads, TrimState  # noqa: E402

FAST = {
    "preset": "stiff-inplane-baseline",
    "azimuth_step_deg": 4.0,
    "air_loads": False,
    "control_mode": "external",
    "real_time_factor": 5.0,  # paced: a free-running node would starve the test's subscriber
}
BEST_EFFORT = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def make_node(context: Context, cli_args: list[str] | None = None, **params: Any) -> RotorSimNode:
    values = {**FAST, **params}
    return RotorSimNode(
        context=context,
        cli_args=cli_args,
        parameter_overrides=[Parameter(k, value=v) for k, v in values.items()],
    )


@pytest.fixture
def client(ros_context: Context, executor: SingleThreadedExecutor) -> Iterator[Node]:
    node = Node("test_controller", context=ros_context)
    executor.add_node(node)
    yield node
    node.destroy_node()


def diagnostics_of(msg: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in msg.status[0].values}


def test_controller_commands_pitch_and_loads_follow_the_collective(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context, air_loads=True, publish_every=3)
    executor.add_node(sim_node)
    loads: list[RotorLoads] = []
    client.create_subscription(RotorLoads, "rotor_loads", loads.append, BEST_EFFORT)
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0 and bool(loads))

    def flap_moment_at(collective_deg: float) -> float:
        msg = PitchControl(collective_rad=math.radians(collective_deg))
        pitch.publish(msg)
        # from the step the node took it (delivery takes wall time: more on a loaded machine)
        in_force = msg.collective_rad
        assert spin_until(executor, lambda: sim_node.sim.inputs.collective_rad == in_force)
        sent_at = sim_node.sim.time_s
        settle_s, window_s = 1.0, 0.4  # 5 revolutions, then 2 averaged
        assert spin_until(
            executor, lambda: stamp_seconds(loads[-1].header) > sent_at + settle_s + window_s
        )
        window = [
            m.root_flap_moment_hub_nm
            for m in loads
            if sent_at + settle_s < stamp_seconds(m.header) <= sent_at + settle_s + window_s
        ]
        assert len(window) > 20
        return sum(window) / len(window)

    low, high = flap_moment_at(2.0), flap_moment_at(8.0)
    assert sim_node.sim.inputs.collective_rad == pytest.approx(math.radians(8.0))
    # more collective, more lift, the blade bends up more: the flap moment grows markedly
    assert high > low + 1000.0, (low, high)
    sim_node.destroy_node()


def test_run_time_parameter_refused_with_its_reason(ros_context: Context) -> None:
    node = make_node(ros_context)
    [result] = node.set_parameters([Parameter("control_mode", value="fly")])
    assert not result.successful
    assert "control_mode" in result.reason and "external" in result.reason
    [result] = node.set_parameters([Parameter("control_mode", value="trim")])
    assert not result.successful and "air loads" in result.reason  # air_loads is false here
    [result] = node.set_parameters([Parameter("real_time_factor", value=-1.0)])
    assert not result.successful and "real_time_factor" in result.reason
    [result] = node.set_parameters([Parameter("publish_every", value=0)])
    assert not result.successful and "publish_every" in result.reason
    [result] = node.set_parameters([Parameter("real_time_factor", value=2.0)])
    assert result.successful
    assert node.get_parameter("real_time_factor").value == 2.0
    node.destroy_node()


@pytest.mark.parametrize("name, value", [("preset", "uniform-blade"), ("azimuth_step_deg", 2.0)])
def test_read_only_parameter_refused(ros_context: Context, name: str, value: Any) -> None:
    node = make_node(ros_context)
    [result] = node.set_parameters([Parameter(name, value=value)])
    assert not result.successful and "read-only" in result.reason
    node.destroy_node()


@pytest.mark.parametrize(
    "params, reason",
    [
        ({"preset": "no-such-preset"}, "preset"),
        ({"control_mode": "fly"}, "control_mode"),
        ({"azimuth_step_deg": 0.0}, "azimuth_step_deg"),
    ],
)
def test_bad_parameter_at_start_refused(
    ros_context: Context, params: dict[str, Any], reason: str
) -> None:
    with pytest.raises(InvalidParameterValueException, match=reason):
        make_node(ros_context, **params)


@pytest.mark.parametrize(
    "params, reason",
    [
        ({"control_mode": "trim"}, "air loads"),
        ({"air_loads": True, "azimuth_step_deg": 7.0}, "whole number"),
    ],
)
def test_inconsistent_parameters_at_start_refused(
    ros_context: Context, params: dict[str, Any], reason: str
) -> None:
    with pytest.raises(ValueError, match=reason):
        make_node(ros_context, **params)


def test_nan_and_out_of_range_messages_refused_while_the_node_keeps_publishing(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    # diagnostic_msgs: the ros-jazzy-diagnostic-msgs wheel (not yet in pyproject.toml)
    diagnostic_msgs = pytest.importorskip("diagnostic_msgs.msg")
    sim_node = make_node(ros_context, publish_every=5)
    executor.add_node(sim_node)
    loads: list[RotorLoads] = []
    diagnostics: list[Any] = []
    client.create_subscription(RotorLoads, "rotor_loads", loads.append, BEST_EFFORT)
    client.create_subscription(
        diagnostic_msgs.DiagnosticArray, "/diagnostics", diagnostics.append, RELIABLE
    )
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0 and bool(loads))
    good = math.radians(3.0)
    pitch.publish(PitchControl(collective_rad=good))
    assert spin_until(executor, lambda: sim_node.sim.inputs.collective_rad == good)

    pitch.publish(PitchControl(collective_rad=math.nan))
    pitch.publish(PitchControl(collective_rad=1.0))  # 57 deg: beyond +-30 deg
    assert spin_until(executor, lambda: sum(sim_node.counters.rejected.values()) == 2)
    before = stamp_seconds(loads[-1].header)
    assert spin_until(executor, lambda: stamp_seconds(loads[-1].header) > before + 0.5)
    assert sim_node.sim.inputs.collective_rad == good  # stepping on the last good input

    n = len(diagnostics)
    assert spin_until(executor, lambda: len(diagnostics) > n, timeout_s=5.0)
    values = diagnostics_of(diagnostics[-1])
    assert values["rejected_pitch_controls"] == "2"
    assert values["rejected_inputs"] == "2"
    assert "collective_rad" in values["last_rejected_input"]
    assert diagnostics[-1].status[0].level == diagnostic_msgs.DiagnosticStatus.WARN
    for key in ("step_time_mean_us", "achieved_real_time_factor", "overruns"):
        assert key in values
    assert int(values["newton_iterations_max"]) >= 1
    sim_node.destroy_node()


def test_absorber_command_to_a_model_without_absorber_refused(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    from rotor_sim_msgs.msg import AbsorberCommand

    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    command = client.create_publisher(AbsorberCommand, "absorber_command", 10)
    assert spin_until(executor, lambda: command.get_subscription_count() > 0)
    command.publish(AbsorberCommand(natural_frequency_hz=7.0, damping_ratio=0.01))
    assert spin_until(executor, lambda: sim_node.counters.rejected["absorber_command"] == 1)
    assert "no absorber" in sim_node.counters.last_rejection
    sim_node.destroy_node()


def test_namespace_remap_puts_the_topics_under_x(
    ros_context: Context, executor: SingleThreadedExecutor
) -> None:
    sim_node = make_node(ros_context, cli_args=["--ros-args", "-r", "__ns:=/x"])
    assert sim_node.get_namespace() == "/x"
    published = {n for n, _ in sim_node.get_publisher_names_and_types_by_node("rotor_sim", "/x")}
    subscribed = {n for n, _ in sim_node.get_subscriber_names_and_types_by_node("rotor_sim", "/x")}
    for topic in (
        "rotor_loads",
        "absorber_state",
        "blade_deflection",
        "load_harmonics",
        "trim_state",
        "root_wrench",
    ):
        assert f"/x/{topic}" in published
    assert {"/clock", "/diagnostics"} <= published  # global
    assert {"/x/pitch_controls", "/x/flight_state", "/x/absorber_command"} <= subscribed
    sim_node.destroy_node()


def test_root_wrench_carries_the_root_moment_of_rotor_loads(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context, air_loads=True, publish_every=7)
    executor.add_node(sim_node)
    loads: dict[float, RotorLoads] = {}
    wrenches: dict[float, WrenchStamped] = {}

    def on_loads(m: Any) -> None:
        loads.setdefault(stamp_seconds(m.header), m)

    def on_wrench(m: Any) -> None:
        wrenches.setdefault(stamp_seconds(m.header), m)

    client.create_subscription(RotorLoads, "rotor_loads", on_loads, RELIABLE)
    client.create_subscription(WrenchStamped, "root_wrench", on_wrench, RELIABLE)
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0)
    pitch.publish(PitchControl(collective_rad=math.radians(8.0), lateral_cyclic_rad=0.05))
    assert spin_until(executor, lambda: len(set(loads) & set(wrenches)) > 50)
    for t in sorted(set(loads) & set(wrenches))[-40:]:
        r, w = loads[t], wrenches[t]
        assert w.header.frame_id == "hub"
        assert w.wrench.torque.x == r.root_torsion_moment_hub_nm
        assert w.wrench.torque.y == -r.root_flap_moment_hub_nm
        assert w.wrench.torque.z == r.root_lag_moment_hub_nm
        f = w.wrench.force
        blade = (r.root_axial_force_n, r.root_lag_shear_n, r.root_flap_shear_n)
        assert math.hypot(f.x, f.y, f.z) == pytest.approx(math.hypot(*blade), rel=1e-12)
        assert f.x == pytest.approx(r.root_axial_force_n, rel=1e-2)  # radial: nearly axial
    sim_node.destroy_node()


def test_trim_mode_trims_at_start_latches_trim_state_and_holds_the_controls(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context, air_loads=True, control_mode="trim")
    executor.add_node(sim_node)
    held = sim_node.sim.inputs
    trims: list[TrimState] = []
    harmonics: list[LoadHarmonics] = []
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    client.create_subscription(TrimState, "trim_state", trims.append, latched)
    client.create_subscription(LoadHarmonics, "load_harmonics", harmonics.append, RELIABLE)
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    assert spin_until(executor, lambda: bool(trims) and len(harmonics) >= 2)
    trim = trims[-1]
    assert trim.converged
    assert trim.collective_rad == held.collective_rad
    assert abs(trim.thrust_coefficient - trim.thrust_coefficient_target) <= 1e-5
    assert len(harmonics[-1].root_lag_amplitude_nm) == 4
    assert harmonics[-1].revolution == harmonics[-2].revolution + 1
    # pitch commands are ignored in trim mode: the trimmed controls are held
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0)
    pitch.publish(PitchControl(collective_rad=0.1))
    assert spin_until(executor, lambda: sim_node.counters.ignored_pitch == 1)
    assert sim_node.sim.inputs.collective_rad == held.collective_rad
    sim_node.destroy_node()


def test_failed_step_is_reported_and_the_node_steps_on(
    ros_context: Context, executor: SingleThreadedExecutor, monkeypatch: pytest.MonkeyPatch
) -> None:
    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    real_step = sim_node.sim.step
    calls: list[int] = []

    def step(*args: Any, substeps: int = 1, **kwargs: Any) -> Any:
        calls.append(substeps)
        # the first step fails at every substep count (1, 2, 4, 8), as a diverging Newton
        # would; the next fails at the full step only and is done in 2 substeps
        if len(calls) <= 4 or len(calls) == 5:
            raise StepFailedError(sim_node.sim.time_s, 12, 1.0, "no Newton convergence")
        return real_step(*args, substeps=substeps, **kwargs)

    monkeypatch.setattr(sim_node.sim, "step", step)
    assert spin_until(executor, lambda: sim_node.counters.steps > 100)
    assert calls[:6] == [1, 2, 4, 8, 1, 2]
    values = sim_node.diagnostics_values()
    assert values["failed_steps"] == "1"
    assert "failed cut into 2, 4, 8 substeps too" in values["last_failed_step"]
    assert values["retried_steps"] == "1"
    assert "done in 2 substeps of 2 deg" in values["last_retried_step"]
    assert not sim_node.counters.stalled
    sim_node.destroy_node()


def test_duration_s_stops_after_that_simulated_time(
    ros_context: Context, executor: SingleThreadedExecutor
) -> None:
    sim_node = make_node(ros_context, duration_s=0.5)
    executor.add_node(sim_node)
    assert spin_until(executor, lambda: sim_node.finished)
    assert sim_node.sim.time_s == pytest.approx(0.5, abs=0.6 * sim_node.sim.dt)
    assert ros_node.NODE_NAME == sim_node.get_name()
    sim_node.destroy_node()


def test_a_best_effort_command_publisher_is_reported(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    """The command subscriptions are reliable: a best-effort publisher cannot reach them, and
    the node says so (its one QoS event handler per subscription) in /diagnostics."""
    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    client.create_publisher(PitchControl, "pitch_controls", BEST_EFFORT)
    assert spin_until(executor, lambda: bool(sim_node.incompatible_publishers))
    assert sim_node.incompatible_publishers == {"pitch_controls": 1}
    assert sim_node.diagnostics_values()["incompatible_qos_publishers"] == "pitch_controls 1"
    sim_node.destroy_node()
