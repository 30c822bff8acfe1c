"""`RotorSimulation`: the rotor advanced one azimuth step at a time; what everything steps.

The node, the replay, the studies and the CLI all call :meth:`RotorSimulation.step`; none of
them owns physics. The contract (after OpenFAST's modules and Drake's systems):

- **Params**: the frozen `BladeModel` and the `StepSettings`, fixed at construction.
- **Inputs**: what may change between steps (:class:`Inputs`, field names of the messages in
  ``msg_defs/``); a field left out keeps the value in force. Validated at the boundary: a
  rejected input raises :class:`InputError` naming the field and changes nothing.
- **State**: q, q_dot, q_ddot, the generalized-alpha acceleration, the azimuth origin, the
  inputs in force and the kept Newton matrices; :meth:`snapshot` copies it whole and
  :meth:`restore` returns to it, after which the same inputs give the same outputs bit for bit.
- **Outputs**: computed from the new state and the inputs in force during the step (the
  equations of motion hold at ``t_{n+1}`` with those inputs, so loads and deflections are at
  the step's time level), field names of RotorLoads, AbsorberState and BladeDeflection.

One step is one azimuth step ``dpsi`` (``dt = dpsi / Omega``), or a fixed ``time_step_s``
(required at 0 rpm). A step that fails (no Newton convergence, a non-finite state) leaves the
state as it was and raises :class:`StepFailedError`; the caller may retry with smaller steps.

Flight-state inputs (advance ratio, shaft angle, air density) go to the aerodynamic term
(`solver.terms.aerodynamics`) of a model with ``[aerodynamics] enabled``; on a blade in
vacuum (the default) they are accepted and held. With the air loads on, the Pitt-Peters
inflow (Sec. II-C) is part of the state, advanced after every step from the loads of the N
blades the one simulated blade stands for, and the tip-path plane is measured every
revolution (`solver.aero.coupling`); such a model steps in azimuth, a whole number of steps
per revolution. :meth:`RotorSimulation.trim` trims it (Sec. II-F, `solver.flight`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from solver.aero.coupling import InflowCoupling
from solver.aero.section import SPEED_OF_SOUND_M_S  # the rotor speed keeps the tip below it
from solver.flight import TrimmedRotor, trim_rotor
from solver.loads import CompiledLoads
from solver.modes import linearized_about_equilibrium
from solver.newmark import (
    IntegratorSnapshot,
    NewmarkConvergenceError,
    NewmarkIntegrator,
    State,
)
from solver.overrides import apply_changes
from solver.params import BladeModel, Flight, load_preset
from solver.settings import StepSettings, displacement_scale
from solver.system import AppliedForce, BladeSystem, Controls, IterateForce
from solver.terms import aerodynamics, end_stops
from solver.validation import check_positive, check_real

FloatArray = NDArray[np.float64]

__all__ = [
    "INPUT_LIMITS",
    "InputError",
    "Inputs",
    "Outputs",
    "RotorSimulation",
    "Snapshot",
    "StepFailedError",
]

INPUT_LIMITS: dict[str, tuple[float, float]] = {
    "collective_rad": (-math.radians(30.0), math.radians(30.0)),
    "lateral_cyclic_rad": (-math.radians(20.0), math.radians(20.0)),
    "longitudinal_cyclic_rad": (-math.radians(20.0), math.radians(20.0)),
    "rotor_speed_rad_s": (0.0, 1000.0),
    "advance_ratio": (0.0, 1.0),
    "shaft_angle_rad": (-math.radians(90.0), math.radians(90.0)),
    "air_density_kg_m3": (1e-3, 2.0),
    "absorber_natural_frequency_hz": (1e-3, 1000.0),
    "absorber_stiffness_n_m": (1e-6, 1e9),
    "absorber_damping_ratio": (0.0, 5.0),
}
"""Closed range ``(low, high)`` of every :class:`Inputs` field (SI units, rad). Pitch within
+-30 deg (collective) and +-20 deg (cyclic); the rotor speed is further limited by the model
(tip below the speed of sound; above 0 when stepping in azimuth)."""


class InputError(ValueError):
    """An input is not a finite number in its range, or does not fit the model.

    Attributes
    ----------
    field : str
        The :class:`Inputs` field refused.
    value : object
        The value given.
    """

    def __init__(self, field: str, value: object, reason: str) -> None:
        self.field = field
        self.value = value
        super().__init__(f"{field}: {reason}, got {value!r}")


class StepFailedError(RuntimeError):
    """A step failed; the state is as it was before it.

    Attributes
    ----------
    time_s : float
        The time level the step tried to reach (s).
    iterations : int
        Newton corrections made.
    residual_norm : float
        Last scaled residual norm (-), NaN if not evaluated.
    """

    def __init__(self, time_s: float, iterations: int, residual_norm: float, reason: str):
        self.time_s = time_s
        self.iterations = iterations
        self.residual_norm = residual_norm
        super().__init__(
            f"step to t = {time_s:.9g} s failed after {iterations} Newton iterations "
            f"(scaled residual {residual_norm:.3e}): {reason}; the state is unchanged"
        )


def _check_input(name: str, value: object) -> None:
    low, high = INPUT_LIMITS[name]
    check_real(value, name, minimum=low, maximum=high, error=InputError)


@dataclass(frozen=True)
class Inputs:
    """What may change between steps (SI units, rad); None keeps the value in force.

    Field names follow PitchControl, FlightState and AbsorberCommand (msg_defs/). Each given
    field is checked at construction against `INPUT_LIMITS` (:class:`InputError`); give at
    most one of ``absorber_natural_frequency_hz`` (nonrotating, ``k_a = m_a (2 pi f_a)^2``)
    and ``absorber_stiffness_n_m``. The absorber damper follows the damping ratio in force,
    ``c_a = 2 zeta_a sqrt(k_a m_a)``.
    """

    collective_rad: float | None = None
    lateral_cyclic_rad: float | None = None
    longitudinal_cyclic_rad: float | None = None
    rotor_speed_rad_s: float | None = None
    advance_ratio: float | None = None
    shaft_angle_rad: float | None = None
    air_density_kg_m3: float | None = None
    absorber_natural_frequency_hz: float | None = None
    absorber_stiffness_n_m: float | None = None
    absorber_damping_ratio: float | None = None

    def __post_init__(self) -> None:
        for f in _INPUT_FIELDS:
            value = getattr(self, f)
            if value is not None:
                _check_input(f, value)
        if (
            self.absorber_natural_frequency_hz is not None
            and self.absorber_stiffness_n_m is not None
        ):
            raise InputError(
                "absorber_stiffness_n_m",
                self.absorber_stiffness_n_m,
                "give the absorber's natural frequency or its stiffness, not both",
            )

    def given(self) -> dict[str, float]:
        """The fields given (not None)."""
        return {f: getattr(self, f) for f in _INPUT_FIELDS if getattr(self, f) is not None}


_INPUT_FIELDS = tuple(f.name for f in dataclasses.fields(Inputs))
NO_CHANGE = Inputs()
MAX_TIME_STEP_S = 1.0
"""The longest azimuth step in time (s) a rotor speed may give (a slower rotor is refused:
its steps would overflow the stamps and the integrator's scales)."""
MAX_SUBSTEPS = 8
"""The most Newmark steps one azimuth step may be cut into (`RotorSimulation.step`)."""
"""``Inputs()``: a step with every input as it was."""


@dataclass(frozen=True)
class InputsInForce:
    """Every input's value during a step (SI units, rad): :class:`Inputs` resolved.

    The absorber fields are NaN for a model without absorber; its frequency and stiffness
    always agree (``k_a = m_a (2 pi f_a)^2``).
    """

    collective_rad: float
    lateral_cyclic_rad: float
    longitudinal_cyclic_rad: float
    rotor_speed_rad_s: float
    advance_ratio: float
    shaft_angle_rad: float
    air_density_kg_m3: float
    absorber_natural_frequency_hz: float
    absorber_stiffness_n_m: float
    absorber_damping_ratio: float


@dataclass(slots=True)
class Outputs:
    """The step's results at its end, ``t_{n+1}`` (SI units, rad), names of the messages.

    Loads (RotorLoads.msg: blade and hub frame, signs in `solver.loads`; the root force in
    the hub frame too, the root wrench's force: radial, in-plane, vertical), absorber
    (AbsorberState.msg; NaN without absorber), deflections (BladeDeflection.msg: arrays over
    the beam nodes ``span_station_m``, root to tip; ``axial_m, lag_m, flap_m, torsion_rad``
    are the rows of ``deflections`` (4, n_nodes)), the Newton corrections of the step and the
    inputs in force during it.
    """

    time_s: float
    azimuth_rad: float
    root_lag_moment_blade_nm: float
    root_flap_moment_blade_nm: float
    root_torsion_moment_blade_nm: float
    root_lag_moment_hub_nm: float
    root_flap_moment_hub_nm: float
    root_torsion_moment_hub_nm: float
    tip_lag_moment_nm: float
    root_axial_force_n: float
    root_lag_shear_n: float
    root_flap_shear_n: float
    root_radial_force_hub_n: float
    root_inplane_force_hub_n: float
    root_vertical_force_hub_n: float
    stroke_m: float
    velocity_m_s: float
    chordwise_position_m: float
    spring_stiffness_n_m: float
    damping_ratio: float
    span_station_m: FloatArray = field(repr=False)
    axial_m: FloatArray = field(repr=False)
    lag_m: FloatArray = field(repr=False)
    flap_m: FloatArray = field(repr=False)
    torsion_rad: FloatArray = field(repr=False)
    deflections: FloatArray = field(repr=False)
    newton_iterations: int
    inputs: InputsInForce
    thrust_coefficient: float = math.nan
    """The rotor's C_T (-) of the N-blade forcing of the inflow after the step; NaN without
    air loads."""
    inflow_states: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    """Pitt-Peters ``(lambda_0, lambda_1s, lambda_1c)`` (-) for the next step; NaN without
    air loads."""
    stop_force_n: float = math.nan
    """The end stops' force on the absorber along the chord, + toward the leading edge (N;
    `solver.terms.end_stops`): negative on the forward stop, positive on the rear one, 0
    between them (and with the stops switched off); NaN without absorber."""
    on_stop: bool = False
    """Whether the absorber is beyond one of its stops (``|y_a|`` > the stroke limit)."""


@dataclass(frozen=True)
class Snapshot:
    """The whole state of a `RotorSimulation` (:meth:`RotorSimulation.snapshot`).

    Attributes
    ----------
    integrator : IntegratorSnapshot
        Time (s), q, q_dot, q_ddot, the generalized-alpha acceleration, the time step and
        the kept Newton matrices.
    azimuth_origin : tuple of float
        ``(psi_0, t_0)`` (rad, s): ``psi(t) = psi_0 + Omega (t - t_0)``.
    inputs : InputsInForce
        The inputs in force.
    model_name : str, n_dof : int
        What the snapshot belongs to (checked on restore).
    inflow : ndarray or None
        The state of the inflow coupling (`solver.aero.coupling`: the Pitt-Peters states,
        the tip-path plane, the revolution's sums, the blade's loads of the last
        revolution); None without air loads.
    """

    integrator: IntegratorSnapshot
    azimuth_origin: tuple[float, float]
    inputs: InputsInForce
    model_name: str
    n_dof: int
    inflow: FloatArray | None = field(default=None, repr=False)

    @property
    def time_s(self) -> float:
        """Simulation time of the state (s)."""
        return self.integrator.t

    @property
    def q(self) -> FloatArray:
        """Generalized coordinates (n_dof,), a copy."""
        return self.integrator.vectors[0].copy()

    def state_vector(self) -> FloatArray:
        """``(q, q_dot, q_ddot, a)`` (4 n_dof,), a copy (`IntegratorSnapshot.state_vector`)."""
        return self.integrator.state_vector()

    def with_state_vector(self, z: FloatArray) -> Snapshot:
        """This snapshot with its state ``(q, q_dot, q_ddot, a)`` replaced by ``z``."""
        return dataclasses.replace(self, integrator=self.integrator.with_state_vector(z))

    def shifted(self, delta_s: float) -> Snapshot:
        """The same state ``delta_s`` (s) later: time and azimuth origin moved together, so
        the blade is at the same azimuth. For ``delta_s`` a whole number of revolutions, the
        state a periodic flight would have then (restoring it keeps a clock monotonic)."""
        psi0, t0 = self.azimuth_origin
        return dataclasses.replace(
            self,
            integrator=dataclasses.replace(self.integrator, t=self.integrator.t + delta_s),
            azimuth_origin=(psi0, t0 + delta_s),
        )


class RotorSimulation:
    """The blade-absorber rotor, stepped in azimuth (module docstring).

    Parameters
    ----------
    model : BladeModel
    azimuth_step_deg : float
        Azimuth step (deg), in (0, 30]; ``dt = dpsi / Omega``.
    time_step_s : float, optional
        A fixed time step (s) instead (required when the rotor is at rest).
    settings : StepSettings, optional
        How a step is solved (`solver.settings`); default the recommended settings.
    applied_force : callable, optional
        ``force(t, out)``: applied generalized forces (N, N m) added into ``out`` (n_dof,)
        at time t (s); e.g. the Sec. III tip shaker. Evaluated once per step (it sees the
        time only), so the compiled Newton iterations keep it.
    iterate_force : callable, optional
        ``force(t, q, q_dot, q_ddot, out)``: forces that depend on the state, called with
        every Newton iterate (e.g. a Python prototype of an aerodynamic term); the steps
        then run the Python iterations, without its derivatives in the Newton matrix
        (`solver.system`).
    initial_state : State, optional
        Start here (t, q, q_dot, q_ddot, consistent) instead of the static equilibrium at rest.

    The initial state is the static equilibrium at the model's rotor speed and zero pitch
    (``r(q, 0, 0) = 0``), at rest, t = 0, psi = 0. The flight state starts at advance ratio
    0, shaft angle 0 and the ISA sea-level density 1.225 kg/m^3.
    """

    def __init__(
        self,
        model: BladeModel,
        azimuth_step_deg: float = 1.0,
        *,
        time_step_s: float | None = None,
        settings: StepSettings | None = None,
        applied_force: AppliedForce | None = None,
        iterate_force: IterateForce | None = None,
        initial_state: State | None = None,
    ) -> None:
        if not isinstance(model, BladeModel):
            raise TypeError(f"model must be a BladeModel, got {type(model).__name__}")
        _check_step(azimuth_step_deg, time_step_s)
        self.model = model
        self.settings = settings if settings is not None else StepSettings()
        self._dpsi = math.radians(azimuth_step_deg)
        self._fixed_dt = None if time_step_s is None else float(time_step_s)
        self._system = BladeSystem(model, applied_force=applied_force, iterate_force=iterate_force)
        omega = model.rotor.rotor_speed_rad_s
        if self._fixed_dt is None and omega <= 0.0:
            raise ValueError(
                f"{model.name} is at rest (rotor speed 0): give time_step_s, or a rotor speed"
            )
        self._inputs = _initial_inputs(model)
        self._absorber_mass = model.absorber.mass_kg if model.absorber is not None else 0.0
        dt = self._dt_for(omega)
        system = self._system
        q_equilibrium, M, C, K = linearized_about_equilibrium(system)
        if initial_state is None:
            n = system.n_dof
            initial_state = State.from_arrays(0.0, q_equilibrium, np.zeros(n), np.zeros(n))
        self._r_scale = self.settings.residual_weights(system)
        self._diagonals = None
        q_scale = np.ones(system.n_dof)
        if self.settings.stop_test == "contraction":
            self._diagonals = (np.diag(M).copy(), np.diag(C).copy(), np.diag(K).copy())
            q_scale = displacement_scale(self._r_scale, self._diagonals, dt)
        self._integrator = NewmarkIntegrator(
            system,
            initial_state,
            dt,
            self.settings.newmark_params(),
            r_scale=self._r_scale,
            q_scale=q_scale,
        )
        self._loads = CompiledLoads(system)
        system.attach_loads(self._loads.packed())
        self._values = self._loads.values
        self._deflections = system.loads_deflections
        self._backup = self._integrator.scratch.vectors.copy()
        self._ia = system.dofs.absorber_index
        self._y0 = model.absorber.initial_offset_m if model.absorber is not None else 0.0
        a = model.absorber
        self._stops = (  # stroke limit (m), k_c (N/m^1.5), alpha (s/m) of the end stops
            (math.inf, 0.0, 0.0)
            if a is None
            else (model.absorber_stroke_limit_m, a.stop_stiffness_n_m1_5, a.stop_damping_s_m)
        )
        self._coupling: InflowCoupling | None = None
        if model.aerodynamics_enabled:
            steps = 2.0 * math.pi / self._dpsi
            if self._fixed_dt is not None or abs(steps - round(steps)) > 1e-9 * steps:
                raise ValueError(
                    f"{model.name} has air loads: step in azimuth, a whole number of steps per "
                    f"revolution (360 / {azimuth_step_deg} deg is not; no time_step_s)"
                )
            self._coupling = InflowCoupling(system, round(steps))
        self._sectors_per_rad = 0.0  # kept tangents by azimuth sector (air loads only)
        n_sectors = self.settings.tangents_per_revolution
        if model.aerodynamics_enabled and self.settings.newton == "reuse" and n_sectors > 0:
            self._integrator.tangent_slots = n_sectors
            self._sectors_per_rad = n_sectors / (2.0 * math.pi)

    @classmethod
    def from_preset(
        cls,
        name_or_path: str | Path,
        azimuth_step_deg: float = 1.0,
        *,
        changes: Mapping[str, Any] | None = None,
        **settings: Any,
    ) -> RotorSimulation:
        """The simulation of a preset (name or TOML path).

        ``changes`` maps preset fields by their TOML path to new values (as ``--set``, e.g.
        ``{"absorber.natural_frequency_hz": 7.07}``); the other keyword arguments are
        ``time_step_s``, ``applied_force``, ``iterate_force``, ``initial_state`` or fields of
        `StepSettings`.
        """
        model = apply_changes(load_preset(name_or_path), changes or {})
        own = {}
        for key in ("time_step_s", "applied_force", "iterate_force", "initial_state"):
            if key in settings:
                own[key] = settings.pop(key)
        return cls(model, azimuth_step_deg, settings=StepSettings(**settings), **own)

    # --- state -------------------------------------------------------------------------------
    @property
    def system(self) -> BladeSystem:
        """The assembled equations of motion (read; change inputs through :meth:`step`)."""
        return self._system

    @property
    def integrator(self) -> NewmarkIntegrator:
        """The Newmark integrator (its counters: n_steps, n_iterations, n_factorizations)."""
        return self._integrator

    @property
    def time_s(self) -> float:
        """Simulation time of the state (s)."""
        return self._integrator.state.t

    @property
    def azimuth_rad(self) -> float:
        """Blade azimuth psi of the state (rad), unwrapped (it grows by 2 pi per rev)."""
        return self._system.azimuth(self.time_s)

    @property
    def inputs(self) -> InputsInForce:
        """The inputs in force."""
        return self._inputs

    @property
    def dt(self) -> float:
        """The time step (s) of the next step at the rotor speed in force."""
        return self._integrator.dt

    @property
    def state(self) -> State:
        """The current state (t, q, q_dot, q_ddot); read-only by contract."""
        return self._integrator.state

    @property
    def inflow(self) -> InflowCoupling | None:
        """The Pitt-Peters inflow and the tip-path plane (`solver.aero.coupling`); None
        without air loads."""
        return self._coupling

    @property
    def end_stops_active(self) -> bool:
        """Whether the absorber's end stops act (`solver.terms.end_stops`): from the start
        with an absorber; `solver.flight.trim_rotor` flies its first attempt without them.
        Switching keeps the Newton tangents (they differ only on a stop, and the residual
        test decides convergence), so that a flight that never reaches the stops is the same
        to the bit with them on or off."""
        return self._system.terms.is_active("end_stops")

    @end_stops_active.setter
    def end_stops_active(self, active: bool) -> None:
        if self.model.absorber is None:
            raise ValueError(f"the model {self.model.name!r} has no absorber")
        self._system.terms.set_active("end_stops", bool(active))  # kept tangents: see above

    @property
    def steps_per_revolution(self) -> float:
        """360 deg over the azimuth step (-); NaN with a fixed time step."""
        return math.nan if self._fixed_dt is not None else 2.0 * math.pi / self._dpsi

    def snapshot(self) -> Snapshot:
        """A copy of the whole state (see :class:`Snapshot`)."""
        return Snapshot(
            integrator=self._integrator.save(),
            azimuth_origin=self._system.azimuth_origin,
            inputs=self._inputs,
            model_name=self.model.name,
            n_dof=self._system.n_dof,
            inflow=None if self._coupling is None else self._coupling.state.copy(),
        )

    def restore(self, snapshot: Snapshot) -> None:
        """Return to ``snapshot`` (of this model); then the same inputs give the same outputs
        bit for bit."""
        if not isinstance(snapshot, Snapshot):
            raise TypeError(f"expected a Snapshot, got {type(snapshot).__name__}")
        if snapshot.n_dof != self._system.n_dof or snapshot.model_name != self.model.name:
            raise ValueError(
                f"snapshot of {snapshot.model_name!r} ({snapshot.n_dof} DOF) does not fit "
                f"{self.model.name!r} ({self._system.n_dof} DOF)"
            )
        coupling = self._coupling
        if (snapshot.inflow is None) != (coupling is None) or (
            coupling is not None
            and snapshot.inflow is not None
            and snapshot.inflow.shape != coupling.state.shape
        ):
            raise ValueError(
                f"snapshot's inflow state does not fit {self.model.name!r} at this azimuth step"
            )
        self._apply(snapshot.inputs, None)
        self._system.set_azimuth_origin(*snapshot.azimuth_origin)
        self._integrator.load(snapshot.integrator)
        if coupling is not None and snapshot.inflow is not None:
            coupling.state[:] = snapshot.inflow
            coupling.write_inputs()

    def set_state(self, state: State) -> None:
        """Continue from ``state`` (t in s, q, q_dot, q_ddot; copied, q_ddot consistent with
        the equations of motion), the inputs in force and the azimuth line psi(t) kept: e.g.
        a periodic state found by shooting."""
        if not isinstance(state, State):
            raise TypeError(f"expected a State, got {type(state).__name__}")
        for name in ("q", "q_dot", "q_ddot"):
            a = getattr(state, name)
            if a.shape != (self._system.n_dof,) or not np.all(np.isfinite(a)):
                raise ValueError(f"state.{name} must be finite, shape ({self._system.n_dof},)")
        self._integrator.reset(state)

    # --- stepping ----------------------------------------------------------------------------
    def step(
        self, inputs: Inputs = NO_CHANGE, out: Outputs | None = None, *, substeps: int = 1
    ) -> Outputs:
        """Advance one azimuth step with ``inputs`` (fields left out keep their values).

        Returns the outputs at the step's end; with ``out`` (a previous result), they are
        written into it and it is returned (no allocation).

        ``substeps`` > 1 (at most `MAX_SUBSTEPS`) integrates the step as that many Newmark
        steps of ``dt / substeps``, the inflow coupling advanced once at the end (it holds
        the inflow through the step, as it does for every step): the retry of a step that
        failed. The next step is back at ``dt``.

        Raises
        ------
        InputError
            An input out of range or not fitting the model; nothing changed.
        StepFailedError
            The step failed; the state (and the inputs in force) are as before.
        """
        if isinstance(substeps, bool) or not isinstance(substeps, int):
            raise TypeError(f"substeps must be an integer, got {substeps!r}")
        if not 1 <= substeps <= MAX_SUBSTEPS:
            raise ValueError(f"substeps must be in [1, {MAX_SUBSTEPS}], got {substeps}")
        before = self._inputs
        if inputs is not NO_CHANGE:
            if not isinstance(inputs, Inputs):
                raise TypeError(f"inputs must be Inputs, got {type(inputs).__name__}")
            resolved = self._resolve(inputs)
            if resolved != before:
                origin = self._system.azimuth_origin
                self._apply(resolved, self.time_s)
                try:
                    return self._advance(out, substeps)
                except StepFailedError:
                    self._apply(before, None)
                    self._system.set_azimuth_origin(*origin)
                    raise
        return self._advance(out, substeps)

    def outputs(self, out: Outputs | None = None) -> Outputs:
        """The outputs of the current state (e.g. the initial one) with the inputs in force."""
        st = self._integrator.state
        if not self._evaluate_loads(st.t, st.q, out):
            raise StepFailedError(st.t, 0, math.nan, "the state is not finite")
        return self._fill(out, st.t, 0)

    def run(
        self,
        n_steps: int,
        inputs: Inputs | Callable[[int], Inputs] = NO_CHANGE,
        callback: Callable[[Outputs], None] | None = None,
    ) -> Outputs:
        """Take ``n_steps`` steps; ``inputs`` fixed or ``inputs(k)`` for step k (0-based);
        ``callback(outputs)`` after each step (the object is reused: copy what you
        keep). Returns the last outputs."""
        if isinstance(n_steps, bool) or not isinstance(n_steps, int) or n_steps < 1:
            raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
        out: Outputs | None = None
        for k in range(n_steps):
            given = inputs(k) if callable(inputs) else inputs
            out = self.step(given, out)
            if callback is not None:
                callback(out)
        assert out is not None
        return out

    def trim(self, flight: Flight | None = None, **options: Any) -> TrimmedRotor:
        """Trim to ``flight`` (default the model's ``[flight]``: the paper's baseline) and
        fly on until the loads are periodic (`solver.flight.trim_rotor`: options
        ``initial_controls_rad``, ``max_revolutions``, ``periodic_rtol``, ``progress``).
        Needs the air loads on; leaves the simulation trimmed (see :meth:`snapshot`)."""
        return trim_rotor(self, flight, **options)

    # --- internals ---------------------------------------------------------------------------
    def _advance(self, out: Outputs | None, substeps: int = 1) -> Outputs:
        if substeps == 1:
            st = self._integrate(out)
        else:
            start = self.snapshot()
            ig = self._integrator
            dt = ig.dt
            self._set_time_step(dt / substeps)
            try:
                for _ in range(substeps):
                    st = self._integrate(out)
            except StepFailedError:
                self.restore(start)  # also dt
                raise
            self._set_time_step(dt)
        if self._coupling is not None:
            self._coupling.advance(st.q, self._system.loads_deflections)
        return self._fill(out, st.t, self._integrator.last_iterations)

    def _integrate(self, out: Outputs | None) -> State:
        """One Newmark step of ``dt`` with the loads evaluated at its end; raises
        StepFailedError with the state as before."""
        ig, system = self._integrator, self._system
        compiled = ig.next_step_compiled  # then a non-finite state is never committed
        if not compiled:
            np.copyto(self._backup, ig.scratch.vectors)
        system.loads_deflections = self._deflections if out is None else out.deflections
        if self._sectors_per_rad:  # the azimuth sector of t_{n+1}
            psi = system.azimuth(ig.state.t + ig.dt) % (2.0 * math.pi)
            ig.tangent_slot = int(psi * self._sectors_per_rad) % ig.tangent_slots
        try:
            st = ig.step()
        except NewmarkConvergenceError as error:
            raise StepFailedError(
                error.t, error.iterations, error.residual_norm, "no Newton convergence"
            ) from error
        # the compiled iterations evaluated the loads before committing; the Python ones not
        if not ig.last_step_compiled and not self._evaluate_loads(st.t, st.q, out):
            if compiled:  # pragma: no cover - the compiled iterations evaluate the loads
                raise AssertionError("a compiled step committed without its loads")
            t1 = st.t
            np.copyto(ig.scratch.vectors, self._backup)
            st.t = t1 - ig.dt
            ig.invalidate_tangent()
            raise StepFailedError(t1, ig.last_iterations, math.nan, "non-finite state")
        return st

    def _evaluate_loads(self, t: float, q: FloatArray, out: Outputs | None) -> bool:
        """Loads into ``_values``, deflections into ``out.deflections`` (or ``_deflections``)."""
        deflections = self._deflections if out is None else out.deflections
        return self._loads.evaluate(q, self._system.pitch(t)[0], deflections)

    def _fill(self, out: Outputs | None, t: float, iterations: int) -> Outputs:
        v = self._values.tolist()
        inp = self._inputs
        st = self._integrator.state
        psi = self._system.azimuth(t) % (2.0 * math.pi)
        ia = self._ia
        if ia >= 0:
            stroke, velocity = float(st.q[ia]), float(st.q_dot[ia])
            position = self._y0 + stroke
            limit, k_c, alpha = self._stops
            on_stop = abs(stroke) > limit
            stop_force = (
                -end_stops.contact(stroke, velocity, limit, k_c, alpha)[0]
                if on_stop and self.end_stops_active
                else 0.0
            )
        else:
            stroke = velocity = position = stop_force = math.nan
            on_stop = False
        if out is None:
            d = self._deflections.copy()
            result = Outputs(
                t, psi, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9],
                v[10], v[11], v[12], stroke, velocity, position,
                inp.absorber_stiffness_n_m, inp.absorber_damping_ratio,
                self._loads.span_station_m, d[0], d[1], d[2], d[3], d, iterations, inp,
            )  # fmt: skip
            if self._coupling is not None:
                result.thrust_coefficient, result.inflow_states = self._coupling.outputs()
            result.stop_force_n, result.on_stop = stop_force, on_stop
            return result
        out.time_s, out.azimuth_rad = t, psi
        (
            out.root_lag_moment_blade_nm, out.root_flap_moment_blade_nm,
            out.root_torsion_moment_blade_nm, out.root_lag_moment_hub_nm,
            out.root_flap_moment_hub_nm, out.root_torsion_moment_hub_nm, out.tip_lag_moment_nm,
            out.root_axial_force_n, out.root_lag_shear_n, out.root_flap_shear_n,
            out.root_radial_force_hub_n, out.root_inplane_force_hub_n,
            out.root_vertical_force_hub_n,
        ) = v  # fmt: skip
        out.stroke_m, out.velocity_m_s, out.chordwise_position_m = stroke, velocity, position
        out.stop_force_n, out.on_stop = stop_force, on_stop
        out.newton_iterations = iterations
        if self._coupling is not None:
            out.thrust_coefficient, out.inflow_states = self._coupling.outputs()
        if out.inputs is not inp:
            out.spring_stiffness_n_m = inp.absorber_stiffness_n_m
            out.damping_ratio = inp.absorber_damping_ratio
            out.inputs = inp
        return out

    def _dt_for(self, omega: float) -> float:
        return self._fixed_dt if self._fixed_dt is not None else self._dpsi / omega

    def _resolve(self, inputs: Inputs) -> InputsInForce:
        """The inputs in force after ``inputs``; raises InputError (nothing changed)."""
        given = inputs.given()
        if not given:
            return self._inputs
        model = self.model
        absorber_fields = [f for f in given if f.startswith("absorber_")]
        if absorber_fields and model.absorber is None:
            name = absorber_fields[0]
            raise InputError(name, given[name], f"the model {model.name!r} has no absorber")
        if "rotor_speed_rad_s" in given:
            omega = float(given["rotor_speed_rad_s"])
            tip_speed = omega * model.rotor.radius_m
            if tip_speed >= SPEED_OF_SOUND_M_S:
                raise InputError(
                    "rotor_speed_rad_s",
                    omega,
                    f"puts the tip at {tip_speed:.0f} m/s, beyond the speed of sound",
                )
            if self._fixed_dt is None and not omega * MAX_TIME_STEP_S >= self._dpsi:
                raise InputError(
                    "rotor_speed_rad_s",
                    omega,
                    f"must give a time step of at most {MAX_TIME_STEP_S:g} s when stepping "
                    f"{math.degrees(self._dpsi):g} deg in azimuth (>= "
                    f"{self._dpsi / MAX_TIME_STEP_S:.3g} rad/s)",
                )
        new = dict(given)
        m = self._absorber_mass
        if "absorber_natural_frequency_hz" in new:
            new["absorber_stiffness_n_m"] = m * (2.0 * math.pi * new[
                "absorber_natural_frequency_hz"]) ** 2  # fmt: skip
        elif "absorber_stiffness_n_m" in new:
            new["absorber_natural_frequency_hz"] = math.sqrt(new["absorber_stiffness_n_m"] / m) / (
                2.0 * math.pi
            )
        return dataclasses.replace(self._inputs, **{k: float(v) for k, v in new.items()})

    def _apply(self, inp: InputsInForce, t: float | None) -> None:
        """Put ``inp`` into the system (and the time step); ``t`` (s) keeps the azimuth
        continuous through a rotor speed change (None: the caller sets the origin)."""
        system = self._system
        system.controls = Controls(
            inp.collective_rad, inp.lateral_cyclic_rad, inp.longitudinal_cyclic_rad
        )
        omega = inp.rotor_speed_rad_s
        if omega != system.rotor_speed_rad_s:
            if t is None:
                system.rotor_speed_rad_s = omega
            else:
                system.set_rotor_speed(omega, t)
        aero = system.aerodynamic_inputs
        if aero is not None:  # the flight state of the air loads
            aero[aerodynamics.INPUT_DENSITY] = inp.air_density_kg_m3
            aero[aerodynamics.INPUT_ADVANCE_RATIO] = inp.advance_ratio
            aero[aerodynamics.INPUT_SHAFT_ANGLE] = inp.shaft_angle_rad
        if self.model.absorber is not None:
            k = inp.absorber_stiffness_n_m
            system.absorber_stiffness_n_m = k
            system.absorber_damping_ns_m = (
                2.0 * inp.absorber_damping_ratio * math.sqrt(k * self._absorber_mass)
            )
        dt = self._dt_for(omega)
        if dt != self._integrator.dt:
            self._set_time_step(dt)
        self._inputs = inp

    def _set_time_step(self, dt: float) -> None:
        """The integrator's step (s) and the displacement scale of its stop test."""
        ig = self._integrator
        ig.dt = dt
        if self._diagonals is not None:
            ig.scratch.q_scale[:] = displacement_scale(self._r_scale, self._diagonals, dt)


def _check_step(azimuth_step_deg: float, time_step_s: float | None) -> None:
    check_real(
        azimuth_step_deg, "azimuth_step_deg", minimum=0.0, maximum=30.0, exclusive_minimum=True
    )
    if time_step_s is not None:
        check_positive(time_step_s, "time_step_s")


def _initial_inputs(model: BladeModel) -> InputsInForce:
    absorber = model.absorber
    return InputsInForce(
        collective_rad=0.0,
        lateral_cyclic_rad=0.0,
        longitudinal_cyclic_rad=0.0,
        rotor_speed_rad_s=model.rotor.rotor_speed_rad_s,
        advance_ratio=0.0,
        shaft_angle_rad=0.0,
        air_density_kg_m3=1.225,
        absorber_natural_frequency_hz=math.nan
        if absorber is None
        else absorber.natural_frequency_hz,
        absorber_stiffness_n_m=math.nan if absorber is None else absorber.stiffness_n_m,
        absorber_damping_ratio=math.nan if absorber is None else absorber.damping_ratio,
    )
