"""A message published by a child process reaches a subscriber in the test process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from rotor_sim_node.interfaces import message_class
from tests.node.ros_helpers import cross_process_graph, spin_until
from tests.node.samples import assert_same_message, sample_message

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
TYPE_NAME = "rotor_sim_msgs/msg/RotorLoads"


def test_message_from_another_process_arrives_intact(monkeypatch: pytest.MonkeyPatch) -> None:
    # discovery on this host only, on a domain of this run's own, apart from the in-process
    # tests and the other cross-process ones
    context, executor, node = cross_process_graph(monkeypatch, 101, "cross_process_listener")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    child = subprocess.Popen(
        [sys.executable, "-m", "tests.node.publisher_child", "11", "30"],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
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
