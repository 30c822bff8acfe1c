"""Rung 4: energy conservation of the undamped, unforced blade under Newmark average acceleration.

The quantities (all with the quadratures of the assembly, so that they are the exact energies of
the discrete model):

- kinetic energy of the motion relative to the rotating frame, ``T2 = 1/2 q_dot^T M(q) q_dot``,
  with ``M(q) = int rho R_q^T R_q`` the assembled mass tangent at q (``R_dot = R_q q_dot``; that
  the assembled inertial force satisfies Lagrange's equations for this T is checked in
  ``tests/solver/test_system.py::test_inertial_force_satisfies_lagrange_equations``);
- strain energy ``U = sum_e U_e(q_e)`` (`solver.structure.element.element_energy`, same 6-point
  Gauss rule as the assembly) plus the absorber spring ``k_a y_a^2 / 2``;
- ``T0 = Omega^2 / 2 int rho (R_x^2 + R_y^2)``, the centrifugal term of ``|omega x R|^2``,
  from `solver.kinematics.position` at the 4 Gauss points of the inertial quadrature and the
  absorber position of Eq. 14 (independent of the inertial kernels).

(a) Nonrotating: ``E = T2 + U`` is conserved. (b) Rotating at constant Omega in vacuum: the
Jacobi integral ``h = T2 - T0 + U`` is conserved (the gyroscopic term T1 does no work).

Bounds. Average acceleration conserves E exactly for a linear system (the trapezoidal rule on
a quadratic energy). For the nonlinear blade the energy error per step is the trapezoidal
quadrature error of the nonlinear forces along the step, ``dq^3 U''' / 12``: it is bounded and
oscillates (no secular drift), and it is second order in dt only once dt resolves the modes
that the nonlinearity couples (the axial modes, 132 Hz and above); for dt >> 1 / f_axial it
falls more slowly. The leading nonlinear energy terms are cubic (e.g. the absorber moving
along the rotated chord, ``-(y_a0 + y_a) v'`` in its radial position), so the relative error
grows linearly with the amplitude and vanishes in the linear limit. Measured (2.5 cm tip
deflection, 0.3 s): 1.25e-5, 7.9e-6, 5.1e-6, 2.5e-6, 8.2e-7 of the perturbation energy for
dt = 4, 2, 1, 0.5, 0.25 ms at 0 rpm; 1.7e-4, 5.9e-5, 1.9e-5 for dt = 4, 2, 1 ms at 300 rpm.
The tests assert, with a margin of 3x-6x on each measured value:

- (a) ``max |E - E0| / E0 < 5e-5`` over 10 first-lag periods (1.5 s) at dt = 1 ms (measured
  8.1e-6); the error falls by more than 2.5x from dt = 0.5 ms to 0.25 ms (measured 3.1x; 4x
  asymptotically); at 1 mm tip deflection it is below 3e-6 (measured 8.8e-7 at dt = 4 ms) and
  grows 3.5x-7x from 1 mm to 5 mm (measured 5.4x: linear in the amplitude, 0 in the limit);
- (b) at 300 rpm with the absorber, ``max |h - h0|`` relative to the perturbation energy
  ``h0 - h(static equilibrium)`` is below 2e-4 at dt = 2 ms over 3 revolutions (measured
  5.9e-5) and falls 2.5x-5x when dt halves (measured 3.0x).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.kinematics import absorber_position, position
from solver.modes import static_equilibrium
from solver.newmark import NewmarkIntegrator, NewmarkParams, State
from solver.params import Absorber, BladeModel, Rotor, StructuralDamping, load_preset
from solver.structure.element import element_energy, shape_matrix
from solver.structure.quadrature import gauss_legendre
from solver.system import BladeSystem

RPM300 = 300.0 * math.pi / 30.0  # rad/s


def _model(rotor_speed_rad_s: float) -> BladeModel:
    """Uniform blade, 6 elements, undamped absorber (6 kg, 6.6 Hz) at 5.7 m, y_a0 = 3 cm, its
    cavity (1 m) wider than its motion (the end stops' energy: tests/solver/test_end_stops.py).

    (At 300 rpm a 5 Hz absorber would have zero net chordwise stiffness, ``k_a = m_a Omega^2``;
    6.6 Hz is the paper's 1/rev tuning, Sec. IV-B.)
    """
    base = load_preset("uniform-blade")
    return base.with_changes(
        damping=StructuralDamping(),
        absorber=Absorber(6.0, 6.6, 0.0, 5.7, initial_offset_m=0.03, stroke_limit_m=1.0),
        rotor=Rotor(radius_m=6.0, rotor_speed_rad_s=rotor_speed_rad_s, n_blades=4, chord_m=0.4),
        n_elements=6,
    )


def _element_q(system: BladeSystem, q: np.ndarray, e: int) -> np.ndarray:
    idx = system.dofs.element_dofs[e]
    q_e = np.zeros(15)
    q_e[idx >= 0] = q[idx[idx >= 0]]
    return q_e


def _z(system: BladeSystem, q_e: np.ndarray, xi: float) -> np.ndarray:
    """[beta, zeta, theta, u, v, w, v', w', phi] at xi of an element (cantilever, no pitch)."""
    loc = shape_matrix(xi, system.element_length_m) @ q_e
    h = system.model.hinges
    return np.array([h.precone_rad, 0.0, 0.0, loc[0], loc[2], loc[5], loc[3], loc[6], loc[8]])


def energies(system: BladeSystem, q: np.ndarray, q_dot: np.ndarray) -> tuple[float, float, float]:
    """(T2, T0, U) in J at the state (q, q_dot); see the module docstring."""
    n = system.n_dof
    r, M, C, K = np.zeros(n), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    system.evaluate(0.0, q, q_dot, np.zeros(n), r, M, C, K)
    t2 = 0.5 * float(q_dot @ M @ q_dot)
    model = system.model
    seg = model.segments[0]
    le = system.element_length_m
    props = np.array([seg.ea_n, seg.ei_flap_nm2, seg.ei_lag_nm2, seg.gj_nm2, seg.ea_ka2_nm2])
    omega = system.rotor_speed_rad_s
    h = model.hinges
    offsets = (h.d_of_m, h.d_fl_m, h.d_lp_m)
    xi_g, w_g = gauss_legendre(4)
    u = 0.0
    t0 = 0.0
    for e in range(model.n_elements):
        q_e = _element_q(system, q, e)
        u += element_energy(q_e, le, props, 0.0)
        if omega == 0.0:
            continue
        for xi, w in zip(xi_g, w_g, strict=True):
            z = _z(system, q_e, float(xi))
            x = (e + xi) * le
            g0 = position(z, x, 0.0, 0.0, *offsets, 0.0)
            g1 = position(z, x, 1.0, 0.0, *offsets, 0.0) - g0
            g2 = position(z, x, 0.0, 1.0, *offsets, 0.0) - g0
            # int rho (R_x^2 + R_y^2) dA with R = g0 + eta g1 + zeta g2 (S_eta = S_zeta = 0)
            dens = (
                seg.mass_kg_m * (g0[0] ** 2 + g0[1] ** 2)
                + seg.i_lag_kg_m * (g1[0] ** 2 + g1[1] ** 2)
                + seg.i_flap_kg_m * (g2[0] ** 2 + g2[1] ** 2)
            )
            t0 += 0.5 * omega**2 * w * le * dens
    ia = system.dofs.absorber_index
    a = model.absorber
    if ia >= 0 and a is not None:
        u += 0.5 * system.absorber_stiffness_n_m * q[ia] ** 2
        if omega != 0.0:
            e = min(int(a.station_m / le), model.n_elements - 1)
            z = _z(system, _element_q(system, q, e), (a.station_m - e * le) / le)
            ra = absorber_position(z, q[ia], a.station_m, a.initial_offset_m, *offsets, 0.0)
            t0 += 0.5 * omega**2 * a.mass_kg * (ra[0] ** 2 + ra[1] ** 2)
    return t2, t0, u


def _released(system: BladeSystem, tip_deflection_m: float) -> np.ndarray:
    """Static deflection under a tip lag + flap load and an absorber push, then released

    (tip lag deflection ~ ``tip_deflection_m``, flap load 3 % of the lag load, absorber pushed
    by ``2 tip_deflection_m``; all proportional so that the amplitude scales the whole state).

    The deflection is the nonlinear static solution, so the axial DOFs start in equilibrium
    with the bending (a linear-only shape would start the stiff axial modes at full load).
    """
    model = system.model
    iv = system.dofs.node_dof(model.n_elements, "v")
    iw = system.dofs.node_dof(model.n_elements, "w")
    ia = system.dofs.absorber_index
    k_tip = 3.0 * model.segments[0].ei_lag_nm2 / model.length_m**3  # N/m, static tip stiffness

    def load(t: float, out: np.ndarray) -> None:
        out[iv] += tip_deflection_m * k_tip
        out[iw] += 0.03 * tip_deflection_m * k_tip
        out[ia] += system.absorber_stiffness_n_m * 2.0 * tip_deflection_m

    system.applied_force = load
    try:
        q = static_equilibrium(system)
    finally:
        system.applied_force = None
    return q


def _energy_error(rotor_speed: float, dt: float, t_end: float, tip: float) -> float:
    """max |h - h0| over the run divided by the perturbation energy h0 - h(equilibrium)."""
    system = BladeSystem(_model(rotor_speed))
    n = system.n_dof
    zero = np.zeros(n)
    q_eq = static_equilibrium(system)
    q = _released(system, tip)
    r, M = np.zeros(n), np.zeros((n, n))
    system.evaluate(0.0, q, zero, zero, r, M, np.zeros((n, n)), np.zeros((n, n)))
    state = State.from_arrays(0.0, q, zero, np.linalg.solve(M, -r))
    # residual tolerance 1e-7 N (N m): its energy error per step ~ 1e-7 * |dq| is negligible
    integ = NewmarkIntegrator(system, state, dt, NewmarkParams(tol_residual=1e-7, max_iter=30))
    t2, t0, u = energies(system, q, zero)
    h0 = t2 - t0 + u
    _, t0_eq, u_eq = energies(system, q_eq, zero)
    perturbation = h0 - (u_eq - t0_eq)
    worst = 0.0
    for _ in range(round(t_end / dt)):
        st = integ.step()
        t2, t0, u = energies(system, st.q, st.q_dot)
        worst = max(worst, abs(t2 - t0 + u - h0))
    return worst / perturbation


@pytest.mark.slow
def test_nonrotating_energy_conserved() -> None:
    """(a) E = T2 + U within 5e-5 of E0 over 10 first-lag periods (1.5 s), dt = 1 ms."""
    assert _energy_error(0.0, 1e-3, 1.5, 0.025) < 5e-5


@pytest.mark.slow
def test_nonrotating_energy_error_second_order() -> None:
    """(a) Halving dt (resolving the axial modes) cuts the energy error by > 2.5x."""
    coarse = _energy_error(0.0, 5e-4, 0.3, 0.025)
    fine = _energy_error(0.0, 2.5e-4, 0.3, 0.025)
    assert coarse / fine > 2.5, (coarse, fine)


def test_linear_limit_energy_exact() -> None:
    """(a) The relative error is linear in the amplitude (cubic energy terms), i.e. it vanishes
    in the linear limit, where average acceleration is exactly conservative: < 3e-6 at 1 mm,
    ratio 3.5-7 between 5 mm and 1 mm, dt = 4 ms."""
    small = _energy_error(0.0, 4e-3, 0.6, 0.001)
    larger = _energy_error(0.0, 4e-3, 0.6, 0.005)
    assert small < 3e-6
    assert 3.5 < larger / small < 7.0, (small, larger)


@pytest.mark.slow
def test_rotating_jacobi_integral_conserved() -> None:
    """(b) 300 rpm: h = T2 - T0 + U within 2e-4 of the perturbation energy at dt = 2 ms over
    3 revolutions, falling 2.5x-5x at dt = 1 ms."""
    coarse = _energy_error(RPM300, 2e-3, 0.6, 0.025)
    fine = _energy_error(RPM300, 1e-3, 0.6, 0.025)
    assert coarse < 2e-4
    assert 2.5 < coarse / fine < 5.0, (coarse, fine)
