"""Every rotor_sim_msgs type crosses a real in-process ROS 2 graph intact."""

from __future__ import annotations

from typing import Any

import pytest
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy

from rotor_sim_node.interfaces import ROTOR_SIM_MESSAGE_TYPES, message_class
from tests.node.ros_helpers import spin_until
from tests.node.samples import assert_same_message, sample_message

pytestmark = pytest.mark.ros

# Transient-local so a message published before discovery completes still arrives.
LATCHED = QoSProfile(
    depth=1,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)


@pytest.mark.parametrize("type_name", ROTOR_SIM_MESSAGE_TYPES)
def test_message_published_by_one_node_arrives_intact_at_another(
    type_name: str, ros_context: Context, executor: SingleThreadedExecutor
) -> None:
    talker = Node("sample_talker", context=ros_context)
    listener = Node("sample_listener", context=ros_context)
    executor.add_node(talker)
    executor.add_node(listener)
    cls = message_class(type_name)
    received: list[Any] = []
    listener.create_subscription(cls, "/sample", received.append, LATCHED)
    publisher = talker.create_publisher(cls, "/sample", LATCHED)
    sent = sample_message(type_name, seed=7)

    assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 10.0)
    publisher.publish(sent)
    assert spin_until(executor, lambda: bool(received), 10.0), f"no {type_name} received"

    assert len(received) == 1
    assert received[0] == sent
    assert_same_message(sent, received[0])
    talker.destroy_node()
    listener.destroy_node()


def test_sample_messages_fill_every_field_with_a_non_default_value() -> None:
    """Guard for the round-trip tests: a default-valued field would pass any round trip."""
    for type_name in ROTOR_SIM_MESSAGE_TYPES:
        default = message_class(type_name)()
        sample = sample_message(type_name)
        for name in default.get_fields_and_field_types():
            assert getattr(sample, name) != getattr(default, name), f"{type_name}.{name}"
