"""Child process of the cross-process test: publishes one sample RotorLoads repeatedly.

Run as ``python -m tests.node.publisher_child SEED SECONDS``; exits after SECONDS.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.node import Node

from rotor_sim_node.interfaces import message_class
from tests.node.samples import sample_message

TYPE_NAME = "rotor_sim_msgs/msg/RotorLoads"


def main() -> int:
    seed, seconds = int(sys.argv[1]), float(sys.argv[2])
    context = Context()
    rclpy.init(context=context)
    node = Node("cross_process_talker", context=context)
    publisher = node.create_publisher(message_class(TYPE_NAME), "/cross_process/loads", 10)
    message = sample_message(TYPE_NAME, seed=seed)
    print("ready", flush=True)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        publisher.publish(message)
        time.sleep(0.02)
    node.destroy_node()
    context.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
