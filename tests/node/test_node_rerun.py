"""The node's ``rerun`` parameters: a lockstep node with ``rerun:=save`` writes an .rrd whose
time series are the loads it published (read back with ``rr.chunk.RrdReader`` through
`tests.node.test_rerun_stream.Rrd`), stamped with the same simulation times; bad values are
refused at start with the parameter's name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from rotor_sim_node.conversions import stamp_seconds
from rotor_sim_node.ros_node import RotorSimNode
from tests.node.ros_helpers import spin_until
from tests.node.test_node_lockstep import advance
from tests.node.test_rerun_stream import Rrd

pytestmark = pytest.mark.ros

from rotor_sim_msgs.msg import RotorLoads  # noqa: E402
from rotor_sim_msgs.srv import Advance  # noqa: E402

LOCKSTEP = {
    "preset": "stiff-inplane-1rev-absorber",
    "azimuth_step_deg": 4.0,
    "air_loads": False,
    "control_mode": "external",
    "lockstep": True,
}


def _node(context: Context, **params: Any) -> RotorSimNode:
    values = {**LOCKSTEP, **params}
    return RotorSimNode(
        context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()]
    )


def test_rerun_save_holds_the_published_loads(
    ros_context: Context, executor: SingleThreadedExecutor, tmp_path: Path
) -> None:
    path = tmp_path / "run.rrd"
    sim_node = _node(ros_context, rerun="save", rerun_target=str(path), publish_every=3)
    client = Node("viewer_client", context=ros_context)
    executor.add_node(sim_node)
    executor.add_node(client)
    loads: list[RotorLoads] = []
    client.create_subscription(
        RotorLoads,
        "rotor_loads",
        loads.append,
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE),
    )
    service = client.create_client(Advance, "advance")
    assert advance(executor, service, 90).success  # one revolution
    assert spin_until(executor, lambda: len(loads) == 30)
    sim_node.destroy_node()
    client.destroy_node()
    rrd = Rrd(path)
    times, values = rrd.scalars("loads/root/lag_moment_hub_nm")
    stamps = np.array([round(stamp_seconds(m.header) * 1e9) for m in loads])
    np.testing.assert_array_equal(times, stamps)  # every published step, and only those
    np.testing.assert_array_equal(values, [m.root_lag_moment_hub_nm for m in loads])
    assert "rotor/blade" in rrd.temporal_entities
    assert rrd.blueprints


@pytest.mark.parametrize(
    ("params", "text"),
    [
        ({"rerun": "off"}, "rerun"),
        ({"rerun": "save", "rerun_target": ""}, "rerun_target"),
        ({"rerun": "serve", "rerun_web_port": 80}, "rerun_web_port"),
    ],
)
def test_bad_rerun_parameters_are_refused(
    ros_context: Context, params: dict[str, Any], text: str
) -> None:
    with pytest.raises((InvalidParameterValueException, ValueError), match=text):
        _node(ros_context, **params)
