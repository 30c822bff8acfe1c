"""A finite, in-range command the rotor cannot fly never breaks the session (issue 16).

`rotor_sim_node.flight_session.FlightSession` (no ROS: what the node and the resimulation
drive) from the trimmed 1/rev absorber rotor at 4 deg steps. Each of a thrust target far out of
reach (C_T 0.05), a shaft tilted 40 deg aft, mu 0.45 at C_T 0.012 and an absorber retuned to
5.2 Hz (below the rotor speed's 5 Hz plus its margin: a static runaway of the chordwise mass)
ends in a return to the last good flight, counted and said; the baseline flight state then
trims as before. Reference: the session's own first trim, its 1/rev root lag moment within 2 %
(two trims of one flight state differ by up to about 1 % while trims stop before the lag
transient has rung out: issue 16's first item).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest
from rotor_sim_msgs.msg import AbsorberCommand, FlightState

from rotor_sim_node.flight_session import FlightSession
from solver.overrides import apply_changes
from solver.params import load_preset

STEP_DEG = 4.0
STEPS = round(360.0 / STEP_DEG)


@pytest.fixture(scope="module")
def model():
    return apply_changes(load_preset("stiff-inplane-1rev-absorber"), {"aerodynamics.enabled": True})


def _flight(model, mu: float = 0.15, ct: float = 0.006, shaft_deg: float = -1.0) -> FlightState:
    return FlightState(
        advance_ratio=mu, thrust_coefficient_target=ct, shaft_angle_rad=math.radians(shaft_deg),
        rotor_speed_rad_s=model.rotor.rotor_speed_rad_s, air_density_kg_m3=1.225,
        trim_enabled=True,
    )  # fmt: skip


def _one_per_rev(session: FlightSession, revolutions: int) -> tuple[float, list[Any]]:
    """Fly; the last revolution's 1/rev root lag moment (hub, N m) and the step results that
    were not plain steps."""
    unusual, summary = [], None
    for _ in range(revolutions * STEPS):
        result = session.step()
        if result.out is None or result.problem:
            unusual.append(result)
        summary = result.summary or summary
    assert summary is not None
    return float(
        summary.harmonics.amplitude[1, summary.channels.index("root_lag_moment_hub_nm")]
    ), unusual


@pytest.mark.slow
@pytest.mark.parametrize(
    ("case", "topic", "message"),
    [
        ("C_T 0.05", "flight_state", {"ct": 0.05}),
        ("shaft 40 deg", "flight_state", {"shaft_deg": 40.0}),
        ("mu 0.45 at C_T 0.012", "flight_state", {"mu": 0.45, "ct": 0.012}),
        ("absorber 5.2 Hz", "absorber_command", {"natural_frequency_hz": 5.2}),
    ],
)
def test_a_command_the_rotor_cannot_fly_returns_to_the_last_good_flight(
    model, case: str, topic: str, message: dict[str, float]
) -> None:
    session = FlightSession(model, STEP_DEG, "trim")
    assert session.trim(model.flight).converged
    before, unusual = _one_per_rev(session, 2)
    assert unusual == []
    controls = (session.sim.inputs.collective_rad, session.sim.inputs.longitudinal_cyclic_rad)
    tuning = session.sim.inputs.absorber_natural_frequency_hz
    start_time = session.sim.time_s
    if topic == "flight_state":
        assert session.take(topic, _flight(model, **message)) == ""
        result = session.run_requested_trim(lambda _: None)
        assert result is not None and not result.converged, case
        unusual = []
    else:
        command = AbsorberCommand(tuning_mode=0, damping_ratio=0.01, **message)
        assert session.take(topic, command) == ""
        _, unusual = _one_per_rev(session, 6)
    c = session.counters
    assert c.recoveries == 1, (case, c.last_recovery)
    assert (
        "returned to the flight of t = " in c.last_recovery
        and "holding its controls" in c.last_recovery
    )
    if topic == "absorber_command":
        [event] = [r for r in unusual if r.recovered]
        assert "absorber" in event.problem and event.out is None
    # the flight returned to: its controls and tuning, the clock on, the targets the baseline's
    inputs = session.sim.inputs
    assert (inputs.collective_rad, inputs.longitudinal_cyclic_rad) == controls
    assert inputs.absorber_natural_frequency_hz == tuning
    assert session.sim.time_s > start_time
    assert session.flight == model.flight
    held, unusual = _one_per_rev(session, 2)
    # the same flight a few revolutions on (a trimmed flight repeats to about 1e-4 a revolution)
    assert unusual == [] and held == pytest.approx(before, rel=1e-3)
    # and the baseline flight state trims as before
    assert session.take("flight_state", _flight(model)) == ""
    again = session.run_requested_trim(lambda _: None)
    assert again is not None and again.converged
    after, unusual = _one_per_rev(session, 2)
    assert unusual == [] and after == pytest.approx(before, rel=0.02)


@pytest.mark.slow
def test_a_flight_that_runs_away_again_steps_back_to_the_one_before(model) -> None:
    """A good flight taken with the 5.2 Hz absorber already in force (its divergence not yet
    shown; forced here by keeping it by hand): the first return goes there and the absorber
    runs away again; the second return, with no good flight kept in between, steps back to
    the trimmed one, the 6.6 Hz tuning in force, and the flight holds."""
    session = FlightSession(model, STEP_DEG, "trim")
    assert session.trim(model.flight).converged
    tuning = session.sim.inputs.absorber_natural_frequency_hz
    command = AbsorberCommand(tuning_mode=0, natural_frequency_hz=5.2, damping_ratio=0.01)
    assert session.take("absorber_command", command) == ""
    session.step()
    session._keep_good()  # as a slowly diverging revolution could make it
    returns = []
    for _ in range(20 * STEPS):
        result = session.step()
        if result.recovered:
            returns.append(session.sim.inputs.absorber_natural_frequency_hz)
        if len(returns) == 2:
            break
    assert returns == [5.2, tuning], returns
    _, unusual = _one_per_rev(session, 3)
    assert not any(r.recovered for r in unusual)
    assert session.sim.inputs.absorber_natural_frequency_hz == tuning


def test_a_flight_state_the_step_refuses_takes_its_trim_request_with_it(model) -> None:
    """Found by the node's fuzzing in air: a FlightState with ``trim_enabled`` and a rotor
    speed of 0 (taken at reception, refused at the step: no finite time step) still had its
    trim run, at its own flight condition (hover, C_T 0, rho 0.001) from the trimmed state,
    and that trim divided by zero in the inflow (upward flow through the disk: fixed in
    `solver.aero.inflow.wake_skew_angle`). Now the refusal drops the request: no trim runs,
    the flight condition in force is the trimmed one, the refusal is counted."""
    session = FlightSession(model, STEP_DEG, "trim")
    assert session.trim(session.flight).converged
    before = session.sim.inputs
    message = FlightState(
        advance_ratio=0.0, shaft_angle_rad=0.0, rotor_speed_rad_s=0.0, air_density_kg_m3=0.001,
        trim_enabled=True, thrust_coefficient_target=0.0,
    )  # fmt: skip
    assert session.take("flight_state", message) == ""  # in range at reception
    steps: list[Any] = []
    assert session.run_requested_trim(steps.append) is None
    assert [r.out for r in steps] == [None] and "rotor_speed_rad_s" in steps[0].problem
    assert session.counters.rejected["flight_state"] == 1
    now = session.sim.inputs
    assert (now.advance_ratio, now.air_density_kg_m3, now.rotor_speed_rad_s) == (
        before.advance_ratio,
        before.air_density_kg_m3,
        before.rotor_speed_rad_s,
    )
    # the same flight condition at the rotor speed in force: the trim runs, and returns
    message.rotor_speed_rad_s = model.rotor.rotor_speed_rad_s
    assert session.take("flight_state", message) == ""
    result = session.run_requested_trim(steps.append)
    assert result is not None and result.summary is not None


def test_a_trim_on_target_but_still_settling_flies_on(model, monkeypatch) -> None:
    """A trim whose revolutions ran out on target but before the response was periodic (seen
    from a disturbed state: a torsion transient the fuzzing in air excited) keeps its
    controls and flies on, not kept as a good flight yet; one off target returns to the last
    good flight. The trim's own verdicts are `trim_rotor`'s (``on_target``)."""
    session = FlightSession(model, STEP_DEG, "trim")
    trimmed = session.trim(session.flight)
    assert trimmed.converged and trimmed.on_target
    settling = dataclasses.replace(trimmed, converged=False, on_target=True, message="settling")
    monkeypatch.setattr(session.sim, "trim", lambda flight, progress=None: settling)
    recoveries = session.counters.recoveries
    session.trim(session.flight)
    assert session.counters.recoveries == recoveries
    assert session.trim_outcome(settling)[1].startswith("on target, not yet periodic")
    off = dataclasses.replace(settling, on_target=False, message="out of reach")
    monkeypatch.setattr(session.sim, "trim", lambda flight, progress=None: off)
    session.trim(session.flight)
    assert session.counters.recoveries == recoveries + 1


def test_absorber_state_and_the_revolution_say_when_the_absorber_is_on_a_stop() -> None:
    """A soft absorber (4 Hz, below the rotor speed) in a 1 cm cavity rests on its forward
    stop (tests/solver/test_end_stops.py): each step's AbsorberState carries the stops' force
    and ``on_stop`` as the outputs give them, and a revolution on the stop is a fraction 1 of
    it (``last_on_stop_fraction``, /diagnostics' ``absorber_on_stop_fraction``); the preset's
    absorber in its default cavity, 0."""
    from rotor_sim_msgs.msg import AbsorberState

    from rotor_sim_node import conversions as cv

    preset = load_preset("stiff-inplane-1rev-absorber")
    assert preset.absorber is not None
    soft = dataclasses.replace(
        preset.absorber, natural_frequency_hz=4.0, initial_offset_m=0.05, stroke_limit_m=0.01
    )
    for absorber, fraction in ((soft, 1.0), (preset.absorber, 0.0)):
        session = FlightSession(preset.with_changes(absorber=absorber), STEP_DEG, "external")
        assert math.isnan(session.last_on_stop_fraction)
        for _ in range(STEPS):
            result = session.step()
            assert result.out is not None
            msg = cv.fill_absorber_state(AbsorberState(), result.out)
            assert (msg.stop_force_n, msg.on_stop) == (result.out.stop_force_n, result.out.on_stop)
            assert msg.on_stop == (fraction == 1.0)
        assert session.last_on_stop_fraction == fraction
