"""The node as its own process (``python -m rotor_sim_node.ros_node --ros-args ...``): it
starts stepping, exits 0 on SIGINT and SIGTERM, exits 0 at the end of ``duration_s`` and exits
2 with the reason when a parameter is refused at start."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
ARGS = [
    "--ros-args",
    "-p", "preset:=stiff-inplane-baseline",
    "-p", "azimuth_step_deg:=4.0",
    "-p", "air_loads:=false",
    "-p", "control_mode:=external",
    "-p", "real_time_factor:=1.0",
]  # fmt: skip


def _start(*extra: str) -> subprocess.Popen[str]:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}
    env.setdefault("ROS_LOG_DIR", str(REPO / "build" / "ros_log"))
    return subprocess.Popen(
        [sys.executable, "-m", "rotor_sim_node.ros_node", *ARGS, *extra],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _wait_for_line(process: subprocess.Popen[str], text: str, timeout_s: float = 30.0) -> str:
    assert process.stdout is not None
    end = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < end:
        line = process.stdout.readline()
        if not line:
            break
        seen.append(line)
        if text in line:
            return line
    process.kill()
    raise AssertionError(f"no line with {text!r}; output:\n{''.join(seen)}")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_node_process_exits_0_on_signal(signum: signal.Signals) -> None:
    process = _start()
    try:
        _wait_for_line(process, "stepping stiff-inplane-baseline")
        time.sleep(0.3)  # a few ticks
        process.send_signal(signum)
        output, _ = process.communicate(timeout=15)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, output
    assert "Traceback" not in output


def test_node_process_exits_0_after_duration() -> None:
    process = _start("-p", "duration_s:=0.2", "-p", "real_time_factor:=0.0")
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 0, output
    assert "flew 0.200 s of simulated time" in output


def test_node_process_refuses_a_bad_parameter_with_exit_2() -> None:
    process = _start("-p", "control_mode:=fly")
    output, _ = process.communicate(timeout=60)
    assert process.returncode == 2, output
    assert "control_mode: must be 'trim' or 'external'" in output
