"""Accuracy and cost of the Newton stopping settings of `solver.bench` (not a test).

For the bench blade (`solver.bench.bench_model`) at 0 and 300 rpm, released from the pluck
(`solver.bench.pluck_state`) and, with ``--forced``, also driven by the Sec. III tip lag force
(1000 N at 5 Hz), over ``n`` steps of dt = 1/360 rev at 300 rpm, prints per stopping setting:

- ``ratio``: the largest change of any q over the run against full Newton to 1e-8 N absolute
  (the same generalized-alpha scheme, ``BLADE_RHO_INF``),
  divided by the change that halving dt makes (the Newmark truncation error a user accepts by
  choosing dt); the Newton error should be a small fraction of it;
- residual evaluations, corrections and factorizations per step, and the median step time.

This is what the tables in the `solver.bench` docstring were measured with. Usage:
``.venv/bin/python benchmarks/bench_tolerance.py [n_steps] [--forced]`` (default 360).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import dataclasses
import math
import sys
import time

import numpy as np

from solver.bench import BENCH_RPM, bench_model, pluck_state
from solver.newmark import NewmarkIntegrator, NewmarkParams, State
from solver.settings import (
    BLADE_RHO_INF,
    blade_contraction_tolerance,
    blade_newton_tolerance,
)
from solver.system import BladeSystem

DT = 60.0 / BENCH_RPM / 360.0  # s
FORCE_N, FORCE_HZ = 1000.0, 5.0  # Sec. III tip lag force


def _system(rpm: float, forced: bool) -> BladeSystem:
    system = BladeSystem(bench_model(rpm))
    if forced:
        tip = system.dofs.node_dof(system.model.n_elements, "v")

        def force(t: float, out: np.ndarray) -> None:
            out[tip] += FORCE_N * math.sin(2.0 * math.pi * FORCE_HZ * t)

        system.applied_force = force
    return system


def _run(system, state: State, dt: float, n: int, params, **kw):
    """Trajectory (n + 1, n_dof), the integrator, residual evaluations, step times (us)."""
    ig = NewmarkIntegrator(
        system, State.from_arrays(state.t, state.q, state.q_dot, state.q_ddot), dt, params, **kw
    )
    out, evaluations, times = [state.q.copy()], 0, []
    for _ in range(n):
        start = time.perf_counter()
        ig.step()
        times.append(time.perf_counter() - start)
        out.append(ig.state.q.copy())
        evaluations += int(np.count_nonzero(~np.isnan(ig.scratch.residual_history)))
    return np.array(out), ig, evaluations, 1e6 * np.array(times)


def settings(system: BladeSystem) -> dict[str, tuple[NewmarkParams, dict]]:
    """The stopping settings compared: residual test, contraction test at several tol_q."""
    p_res, r_scale = blade_newton_tolerance(system)
    p_con, _, q_scale = blade_contraction_tolerance(system, DT)
    out = {"residual 1e-4 W": (p_res, {"r_scale": r_scale})}
    for tol_q in (1e-3, p_con.tol_displacement, 3e-2, 1e-1):
        p = dataclasses.replace(p_con, tol_displacement=tol_q)
        mark = " (bench)" if tol_q == p_con.tol_displacement else ""
        out[f"contraction tol_q {tol_q:.0e}{mark}"] = (p, {"r_scale": r_scale, "q_scale": q_scale})
    return out


def main(n: int = 360, forced: bool = False) -> None:
    tight = NewmarkParams(tol_residual=1e-8, newton="full", max_iter=30, rho_inf=BLADE_RHO_INF)
    kind = f"forced {FORCE_N:.0f} N at {FORCE_HZ:.0f} Hz" if forced else "pluck"
    print(f"{kind}, {n} steps of dt = {DT * 1e3:.4f} ms")
    head = ("case", "setting", "ratio", "res/st", "corr/st", "LU", "med us")
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, (11, 32, 8, 7, 8, 5, 7), strict=True)))
    for case, rpm in (("nonrotating", 0.0), ("rotating", BENCH_RPM)):
        system = _system(rpm, forced)
        state = pluck_state(system)
        ref = _run(system, state, DT, n, tight)[0]
        half = _run(system, state, DT / 2, 2 * n, tight)[0][::2]
        truncation = float(np.max(np.abs(half - ref)))
        for name, (params, kw) in settings(system).items():
            q, ig, evaluations, times = _run(system, state, DT, n, params, **kw)
            ratio = float(np.max(np.abs(q - ref))) / truncation
            print(
                f"{case:>11} {name:>32} {ratio:8.1e} {evaluations / n:7.2f}"
                f" {ig.n_iterations / n:8.2f} {ig.n_factorizations:5d} {np.median(times):7.1f}"
            )
        print(f"{case:>11} dt-halving change {truncation:.2e} m")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(int(args[0]) if args else 360, forced="--forced" in sys.argv)
