"""Small helpers for launch-free ROS 2 tests."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node


def spin_until(executor: Executor, done: Callable[[], bool], timeout_s: float = 10.0) -> bool:
    """Spin ``executor`` until ``done()`` is true or ``timeout_s`` (s) passes; return ``done()``."""
    end = time.monotonic() + timeout_s
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return done()


def cross_process_graph(
    monkeypatch: Any, first_domain: int, node_name: str
) -> tuple[Context, SingleThreadedExecutor, Node]:
    """A node of this process that talks to child processes started after this call: discovery
    on this host only (LOCALHOST, no static peers), on a ROS domain of this test run's own
    (``first_domain`` + pid % 30, so that parallel runs on one host do not meet)."""
    domain = first_domain + os.getpid() % 30
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    executor = SingleThreadedExecutor(context=context)
    node = Node(node_name, context=context)
    executor.add_node(node)
    return context, executor, node
