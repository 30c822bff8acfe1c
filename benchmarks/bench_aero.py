"""Cost of the aeroelastic step: `RotorSimulation.step` with the air loads on (issue 8, item 8).

``stiff-inplane-1rev-absorber`` (10 elements, the absorber) with ``[aerodynamics] enabled``:
the air loads at the `solver.terms.aerodynamics.N_GAUSS` Gauss points of every element;
1 deg azimuth at 300 rpm, collective 8 deg, advance ratio 0.15, shaft angle -5 deg; the
Pitt-Peters inflow coupled (`solver.aero.coupling`, since 11534be), started from uniform
inflow lambda_0 = 0.04 (before it, lambda_0 = 0.04 held). One revolution of warm-up, then
single steps of the next revolution timed with the wall clock. Beside it the same for the
blade in vacuum, the residual (`BladeSystem.evaluate` without tangents) and the tangent
refresh of both. ``--pieces``: also the aerodynamic residual kernel alone and the section
loads per call (compiled loops, best of 30).

    .venv/bin/python benchmarks/bench_aero.py [revolutions] [--pieces]
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numba
import numpy as np

from solver.aero.section import section_loads, section_loads_values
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


@numba.njit
def _aero_residuals(f, i, step, q, qd, qdd, r, n):  # pragma: no cover - numba
    for _ in range(n):
        aero.residual(f, i, step, q, qd, qdd, r)


@numba.njit
def _loads_calls(u_t, u_p, airfoil, out, n, derivatives):  # pragma: no cover - numba
    s = 0.0
    for _ in range(n):
        for k in range(u_t.shape[0]):
            if derivatives:
                section_loads(u_t[k], u_p[k], 1.225, 0.4, 340.3, airfoil, out)
                s += out[0]
            else:
                s += section_loads_values(u_t[k], u_p[k], 1.225, 0.4, 340.3, airfoil)[0]
    return s


def _best_us(fun, calls: int, repeats: int = 30) -> float:
    fun()
    return 1e6 * min(_timed(fun) for _ in range(repeats)) / calls


def _timed(fun) -> float:
    start = time.perf_counter()
    fun()
    return time.perf_counter() - start


def pieces() -> dict[str, float]:
    """The aerodynamic residual kernel alone (us) at a state of the second revolution, and
    `section_loads` with and without the derivatives (us a call) at 40 random velocities of
    the rotor's range (u_t 20-200 m/s, u_p -15-5 m/s)."""
    sim = _simulation(True)
    sim.run(400, inputs=FLIGHT)
    system, st = sim.system, sim.state
    r = np.zeros(system.n_dof)
    system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)  # the step block
    f, i = system.terms.segment("aerodynamics")
    step = system.terms.step
    args = (f, i, step, st.q, st.q_dot, st.q_ddot, r)
    airfoil = system.term_array("aerodynamics", aero.AIRFOIL)
    rng = np.random.default_rng(0)
    u_t, u_p, out = rng.uniform(20.0, 200.0, 40), rng.uniform(-15.0, 5.0, 40), np.zeros(9)
    return {
        "aero_residual_kernel_us": _best_us(lambda: _aero_residuals(*args, 200), 200),
        "section_loads_us": _best_us(lambda: _loads_calls(u_t, u_p, airfoil, out, 100, True), 4000),
        "section_loads_values_us": _best_us(
            lambda: _loads_calls(u_t, u_p, airfoil, out, 100, False), 4000
        ),
    }


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--pieces"]
    revolutions = int(args[0]) if args else 1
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
    if "--pieces" in sys.argv[1:]:
        p = pieces()
        print(
            f"aerodynamic residual kernel {p['aero_residual_kernel_us']:5.2f} us; section_loads "
            f"{p['section_loads_us']:.3f} us a call, without derivatives "
            f"{p['section_loads_values_us']:.3f} us"
        )


if __name__ == "__main__":
    main()
