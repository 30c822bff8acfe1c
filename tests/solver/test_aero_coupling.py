"""The Pitt-Peters inflow coupled to the simulated blade (`solver.aero.coupling`).

1. ``inverse_gain`` is the inverse of `solver.aero.inflow.gain_matrix` (numpy, written
   apart) in hover, forward and edgewise flow (1e-12 relative), and zero without flow.
2. ``free_stream_in_plane`` is the free stream taken into tip-path-plane axes by the
   Appendix's ``T_tps`` (`solver.kinematics.T_tps`), 1e-14.
3. ``tip_height`` is the z component of Eq. 5 at the tip (`solver.kinematics.position`, the
   matrix products) for random hinge angles, offsets and deflections, 1e-13 m.
4. N blades from one: fed a periodic blade loading ``T(psi) = T0 + T1s sin psi + T1c cos
   psi`` (and its moment likewise), after one revolution the forcing is the closed-form
   rotor sum ``(N T0, N M1s / 2, N M1c / 2) / (rho pi R^2 (Omega R)^2)`` for N = 4 at every
   azimuth, 1e-12 (before it, the axisymmetric start).
5. The staggered trapezoidal step under a constant forcing follows the Pitt-Peters ODE
   (`solver.aero.inflow.inflow_rates` integrated by scipy's RK45 at 1e-10): 2e-6 of the
   steady value over two revolutions at 1 deg (measured 5e-7; first order, from L^-1 taken
   at the start of the step: the error halves with the step, checked), and reaches
   `solver.aero.inflow.steady_inflow` (1e-10).
6. The coupled rotor in hover, a very stiff blade at 8 deg collective: its steady thrust and
   mean inflow satisfy blade-element-momentum theory, ``C_T = (sigma a / 2)(theta / 3 -
   lambda / 2)`` with ``lambda = sqrt(C_T / 2)``, within 3 % (the table's lift slope at 3/4
   radius; measured 1 % high; the uniform-inflow version is 1.1 % low in test_aero_term), and
   ``lambda_0 = sqrt(C_T / 2)`` to 2e-5 (momentum theory, the steady state of the model;
   measured 4e-6 after 12 revolutions, still settling).
7. The tip-path plane the coupling measures over a revolution equals the 1/rev Fourier
   coefficients of the tip height computed from the recorded outputs with
   `solver.kinematics.position` (1e-12 rad); a snapshot with the inflow restores bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from solver.aero import coupling
from solver.aero.airfoil import load_airfoil
from solver.aero.inflow import gain_matrix, inflow_rates, steady_inflow
from solver.aero.section import SPEED_OF_SOUND_M_S
from solver.kinematics import T_tps, position
from solver.params import StructuralDamping, load_preset
from solver.simulation import Inputs, RotorSimulation
from solver.terms import aerodynamics as aero
from solver.terms._packing import STEP_AZIMUTH, STEP_OMEGA
from tests.stated import DOCS, stated


@pytest.mark.parametrize(
    ("lambda_0", "mu", "lambda_free"),
    [(0.05, 0.0, 0.0), (0.03, 0.15, -0.01), (0.01, 0.35, 0.02), (0.02, 0.3, -0.02)],
)
def test_inverse_gain_inverts_the_gain_matrix(lambda_0, mu, lambda_free) -> None:
    Linv = np.empty((3, 3))
    coupling.inverse_gain(np.array([lambda_0, 0.01, -0.02]), mu, lambda_free, Linv)
    reference = np.linalg.inv(gain_matrix(lambda_0, mu, lambda_free))
    assert np.max(np.abs(Linv - reference)) <= 1e-12 * np.max(np.abs(reference))
    coupling.inverse_gain(np.zeros(3), 0.0, 0.0, Linv)
    assert not Linv.any()


def test_free_stream_in_tip_path_plane_axes() -> None:
    mu, alpha, b1c, b1s = 0.2, math.radians(-6.0), math.radians(3.0), math.radians(-2.0)
    v = T_tps(b1c, b1s) @ np.array([-mu, 0.0, -mu * math.tan(alpha)])
    mu_tpp, lambda_free = coupling.free_stream_in_plane(mu, alpha, b1c, b1s)
    assert mu_tpp == pytest.approx(math.hypot(v[0], v[1]), abs=1e-14)
    assert lambda_free == pytest.approx(v[2], abs=1e-14)


@pytest.mark.parametrize("seed", range(4))
def test_tip_height_is_eq_5(seed: int) -> None:
    rng = np.random.default_rng(seed)
    beta, zeta, theta = rng.uniform(-0.2, 0.2, 3)
    u, v, w = rng.uniform(-0.3, 0.3, 3)
    d_of, d_fl, d_lp, x = 0.2, 0.1, 0.15, 5.5
    z = np.array([beta, zeta, theta, u, v, w, 0.0, 0.0, 0.0])
    reference = position(z, x, 0.0, 0.0, d_of, d_fl, d_lp, 0.0)[2]
    got = coupling.tip_height(beta, zeta, theta, x, u, v, w, d_fl, d_lp)
    assert got == pytest.approx(reference, abs=1e-13)


def _bare_coupling(n_blades: int = 4, n_bins: int = 360):
    """The arrays of `coupling.advance` for a hingeless 6 m rotor at 31.4 rad/s, hover."""
    state = np.zeros(coupling.HEADER + 2 * n_bins)
    params = np.zeros(coupling.N_PARAMS)
    params[coupling.P_N_BLADES], params[coupling.P_N_BINS] = n_blades, n_bins
    params[coupling.P_DPSI], params[coupling.P_RADIUS] = 2 * math.pi / n_bins, 6.0
    params[coupling.P_X_TIP] = 6.0
    params[coupling.P_HINGE : coupling.P_HINGE + 3] = -1
    inputs = np.zeros(aero.N_INPUTS)
    inputs[aero.INPUT_DENSITY], inputs[aero.INPUT_TPP_NORMAL + 2] = 1.225, 1.0
    step = np.zeros(8)
    step[STEP_OMEGA] = 31.4
    return state, params, inputs, step, np.zeros(1), np.zeros((4, 11))


def test_the_n_blade_forcing_of_a_periodic_blade_is_the_rotor_sum() -> None:
    """On the presets' blade count (docs/aeroelastic-rotor.md): the mean of the blades'
    thrust and the 1/rev of their moment are the rotor's forcing."""
    (n_blades,) = stated(DOCS / "aeroelastic-rotor.md", "on the presets' rotor (N = (N); a ring")
    for preset in (
        "stiff-inplane-baseline",
        "stiff-inplane-1rev-absorber",
        "stiff-inplane-2rev-absorber",
    ):
        assert load_preset(preset).rotor.n_blades == n_blades
    state, params, inputs, step, q, deflections = _bare_coupling()
    assert params[coupling.P_N_BLADES] == n_blades
    norm = 1.225 * math.pi * 36.0 * (31.4 * 6.0) ** 2
    T0, T1s, T1c, M0, M1s, M1c = 5000.0, 800.0, -300.0, 3500.0, 600.0, 250.0
    disk = np.zeros(2)
    dpsi = params[coupling.P_DPSI]
    for k in range(1, 2 * 360 + 1):
        psi = k * dpsi
        disk[:] = (
            T0 + T1s * math.sin(psi) + T1c * math.cos(psi),
            M0 + M1s * math.sin(psi) + M1c * math.cos(psi),
        )
        step[STEP_AZIMUTH] = psi
        coupling.advance(state, params, inputs, disk, step, q, deflections, coupling.work_array())
        forcing = state[coupling.F_PREVIOUS : coupling.F_PREVIOUS + 3]
        if k == 1:  # axisymmetric start: the other blades carry the current loads
            assert forcing[0] == pytest.approx(4 * disk[0] / norm, rel=1e-12)
        if k > 360:
            expected = np.array([4 * T0, 2 * M1s, 2 * M1c]) / norm
            assert np.max(np.abs(forcing - expected)) <= 1e-12 * expected[0]


def _march(n_bins: int, revolutions: float, forcing_thrust: float) -> np.ndarray:
    """The inflow states after ``revolutions`` under a constant axisymmetric thrust."""
    state, params, inputs, step, q, deflections = _bare_coupling(n_bins=n_bins)
    params[coupling.P_N_BLADES] = 1  # one blade: its thrust is the forcing
    inputs[aero.INPUT_ADVANCE_RATIO] = 0.15
    norm = 1.225 * math.pi * 36.0 * (31.4 * 6.0) ** 2
    disk = np.array([forcing_thrust * norm, 0.0])
    dpsi = params[coupling.P_DPSI]
    for k in range(1, round(revolutions * n_bins) + 1):
        step[STEP_AZIMUTH] = k * dpsi
        coupling.advance(state, params, inputs, disk, step, q, deflections, coupling.work_array())
    return state[coupling.X : coupling.X + 3].copy()


def test_the_staggered_step_follows_the_pitt_peters_equations() -> None:
    c_t, mu = 0.006, 0.15
    forcing = np.array([c_t, 0.0, 0.0])
    exact = solve_ivp(
        lambda tau, x: inflow_rates(x, forcing, mu, 0.0),
        (0.0, 4 * math.pi),
        np.zeros(3),
        rtol=1e-10,
        atol=1e-12,
    ).y[:, -1]
    steady = steady_inflow(forcing, mu, 0.0)
    errors = [np.max(np.abs(_march(n, 2.0, c_t) - exact)) for n in (360, 720)]
    assert errors[0] <= 2e-6 * steady[0]
    assert errors[1] == pytest.approx(errors[0] / 2, rel=0.2)  # first order
    assert np.max(np.abs(_march(360, 40.0, c_t) - steady)) <= 1e-10


def _stiff_hover_rotor() -> RotorSimulation:
    model = load_preset("stiff-inplane-baseline")
    segments = tuple(
        dataclasses.replace(
            s, ei_flap_nm2=1e3 * s.ei_flap_nm2, ei_lag_nm2=1e3 * s.ei_lag_nm2,
            gj_nm2=1e3 * s.gj_nm2, ea_n=10 * s.ea_n,
        )
        for s in model.segments
    )  # fmt: skip
    model = model.with_changes(
        segments=segments, damping=StructuralDamping(), aerodynamics_enabled=True
    )
    return RotorSimulation(model, 2.0)


def test_coupled_hover_is_blade_element_momentum_theory() -> None:
    sim = _stiff_hover_rotor()
    theta = math.radians(8.0)
    out = sim.run(180 * 12, Inputs(collective_rad=theta))
    c_t = out.thrust_coefficient
    lambda_0 = out.inflow_states[0]
    assert lambda_0 == pytest.approx(math.sqrt(c_t / 2), rel=2e-5)
    model = sim.model
    R, c = model.rotor.radius_m, model.rotor.chord_m
    sigma = model.rotor.n_blades * c / (math.pi * R)
    mach = 0.75 * sim.inputs.rotor_speed_rad_s * R / SPEED_OF_SOUND_M_S
    airfoil, h = load_airfoil("naca0012"), math.radians(2.0)
    slope = float(airfoil.coefficients(h, mach)[0] - airfoil.coefficients(-h, mach)[0]) / (2 * h)
    # C_T = k (theta / 3 - sqrt(C_T / 2) / 2), k = sigma a / 2: a quadratic in sqrt(C_T)
    k = sigma * slope / 2
    b, c0 = k / (2 * math.sqrt(2)), k * theta / 3
    root = (-b + math.sqrt(b * b + 4 * c0)) / 2
    assert c_t == pytest.approx(root * root, rel=0.03)


def test_measured_tip_path_plane_is_the_tip_response() -> None:
    sim = RotorSimulation.from_preset(
        "stiff-inplane-baseline", 2.0, changes={"aerodynamics.enabled": True}
    )
    controls = Inputs(
        collective_rad=math.radians(8.0),
        lateral_cyclic_rad=math.radians(1.0),
        longitudinal_cyclic_rad=math.radians(-3.0),
        advance_ratio=0.2,
    )
    sim.run(180, controls)
    inflow = sim.inflow
    assert inflow is not None
    inflow.restart_revolution()
    before = inflow.revolutions
    heights, azimuths = [], []
    x_tip = sim.model.length_m

    def record(out) -> None:
        inp = out.inputs
        theta = (
            inp.collective_rad
            + inp.lateral_cyclic_rad * math.cos(out.azimuth_rad)
            + inp.longitudinal_cyclic_rad * math.sin(out.azimuth_rad)
        )
        z = np.array([0.0, 0.0, theta, out.axial_m[-1], out.lag_m[-1], out.flap_m[-1], 0, 0, 0])
        heights.append(position(z, x_tip, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[2] / 6.0)
        azimuths.append(out.azimuth_rad)

    snap = sim.snapshot()
    sim.run(180, callback=record)
    assert inflow.revolutions == before + 1
    beta, psi = np.array(heights), np.array(azimuths)
    _, b0, b1c, b1s = inflow.last_revolution()
    assert b0 == pytest.approx(np.mean(beta), abs=1e-12)
    assert b1c == pytest.approx(2 * np.mean(beta * np.cos(psi)), abs=1e-12)
    assert b1s == pytest.approx(2 * np.mean(beta * np.sin(psi)), abs=1e-12)
    assert abs(b1c) > math.radians(0.1)  # the cyclic tilts the plane
    # the plane now orients the induced inflow
    inputs = sim.system.aerodynamic_inputs
    assert inputs is not None
    n = inputs[aero.INPUT_TPP_NORMAL : aero.INPUT_TPP_NORMAL + 3]
    assert np.allclose(n, T_tps(b1c, b1s)[2], atol=1e-15)
    end = sim.snapshot()
    after = sim.run(30)
    sim.restore(end)
    again = sim.run(30)
    assert after.root_lag_moment_hub_nm == again.root_lag_moment_hub_nm
    assert after.inflow_states == again.inflow_states
    sim.restore(snap)
    assert inflow.revolutions == before


def test_air_loads_need_whole_azimuth_steps_and_matching_snapshots() -> None:
    """With air loads the inflow's ring buffer is over the steps of a revolution: a fixed
    time step, or an azimuth step that does not divide 360 deg, is refused; a snapshot of
    the rotor in vacuum does not restore into the one in the air."""
    air = {"aerodynamics.enabled": True}
    with pytest.raises(ValueError, match="whole number of steps"):
        RotorSimulation.from_preset("stiff-inplane-baseline", 7.0, changes=air)
    with pytest.raises(ValueError, match="whole number of steps"):
        RotorSimulation.from_preset("stiff-inplane-baseline", changes=air, time_step_s=1e-3)
    vacuum = RotorSimulation.from_preset("stiff-inplane-baseline", 2.0)
    in_air = RotorSimulation.from_preset("stiff-inplane-baseline", 2.0, changes=air)
    with pytest.raises(ValueError, match="inflow state does not fit"):
        in_air.restore(vacuum.snapshot())
    assert vacuum.inflow is None
    assert math.isnan(vacuum.step().thrust_coefficient)
