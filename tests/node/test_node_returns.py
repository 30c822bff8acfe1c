"""The node as its own process keeps flying through commands the rotor cannot fly (issue 16).

``python -m rotor_sim_node.ros_node`` (1/rev absorber rotor, trim mode, 4 deg steps, as fast as
it goes) and a client in this process on a ROS domain of their own (LOCALHOST discovery): after
each of a C_T target of 0.05, the shaft tilted 40 deg aft, mu 0.45 at C_T 0.012 and an absorber
command of 5.2 Hz, the node says on ``trim_state`` that it returned to its last good flight, and
the baseline flight state then brings the 1/rev root lag moment (``load_harmonics``, blade frame)
back within 2 % of what it was (trims of one flight state differ by up to about 1 %).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rotor_sim_msgs.msg import AbsorberCommand, FlightState, LoadHarmonics, TrimState

from tests.node.ros_helpers import cross_process_graph, spin_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
OMEGA = 300.0 * math.pi / 30.0
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _flight(mu: float = 0.15, ct: float = 0.006, shaft_deg: float = -1.0) -> FlightState:
    return FlightState(
        advance_ratio=mu, thrust_coefficient_target=ct, shaft_angle_rad=math.radians(shaft_deg),
        rotor_speed_rad_s=OMEGA, air_density_kg_m3=1.225, trim_enabled=True,
    )  # fmt: skip


def test_the_node_returns_to_its_last_good_flight_and_flies_on(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    context, executor, client = cross_process_graph(monkeypatch, 201, "pilot")
    node_args = [
        "-p", "preset:=stiff-inplane-1rev-absorber", "-p", "control_mode:=trim",
        "-p", "azimuth_step_deg:=4.0", "-p", "real_time_factor:=0.0",
        "-p", "publish_every:=1000000",
    ]  # fmt: skip
    process = subprocess.Popen(
        [sys.executable, "-m", "rotor_sim_node.ros_node", "--ros-args", *node_args],
        cwd=REPO, env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True,
    )  # fmt: skip
    harmonics: list[LoadHarmonics] = []
    states: list[TrimState] = []
    client.create_subscription(LoadHarmonics, "load_harmonics", harmonics.append, RELIABLE)
    client.create_subscription(TrimState, "trim_state", states.append, LATCHED)
    flight = client.create_publisher(FlightState, "flight_state", RELIABLE)
    absorber = client.create_publisher(AbsorberCommand, "absorber_command", RELIABLE)

    def one_per_rev_after(count: int) -> float:
        """The blade-frame 1/rev of the ``count``-th revolution from now (N m)."""
        start = len(harmonics)
        assert spin_until(executor, lambda: len(harmonics) >= start + count, 60.0), _output()
        return float(harmonics[-1].root_lag_amplitude_nm[0])

    def status_after(start: int, text: str) -> int:
        """The index of the first TrimState from ``start`` on whose status holds ``text``."""

        def seen() -> bool:
            return any(text in s.status for s in states[start:])

        assert spin_until(executor, seen, 90.0), ([s.status for s in states[start:]], _output())
        return next(k for k in range(start, len(states)) if text in states[k].status)

    def _output() -> str:
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=20)
        return out[-3000:]

    try:
        assert spin_until(executor, lambda: flight.get_subscription_count() >= 1, 30.0), _output()
        assert spin_until(executor, lambda: absorber.get_subscription_count() >= 1, 30.0)
        status_after(0, "trimmed in")
        before = one_per_rev_after(3)
        cases: list[tuple[str, Any, Any]] = [
            ("C_T 0.05", flight, _flight(ct=0.05)),
            ("shaft 40 deg", flight, _flight(shaft_deg=40.0)),
            ("mu 0.45 at C_T 0.012", flight, _flight(mu=0.45, ct=0.012)),
            ("absorber 5.2 Hz", absorber,
             AbsorberCommand(tuning_mode=0, natural_frequency_hz=5.2, damping_ratio=0.01)),
        ]  # fmt: skip
        for case, publisher, message in cases:
            start = len(states)
            publisher.publish(message)
            returned = status_after(start, "returned to the flight of t = ")
            assert states[returned].converged is False, case
            assert process.poll() is None, case
            flight.publish(_flight())
            status_after(returned + 1, "trimmed in")
            after = one_per_rev_after(3)
            assert after == pytest.approx(before, rel=0.02), case
        assert process.poll() is None
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=20)
        assert process.returncode == 0, out[-3000:]
        assert "Traceback" not in out
    finally:
        client.destroy_node()
        executor.shutdown()
        context.try_shutdown()
        if process.poll() is None:
            process.kill()
            process.communicate(timeout=10)
