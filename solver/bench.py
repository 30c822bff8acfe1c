"""Time per Newmark step of the 10-element blade with absorber (``rotor-sim bench``).

What a user sizing a hardware-in-the-loop machine wants to know: how long one implicit
Newmark step (Newton iterations on the full nonlinear model to the tolerance below,
tangents and LU included when the strategy asks for them) takes on this machine, nonrotating
and rotating at 300 rpm, dt = 1/360 rev at 300 rpm. The blade (`bench_model`) is Table 1's
uniform blade with a 6 kg, 10 % damped tip absorber at 5 Hz in its own frame: 5 Hz at rest
(Sec. III) and sqrt(2) Omega = 7.07 Hz nonrotating at 300 rpm (`bench_absorber_frequency_hz`;
the Sec. III spring would be cancelled by the centrifugal softening and diverge).

Newton tolerance (`blade_newton_tolerance`)
-------------------------------------------
``max_i |r_i| / r_scale_i <= BENCH_TOL_RESIDUAL = 1e-4`` with ``r_scale`` =
``BladeSystem.residual_scale(W)``, ``W = m_blade g`` the blade weight (589 N here; the
predictor residuals of the pluck are 200-400 N): every residual below 0.06 N (N m per element
length on the moment DOFs). The Newton error it leaves must be far below the Newmark
truncation error at this dt, which is what a user accepts by choosing dt. Measured from the
pluck (reference: the same run to 1e-8 N absolute; truncation: the change when dt is halved,
about 3/4 of the error of the dt run for a second-order scheme), max over all DOFs and steps
of one revolution: 1e-3 / 2e-3 of the dt-halving change at 0 / 300 rpm, 2e-3 / 3e-3 under the
Sec. III tip force (table below; ``tests/solver/test_compiled_step.py`` asserts a ratio below
0.05 over 90 steps). The former absolute 1e-6 N (relative 1e-11 of the 1e5 N centrifugal
forces, ratio 2e-7) needed 2.1-2.3 corrections and 0.1-0.2 factorizations per step; 1e-4 W
needs 1.2-2.0 corrections and about 0.01 factorizations on the pluck (a stale tangent rarely
needs a third correction). 3e-4 W would save more corrections but reaches a ratio of 1e-2 in
one revolution. The scheme is generalized-alpha with ``rho_inf = BLADE_RHO_INF`` (the
references too): damping the unresolved modes also made the Newton iterations easier (2.9
residual evaluations per step under the trapezoidal rule, 2.2 now, on the pluck).

Stopping test of the bench (`blade_contraction_tolerance`)
----------------------------------------------------------
Each correction of the residual test above is followed by a residual evaluation for the test
(about 11 us of the compiled blade residual; 2.2-2.9 per step). The bench uses instead the
simplified-Newton stopping test of Hairer & Wanner (Solving ODEs II, Sec. IV.8, Eqs.
8.10-8.12) (``NewmarkParams(stop_test="contraction")``): after correction k with scaled
increment ``inc_k = max_i |dq_k,i| / q_scale_i`` and contraction ``theta_k = inc_k /
inc_{k-1}``, the iterate's error is about ``eta_k inc_k``, ``eta_k = theta_k / (1 -
theta_k)`` (on the first correction of a step ``max(eta_old, eps)^0.8`` from the last
step), and the iterate is accepted without evaluating its residual when ``eta_k inc_k <=
kappa tol_q``; otherwise the residual is evaluated and the residual test above (unchanged)
may still accept (and is then followed by one free correction, `solver.newmark`).
``kappa = 0.1``, ``tol_q = BENCH_TOL_DISPLACEMENT = 1e-2`` on
``q_scale_i = r_scale_i / |S_ii|`` (`blade_displacement_scale`), ``S = K + a1 C + a0 M``
the effective tangent at the static equilibrium: the displacement that the force
``r_scale_i`` makes on DOF i alone, so the test bounds ``|S_ii| |error_i| <= 1e-3 r_scale_i``,
the residual tolerance in force-equivalent units (the estimate ``eta_k inc_k`` is itself an
extrapolation, hence the larger tol_q). A uniform length scale (1 m on translations,
1 m / l_e on rotations) was tried first and is not accurate at 300 rpm: displacement errors
of 2e-8 m per step, harmless on the lag DOFs, are ~3 N on the axial ones (EA / l_e) and
come back through the Coriolis coupling as 3e-6 m of lag over one revolution (ratio 0.27
below), growing as tol_q is tightened from 3e-6 to 3e-7.

Measured over one revolution (360 steps) by ``benchmarks/bench_tolerance.py`` (``[--forced]``),
max over DOFs and steps; reference full Newton to 1e-8 N absolute (same scheme); dt-halving
change 6.8e-6 / 7.8e-6 m (pluck, 0 / 300 rpm) and 2.3e-5 / 2.1e-5 m (forced: the Sec. III tip
lag force, 1000 N at 5 Hz, from the pluck); ratio = Newton error / dt-halving change, 0 / 300
rpm; residual evaluations per step; median step time (us) on the development machine:

=============================== ============== ============= ============== ============= ======
stop test                       ratio pluck    res. / step   ratio forced   res. / step   median
=============================== ============== ============= ============== ============= ======
residual 1e-4 W                 1e-3 / 2e-3    2.2 / 2.3     2e-3 / 3e-3    2.9 / 2.9     32-47
contraction tol_q 1e-3          4e-5 / 7e-5    2.0 / 2.0     3e-3 / 1e-3    2.3 / 2.4     34-39
contraction tol_q 1e-2 (bench)  1e-3 / 3e-3    1.6 / 1.6     4e-3 / 4e-3    2.0 / 2.0     34-37
contraction tol_q 3e-2          2e-3 / 2e-3    1.4 / 1.4     4e-3 / 5e-3    1.9 / 1.9     20-36
contraction tol_q 1e-1          2e-3 / 4e-3    1.2 / 1.2     2e-2 / 2e-2    1.5 / 1.6     20-35
=============================== ============== ============= ============== ============= ======

The medians are bimodal (a step makes one or two residual evaluations, ~20 us or ~33 us), so
a setting that saves evaluations on the pluck alone (tol_q 3e-2 and 1e-1: 20 us) proves
nothing for a forced run; the bench keeps tol_q 1e-2, accurate to 1/200 of the truncation
error in both (the mean, also reported, is the throughput).
A constant-velocity predictor (``q_{n+1}^(0) = q_n + dt q_dot_n``) was also tried: it saves
a quarter of the corrections on the pluck, whose unresolved modes alternate their
acceleration from step to step, and costs corrections under the force; not used.
Before the rotating bench absorber was retuned (`bench_absorber_frequency_hz`) the 300 rpm
column was measured on a blade that diverges slowly, which inflated its ratios.

(``tests/solver/test_compiled_step.py`` asserts a ratio below 0.02 over one revolution at 0
and 300 rpm for the bench setting.) The residual test stays the default of
`NewmarkParams` and of `blade_newton_tolerance`; ``time_steps(stop_test="residual")``
times it.

Each case is a pluck test: the blade is deflected from its static equilibrium at its rotor
speed by the static shape of a tip lag force (linearized stiffness) scaled to 1 mm of tip lag,
and released from rest with the consistent initial acceleration. (A single nodal DOF displaced
with zero acceleration, the earlier set-up, is inconsistent with the equations of motion and
excites every mode up to the axial ones, which then ring undamped under the trapezoidal rule
with accelerations ~1e5 m/s^2: far from any run a user makes, and much harder for Newton.)
After a warm-up (JIT compilation, caches, the first factorization) single steps are timed
with the wall clock; median, mean and spread are reported. The default Newton strategy is
``newton="reuse"`` (`solver.newmark`), the recommended one for the blade; ``"full"`` is the
reference.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass

import numpy as np

from solver.modes import linearized_matrices, static_equilibrium
from solver.newmark import (
    NewmarkIntegrator,
    State,
    consistent_initial_acceleration,
)
from solver.params import Absorber, BladeModel, load_preset
from solver.settings import blade_contraction_tolerance, blade_newton_tolerance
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

    ``max_us`` is the slowest timed step; ``tangent_refresh_us`` what a tangent refresh adds to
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
    q_eq = static_equilibrium(system)
    _, _, K = linearized_matrices(system, q_eq)
    tip = system.dofs.node_dof(system.model.n_elements, "v")
    load = np.zeros(n)
    load[tip] = 1.0
    shape = np.linalg.solve(K, load)
    q0 = q_eq + shape * (tip_lag_m / shape[tip])
    a0 = consistent_initial_acceleration(system, 0.0, q0, np.zeros(n))
    return State.from_arrays(0.0, q0, np.zeros(n), a0)


def time_steps(
    model: BladeModel,
    *,
    n_steps: int = 200,
    n_warmup: int = 20,
    steps_per_rev: int = 360,
    newton: str = "reuse",
    stop_test: str = "contraction",
) -> StepTiming:
    """Wall time of one Newmark step of ``model`` (us), from the pluck state (`pluck_state`).

    The step is 1/``steps_per_rev`` of a revolution at 300 rpm (also for the nonrotating case,
    so both use the same dt = 0.556 ms); ``newton`` is `NewmarkParams.newton`; ``stop_test``
    ``"contraction"`` (`blade_contraction_tolerance`; ``newton="reuse"`` only, the residual
    test otherwise) or ``"residual"`` (`blade_newton_tolerance`).
    """
    if n_steps < 1 or n_warmup < 0:
        raise ValueError("n_steps must be >= 1 and n_warmup >= 0")
    system = BladeSystem(model)
    dt = 60.0 / BENCH_RPM / steps_per_rev
    if stop_test not in ("residual", "contraction"):
        raise ValueError(f"stop_test must be 'residual' or 'contraction', got {stop_test!r}")
    if newton != "reuse":
        stop_test = "residual"
    q_scale: float | np.ndarray = 1.0
    if stop_test == "contraction":
        params, r_scale, q_scale = blade_contraction_tolerance(system, dt)
    else:
        params, r_scale = blade_newton_tolerance(system, newton)
    integrator = NewmarkIntegrator(
        system, pluck_state(system), dt, params, r_scale=r_scale, q_scale=q_scale
    )
    for _ in range(n_warmup):
        integrator.step()
    samples = np.empty(n_steps)
    iterations_before = integrator.n_iterations
    factorizations_before = integrator.n_factorizations
    for k in range(n_steps):
        start = time.perf_counter()
        integrator.step()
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
        tangent_refresh_us=_tangent_refresh_us(integrator),
        newton_iterations_per_step=iterations / n_steps,
        factorizations_per_step=factorizations / n_steps,
        n_steps=n_steps,
        n_dof=system.n_dof,
        newton=newton,
        stop_test=stop_test,
    )


def _tangent_refresh_us(integrator: NewmarkIntegrator, repeats: int = 5) -> float:
    """Median wall time (us) of a tangent evaluation plus factorization at the current state."""
    st, s = integrator.state, integrator.scratch
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        integrator.system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, s.r, s.M, s.C, s.K)
        integrator._factorize()
        times.append(time.perf_counter() - start)
    return 1e6 * statistics.median(times)


def run_bench(n_steps: int = 200, newton: str = "reuse") -> dict[str, dict[str, float | int | str]]:
    """Both cases; ``{"nonrotating": {...}, "rotating": {...}}`` (see :class:`StepTiming`)."""
    return {
        "nonrotating": time_steps(bench_model(0.0), n_steps=n_steps, newton=newton).to_dict(),
        "rotating": time_steps(bench_model(BENCH_RPM), n_steps=n_steps, newton=newton).to_dict(),
    }
