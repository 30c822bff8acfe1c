"""A message published by a child process reaches a subscriber in the test process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from rotor_sim_node.interfaces import message_class
from tests.node.ros_helpers import spin_until
from tests.node.samples import assert_same_message, sample_message

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
TYPE_NAME = "rotor_sim_msgs/msg/RotorLoads"


def test_message_from_another_process_arrives_intact(monkeypatch: pytest.MonkeyPatch) -> None:
    # Discovery on this host only, on a domain of this test run's own.
    domain = str(101 + os.getpid() % 100)  # 101..200, apart from the in-process tests
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", domain)
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    child = subprocess.Popen(
        [sys.executable, "-m", "tests.node.publisher_child", "11", "30"],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    context = Context()
    rclpy.init(context=context, domain_id=int(domain))
    executor = SingleThreadedExecutor(context=context)
    node = Node("cross_process_listener", context=context)
    executor.add_node(node)
    received: list[Any] = []
    node.create_subscription(message_class(TYPE_NAME), "/cross_process/loads", received.append, 10)
    try:
        arrived = spin_until(executor, lambda: bool(received), timeout_s=25.0)
        if not arrived:
            child.kill()
            _, err = child.communicate(timeout=10)
            pytest.fail(f"nothing received from the child process; its stderr:\n{err}")
        assert_same_message(sample_message(TYPE_NAME, seed=11), received[0])
    finally:
        node.destroy_node()
        executor.shutdown()
        context.try_shutdown()
        child.kill()
        child.communicate(timeout=10)
