"""Cost of Rerun streaming per step (`rotor_sim_node.rerun_stream.RerunStream.log_step`).

Steps the node's default model (stiff-inplane-1rev-absorber, 1 deg steps; the blade in vacuum
unless ``--air-loads``), with a stream in mode ``save`` to a temporary .rrd, and prints per
step:

- the wall time of ``sim.step`` (median) and of ``log_step`` (median: a buffered step; mean:
  with the ``send_columns`` batches spread over the steps);
- the process CPU time of step + log_step over the run (every thread: Rerun encodes and
  writes in threads of its own), against the same run without a stream.

For the 3-D geometry at every step and at every 10th. Not a test: timings on a shared
machine are noisy (the CPU figure is the steadier one).

Usage: ``.venv/bin/python benchmarks/bench_rerun.py [n_steps] [--air-loads]`` (default 4096).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported

import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rotor_sim_node.rerun_stream import RerunStream
from solver.simulation import Outputs, RotorSimulation

PRESET = "stiff-inplane-1rev-absorber"


@dataclass
class Figures:
    step_median_us: float
    log_median_us: float
    log_mean_us: float
    cpu_per_step_us: float
    file_bytes: int


def measure(n_steps: int, air_loads: bool, geometry_every: int | None) -> Figures:
    """Run ``n_steps`` steps, logging each (None: no stream)."""
    sim = RotorSimulation.from_preset(PRESET, 1.0, changes={"aerodynamics.enabled": air_loads})
    out: Outputs | None = None
    for _ in range(36):  # warm up (compilation, first factorizations)
        out = sim.step(out=out)
    step_s = np.zeros(n_steps)
    log_s = np.zeros(n_steps)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.rrd"
        stream = None
        if geometry_every is not None:  # the constructor compiles or loads the kernel
            stream = RerunStream(sim, "save", path, geometry_every=geometry_every)
        cpu0 = time.process_time()
        for k in range(n_steps):
            t0 = time.perf_counter()
            out = sim.step(out=out)
            t1 = time.perf_counter()
            if stream is not None:
                stream.log_step(out)
            step_s[k], log_s[k] = t1 - t0, time.perf_counter() - t1
        size = 0
        if stream is not None:
            stream.close()
            size = path.stat().st_size
        cpu = time.process_time() - cpu0
    return Figures(
        1e6 * float(np.median(step_s)),
        1e6 * float(np.median(log_s)),
        1e6 * float(np.mean(log_s)),
        1e6 * cpu / n_steps,
        size,
    )


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    n_steps = int(args[0]) if args else 4096
    air_loads = "--air-loads" in sys.argv
    print(f"{PRESET}, 1 deg steps, air loads {'on' if air_loads else 'off'}, {n_steps} steps")
    bare = measure(n_steps, air_loads, None)
    print(
        f"  no stream:            step {bare.step_median_us:6.1f} us median, "
        f"CPU {bare.cpu_per_step_us:6.1f} us/step"
    )
    for every in (1, 10):
        f = measure(n_steps, air_loads, every)
        print(
            f"  geometry every {every:2d}:  step {f.step_median_us:6.1f} us median, log_step "
            f"{f.log_median_us:5.1f} us median / {f.log_mean_us:5.1f} us mean "
            f"({100 * f.log_mean_us / f.step_median_us:.0f} % of the step), CPU "
            f"{f.cpu_per_step_us:6.1f} us/step (+{f.cpu_per_step_us - bare.cpu_per_step_us:.1f}), "
            f"{f.file_bytes / n_steps:.0f} B/step"
        )


if __name__ == "__main__":
    main()
