"""Per-step time of the 10-element blade with absorber against the 50 us goal (not a test).

Runs the `solver.bench` cases (`RotorSimulation.step` from the pluck, dt = 1/360 rev at 300
rpm, the settings of `solver.settings`) for the recommended ``newton="reuse"`` and for full
Newton, and
prints the median / mean wall time per step, the Newton work per step and the ratio of the
median to the goal. Also prints the cost of the pieces of a step (residual-only and
tangent evaluations of ``BladeSystem``, the LU of the effective tangent) as the minimum over
batches of the thread CPU time, which a loaded machine disturbs least.

Usage: ``.venv/bin/python benchmarks/bench_step.py [n_steps]`` (default 400), on a quiet
machine; BLAS is held to one thread ("one core").
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math
import sys
import time
from collections.abc import Callable

import numpy as np

from solver.bench import BENCH_RPM, bench_model, pluck_state, time_steps
from solver.newmark import NewmarkIntegrator, NewmarkParams
from solver.system import BladeSystem

GOAL_US = 50.0
"""Issue goal: one Newmark step in at most 50 us on one core."""


def cpu_us(fun: Callable[[], object], batches: int = 20, per_batch: int = 10) -> float:
    """Minimum over batches of the thread CPU time of one call of ``fun`` (us)."""
    best = math.inf
    for _ in range(batches):
        start = time.thread_time_ns()
        for _ in range(per_batch):
            fun()
        best = min(best, (time.thread_time_ns() - start) / per_batch / 1e3)
    return best


def pieces(rpm: float) -> dict[str, float]:
    """CPU time (us) of a residual-only and a tangent evaluation and of one LU."""
    system = BladeSystem(bench_model(rpm))
    n = system.n_dof
    integ = NewmarkIntegrator(
        system, pluck_state(system), 60.0 / BENCH_RPM / 360.0, NewmarkParams(tol_residual=1e-6)
    )
    for _ in range(20):
        integ.step()
    st = integ.state
    r = np.zeros(n)
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    return {
        "residual": cpu_us(
            lambda: system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)
        ),
        "tangents": cpu_us(lambda: system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, M, C, K)),
        "tangents + LU": cpu_us(integ.refresh_tangent),
    }


def main(n_steps: int = 400) -> None:
    print(f"goal: {GOAL_US:.0f} us per step; wall time per step after a 20-step warm-up")
    print(
        f"{'case':>12} {'newton':>7} {'median':>9} {'mean':>9} {'p90':>9} {'iter':>5}"
        f" {'LU':>6} {'median/goal':>12}"
    )
    for case, rpm in (("nonrotating", 0.0), ("rotating", BENCH_RPM)):
        for newton in ("reuse", "full"):
            t = time_steps(bench_model(rpm), n_steps=n_steps, newton=newton)
            print(
                f"{case:>12} {newton:>7} {t.median_us:7.1f}us {t.mean_us:7.1f}us {t.p90_us:7.1f}us"
                f" {t.newton_iterations_per_step:5.2f} {t.factorizations_per_step:6.3f}"
                f" {t.median_us / GOAL_US:11.1f}x"
            )
    print("pieces (thread CPU time, min over batches):")
    for case, rpm in (("nonrotating", 0.0), ("rotating", BENCH_RPM)):
        p = pieces(rpm)
        print(
            f"{case:>12}: residual-only evaluate {p['residual']:6.1f} us, "
            f"with tangents {p['tangents']:6.1f} us, tangents and LU {p['tangents + LU']:5.1f} us"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 400)
