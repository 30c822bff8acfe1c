"""Messages to solver inputs and solver outputs to messages: the node's only translation layer.

No physics here: inputs are validated by :class:`solver.simulation.Inputs` (an ``InputError``
names the field), outputs are copied from :class:`solver.simulation.Outputs` field by field
(the message fields carry the same names; ``geometry_msgs/WrenchStamped`` takes the solver's
hub-frame root force and moments).
"""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np

from solver.loads import LOAD_NAMES
from solver.params import Flight
from solver.simulation import InputError, Inputs, Outputs

BLADE_FRAME = "blade"
HUB_FRAME = "hub"
TUNE_BY_FREQUENCY = 0
TUNE_BY_STIFFNESS = 1


def set_stamp(header: Any, time_s: float) -> None:
    """``header.stamp`` := the simulation time ``time_s`` (s), to the nanosecond."""
    sec, nanosec = divmod(round(time_s * 1e9), 1_000_000_000)
    header.stamp.sec = int(sec)
    header.stamp.nanosec = int(nanosec)


def stamp_seconds(header: Any) -> float:
    """The stamp of ``header`` in seconds."""
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


def _doubles(values: np.ndarray) -> array.array:
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


# --- inputs ----------------------------------------------------------------------------------
def pitch_inputs(msg: Any) -> Inputs:
    """PitchControl -> Inputs (the three controls); raises InputError."""
    return Inputs(
        collective_rad=msg.collective_rad,
        lateral_cyclic_rad=msg.lateral_cyclic_rad,
        longitudinal_cyclic_rad=msg.longitudinal_cyclic_rad,
    )


def flight_inputs(msg: Any) -> Inputs:
    """FlightState -> Inputs (advance ratio, shaft angle, rotor speed, density); raises
    InputError. The rotor speed's tip-speed limit is checked by the simulation at the step."""
    return Inputs(
        advance_ratio=msg.advance_ratio,
        shaft_angle_rad=msg.shaft_angle_rad,
        rotor_speed_rad_s=msg.rotor_speed_rad_s,
        air_density_kg_m3=msg.air_density_kg_m3,
    )


def flight_targets(msg: Any) -> Flight:
    """FlightState -> the `Flight` a trim flies to; raises InputError naming the field."""
    try:
        return Flight(
            advance_ratio=msg.advance_ratio,
            thrust_coefficient=msg.thrust_coefficient_target,
            beta_1c_rad=msg.beta_1c_target_rad,
            beta_1s_rad=msg.beta_1s_target_rad,
            shaft_angle_rad=msg.shaft_angle_rad,
            air_density_kg_m3=msg.air_density_kg_m3,
        )
    except ValueError as error:  # ParameterError("name: reason, got value")
        name, _, rest = str(error).partition(":")
        names = {
            "thrust_coefficient": "thrust_coefficient_target",
            "beta_1c_rad": "beta_1c_target_rad",
            "beta_1s_rad": "beta_1s_target_rad",
        }
        field = names.get(name, name)
        reason = rest.rsplit(", got", 1)[0].strip()
        raise InputError(field, getattr(msg, field, None), reason) from None


def absorber_inputs(msg: Any) -> Inputs:
    """AbsorberCommand -> Inputs (frequency or stiffness by ``tuning_mode``, damping ratio);
    raises InputError."""
    mode = int(msg.tuning_mode)
    if mode == TUNE_BY_FREQUENCY:
        return Inputs(
            absorber_natural_frequency_hz=msg.natural_frequency_hz,
            absorber_damping_ratio=msg.damping_ratio,
        )
    if mode == TUNE_BY_STIFFNESS:
        return Inputs(
            absorber_stiffness_n_m=msg.stiffness_n_m, absorber_damping_ratio=msg.damping_ratio
        )
    raise InputError("tuning_mode", mode, "must be TUNE_BY_FREQUENCY (0) or TUNE_BY_STIFFNESS (1)")


# --- outputs ---------------------------------------------------------------------------------
_LOAD_FIELDS = LOAD_NAMES  # the fields of RotorLoads.msg and of Outputs alike


def fill_rotor_loads(msg: Any, out: Outputs) -> Any:
    set_stamp(msg.header, out.time_s)
    msg.header.frame_id = BLADE_FRAME
    msg.azimuth_rad = out.azimuth_rad
    for name in _LOAD_FIELDS:
        setattr(msg, name, getattr(out, name))
    return msg


def fill_absorber_state(msg: Any, out: Outputs) -> Any:
    set_stamp(msg.header, out.time_s)
    msg.header.frame_id = BLADE_FRAME
    msg.azimuth_rad = out.azimuth_rad
    msg.stroke_m = out.stroke_m
    msg.velocity_m_s = out.velocity_m_s
    msg.chordwise_position_m = out.chordwise_position_m
    msg.spring_stiffness_n_m = out.spring_stiffness_n_m
    msg.damping_ratio = out.damping_ratio
    msg.stop_force_n = out.stop_force_n
    msg.on_stop = bool(out.on_stop)
    return msg


def fill_blade_deflection(msg: Any, out: Outputs) -> Any:
    set_stamp(msg.header, out.time_s)
    msg.header.frame_id = BLADE_FRAME
    msg.azimuth_rad = out.azimuth_rad
    msg.span_station_m = _doubles(out.span_station_m)
    msg.axial_m = _doubles(out.axial_m)
    msg.lag_m = _doubles(out.lag_m)
    msg.flap_m = _doubles(out.flap_m)
    msg.torsion_rad = _doubles(out.torsion_rad)
    return msg


def fill_root_wrench(msg: Any, out: Outputs) -> Any:
    """WrenchStamped in the hub frame (x radial out, y along the rotation, z up): the torque
    is RotorLoads' hub-frame moment vector (torsion about +x, flap about -y, lag about +z),
    the force the solver's root force in the hub frame (radial, in-plane, vertical)."""
    set_stamp(msg.header, out.time_s)
    msg.header.frame_id = HUB_FRAME
    force = msg.wrench.force
    force.x, force.y = out.root_radial_force_hub_n, out.root_inplane_force_hub_n
    force.z = out.root_vertical_force_hub_n
    msg.wrench.torque.x = out.root_torsion_moment_hub_nm
    msg.wrench.torque.y = -out.root_flap_moment_hub_nm
    msg.wrench.torque.z = out.root_lag_moment_hub_nm
    return msg


HARMONIC_CHANNELS = (
    "root_lag_moment_blade_nm",
    "root_flap_moment_blade_nm",
    "root_torsion_moment_blade_nm",
)
"""The channels of LoadHarmonics (blade frame, as the message says)."""


def fill_load_harmonics(msg: Any, summary: Any) -> Any:
    """LoadHarmonics from a `solver.revolution.RevolutionSummary` of `HARMONIC_CHANNELS`."""
    set_stamp(msg.header, summary.end_time_s)
    msg.header.frame_id = BLADE_FRAME
    msg.revolution = int(summary.revolution)
    msg.rotor_speed_rad_s = float(summary.rotor_speed_rad_s)
    for prefix, channel in zip(
        ("root_lag", "root_flap", "root_torsion"), HARMONIC_CHANNELS, strict=True
    ):
        data = summary.of(channel)
        setattr(msg, f"{prefix}_mean_nm", float(data["mean"]))
        setattr(msg, f"{prefix}_amplitude_nm", [float(v) for v in data["amplitude"]])
        setattr(msg, f"{prefix}_phase_rad", [float(v) for v in data["phase_rad"]])
    return msg


def fill_trim_state(
    msg: Any,
    time_s: float,
    controls_rad: tuple[float, float, float],
    measured: tuple[float, float, float],
    flight: Flight,
    solidity: float,
    iteration: int,
    converged: bool,
    status: str,
) -> Any:
    """TrimState: controls (rad), measured ``(C_T, beta_1c, beta_1s)`` against the targets of
    ``flight``; the residual norm with C_T scaled by 1 / ``solidity``; ``status`` in words."""
    set_stamp(msg.header, time_s)
    msg.collective_rad, msg.lateral_cyclic_rad, msg.longitudinal_cyclic_rad = (
        float(v) for v in controls_rad
    )
    c_t, b1c, b1s = (float(v) for v in measured)
    msg.thrust_coefficient, msg.beta_1c_rad, msg.beta_1s_rad = c_t, b1c, b1s
    msg.thrust_coefficient_target = flight.thrust_coefficient
    msg.beta_1c_target_rad = flight.beta_1c_rad
    msg.beta_1s_target_rad = flight.beta_1s_rad
    msg.residual_norm = math.sqrt(
        ((c_t - flight.thrust_coefficient) / solidity) ** 2
        + (b1c - flight.beta_1c_rad) ** 2
        + (b1s - flight.beta_1s_rad) ** 2
    )
    msg.iteration = int(iteration)
    msg.converged = bool(converged)
    msg.status = status
    return msg


class OutputMessages:
    """The node's output messages, one reused object per topic, filled from a session's
    results: what the node publishes and what ``replay --resimulate`` compares with a
    recording come from here alike. Topic keys are the node's relative names; ``clock`` is
    published as ``/clock``."""

    def __init__(self, has_absorber: bool, solidity: float) -> None:
        from geometry_msgs.msg import WrenchStamped
        from rosgraph_msgs.msg import Clock
        from rotor_sim_msgs.msg import (
            AbsorberState,
            BladeDeflection,
            LoadHarmonics,
            RotorLoads,
            TrimState,
        )

        self.has_absorber = has_absorber
        self.solidity = solidity
        self.rotor_loads = RotorLoads()
        self.absorber_state = AbsorberState()
        self.blade_deflection = BladeDeflection()
        self.root_wrench = WrenchStamped()
        self.clock = Clock()
        self.load_harmonics = LoadHarmonics()
        self.trim_state = TrimState()

    def per_step(self, out: Outputs) -> list[tuple[str, Any]]:
        """The per-step topics of ``out``."""
        messages = [("rotor_loads", fill_rotor_loads(self.rotor_loads, out))]
        if self.has_absorber:
            messages.append(("absorber_state", fill_absorber_state(self.absorber_state, out)))
        messages.append(("blade_deflection", fill_blade_deflection(self.blade_deflection, out)))
        messages.append(("root_wrench", fill_root_wrench(self.root_wrench, out)))
        sec, nanosec = divmod(round(out.time_s * 1e9), 1_000_000_000)
        self.clock.clock.sec, self.clock.clock.nanosec = int(sec), int(nanosec)
        messages.append(("clock", self.clock))
        return messages

    def harmonics(self, summary: Any) -> Any:
        """LoadHarmonics of a completed revolution (stamped at its end)."""
        return fill_load_harmonics(self.load_harmonics, summary)

    def trim_progress(self, time_s: float, progress: Any, targets: Flight) -> Any:
        """TrimState of a trim revolution (`solver.flight.TrimProgress`, degrees inside)."""
        c0, c1, c2 = (math.radians(v) for v in progress.controls_deg)
        controls = (c0, c1, c2)
        measured = (
            progress.thrust_coefficient,
            math.radians(progress.beta_1c_deg),
            math.radians(progress.beta_1s_deg),
        )
        return fill_trim_state(
            self.trim_state, time_s, controls, measured, targets, self.solidity,
            progress.revolution, False, "trimming",
        )  # fmt: skip

    def trim_result(
        self,
        time_s: float,
        result: Any,
        targets: Flight,
        controls_rad: tuple[float, float, float],
        status: str,
    ) -> Any:
        """The final TrimState of a `solver.flight.TrimmedRotor`: the controls then in force
        (the trim's, or those of the flight returned to) and the status
        (`FlightSession.trim_outcome`)."""
        t = result.trim
        return fill_trim_state(
            self.trim_state, time_s, controls_rad, t.measured, targets, self.solidity,
            t.revolutions, result.converged, status,
        )  # fmt: skip

    def returned(
        self, time_s: float, controls_rad: tuple[float, float, float], targets: Flight, why: str
    ) -> Any:
        """TrimState of a return to the last good flight (`FlightSession.recover`): the held
        controls, nothing measured yet (NaN)."""
        nan = (math.nan, math.nan, math.nan)
        return fill_trim_state(
            self.trim_state, time_s, controls_rad, nan, targets, self.solidity, 0, False,
            f"returned: {why}",
        )  # fmt: skip
