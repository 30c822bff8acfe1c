"""Semi-active absorber: a controller node that retunes the chordwise absorber in flight to
minimise the 1/rev root lag moment, through the rotor_sim node's topics.

Run it beside the node (docs/absorber-tuner.md)::

    python -m rotor_sim_node.ros_node --ros-args -p preset:=stiff-inplane-1rev-absorber
    python -m rotor_sim_node.absorber_tuner --ros-args -p start_frequency_hz:=6.0

What it does
------------
The objective is J(f) = |M_lag,1/rev|, the 1/rev amplitude of the root lag moment (N m, blade
frame: ``LoadHarmonics.root_lag_amplitude_nm[0]``), as a function of the absorber's nonrotating
natural frequency f (Hz), the one thing it commands (``AbsorberCommand``, TUNE_BY_FREQUENCY,
with the fixed ``damping_ratio``). One evaluation of J: command f, let ``settle_revolutions``
revolutions pass (the retuned absorber's transient: about 7 revolutions' decay time at 1 %
damping, docs/absorber-tuner.md), then average J over the next ``average_revolutions`` (an
even number cancels the transient's alternating part).

The search is a compass search with step halving (`CompassSearch`): probe one step h beyond
the best frequency so far; keep going while J falls; when a probe is worse, probe the other
side; when both sides are worse the minimum lies within +-h of the best, so halve h and probe
first toward the less bad side; stop when h would fall below ``min_step_hz``. It needs J
unimodal inside the bounds (here: below the coupled mode's 1/rev resonance, about 7.5 Hz at
300 rpm, and above the centrifugal softening limit, f = Omega / 2 pi), moves by at most 2 h
at a time (no jumps across the range, so the loads stay near the current ones), and needs no
gradient or model. A probe is compared with one earlier measurement, so it assumes the
measurement noise (about 0.1 % after settling) is below the differences it resolves.

Once converged it commands the best frequency and holds it, measuring J every
``average_revolutions``: the first value is the reference, and a later one that differs from
it by more than ``restart_threshold`` (relative) restarts the search from the best frequency.
A FlightState message (the node's ``flight_state`` input, which the tuner also subscribes to)
that differs from the last one restarts it at once; with ``scale_with_rotor_speed`` the
restart frequency is the best one times Omega_new / Omega_old (the absorber's tuning in the
rotating frame, f_rot^2 = f^2 - (Omega / 2 pi)^2, scales with Omega). A change of parameters
restarts it too.

Parameters (``-p name:=value``; all validated, a refused one says why)
--------------------------------------------------------------------------
======================  ======  =========================================================  =======
name                    type    meaning                                                    default
======================  ======  =========================================================  =======
min_frequency_hz        double  lowest frequency commanded (Hz); raised to 1.05 Omega/2pi   6.0
max_frequency_hz        double  highest frequency commanded (Hz)                           7.2
start_frequency_hz      double  first frequency commanded (Hz), within the bounds          6.6
damping_ratio           double  absorber damping ratio commanded with every frequency (-)  0.01
initial_step_hz         double  first step h (Hz), <= max - min                            0.2
min_step_hz             double  stop when h would fall below this (Hz), < initial_step     0.025
settle_revolutions      int     revolutions after a command before measuring               20
average_revolutions     int     revolutions averaged per evaluation                        4
restart_threshold       double  relative change of the held J that restarts the search     0.2
scale_with_rotor_speed  bool    restart at f Omega_new / Omega_old on a rotor speed change true
lockstep                bool    drive a lockstep node (read-only; below)                   false
max_revolutions         int     stop after this many revolutions seen; 0: never            0
stop_when_converged     bool    stop once converged and the held J measured                false
======================  ======  =========================================================  =======

The defaults are for the shipped ``stiff-inplane-1rev-absorber`` at 300 rpm: below them the
centrifugally softened absorber (no rotating-frame stiffness at 5 Hz) spoils the trim
(offline at 1 %: 5.5 Hz diverged, 5.8 Hz did not trim), above them the coupled mode's 1/rev
resonance sits near 7.5 Hz.

Topics (relative names move with ``-r __ns:=/x``, as the node's)
-----------------------------------------------------------------
=====================  ===============================  ===  ======================================
topic                  type                             dir  what
=====================  ===============================  ===  ======================================
load_harmonics         rotor_sim_msgs/LoadHarmonics     in   J from root_lag_amplitude_nm[0] (N m)
flight_state           rotor_sim_msgs/FlightState       in   a change restarts the search
absorber_command       rotor_sim_msgs/AbsorberCommand   out  f (Hz), damping ratio (-)
~/best_tuning          rotor_sim_msgs/AbsorberCommand   out  the best tuning so far (latched; it
                                                             is an estimate, not a command)
/diagnostics           diagnostic_msgs/DiagnosticArray  out  state, estimate, step, counts (1 Hz)
=====================  ===============================  ===  ======================================

Lockstep (``lockstep:=true``, the node also with ``lockstep:=true``)
----------------------------------------------------------------------
The tuner steps the node itself through its ``advance`` service, one revolution per request,
and sends the next request only after the reply and that revolution's LoadHarmonics have both
arrived: every command is then in force from the start of a revolution and a run is
repeatable bit for bit. It finds the steps per revolution from two one-step requests (the
azimuth advance) and aligns to the node's revolutions assuming the node has been advanced by
no one else. Without lockstep the node steps on its own (``real_time_factor``) and the tuner
only reacts to the harmonics it receives.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

import rclpy
from rcl_interfaces.msg import (
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rotor_sim_msgs.msg import AbsorberCommand, FlightState, LoadHarmonics
from rotor_sim_msgs.srv import Advance

from rotor_sim_node import conversions as cv
from rotor_sim_node.qos import COMMAND_QOS, LATCHED_QOS
from rotor_sim_node.ros_params import descriptor
from solver.simulation import InputError

try:  # diagnostic_msgs is a separate wheel (ros-jazzy-diagnostic-msgs)
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
except ImportError:  # pragma: no cover - depends on the environment
    DiagnosticArray = DiagnosticStatus = KeyValue = None

NODE_NAME = "absorber_tuner"
SOFTENING_FLOOR = 1.05
"""The lowest frequency commanded is at least this times Omega / 2 pi (Hz): at Omega / 2 pi
the absorber's rotating-frame stiffness, m (2 pi)^2 (f^2 - (Omega / 2 pi)^2), is zero."""
SOFTENING_WARNING = 1.2
"""A lower bound below this times Omega / 2 pi is logged as a warning (the shipped preset
diverges at 1.1-1.16 times)."""
HARMONICS_WAIT_S = 5.0
"""Lockstep: wall time (s) to wait after a reply for that revolution's LoadHarmonics."""
LOG_THROTTLE_S = 5.0

WAITING, SEARCHING, HOLDING, FAILED = "waiting", "searching", "holding", "failed"


# --- the search, without ROS ------------------------------------------------------------------
@dataclass(frozen=True)
class SearchSettings:
    """How the tuner searches (frequencies in Hz, the nonrotating absorber frequency)."""

    min_frequency_hz: float = 6.0
    max_frequency_hz: float = 7.2
    start_frequency_hz: float = 6.6
    damping_ratio: float = 0.01
    initial_step_hz: float = 0.2
    min_step_hz: float = 0.025
    settle_revolutions: int = 20
    average_revolutions: int = 4
    restart_threshold: float = 0.2
    scale_with_rotor_speed: bool = True

    def problem(self) -> str:
        """Why these settings do not work together, naming the field ('' if they do)."""
        for name in _FLOAT_SETTINGS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"{name}: must be a number, got {value!r}"
            if not math.isfinite(value):
                return f"{name}: must be finite, got {value!r}"
        positive = ("min_frequency_hz", "initial_step_hz", "min_step_hz", "restart_threshold")
        for name in positive:
            if getattr(self, name) <= 0.0:
                return f"{name}: must be > 0, got {getattr(self, name)!r}"
        if self.damping_ratio < 0.0:
            return f"damping_ratio: must be >= 0, got {self.damping_ratio!r}"
        for name in ("settle_revolutions", "average_revolutions"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                return f"{name}: must be an integer >= 1, got {value!r}"
        low, high = self.min_frequency_hz, self.max_frequency_hz
        if not high > low:
            return f"max_frequency_hz: must be above min_frequency_hz ({low:g} Hz), got {high:g}"
        if not low <= self.start_frequency_hz <= high:
            return (
                f"start_frequency_hz: must be within [{low:g}, {high:g}] Hz, "
                f"got {self.start_frequency_hz:g}"
            )
        if self.initial_step_hz > high - low:
            return (
                f"initial_step_hz: must be at most max - min frequency ({high - low:g} Hz), "
                f"got {self.initial_step_hz:g}"
            )
        if not self.min_step_hz < self.initial_step_hz:
            return (
                f"min_step_hz: must be below initial_step_hz ({self.initial_step_hz:g} Hz), "
                f"got {self.min_step_hz:g}"
            )
        return ""


_FLOAT_SETTINGS = (
    "min_frequency_hz",
    "max_frequency_hz",
    "start_frequency_hz",
    "damping_ratio",
    "initial_step_hz",
    "min_step_hz",
    "restart_threshold",
)


class CompassSearch:
    """Minimise J(f) on [low, high] (Hz) by a compass search with step halving.

    Ask-tell: `pending_hz` is the frequency to measure next (None once converged); report J
    there with `tell`. Probes are ``best +- step`` (clipped to the bounds); a probe that is
    not better reverses the direction, two that are not better halve the step and turn toward
    the less bad side; converged when the step would fall below ``min_step_hz``. Then the
    minimum of a unimodal J lies within +- ``step`` of `best_hz`.
    """

    def __init__(
        self, low_hz: float, high_hz: float, step_hz: float, min_step_hz: float, start_hz: float
    ) -> None:
        self.low_hz, self.high_hz = low_hz, high_hz
        self.step_hz, self.min_step_hz = step_hz, min_step_hz
        self.direction = 1.0
        self.best_hz: float | None = None
        self.best_nm = math.inf
        self.pending_hz: float | None = min(max(start_hz, low_hz), high_hz)
        self.converged = False
        self._worse: dict[float, float] = {}
        """J of the probes not better than the best, by direction, at this step."""

    def tell(self, moment_nm: float) -> None:
        """Report J (N m) at `pending_hz`; sets the next `pending_hz`."""
        if self.pending_hz is None:
            raise RuntimeError("the search has converged: nothing is pending")
        if self.best_hz is None or moment_nm < self.best_nm:
            self.best_hz, self.best_nm = self.pending_hz, moment_nm
            self._worse.clear()
        else:
            self._not_better(moment_nm)
        self._propose()

    def _not_better(self, moment_nm: float) -> None:
        self._worse[self.direction] = moment_nm
        if -self.direction not in self._worse:
            self.direction = -self.direction
            return
        self.direction = 1.0 if self._worse[1.0] <= self._worse[-1.0] else -1.0
        self._worse.clear()
        self.step_hz *= 0.5
        if self.step_hz < self.min_step_hz * (1.0 - 1e-9):
            self.converged = True

    def _propose(self) -> None:
        assert self.best_hz is not None
        while not self.converged:
            probe = min(
                max(self.best_hz + self.direction * self.step_hz, self.low_hz), self.high_hz
            )
            if abs(probe - self.best_hz) > 1e-9 * self.step_hz:
                self.pending_hz = probe
                return
            self._not_better(math.inf)  # at a bound: nothing to probe beyond it
        self.pending_hz = None


@dataclass(frozen=True)
class Evaluation:
    """One measured J: the revolution (index) that completed it, the frequency (Hz), J (N m),
    and the best frequency (Hz), best J (N m) and step (Hz) after it."""

    revolution: int
    frequency_hz: float
    moment_nm: float
    best_hz: float
    best_nm: float
    step_hz: float


class TunerCore:
    """The tuner's logic without ROS: revolutions in, frequencies (Hz) to command out.

    `on_revolution` takes each completed revolution's index, J (N m) and rotor speed
    (rad/s) and returns a frequency to command now, or None. `restart` starts the search again
    (a flight-state change); `reconfigure` with new settings. ``log(level, text)`` with level
    ``info`` or ``warning``.
    """

    def __init__(
        self, settings: SearchSettings, log: Callable[[str, str], None] | None = None
    ) -> None:
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        self.settings = settings
        self._log = log if log is not None else (lambda level, text: None)
        self.state = WAITING
        self.problem = ""
        self.search: CompassSearch | None = None
        self.commanded_hz: float | None = None
        self.rotor_speed_rad_s = math.nan
        self.last_revolution = -1
        self.evaluations: list[Evaluation] = []
        self.restarts: list[tuple[int, str]] = []
        self.hold_reference_nm = math.nan
        self.held_nm = math.nan
        self.initial_moment_nm = math.nan
        """J of the first revolution received, before any command (N m)."""
        self.first_moment_nm = math.nan
        """J of the search's first evaluation since the last (re)start (N m)."""
        self.converged_at: list[int] = []
        """The revolution of every convergence."""
        self._settle_until = 0
        self._samples: list[float] = []

    @property
    def best_hz(self) -> float | None:
        return None if self.search is None else self.search.best_hz

    @property
    def best_nm(self) -> float:
        return math.inf if self.search is None else self.search.best_nm

    def on_revolution(
        self, revolution: int, moment_nm: float, rotor_speed_rad_s: float
    ) -> float | None:
        """Feed one completed revolution; the frequency (Hz) to command now, or None."""
        if math.isfinite(rotor_speed_rad_s) and rotor_speed_rad_s > 0.0:
            self.rotor_speed_rad_s = rotor_speed_rad_s
        if revolution <= self.last_revolution and self.state != WAITING:
            self.last_revolution = revolution
            return self.restart(f"the revolution count went back to {revolution}")
        self.last_revolution = revolution
        if self.state == WAITING:
            self.initial_moment_nm = moment_nm
            self._log(
                "info",
                f"revolution {revolution}: 1/rev root lag moment {moment_nm:.1f} N m with the "
                f"tuning in force; starting at {self.settings.start_frequency_hz:g} Hz",
            )
            return self._begin(self.settings.start_frequency_hz)
        if self.state == FAILED or revolution <= self._settle_until:
            return None
        self._samples.append(moment_nm)
        if len(self._samples) < self.settings.average_revolutions:
            return None
        value = sum(self._samples) / len(self._samples)
        self._samples.clear()
        if self.state == SEARCHING:
            return self._evaluated(value)
        return self._held(value)

    def restart(self, reason: str, rotor_speed_rad_s: float | None = None) -> float | None:
        """Search again from the best frequency (scaled by the new rotor speed (rad/s) if
        given and ``scale_with_rotor_speed``); the frequency to command now, or None."""
        old = self.rotor_speed_rad_s
        new = rotor_speed_rad_s
        if new is not None and math.isfinite(new) and new > 0.0:
            self.rotor_speed_rad_s = new
        if self.state == WAITING:
            return None
        self.restarts.append((self.last_revolution, reason))
        start = self.best_hz if self.best_hz is not None else self.commanded_hz
        if start is None:
            start = self.settings.start_frequency_hz
        if (
            self.settings.scale_with_rotor_speed
            and new is not None
            and math.isfinite(old)
            and new > 0.0
            and abs(new - old) > 1e-9 * old
        ):
            start *= new / old
        self._log("warning", f"restart ({reason}): searching again from {start:.3f} Hz")
        return self._begin(start)

    def reconfigure(self, settings: SearchSettings) -> float | None:
        """New settings (validated: ValueError naming the field); restarts the search."""
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        self.settings = settings
        return self.restart("parameters changed")

    def _bounds(self) -> tuple[float, float]:
        low, high = self.settings.min_frequency_hz, self.settings.max_frequency_hz
        omega = self.rotor_speed_rad_s
        if math.isfinite(omega):
            soft_hz = omega / (2.0 * math.pi)
            if low < SOFTENING_WARNING * soft_hz:
                self._log(
                    "warning",
                    f"min_frequency_hz {low:g} Hz is below {SOFTENING_WARNING:g} Omega/2pi "
                    f"({soft_hz:.3f} Hz): the centrifugally softened absorber is nearly "
                    "without stiffness there and the simulation may diverge",
                )
            low = max(low, SOFTENING_FLOOR * soft_hz)
        return low, high

    def _begin(self, start_hz: float) -> float | None:
        low, high = self._bounds()
        if not high > low:
            self.state = FAILED
            self.problem = (
                f"no frequency to search: [{self.settings.min_frequency_hz:g}, {high:g}] Hz lies "
                f"below {SOFTENING_FLOOR:g} Omega/2pi = {low:.3f} Hz"
            )
            self._log("warning", self.problem)
            return None
        s = self.settings
        self.search = CompassSearch(low, high, s.initial_step_hz, s.min_step_hz, start_hz)
        self.state = SEARCHING
        self.problem = ""
        self.first_moment_nm = math.nan
        self.hold_reference_nm = math.nan
        assert self.search.pending_hz is not None
        return self._command(self.search.pending_hz)

    def _command(self, frequency_hz: float) -> float:
        self.commanded_hz = frequency_hz
        self._settle_until = self.last_revolution + self.settings.settle_revolutions
        self._samples.clear()
        return frequency_hz

    def _evaluated(self, moment_nm: float) -> float:
        search = self.search
        assert search is not None and search.pending_hz is not None
        frequency = search.pending_hz
        if math.isnan(self.first_moment_nm):
            self.first_moment_nm = moment_nm
        search.tell(moment_nm)
        assert search.best_hz is not None
        self.evaluations.append(
            Evaluation(
                self.last_revolution, frequency, moment_nm, search.best_hz, search.best_nm,
                search.step_hz,
            )
        )  # fmt: skip
        self._log(
            "info",
            f"{frequency:.3f} Hz: 1/rev root lag moment {moment_nm:.1f} N m "
            f"(best {search.best_hz:.3f} Hz, {search.best_nm:.1f} N m; step {search.step_hz:g} Hz)",
        )
        if search.pending_hz is not None:
            return self._command(search.pending_hz)
        self.state = HOLDING
        self.converged_at.append(self.last_revolution)
        change = 100.0 * (search.best_nm / self.first_moment_nm - 1.0)
        self._log(
            "info",
            f"converged: {search.best_hz:.3f} Hz, {search.best_nm:.1f} N m ({change:+.1f} % "
            f"from {self.first_moment_nm:.1f} N m at the first evaluation); holding it",
        )
        return self._command(search.best_hz)

    def _held(self, moment_nm: float) -> float | None:
        self.held_nm = moment_nm
        if math.isnan(self.hold_reference_nm):
            self.hold_reference_nm = moment_nm
            return None
        change = moment_nm / self.hold_reference_nm - 1.0
        if abs(change) > self.settings.restart_threshold:
            return self.restart(
                f"the held 1/rev moment moved {100.0 * change:+.1f} % "
                f"({self.hold_reference_nm:.1f} -> {moment_nm:.1f} N m)"
            )
        return None


# --- the node ---------------------------------------------------------------------------------


_D, _I, _B = (
    ParameterType.PARAMETER_DOUBLE,
    ParameterType.PARAMETER_INTEGER,
    ParameterType.PARAMETER_BOOL,
)
_DEFAULT = SearchSettings()
PARAMETERS: dict[str, tuple[Any, ParameterDescriptor]] = {
    "min_frequency_hz": (
        _DEFAULT.min_frequency_hz,
        descriptor(
            "Lowest absorber natural frequency commanded (Hz, nonrotating)", _D,
            floating=(0.0, 1000.0), constraints="> 0, < max_frequency_hz; raised to 1.05 Omega/2pi",
        ),
    ),
    "max_frequency_hz": (
        _DEFAULT.max_frequency_hz,
        descriptor(
            "Highest absorber natural frequency commanded (Hz, nonrotating)", _D,
            floating=(0.0, 1000.0), constraints="> min_frequency_hz",
        ),
    ),
    "start_frequency_hz": (
        _DEFAULT.start_frequency_hz,
        descriptor(
            "First frequency commanded (Hz)", _D, floating=(0.0, 1000.0),
            constraints="within [min_frequency_hz, max_frequency_hz]",
        ),
    ),
    "damping_ratio": (
        _DEFAULT.damping_ratio,
        descriptor("Absorber damping ratio sent with every command (-)", _D, floating=(0.0, 5.0)),
    ),
    "initial_step_hz": (
        _DEFAULT.initial_step_hz,
        descriptor(
            "First search step (Hz)", _D, floating=(0.0, 1000.0),
            constraints="> 0, <= max - min frequency",
        ),
    ),
    "min_step_hz": (
        _DEFAULT.min_step_hz,
        descriptor(
            "The search stops when its step would fall below this (Hz)", _D,
            floating=(0.0, 1000.0), constraints="> 0, < initial_step_hz",
        ),
    ),
    "settle_revolutions": (
        _DEFAULT.settle_revolutions,
        descriptor("Revolutions after a command before measuring", _I, integer=(1, 100_000)),
    ),
    "average_revolutions": (
        _DEFAULT.average_revolutions,
        descriptor("Revolutions averaged per evaluation", _I, integer=(1, 10_000)),
    ),
    "restart_threshold": (
        _DEFAULT.restart_threshold,
        descriptor(
            "Relative change of the held 1/rev moment that restarts the search (-)", _D,
            floating=(0.0, 100.0), constraints="> 0",
        ),
    ),
    "scale_with_rotor_speed": (
        _DEFAULT.scale_with_rotor_speed,
        descriptor("On a rotor speed change restart at f Omega_new / Omega_old", _B),
    ),
    "lockstep": (
        False,
        descriptor(
            "Drive a lockstep rotor_sim node through its advance service, one revolution per "
            "request", _B, read_only=True,
        ),
    ),
    "max_revolutions": (
        0,
        descriptor("Stop after this many revolutions seen; 0: never", _I, integer=(0, 10**9)),
    ),
    "stop_when_converged": (
        False,
        descriptor("Stop once the search has converged and the held moment is measured", _B),
    ),
}  # fmt: skip
_SEARCH_NAMES = tuple(f.name for f in fields(SearchSettings))


def _flight_key(msg: FlightState) -> tuple[Any, ...]:
    """A FlightState's fields without its header (what a change is judged on)."""
    return (
        msg.advance_ratio, msg.shaft_angle_rad, msg.rotor_speed_rad_s, msg.air_density_kg_m3,
        bool(msg.trim_enabled), msg.thrust_coefficient_target, msg.beta_1c_target_rad,
        msg.beta_1s_target_rad,
    )  # fmt: skip


class AbsorberTunerNode(Node):
    """The absorber tuner (module docstring). Keyword arguments go to `rclpy.node.Node`
    (``context``, ``cli_args``, ``parameter_overrides``, ``namespace``).

    Raises `rclpy.exceptions.InvalidParameterValueException` for a parameter out of its
    range, ValueError (naming the field) for settings that do not fit together.
    """

    def __init__(self, node_name: str = NODE_NAME, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._ready = False
        for name, (default, described) in PARAMETERS.items():
            self.declare_parameter(name, default, described)
        self.core = TunerCore(self._settings({}), log=self._log)
        self.lockstep = bool(self.get_parameter("lockstep").value)
        self.finished = False
        self.failure = ""
        self.revolutions_seen = 0
        self.ignored_harmonics = 0
        self._last_flight: tuple[Any, ...] | None = None
        self._last_stamp_s = 0.0
        self._last_harmonics_wall = math.nan
        self._best_published: float | None = None

        self._pub_command = self.create_publisher(AbsorberCommand, "absorber_command", COMMAND_QOS)
        self._pub_best = self.create_publisher(AbsorberCommand, "~/best_tuning", LATCHED_QOS)
        self._pub_diagnostics = (
            None
            if DiagnosticArray is None
            else self.create_publisher(DiagnosticArray, "/diagnostics", COMMAND_QOS)
        )
        self._sub_harmonics = self.create_subscription(
            LoadHarmonics, "load_harmonics", self._on_harmonics, COMMAND_QOS
        )
        self._sub_flight = self.create_subscription(
            FlightState, "flight_state", self._on_flight, COMMAND_QOS
        )
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._diagnostics_timer = self.create_timer(1.0, self._publish_diagnostics, clock=steady)

        # lockstep driving
        self._advance = self.create_client(Advance, "advance") if self.lockstep else None
        self._future: Any = None
        self._azimuths: list[float] = []
        self.steps_per_revolution = 0
        self._aligned = False
        self._await_harmonics = False
        self._harmonics_at_request = 0
        self._reply_wall = 0.0
        self.last_reply: Any = None
        self._lockstep_timer = (
            self.create_timer(0.01, self._drive, clock=steady) if self.lockstep else None
        )
        self._ready = True
        s = self.core.settings
        self.get_logger().info(
            f"tuning the absorber in [{s.min_frequency_hz:g}, {s.max_frequency_hz:g}] Hz from "
            f"{s.start_frequency_hz:g} Hz (damping {s.damping_ratio:g}; step "
            f"{s.initial_step_hz:g} -> {s.min_step_hz:g} Hz; settle {s.settle_revolutions}, "
            f"average {s.average_revolutions} revolutions)"
            + ("; driving the node in lockstep" if self.lockstep else "")
        )

    # --- parameters ----------------------------------------------------------------------
    def _settings(self, changed: dict[str, Any]) -> SearchSettings:
        """The settings with ``changed`` applied; ValueError naming the field if they do not
        fit together."""
        values = {
            name: changed[name] if name in changed else self.get_parameter(name).value
            for name in _SEARCH_NAMES
        }
        settings = SearchSettings(**values)
        problem = settings.problem()
        if problem:
            raise ValueError(problem)
        return settings

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        if not self._ready:
            return SetParametersResult(successful=True)  # __init__ checks them all at once
        changed = {p.name: p.value for p in parameters if p.name in _SEARCH_NAMES}
        if changed:
            try:
                self._settings(changed)
            except ValueError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        if self._ready and any(p.name in _SEARCH_NAMES for p in parameters):
            self._send(self.core.reconfigure(self._settings({})))

    # --- inputs --------------------------------------------------------------------------
    def _log(self, level: str, text: str) -> None:
        # rclpy ties a severity to the calling line: one call per level
        if level == "warning":
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def _on_harmonics(self, msg: LoadHarmonics) -> None:
        amplitudes = msg.root_lag_amplitude_nm
        moment = float(amplitudes[0]) if len(amplitudes) else math.nan
        if not math.isfinite(moment):
            self.ignored_harmonics += 1
            self.get_logger().warning(
                "load_harmonics: root_lag_amplitude_nm[0] missing or not finite; ignored",
                throttle_duration_sec=LOG_THROTTLE_S,
            )
            return
        if self.finished:
            return
        if self.core.state == WAITING and self._pub_command.get_subscription_count() == 0:
            self.get_logger().warning(
                "load_harmonics arrive but nothing subscribes to absorber_command yet: waiting",
                throttle_duration_sec=LOG_THROTTLE_S,
            )
            return
        self.revolutions_seen += 1
        self._last_stamp_s = cv.stamp_seconds(msg.header)
        self._last_harmonics_wall = time.monotonic()
        self._send(self.core.on_revolution(int(msg.revolution), moment, msg.rotor_speed_rad_s))
        self._publish_best()
        max_revolutions = int(self.get_parameter("max_revolutions").value)
        if max_revolutions and self.revolutions_seen >= max_revolutions:
            self._stop(f"max_revolutions ({max_revolutions}) seen")
        elif (
            self.core.state == HOLDING
            and not math.isnan(self.core.hold_reference_nm)
            and self.get_parameter("stop_when_converged").value
        ):
            self._stop("converged (stop_when_converged)")
        if self.lockstep:
            self._drive()

    def _on_flight(self, msg: FlightState) -> None:
        try:
            cv.flight_inputs(msg)  # what the node refuses is no change of the flight state
        except InputError as error:
            self.get_logger().warning(
                f"flight_state ignored: {error}", throttle_duration_sec=LOG_THROTTLE_S
            )
            return
        key = _flight_key(msg)
        if key == self._last_flight:
            return
        self._last_flight = key
        self._send(self.core.restart("flight_state changed", float(msg.rotor_speed_rad_s)))

    # --- outputs -------------------------------------------------------------------------
    def _command_msg(self, frequency_hz: float) -> AbsorberCommand:
        msg = AbsorberCommand()
        cv.set_stamp(msg.header, self._last_stamp_s)
        msg.tuning_mode = AbsorberCommand.TUNE_BY_FREQUENCY
        msg.natural_frequency_hz = float(frequency_hz)
        msg.damping_ratio = float(self.core.settings.damping_ratio)
        return msg

    def _send(self, frequency_hz: float | None) -> None:
        if frequency_hz is not None:
            self._pub_command.publish(self._command_msg(frequency_hz))

    def _publish_best(self) -> None:
        best = self.core.best_hz
        if best is not None and best != self._best_published:
            self._best_published = best
            self._pub_best.publish(self._command_msg(best))

    def _stop(self, reason: str) -> None:
        self.finished = True
        core = self.core
        best = "none" if core.best_hz is None else f"{core.best_hz:.3f} Hz, {core.best_nm:.1f} N m"
        if core.state == HOLDING and math.isfinite(core.held_nm):
            best += f" (held: {core.held_nm:.1f} N m)"
        self.get_logger().info(
            f"stopped ({reason}) after {self.revolutions_seen} revolutions: state {core.state}, "
            f"best {best}, {len(core.evaluations)} evaluations, {len(core.restarts)} restarts"
        )
        self._publish_diagnostics()

    def diagnostics_values(self) -> dict[str, str]:
        """The /diagnostics key-value pairs (Hz, N m, counts)."""
        core = self.core
        search = core.search
        commanded = core.commanded_hz
        return {
            "state": core.state,
            "commanded_frequency_hz": "" if commanded is None else f"{commanded:.4f}",
            "best_frequency_hz": "" if core.best_hz is None else f"{core.best_hz:.4f}",
            "best_moment_nm": "" if core.best_hz is None else f"{core.best_nm:.2f}",
            "initial_moment_nm": f"{core.initial_moment_nm:.2f}",
            "first_moment_nm": f"{core.first_moment_nm:.2f}",
            "held_moment_nm": f"{core.held_nm:.2f}",
            "step_hz": "" if search is None else f"{search.step_hz:g}",
            "search_low_hz": "" if search is None else f"{search.low_hz:.4f}",
            "search_high_hz": "" if search is None else f"{search.high_hz:.4f}",
            "evaluations": str(len(core.evaluations)),
            "restarts": str(len(core.restarts)),
            "last_restart": core.restarts[-1][1] if core.restarts else "",
            "revolutions_seen": str(self.revolutions_seen),
            "ignored_harmonics": str(self.ignored_harmonics),
            "problem": core.problem or self.failure,
            "finished": str(self.finished).lower(),
        }  # fmt: skip

    def _publish_diagnostics(self) -> None:
        if self._pub_diagnostics is None:  # pragma: no cover - depends on the environment
            return
        core = self.core
        status = DiagnosticStatus()
        status.name = f"{self.get_name()}: absorber search"
        status.hardware_id = "absorber"
        stale = (
            not self.lockstep
            and math.isfinite(self._last_harmonics_wall)
            and time.monotonic() - self._last_harmonics_wall > 10.0
        )
        search = core.search
        if self.failure or core.state == FAILED:
            status.level, status.message = DiagnosticStatus.ERROR, self.failure or core.problem
        elif core.state == WAITING:
            status.level, status.message = DiagnosticStatus.WARN, "waiting for load_harmonics"
        elif stale:
            status.level, status.message = DiagnosticStatus.WARN, "no load_harmonics for 10 s"
        elif (
            core.state == HOLDING
            and search is not None
            and search.best_hz in (search.low_hz, search.high_hz)
        ):
            status.level = DiagnosticStatus.WARN
            status.message = "holding at a bound: the optimum may lie outside the bounds"
        else:
            status.level, status.message = DiagnosticStatus.OK, core.state
        status.values = [KeyValue(key=k, value=v) for k, v in self.diagnostics_values().items()]
        array_msg = DiagnosticArray()
        cv.set_stamp(array_msg.header, self._last_stamp_s)
        array_msg.status = [status]
        self._pub_diagnostics.publish(array_msg)

    # --- lockstep ------------------------------------------------------------------------
    def _drive(self) -> None:
        """Send the next ``advance`` request when the last one is answered and its
        revolution's LoadHarmonics has arrived (or `HARMONICS_WAIT_S` passed)."""
        if self.finished or self._advance is None:
            return
        if self._future is not None:
            if not self._future.done():
                return
            self._take_reply(self._future.result())
            self._future = None
            if self.finished:
                return
        if self._await_harmonics:
            if self.revolutions_seen + self.ignored_harmonics == self._harmonics_at_request:
                if time.monotonic() - self._reply_wall < HARMONICS_WAIT_S:
                    return
                self.get_logger().warning(
                    f"no load_harmonics within {HARMONICS_WAIT_S:g} s of the reply: the node's "
                    "revolutions are not where expected (advanced by another client?); "
                    "commands may apply mid-revolution",
                    throttle_duration_sec=LOG_THROTTLE_S,
                )
            self._await_harmonics = False
        if (
            not self._advance.service_is_ready()
            or self._pub_command.get_subscription_count() == 0
            or self.count_publishers(self._sub_harmonics.topic_name) == 0
        ):
            self.get_logger().info(
                "waiting for the rotor_sim node (lockstep): its advance service and its "
                "absorber_command subscription",
                throttle_duration_sec=LOG_THROTTLE_S,
            )
            return
        spr = self.steps_per_revolution
        if spr == 0:
            steps, expect = 1, False
        elif not self._aligned:
            step_count = int(self.last_reply.step_count)
            steps, expect = spr - step_count % spr, True
            self._aligned = True
        else:
            steps, expect = spr, True
        self._await_harmonics = expect
        self._harmonics_at_request = self.revolutions_seen + self.ignored_harmonics
        self._future = self._advance.call_async(Advance.Request(steps=steps))
        self._future.add_done_callback(lambda _future: self._drive())

    def _take_reply(self, reply: Any) -> None:
        self._reply_wall = time.monotonic()
        self.last_reply = reply
        if not reply.success:
            self.failure = f"advance refused: {reply.message}"
            self.get_logger().error(self.failure)
            self._stop("the node refused to advance")
            return
        if self.steps_per_revolution == 0:
            self._azimuths.append(float(reply.loads.azimuth_rad))
            if len(self._azimuths) == 2:
                dpsi = (self._azimuths[1] - self._azimuths[0]) % (2.0 * math.pi)
                self.steps_per_revolution = max(3, round(2.0 * math.pi / dpsi))
                self.get_logger().info(
                    f"lockstep: {math.degrees(dpsi):g} deg a step, {self.steps_per_revolution} "
                    "steps per revolution"
                )


def main(argv: list[str] | None = None) -> int:
    """Run the tuner until SIGINT/SIGTERM or its own stop (``max_revolutions``,
    ``stop_when_converged``): exit 0; 2 for a parameter refused at start; 1 if the node
    refused to advance (lockstep)."""
    from rclpy.exceptions import ParameterException

    args = sys.argv if argv is None else argv
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop_requested: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda received, _frame: stop_requested.append(received))
    try:
        node = AbsorberTunerNode()
    except (ParameterException, ValueError) as error:  # out of range, wrong type, misfit
        print(f"rotor-sim-absorber-tuner: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not node.finished and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if not node.finished:
            node._stop("stopped by a signal")
        failed = bool(node.failure)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
