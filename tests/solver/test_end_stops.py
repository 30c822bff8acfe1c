"""The absorber's end stops (`solver.terms.end_stops`) and the stroke limit of its cavity.

The bounce model: the uniform blade, hinges locked, the absorber (6 kg) at the clamped root
(station 0, where every beam DOF is zero: the mass alone on a fixed guide, no rotation), its
spring at 1e-3 Hz (k_a = 2.4e-4 N/m, negligible), a 5 cm stroke limit, launched from the
forward stop at v = 1 m/s into it. Hertz's impact of a mass on ``F = k_c d^(3/2)`` (alpha =
0): maximum penetration ``d_max = (5 m v^2 / (4 k_c))^(2/5)`` = 2.689 mm and contact time
``t_c = 2.9432 d_max / v`` = 7.915 ms at the default k_c = 2e7 N/m^1.5. Tolerance: average
acceleration lengthens a period by ``(omega dt)^2 / 12``, here with ``omega = pi / t_c`` (the
contact is half an oscillation), 0.41 % at dt = 0.556 ms (1 deg at 300 rpm, 14 steps of
contact); asserted within twice that, 0.81 % (measured: d_max -0.39 %, t_c +0.49 %), and
second order (each halving of dt cuts both errors by 3x-5x, measured 3.8x-3.9x). d_max is the
vertex of the parabola through the largest sample and its neighbours, t_c the exit crossing
of the stop interpolated linearly (the entry is at t = 0).

Energy (alpha = 0): ``E = m v^2 / 2 + k_a y^2 / 2 + 2/5 k_c d^(5/2)``. Average acceleration
conserves it exactly for a linear force; for this one its error is the trapezoidal rule's
on the contact force along each step, second order in dt: asserted below 2 % of E0 during
the bounce at dt = 0.556 ms (measured 0.97 %) and falling 3x-5x per halving of dt (measured
3.8x), and the rebound speed within 0.41 % (the period bound above) of v (measured 0.10 %).

Restitution (alpha > 0): the first integral of ``m v dv/dd = -k_c d^(3/2) (1 + chi v)``,
``chi = 3/2 alpha``, over the bounce (the integral of d^(3/2) over it is zero) gives the exact
rebound speed v_o of this model: ``chi v - ln(1 + chi v) = -chi v_o - ln(1 - chi v_o)``;
to first order ``e = v_o / v = 1 - alpha v`` (Hunt and Crossley's). Measured e at dt =
0.139 ms (58 steps of contact) against the exact one within the period bound there,
(omega dt)^2 / 12 = 2.5e-4 (measured 6e-5 and 1.7e-4 at alpha v = 0.1 and 0.3), and against
1 - alpha v within (alpha v)^2 (its next order; measured 0.91 and 0.76 (alpha v)^2).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import brentq

from solver.commands import trim_command
from solver.flight import _Track, response_trend, unperiodic_cause
from solver.newmark import NewmarkIntegrator, NewmarkParams, State
from solver.overrides import apply_changes, model_to_dict
from solver.params import (
    STOP_STIFFNESS_N_M1_5,
    Absorber,
    ParameterError,
    StructuralDamping,
    load_preset,
    model_from_dict,
)
from solver.simulation import RotorSimulation
from solver.system import BladeSystem
from solver.terms import end_stops

M_A = 6.0  # kg
LIMIT = 0.05  # m
V = 1.0  # m/s
DT_1DEG = math.radians(1.0) / (300.0 * math.pi / 30.0)  # s, 1 deg at 300 rpm: 0.556 ms


def _hertz() -> tuple[float, float]:
    """(d_max (m), t_c (s)) of Hertz's impact at V on k_c d^(3/2)."""
    d_max = (5.0 * M_A * V**2 / (4.0 * STOP_STIFFNESS_N_M1_5)) ** 0.4
    return d_max, 2.9432 * d_max / V


def _bound(dt: float) -> float:
    """Average acceleration's period lengthening (omega dt)^2 / 12, omega = pi / t_c."""
    return (math.pi / _hertz()[1] * dt) ** 2 / 12.0


def _bounce(alpha: float, dt: float) -> tuple[float, float, float, float]:
    """The bounce model (module docstring) from the forward stop at V: (d_max (m), t_c (s),
    rebound speed (m/s), max |E - E0| / E0 over the contact)."""
    absorber = Absorber(M_A, 1e-3, 0.0, 0.0, stroke_limit_m=LIMIT, stop_damping_s_m=alpha)
    model = load_preset("uniform-blade").with_changes(
        damping=StructuralDamping(), n_elements=2, absorber=absorber
    )
    system = BladeSystem(model)
    n, ia = system.n_dof, system.dofs.absorber_index
    q, qd = np.zeros(n), np.zeros(n)
    q[ia], qd[ia] = LIMIT, V
    r, M = np.zeros(n), np.zeros((n, n))
    system.evaluate(0.0, q, qd, np.zeros(n), r, M, np.zeros((n, n)), np.zeros((n, n)))
    state = State.from_arrays(0.0, q, qd, np.linalg.solve(M, -r))
    integ = NewmarkIntegrator(system, state, dt, NewmarkParams(tol_residual=1e-10, max_iter=30))
    k_a = system.absorber_stiffness_n_m

    def energy(y: float, y_dot: float) -> float:
        d = max(abs(y) - LIMIT, 0.0)
        return 0.5 * M_A * y_dot**2 + 0.5 * k_a * y**2 + 0.4 * STOP_STIFFNESS_N_M1_5 * d**2.5

    e0 = energy(LIMIT, V)
    t, d, v = [0.0], [0.0], [V]
    worst = 0.0
    while d[-1] >= 0.0:
        st = integ.step()
        t.append(st.t)
        d.append(float(st.q[ia]) - LIMIT)
        v.append(float(st.q_dot[ia]))
        worst = max(worst, abs(energy(st.q[ia], st.q_dot[ia]) - e0))
        assert len(t) < 10_000
    k = int(np.argmax(d))
    a, b, c = d[k - 1], d[k], d[k + 1]
    d_max = b + (a - c) ** 2 / (8.0 * (2.0 * b - a - c))
    s = d[-2] / (d[-2] - d[-1])  # the exit crossing between the last two steps
    return d_max, t[-2] + s * (t[-1] - t[-2]), -(v[-2] + s * (v[-1] - v[-2])), worst / e0


def test_undamped_bounce_matches_hertz_impact_theory() -> None:
    d_ref, t_ref = _hertz()
    errors = []
    for dt in (DT_1DEG, DT_1DEG / 2.0, DT_1DEG / 4.0):
        d_max, t_c, _, _ = _bounce(0.0, dt)
        errors.append((abs(d_max / d_ref - 1.0), abs(t_c / t_ref - 1.0)))
    assert errors[0][0] < 2.0 * _bound(DT_1DEG), errors
    assert errors[0][1] < 2.0 * _bound(DT_1DEG), errors
    for coarse, fine in itertools.pairwise(errors):
        assert 3.0 < coarse[0] / fine[0] < 5.0, errors
        assert 3.0 < coarse[1] / fine[1] < 5.0, errors


def test_undamped_bounce_conserves_energy_to_second_order() -> None:
    _, _, rebound, coarse = _bounce(0.0, DT_1DEG)
    _, _, _, fine = _bounce(0.0, DT_1DEG / 2.0)
    assert coarse < 2e-2
    assert 3.0 < coarse / fine < 5.0, (coarse, fine)
    assert abs(rebound / V - 1.0) < _bound(DT_1DEG)


@pytest.mark.parametrize("alpha_v", [0.1, 0.3])
def test_damped_bounce_restitution_matches_hunt_crossley(alpha_v: float) -> None:
    alpha, dt = alpha_v / V, DT_1DEG / 4.0
    chi = 1.5 * alpha
    g_in = chi * V - math.log1p(chi * V)
    v_out = brentq(lambda y: -chi * y - math.log1p(-chi * y) - g_in, 1e-12, (1.0 - 1e-12) / chi)
    _, _, rebound, _ = _bounce(alpha, dt)
    e = rebound / V
    assert abs(e - v_out / V) < _bound(dt), (e, v_out / V)
    assert abs(e - (1.0 - alpha_v)) < alpha_v**2, e


def test_contact_force_is_zero_inside_never_pulls_and_pushes_back() -> None:
    k_c, alpha = 2e7, 0.2
    assert end_stops.contact(0.0999, 3.0, 0.1, k_c, alpha) == (0.0, 0.0, 0.0)
    assert end_stops.contact(-0.0999, -3.0, 0.1, k_c, alpha) == (0.0, 0.0, 0.0)
    # leaving the stop faster than 1 / (3/2 alpha): clamped at zero, not pulling
    assert end_stops.contact(0.101, -4.0, 0.1, k_c, alpha) == (0.0, 0.0, 0.0)
    f, k, c = end_stops.contact(0.101, 0.0, 0.1, k_c, alpha)
    assert f == pytest.approx(k_c * 1e-3**1.5) and k > 0.0 and c > 0.0
    f_rear, k_rear, c_rear = end_stops.contact(-0.101, 0.0, 0.1, k_c, alpha)
    assert (f_rear, k_rear, c_rear) == pytest.approx((-f, k, c))


def test_term_is_inactive_without_absorber() -> None:
    system = BladeSystem(load_preset("uniform-blade"))
    assert not system.terms.is_active("end_stops")


def test_stroke_limit_default_is_the_chord() -> None:
    """Sec. IV presets: chord 0.4 m; the default does not follow y_a0."""
    model = load_preset("stiff-inplane-1rev-absorber")
    assert model.absorber is not None and model.absorber.stroke_limit_m is None
    assert model.absorber_stroke_limit_m == pytest.approx(0.4)
    forward = apply_changes(model, {"absorber.initial_offset_m": 0.02})
    assert forward.absorber_stroke_limit_m == pytest.approx(0.4)
    assert math.isnan(load_preset("uniform-blade").absorber_stroke_limit_m)  # no absorber


def test_stroke_limit_set_through_the_toml_path_and_validated() -> None:
    model = load_preset("stiff-inplane-1rev-absorber")
    changed = apply_changes(model, {"absorber.stroke_limit_m": 0.05})
    assert changed.absorber_stroke_limit_m == 0.05
    data = model_to_dict(changed)
    assert data["absorber"]["stroke_limit_m"] == 0.05
    assert model_from_dict(data) == changed
    assert "stroke_limit_m" not in model_to_dict(model)["absorber"]  # derived: not written
    assert model_from_dict(model_to_dict(model)) == model
    for bad in (0.0, -0.1, math.inf, math.nan):
        with pytest.raises(ParameterError, match="stroke_limit_m"):
            apply_changes(model, {"absorber.stroke_limit_m": bad})


def test_outputs_give_the_stop_force_on_the_absorber_and_whether_it_is_on_a_stop() -> None:
    """A soft absorber (4 Hz: k_a < m_a Omega^2 at 300 rpm) 5 cm ahead of the pitch axis in a
    1 cm cavity rests on its forward stop in the static equilibrium: the stop's force on the
    mass (toward the trailing edge, negative) is what the other terms leave on y_a, the
    residual of the system with the stops off (to 1e-7 of it: the equilibrium is solved to
    1e-9 of the largest force at rest; measured 4e-9); with a 10 cm cavity it is 0."""
    model = load_preset("stiff-inplane-1rev-absorber")
    assert model.absorber is not None
    absorber = dataclasses.replace(
        model.absorber, natural_frequency_hz=4.0, initial_offset_m=0.05, stroke_limit_m=0.01
    )
    sim = RotorSimulation(model.with_changes(absorber=absorber), 1.0)
    out = sim.outputs()
    assert out.on_stop and 0.01 < out.stroke_m < 0.011  # under 1 mm into the stop
    assert out.stop_force_n < -100.0
    system, state = sim.system, sim.state
    n, ia = system.n_dof, system.dofs.absorber_index
    r = np.zeros(n)
    sim.end_stops_active = False
    system.evaluate(state.t, state.q, state.q_dot, state.q_ddot, r, None, None, None)
    sim.end_stops_active = True
    assert r[ia] == pytest.approx(out.stop_force_n, rel=1e-7)
    inside = RotorSimulation(model, 1.0).outputs()
    assert not inside.on_stop and inside.stop_force_n == 0.0


def _mode(t: np.ndarray, sigma: float, f_hz: float) -> np.ndarray:
    return np.exp(sigma * t) * np.cos(2.0 * math.pi * f_hz * t + 0.3)


def test_response_trend_of_one_mode_is_exact() -> None:
    """A 1/rev periodic part plus one mode ``e^(sigma t) cos(omega t + phi)`` over four
    revolutions of 0.2 s: the factor per revolution is e^(sigma T) and the frequency
    omega / 2 pi, to 1e-9 (the differences of consecutive revolutions are that mode alone,
    which Prony's fit recovers to round-off; measured 1e-14)."""
    revolution = 0.2
    t = np.arange(4 * 360) * revolution / 360
    for sigma, f_hz in ((0.5, 7.3), (-1.5, 4.2)):
        x = np.cos(2.0 * math.pi * t / revolution) + 0.1 * _mode(t, sigma, f_hz)
        times = [t[k * 360 : (k + 1) * 360] for k in range(4)]
        values = [x[k * 360 : (k + 1) * 360] for k in range(4)]
        factor, frequency = response_trend(times, values)
        assert factor == pytest.approx(math.exp(sigma * revolution), rel=1e-9)
        assert frequency == pytest.approx(f_hz, rel=1e-9)
    # a static divergence: no oscillation
    growth = np.exp(0.4 * t)
    factor, frequency = response_trend(
        [t[k * 360 : (k + 1) * 360] for k in range(4)],
        [growth[k * 360 : (k + 1) * 360] for k in range(4)],
    )
    assert factor == pytest.approx(math.exp(0.4 * revolution), rel=1e-9) and frequency == 0.0


def test_unperiodic_cause_names_the_stops_the_growth_or_the_settling() -> None:
    revolution = 0.2
    t = np.arange(4 * 360) * revolution / 360
    omega = 2.0 * math.pi / revolution

    def track_of(x: np.ndarray) -> _Track:
        track = _Track("stroke_m")
        for k in range(4):
            track.start(clean=True)
            for tk, xk in zip(t[k * 360 : (k + 1) * 360], x[k * 360 : (k + 1) * 360], strict=True):
                track.push(SimpleNamespace(time_s=tk, stroke_m=xk))
            track.finish()
        return track

    growing = track_of(_mode(t, 0.5, 7.3))
    stops = unperiodic_cause(growing, [0.1, 0.2, 0.05, 0.07], 0.1, omega, 0.5, 1e-3)
    assert "end stops" in stops and "7 % of the last one" in stops
    cause = unperiodic_cause(growing, [0.0, 0.0, 0.0, 0.0], 0.1, omega, 0.5, 1e-3)
    assert "grows by a factor 1.11 per revolution at 7.30 Hz (1.46/rev)" in cause, cause
    settling = unperiodic_cause(track_of(_mode(t, -1.5, 4.2)), [], 0.1, omega, 0.5, 1e-3)
    assert "settles by a factor 0.741 per revolution at 4.20 Hz" in settling, settling
    assert "about 21 more revolutions" in settling, settling  # ln(2e-3) / ln(0.741) = 20.7


@pytest.mark.slow
def test_soft_absorbers_are_refused_with_the_cause_and_the_tuned_one_keeps_its_loads() -> None:
    """``rotor-sim trim stiff-inplane-1rev-absorber`` at 1 % absorber damping
    (docs/aeroelastic-rotor.md, "The absorber's cavity"): at 5.0 Hz (k_a = m_a Omega^2: no
    static stiffness left) the free absorber runs away and, held by its stops (0.4 m), rattles
    on the rear one; the trim (20 revolutions here) says so, never "no Newton convergence".
    At 6.6 Hz (the Sec. IV tuning) the free trim stays inside the cavity, also inside a 0.1 m
    one (its stroke reaches 9.6 cm; from rest with the stops on it would rattle): the loads
    of a 1 m cavity, to the bit."""
    preset = "stiff-inplane-1rev-absorber"
    refused = trim_command(
        preset, absorber_frequency=5.0, absorber_damping=0.01, max_revolutions=20
    )
    assert not refused["converged"]
    assert "the absorber hits its end stops" in refused["cause"], refused["message"]
    assert " first): the absorber ran beyond 1.2 m" in refused["cause"]
    assert refused["cause"] in refused["message"] and "Newton" not in refused["message"]
    wide = trim_command(preset, absorber_damping=0.01, changes={"absorber.stroke_limit_m": 1.0})
    for limit in (None, 0.1):
        changes = None if limit is None else {"absorber.stroke_limit_m": limit}
        tuned = trim_command(preset, absorber_damping=0.01, changes=changes)
        assert tuned["converged"] and tuned["absorber_on_stop_fraction"] == 0.0
        assert tuned["root_lag_moment_harmonics"] == wide["root_lag_moment_harmonics"]
