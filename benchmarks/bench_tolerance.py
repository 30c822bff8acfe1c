"""Accuracy and cost of the Newton stopping settings of `solver.settings` (not a test).

For the bench blade (`solver.bench.bench_model`) at 0 and 300 rpm, released from the pluck
(`solver.bench.pluck_state`) and, with ``--forced``, also driven by the Sec. III tip lag force
(1000 N at 5 Hz), over ``n`` steps of dt = 1/360 rev at 300 rpm, prints per stopping setting
(`StepSettings`, stepped by `RotorSimulation`):

- ``ratio``: the largest change of any q over the run against full Newton to 1e-8 N (N m
  per element length on moments; the same generalized-alpha scheme), divided by the change
  that halving dt makes (the Newmark truncation error a user accepts by choosing dt); the
  Newton error should be a small fraction of it;
- residual evaluations, corrections and factorizations per step, and the median step time.

The tables in ``benchmarks/README.md`` were measured with it. Usage:
``.venv/bin/python benchmarks/bench_tolerance.py [n_steps] [--forced]`` (default 360).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math
import sys
import time

import numpy as np

from solver.bench import BENCH_RPM, bench_model, pluck_state
from solver.settings import StepSettings
from solver.simulation import RotorSimulation

DT = 60.0 / BENCH_RPM / 360.0  # s
FORCE_N, FORCE_HZ = 1000.0, 5.0  # Sec. III tip lag force
REFERENCE = StepSettings(
    newton="full", stop_test="residual", tol_residual=1e-8, force_scale_n=1.0, max_iter=30
)
SETTINGS = {
    "residual 1e-4 W": StepSettings(stop_test="residual"),
    **{
        f"contraction tol_q {tol_q:.0e}" + (" (used)" if tol_q == 1e-2 else ""): StepSettings(
            tol_displacement=tol_q
        )
        for tol_q in (1e-3, 1e-2, 3e-2, 1e-1)
    },
}


def _simulation(rpm: float, forced: bool, dt: float, settings: StepSettings) -> RotorSimulation:
    model = bench_model(rpm)
    force = None
    if forced:
        tip = [-1]

        def force(t: float, out: np.ndarray) -> None:
            out[tip[0]] += FORCE_N * math.sin(2.0 * math.pi * FORCE_HZ * t)

    sim = RotorSimulation(model, time_step_s=dt, settings=settings, applied_force=force)
    if forced:
        tip[0] = sim.system.dofs.node_dof(model.n_elements, "v")
    sim.set_state(pluck_state(sim.system))
    return sim


def _run(sim: RotorSimulation, n: int):
    """Trajectory (n + 1, n_dof), residual evaluations, step times (us)."""
    out, evaluations, times = [sim.state.q.copy()], 0, []
    history = sim.integrator.scratch.residual_history
    buffer = None
    for _ in range(n):
        start = time.perf_counter()
        buffer = sim.step(out=buffer)
        times.append(time.perf_counter() - start)
        out.append(sim.state.q.copy())
        evaluations += int(np.count_nonzero(~np.isnan(history)))
    return np.array(out), evaluations, 1e6 * np.array(times)


def main(n: int = 360, forced: bool = False) -> None:
    kind = f"forced {FORCE_N:.0f} N at {FORCE_HZ:.0f} Hz" if forced else "pluck"
    print(f"{kind}, {n} steps of dt = {DT * 1e3:.4f} ms")
    head = ("case", "setting", "ratio", "res/st", "corr/st", "LU", "med us")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (11, 32, 8, 7, 8, 5, 7), strict=True)))
    for case, rpm in (("nonrotating", 0.0), ("rotating", BENCH_RPM)):
        ref = _run(_simulation(rpm, forced, DT, REFERENCE), n)[0]
        half = _run(_simulation(rpm, forced, DT / 2, REFERENCE), 2 * n)[0][::2]
        truncation = float(np.max(np.abs(half - ref)))
        for name, settings in SETTINGS.items():
            sim = _simulation(rpm, forced, DT, settings)
            q, evaluations, times = _run(sim, n)
            ratio = float(np.max(np.abs(q - ref))) / truncation
            ig = sim.integrator
            print(
                f"{case:>11} {name:>32} {ratio:8.1e} {evaluations / n:7.2f}"
                f" {ig.n_iterations / n:8.2f} {ig.n_factorizations:5d} {np.median(times):7.1f}"
            )
        print(f"{case:>11} dt-halving change {truncation:.2e} m")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 360, forced="--forced" in sys.argv)
