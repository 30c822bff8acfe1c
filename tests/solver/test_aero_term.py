"""The aerodynamic force term (`solver.terms.aerodynamics`, paper Eq. 11-13).

1. Its tangents C and K against central differences of its own residual (M = 0), in forward
   flight (advance ratio, shaft angle, the three inflow states, an azimuth off the axes) on
   the sprung hinged blade with offsets and precone (the hinge rows) and on the hingeless
   blade with an absorber, a quarter-chord offset and a root cut-out; steps ``1e-4`` of the
   state sizes of ``test_system`` in q and in q_dot (the loads are nonlinear in both);
   tolerance 1e-6 per column as ``test_terms`` (measured 3e-8). The residual kernel equals
   the residual of the tangent kernel.
2. The section force against the slow twin of Eq. 11-13 (``tests/reference/
   naive_aero_section.py``: numpy rotation matrices, every derivative a central difference,
   the table through `solver.aero.airfoil.Airfoil.coefficients`) at random states of a hinged
   section in forward flight, reverse flow included; tolerance 1e-8 of the largest entry
   (the twin's differences; measured 6e-12).
3. Physics: a very stiff blade (the Sec. IV baseline with EI, GJ x 1000) in hover at 8 deg
   collective with uniform inflow lambda = 0.05, at its static equilibrium: the thrust of
   the term within 0.5 % of a numeric blade-element integral with the same table (measured
   0.04 %: Gauss points over the kinks of the table, the coning of 2.5 mm), and within 3 %
   of the closed form ``C_T = (sigma a / 2)(theta / 3 - lambda / 2)`` with the table's lift
   slope at the Mach number of 3/4 radius (measured 1.1 % low; the slope changes with Mach by
   19 % between M = 0 and the tip, which the closed form does not have).
4. Aerodynamic flap damping: about that equilibrium a flap velocity gives a generalized force
   against it (the power of the air loads on a rigid flap rate is negative, the aerodynamic
   damping matrix of the flap DOFs positive definite); its size, ``q_dot^T C q_dot`` per unit
   flap rate about the root, within 2 % of the blade-element integral of ``r^2 dF_p/du_p``
   with the table (measured 1.2 %), and within 20 % of the Lock-number damping ``rho a c
   Omega R^4 / 8`` of a constant lift slope (measured 13 % low: the table's slope varies
   with angle and Mach along the span).
5. The term's Gauss points (`aero.N_GAUSS` per element): on the coupled rotor in forward
   flight (``bench_aero.py``'s case, mu = 0.15, 8 deg, shaft -5 deg, Pitt-Peters inflow)
   at 8 azimuths of the second revolution, the generalized force and the disk loads of
   N_GAUSS points against 32 points: within 2e-3 of the largest entry of Q_A (measured
   8e-4) and 1e-3 of the thrust and its moment (measured 4e-4); 16 points agree with 32 to
   1e-4 (measured 4e-5 and 2e-5: the reference is converged). Not better: the loads are
   bilinear in the table's 1-deg cells and Mach columns, kinked at every grid line, so the
   quadrature converges algebraically (3 points: 2e-3 and 8e-4, 2 points: 9e-3 and 1e-3;
   `benchmarks/README.md`).
6. Off by default: no preset has the term active, so every structural result is as before;
   the flight inputs of RotorSimulation reach the term's inputs when it is on, and the inputs
   survive a repack of the terms. The ``[aerodynamics]`` fields by their TOML paths, the root
   cut-out at the Gauss points, bad values refused naming the field.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver.aero.airfoil import load_airfoil
from solver.aero.section import SPEED_OF_SOUND_M_S
from solver.kinematics import T_tps
from solver.modes import static_equilibrium
from solver.overrides import apply_changes
from solver.params import (
    BladeModel,
    ParameterError,
    StructuralDamping,
    available_presets,
    load_preset,
)
from solver.simulation import Inputs, RotorSimulation
from solver.system import BladeSystem
from solver.terms import aerodynamics as aero
from solver.terms._packing import PackedTerms, TermSetup
from tests.reference.naive_aero_section import section_generalized_force
from tests.solver.test_system import EPS, FD_RTOL, SIZE, _column_errors
from tests.solver.test_system import _case as system_case
from tests.solver.test_terms import _packed, _term_functions

FORWARD_FLIGHT = {
    aero.INPUT_ADVANCE_RATIO: 0.3,
    aero.INPUT_SHAFT_ANGLE: math.radians(-5.0),
    aero.INPUT_LAMBDA_0: 0.05,
    aero.INPUT_LAMBDA_1S: 0.01,
    aero.INPUT_LAMBDA_1C: 0.02,
    **dict(enumerate(T_tps(math.radians(2.0), math.radians(-1.5))[2], aero.INPUT_TPP_NORMAL)),
}


def _in_the_air(model: BladeModel, **changes) -> BladeModel:
    return model.with_changes(aerodynamics_enabled=True, **changes)


def _forward_flight_case(name: str) -> tuple[BladeSystem, PackedTerms]:
    model, t, (th0, th1c, th1s) = system_case(name)
    model = _in_the_air(model, aerodynamic_center_offset_m=0.03, aerodynamic_root_cutout_m=0.3)
    system = BladeSystem(model)
    system.controls.collective_rad = th0
    system.controls.lateral_cyclic_rad = th1c
    system.controls.longitudinal_cyclic_rad = th1s
    packed = _packed(system, t)
    packed.step[1] = 1.1  # azimuth (rad): off the axes
    inputs = packed.array("aerodynamics", aero.INPUTS)
    for k, v in FORWARD_FLIGHT.items():
        inputs[k] = v
    return system, packed


@pytest.mark.parametrize("case", ["hinges-sprung", "absorber"])
def test_tangents_match_finite_differences_in_forward_flight(case: str) -> None:
    system, packed = _forward_flight_case(case)
    n = system.n_dof
    rng = np.random.default_rng(3)
    s = np.array([SIZE[k] for k in system.dofs.kinds])
    q, qd = s * rng.uniform(-1, 1, n), 10 * s * rng.uniform(-1, 1, n)
    qdd = 100 * s * rng.uniform(-1, 1, n)
    residual, tangent = _term_functions(packed, "aerodynamics", n)
    r_tan, M, C, K = tangent(q, qd, qdd)
    size_r = float(np.max(np.abs(r_tan)))
    assert size_r > 0.0
    assert float(np.max(np.abs(residual(q, qd, qdd) - r_tan))) <= 1e-12 * size_r
    assert not M.any()
    for A, which in ((C, 1), (K, 0)):
        fd, steps = np.zeros((n, n)), 1e-4 * s
        for j in range(n):
            plus = [q.copy(), qd.copy(), qdd.copy()]
            minus = [q.copy(), qd.copy(), qdd.copy()]
            plus[which][j] += steps[j]
            minus[which][j] -= steps[j]
            fd[:, j] = (residual(*plus) - residual(*minus)) / (2.0 * steps[j])
        assert float(np.max(_column_errors(fd, A, 100 * EPS * size_r / steps))) < FD_RTOL


def _work() -> tuple[np.ndarray, ...]:
    return (
        np.zeros((8, 9)), np.zeros((3, 3)), np.zeros((3, 3, 9)), np.zeros(9), np.zeros((9, 9)),
        np.zeros((4, 9)), np.zeros(3), np.zeros(10), np.zeros((3, 10, 10)),
    )  # fmt: skip


@pytest.mark.parametrize("seed", range(6))
def test_section_force_matches_the_slow_twin_of_eq_11_13(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    size = np.array([0.05, 0.03, 0.1, 2e-3, 0.05, 0.1, 0.02, 0.03, 0.03])
    z = size * rng.uniform(-1, 1, 9)
    z[2] += math.radians(8.0)
    zd = 10 * size * rng.uniform(-1, 1, 9)
    geometry = np.array([0.0, 0.2, 0.1, 0.15, 6.0, 0.45, 0.4, 0.03])
    tpp = (math.radians(3.0), math.radians(-2.0)) if seed % 2 else (0.0, 0.0)
    normal = T_tps(*tpp)[2]
    inputs = np.array(
        [1.1, SPEED_OF_SOUND_M_S, 0.35, math.radians(-4.0), 0.04, 0.01, -0.02, *normal]
    )
    psi = rng.uniform(0, 2 * math.pi) if seed else 3 * math.pi / 2  # seed 0: retreating side
    x = 0.3 if seed == 0 else rng.uniform(0.3, 5.5)  # seed 0: in the reverse-flow circle
    omega, twist = 31.4, rng.uniform(-0.1, 0.1)
    airfoil = load_airfoil("naca0012")
    work = _work()
    air = aero.air_velocity(geometry, inputs, psi, omega)
    aero.section_force(
        z, zd, x, twist, geometry, inputs, aero.pack_airfoil(airfoil), air, omega, False, *work
    )
    fz = work[-2][:9]

    def coefficients(alpha: float, mach: float) -> tuple[float, float, float]:
        cl, cd, cm = airfoil.coefficients(alpha, mach)
        return float(cl), float(cd), float(cm)

    Q, info = section_generalized_force(
        z, zd, x=x, theta_t=twist, d_of=0.2, d_fl=0.1, d_lp=0.15, radius=6.0, chord=0.4,
        ac_offset=0.03, omega=omega, psi=psi, rho=1.1, speed_of_sound=SPEED_OF_SOUND_M_S,
        mu=0.35, shaft_angle=math.radians(-4.0), inflow=(0.04, 0.01, -0.02),
        coefficients=coefficients, tip_path_plane=tpp,
    )  # fmt: skip
    if seed == 0:
        assert info["u_t"] < 0.0  # reverse flow
    assert np.max(np.abs(fz + Q)) <= 1e-8 * np.max(np.abs(Q))


# ------------------------------------------------------------------------------- hover physics
THETA, LAMBDA = math.radians(8.0), 0.05


def _stiff_hover() -> tuple[BladeSystem, np.ndarray]:
    model = load_preset("stiff-inplane-baseline")
    segments = tuple(
        dataclasses.replace(
            s,
            ei_flap_nm2=1e3 * s.ei_flap_nm2,
            ei_lag_nm2=1e3 * s.ei_lag_nm2,
            gj_nm2=1e3 * s.gj_nm2,
            ea_n=10 * s.ea_n,
        )
        for s in model.segments
    )
    model = _in_the_air(model, segments=segments, damping=StructuralDamping())
    system = BladeSystem(model, structural_damping=np.zeros((0, 0)))
    system.controls.collective_rad = THETA
    inputs = system.aerodynamic_inputs
    assert inputs is not None
    inputs[aero.INPUT_LAMBDA_0] = LAMBDA
    return system, static_equilibrium(system)


def _thrust(system: BladeSystem, q: np.ndarray) -> float:
    """The vertical air load on the blade (N, up), summed at the term's Gauss points."""
    return _thrust_and_moment(system, q)[0]


def _thrust_and_moment(system: BladeSystem, q: np.ndarray) -> tuple[float, float]:
    """The vertical air load (N, up) and its first moment ``sum (r / R) dT`` (N), r the radius
    of each Gauss point."""
    radius = system.model.rotor.radius_m
    get = lambda slot: system.term_array("aerodynamics", slot)  # noqa: E731
    J, x, wl, twist = get(aero.JACOBIAN), get(aero.STATION), get(aero.WEIGHT), get(aero.TWIST)
    geometry, inputs, airfoil = get(aero.GEOMETRY), get(aero.INPUTS), get(aero.AIRFOIL)
    work = _work()
    air = aero.air_velocity(geometry, inputs, 0.0, system.rotor_speed_rad_s)
    thrust = moment = 0.0
    for e in range(system.model.n_elements):
        idx = [*system.dofs.hinge_index, *system.dofs.element_dofs[e]]
        loc = np.array([q[k] if k >= 0 else 0.0 for k in idx])
        loc[2] += THETA
        for g in range(x.shape[1]):
            aero.section_force(
                J[g] @ loc, np.zeros(9), x[e, g], twist[e, g], geometry, inputs, airfoil, air,
                system.rotor_speed_rad_s, False, *work,
            )  # fmt: skip
            thrust += wl[e, g] * work[6][2]
            moment += wl[e, g] * work[6][2] * x[e, g] / radius  # hingeless: radius = x
    return thrust, moment


def test_stiff_blade_hover_thrust_is_blade_element_theory() -> None:
    system, q0 = _stiff_hover()
    assert np.max(np.abs(q0)) < 5e-3  # a rigid blade (2.5 mm of coning at the tip)
    model = system.model
    R, c, omega, rho = model.rotor.radius_m, model.rotor.chord_m, system.rotor_speed_rad_s, 1.225
    thrust = _thrust(system, q0)
    airfoil = load_airfoil("naca0012")
    r = np.linspace(1e-6, R, 4001)
    u_t, u_p = omega * r, LAMBDA * omega * R
    speed, inflow_angle = np.hypot(u_t, u_p), np.arctan2(u_p, u_t)
    cl, cd, _ = airfoil.coefficients(THETA - inflow_angle, speed / SPEED_OF_SOUND_M_S)
    blade_element = np.trapezoid(
        0.5 * rho * speed**2 * c * (cl * np.cos(inflow_angle) - cd * np.sin(inflow_angle)), r
    )
    assert thrust == pytest.approx(blade_element, rel=5e-3)
    mach = 0.75 * omega * R / SPEED_OF_SOUND_M_S
    h = math.radians(2.0)
    slope = float(airfoil.coefficients(h, mach)[0] - airfoil.coefficients(-h, mach)[0]) / (2 * h)
    sigma = c / (math.pi * R)  # the one blade's solidity: thrust per blade
    closed_form = 0.5 * sigma * slope * (THETA / 3 - LAMBDA / 2)
    assert thrust / (rho * math.pi * R**2 * (omega * R) ** 2) == pytest.approx(
        closed_form, rel=0.03
    )


@pytest.mark.parametrize("tangents", [False, True], ids=["residual", "with-tangents"])
def test_evaluation_leaves_the_blade_thrust_and_its_moment(tangents: bool) -> None:
    """The slot DISK after an evaluation, residual only or with the tangents (the inflow's
    forcing must not depend on which: newton="full" evaluates only with tangents): the thrust
    of the Gauss-point loads and its first moment ``int (r / R) dT`` (the rotor forcing of
    the inflow), against `_thrust`'s independent sum; tolerance 1e-12 relative (the same sums
    in another order)."""
    system, q0 = _stiff_hover()
    model = system.model
    n = system.n_dof
    disk = system.term_array("aerodynamics", aero.DISK)
    disk[:] = np.nan  # whatever an earlier evaluation left
    tangent_out = [np.zeros((n, n)) if tangents else None for _ in range(3)]
    system.evaluate(0.0, q0, np.zeros(n), np.zeros(n), np.zeros(n), *tangent_out)
    assert model.hinges.root_offset_m == 0.0
    thrust, moment = _thrust_and_moment(system, q0)
    assert thrust > 1000.0  # N: 8 deg of collective at 300 rpm
    assert disk[0] == pytest.approx(thrust, rel=1e-12)
    assert disk[1] == pytest.approx(moment, rel=1e-12)
    assert 0.6 * thrust < moment < thrust  # the loads grow outboard


def test_flap_velocity_meets_aerodynamic_damping() -> None:
    system, q0 = _stiff_hover()
    n = system.n_dof
    r, M, C, K = np.zeros(n), *(np.zeros((n, n)) for _ in range(3))
    zero = np.zeros(n)
    for name in ("elastic", "inertia"):  # the aero term alone (no C_s either)
        system.terms.set_active(name, False)
    system.evaluate(0.0, q0, zero, zero, r, M, C, K)
    flap = [k for k, kind in enumerate(system.dofs.kinds) if kind in ("w", "w'")]
    C_flap = C[np.ix_(flap, flap)]
    assert np.all(np.linalg.eigvalsh(0.5 * (C_flap + C_flap.T)) > 0.0)
    # a rigid flap rate about the root: w_dot = x beta_dot, w'_dot = beta_dot
    beta_dot = 0.01
    qd = np.zeros(n)
    length = system.element_length_m
    for e, dofs in enumerate(system.dofs.element_dofs):
        for a, station in ((8, e * length), (9, None), (10, (e + 1) * length), (11, None)):
            if dofs[a] >= 0:
                qd[dofs[a]] = beta_dot * (1.0 if station is None else station)
    r_moving = np.zeros(n)
    system.evaluate(0.0, q0, qd, zero, r_moving, None, None, None)
    power = -float((r_moving - r) @ qd)  # of the air loads: Q_A . q_dot
    assert power < 0.0
    damping = float(qd @ C @ qd) / beta_dot**2  # N m s per rad, about the root
    assert -power / beta_dot**2 == pytest.approx(damping, rel=1e-3)
    # the blade-element flap damping with the table: -int r dF_p/du_p r dr
    model = system.model
    R, c, omega = model.rotor.radius_m, model.rotor.chord_m, system.rotor_speed_rad_s
    airfoil = load_airfoil("naca0012")
    x = np.linspace(1e-4, R, 4001)
    u_t, u_p, h = omega * x, LAMBDA * omega * R, 1e-3

    def normal_force(up: np.ndarray) -> np.ndarray:
        speed = np.hypot(u_t, up)
        cl, cd, _ = airfoil.coefficients(THETA + np.arctan2(-up, u_t), speed / SPEED_OF_SOUND_M_S)
        return 0.5 * 1.225 * c * speed * (cl * u_t - cd * up)

    derivative = (normal_force(u_p + h * x) - normal_force(u_p - h * x)) / (2 * h)
    blade_element = -float(np.trapezoid(derivative * x, x))
    assert damping == pytest.approx(blade_element, rel=0.02)
    # and the Lock-number damping rho a c Omega R^4 / 8 of a constant lift slope, roughly
    mach, h = 0.75 * omega * R / SPEED_OF_SOUND_M_S, math.radians(2.0)
    slope = float(airfoil.coefficients(h, mach)[0] - airfoil.coefficients(-h, mach)[0]) / (2 * h)
    assert damping == pytest.approx(1.225 * slope * c * omega * R**4 / 8, rel=0.2)


# --------------------------------------------------------------------------------- quadrature
def _aero_forces_at_gauss_count(
    system: BladeSystem, states: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]], g: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """-Q_A (the term's residual) and the slot DISK at each state, the terms packed again with
    g Gauss points per element."""
    n = system.n_dof
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(aero, "N_GAUSS", g)
        system.structural_damping = system.structural_damping.copy()  # repacks the terms
    assert system.term_array("aerodynamics", aero.WEIGHT).shape[1] == g
    out = []
    for t, q, qd, qdd in states:
        with_air, without = np.zeros(n), np.zeros(n)
        system.evaluate(t, q, qd, qdd, with_air, None, None, None)
        disk = system.term_array("aerodynamics", aero.DISK).copy()
        system.terms.set_active("aerodynamics", False)
        system.evaluate(t, q, qd, qdd, without, None, None, None)
        system.terms.set_active("aerodynamics", True)
        out.append((with_air - without, disk))
    return out


def test_gauss_points_integrate_the_air_loads_of_forward_flight() -> None:
    sim = RotorSimulation.from_preset(
        "stiff-inplane-1rev-absorber", azimuth_step_deg=1.0, changes={"aerodynamics.enabled": True}
    )
    flight = Inputs(
        collective_rad=math.radians(8.0), advance_ratio=0.15, shaft_angle_rad=math.radians(-5.0)
    )
    sim.run(360, inputs=flight)
    states = []
    for k in range(360):
        sim.step()
        if k % 45 == 0:
            st = sim.state
            states.append((st.t, st.q.copy(), st.q_dot.copy(), st.q_ddot.copy()))
    system = sim.system
    used = _aero_forces_at_gauss_count(system, states, aero.N_GAUSS)
    fine = _aero_forces_at_gauss_count(system, states, 16)
    reference = _aero_forces_at_gauss_count(system, states, 32)
    for (Q, disk), (Q_16, disk_16), (Q_ref, disk_ref) in zip(used, fine, reference, strict=True):
        size = float(np.max(np.abs(Q_ref)))
        assert disk_ref[0] > 5000.0  # N: a loaded blade
        assert float(np.max(np.abs(Q - Q_ref))) <= 2e-3 * size
        np.testing.assert_allclose(disk, disk_ref, rtol=1e-3)
        assert float(np.max(np.abs(Q_16 - Q_ref))) <= 1e-4 * size
        np.testing.assert_allclose(disk_16, disk_ref, rtol=1e-4)


# ------------------------------------------------------------------------------ off by default
def test_no_preset_has_the_air_loads_on() -> None:
    for name in available_presets():
        model = load_preset(name)
        assert not model.aerodynamics_enabled
        setup = TermSetup(model, BladeSystem(model).dofs, np.zeros((1, 1)))
        assert aero.pack(setup) is None


def test_flight_inputs_reach_the_term_and_survive_a_repack() -> None:
    sim = RotorSimulation.from_preset(
        "stiff-inplane-baseline", changes={"aerodynamics.enabled": True, "mesh.n_elements": 4}
    )
    inputs = sim.system.aerodynamic_inputs
    assert inputs is not None
    assert inputs[aero.INPUT_DENSITY] == 1.225
    assert inputs[aero.INPUT_SPEED_OF_SOUND] == SPEED_OF_SOUND_M_S
    sim.step(Inputs(advance_ratio=0.2, shaft_angle_rad=-0.05, air_density_kg_m3=1.0))
    inputs = sim.system.aerodynamic_inputs
    assert inputs is not None
    assert (inputs[aero.INPUT_DENSITY], inputs[aero.INPUT_ADVANCE_RATIO]) == (1.0, 0.2)
    assert inputs[aero.INPUT_SHAFT_ANGLE] == -0.05
    inputs[aero.INPUT_LAMBDA_0] = 0.04
    sim.system.structural_damping = sim.system.structural_damping.copy()  # repacks the terms
    kept = sim.system.aerodynamic_inputs
    assert kept is not None
    assert kept[aero.INPUT_LAMBDA_0] == 0.04 and kept[aero.INPUT_ADVANCE_RATIO] == 0.2
    assert BladeSystem(load_preset("stiff-inplane-baseline")).aerodynamic_inputs is None


def test_aerodynamics_table_of_a_preset() -> None:
    model = apply_changes(
        load_preset("stiff-inplane-baseline"),
        {
            "aerodynamics.enabled": True,
            "aerodynamics.ac_offset_m": 0.02,
            "aerodynamics.root_cutout_m": 1.0,
        },
    )
    assert model.aerodynamics_enabled
    assert (model.aerodynamic_center_offset_m, model.aerodynamic_root_cutout_m) == (0.02, 1.0)
    assert apply_changes(model, {"damping.ratio": 0.02}).aerodynamics_enabled  # kept
    system = BladeSystem(model)
    weight = system.term_array("aerodynamics", aero.WEIGHT)
    station = system.term_array("aerodynamics", aero.STATION)
    assert np.all((weight == 0.0) == (station < 1.0))  # the hinges sit at the hub centre
    for change, field in (
        ({"aerodynamics.enabled": "yes"}, "aerodynamics.enabled"),
        ({"aerodynamics.root_cutout_m": 7.0}, "aerodynamics.root_cutout_m"),
        ({"aerodynamics.root_cutout_m": -1.0}, "aerodynamics.root_cutout_m"),
        ({"aerodynamics.ac_offset_m": math.nan}, "aerodynamics.ac_offset_m"),
        ({"aerodynamics.lift_slope": 6.0}, "aerodynamics"),
    ):
        with pytest.raises(ParameterError, match=field):
            apply_changes(model, change)
