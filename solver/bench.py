"""Time per `RotorSimulation.step` of the 10-element blade with absorber (``rotor-sim bench``).

What a user sizing a hardware-in-the-loop machine wants to know: how long one step of the
simulation (Newton iterations on the full nonlinear model to the recommended tolerance of
`solver.settings`, a tangent refresh when the iterations ask for one, and the outputs) takes
on this machine, nonrotating and rotating at 300 rpm, dt = 1/360 rev at 300 rpm. The blade
(`bench_model`) is Table 1's uniform blade with a 6 kg, 10 % damped tip absorber at 5 Hz in
its own frame (`bench_absorber_frequency_hz`), released from a 1 mm pluck (`pluck_state`).
After a warm-up (JIT compilation, caches, the first factorization) single steps are timed
with the wall clock; median, mean and spread are reported. What the settings cost in accuracy,
and what else was tried: ``benchmarks/README.md``.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from solver.modes import linearized_about_equilibrium
from solver.newmark import State, consistent_initial_acceleration
from solver.overrides import apply_changes
from solver.params import Absorber, BladeModel, load_preset
from solver.settings import StepSettings
from solver.simulation import Outputs, RotorSimulation
from solver.system import BladeSystem

BENCH_RPM = 300.0
"""Rotor speed of the rotating case (rpm), Table 3."""
BENCH_ABSORBER_HZ = 5.0
"""Absorber frequency in the rotating frame (Hz): Sec. III's 5 Hz (1/rev at 300 rpm)."""
PLUCK_TIP_LAG_M = 1e-3
"""Initial tip lag deflection from the equilibrium (m)."""


@dataclass(frozen=True)
class StepTiming:
    """Timing of one case (microseconds per step).

    ``time_step_us`` is the simulated time a step advances (us): ``time_step_us / mean_us`` is
    the real-time factor the steps alone allow. ``max_us`` is the slowest timed step;
    ``tangent_refresh_us`` what a tangent refresh adds to
    a step (tangent evaluation and factorization with the inverse, median of 5): the worst case
    a real-time loop must budget for, when the Newton iterations ask for a fresh tangent
    (rare on the pluck, a few per cent of the steps under a large force).
    """

    median_us: float
    mean_us: float
    p10_us: float
    p90_us: float
    max_us: float
    tangent_refresh_us: float
    newton_iterations_per_step: float
    factorizations_per_step: float
    n_steps: int
    n_dof: int
    newton: str
    stop_test: str
    time_step_us: float

    def to_dict(self) -> dict[str, float | int | str]:
        return dict(self.__dict__)


def bench_absorber_frequency_hz(rotor_speed_rpm: float) -> float:
    """Nonrotating frequency (Hz) that puts the bench absorber at 5 Hz in rotation.

    A chordwise mass on the pitch axis is softened by the centrifugal force, ``k_a - m_a
    Omega^2``, so its rotating frequency is ``sqrt(f_a0^2 - (Omega / 2 pi)^2)``: the Sec. III
    absorber (5 Hz) at 300 rpm (5 Hz) would have no stiffness left and, with the blade's lag
    coupling, diverges (a real eigenvalue of +12.5 1/s, tip lag 1 mm to 1.5 m in 0.7 s). The
    bench keeps the 5 Hz *rotating* tuning instead: ``f_a0 = sqrt(5^2 + (Omega / 2 pi)^2)``,
    5 Hz at rest and ``sqrt(2) Omega`` = 7.07 Hz at 300 rpm, the paper's 1/rev absorber of
    Table 4.
    """
    rotor_hz = rotor_speed_rpm / 60.0
    return math.hypot(BENCH_ABSORBER_HZ, rotor_hz)


def bench_model(rotor_speed_rpm: float = 0.0, n_elements: int = 10) -> BladeModel:
    """The benchmark blade: Table 1 uniform blade with a 6 kg, zeta 0.1 tip absorber tuned to
    5 Hz in rotation (`bench_absorber_frequency_hz`; the Sec. III absorber at rest)."""
    base = load_preset("uniform-blade")
    return base.with_rotor_speed(rotor_speed_rpm * 2.0 * math.pi / 60.0).with_changes(
        n_elements=n_elements,
        absorber=Absorber(
            mass_kg=6.0,
            natural_frequency_hz=bench_absorber_frequency_hz(rotor_speed_rpm),
            damping_ratio=0.1,
            station_m=base.length_m,
        ),
    )


def pluck_state(system: BladeSystem, tip_lag_m: float = PLUCK_TIP_LAG_M) -> State:
    """Equilibrium plus the static tip-lag-force shape with ``tip_lag_m`` (m) at the tip, at
    rest, with the consistent acceleration (t = 0)."""
    n = system.n_dof
    q_eq, _, _, K = linearized_about_equilibrium(system)
    tip = system.dofs.node_dof(system.model.n_elements, "v")
    load = np.zeros(n)
    load[tip] = 1.0
    shape = np.linalg.solve(K, load)
    q0 = q_eq + shape * (tip_lag_m / shape[tip])
    a0 = consistent_initial_acceleration(system, 0.0, q0, np.zeros(n))
    return State.from_arrays(0.0, q0, np.zeros(n), a0)


def bench_simulation(
    model: BladeModel,
    *,
    steps_per_rev: int = 360,
    newton: str = "reuse",
    stop_test: str = "contraction",
) -> RotorSimulation:
    """The bench's `RotorSimulation` of ``model`` at the pluck state; dt = 1/``steps_per_rev``
    of a revolution at 300 rpm for either rotor speed (0.556 ms). ``newton`` and ``stop_test``
    as in `StepSettings` (the contraction test needs ``newton="reuse"``; the residual test is
    used otherwise)."""
    if stop_test not in ("residual", "contraction"):
        raise ValueError(f"stop_test must be 'residual' or 'contraction', got {stop_test!r}")
    if newton != "reuse":
        stop_test = "residual"
    dt = 60.0 / BENCH_RPM / steps_per_rev
    settings = StepSettings(newton=newton, stop_test=stop_test)
    sim = RotorSimulation(model, time_step_s=dt, settings=settings)
    sim.set_state(pluck_state(sim.system))
    return sim


def time_steps(
    model: BladeModel,
    *,
    n_steps: int = 200,
    n_warmup: int = 20,
    steps_per_rev: int = 360,
    newton: str = "reuse",
    stop_test: str = "contraction",
) -> StepTiming:
    """Wall time of one `RotorSimulation.step` of ``model`` (us), from the pluck
    (`bench_simulation`), outputs written into the caller's buffer."""
    if n_steps < 1 or n_warmup < 0:
        raise ValueError("n_steps must be >= 1 and n_warmup >= 0")
    sim = bench_simulation(model, steps_per_rev=steps_per_rev, newton=newton, stop_test=stop_test)
    out = sim.step()
    for _ in range(n_warmup):
        sim.step(out=out)
    return _timed_steps(sim, out, n_steps)


def _timed_steps(sim: RotorSimulation, out: Outputs, n_steps: int) -> StepTiming:
    """Time ``n_steps`` single steps of ``sim`` (outputs into ``out``) and its tangent."""
    integrator = sim.integrator
    samples = np.empty(n_steps)
    iterations_before = integrator.n_iterations
    factorizations_before = integrator.n_factorizations
    for k in range(n_steps):
        start = time.perf_counter()
        sim.step(out=out)
        samples[k] = time.perf_counter() - start
    samples *= 1e6
    iterations = integrator.n_iterations - iterations_before
    factorizations = integrator.n_factorizations - factorizations_before
    return StepTiming(
        median_us=float(statistics.median(samples)),
        mean_us=float(np.mean(samples)),
        p10_us=float(np.percentile(samples, 10)),
        p90_us=float(np.percentile(samples, 90)),
        max_us=float(np.max(samples)),
        tangent_refresh_us=_tangent_refresh_us(sim),
        newton_iterations_per_step=iterations / n_steps,
        factorizations_per_step=factorizations / n_steps,
        n_steps=n_steps,
        n_dof=sim.system.n_dof,
        newton=sim.settings.newton,
        stop_test=sim.settings.stop_test,
        time_step_us=1e6 * sim.dt,
    )


def _tangent_refresh_us(sim: RotorSimulation, repeats: int = 5) -> float:
    """Median wall time (us) of a tangent evaluation plus factorization at the current state."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        sim.integrator.refresh_tangent()
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times)


def run_bench(
    n_steps: int = 200, newton: str = "reuse", changes: Mapping[str, Any] | None = None
) -> dict[str, dict[str, float | int | str]]:
    """The structural cases and the aeroelastic one; ``{"nonrotating": {...}, "rotating":
    {...}, "aeroelastic": {...}}`` (see :class:`StepTiming`). ``changes`` (preset paths, as
    ``--set``) apply to the bench blade of the structural cases. The aeroelastic case is
    timed over whole revolutions: ``n_steps`` to the nearest multiple of 360, at least 360."""
    out = {}
    for case, rpm in (("nonrotating", 0.0), ("rotating", BENCH_RPM)):
        model = apply_changes(bench_model(rpm), changes or {})
        out[case] = time_steps(model, n_steps=n_steps, newton=newton).to_dict()
    revolutions = max(1, round(n_steps / 360))
    out["aeroelastic"] = time_aeroelastic_steps(n_steps=360 * revolutions).to_dict()
    return out


AEROELASTIC_PRESET = "stiff-inplane-1rev-absorber"
"""The rotor of the aeroelastic bench and of the trim timing (10 elements, the absorber)."""


def aeroelastic_simulation() -> RotorSimulation:
    """`AEROELASTIC_PRESET` with the air loads on, 1 deg azimuth, from the undeformed blade."""
    return RotorSimulation.from_preset(
        AEROELASTIC_PRESET, 1.0, changes={"aerodynamics.enabled": True}
    )


def time_aeroelastic_steps(n_steps: int = 360, warmup_revolutions: int = 1) -> StepTiming:
    """Wall time of the full aeroelastic step (us): `aeroelastic_simulation` trimmed to the
    preset's flight state (advance ratio 0.15, C_T 0.006, shaft angle -1 deg; the flight the
    node flies after its start-up trim), the air loads at every Gauss point, the Pitt-Peters
    inflow and the tip-path plane advanced every step; timed after ``warmup_revolutions``
    revolutions. Over whole revolutions (360 steps each) the mean is the time a revolution
    takes: its real-time factor at 300 rpm is ``1 / (1800 mean)``."""
    sim = aeroelastic_simulation()
    sim.trim()
    out = sim.step()
    for _ in range(360 * warmup_revolutions):
        sim.step(out=out)
    return _timed_steps(sim, out, n_steps)


def time_trim() -> dict[str, Any]:
    """Wall time (s) of a trim of `AEROELASTIC_PRESET` to its ``[flight]`` from the undeformed
    blade at the default initial controls (the simulation built, then `RotorSimulation.trim`;
    call after the kernels are compiled), with its revolutions and convergence."""
    start = time.perf_counter()
    sim = aeroelastic_simulation()
    result = sim.trim()
    return {
        "wall_time_s": time.perf_counter() - start,
        "revolutions": result.trim.revolutions,
        "converged": result.converged,
    }
