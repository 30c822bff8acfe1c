"""Cost of the aeroelastic step: `RotorSimulation.step` with the air loads on (issue 8, item 8).

``stiff-inplane-1rev-absorber`` (10 elements, the absorber) with ``[aerodynamics] enabled``:
the air loads at the 4 Gauss points of every element; 1 deg azimuth at 300 rpm, collective
8 deg, advance ratio 0.15, shaft angle -5 deg, uniform inflow lambda_0 = 0.04 (written into
the term's inputs: Pitt-Peters is not coupled yet). One revolution of warm-up, then single
steps of the next revolution timed with the wall clock. Beside it the same for the blade in
vacuum, the residual (`BladeSystem.evaluate` without tangents) and the tangent refresh of
both.

    .venv/bin/python benchmarks/bench_aero.py [revolutions]
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from solver.simulation import Inputs, RotorSimulation
from solver.terms import aerodynamics as aero

PRESET = "stiff-inplane-1rev-absorber"
FLIGHT = Inputs(
    collective_rad=math.radians(8.0), advance_ratio=0.15, shaft_angle_rad=math.radians(-5.0)
)


def _simulation(air: bool) -> RotorSimulation:
    sim = RotorSimulation.from_preset(
        PRESET, azimuth_step_deg=1.0, changes={"aerodynamics.enabled": air}
    )
    inputs = sim.system.aerodynamic_inputs
    if inputs is not None:
        inputs[aero.INPUT_LAMBDA_0] = 0.04
    return sim


def _best_call_us(fun, repeats: int = 200) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fun()
        times.append(time.perf_counter() - start)
    return 1e6 * min(times)


def measure(air: bool, revolutions: int = 1) -> dict[str, float]:
    sim = _simulation(air)
    out = sim.run(360, inputs=FLIGHT)  # warm-up: compilation, the first revolution
    ig = sim.integrator
    it0, f0 = ig.n_iterations, ig.n_factorizations
    samples = []
    for _ in range(360 * revolutions):
        start = time.perf_counter()
        sim.step(out=out)
        samples.append(time.perf_counter() - start)
    n = len(samples)
    system, st = sim.system, ig.state
    r = np.zeros(system.n_dof)
    residual_us = _best_call_us(
        lambda: system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)
    )
    refresh_us = _best_call_us(ig.refresh_tangent, 20)
    return {
        "median_us": 1e6 * statistics.median(samples),
        "p90_us": 1e6 * float(np.percentile(samples, 90)),
        "iterations_per_step": (ig.n_iterations - it0) / n,
        "factorizations_per_step": (ig.n_factorizations - f0) / n,
        "residual_us": residual_us,
        "tangent_refresh_us": refresh_us,
        "root_lag_moment_hub_nm": out.root_lag_moment_hub_nm,
    }


def main() -> None:
    revolutions = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    for air in (False, True):
        m = measure(air, revolutions)
        label = "aeroelastic" if air else "in vacuum  "
        print(
            f"{label}: step {m['median_us']:6.1f} us (p90 {m['p90_us']:6.1f}), "
            f"{m['iterations_per_step']:.2f} iterations and {m['factorizations_per_step']:.3f} "
            f"factorizations per step; residual {m['residual_us']:5.1f} us, tangent refresh "
            f"{m['tangent_refresh_us']:6.1f} us; root lag moment {m['root_lag_moment_hub_nm']:.1f}"
            " N m"
        )


if __name__ == "__main__":
    main()
