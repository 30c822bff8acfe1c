"""Lockstep: the node steps only through the ``advance`` service (rotor_sim_msgs/srv/Advance).

In-process graph (private Context, explicit executor, no launch): a client advances N steps
and gets the time N dt and the loads; a pitch command sent before a request is in force for
it; two fresh nodes driven by the same commands and requests answer identically; bad requests
are refused; the service moves with the namespace. Small model, coarse step:
stiff-inplane-baseline at 4 deg (90 steps per revolution).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import pytest
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from rotor_sim_node.conversions import stamp_seconds
from rotor_sim_node.ros_node import RotorSimNode
from tests.node.ros_helpers import spin_until

pytestmark = pytest.mark.ros

from rotor_sim_msgs.msg import PitchControl, RotorLoads  # noqa: E402
from rotor_sim_msgs.srv import Advance  # noqa: E402

LOCKSTEP = {
    "preset": "stiff-inplane-baseline",
    "azimuth_step_deg": 4.0,
    "air_loads": False,
    "control_mode": "external",
    "lockstep": True,
}
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def make_node(context: Context, namespace: str = "", **params: Any) -> RotorSimNode:
    values = {**LOCKSTEP, **params}
    return RotorSimNode(
        context=context,
        namespace=namespace,
        parameter_overrides=[Parameter(k, value=v) for k, v in values.items()],
    )


@pytest.fixture
def client(ros_context: Context, executor: SingleThreadedExecutor) -> Iterator[Node]:
    node = Node("cosim_client", context=ros_context)
    executor.add_node(node)
    yield node
    node.destroy_node()


def advance(executor: SingleThreadedExecutor, service: Any, steps: int) -> Any:
    """Call ``advance`` and spin until it answers; the response."""
    assert spin_until(executor, service.service_is_ready)
    future = service.call_async(Advance.Request(steps=steps))
    assert spin_until(executor, future.done, 60.0), "advance did not answer"
    return future.result()


def test_advance_takes_n_steps_and_answers_time_and_loads(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    loads: list[RotorLoads] = []
    client.create_subscription(RotorLoads, "rotor_loads", loads.append, RELIABLE)
    service = client.create_client(Advance, "advance")
    assert spin_until(executor, service.service_is_ready)
    spin_until(executor, lambda: False, 0.3)  # the timer does not step in lockstep
    assert sim_node.sim.time_s == 0.0 and sim_node.counters.steps == 0 and not loads

    n = 45
    reply = advance(executor, service, n)
    dt = sim_node.sim.dt
    assert reply.success and reply.message == ""
    assert reply.time_s == pytest.approx(n * dt, rel=1e-12)
    assert reply.step_count == n
    assert stamp_seconds(reply.loads.header) == pytest.approx(n * dt, abs=1e-9)
    assert reply.loads.azimuth_rad == pytest.approx(math.radians(4.0 * n))
    assert reply.loads.root_axial_force_n > 0.0  # centrifugal tension
    assert spin_until(executor, lambda: len(loads) == n)  # per-step topics as usual
    assert loads[-1] == reply.loads

    reply = advance(executor, service, 2 * n)
    assert reply.success and reply.step_count == 3 * n
    assert reply.time_s == pytest.approx(3 * n * dt, rel=1e-12)
    sim_node.destroy_node()


def test_pitch_sent_before_a_request_is_in_force_for_it(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    pitch = client.create_publisher(PitchControl, "pitch_controls", 10)
    service = client.create_client(Advance, "advance")
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0)
    assert advance(executor, service, 3).success
    assert sim_node.sim.inputs.collective_rad != pytest.approx(math.radians(8.0))

    pitch.publish(PitchControl(collective_rad=math.radians(8.0)))
    reply = advance(executor, service, 1)  # no spin between the command and the request
    assert reply.success
    assert sim_node.sim.inputs.collective_rad == pytest.approx(math.radians(8.0))
    assert sim_node.counters.steps == 4
    sim_node.destroy_node()


def drive(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node, namespace: str
) -> list[Any]:
    """A fresh node under ``namespace`` driven by one fixed sequence; its responses."""
    sim_node = make_node(ros_context, namespace, air_loads=True, publish_every=5)
    executor.add_node(sim_node)
    pitch = client.create_publisher(PitchControl, f"{namespace}/pitch_controls", 10)
    service = client.create_client(Advance, f"{namespace}/advance")
    assert spin_until(executor, lambda: pitch.get_subscription_count() > 0)
    replies = [advance(executor, service, 10)]
    for k, collective_deg in enumerate((6.0, 9.0, 4.0)):
        pitch.publish(
            PitchControl(
                collective_rad=math.radians(collective_deg),
                lateral_cyclic_rad=math.radians(0.5 * k),
                longitudinal_cyclic_rad=math.radians(-1.0 + k),
            )
        )
        replies.append(advance(executor, service, 30 + 7 * k))
    replies.append(advance(executor, service, 90))
    assert all(reply.success for reply in replies)
    client.destroy_publisher(pitch)
    client.destroy_client(service)
    executor.remove_node(sim_node)
    sim_node.destroy_node()
    return replies


def test_lockstep_is_deterministic(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    first = drive(ros_context, executor, client, "/run_a")
    second = drive(ros_context, executor, client, "/run_b")
    assert first == second
    assert first[-1].step_count == 10 + 30 + 37 + 44 + 90
    # the commands mattered: the flap moment differs between the requests
    assert len({reply.loads.root_flap_moment_hub_nm for reply in first}) == len(first)


def test_bad_requests_refused_with_a_message(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context)
    executor.add_node(sim_node)
    service = client.create_client(Advance, "advance")
    for steps in (0, Advance.Request.MAX_STEPS + 1):
        reply = advance(executor, service, steps)
        assert not reply.success
        assert "steps" in reply.message and str(steps) in reply.message
        assert reply.time_s == 0.0 and reply.step_count == 0
    assert sim_node.counters.steps == 0
    assert advance(executor, service, 1).success
    sim_node.destroy_node()


def test_advance_refused_when_not_in_lockstep(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context, lockstep=False, real_time_factor=1.0)
    executor.add_node(sim_node)
    service = client.create_client(Advance, "advance")
    reply = advance(executor, service, 5)
    assert not reply.success and "lockstep is false" in reply.message
    sim_node.destroy_node()


def test_lockstep_read_only_and_service_moves_with_the_namespace(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = RotorSimNode(
        context=ros_context,
        cli_args=["--ros-args", "-r", "__ns:=/x"],
        parameter_overrides=[Parameter(k, value=v) for k, v in LOCKSTEP.items()],
    )
    executor.add_node(sim_node)
    [result] = sim_node.set_parameters([Parameter("lockstep", value=False)])
    assert not result.successful and "read-only" in result.reason
    reply = advance(executor, client.create_client(Advance, "/x/advance"), 2)
    assert reply.success and reply.step_count == 2
    sim_node.destroy_node()


def test_advance_stops_at_the_end_of_duration(
    ros_context: Context, executor: SingleThreadedExecutor, client: Node
) -> None:
    sim_node = make_node(ros_context)
    dt = sim_node.sim.dt
    sim_node.destroy_node()
    sim_node = make_node(ros_context, duration_s=10 * dt)
    executor.add_node(sim_node)
    service = client.create_client(Advance, "advance")
    reply = advance(executor, service, 25)
    assert not reply.success and "duration_s" in reply.message
    assert reply.step_count == 10 and sim_node.finished
    reply = advance(executor, service, 1)
    assert not reply.success and "finished" in reply.message
    sim_node.destroy_node()
