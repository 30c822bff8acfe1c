"""The node's simulation side without ROS: inputs as they arrive, trims, steps, revolutions.

The ROS node (`rotor_sim_node.ros_node`) and ``rotor-sim replay --resimulate``
(`rotor_sim_node.resimulate`) drive the same `FlightSession`, so the inputs of a recording,
handed over in their recorded order at their recorded simulation times, reproduce its outputs
bit for bit. Everything that decides what the solver sees lives here: which command is
accepted or refused (and why), when a requested trim runs, what a failed step drops, and
when the session returns to its last good flight (`FlightSession.recover`: a trim that does
not converge, a state no step can advance, loads beyond the envelope). The node adds the
clocks, the messages and the logs.

Timing contract: a command taken at simulation time t (after the step that ended at t) is in
force from the step that starts at t. A trim requested by a FlightState (``trim_enabled``, in
trim mode) or by switching to trim mode runs before the next step, after one step with the
commands pending at that moment (the flight condition of the message first).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rotor_sim_node import conversions as cv
from solver.flight import TrimmedRotor, solidity
from solver.params import BladeModel, Flight
from solver.revolution import RevolutionRecorder, RevolutionSummary
from solver.simulation import (
    NO_CHANGE,
    InputError,
    Inputs,
    Outputs,
    RotorSimulation,
    Snapshot,
    StepFailedError,
)

CONTROL_MODES = ("trim", "external")
INPUT_TOPICS = ("pitch_controls", "flight_state", "absorber_command")
TOPIC_FIELDS = {
    "pitch_controls": ("collective_rad", "lateral_cyclic_rad", "longitudinal_cyclic_rad"),
    "flight_state": ("rotor_speed_rad_s", "advance_ratio", "shaft_angle_rad", "air_density_kg_m3"),
    "absorber_command": (
        "absorber_natural_frequency_hz",
        "absorber_stiffness_n_m",
        "absorber_damping_ratio",
    ),
}
"""The `solver.simulation.Inputs` fields each input topic's message sets."""
REVOLUTION_CHANNELS = (
    *cv.HARMONIC_CHANNELS,
    "root_lag_moment_hub_nm",
    "tip_lag_moment_nm",
    "stroke_m",
)
"""The outputs analysed per revolution: LoadHarmonics' channels, then the paper's loads (the
hub-frame root lag moment, the tip lag moment) and the absorber stroke (only with one)."""
RETRY_SUBSTEPS = (2, 4, 8)
"""A failed step is tried again cut into these many Newmark steps (`RotorSimulation.step`)."""
ENVELOPE_MOMENT = 0.5
"""The loads envelope: a root moment (hub frame) beyond this times ``m Omega^2 R^2`` (the
blade's centrifugal force times its radius, some fifty times a trimmed flight's root moments)
is no flight the blade survives."""
ENVELOPE_STROKE_CHORDS = 1.0
"""... nor an absorber more than this many chords from its initial position."""
STEADY_CHANGE = 0.05
"""A flight becomes one to return to (`FlightSession.recover`) after `STEADY_REVOLUTIONS`
revolutions in a row whose harmonics changed by at most this (`RevolutionSummary.change`)
from the one before: settled or settling, not running away."""
STEADY_REVOLUTIONS = 2
GOOD_FLIGHTS = 8
"""How many good flights are kept: a return to one that runs away again (a command in force
there that had not yet shown its divergence) steps back to the one before."""


@dataclass
class Counters:
    """What happened to the inputs and steps so far (reported in /diagnostics)."""

    steps: int = 0
    overruns: int = 0
    """Paced runs behind the wall clock (counted by the node)."""
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(INPUT_TOPICS, 0))
    ignored_pitch: int = 0
    failed_steps: int = 0
    """Steps that failed at every `RETRY_SUBSTEPS` too (the state stayed as it was)."""
    retried_steps: int = 0
    """Steps that failed, then succeeded cut into substeps."""
    recoveries: int = 0
    """Returns to the last good flight (`FlightSession.recover`)."""
    last_rejection: str = ""
    last_failure: str = ""
    last_retry: str = ""
    last_recovery: str = ""
    stalled: bool = False
    trim_message: str = ""
    trim_converged: bool | None = None


@dataclass
class StepResult:
    """One step's outcome: ``out`` (None if the step was refused or failed: the state is as
    before), the revolution it completed (if any), and ``problem`` for the log ('' if none)."""

    out: Outputs | None
    summary: RevolutionSummary | None = None
    problem: str = ""
    recovered: bool = False
    """The step left the envelope or could not be taken: the session returned to the last
    good flight (``problem`` says why and where to)."""


def whole_steps(azimuth_step_deg: float) -> bool:
    """True if 360 deg is a whole number of ``azimuth_step_deg`` steps (to 1e-9)."""
    steps = 360.0 / azimuth_step_deg
    return abs(steps - round(steps)) <= 1e-9 * steps


class FlightSession:
    """A `RotorSimulation` with the node's input rules (module docstring).

    Parameters
    ----------
    model : BladeModel
        The rotor (a preset with its changes; ``aerodynamics_enabled`` decides the air loads).
    azimuth_step_deg : float
        Azimuth step (deg); with air loads 360 / step must be whole.
    control_mode : str
        ``trim`` (the controls come from trims) or ``external`` (from PitchControl).

    Raises ValueError for a control mode or combination that does not fit (trim without air
    loads, a step that does not divide the revolution with air loads).
    """

    def __init__(self, model: BladeModel, azimuth_step_deg: float, control_mode: str) -> None:
        if control_mode not in CONTROL_MODES:
            raise ValueError(f"control_mode: must be 'trim' or 'external', got {control_mode!r}")
        if control_mode == "trim" and not model.aerodynamics_enabled:
            raise ValueError(
                "control_mode: trim needs the air loads on (air_loads is false); use external"
            )
        if model.aerodynamics_enabled and not whole_steps(azimuth_step_deg):
            raise ValueError(
                f"azimuth_step_deg: with air loads 360 deg must be a whole number of steps, "
                f"got {azimuth_step_deg!r}"
            )
        self.model = model
        self.azimuth_step_deg = float(azimuth_step_deg)
        self.sim = RotorSimulation(model, self.azimuth_step_deg)
        self.mode = control_mode
        self.flight: Flight = model.flight
        """The trim targets: the preset's [flight], then the last FlightState with
        ``trim_enabled``."""
        self.solidity = solidity(model)
        self.has_absorber = model.absorber is not None
        self.recorder = RevolutionRecorder.for_azimuth_step(
            self.azimuth_step_deg,
            channels=tuple(c for c in REVOLUTION_CHANNELS if self.has_absorber or c != "stroke_m"),
        )
        self.counters = Counters()
        self.pending: dict[str, float] = {}
        """Input fields taken since the last step (`solver.simulation.Inputs` names)."""
        self.pending_trim: Flight | None = None
        self._out: Outputs | None = None
        self.last_revolution: RevolutionSummary | None = None
        """The last completed revolution (`REVOLUTION_CHANNELS`)."""
        self.last_trim: TrimmedRotor | None = None
        self.last_on_stop_fraction = math.nan
        """The fraction of the last completed revolution's steps with the absorber beyond
        its end stops (-; NaN before one, 0 without absorber)."""
        self._stop_steps = 0
        rotor = model.rotor
        self.moment_limit_nm = ENVELOPE_MOMENT * model.blade_mass_kg * rotor.radius_m**2
        """Times Omega^2 (the larger of the model's and the one in force): `ENVELOPE_MOMENT`."""
        self.stroke_limit_m = ENVELOPE_STROKE_CHORDS * rotor.chord_m
        self._goods: deque[tuple[Snapshot, Flight]] = deque(maxlen=GOOD_FLIGHTS)
        self._goods.append((self.sim.snapshot(), self.flight))
        self._returned_to: Snapshot | None = None
        """The flight of the last return, until a new good one is kept."""
        self._steady = 0

    @property
    def last_outputs(self) -> Outputs | None:
        """The outputs of the last step taken (None before the first)."""
        return self._out

    # --- inputs ----------------------------------------------------------------------------
    def refuse(self, topic: str, error: InputError) -> str:
        """Count a refused ``topic`` message; returns the log line."""
        self.counters.rejected[topic] += 1
        self.counters.last_rejection = f"{topic}: {error}"
        return f"refused a {topic} message ({error}); stepping on with the last good inputs"

    def take_pitch(self, msg: Any) -> str:
        """A PitchControl; '' if taken, else why not (refused, or ignored in trim mode)."""
        try:
            given = cv.pitch_inputs(msg).given()
        except InputError as error:
            return self.refuse("pitch_controls", error)
        if self.mode != "external":
            self.counters.ignored_pitch += 1
            return "pitch_controls ignored: control_mode is trim (set control_mode external)"
        self.pending.update(given)
        return ""

    def take_flight(self, msg: Any) -> str:
        """A FlightState; '' if taken (with ``trim_enabled`` its targets become the trim's and,
        in trim mode, a trim is requested), else why it was refused."""
        try:
            given = cv.flight_inputs(msg).given()
            flight = cv.flight_targets(msg) if msg.trim_enabled else None
        except InputError as error:
            return self.refuse("flight_state", error)
        self.pending.update(given)
        if flight is not None:
            self.flight = flight
            if self.mode == "trim":
                self.pending_trim = flight
        return ""

    def take_absorber(self, msg: Any) -> str:
        """An AbsorberCommand; '' if taken, else why it was refused."""
        try:
            if not self.has_absorber:
                raise InputError(
                    "tuning_mode", int(msg.tuning_mode), f"{self.model.name} has no absorber"
                )
            given = cv.absorber_inputs(msg).given()
        except InputError as error:
            return self.refuse("absorber_command", error)
        for name in ("absorber_natural_frequency_hz", "absorber_stiffness_n_m"):
            self.pending.pop(name, None)
        self.pending.update(given)
        return ""

    def take(self, topic: str, msg: Any) -> str:
        """A command by its topic's relative name (one of `INPUT_TOPICS`)."""
        if topic == "pitch_controls":
            return self.take_pitch(msg)
        if topic == "flight_state":
            return self.take_flight(msg)
        if topic == "absorber_command":
            return self.take_absorber(msg)
        raise ValueError(f"not an input topic: {topic!r} (one of {', '.join(INPUT_TOPICS)})")

    def set_control_mode(self, mode: str) -> None:
        """Switch trim/external; switching to trim requests a trim to `flight`."""
        if mode not in CONTROL_MODES:
            raise ValueError(f"control_mode: must be 'trim' or 'external', got {mode!r}")
        if mode == "trim" and not self.model.aerodynamics_enabled:
            raise ValueError("control_mode: trim needs the air loads on")
        if mode != self.mode:
            self.mode = mode
            if mode == "trim":
                self.pending_trim = self.flight

    # --- trims and steps -------------------------------------------------------------------
    def trim(self, flight: Flight, progress: Callable[[Any], None] | None = None) -> TrimmedRotor:
        """Trim to ``flight`` (`RotorSimulation.trim`), then restart the revolution recorder.
        Trimmed, the flight is the one to return to; on target but not yet periodic (a
        transient still settling when the revolutions ran out), it flies on at the trimmed
        controls and becomes a good flight once steady (`STEADY_REVOLUTIONS`); not trimmed
        otherwise (a target out of reach, a failed step), the session returns to the last
        good flight and holds its controls (`recover`)."""
        result = self.sim.trim(flight, progress=progress)
        self.counters.trim_converged = result.converged
        self.counters.trim_message = result.message
        self.recorder.restart()
        self._stop_steps = 0
        self.last_trim = result
        self._steady = 0
        if result.converged:
            self._keep_good()
        elif not result.on_target:
            self.recover(f"not trimmed to {_flight_text(flight)}: {result.message}")
        return result

    @property
    def controls_rad(self) -> tuple[float, float, float]:
        """The controls in force ``(theta_0, theta_1c, theta_1s)`` (rad)."""
        inputs = self.sim.inputs
        return (inputs.collective_rad, inputs.lateral_cyclic_rad, inputs.longitudinal_cyclic_rad)

    def trim_outcome(self, result: TrimmedRotor) -> tuple[tuple[float, float, float], str]:
        """The controls in force after ``result`` (rad: the trim's, or those of the flight the
        session returned to) and its status for TrimState."""
        if result.converged:
            return self.controls_rad, result.message
        if result.on_target:
            return self.controls_rad, f"on target, not yet periodic: {result.message}; flying on"
        return self.controls_rad, f"not trimmed: {result.message}; {self.counters.last_recovery}"

    def envelope_problem(self, out: Outputs) -> str:
        """Why ``out`` is no flight the blade survives ('' if it is): a load not finite, a
        root moment beyond the envelope (`ENVELOPE_MOMENT`), the absorber out of its chord."""
        omega = max(out.inputs.rotor_speed_rad_s, self.model.rotor.rotor_speed_rad_s)
        limit = self.moment_limit_nm * omega**2 if omega > 0.0 else math.inf
        for name in ENVELOPE_MOMENTS:
            value = getattr(out, name)
            if not math.isfinite(value) or abs(value) > limit:
                return f"{name} {value:.4g} N m, beyond the envelope of {limit:.3g} N m"
        if self.has_absorber:
            stroke = out.stroke_m
            if not math.isfinite(stroke) or abs(stroke) > self.stroke_limit_m:
                return (
                    f"absorber {stroke:.4g} m from its initial position, more than "
                    f"{ENVELOPE_STROKE_CHORDS:g} chord ({self.stroke_limit_m:g} m)"
                )
        return ""

    def recover(self, why: str) -> str:
        """Return to the last good flight: its state and inputs (controls, flight state,
        absorber tuning), a whole number of revolutions later so that time runs on (at most
        one revolution ahead of now), the trim targets that flight's; commands taken since
        stay pending. Returning again to the same flight with no good one kept in between
        (it runs away too) steps back to the one before it. Returns the log line (also
        ``last_recovery``)."""
        goods = self._goods
        if self._returned_to is goods[-1][0] and len(goods) > 1:
            goods.pop()
        good, flight = goods[-1]
        self._returned_to = good
        now = self.sim.time_s
        omega = good.inputs.rotor_speed_rad_s
        period = 2.0 * math.pi / omega if omega > 0.0 else 0.0
        elapsed = max(now - good.time_s, 0.0)
        turns = math.ceil(elapsed / period - 1e-9) if period > 0.0 else 0
        shift = turns * period if period > 0.0 else elapsed
        self.sim.restore(good.shifted(shift))
        self.flight = flight
        self.recorder.restart()
        self._stop_steps = 0
        self._steady = 0
        c = self.counters
        c.recoveries += 1
        c.stalled = False
        c.last_recovery = (
            f"{why}; returned to the flight of t = {good.time_s:.3f} s ({turns} revolutions "
            f"on, t = {self.sim.time_s:.3f} s) and holding its controls"
        )
        return c.last_recovery

    def _keep_good(self) -> None:
        self._goods.append((self.sim.snapshot(), self.flight))
        self._returned_to = None

    def run_requested_trim(
        self,
        on_step: Callable[[StepResult], None],
        progress: Callable[[Any], None] | None = None,
    ) -> TrimmedRotor | None:
        """Run the trim requested since the last step, if any: first one step with the
        pending commands (given to ``on_step``), then the trim, unless that step refused the
        flight state that requested it (e.g. its rotor speed). Returns the trim or None."""
        flight = self.pending_trim
        if flight is None:
            return None
        self.pending_trim = None
        if self.pending:
            refused = self.counters.rejected["flight_state"]
            on_step(self.step())
            if self.counters.rejected["flight_state"] > refused:
                return None  # the step refused the flight state: its trim request goes too
        return self.trim(flight, progress)

    def step(self) -> StepResult:
        """One step with the pending commands. A command the simulation refuses at the step
        (e.g. the tip speed) is dropped (its topic's fields, `TOPIC_FIELDS`) and the step
        taken with the others; a step that fails (`StepFailedError`) is rolled back and tried
        again in 2, 4, then 8 substeps
        (`RETRY_SUBSTEPS`); if those fail too the state stays as it was and the new commands
        are dropped; with none to drop the session is ``stalled`` until a step succeeds."""
        pending = self.pending
        inputs = NO_CHANGE
        c = self.counters
        if pending:
            try:
                inputs = Inputs(**pending)
            except InputError as error:  # pragma: no cover - each message was checked
                pending.clear()
                return StepResult(None, problem=self.refuse("flight_state", error))
        problem = ""
        out: Outputs | None
        while True:
            try:
                out = self.sim.step(inputs, out=self._out)
                break
            except InputError as error:  # the simulation's own checks (tip speed, absorber)
                topic = _topic_of(error.field)
                problem = self.refuse(topic, error)
                for name in TOPIC_FIELDS[topic]:
                    pending.pop(name, None)
                if not pending:
                    return StepResult(None, problem=problem)
                inputs = Inputs(**pending)
            except StepFailedError as first:
                out = self._retry(inputs, first)
                if out is not None:
                    c.retried_steps += 1
                    problem = c.last_retry
                break
        if out is None:
            c.failed_steps += 1
            if inputs is not NO_CHANGE:
                c.last_failure += "; dropped the new inputs of that step"
                pending.clear()
                return StepResult(None, problem=f"step failed: {c.last_failure}")
            # the state itself cannot advance: back to where it could
            why = self.recover(f"step failed: {c.last_failure}")
            return StepResult(None, problem=why, recovered=True)
        pending.clear()
        outside = self.envelope_problem(out)
        if outside:
            return StepResult(None, problem=self.recover(outside), recovered=True)
        self._out = out
        c.stalled = False
        c.steps += 1
        self._stop_steps += bool(out.on_stop)
        summary = self.recorder.push(out)
        if summary is not None:
            self.last_revolution = summary
            self.last_on_stop_fraction = self._stop_steps / self.recorder.steps
            self._stop_steps = 0
            self._steady = self._steady + 1 if summary.change <= STEADY_CHANGE else 0
            if self._steady >= STEADY_REVOLUTIONS:
                self._keep_good()
        return StepResult(out, summary, problem)

    def _retry(self, inputs: Inputs, first: StepFailedError) -> Outputs | None:
        """The failed step again in `RETRY_SUBSTEPS`; the outputs, or None (``last_failure``
        says why) if every try failed."""
        for substeps in RETRY_SUBSTEPS:
            try:
                out = self.sim.step(inputs, out=self._out, substeps=substeps)
            except StepFailedError:
                continue
            self.counters.last_retry = (
                f"step failed ({first}); done in {substeps} substeps of "
                f"{self.azimuth_step_deg / substeps:g} deg"
            )
            return out
        tries = ", ".join(str(n) for n in RETRY_SUBSTEPS)
        self.counters.last_failure = f"{first}; failed cut into {tries} substeps too"
        return None


ENVELOPE_MOMENTS = (
    "root_lag_moment_hub_nm",
    "root_flap_moment_hub_nm",
    "root_torsion_moment_hub_nm",
)


def _flight_text(flight: Flight) -> str:
    return (
        f"mu {flight.advance_ratio:g}, C_T {flight.thrust_coefficient:g}, shaft "
        f"{math.degrees(flight.shaft_angle_rad):g} deg"
    )


def _topic_of(field_name: str) -> str:
    """The input topic whose message carries the `Inputs` field ``field_name``."""
    return next(t for t, fields in TOPIC_FIELDS.items() if field_name in fields)
