"""The node's own costs (issue 9, item 11): lockstep latency, wall-clock pacing, recording,
free running.

Each case starts the node as its own process (``python -m rotor_sim_node.ros_node``, the
1/rev absorber preset with air loads at 1 deg, as ``make run``) and prints:

- ``latency``: lockstep, a client in this process publishes a PitchControl and calls
  ``advance`` for one step, ``n`` times; command-to-loads latency (publish to response with the
  step's loads) p50 / p99 / max (goal: p99 <= 2 ms).
- ``paced``: ``real_time_factor`` 1 for ``seconds`` simulated (= wall) seconds: the overruns
  (the node's count of ticks more than 20 ms behind the wall clock) and the achieved factor.
- ``recording``: free running, then paced at 1x, for ``seconds`` simulated seconds with and
  without ``recording``: the achieved real-time factor of each and the CPU time of the writer
  process per wall second, i.e. the share of a core the recording costs (goal < 10 %).
- ``free``: the achieved real-time factor free running, beside the bound of the step alone
  (dt over the ``rotor-sim bench`` aeroelastic step time).

    .venv/bin/python benchmarks/bench_node.py [latency|paced|recording|free|all] [seconds]

(for ``latency`` the number is the count of requests).
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # node and client

REPO = Path(__file__).resolve().parents[1]
BASE = [
    "-p", "preset:=stiff-inplane-1rev-absorber",
    "-p", "azimuth_step_deg:=1.0",
    "-p", "control_mode:=trim",
]  # fmt: skip
TICKS = os.sysconf("SC_CLK_TCK")


def _node(*params: str) -> subprocess.Popen[str]:
    args = [sys.executable, "-m", "rotor_sim_node.ros_node", "--ros-args", *BASE, *params]
    return subprocess.Popen(
        args, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def _wait_for(process: subprocess.Popen[str], text: str) -> None:
    assert process.stdout is not None
    for line in process.stdout:
        if text in line:
            return
    raise RuntimeError(f"the node exited before printing {text!r}")


def _summary(process: subprocess.Popen[str], timeout_s: float) -> tuple[float, int]:
    """(achieved real-time factor, overruns) from the node's closing summary."""
    output, _ = process.communicate(timeout=timeout_s)
    found = re.search(r"achieved real-time factor ([\d.]+).*?(\d+) overruns", output)
    if found is None:
        raise RuntimeError(f"no summary in the node's output:\n{output[-2000:]}")
    return float(found.group(1)), int(found.group(2))


def _cpu_s(pid: int) -> float:
    """User + system CPU time (s) of a process so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out.extend(int(p) for p in text)
    return out


def latency(n: int = 2000) -> None:
    import rclpy
    from rclpy.event_handler import PublisherEventCallbacks
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rotor_sim_msgs.msg import PitchControl
    from rotor_sim_msgs.srv import Advance

    process = _node("-p", "lockstep:=true")
    try:
        _wait_for(process, "stepping")
        rclpy.init()
        # a lean client (no parameter or type-description services, no QoS event handlers on
        # its publisher): every entity costs each of its executor's spins
        client = Node(
            "latency_client",
            start_parameter_services=False,
            parameter_overrides=[Parameter("start_type_description_service", value=False)],
        )
        executor = SingleThreadedExecutor()
        executor.add_node(client)
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        pitch = client.create_publisher(PitchControl, "pitch_controls", 10, event_callbacks=quiet)
        advance = client.create_client(Advance, "advance")
        advance.wait_for_service(timeout_sec=30.0)
        end = time.monotonic() + 10.0
        while pitch.get_subscription_count() == 0 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        samples = []
        request = Advance.Request(steps=1)
        for k in range(n + 50):
            started = time.perf_counter()
            pitch.publish(PitchControl(collective_rad=0.1 + 1e-4 * (k % 10)))
            future = advance.call_async(request)
            # a plain spin_once loop: rclpy's spin_until_future_complete busy-loops over
            # tasks (Jazzy's rclpy 7.1: ~6 ms for an empty service, 0.27 ms this way)
            deadline = time.monotonic() + 5.0
            while not future.done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            reply = future.result()
            if reply is None or not reply.success:
                raise RuntimeError(f"advance failed at request {k}: {reply}")
            if k >= 50:  # after warming up
                samples.append(time.perf_counter() - started)
        samples.sort()
        ms = [1e3 * s for s in samples]
        p50 = statistics.median(ms)
        p99 = ms[int(0.99 * (len(ms) - 1))]
        print(
            f"latency (lockstep, 1 step per request, {n} requests): p50 {p50:.3f} ms, "
            f"p99 {p99:.3f} ms, max {ms[-1]:.3f} ms (goal p99 <= 2 ms)"
        )
        executor.shutdown()
        client.destroy_node()
        rclpy.shutdown()
    finally:
        process.terminate()
        process.communicate(timeout=30)


def paced(seconds: float = 60.0) -> None:
    process = _node("-p", "real_time_factor:=1.0", "-p", f"duration_s:={seconds}")
    factor, overruns = _summary(process, seconds + 120.0)
    print(
        f"paced at 1x for {seconds:g} s: {overruns} overruns, achieved real-time factor "
        f"{factor:.3f}"
    )


def recording(seconds: float = 10.0) -> None:
    _recording(seconds, 0.0)
    _recording(seconds, 1.0)


def _recording(seconds: float, rtf: float) -> None:
    pace = "free running" if rtf == 0.0 else f"paced at {rtf:g}x"
    plain = _node("-p", f"real_time_factor:={rtf}", "-p", f"duration_s:={seconds}")
    factor_plain, _ = _summary(plain, 10 * seconds + 120.0)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bench.mcap"
        process = _node(
            "-p", f"real_time_factor:={rtf}", "-p", f"duration_s:={seconds}",
            "-p", f"recording:={path}",
        )  # fmt: skip
        _wait_for(process, "stepping")
        writers = _children(process.pid)
        start_wall = time.monotonic()
        start_cpu = sum(_cpu_s(p) for p in writers)
        cpu = start_cpu
        while process.poll() is None:  # the writer's CPU until the node closes the file
            try:
                cpu = sum(_cpu_s(p) for p in writers)
            except (FileNotFoundError, ProcessLookupError):
                break
            time.sleep(0.05)
        wall = time.monotonic() - start_wall
        factor_recording, _ = _summary(process, 10 * seconds + 120.0)
        size = path.stat().st_size
    share = (cpu - start_cpu) / wall
    print(
        f"recording, {pace} {seconds:g} s: real-time factor {factor_plain:.3f} without, "
        f"{factor_recording:.3f} with ({100 * (1 - factor_recording / factor_plain):.1f} % "
        f"slower); the writer process used {100 * share:.1f} % of a core "
        f"(goal < 10 %); {size / 1e6:.1f} MB"
    )


def free(seconds: float = 10.0) -> None:
    from solver.bench import time_aeroelastic_steps

    step_us = time_aeroelastic_steps().mean_us  # over a revolution: its time
    dt_us = 1e6 * 1.0 / 360.0 / 5.0  # 1 deg at 300 rpm
    process = _node("-p", "real_time_factor:=0.0", "-p", f"duration_s:={seconds}")
    factor, _ = _summary(process, 10 * seconds + 120.0)
    print(
        f"free running {seconds:g} s: achieved real-time factor {factor:.2f}; the step alone "
        f"({step_us:.1f} us for dt {dt_us:.0f} us) bounds it at {dt_us / step_us:.1f}"
    )


if __name__ == "__main__":
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else None
    cases: dict[str, Callable[..., None]] = {
        "latency": latency,
        "paced": paced,
        "recording": recording,
        "free": free,
    }
    if which != "all" and which not in cases:
        raise SystemExit(f"usage: bench_node.py [{'|'.join(cases)}|all] [seconds]")
    for name, case in cases.items():
        if which in (name, "all"):
            if seconds is None:
                case()
            elif name == "latency":
                latency(int(seconds))
            else:
                case(seconds)
