"""The paper's Section III experiment ("shake"): a harmonic lag force at the blade tip.

A force ``F(t) = F0 sin(2 pi f t)`` (N) acts on the lag displacement ``v`` of the tip node
(``BladeSystem(applied_force=...)``). The blade starts at rest in its static equilibrium
(``q = 0`` at 0 rpm) at ``t = 0`` and is integrated with the implicit Newmark family
(generalized-alpha with ``rho_inf`` = `SHAKE_RHO_INF`, Newton on a kept tangent;
`solver.newmark`) until the root lag moment (and the absorber
stroke) are periodic: the harmonics 0..H of the last two forcing periods agree within ``rtol``
(`solver.harmonics.steady_state_reached`). The same run is repeated for the blade without
absorber (the baseline) and the paper's "moment ratio" (Figs. 9, 10, 12, 16) is the ratio of
the forcing-frequency harmonic amplitudes.

Root lag moment (paper Sec. II-G)
---------------------------------
The structural lagwise root bending moment is the generalized elastic force of the root
element at its root slope DOF ``v'(0)``, ``F_v' = dU_0/dv'_1`` (N m, `BladeSystem.
element_elastic_force`). For the Hermite element ``F_v' = -EI v''(0)`` plus the (small)
consistent share of the element's distributed load, so the moment reported here is

    M_lag(t) = -F_v'(t)       (N m, in the pitch frame),

positive when the blade bends toward the leading edge (+v): a static tip force ``+F0`` gives
``M_lag = +F0 L``, the sign of ``EI v''(0)`` of the closed-form reference
(`tests/reference/absorber_beam.py`).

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
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.harmonics import harmonic_content, steady_state_reached
from solver.loads import root_lag_moment
from solver.newmark import NewmarkIntegrator, NewmarkParams, State
from solver.params import Absorber, BladeModel, ParameterError
from solver.settings import BLADE_RHO_INF
from solver.system import BladeSystem

FloatArray = NDArray[np.float64]

__all__ = [
    "MODEL_ABSORBER",
    "ShakeResult",
    "SteadyResponse",
    "root_lag_moment",
    "run_shake",
    "steady_response",
]

N_HARMONICS = 3
"""Harmonics 0..3 of the forcing frequency enter the steady-state test."""


class _Default(enum.Enum):
    MODEL_ABSORBER = "model's absorber"


MODEL_ABSORBER = _Default.MODEL_ABSORBER
"""Default of ``run_shake(absorber=...)``: use ``model.absorber``."""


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
        Forcing periods simulated (with absorber / baseline).
    steady, baseline_steady : bool
        Whether the steady-state test passed; False means ``max_periods`` ran out and the
        amplitudes are those of the last period simulated.
    steps_per_period : int
        Time steps per forcing period (``dt = 1 / (f N)``).
    steps, newton_iterations : int
        Time steps and Newton corrections of both runs together.
    wall_time_s : float
        Wall-clock time of both runs (s).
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
    steps_per_period: int
    steps: int
    newton_iterations: int
    wall_time_s: float
    time_s: FloatArray = field(repr=False)
    root_lag_moment_nm: FloatArray = field(repr=False)
    absorber_stroke_m: FloatArray | None = field(repr=False)
    baseline_time_s: FloatArray = field(repr=False)
    baseline_root_lag_moment_nm: FloatArray = field(repr=False)

    @property
    def time_per_step_s(self) -> float:
        """Mean wall-clock time per Newmark step (s)."""
        return self.wall_time_s / max(self.steps, 1)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data (lists for arrays; the absorber as a dict or None)."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                value = value.tolist()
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
    """Steady response of one blade (one Newmark run) to the tip force.

    Attributes
    ----------
    amplitude, phase : float
        Forcing-frequency harmonic of the root lag moment over the last period: amplitude (N m)
        and phase (rad, cosine convention referred to ``2 pi f t = 0``).
    stroke_p2p, stroke_amplitude : float or None
        Absorber stroke ``y_a``: sample peak-to-peak and forcing-harmonic amplitude over the
        last period (m); None without absorber.
    periods : int
        Forcing periods simulated.
    steady : bool
        Whether the steady-state test passed (False: ``max_periods`` ran out).
    steps, iterations : int
        Newmark steps and Newton corrections.
    wall_time_s : float
        Wall-clock time of the run (s).
    t, moment, stroke : ndarray (N,)
        Last period: step-end times (s), root lag moment (N m), stroke (m, None without
        absorber).
    """

    amplitude: float
    phase: float
    stroke_p2p: float | None
    stroke_amplitude: float | None
    periods: int
    steady: bool
    steps: int
    iterations: int
    wall_time_s: float
    t: FloatArray = field(repr=False)
    moment: FloatArray = field(repr=False)
    stroke: FloatArray | None = field(repr=False)


def _check_positive_finite(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name}: must be a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ParameterError(f"{name}: must be positive and finite, got {value!r}")
    return v


def _check_int(value: object, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ParameterError(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


SHAKE_RHO_INF = BLADE_RHO_INF
"""Spectral radius at infinity of the generalized-alpha scheme of the shake runs (-).

The Sec. III runs are long (tens to hundreds of forcing periods) and, with a lightly damped
absorber, nothing dissipates the unresolved modes (axial, high lag-slope: omega dt >> 1). Under
the trapezoidal rule (rho_inf = 1) the moderate-deflection couplings pump energy into them:
with an undamped 4 Hz absorber |q_ddot| grew from 30 to 1e5 m/s^2 in 40 s and Newton failed.
rho_inf = 0.9 damps them within tens of steps and stays second order: on the 6 kg / 5 Hz /
0.1 case the moment amplitude moves by 5e-5 relative and the stroke by less than 1e-6
(`solver.newmark`, `tests/solver/test_generalized_alpha.py`)."""

_NEWTON = NewmarkParams(tol_residual=1e-6, max_iter=20, newton="reuse", rho_inf=SHAKE_RHO_INF)
"""Newton settings: the factorized tangent kept across steps, refreshed when a correction
contracts slowly (`solver.newmark`), to ``tol_residual`` 1e-6 of the weights F0 (N) / F0 l_e
(N m): 1 mN on 1 kN. The same results as full Newton to six digits, ten times faster."""


def steady_response(
    model: BladeModel,
    force_amplitude_n: float,
    force_frequency_hz: float,
    *,
    steps_per_period: int = 64,
    max_periods: int = 400,
    rtol: float = 1e-4,
    progress: Callable[[int], None] | None = None,
) -> SteadyResponse:
    """One Newmark run of ``model`` (its own absorber) from rest to the steady state.

    Arguments as in :func:`run_shake` (not validated here); ``progress(periods_done)`` is
    called after every forcing period.
    """
    start = time.perf_counter()
    F0, f, N = force_amplitude_n, force_frequency_hz, steps_per_period
    omega_f = 2.0 * math.pi * f
    holder: dict[str, int] = {}

    def tip_force(t: float, out: FloatArray) -> None:
        out[holder["tip"]] += F0 * math.sin(omega_f * t)

    system = BladeSystem(model, applied_force=tip_force)
    dofs = system.dofs
    holder["tip"] = dofs.node_dof(model.n_elements, "v")
    n = system.n_dof
    ia = dofs.absorber_index

    q0 = np.zeros(n)
    if system.rotor_speed_rad_s > 0.0:
        from solver.modes import static_equilibrium

        q0 = static_equilibrium(system)
    # F(0) = 0 and the static equilibrium make q_ddot = 0 consistent at t = 0 (q_dot = 0).
    state = State.from_arrays(0.0, q0, np.zeros(n), np.zeros(n))

    # Residual weights: F0 (N) for forces, F0 times the element length (N m) for moments.
    le = system.element_length_m
    r_scale = np.array(
        [F0 * le if k in ("v'", "w'", "phi", "beta", "zeta", "theta") else F0 for k in dofs.kinds]
    )
    integ = NewmarkIntegrator(system, state, 1.0 / (f * N), _NEWTON, r_scale=r_scale)

    channels = 2 if ia >= 0 else 1
    hist = np.zeros((2 * N, channels))  # the last two periods
    t_hist = np.zeros(2 * N)
    steady = False
    periods = 0
    for p in range(max_periods):
        hist[:N] = hist[N:]
        t_hist[:N] = t_hist[N:]
        for j in range(N):
            st = integ.step()
            hist[N + j, 0] = root_lag_moment(system, st.q)
            if ia >= 0:
                hist[N + j, 1] = st.q[ia]
            t_hist[N + j] = st.t
        periods = p + 1
        if progress is not None:
            progress(periods)
        if periods >= 2 and steady_state_reached(hist, N, N_HARMONICS, rtol=rtol):
            steady = True
            break

    last = hist[N:]
    psi0 = omega_f * t_hist[N]
    hc = harmonic_content(last, N, N_HARMONICS, psi0=psi0)
    stroke = last[:, 1].copy() if ia >= 0 else None
    return SteadyResponse(
        amplitude=float(hc.amplitude[1, 0]),
        phase=float(hc.phase[1, 0]),
        stroke_p2p=float(hc.peak_to_peak[1]) if ia >= 0 else None,
        stroke_amplitude=float(hc.amplitude[1, 1]) if ia >= 0 else None,
        periods=periods,
        steady=steady,
        steps=integ.n_steps,
        iterations=integ.n_iterations,
        wall_time_s=time.perf_counter() - start,
        t=t_hist[N:].copy(),
        moment=last[:, 0].copy(),
        stroke=stroke,
    )


def run_shake(
    model: BladeModel,
    *,
    force_amplitude_n: float,
    force_frequency_hz: float,
    absorber: Absorber | _Default | None = MODEL_ABSORBER,
    steps_per_period: int = 64,
    max_periods: int = 400,
    rtol: float = 1e-4,
    progress: Callable[[float], None] | None = None,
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
        Newmark steps per forcing period (>= 8); 64 resolves 5 Hz to a discrete-frequency error
        ``(w dt)^2 / 12 = 0.08 %``.
    max_periods : int
        Upper bound on the forcing periods of each run (>= 2).
    rtol : float
        Steady-state tolerance on the harmonics 0..3 of the last two periods, in (0, 1).
    progress : callable, optional
        ``progress(fraction)`` after every period, fraction in [0, 1] of the worst-case work
        (two runs of ``max_periods``); called with 1.0 at the end.

    Returns
    -------
    ShakeResult

    Raises
    ------
    ParameterError
        On an invalid argument (the message names it).
    solver.newmark.NewmarkConvergenceError
        If a Newton iteration fails (not expected for this nearly linear problem).
    """
    if not isinstance(model, BladeModel):
        raise ParameterError(f"model: must be a BladeModel, got {type(model).__name__}")
    F0 = _check_positive_finite(force_amplitude_n, "force_amplitude_n")
    f = _check_positive_finite(force_frequency_hz, "force_frequency_hz")
    N = _check_int(steps_per_period, "steps_per_period", 8)
    max_p = _check_int(max_periods, "max_periods", 2)
    rt = _check_positive_finite(rtol, "rtol")
    if rt >= 1.0:
        raise ParameterError(f"rtol: must be < 1, got {rtol!r}")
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
    done = [0]

    def report(_: int) -> None:
        done[0] += 1
        if progress is not None:
            progress(min(done[0] / (n_runs * max_p), 1.0))

    settings: dict[str, Any] = dict(steps_per_period=N, max_periods=max_p, rtol=rt, progress=report)
    base = steady_response(bare, F0, f, **settings)
    run = steady_response(with_absorber, F0, f, **settings) if chosen is not None else base
    wall = base.wall_time_s + (run.wall_time_s if chosen is not None else 0.0)
    if progress is not None:
        progress(1.0)
    steps = base.steps + (run.steps if chosen is not None else 0)
    iters = base.iterations + (run.iterations if chosen is not None else 0)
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
        steps_per_period=N,
        steps=steps,
        newton_iterations=iters,
        wall_time_s=wall,
        time_s=run.t,
        root_lag_moment_nm=run.moment,
        absorber_stroke_m=run.stroke,
        baseline_time_s=base.t,
        baseline_root_lag_moment_nm=base.moment,
    )
