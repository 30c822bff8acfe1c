"""Time per Newmark step of the 10-element blade with absorber (``rotor-sim bench``).

What a user sizing a hardware-in-the-loop machine wants to know: how long one implicit
Newmark step (Newton iterations on the full nonlinear model, tangents and LU included) takes
on this machine, nonrotating and rotating at 300 rpm. Each case starts from the static
equilibrium at its rotor speed with a small lag disturbance, warms up (JIT compilation, caches)
and then times single steps; the median is reported with the spread.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass

import numpy as np

from solver.modes import static_equilibrium
from solver.newmark import NewmarkIntegrator, NewmarkParams, State
from solver.params import Absorber, BladeModel, Rotor, load_preset
from solver.system import BladeSystem

BENCH_RPM = 300.0
"""Rotor speed of the rotating case (rpm), Table 3."""


@dataclass(frozen=True)
class StepTiming:
    """Timing of one case (microseconds per step)."""

    median_us: float
    p10_us: float
    p90_us: float
    newton_iterations_per_step: float
    n_steps: int
    n_dof: int

    def to_dict(self) -> dict[str, float | int]:
        return dict(self.__dict__)


def bench_model(rotor_speed_rpm: float = 0.0, n_elements: int = 10) -> BladeModel:
    """The benchmark blade: Table 1 uniform blade with a 6 kg, 5 Hz, zeta 0.1 tip absorber."""
    base = load_preset("uniform-blade")
    return base.with_changes(
        n_elements=n_elements,
        absorber=Absorber(
            mass_kg=6.0, natural_frequency_hz=5.0, damping_ratio=0.1, station_m=base.length_m
        ),
        rotor=Rotor(
            radius_m=base.rotor.radius_m,
            rotor_speed_rad_s=rotor_speed_rpm * 2.0 * math.pi / 60.0,
            n_blades=base.rotor.n_blades,
            chord_m=base.rotor.chord_m,
        ),
    )


def time_steps(
    model: BladeModel, *, n_steps: int = 200, n_warmup: int = 20, steps_per_rev: int = 360
) -> StepTiming:
    """Median wall time of one Newmark step of ``model`` (us).

    The step is 1/``steps_per_rev`` of a revolution at 300 rpm (also for the nonrotating case,
    so both use the same dt = 0.556 ms).
    """
    if n_steps < 1 or n_warmup < 0:
        raise ValueError("n_steps must be >= 1 and n_warmup >= 0")
    system = BladeSystem(model)
    q0 = static_equilibrium(system)
    q0[system.dofs.node_dof(model.n_elements, "v")] += 1e-3  # a 1 mm lag disturbance
    n = system.n_dof
    dt = 60.0 / BENCH_RPM / steps_per_rev
    integrator = NewmarkIntegrator(
        system,
        State.from_arrays(0.0, q0, np.zeros(n), np.zeros(n)),
        dt,
        NewmarkParams(tol_residual=1e-6),
    )
    for _ in range(n_warmup):
        integrator.step()
    samples = np.empty(n_steps)
    iterations_before = integrator.n_iterations
    for k in range(n_steps):
        start = time.perf_counter()
        integrator.step()
        samples[k] = time.perf_counter() - start
    samples *= 1e6
    return StepTiming(
        median_us=float(statistics.median(samples)),
        p10_us=float(np.percentile(samples, 10)),
        p90_us=float(np.percentile(samples, 90)),
        newton_iterations_per_step=(integrator.n_iterations - iterations_before) / n_steps,
        n_steps=n_steps,
        n_dof=n,
    )


def run_bench(n_steps: int = 200) -> dict[str, dict[str, float | int]]:
    """Both cases; ``{"nonrotating": {...}, "rotating": {...}}`` (see :class:`StepTiming`)."""
    return {
        "nonrotating": time_steps(bench_model(0.0), n_steps=n_steps).to_dict(),
        "rotating": time_steps(bench_model(BENCH_RPM), n_steps=n_steps).to_dict(),
    }
