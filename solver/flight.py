"""The aeroelastic rotor trimmed in the wind tunnel and its periodic loads (paper Sec. II-F,
II-G): what `RotorSimulation.trim` and ``rotor-sim trim`` run.

The loop (Eq. 16-19, its pieces in `solver.trim`): fly one revolution at the controls,
measure the rotor's ``C_T`` and the tip-path plane ``(beta_1c, beta_1s)`` of the blade's tip
response over it (`solver.aero.coupling`), update the controls by the approximate Jacobian,
and extrapolate the state the next revolution starts from by Anderson mixing of the
revolutions flown (`AndersonMixing`: the lightly damped lag and absorber modes would
otherwise take a hundred revolutions to settle), until the targets are met (``C_T`` within
1e-5, both tilts within 0.01 deg) **and** the response is periodic. Periodic, per quantity
(`periodic_change`): each n/rev harmonic (n = 0..4, complex) and the peak-to-peak of the
root and tip moments and of the absorber stroke changes, from one revolution to the next, by
at most ``periodic_rtol`` (1e-3 by default) of itself, or of `PERIODIC_FLOOR` / rtol when it
is smaller (a 40 N m 3/rev is judged against 0.5 N m, not against the 1/rev). The two
revolutions compared fly the same controls, and the second starts where the first ended:
when the mixing proposed the first one's start, a revolution more is flown from its end, so
the loads reported, those of the last revolution, are of a flight no extrapolation made
(tests/solver/test_trim_periodic.py flies them on 60 revolutions).

Starting point: the state of the simulation (a fresh one is at rest in its static
equilibrium; a restored trimmed snapshot warm-starts), the inflow at the steady Pitt-Peters
value of the target thrust when it is still zero, and the controls given or else the
collective of the closed-form thrust (Eq. 18 with that inflow, no cyclic).

The Jacobian's rotor numbers come from the model: solidity ``N c / (pi R)``, the table's
lift slope at 3/4 radius (`lift_slope`), the Lock number ``rho a c R^4 / I_beta`` with the
flap inertia of the blade and absorber about the hub, and the first flap frequency of the
blade in vacuum (`solver.modes`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from solver.aero.airfoil import load_airfoil
from solver.aero.inflow import steady_inflow
from solver.aero.section import SPEED_OF_SOUND_M_S
from solver.params import BladeModel, Flight
from solver.revolution import RevolutionRecorder, RevolutionSummary
from solver.trim import (
    OUT_OF_REACH_REVOLUTIONS,
    THRUST_TOLERANCE,
    TILT_TOLERANCE_RAD,
    TrimResult,
    TrimStep,
    TrimTargets,
    approximate_jacobian,
    control_update,
    is_on_target,
    limits_pushed,
    measured_step,
    out_of_reach,
    trim_result,
    unconverged,
)
from solver.validation import check_integer, check_positive

if TYPE_CHECKING:
    from solver.simulation import RotorSimulation

TRIM_CHANNELS = (
    "root_lag_moment_hub_nm",
    "root_flap_moment_hub_nm",
    "tip_lag_moment_nm",
    "stroke_m",
    "chordwise_position_m",
    "on_stop",
)
"""The outputs summarized per revolution while trimming (N m, m, and 0 / 1 for on a stop;
the last three only with an absorber)."""
PERIODIC_CHANNELS = TRIM_CHANNELS[:4]
"""The channels whose harmonics must settle (the chordwise position is the stroke moved)."""
PERIODIC_FLOOR = {
    "root_lag_moment_hub_nm": 0.5,
    "root_flap_moment_hub_nm": 0.5,
    "tip_lag_moment_nm": 0.5,
    "stroke_m": 1e-5,
}
"""Absolute floor of each channel's periodicity tolerance (N m, m): a quantity smaller than
``floor / periodic_rtol`` (500 N m, 1 cm at the default 1e-3) is periodic when it changes by
less than the floor from one revolution to the next."""
DEFAULT_MAX_REVOLUTIONS = 150
_CONTROLS = ("collective_rad", "lateral_cyclic_rad", "longitudinal_cyclic_rad")
PERIODIC_RTOL = 1e-3


def targets_of(flight: Flight) -> TrimTargets:
    """The trim targets of a flight state."""
    return TrimTargets(flight.thrust_coefficient, flight.beta_1c_rad, flight.beta_1s_rad)


def solidity(model: BladeModel) -> float:
    """sigma = N c / (pi R) (-)."""
    r = model.rotor
    return r.n_blades * r.chord_m / (math.pi * r.radius_m)


def lift_slope(model: BladeModel, rotor_speed_rad_s: float) -> float:
    """dC_l/dalpha (1/rad) of the model's table at alpha = 0 and the Mach number of 3/4
    radius (a central difference over +-2 deg)."""
    airfoil = load_airfoil(model.airfoil)
    mach = 0.75 * rotor_speed_rad_s * model.rotor.radius_m / SPEED_OF_SOUND_M_S
    h = math.radians(2.0)
    up, down = airfoil.coefficients(h, mach)[0], airfoil.coefficients(-h, mach)[0]
    return float(up - down) / (2.0 * h)


def flap_inertia(model: BladeModel) -> float:
    """I_beta = int m r^2 dr + the absorber's and point masses' m r^2 (kg m^2), r from the hub."""
    root = model.hinges.root_offset_m
    total = 0.0
    for s in model.segments:
        a, b = root + s.x_start_m, root + s.x_end_m
        total += s.mass_kg_m * (b**3 - a**3) / 3.0
    if model.absorber is not None:
        total += model.absorber.mass_kg * (root + model.absorber.station_m) ** 2
    for p in model.point_masses:
        total += p.mass_kg * (root + p.station_m) ** 2
    return total


def flap_frequency_per_rev(model: BladeModel, rotor_speed_rad_s: float) -> float:
    """The first flap mode of the blade in vacuum at ``rotor_speed_rad_s`` (per rev)."""
    from solver.modes import compute_modes

    vacuum = model.with_changes(aerodynamics_enabled=False)
    modes = compute_modes(vacuum, rotor_speed_rad_s, n_modes=6, include_damping=False)
    flap = [m for m in modes if m.label.endswith("F")]
    if not flap or flap[0].per_rev is None:
        return 1.0
    return float(flap[0].per_rev)


def jacobian_for(model: BladeModel, flight: Flight, rotor_speed_rad_s: float) -> np.ndarray:
    """The approximate Jacobian of Eq. 17 (`solver.trim.approximate_jacobian`) for this rotor:
    the thrust row of Eq. 19 as it stands (no inflow feedback: within the one revolution a
    measurement spans, the inflow catches up with a collective change only over a quarter
    revolution, so the thrust answers it by more than Eq. 19 says; dividing the row by the
    steady momentum feedback made Eq. 16 overshoot and swing at low speed: the figures are
    in benchmarks/README.md, "Trim: the revolutions it takes")."""
    return approximate_jacobian(
        flight.advance_ratio,
        solidity(model),
        lift_slope(model, rotor_speed_rad_s),
        flap_frequency_per_rev(model, rotor_speed_rad_s),
        lock_number(model, flight, rotor_speed_rad_s),
    )


def lock_number(model: BladeModel, flight: Flight, rotor_speed_rad_s: float) -> float:
    """gamma = rho a c R^4 / I_beta (-), with the lift slope of `lift_slope`."""
    a = lift_slope(model, rotor_speed_rad_s)
    r = model.rotor
    return flight.air_density_kg_m3 * a * r.chord_m * r.radius_m**4 / flap_inertia(model)


def initial_controls(
    model: BladeModel, flight: Flight, inflow: float, rotor_speed_rad_s: float
) -> np.ndarray:
    """``(theta_0, 0, 0)`` (rad): Eq. 18 solved for the collective at the total inflow
    ``inflow`` (-), no twist, no cyclic."""
    mu = flight.advance_ratio
    k = solidity(model) * lift_slope(model, rotor_speed_rad_s) / 2.0
    theta_0 = 3.0 * (flight.thrust_coefficient / k + inflow / 2.0) / (1.0 + 1.5 * mu * mu)
    return np.array([theta_0, 0.0, 0.0])


@dataclass(frozen=True)
class TrimProgress:
    """One revolution of a trim, for a progress display (angles in deg)."""

    revolution: int
    controls_deg: tuple[float, float, float]
    thrust_coefficient: float
    beta_1c_deg: float
    beta_1s_deg: float
    thrust_error: float
    tilt_error_deg: float
    change: float
    """Periodicity measure of the revolution (`periodic_change`, -), inf for the first."""


@dataclass(frozen=True)
class TrimmedRotor:
    """The outcome of :func:`trim_rotor`.

    Attributes
    ----------
    converged : bool
        On target and periodic.
    trim : TrimResult
        Controls (rad), measured ``(C_T, beta_1c, beta_1s)``, revolutions, history, message.
    summary : RevolutionSummary or None
        The loads of the last revolution (`TRIM_CHANNELS`); None if none completed.
    change : float
        Its periodicity measure (`periodic_change`, -): at most ``periodic_rtol`` when trimmed.
    flight : Flight
    wall_time_s : float
    """

    converged: bool
    trim: TrimResult
    summary: RevolutionSummary | None
    change: float
    flight: Flight
    wall_time_s: float
    message: str = ""
    on_target: bool = False
    """The last revolution met the targets (C_T and tilts within the tolerances): when not
    ``converged``, the response was still settling (not yet periodic), the controls right."""
    cause: str = ""
    """Unconverged: what kept the response from being periodic (`unperiodic_cause`), also at
    the end of ``message``; empty when trimmed or when none was found."""
    max_stroke_m: float = math.nan
    """The largest ``|y_a|`` of the last revolution (m; NaN without absorber)."""
    peak_stroke_m: float = math.nan
    """The largest ``|y_a|`` of the whole trim (m; NaN without absorber)."""
    out_of_reach: bool = False
    """Ended because the target is out of reach of the controls' envelope."""

    def to_json(self) -> dict[str, Any]:
        """The ``rotor-sim trim --json`` object (N m, m, deg; NaN as None)."""
        t, s = self.trim, self.summary
        harmonics: dict[str, float | None] = {}
        phases: dict[str, float | None] = {}
        tip_mean = stroke_pp = offset_mean = on_stop = None
        if s is not None:
            lag = s.of("root_lag_moment_hub_nm")
            amplitude, phase = lag["amplitude"], lag["phase_rad"]
            assert isinstance(amplitude, list) and isinstance(phase, list)
            for n in range(4):
                harmonics[str(n + 1)] = _number(amplitude[n])
                phases[str(n + 1)] = _number(math.degrees(phase[n]))
            k = {c: s.channels.index(c) for c in s.channels}
            h = s.harmonics
            tip_mean = _number(float(h.mean[k["tip_lag_moment_nm"]]))
            if "stroke_m" in k:
                stroke_pp = _number(float(h.peak_to_peak[k["stroke_m"]]))
                offset_mean = _number(float(h.mean[k["chordwise_position_m"]]))
                on_stop = _number(s.on_stop_fraction)
        f = self.flight
        return {
            "converged": self.converged,
            "revolutions": t.revolutions,
            "controls_deg": {
                "theta0": math.degrees(t.controls_rad[0]),
                "theta1c": math.degrees(t.controls_rad[1]),
                "theta1s": math.degrees(t.controls_rad[2]),
            },
            "thrust_coefficient": _number(t.measured[0]),
            "beta1c_deg": _number(math.degrees(t.measured[1])),
            "beta1s_deg": _number(math.degrees(t.measured[2])),
            "root_lag_moment_harmonics": harmonics,
            "root_lag_moment_phases_deg": phases,
            "tip_lag_moment_mean": tip_mean,
            "absorber_stroke_peak_to_peak": stroke_pp,
            "absorber_offset_mean": offset_mean,
            "absorber_on_stop_fraction": on_stop,
            "wall_time_s": self.wall_time_s,
            "periodic_change": _number(self.change),
            "message": self.message,
            "cause": self.cause,
            "flight": {
                "advance_ratio": f.advance_ratio,
                "thrust_coefficient_target": f.thrust_coefficient,
                "beta1c_target_deg": math.degrees(f.beta_1c_rad),
                "beta1s_target_deg": math.degrees(f.beta_1s_rad),
                "shaft_angle_deg": math.degrees(f.shaft_angle_rad),
                "air_density_kg_m3": f.air_density_kg_m3,
            },
            "history": [
                {
                    "controls_deg": [math.degrees(v) for v in h.controls_rad],
                    "thrust_coefficient": _number(h.measured[0]),
                    "beta1c_deg": _number(math.degrees(h.measured[1])),
                    "beta1s_deg": _number(math.degrees(h.measured[2])),
                }
                for h in t.history
            ],
        }


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def trim_rotor(
    sim: RotorSimulation,
    flight: Flight | None = None,
    *,
    initial_controls_rad: Any = None,
    max_revolutions: int = DEFAULT_MAX_REVOLUTIONS,
    periodic_rtol: float = PERIODIC_RTOL,
    accelerate: bool = True,
    thrust_tolerance: float = THRUST_TOLERANCE,
    tilt_tolerance_rad: float = TILT_TOLERANCE_RAD,
    progress: Callable[[TrimProgress], None] | None = None,
) -> TrimmedRotor:
    """Trim ``sim`` (with air loads) to ``flight`` (default: the model's ``[flight]``) and
    return the controls, the history and the periodic loads (module docstring). With
    ``accelerate`` (default) the revolutions are extrapolated by Anderson mixing
    (`AndersonMixing`); without, the loop is Eq. 16 alone. On target: C_T within
    ``thrust_tolerance``, both tilts within ``tilt_tolerance_rad`` (the issue's 1e-5 and
    0.01 deg by default). The simulation is left at the end
    of the last revolution, the controls in force. A step that fails ends the trim
    unconverged with its message; it never raises for a target out of reach.

    With an absorber (its end stops on), the trim is first flown with the stops off: the
    start from rest throws the absorber about, and a lightly damped one that meets its stops
    there can keep rattling between them, a periodic motion of its own beside the one of the
    free absorber (docs/aeroelastic-rotor.md, "The absorber's cavity and its end stops").
    When that free trim converges with the
    stroke of its last revolution inside the cavity, its periodic state is the one with the
    stops too (they exert no force inside) and it is the result. Otherwise the trim is flown
    again with the stops on: from where the free one ended, at its controls, when the
    absorber is inside the cavity there (the stops then take over without a jolt: a free
    periodic stroke a little beyond the cavity becomes one that touches the stops); else (it
    ran beyond `RUNAWAY_STROKE_LIMITS` limits: the free trim stops there) from where the
    simulation started; a free trim that never left the cavity is the result whether it
    converged or not (the stops would change nothing), and so is one that found the target
    out of reach. Each attempt flies up to
    ``max_revolutions``. The result is that trim's, its revolutions and wall
    time both, and when it does not converge its message and cause say what the free trim
    found (its periodic stroke beyond the cavity, or its own end)."""
    started = time.perf_counter()
    options: dict[str, Any] = dict(
        initial_controls_rad=initial_controls_rad, max_revolutions=max_revolutions,
        periodic_rtol=periodic_rtol, accelerate=accelerate, thrust_tolerance=thrust_tolerance,
        tilt_tolerance_rad=tilt_tolerance_rad, progress=progress,
    )  # fmt: skip
    model = sim.model
    if model.absorber is None or not sim.end_stops_active:
        return _trim(sim, flight, **options)
    limit = model.absorber_stroke_limit_m
    start = sim.snapshot()
    sim.end_stops_active = False
    try:
        free = _trim(sim, flight, runaway_m=RUNAWAY_STROKE_LIMITS * limit, **options)
    finally:
        sim.end_stops_active = True
    if (
        free.out_of_reach  # a verdict on the controls, which the stops do not change
        or free.peak_stroke_m <= limit
        or (free.converged and free.max_stroke_m <= limit)
    ):
        return dataclasses.replace(free, wall_time_s=time.perf_counter() - started)
    if free.trim.history and abs(sim.outputs().stroke_m) < limit:
        # inside the cavity at the end: the stops take over from there without a jolt
        options["initial_controls_rad"] = free.trim.controls_rad
    else:
        sim.restore(start)
    result = _trim(sim, flight, **options)
    wall_time = time.perf_counter() - started
    flown = dataclasses.replace(  # the free attempt's revolutions counted too
        result.trim,
        revolutions=free.trim.revolutions + result.trim.revolutions,
        history=free.trim.history + result.trim.history,
    )
    result = dataclasses.replace(result, trim=flown)
    if result.converged:
        message = f"{result.message} (after {free.trim.revolutions} with the stops off)"
        return dataclasses.replace(
            result,
            trim=dataclasses.replace(flown, message=message),
            message=message,
            wall_time_s=wall_time,
        )
    n_free = free.trim.revolutions
    first = f"without the stops ({n_free} revolution{'s' if n_free != 1 else ''} first)"
    if free.converged:
        free_note = (
            f"{first} its periodic stroke reaches {free.max_stroke_m:.3g} m, beyond its "
            f"{limit:g} m cavity"
        )
    else:
        free_note = f"{first}: {free.message}"
    cause = f"{result.cause} ({free_note})" if result.cause else free_note
    message = f"{result.message} ({free_note})"
    return dataclasses.replace(
        result,
        trim=dataclasses.replace(result.trim, message=message),
        message=message,
        cause=cause,
        wall_time_s=wall_time,
    )


RUNAWAY_STROKE_LIMITS = 3.0
"""The free first attempt of a trim with an absorber (`trim_rotor`) ends when the stroke
exceeds this many stroke limits (-): a static runaway, whose free trim would end in a failed
step metres away."""


class _Runaway(Exception):
    """The absorber's stroke beyond ``runaway_m`` in a trim's free attempt."""


def _trim(
    sim: RotorSimulation,
    flight: Flight | None = None,
    *,
    initial_controls_rad: Any = None,
    max_revolutions: int = DEFAULT_MAX_REVOLUTIONS,
    periodic_rtol: float = PERIODIC_RTOL,
    accelerate: bool = True,
    thrust_tolerance: float = THRUST_TOLERANCE,
    tilt_tolerance_rad: float = TILT_TOLERANCE_RAD,
    progress: Callable[[TrimProgress], None] | None = None,
    runaway_m: float = math.inf,
) -> TrimmedRotor:
    """One trim of `trim_rotor` as the stops are set in ``sim``; ``runaway_m`` (m): a stroke
    beyond it ends the trim unconverged (no cause sought: the free attempt)."""
    from solver.simulation import INPUT_LIMITS, NO_CHANGE, Inputs, StepFailedError

    started = time.perf_counter()
    model = sim.model
    flight = model.flight if flight is None else flight
    if not isinstance(flight, Flight):
        raise TypeError(f"flight must be a Flight, got {type(flight).__name__}")
    check_integer(max_revolutions, "max_revolutions", minimum=1)
    check_positive(thrust_tolerance, "thrust_tolerance")
    check_positive(tilt_tolerance_rad, "tilt_tolerance_rad")
    coupling = sim.inflow
    if coupling is None:
        raise ValueError(
            f"{model.name}: trim needs the air loads on ([aerodynamics] enabled = true)"
        )
    y_target = targets_of(flight).vector()
    steps = round(sim.steps_per_revolution)
    omega = sim.inputs.rotor_speed_rad_s
    lambda_free = -flight.advance_ratio * math.tan(flight.shaft_angle_rad)
    if not np.any(coupling.inflow_states):
        x = steady_inflow((flight.thrust_coefficient, 0.0, 0.0), flight.advance_ratio, lambda_free)
        coupling.set_inflow_states(x)
    envelope = model.trim.bounds()
    limits = (
        np.maximum([INPUT_LIMITS[name][0] for name in _CONTROLS], envelope[0]),
        np.minimum([INPUT_LIMITS[name][1] for name in _CONTROLS], envelope[1]),
    )
    if initial_controls_rad is None:
        total = float(coupling.inflow_states[0]) + lambda_free
        x = initial_controls(model, flight, total, omega)
    else:
        x = np.asarray(initial_controls_rad, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"initial controls must be finite, got {x}")
    x = np.clip(x, *limits)
    J_inv = np.linalg.inv(jacobian_for(model, flight, omega))
    channels = TRIM_CHANNELS if model.absorber is not None else TRIM_CHANNELS[:3]
    recorder = RevolutionRecorder(steps, channels=channels)
    periodic = [c for c in PERIODIC_CHANNELS if c in channels]
    periodic_index = [channels.index(c) for c in periodic]
    floors = np.array([PERIODIC_FLOOR[c] for c in periodic]) / periodic_rtol
    summary: RevolutionSummary | None = None
    previous: RevolutionSummary | None = None
    change = math.inf
    extrapolated = False  # the revolution flown started from a state the mixing proposed
    history: list[TrimStep] = []
    mixing = AndersonMixing() if accelerate else None
    state = _RevolutionState(sim)
    message = ""
    y = np.full(3, math.nan)

    track = _Track("stroke_m" if model.absorber is not None else "tip_lag_moment_nm")
    on_stop_fractions: list[float] = []  # of every completed revolution (NaN: no absorber)

    peak = [0.0 if model.absorber is not None else math.nan]  # the largest |y_a| (m)

    def record(out) -> None:
        nonlocal summary, previous, change
        peak[0] = max(peak[0], abs(out.stroke_m))
        if abs(out.stroke_m) > runaway_m:
            raise _Runaway
        track.push(out)
        done = recorder.push(out)
        if done is not None:
            previous, summary = summary, done
            change = periodic_change(previous, summary, periodic_index, floors)
            on_stop_fractions.append(done.on_stop_fraction)

    converged = on_target = ran_away = beyond_reach = False
    pushing = 0  # revolutions in a row that Eq. 16 pushed a control past its limit
    same_controls = False  # the revolution flown had the controls of the one before
    for revolution in range(1, max_revolutions + 1):
        controls = Inputs(
            collective_rad=float(x[0]),
            lateral_cyclic_rad=float(x[1]),
            longitudinal_cyclic_rad=float(x[2]),
            advance_ratio=flight.advance_ratio,
            shaft_angle_rad=flight.shaft_angle_rad,
            air_density_kg_m3=flight.air_density_kg_m3,
        )
        start = state.vector() if mixing is not None else None
        coupling.restart_revolution()
        recorder.restart()
        track.start(clean=same_controls and not extrapolated)
        try:
            sim.run(steps, _first_step_only(controls, NO_CHANGE), record)
        except StepFailedError as error:
            message = f"a step failed: {error}"
            break
        except _Runaway:
            message = f"the absorber ran beyond {runaway_m:g} m"
            ran_away = True
            break
        track.finish()
        c_t, _, b1c, b1s = coupling.last_revolution()
        y = np.array([c_t, b1c, b1s])
        step = measured_step(x, y, y_target)
        history.append(step)
        if progress is not None:
            progress(_progress(len(history), step, change))
        if not np.all(np.isfinite(y)):
            message = "the measured response is not finite"
            break
        on_target = is_on_target(step, thrust_tolerance, tilt_tolerance_rad)
        settled = on_target and change <= periodic_rtol and same_controls
        if settled and not extrapolated:
            converged, message = True, f"trimmed in {revolution} revolutions"
            break
        x_next = x if on_target else control_update(x, y_target - y, J_inv, limits)
        pushed = limits_pushed(x, y_target - y, J_inv, limits)
        pushing = pushing + 1 if pushed.any() and not on_target else 0
        if pushing >= OUT_OF_REACH_REVOLUTIONS:
            message = out_of_reach(x, y, y_target, pushed)
            beyond_reach = True
            break
        extrapolated = False
        if settled:
            pass  # fly on from where the flight ended: the revolution that verifies it
        elif mixing is not None and start is not None and revolution < max_revolutions:
            if float(np.max(np.abs(x_next - x))) > MIXING_CONTROL_CHANGE_RAD:
                mixing.reset()  # another periodic state is sought
            else:
                proposal = mixing.propose(state.scaled(start), state.scaled(state.vector()))
                if proposal is not None:
                    state.set(state.unscaled(proposal))
                    extrapolated = True
        same_controls = bool(np.array_equal(x_next, x))
        x = x_next
    # on target when the revolutions ran out (not stopped by a failure, a runaway or the
    # envelope)
    on_target = converged or (
        on_target and bool(history) and not message and not (ran_away or beyond_reach)
    )
    cause = ""
    if not converged and history and not (ran_away or beyond_reach):
        if not message:  # ran out of revolutions: fly on at the last controls to see why
            last = history[-1].controls_rad
            fixed = Inputs(
                collective_rad=last[0], lateral_cyclic_rad=last[1], longitudinal_cyclic_rad=last[2]
            )
            for _ in range(max(0, DIAGNOSTIC_REVOLUTIONS - track.clean_revolutions)):
                coupling.restart_revolution()
                recorder.restart()
                track.start(clean=True)
                try:
                    sim.run(steps, _first_step_only(fixed, NO_CHANGE), record)
                except StepFailedError:
                    break
                track.finish()
        cause = unperiodic_cause(
            track, on_stop_fractions, model.absorber_stroke_limit_m, omega, change, periodic_rtol,
            stops_active=sim.end_stops_active,
        )  # fmt: skip
    if converged:
        result = trim_result(True, np.asarray(history[-1].controls_rad), y, history, message)
    elif not history:
        result = trim_result(False, x, y, history, message)
    elif message:  # a step failed: and what the revolutions before it showed
        message = f"{message}; before it, {cause}" if cause else message
        result = trim_result(False, np.asarray(history[-1].controls_rad), y, history, message)
    else:
        result = unconverged(
            np.asarray(history[-1].controls_rad),
            y,
            history,
            limits,
            thrust_tolerance,
            tilt_tolerance_rad,
            cause,
        )
        message = result.message
    if (
        converged
        and summary is not None
        and summary.on_stop_fraction > 0.0
        and sim.end_stops_active
    ):
        message += (
            f", the absorber on its end stops {100.0 * summary.on_stop_fraction:.0f} % of the "
            "last one"
        )
        result = dataclasses.replace(result, message=message)
    return TrimmedRotor(
        converged=converged,
        trim=result,
        summary=summary,
        change=change,
        flight=flight,
        wall_time_s=time.perf_counter() - started,
        message=message,
        on_target=on_target,
        cause=cause,
        max_stroke_m=float(np.max(np.abs(track.revolutions[-1][1])))
        if track.revolutions and model.absorber is not None
        else math.nan,
        peak_stroke_m=peak[0],
        out_of_reach=beyond_reach,
    )


DIAGNOSTIC_REVOLUTIONS = 4
"""Revolutions at fixed controls, each starting where the one before ended, that an
unconverged trim needs to say why (`unperiodic_cause`): it flies those missing at the last
controls after its last revolution."""
GROWTH_FACTOR = 1.01
"""A departure from periodicity that grows by more than this factor per revolution is a
growing response (-)."""


class _Track:
    """The samples of one output over the revolutions of a trim, and which of them were
    flown at the controls of the revolution before from where it ended (``clean``: their
    differences are the free motion of the response, no control change or extrapolation)."""

    KEPT = DIAGNOSTIC_REVOLUTIONS

    def __init__(self, channel: str) -> None:
        self.channel = channel
        self._time: list[float] = []
        self._value: list[float] = []
        self._clean = False
        self.revolutions: list[tuple[np.ndarray, np.ndarray, bool]] = []
        """The last completed revolutions: (times (s), values, clean)."""

    def start(self, clean: bool) -> None:
        self._time.clear()
        self._value.clear()
        self._clean = clean

    def push(self, out) -> None:
        self._time.append(float(out.time_s))
        self._value.append(float(getattr(out, self.channel)))

    def finish(self) -> None:
        self.revolutions.append((np.array(self._time), np.array(self._value), self._clean))
        del self.revolutions[: -self.KEPT]

    @property
    def clean_revolutions(self) -> int:
        """How many of the last revolutions, counted back from the last, were clean (the
        first of a run needs no clean start: it is the reference of the next)."""
        n = 0
        for _, _, clean in reversed(self.revolutions):
            n += 1
            if not clean:
                break
        return n

    def trend(self) -> tuple[float, float]:
        """`response_trend` of the last clean revolutions; NaN, NaN with fewer than 2."""
        n = self.clean_revolutions
        if n < 2:
            return math.nan, math.nan
        kept = self.revolutions[-n:]
        return response_trend([t for t, _, _ in kept], [v for _, v, _ in kept])


def response_trend(times: list[np.ndarray], values: list[np.ndarray]) -> tuple[float, float]:
    """``(factor, frequency_hz)`` of the departure from periodicity of an output sampled
    evenly over consecutive revolutions (``times`` (s) and ``values``, one array per
    revolution of the same length, each starting where the one before ended, at the same
    controls): the differences ``d_k = x_{k+1} - x_k`` of consecutive revolutions are the
    response's free part (the periodic part cancels), fitted by one mode ``e^(s t)``
    (Prony: least squares of ``d[j + 1] = a d[j] + b d[j - 1]`` over the differences,
    sampled about 36 times a revolution, ``z^2 = a z + b`` the mode's ``e^(s dt)``, the
    root of the larger modulus): ``factor = |z|^(samples per revolution)`` (-) and
    ``frequency_hz = arg z / (2 pi dt)``, 0 for a real root (a response that grows or decays
    without oscillating); exact for one mode. NaN, NaN with fewer than two revolutions or
    no departure."""
    diffs = [b - a for a, b in itertools.pairwise(values)]
    if not diffs:
        return math.nan, math.nan
    per_revolution = diffs[0].size
    stride = max(1, per_revolution // 36)
    d = np.concatenate(diffs)[::stride]
    t = np.concatenate(times[1:])[::stride]
    if d.size < 4 or not np.any(d):
        return math.nan, math.nan
    A = np.column_stack([d[1:-1], d[:-2]])
    (a, b), *_ = np.linalg.lstsq(A, d[2:], rcond=None)
    roots = np.roots([1.0, -a, -b])
    z = complex(roots[int(np.argmax(np.abs(roots)))])
    dt = float(t[1] - t[0])
    factor = abs(z) ** (per_revolution / stride)
    frequency = abs(math.atan2(z.imag, z.real)) / (2.0 * math.pi * dt) if z.imag else 0.0
    return float(factor), frequency


def unperiodic_cause(
    track: _Track,
    on_stop_fractions: list[float],
    stroke_limit_m: float,
    rotor_speed_rad_s: float,
    change: float,
    periodic_rtol: float,
    stops_active: bool = True,
) -> str:
    """Why a trim's response is not periodic, from its last revolutions: the absorber on its
    stops in each of the last `DIAGNOSTIC_REVOLUTIONS`; else the response growing by more
    than `GROWTH_FACTOR` per revolution (`response_trend` of the track's channel), with its
    frequency; else the factor it settles by and the revolutions that would take (from
    ``change`` down to ``periodic_rtol``); "" when the last revolutions say nothing. With the
    stops off (``stops_active`` false: a trim's free attempt) the first is the absorber
    beyond the cavity's limit."""
    last = on_stop_fractions[-DIAGNOSTIC_REVOLUTIONS:]
    if last and all(f > 0.0 for f in last) and not stops_active:
        return (
            f"the absorber goes beyond its cavity's limit ({stroke_limit_m:g} m either side) "
            f"every revolution: {100.0 * last[-1]:.0f} % of the last one"
        )
    if last and all(f > 0.0 for f in last):
        return (
            f"the absorber hits its end stops ({stroke_limit_m:g} m either side of its initial "
            f"position) every revolution: on them {100.0 * last[-1]:.0f} % of the last one"
        )
    factor, frequency = track.trend()
    if not math.isfinite(factor):
        return ""
    per_rev = frequency / (rotor_speed_rad_s / (2.0 * math.pi))
    at = (
        f"at {frequency:.2f} Hz ({per_rev:.2f}/rev)"
        if frequency > 0.0
        else "without oscillating (a static divergence)"
    )
    if factor > GROWTH_FACTOR:
        return f"the response ({track.channel}) grows by a factor {factor:.3g} per revolution {at}"
    if factor < 1.0 and math.isfinite(change) and change > periodic_rtol:
        more = math.ceil(math.log(periodic_rtol / change) / math.log(factor))
        return (
            f"the response ({track.channel}) settles by a factor {factor:.3g} per revolution "
            f"{at}: about {more} more revolutions"
        )
    if factor < 1.0:  # periodic by the end of the revolutions flown on to see why
        return (
            f"the response ({track.channel}) settles by a factor {factor:.3g} per revolution "
            f"{at}, periodic after the revolutions flown on at the last controls: allow more "
            "revolutions"
        )
    return (
        f"the response ({track.channel}) neither grows nor settles ({factor:.3g} per "
        f"revolution {at})"
    )


def _first_step_only(first, rest):
    """``inputs(k)`` for `RotorSimulation.run`: ``first`` at step 0, then ``rest``."""
    return lambda k: first if k == 0 else rest


def _progress(revolution: int, step: TrimStep, change: float) -> TrimProgress:
    return TrimProgress(
        revolution=revolution,
        controls_deg=tuple(math.degrees(v) for v in step.controls_rad),  # type: ignore[arg-type]
        thrust_coefficient=step.measured[0],
        beta_1c_deg=math.degrees(step.measured[1]),
        beta_1s_deg=math.degrees(step.measured[2]),
        thrust_error=step.thrust_error,
        tilt_error_deg=math.degrees(step.tilt_error_rad),
        change=change,
    )


RATE_WEIGHT = 1e2
"""The mixing's weights of the rates (q_dot, q_ddot, a) over their largest: the torsion and
axial motion barely resolved at the azimuth step and its harmonics a revolution does not
repeat are large in the rates and small in q, and would otherwise decide the least squares
(benchmarks/README.md, "Periodic per quantity")."""
ANDERSON_MEMORY = 6
"""Revolutions remembered by `AndersonMixing`."""
MIXING_CONTROL_CHANGE_RAD = math.radians(0.25)
"""A trim update larger than this (any control) restarts the mixing's memory."""


class AndersonMixing:
    """Anderson acceleration of a fixed-point iteration ``u <- g(u)`` (Anderson 1965, J. ACM
    12; Walker & Ni 2011, SIAM J. Numer. Anal. 49, "Anderson acceleration for fixed-point
    iterations"), here one revolution of the trimmed rotor: u is the scaled state at a
    revolution's start and the controls flown, g the state at its end and the controls Eq. 16
    chooses. With the residuals ``f = g - u`` of the last m + 1 revolutions,

        gamma = argmin |f_k - dF gamma|_2,      u_{k+1} = g_k - dG gamma,

    (dF, dG the differences of successive f and g). The revolution map of a rotor is close to
    linear, its slow part a few lightly damped modes (the lag and absorber modes) and the
    controls: the mixing removes them as GMRES would, from the revolutions flown anyway. A
    residual that grows tenfold restarts the memory.
    """

    def __init__(self, memory: int = ANDERSON_MEMORY) -> None:
        self.memory = check_integer(memory, "memory", minimum=1)
        self._f: list[np.ndarray] = []
        self._g: list[np.ndarray] = []

    def reset(self) -> None:
        """Forget the revolutions remembered."""
        self._f.clear()
        self._g.clear()

    def propose(self, u: np.ndarray, g: np.ndarray) -> np.ndarray | None:
        """The next iterate after ``u -> g``; None: take g itself."""
        f = g - u
        if self._f and float(np.linalg.norm(f)) > 10.0 * float(np.linalg.norm(self._f[-1])):
            self._f.clear()
            self._g.clear()
        self._f.append(f)
        self._g.append(g)
        if len(self._f) > self.memory + 1:
            del self._f[0], self._g[0]
        if len(self._f) < 2:
            return None
        dF = np.column_stack([b - a for a, b in zip(self._f[:-1], self._f[1:], strict=True)])
        dG = np.column_stack([b - a for a, b in zip(self._g[:-1], self._g[1:], strict=True)])
        gamma, *_ = np.linalg.lstsq(dF, f, rcond=1e-10)
        return g - dG @ gamma


class _RevolutionState:
    """The state a revolution starts from as one vector, scaled for `AndersonMixing`: the
    integrator's ``(q, q_dot, q_ddot, a)`` and, of the inflow coupling, the Pitt-Peters states,
    the last step's forcing, the tip-path plane and the blade's thrust and first moment of the
    last revolution per azimuth bin (the other blades' forcing: without them the map from one
    start to the next would not be a function of the vector, and the extrapolation would stall
    at the error it leaves). Each entry is scaled by the largest of its kind at the first
    revolution's end (`solver.periodic`'s weights for the integrator; the inflow states, the
    forcing, the thrusts and the moments each together; the plane by 1 deg)."""

    ANGLE_SCALE_RAD = math.radians(1.0)

    def __init__(self, sim: RotorSimulation) -> None:
        from solver.aero import coupling as c

        self.sim = sim
        snap = sim.snapshot()
        assert snap.inflow is not None
        bins = (snap.inflow.size - c.HEADER) // 2
        self._groups = [
            np.arange(c.X, c.X + 3),
            np.arange(c.F_PREVIOUS, c.F_PREVIOUS + 3),
            np.arange(c.HEADER, c.HEADER + bins),
            np.arange(c.HEADER + bins, c.HEADER + 2 * bins),
        ]
        self._plane = np.arange(c.TPP, c.TPP + 2)
        self._dynamic = np.concatenate([*self._groups, self._plane])
        self._n_integrator = 4 * sim.system.n_dof
        self._weights: np.ndarray | None = None

    def vector(self) -> np.ndarray:
        snap = self.sim.snapshot()
        assert snap.inflow is not None
        return np.concatenate([snap.state_vector(), snap.inflow[self._dynamic]])

    def _weights_of(self, z: np.ndarray) -> np.ndarray:
        from solver.periodic import _weights

        n, m = self.sim.system.n_dof, self._n_integrator
        w_int = _weights(np.abs(z[:m]).reshape(4, n)[:3], self.sim.system.dofs.kinds)
        w_int[n:] *= RATE_WEIGHT
        parts, start = [w_int], m
        for group in self._groups:
            block = z[start : start + group.size]
            parts.append(np.full(group.size, max(float(np.max(np.abs(block))), 1e-12)))
            start += group.size
        parts.append(np.full(self._plane.size, self.ANGLE_SCALE_RAD))
        return np.concatenate(parts)

    def scaled(self, z: np.ndarray) -> np.ndarray:
        if self._weights is None:
            self._weights = self._weights_of(z)
        return z / self._weights

    def unscaled(self, u: np.ndarray) -> np.ndarray:
        assert self._weights is not None
        return u * self._weights

    def set(self, z: np.ndarray) -> None:
        snap = self.sim.snapshot()
        assert snap.inflow is not None
        inflow = snap.inflow.copy()
        inflow[self._dynamic] = z[self._n_integrator :]
        new = snap.with_state_vector(z[: self._n_integrator])
        self.sim.restore(dataclasses.replace(new, inflow=inflow))


def periodic_change(
    previous: RevolutionSummary | None,
    current: RevolutionSummary,
    index: list[int],
    floors: np.ndarray,
) -> float:
    """The periodicity measure of a trim: over the ``index`` channels, each harmonic
    ``c_n`` (n = 0..H, complex) and the peak-to-peak, the largest change from the revolution
    before relative to the quantity itself, ``|c_n - c_n'| / max(|c_n|, floor)`` (``floors``
    per channel, in the channel's units); inf for the first revolution. Per quantity: a small
    2/rev is judged against itself, not against the 1/rev."""
    if previous is None:
        return math.inf
    a, b = previous.harmonics, current.harmonics
    dc = np.abs(b.coefficients[:, index] - a.coefficients[:, index])
    dp = np.abs(b.peak_to_peak[index] - a.peak_to_peak[index])
    with np.errstate(invalid="ignore"):
        ratio = np.vstack(
            [
                dc / np.maximum(np.abs(b.coefficients[:, index]), floors),
                dp / np.maximum(np.abs(b.peak_to_peak[index]), floors),
            ]
        )
    finite = ratio[np.isfinite(ratio)]
    return float(np.max(finite)) if finite.size else math.inf
