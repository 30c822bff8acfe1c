"""A rigid blade on a central flap hinge in forward flight, at fixed controls with uniform
inflow, against the closed-form flapping of Johnson / Bramwell (tests/reference/
rigid_flapping.py: the derivation, the harmonic balance, and the flap equation integrated by
scipy).

The model (`flapper`): R = 6 m, 300 rpm, chord 0.4 m, 7 kg/m, stiffnesses 1e9-1e10 (the
first bending mode, 1L, at 37/rev: a rigid blade), flap hinge at the hub centre, free,
no spring (nu_beta = 1), lag and pitch locked, section inertias 1e-4 kg m (they shift
nu_beta^2 by 2e-6), 4 elements; a C81 table of linear lift ``c_l = 0.1 alpha`` (deg, a =
5.73/rad) within +-30 deg (exact in the table's linear interpolation; a ramp to 0 at +-180
deg beyond), no drag, no moment; uniform inflow (``[aerodynamics] inflow = "uniform"``).
Lock number ``gamma = rho a c R^4 / I_beta``, ``I_beta = m R^3 / 3``: 7.22. Flown at 2 deg
steps at theta_0 8 deg, theta_1c 1 deg, theta_1s -3 deg, the shaft 2 deg forward, for 10
revolutions (the harmonics change by 1e-6 deg from the eighth to the ninth: the flap
mode's damping, gamma / 16 per rad, and the inflow's one-revolution mean); the flapping
harmonics are those of the flap hinge angle over the last. The closed form takes
the model's own inflow: ``lambda = lambda_free + lambda_0 n_z`` through the hub plane and the
in-plane wind ``mu + lambda_0 sin beta_1c`` aft, ``lambda_0 n_y`` to starboard (the induced
inflow acts along the normal of the tip-path plane, ``n_tpp``).

1. The closed form is the harmonic balance of the classical flap equation: against that
   equation integrated in time (all harmonics kept), at mu 0.1-0.3, with and without linear
   twist, within ``0.06 mu^3`` rad: what the balance leaves out, the 2/rev flapping (order
   mu beta_0) fed back into the first harmonics through ``mu beta cos psi`` (measured
   0.047 mu^3 on beta_1s at mu 0.2, the largest; on beta_1c 3 times, on beta_0 20 times less;
   the twist of the mu 0.3 case cancels most of it).
2. The model against the flap equation with the rigid geometry (``sin beta cos beta``, the
   tangential speed ``r cos beta``) and the strip theory without small angles (its lift
   perpendicular to the relative wind from the same table), integrated in time: within
   1e-5 rad (the model's 2 deg Newmark steps and the integration's 24 radial points; measured
   4.5e-6 rad at most).
3. The model against the closed form: within 0.04 deg at mu 0.2 and 0.005 deg at mu 0.1,
   the sum of what the closed form leaves out: the 2/rev feedback (item 1: up to 0.02 deg at
   mu 0.2) and the small angles and the rigid geometry's cos beta (the two integrations
   differ by up to 0.016 deg at mu 0.2, 0.004 deg at mu 0.1); measured 0.022 and 0.002 deg.
"""

from __future__ import annotations

import functools
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from solver.aero import coupling
from solver.aero.c81 import C81Table, CoefficientTable, write_c81
from solver.modes import compute_modes
from solver.params import BladeModel, model_from_dict
from solver.simulation import Inputs, RotorSimulation
from tests.reference.rigid_flapping import closed_form_flapping, flapping_ode
from tests.stated import DOCS, stated

DOC = DOCS / "aeroelastic-rotor.md"
TOLERANCE_MU_2, MU_2, TOLERANCE_MU_1, MU_1 = stated(
    DOC,
    "within (N) deg of the closed form of Johnson and Bramwell at mu (N) and within (N) deg at"
    " mu (N)",
)
"""The docs' tolerances of item 3 (deg) at the two advance ratios."""
(ODE_TOLERANCE_RAD,) = stated(DOC, "within (N) rad of the flap equation integrated in time")
RADIUS_M, MASS_KG_M, CHORD_M, RHO = 6.0, 7.0, 0.4, 1.225
LIFT_SLOPE = 0.1 * 180.0 / math.pi  # 1/rad: c_l = 0.1 per deg
GAMMA = RHO * LIFT_SLOPE * CHORD_M * RADIUS_M**4 / (MASS_KG_M * RADIUS_M**3 / 3.0)
CONTROLS = (math.radians(8.0), math.radians(1.0), math.radians(-3.0))  # theta_0, 1c, 1s
SHAFT_ANGLE = math.radians(-2.0)
STEP_DEG, REVOLUTIONS = 2.0, 10

ALPHA_DEG = np.array(
    [-180, -150, -120, -90, -60, *range(-30, 31, 5), 60, 90, 120, 150, 180], dtype=float
)
_RAMP = 3.0 * np.sign(ALPHA_DEG) * (180.0 - np.abs(ALPHA_DEG)) / 150.0  # 3 at 30 deg, 0 at 180
CL = np.where(np.abs(ALPHA_DEG) <= 30.0, 0.1 * ALPHA_DEG, _RAMP)
_TABLES = tempfile.TemporaryDirectory(prefix="rotor-sim-linear-lift-")


def linear_coefficients(alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(c_l, c_d) of the table at ``alpha`` (rad, on the circle), by numpy's interpolation."""
    return np.interp(np.degrees(alpha), ALPHA_DEG, CL), np.zeros_like(alpha)


@functools.cache
def linear_table() -> Path:
    """The C81 file of the linear-lift table (Mach 0 and 1 alike)."""
    mach = np.array([0.0, 1.0])
    zero = np.zeros((ALPHA_DEG.size, 2))
    lift = CoefficientTable(ALPHA_DEG, mach, np.repeat(CL[:, None], 2, axis=1))
    table = C81Table(
        "linear lift", lift, CoefficientTable(ALPHA_DEG, mach, zero),
        CoefficientTable(ALPHA_DEG, mach, zero),
    )  # fmt: skip
    path = Path(_TABLES.name) / "linear-lift.c81"
    write_c81(table, path)
    return path


def flapper() -> BladeModel:
    """The rigid, centrally hinged blade of the module docstring."""
    segment = dict(
        x_start_m=0.0, x_end_m=RADIUS_M, mass_kg_m=MASS_KG_M, ea_n=1e10, ei_flap_nm2=1e9,
        ei_lag_nm2=1e9, gj_nm2=1e8, i_flap_kg_m=1e-4, i_lag_kg_m=1e-4,
    )  # fmt: skip
    return model_from_dict(
        {
            "name": "rigid-flapper",
            "rotor": {"radius_m": RADIUS_M, "rotor_speed_rpm": 300.0, "chord_m": CHORD_M},
            "blade": {"segments": [segment]},
            "hinges": {"flap": {"mode": "free"}},
            "mesh": {"n_elements": 4},
            "aerodynamics": {"enabled": True, "airfoil": str(linear_table()), "inflow": "uniform"},
        }
    )


@functools.cache
def flown_flapper(mu: float) -> tuple[RotorSimulation, tuple[float, float, float]]:
    """The flapper flown to its periodic state at ``mu``, and ``(beta_0, beta_1c, beta_1s)``
    (rad) of the flap hinge angle over the last revolution (a revolution of the coupling
    ends with it)."""
    sim = RotorSimulation(flapper(), STEP_DEG)
    theta_0, theta_1c, theta_1s = CONTROLS
    sim.step(
        Inputs(
            collective_rad=theta_0, lateral_cyclic_rad=theta_1c, longitudinal_cyclic_rad=theta_1s,
            advance_ratio=mu, shaft_angle_rad=SHAFT_ANGLE, air_density_kg_m3=RHO,
        )
    )  # fmt: skip
    n = round(360.0 / STEP_DEG)
    sim.run(n * REVOLUTIONS - 2)
    i_beta = int(sim.system.dofs.hinge_index[0])
    beta, psi = np.empty(n), np.empty(n)
    for k in range(n):
        out = sim.step()
        beta[k], psi[k] = sim.state.q[i_beta], out.azimuth_rad
    assert sim.inflow is not None and sim.inflow.revolutions == REVOLUTIONS
    harmonics = (
        float(np.mean(beta)),
        float(2.0 * np.mean(beta * np.cos(psi))),
        float(2.0 * np.mean(beta * np.sin(psi))),
    )
    return sim, harmonics


def hub_plane_wind(sim: RotorSimulation) -> tuple[float, float, float]:
    """``(mu_x, mu_y, lambda)`` (-) of the model's air through the hub plane (module
    docstring): the free stream and the uniform induced inflow along the tip-path plane's
    downward normal ``(-sin beta_1c, cos beta_1c sin beta_1s, cos beta_1c cos beta_1s)``."""
    assert sim.inflow is not None
    lam0 = sim.inflow.inflow_states[0]
    b1c, b1s = sim.inflow.state[coupling.TPP], sim.inflow.state[coupling.TPP + 1]
    mu, alpha_s = sim.inputs.advance_ratio, sim.inputs.shaft_angle_rad
    return (
        mu + lam0 * math.sin(b1c),
        lam0 * math.cos(b1c) * math.sin(b1s),
        -mu * math.tan(alpha_s) + lam0 * math.cos(b1c) * math.cos(b1s),
    )


def test_the_model_has_the_lock_number_and_nu_beta() -> None:
    """gamma (7.22, as the docs state) and the flap frequency of a central hinge, 1/rev; the
    controls the docs state."""
    (gamma,) = stated(DOC, "(flap frequency one per revolution, Lock number (N))")
    assert gamma.holds(GAMMA)
    controls = stated(DOC, "fixed controls ((N), (N) and (N) deg of collective")
    assert np.allclose(np.radians(controls), CONTROLS, rtol=0.0, atol=1e-15)
    modes = compute_modes(flapper(), n_modes=2, include_damping=False)
    assert modes[0].per_rev == pytest.approx(1.0, abs=1e-5)
    assert (modes[1].per_rev or 0.0) > 30.0  # 1L, 37/rev: the bending modes far above


@pytest.mark.parametrize(
    ("mu", "lam", "theta_tw"), [(0.1, 0.03, 0.0), (0.2, 0.02, 0.0), (0.3, 0.01, math.radians(-8.0))]
)
def test_closed_form_is_the_harmonic_balance(mu: float, lam: float, theta_tw: float) -> None:
    closed = closed_form_flapping(GAMMA, mu, lam, *CONTROLS, theta_tw=theta_tw)
    ode = flapping_ode(
        GAMMA, mu, lam, CONTROLS, theta_tw=theta_tw, lift_slope=LIFT_SLOPE, start=closed
    )
    assert np.max(np.abs(np.subtract(ode, closed))) <= 0.06 * mu**3


@pytest.mark.parametrize(("mu", "tolerance_deg"), [(MU_1, TOLERANCE_MU_1), (MU_2, TOLERANCE_MU_2)])
def test_flapping_against_theory(mu: float, tolerance_deg: float) -> None:
    sim, model = flown_flapper(mu)
    mu_x, mu_y, lam = hub_plane_wind(sim)
    closed = closed_form_flapping(GAMMA, mu_x, lam, *CONTROLS, mu_y=mu_y)
    exact = flapping_ode(
        GAMMA, mu_x, lam, CONTROLS, mu_y=mu_y, exact=True, lift_slope=LIFT_SLOPE,
        coefficients=linear_coefficients, start=closed,
    )  # fmt: skip
    assert np.max(np.abs(np.subtract(model, exact))) <= ODE_TOLERANCE_RAD
    assert np.max(np.abs(np.degrees(np.subtract(model, closed)))) <= tolerance_deg
