"""The paper's Section III experiment ("shake"): a harmonic lag force at the blade tip.

A force ``F(t) = F0 sin(2 pi f t)`` (N) acts on the lag displacement ``v`` of the tip node
(the ``applied_force`` of a `solver.simulation.RotorSimulation`). The blade starts at rest in
its static equilibrium (``q = 0`` at 0 rpm) at ``t = 0`` and is stepped with `shake_settings`
(generalized-alpha, ``rho_inf`` = `SHAKE_RHO_INF`, Newton on a kept tangent to 1e-6 of F0)
until the root lag moment (and the absorber stroke) are periodic: the harmonics 0..H of the
last two forcing periods agree within ``rtol`` (`solver.harmonics.steady_state_reached`). The
same run is repeated for the blade without absorber (the baseline) and the paper's "moment
ratio" (Figs. 9, 10, 12, 16) is the ratio of the forcing-frequency harmonic amplitudes.

When the march will not settle
------------------------------
With little damping the free motion started from rest outlives any number of periods (the
uniform blade without structural damping: its harmonics still change by 60 to 200 % per period
after 150 periods, and after 400 the ratio read off the last one was 0.49 where the steady
state has 0.38). A result taken from such a run is not a steady state and is never returned as
one. After each period the decay of the period-to-period change is estimated
(`periods_to_settle`: the envelope over 5 periods, compared 10 periods apart, extrapolated
geometrically); when it says the run will not settle within ``max_periods`` (or at
``max_periods``) the periodic state is found directly by Newton-Krylov shooting from the last
state (`solver.periodic`, on a twin simulation with `solver.periodic.shooting_settings`), and
the harmonics are those of a period marched from it. Two periods are marched: their harmonics
must agree within ``rtol``, as a settled march's do. A failed shooting solve
lets the march go on (once per run). Every result says how it was obtained (``method``:
``"march"`` or ``"shooting"``) and whether it is steady; `run_shake` raises
:class:`NotSteadyError` when neither gives a steady state (unless ``require_steady=False``).

Time step and its error
-----------------------
The step is ``dt = 1 / (f N)``, ``N`` steps a forcing period, `STEPS_PER_PERIOD` by default.
The scheme is second order, so a steady amplitude ``A_N`` is the converged (step-independent)
``A`` plus ``c / N^2``. ``run_shake(error_estimate=True)`` repeats both runs at ``M = N // 2``
steps and reports, per quantity, the Richardson estimate of the relative error of ``A_N``,

    e_N = (A_M - A_N) / ((N / M)^2 - 1) / A_N        (-, signed: A_N / A - 1),

(``(A_M - A_N) / (3 A_N)`` for even ``N``). It costs the runs at ``M`` steps on top (fewer
steps, but more Newton iterations a step: benchmarks/README.md). Where ``c`` changes
sign with a parameter (the error crosses zero) the estimate is only good to the order of the
next term; it is meant as the size of the time-step error, not a correction.

Root lag moment (paper Sec. II-G)
---------------------------------
The structural lagwise root bending moment is the generalized elastic force of the root
element at its root slope DOF ``v'(0)``, ``F_v' = dU_0/dv'_1`` (N m, `BladeSystem.
element_elastic_force`). For the Hermite element ``F_v' = -EI v''(0)`` plus the (small)
consistent share of the element's distributed load, so the moment reported here is

    M_lag(t) = -F_v'(t)       (N m, in the blade frame),

positive when the blade bends toward the leading edge (+v): a static tip force ``+F0`` gives
``M_lag = +F0 L``, the sign of ``EI v''(0)`` of the closed-form reference
(`tests/reference/absorber_beam.py`). It is the ``root_lag_moment_blade_nm`` output of the
simulation (`solver.loads`; the same number as `solver.loads.root_lag_moment`, tested).

Rotor speed
-----------
The model's rotor speed is used as given. The paper's Section III experiment is at 0 rpm (the
``uniform-blade`` preset is); at a nonzero speed the run starts from the static (centrifugal)
equilibrium and the result is the response to the tip force on the spinning blade.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.dofs import build_dof_map
from solver.harmonics import harmonic_content, steady_state_reached
from solver.loads import root_lag_moment
from solver.params import Absorber, BladeModel, ParameterError
from solver.periodic import (
    PeriodicState,
    ShootingIteration,
    find_periodic_state,
    shooting_settings,
)
from solver.settings import BLADE_RHO_INF, StepSettings
from solver.simulation import Outputs, RotorSimulation
from solver.validation import check_integer, check_positive, check_real

FloatArray = NDArray[np.float64]

__all__ = [
    "ERROR_ESTIMATE_KEYS",
    "MODEL_ABSORBER",
    "SHAKE_RHO_INF",
    "SHAKE_TOL_RESIDUAL",
    "SHOOTING_MAX_ITERATIONS",
    "SHOOTING_TOL",
    "STEPS_PER_PERIOD",
    "NotSteadyError",
    "ShakeResult",
    "SteadyResponse",
    "periods_to_settle",
    "root_lag_moment",
    "run_shake",
    "shake_settings",
    "steady_response",
    "tip_force",
]

N_HARMONICS = 3
"""Harmonics 0..3 of the forcing frequency enter the steady-state test."""
STEPS_PER_PERIOD = 128
"""Time steps per forcing period of a shake by default (-), the one default of `run_shake`,
`steady_response`, `solver.commands.shake_command` (hence the sweeps, the design search and
`rotor-sim reproduce`) and the CLI: the smallest of those measured that keeps the moment
ratio, the root lag moment amplitudes and the absorber stroke within 0.5 % of the converged
values over Fig. 9's range (absorber 3-7 Hz at 5 Hz forcing), with a margin (the table:
benchmarks/README.md, "Shake: steps per forcing period")."""
ERROR_ESTIMATE_KEYS = (
    "moment_ratio",
    "root_lag_moment_amplitude",
    "baseline_root_lag_moment_amplitude",
    "absorber_stroke_amplitude",
    "absorber_stroke_peak_to_peak",
)
"""The quantities of `ShakeResult.discretization_error` (those of the result by these names)."""
SHOOTING_TOL = 1e-8
"""Criterion of the shooting solve on the scaled period defect (-, `solver.periodic`)."""
SHOOTING_MAX_ITERATIONS = 20
"""Newton iterations of the shooting solve before it gives up (-): twice `solver.periodic`'s
default, for the undamped absorber tuned to the forcing (Fig. 12's zeta_a = 0 point), whose
period map is nearly singular and whose Newton iterations contract slowly before the
quadratic end, the more so the finer the step (benchmarks/README.md, "Shake: steps per
forcing period")."""
ENVELOPE_PERIODS = 5
"""Periods of the envelope (largest change) in `periods_to_settle`: longer than the beats of
a free mode against the forcing (3 periods for the uniform blade's 1L at 5 Hz)."""
DECAY_SPAN_PERIODS = 10
"""Periods between the two envelopes whose ratio gives the decay in `periods_to_settle`."""


class _Default(enum.Enum):
    MODEL_ABSORBER = "model's absorber"


MODEL_ABSORBER = _Default.MODEL_ABSORBER
"""Default of ``run_shake(absorber=...)``: use ``model.absorber``."""


class NotSteadyError(RuntimeError):
    """A shake run reached no steady state: the march did not settle and shooting failed (or
    was not allowed). The message says which run, what was tried and how far it got.

    Attributes
    ----------
    run : str
        ``"baseline"`` (the blade without absorber) or ``"absorber"``.
    periods : int
        Forcing periods marched.
    harmonic_change : float
        Relative change of the harmonics over the last marched period (-).
    rtol : float
        The steady-state tolerance on it (-).
    shooting_message : str or None
        How the shooting solve ended (None: not tried).
    """

    def __init__(
        self,
        run: str,
        periods: int,
        harmonic_change: float,
        rtol: float,
        shooting_message: str | None,
    ) -> None:
        self.run = run
        self.periods = periods
        self.harmonic_change = harmonic_change
        self.rtol = rtol
        self.shooting_message = shooting_message
        what = _RUN_LABEL[run]
        tried = (
            "shooting for the periodic state was not tried"
            if shooting_message is None
            else f"shooting for the periodic state failed ({shooting_message})"
        )
        super().__init__(
            f"the {what} run reached no steady state: {periods} forcing periods of time "
            f"marching left its harmonics changing by {100.0 * harmonic_change:.3g} % per period "
            f"(steady means at most {100.0 * rtol:.3g} %), and {tried}. No result is given "
            "because it would not be a steady response. More damping (structural, e.g. "
            "damping.ratio = 0.01, or of the absorber) or a force frequency away from the "
            "blade's natural frequencies gives one."
        )


_RUN_LABEL = {"baseline": "baseline (blade without absorber)", "absorber": "absorber"}


@dataclass(frozen=True)
class ShakeResult:
    """Steady response to the tip force, with and without the absorber.

    Attributes
    ----------
    force_amplitude_n, force_frequency_hz : float
        ``F0`` (N) and ``f`` (Hz) of ``F0 sin(2 pi f t)``.
    rotor_speed_rad_s : float
        Omega of the run (rad/s); 0 for the paper's experiment.
    absorber : Absorber or None
        The absorber of the run (None: the blade alone, then it equals the baseline).
    root_lag_moment_amplitude : float
        Amplitude of the forcing-frequency harmonic of ``M_lag`` over the last period (N m).
    root_lag_moment_phase_rad : float
        Its phase (cosine convention, referred to ``2 pi f t = 0``), rad.
    baseline_root_lag_moment_amplitude : float
        The same for the blade without absorber, same forcing (N m).
    moment_ratio : float
        ``root_lag_moment_amplitude / baseline_root_lag_moment_amplitude`` (-).
    absorber_stroke_peak_to_peak : float or None
        ``max y_a - min y_a`` over the samples of the last period (m); None without absorber.
    absorber_stroke_amplitude : float or None
        Forcing-frequency harmonic amplitude of ``y_a`` (m); None without absorber.
    periods, baseline_periods : int
        Forcing periods marched (with absorber / baseline), shooting not counted.
    steady, baseline_steady : bool
        Whether the response is a steady state (the march settled, or shooting found the
        periodic state and a period marched on from it repeated it within ``rtol``). False
        only with ``run_shake(require_steady=False)``: the amplitudes are then those of the
        last period marched.
    method, baseline_method : str
        How the response was obtained: ``"march"`` (time marching settled, or did not) or
        ``"shooting"`` (the periodic state solved for, `solver.periodic`).
    harmonic_change, baseline_harmonic_change : float
        Relative change of the harmonics 0..3 between the last two periods (-): the
        steady-state test's measure (``<= rtol`` when steady), for shooting between the two
        periods marched from the periodic state.
    period_defect, baseline_period_defect : float or None
        Shooting only: the scaled period defect of the periodic state (-); None for a march.
    steps_per_period : int
        Time steps per forcing period (``dt = 1 / (f N)``).
    discretization_error : dict of str to float, or None
        ``run_shake(error_estimate=True)`` only (None otherwise): for each quantity of
        `ERROR_ESTIMATE_KEYS` the result has (the strokes only with an absorber), the
        Richardson estimate of its relative time-step error, ``A_N / A - 1`` (-, signed;
        module docstring), from the same runs at ``steps_per_period // 2``. The moment ratio
        of the bare blade alone is exactly 1 (its estimate 0).
    steps, newton_iterations : int
        Time steps and Newton corrections of both runs together, shooting and the error
        estimate's runs included (a bare run kept from an earlier call, `BASELINE_MEMORY`,
        counts those it took then).
    wall_time_s : float
        Wall-clock time of the runs in this call (s; a kept bare run counts 0).
    notes : tuple of str
        Plain sentences on how each run ended when it was not simply a settled march.
    time_s : ndarray (N,)
        Sample times of the last period of the absorber run (s), step ends.
    root_lag_moment_nm : ndarray (N,)
        ``M_lag`` at those times (N m).
    absorber_stroke_m : ndarray (N,) or None
        ``y_a`` at those times (m).
    baseline_time_s, baseline_root_lag_moment_nm : ndarray (N,)
        Last period of the baseline run.
    """

    force_amplitude_n: float
    force_frequency_hz: float
    rotor_speed_rad_s: float
    absorber: Absorber | None
    root_lag_moment_amplitude: float
    root_lag_moment_phase_rad: float
    baseline_root_lag_moment_amplitude: float
    moment_ratio: float
    absorber_stroke_peak_to_peak: float | None
    absorber_stroke_amplitude: float | None
    periods: int
    baseline_periods: int
    steady: bool
    baseline_steady: bool
    method: str
    baseline_method: str
    harmonic_change: float
    baseline_harmonic_change: float
    period_defect: float | None
    baseline_period_defect: float | None
    steps_per_period: int
    discretization_error: dict[str, float] | None
    steps: int
    newton_iterations: int
    wall_time_s: float
    notes: tuple[str, ...]
    time_s: FloatArray = field(repr=False)
    root_lag_moment_nm: FloatArray = field(repr=False)
    absorber_stroke_m: FloatArray | None = field(repr=False)
    baseline_time_s: FloatArray = field(repr=False)
    baseline_root_lag_moment_nm: FloatArray = field(repr=False)

    @property
    def time_per_step_s(self) -> float:
        """Mean wall-clock time per time step (s)."""
        return self.wall_time_s / max(self.steps, 1)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data (lists for arrays and notes; the absorber as a dict or None)."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, tuple):
                value = list(value)
            elif isinstance(value, dict):
                value = dict(value)
            elif isinstance(value, Absorber):
                value = {
                    "mass_kg": value.mass_kg,
                    "natural_frequency_hz": value.natural_frequency_hz,
                    "damping_ratio": value.damping_ratio,
                    "station_m": value.station_m,
                    "initial_offset_m": value.initial_offset_m,
                }
            out[name] = value
        out["time_per_step_s"] = self.time_per_step_s
        return out


@dataclass(frozen=True)
class SteadyResponse:
    """Steady response of one blade (one run) to the tip force.

    Attributes
    ----------
    amplitude, phase : float
        Forcing-frequency harmonic of the root lag moment over the last period: amplitude (N m)
        and phase (rad, cosine convention referred to ``2 pi f t = 0``).
    stroke_p2p, stroke_amplitude : float or None
        Absorber stroke ``y_a``: sample peak-to-peak and forcing-harmonic amplitude over the
        last period (m); None without absorber.
    periods : int
        Forcing periods marched (shooting not counted).
    steady : bool
        Whether the response is a steady state (see `ShakeResult.steady`).
    method : str
        ``"march"`` or ``"shooting"``.
    harmonic_change : float
        Relative change of the harmonics between the last two periods (-).
    steps, iterations : int
        Time steps and Newton corrections, shooting included.
    wall_time_s : float
        Wall-clock time of the run (s).
    note : str
        How the run ended, in words, when not simply a settled march ("" then).
    t, moment, stroke : ndarray (N,)
        Last period: step-end times (s), root lag moment (N m), stroke (m, None without
        absorber).
    shooting : PeriodicState or None
        The shooting solve, if one was made (its convergence record).
    shooting_failure : str or None
        Why that attempt gave no steady state ("" if it did; None if none was made).
    """

    amplitude: float
    phase: float
    stroke_p2p: float | None
    stroke_amplitude: float | None
    periods: int
    steady: bool
    method: str
    harmonic_change: float
    steps: int
    iterations: int
    wall_time_s: float
    note: str
    t: FloatArray = field(repr=False)
    moment: FloatArray = field(repr=False)
    stroke: FloatArray | None = field(repr=False)
    shooting: PeriodicState | None = field(default=None, repr=False)
    shooting_failure: str | None = None

    @property
    def period_defect(self) -> float | None:
        """The shooting solve's scaled period defect (-), None for a march."""
        return self.shooting.defect if self.method == "shooting" and self.shooting else None


SHAKE_RHO_INF = BLADE_RHO_INF
"""Spectral radius at infinity of the generalized-alpha scheme of the shake runs (-).

The Sec. III runs are long (tens to hundreds of forcing periods) and, with a lightly damped
absorber, nothing dissipates the unresolved modes (axial, high lag-slope: omega dt >> 1). Under
the trapezoidal rule (rho_inf = 1) the moderate-deflection couplings pump energy into them:
with an undamped 4 Hz absorber |q_ddot| grew from 30 to 1e5 m/s^2 in 40 s and Newton failed.
rho_inf = 0.9 damps them within tens of steps and stays second order: on the 6 kg / 5 Hz /
0.1 case the moment amplitude moves by 5e-5 relative and the stroke by less than 1e-6
(`solver.newmark`, `tests/solver/test_generalized_alpha.py`). It also keeps the shooting's
``I - dP`` well conditioned (`solver.periodic`)."""

SHAKE_TOL_RESIDUAL = 1e-6
"""Newton residual tolerance of the shake's march (-) on the weights F0 (N) / F0 l_e (N m):
1 mN on 1 kN. The same results as full Newton to six digits, ten times faster."""


def shake_settings(force_amplitude_n: float) -> StepSettings:
    """The step settings of the shake's march: generalized-alpha `SHAKE_RHO_INF`, the kept
    tangent, the residual test at `SHAKE_TOL_RESIDUAL` on the force scale ``F0`` (N)."""
    return StepSettings(
        rho_inf=SHAKE_RHO_INF,
        stop_test="residual",
        tol_residual=SHAKE_TOL_RESIDUAL,
        force_scale_n=force_amplitude_n,
    )


def tip_force(model: BladeModel, F0: float, f: float) -> Callable[[float, FloatArray], None]:
    """``force(t, out)``: adds ``F0 sin(2 pi f t)`` (N) on the tip node's lag DOF."""
    tip = build_dof_map(model).node_dof(model.n_elements, "v")
    omega_f = 2.0 * math.pi * f

    def force(t: float, out: FloatArray) -> None:
        out[tip] += F0 * math.sin(omega_f * t)

    return force


def _relative_change(c: NDArray[np.complex128], previous: NDArray[np.complex128]) -> float:
    """``max`` over channels of ``max_n |c_n - c_n'| / max_n |c_n|`` (-): the measure of
    `steady_state_reached` (``<= rtol`` when steady)."""
    diff = np.max(np.abs(c - previous), axis=0)
    scale = np.max(np.abs(c), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(scale > 0.0, diff / scale, np.where(diff > 0.0, np.inf, 0.0))
    return float(np.max(ratio))


def periods_to_settle(changes: Sequence[float], rtol: float) -> float:
    """Further periods a march needs until its period-to-period change falls to ``rtol``.

    ``changes`` are the relative changes of the harmonics of consecutive periods (-),
    oldest first. Their envelope (the largest over the last `ENVELOPE_PERIODS`) is compared
    with the envelope `DECAY_SPAN_PERIODS` earlier: a ratio ``rho^span`` means a transient
    decaying by ``rho`` per period (that of the slowest mode once it dominates), extrapolated
    geometrically. Returns 0 if settled, inf if not decaying, NaN if too few periods to tell.
    """
    need = ENVELOPE_PERIODS + DECAY_SPAN_PERIODS
    if len(changes) < need:
        return math.nan
    now = max(changes[-ENVELOPE_PERIODS:])
    then = max(changes[-need:-DECAY_SPAN_PERIODS])
    if now <= rtol:
        return 0.0
    if not (0.0 < now < then):
        return math.inf
    rho = (now / then) ** (1.0 / DECAY_SPAN_PERIODS)
    return math.log(rtol / now) / math.log(rho)


class _Recorder:
    """The last two periods of the root lag moment (and stroke), stepped period by period,
    and the relative change of their harmonics."""

    def __init__(self, N: int, with_absorber: bool) -> None:
        self.N = N
        self.channels = 2 if with_absorber else 1
        self.hist = np.zeros((2 * N, self.channels))
        self.t = np.zeros(2 * N)
        self.coefficients: NDArray[np.complex128] | None = None
        self.change = math.inf
        self._out: Outputs | None = None

    def period(self, sim: RotorSimulation) -> None:
        """Step ``sim`` one period into the buffer (the older period moves up)."""
        N, hist, t = self.N, self.hist, self.t
        hist[:N] = hist[N:]
        t[:N] = t[N:]
        stroke = self.channels == 2
        out = self._out
        for j in range(N):
            out = sim.step(out=out)
            hist[N + j, 0] = out.root_lag_moment_blade_nm
            if stroke:
                hist[N + j, 1] = out.stroke_m
            t[N + j] = out.time_s
        self._out = out
        c = harmonic_content(hist[N:], N, N_HARMONICS).coefficients
        if self.coefficients is not None:
            self.change = _relative_change(c, self.coefficients)
        self.coefficients = c


@dataclass(frozen=True)
class _Shot:
    """A shooting attempt: the solve, the two periods marched from its state, its cost, and
    why it does not count as a steady state ("" if it does)."""

    solve: PeriodicState
    recorder: _Recorder
    steps: int
    iterations: int
    failure: str


def _shoot(
    model: BladeModel,
    force: Callable[[float, FloatArray], None],
    settings: StepSettings,
    march: RotorSimulation,
    N: int,
    rtol: float,
    report: Callable[[float, str], None],
    fraction: float,
) -> _Shot:
    """Shoot for the periodic state from the march's state, on a twin simulation with the
    shooting settings, and march two periods from it (the check of `ShakeResult.steady`)."""
    twin = RotorSimulation(
        model,
        time_step_s=march.dt,
        settings=shooting_settings(settings),
        applied_force=force,
    )
    first: list[float] = []

    def on_iteration(it: ShootingIteration) -> None:
        if not first:
            first.append(it.defect)
        d0 = first[0]
        gained = math.log(d0 / it.defect) / math.log(d0 / it.tol) if d0 > it.tol else 1.0
        report(
            fraction + (1.0 - fraction) * 0.9 * min(max(gained, 0.0), 1.0),
            f"shooting, Newton iteration {it.iteration}: period defect {it.defect:.1e} "
            f"(criterion {it.tol:.0e}), {it.period_maps} period maps",
        )

    solve = find_periodic_state(
        twin,
        N,
        march.snapshot(),
        tol=SHOOTING_TOL,
        max_iterations=SHOOTING_MAX_ITERATIONS,
        progress=on_iteration,
    )
    recorder = _Recorder(N, model.absorber is not None)
    failure = solve.message
    if solve.converged:
        recorder.period(twin)
        recorder.period(twin)
        failure = (
            ""
            if recorder.change <= rtol
            else f"{solve.message}, but the period after it changed the harmonics by "
            f"{recorder.change:.2g}, more than {rtol:g}"
        )
    return _Shot(solve, recorder, twin.integrator.n_steps, twin.integrator.n_iterations, failure)


def steady_response(
    model: BladeModel,
    force_amplitude_n: float,
    force_frequency_hz: float,
    *,
    steps_per_period: int = STEPS_PER_PERIOD,
    max_periods: int = 400,
    rtol: float = 1e-4,
    shooting: bool = True,
    progress: Callable[[float, str], None] | None = None,
) -> SteadyResponse:
    """One run of ``model`` (its own absorber) from rest to the steady state: march, and
    shoot when the march will not settle within ``max_periods`` (module docstring).

    Arguments as in :func:`run_shake` (not validated here); ``shooting=False`` only marches.
    ``progress(fraction, text)`` after every period and every shooting iteration: the
    fraction of this run's worst case done (in [0, 1], nondecreasing) and what it is doing.
    """
    start = time.perf_counter()
    F0, f, N = force_amplitude_n, force_frequency_hz, steps_per_period
    force = tip_force(model, F0, f)
    settings = shake_settings(F0)
    sim = RotorSimulation(model, time_step_s=1.0 / (f * N), settings=settings, applied_force=force)
    rec = _Recorder(N, model.absorber is not None)
    done = [0.0]

    def report(fraction: float, text: str) -> None:
        done[0] = max(done[0], min(fraction, 1.0))
        if progress is not None:
            progress(done[0], text)

    steady = False
    periods = 0
    changes: list[float] = []
    shot: _Shot | None = None
    why = ""
    for p in range(max_periods):
        rec.period(sim)
        periods = p + 1
        if periods >= 2:
            changes.append(rec.change)
        change = f"{rec.change:.1e}" if periods >= 2 else "-"
        report(
            periods / max_periods,
            f"march, period {periods} of at most {max_periods}: harmonics change "
            f"{change} per period (steady at {rtol:.0e})",
        )
        if periods >= 2 and steady_state_reached(rec.hist, N, N_HARMONICS, rtol=rtol):
            steady = True
            break
        if not shooting or shot is not None:
            continue
        remaining = periods_to_settle(changes, rtol)
        if periods < max_periods and (math.isnan(remaining) or periods + remaining <= max_periods):
            continue
        if periods == max_periods:
            why = f"the march had not settled after {periods} periods"
        elif math.isinf(remaining):
            why = (
                f"the march would not settle within {max_periods} periods (its transient "
                f"was not decaying after {periods})"
            )
        else:
            why = (
                f"the march would not settle within {max_periods} periods (about "
                f"{periods + remaining:.0f} needed, estimated after {periods})"
            )
        why += f", harmonics changing {100.0 * rec.change:.3g} % per period"
        report(periods / max_periods, f"{why}: shooting for the periodic state")
        shot = _shoot(model, force, settings, sim, N, rtol, report, periods / max_periods)
        if not shot.failure:
            break

    steps, iterations = sim.integrator.n_steps, sim.integrator.n_iterations
    if shot is not None:
        steps += shot.steps
        iterations += shot.iterations
    method = "march"
    used = rec
    if shot is not None and not shot.failure:
        method, used, steady = "shooting", shot.recorder, True
        note = (
            f"{why}; the periodic state was found by shooting ({shot.solve.message}, "
            f"{shot.solve.period_maps} period maps)"
        )
    elif shot is not None:
        ending = f"settled after {periods} periods" if steady else "did not settle either"
        note = f"{why}; shooting failed ({shot.failure}); the march went on and {ending}"
    elif not steady:
        note = (
            f"the march had not settled after {periods} periods (harmonics changing "
            f"{100.0 * rec.change:.3g} % per period); shooting was not tried"
        )
    else:
        note = ""
    last = used.hist[N:]
    times = used.t[N:].copy()
    hc = harmonic_content(last, N, N_HARMONICS, psi0=2.0 * math.pi * f * times[0])
    with_absorber = model.absorber is not None
    return SteadyResponse(
        amplitude=float(hc.amplitude[1, 0]),
        phase=float(hc.phase[1, 0]),
        stroke_p2p=float(hc.peak_to_peak[1]) if with_absorber else None,
        stroke_amplitude=float(hc.amplitude[1, 1]) if with_absorber else None,
        periods=periods,
        steady=steady,
        method=method,
        harmonic_change=used.change,
        steps=steps,
        iterations=iterations,
        wall_time_s=time.perf_counter() - start,
        note=note,
        t=times,
        moment=last[:, 0].copy(),
        stroke=last[:, 1].copy() if with_absorber else None,
        shooting=shot.solve if shot is not None else None,
        shooting_failure=shot.failure if shot is not None else None,
    )


BASELINE_MEMORY = 64
"""Bare-blade runs `run_shake` keeps per process (-): a design search or a sweep over the
absorber runs the same bare blade at the same forcing for every candidate; the run is
deterministic, so the kept one is the one it would compute (about 80 % of a shake design's
time before)."""
_baselines: dict[tuple[Any, ...], SteadyResponse] = {}


def forget_baselines() -> None:
    """Drop the bare-blade runs kept by `run_shake` (`BASELINE_MEMORY`)."""
    _baselines.clear()


def run_shake(
    model: BladeModel,
    *,
    force_amplitude_n: float,
    force_frequency_hz: float,
    absorber: Absorber | _Default | None = MODEL_ABSORBER,
    steps_per_period: int = STEPS_PER_PERIOD,
    max_periods: int = 400,
    rtol: float = 1e-4,
    shooting: bool = True,
    require_steady: bool = True,
    error_estimate: bool = False,
    progress: Callable[[float], None] | None = None,
    status: Callable[[str], None] | None = None,
) -> ShakeResult:
    """Steady root lag moment under a tip lag force, with and without an absorber.

    Parameters
    ----------
    model : BladeModel
        The blade (its rotor speed is used; the paper's experiment is at 0 rpm).
    force_amplitude_n : float
        ``F0`` (N), > 0.
    force_frequency_hz : float
        ``f`` (Hz), > 0.
    absorber : Absorber or None, optional
        The absorber to fit (replacing ``model.absorber``); None runs the bare blade only (the
        result then equals the baseline, ratio 1). Default: the model's own absorber.
    steps_per_period : int
        Time steps per forcing period (>= 8), default `STEPS_PER_PERIOD`.
    max_periods : int
        Upper bound on the forcing periods marched in each run (>= 2).
    rtol : float
        Steady-state tolerance on the harmonics 0..3 of the last two periods, in (0, 1).
    shooting : bool
        Solve for the periodic state when a march will not settle (module docstring); False
        only marches.
    require_steady : bool
        Raise :class:`NotSteadyError` when a run reaches no steady state (default); False
        returns it with ``steady`` False (the last period marched).
    error_estimate : bool
        Repeat the runs at ``steps_per_period // 2`` steps (then >= 16) and report the
        Richardson estimate of the time-step error (`ShakeResult.discretization_error`,
        module docstring); the runs at half the steps on top.
    progress : callable, optional
        ``progress(fraction)`` after every period and every shooting iteration, fraction in
        [0, 1] of the worst-case work (each run's share: its ``max_periods``, or the
        shooting; an error estimate's run half a run's); nondecreasing, called with 1.0 at
        the end.
    status : callable, optional
        ``status(text)`` with the same calls: which run, and what it is doing (march period
        and harmonic change; shooting iteration and period defect), in words.

    Returns
    -------
    ShakeResult

    Raises
    ------
    ParameterError
        On an invalid argument (the message names it).
    NotSteadyError
        A run reached no steady state (``require_steady``): the message names the run and
        what was tried.
    solver.simulation.StepFailedError
        If a time step of the march fails (not expected for this nearly linear problem).
    """
    if not isinstance(model, BladeModel):
        raise ParameterError(f"model: must be a BladeModel, got {type(model).__name__}")
    F0 = check_positive(force_amplitude_n, "force_amplitude_n")
    f = check_positive(force_frequency_hz, "force_frequency_hz")
    N = check_integer(steps_per_period, "steps_per_period", minimum=8)
    max_p = check_integer(max_periods, "max_periods", minimum=2)
    rt = check_real(rtol, "rtol", minimum=0.0, maximum=1.0, exclusive_minimum=True)
    if rt >= 1.0:
        raise ParameterError(f"rtol: must be < 1, got {rtol!r}")
    if not isinstance(error_estimate, bool):
        raise ParameterError(f"error_estimate: must be True or False, got {error_estimate!r}")
    if absorber is MODEL_ABSORBER:
        chosen = model.absorber
    elif absorber is None or isinstance(absorber, Absorber):
        chosen = absorber
    else:
        raise ParameterError(f"absorber: must be an Absorber or None, got {absorber!r}")
    if chosen is not None and chosen.station_m > model.length_m + 1e-12:
        raise ParameterError(
            f"absorber.station_m: {chosen.station_m} m is beyond the blade tip at "
            f"{model.length_m} m"
        )
    with_absorber = model.with_changes(absorber=chosen)
    bare = model.with_changes(absorber=None)
    n_runs = 2 if chosen is not None else 1
    M = N // 2
    if error_estimate and M < 8:
        raise ParameterError(
            f"error_estimate: the estimate reruns at steps_per_period // 2, which must be >= 8; "
            f"steps_per_period is {N}"
        )
    # (steps a period, share of the work): the run asked for, then the estimate's
    plan = [(N, 1.0)] + ([(M, M / N)] if error_estimate else [])
    total = n_runs * sum(share for _, share in plan)
    done = [0.0]

    def reporter(start: float, share: float, label: str) -> Callable[[float, str], None]:
        def report(fraction: float, text: str) -> None:
            done[0] = max(done[0], min((start + share * fraction) / total, 1.0))
            if progress is not None:
                progress(done[0])
            if status is not None:
                status(f"{label}: {text}")

        return report

    def one(
        n: int, run: str, blade: BladeModel, report: Callable[[float, str], None]
    ) -> SteadyResponse:
        response = steady_response(
            blade,
            F0,
            f,
            steps_per_period=n,
            max_periods=max_p,
            rtol=rt,
            shooting=shooting,
            progress=report,
        )
        if require_steady and not response.steady:
            raise NotSteadyError(
                run, response.periods, response.harmonic_change, rt, response.shooting_failure
            )
        return response

    def pair(n: int, start: float, share: float) -> tuple[SteadyResponse, SteadyResponse, float]:
        """The bare and the absorber runs at ``n`` steps a period, and their wall time (s)."""
        extra = "" if n == N else f", {n} steps a period (the error estimate)"
        key = (bare, F0, f, n, max_p, rt, shooting, require_steady)
        kept = _baselines.get(key)
        report = reporter(start, share, _RUN_LABEL["baseline"] + extra)
        if kept is None:
            base = one(n, "baseline", bare, report)
            for a in (base.t, base.moment, base.stroke):  # shared by the results that reuse it
                if a is not None:
                    a.flags.writeable = False
            while len(_baselines) >= BASELINE_MEMORY:  # the oldest first (dicts keep order)
                del _baselines[next(iter(_baselines))]
            _baselines[key] = base
            wall = base.wall_time_s
        else:
            base, wall = kept, 0.0
            report(1.0, "the same bare blade and forcing as an earlier run: kept")
        if chosen is None:
            return base, base, wall
        label = _RUN_LABEL["absorber"] + extra
        run = one(n, "absorber", with_absorber, reporter(start + share, share, label))
        return base, run, wall + run.wall_time_s

    base, run, wall = pair(N, 0.0, 1.0)
    runs = [base] + ([run] if chosen is not None else [])
    error: dict[str, float] | None = None
    if error_estimate:
        coarse_base, coarse_run, coarse_wall = pair(M, n_runs * 1.0, M / N)
        wall += coarse_wall
        runs += [coarse_base] + ([coarse_run] if chosen is not None else [])
        fine = _estimated(base, run, chosen is not None)
        coarse = _estimated(coarse_base, coarse_run, chosen is not None)
        error = {k: _richardson(v, coarse[k], N / M) for k, v in fine.items()}
    if progress is not None:
        progress(1.0)
    notes = tuple(
        f"{_RUN_LABEL[name]}: {r.note}"
        for name, r in (("baseline", base), ("absorber", run))
        if r.note and (name == "baseline" or chosen is not None)
    )
    return ShakeResult(
        force_amplitude_n=F0,
        force_frequency_hz=f,
        rotor_speed_rad_s=float(model.rotor.rotor_speed_rad_s),
        absorber=chosen,
        root_lag_moment_amplitude=run.amplitude,
        root_lag_moment_phase_rad=run.phase,
        baseline_root_lag_moment_amplitude=base.amplitude,
        moment_ratio=run.amplitude / base.amplitude,
        absorber_stroke_peak_to_peak=run.stroke_p2p,
        absorber_stroke_amplitude=run.stroke_amplitude,
        periods=run.periods,
        baseline_periods=base.periods,
        steady=run.steady,
        baseline_steady=base.steady,
        method=run.method,
        baseline_method=base.method,
        harmonic_change=run.harmonic_change,
        baseline_harmonic_change=base.harmonic_change,
        period_defect=run.period_defect,
        baseline_period_defect=base.period_defect,
        steps_per_period=N,
        discretization_error=error,
        steps=sum(r.steps for r in runs),
        newton_iterations=sum(r.iterations for r in runs),
        wall_time_s=wall,
        notes=notes,
        time_s=run.t,
        root_lag_moment_nm=run.moment,
        absorber_stroke_m=run.stroke,
        baseline_time_s=base.t,
        baseline_root_lag_moment_nm=base.moment,
    )


def _estimated(base: SteadyResponse, run: SteadyResponse, with_absorber: bool) -> dict[str, float]:
    """The quantities of `ERROR_ESTIMATE_KEYS` of one pair of runs (the strokes only with an
    absorber), as `run_shake` reports them."""
    values = {
        "moment_ratio": run.amplitude / base.amplitude,
        "root_lag_moment_amplitude": run.amplitude,
        "baseline_root_lag_moment_amplitude": base.amplitude,
    }
    if with_absorber and run.stroke_amplitude is not None and run.stroke_p2p is not None:
        values["absorber_stroke_amplitude"] = run.stroke_amplitude
        values["absorber_stroke_peak_to_peak"] = run.stroke_p2p
    return values


def _richardson(fine: float, coarse: float, ratio: float) -> float:
    """Relative error of ``fine`` (at N steps) estimated from ``coarse`` (at N / ``ratio``)
    for a second-order scheme: ``(coarse - fine) / (ratio^2 - 1) / fine`` (-; 0 if ``fine``
    is 0)."""
    if fine == 0.0:
        return 0.0
    return (coarse - fine) / (ratio * ratio - 1.0) / fine
