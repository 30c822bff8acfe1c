"""The QoS profiles of rotor-sim's topics, by purpose (the reasons: `rotor_sim_node.ros_node`).

COMMAND_QOS: reliable, keep last 10, volatile: a command is not lost on a healthy link and a
late subscriber gets no stale commands. STREAM_QOS: the same: a reliable writer matches
reliable and best-effort readers, and keep-last never blocks the writer. LATCHED_QOS:
reliable, keep last 1, transient local: a late subscriber gets the last message.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
