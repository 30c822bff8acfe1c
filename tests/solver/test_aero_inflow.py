"""Pitt-Peters dynamic inflow (`solver.aero.inflow`) against closed forms.

1. Hover: lambda_0 = sqrt(C_T / 2) (momentum theory), 1e-12 relative.
2. Forward flight, no free-stream through-flow: lambda_0^2 = (sqrt(mu^4 + C_T^2) - mu^2) / 2
   (Glauert's lambda_0 = C_T / (2 sqrt(mu^2 + lambda_0^2)) solved), and the longitudinal
   gradient lambda_1c / lambda_0 = (15 pi / 32) tan(chi / 2), chi = atan(mu / lambda_0)
   (Pitt & Peters' value, Coleman's kappa_x), lambda_1s = 0; 1e-12.
3. With a through-flow (shaft tilted aft: lambda_free = -mu tan alpha_s): Glauert's equation
   with lambda = lambda_0 + lambda_free holds to 1e-13.
4. A first-harmonic loading induces its inflow harmonic: in hover lambda_1s = C_1s / lambda_0
   (V = 2 lambda_0, L_22 = 2 / V) and the same for the cosine; the sign convention: loading
   concentrated at psi = 90 deg (C_1s > 0) gives more downwash there.
5. The dynamics relax to the steady state: integrating M dx/dtau + L^-1 x = F from a small
   inflow (scipy solve_ivp, rtol 1e-10) ends at steady_inflow to 1e-8, in hover and at
   mu = 0.15 with moment loading; they are stable at every skew angle (the eigenvalues of
   M^-1 L^-1 at the steady state have positive real parts for mu up to 0.5); linearized
   about hover the mean inflow's error decays as exp(-4 lambda_0 tau / M_11) (1 %).
6. The gain matrix at a skew angle is Peters & HaQuang's (1988, J. AHS 33(4), Eq. 9-12,
   written out here from the paper's definitions, not from the module): in their variables,
   forcing ``(C_T, C_L, C_M)`` (roll moment right side down, pitch moment nose up),

       L = [[1 / (2 V_T),                   0,                  15 pi tan(chi/2) / (64 V)],
            [0,                             -4 / (V (1 + cos chi)), 0                    ],
            [15 pi tan(chi/2) / (64 V_T),   0,           -4 cos chi / (V (1 + cos chi))  ]],

   ``V_T = sqrt(mu^2 + lambda^2)``, ``V = (mu^2 + lambda (lambda + lambda_m)) / V_T``,
   ``cos chi = lambda / V_T``, ``tan(chi / 2) = mu / (V_T + lambda)`` (the half-angle form;
   the module takes atan2), with the disk moments of this code ``C_L = -C_1s`` (thrust on the
   advancing, starboard side rolls the disk to port) and ``C_M = -C_1c`` (thrust over the nose
   pitches it up): ``L_code = L diag(1, -1, -1)``, at skew angles 0-89 deg with and without a
   free-stream through-flow, 4 ulp of the largest entry (round-off); and the coupling's
   ``inverse_gain`` is its inverse to 1e-13.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from solver.aero import coupling
from solver.aero.inflow import (
    APPARENT_MASS,
    STATE_NAMES,
    gain_matrix,
    inflow_rates,
    steady_inflow,
    wake_skew_angle,
)
from solver.params import Flight
from tests.stated import DOCS, stated


@pytest.mark.parametrize("ct", [0.002, 0.006, 0.012])
def test_hover_is_momentum_theory(ct: float) -> None:
    x = steady_inflow([ct, 0.0, 0.0], mu=0.0)
    assert x[0] == pytest.approx(math.sqrt(ct / 2.0), rel=1e-12)
    assert x[1] == 0.0 and x[2] == 0.0


@pytest.mark.parametrize(("ct", "mu"), [(0.006, 0.05), (0.006, 0.15), (0.008, 0.3)])
def test_forward_flight_closed_forms(ct: float, mu: float) -> None:
    x = steady_inflow([ct, 0.0, 0.0], mu=mu)
    lam0 = math.sqrt((math.sqrt(mu**4 + ct**2) - mu**2) / 2.0)
    assert x[0] == pytest.approx(lam0, rel=1e-12)
    chi = math.atan(mu / lam0)
    assert x[2] / x[0] == pytest.approx(15.0 * math.pi / 32.0 * math.tan(chi / 2.0), rel=1e-12)
    assert x[1] == 0.0


def test_through_flow_satisfies_glauert() -> None:
    mu, alpha_s, ct = 0.15, math.radians(4.0), 0.006
    lambda_free = -mu * math.tan(alpha_s)
    x = steady_inflow([ct, 0.0, 0.0], mu=mu, lambda_free=lambda_free)
    lam = x[0] + lambda_free
    assert x[0] == pytest.approx(ct / (2.0 * math.hypot(mu, lam)), rel=1e-13)


def test_harmonic_loading_in_hover() -> None:
    ct, c1 = 0.006, 1e-4
    lam0 = math.sqrt(ct / 2.0)
    x = steady_inflow([ct, c1, 0.0], mu=0.0)
    assert x[1] == pytest.approx(c1 / lam0, rel=1e-12) and x[1] > 0.0
    x = steady_inflow([ct, 0.0, -c1], mu=0.0)
    assert x[2] == pytest.approx(-c1 / lam0, rel=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.15])
def test_dynamics_relax_to_the_steady_state(mu: float) -> None:
    forcing = np.array([0.006, 2e-4, -1e-4])
    target = steady_inflow(forcing, mu=mu)
    start = np.array([1e-3, 0.0, 0.0])
    sol = solve_ivp(
        lambda tau, x: inflow_rates(x, forcing, mu, 0.0),
        (0.0, 400.0),
        start,
        rtol=1e-10,
        atol=1e-14,
    )
    np.testing.assert_allclose(sol.y[:, -1], target, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.05, 0.1, 0.15, 0.25, 0.35, 0.5])
def test_dynamics_are_stable_at_every_skew_angle(mu: float) -> None:
    forcing = np.array([0.006, 0.0, 0.0])
    x = steady_inflow(forcing, mu=mu)
    rates = np.linalg.eigvals(
        np.linalg.solve(APPARENT_MASS, np.linalg.inv(gain_matrix(x[0], mu, 0.0)))
    )
    assert np.all(rates.real > 0.0)


def test_hover_time_constant() -> None:
    """Linearized about hover, lambda_0 obeys M_11 d(dl)/dtau = -(4 lambda_0) dl: the error of
    the mean inflow decays as exp(-4 lambda_0 tau / M_11)."""
    ct = 0.006
    lam0 = math.sqrt(ct / 2.0)
    forcing = np.array([ct, 0.0, 0.0])
    eps = 1e-6
    sol = solve_ivp(
        lambda tau, x: inflow_rates(x, forcing, 0.0, 0.0),
        (0.0, 10.0),
        [lam0 + eps, 0.0, 0.0],
        rtol=1e-12,
        atol=1e-18,
        dense_output=True,
    )
    rate = 4.0 * lam0 / APPARENT_MASS[0, 0]
    assert sol.sol(10.0)[0] - lam0 == pytest.approx(eps * math.exp(-rate * 10.0), rel=1e-2)


def test_the_time_constant_the_docs_state() -> None:
    """docs/aeroelastic-rotor.md's time constant of the mean inflow, ``M_00 L_00`` (rad of
    azimuth), at the flight state it names (the shaft angle of `Flight`), and in 1 deg steps;
    its count of states."""
    tau, mu, ct, steps = stated(
        DOCS / "aeroelastic-rotor.md",
        "(`M_00 L_00 = (N) rad` at mu (N), C_T (N): (N) azimuth steps of 1 deg)",
    )
    lambda_free = -mu * math.tan(Flight().shaft_angle_rad)
    lambda_0 = steady_inflow([ct, 0.0, 0.0], mu, lambda_free)[0]
    ours = APPARENT_MASS[0, 0] * gain_matrix(lambda_0, mu, lambda_free)[0, 0]
    assert tau.holds(ours) and steps.holds(math.degrees(ours))
    (n_states,) = stated(DOCS / "aeroelastic-rotor.md", "| induced inflow | Pitt-Peters (N) states")
    assert n_states == len(STATE_NAMES) == APPARENT_MASS.shape[0]


def test_no_flow_and_bad_input_are_refused() -> None:
    with pytest.raises(ValueError, match="no flow"):
        gain_matrix(0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="C_T"):
        steady_inflow([-0.001, 0.0, 0.0], mu=0.1)
    with pytest.raises(ValueError, match="mu"):
        steady_inflow([0.006, 0.0, 0.0], mu=math.nan)


@pytest.mark.parametrize(
    ("lambda_0", "mu", "lambda_free"),
    [
        (0.05, 0.0, 0.0),  # hover: chi = 0
        (0.04, 0.04 * math.tan(math.radians(30.0)), 0.0),  # chi = 30 deg
        (0.02, 0.15, 0.0026),  # the baseline's shaft tilt: chi = 81 deg
        (0.03, 0.12, -0.01),  # through-flow up
        (0.01, 0.35, -0.0098),  # chi = 89.97 deg: edgewise
    ],
)
def test_gain_matrix_is_peters_haquang(lambda_0: float, mu: float, lambda_free: float) -> None:
    lam = lambda_0 + lambda_free
    v_t = math.sqrt(mu * mu + lam * lam)
    v = (mu * mu + lam * (lam + lambda_0)) / v_t
    cos_chi, tan_half = lam / v_t, mu / (v_t + lam)
    k = 15.0 * math.pi / 64.0 * tan_half
    peters = np.array(
        [
            [1.0 / (2.0 * v_t), 0.0, k / v],
            [0.0, -4.0 / (v * (1.0 + cos_chi)), 0.0],
            [k / v_t, 0.0, -4.0 * cos_chi / (v * (1.0 + cos_chi))],
        ]
    )
    expected = peters @ np.diag([1.0, -1.0, -1.0])
    ours = gain_matrix(lambda_0, mu, lambda_free)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(ours - expected)) <= 4.0 * np.finfo(float).eps * scale
    inverse = np.empty((3, 3))
    coupling.inverse_gain(np.array([lambda_0, 0.0, 0.0]), mu, lambda_free, inverse)
    reference = np.linalg.inv(expected)
    assert np.max(np.abs(inverse - reference)) <= 1e-13 * np.max(np.abs(reference))


@pytest.mark.parametrize("mu", [0.0, 1e-9, 0.05])
def test_upward_flow_through_the_disk_keeps_the_gains_finite(mu: float) -> None:
    """The windmill state (total inflow up through the disk; found by the node's fuzzing in
    air: a zero-thrust trim target after a trimmed flight in hover): L and the coupling's
    L^-1 are finite and inverse to each other (1e-12), and equal those of the same flow
    downward with the first-harmonic mass flow of the upward one: the skew of the reversed
    wake. Before, ``atan2(0, lambda < 0) = pi`` divided by ``1 + cos pi = 0``."""
    lambda_0, lambda_free = -0.01, 0.0
    L = gain_matrix(lambda_0, mu, lambda_free)
    assert np.all(np.isfinite(L))
    Linv = np.empty((3, 3))
    coupling.inverse_gain(np.array([lambda_0, 0.0, 0.0]), mu, lambda_free, Linv)
    np.testing.assert_allclose(Linv @ L, np.eye(3), atol=1e-12)
    down = gain_matrix(-lambda_0, mu, lambda_free)
    np.testing.assert_allclose(L[:, 0], down[:, 0], rtol=1e-12)  # 1 / V_T: |lambda| alike
    assert wake_skew_angle(mu, -0.01) == wake_skew_angle(mu, 0.01)
