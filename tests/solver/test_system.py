"""Verification of the assembled system (solver.system.BladeSystem, paper Eq. 15).

1. Finite-difference checks of the ASSEMBLED tangents ``M = dr/dq_ddot``, ``C = dr/dq_dot``,
   ``K = dr/dq`` at random moderate states, for the configurations of the paper: a
   nonrotating cantilever; 300 rpm with collective and cyclic pitch, pretwist, cg offset and
   trapeze stiffness; free and sprung flap/lag/pitch hinges with offsets and precone; an
   absorber with ``y_a0 != 0``; modal structural damping.

   ``r`` is exactly linear in ``q_ddot`` and exactly quadratic in ``q_dot`` (``R_ddot = R_z
   z_ddot + R_zz z_dot z_dot``, ``R_dot = R_z z_dot``), so central differences in those are
   exact up to round-off for any step; in ``q`` the central difference has the truncation
   error ``h^2 r''' / 6``. Column ``j`` is perturbed by ``h_j = 100 s_j`` (q_ddot),
   ``10 s_j`` (q_dot), ``1e-4 s_j`` (q), with ``s_j`` the typical size of DOF j (m, rad) that
   also sets the random state (q ~ s, q_dot ~ 10 s, q_ddot ~ 100 s); the error of column j is
   measured against that column's largest entry, ``max_i |A_fd - A|_ij / max_i |A_ij|``
   (floored at the round-off level of the quotient, ``100 eps max|r| / h_j``, for columns that
   vanish). Tolerance 1e-6 (the brief's); the measured worst cases are 1e-9 to 4e-9.

2. Closed forms at rest: the nonrotating residual at ``q = 0`` vanishes (round-off of 1e-9 N on
   forces of 1e5 N); at 300 rpm the axial residual at ``q = 0`` is the consistent centrifugal
   load, summing with the clamped root's share to ``-m Omega^2 (R^2 - e^2) / 2`` (e the root
   offset); the one-element mass matrix at rest equals the textbook consistent matrices
   (Przemieniecki, *Theory of Matrix Structural Analysis*, 1968: Hermite beam with rotary
   inertia; cubic Lagrange bar; quadratic Lagrange torsion), to 1e-12 relative.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver.params import (
    Absorber,
    BladeModel,
    Hinge,
    HingeMode,
    Hinges,
    Rotor,
    StructuralDamping,
    load_preset,
)
from solver.system import BladeSystem

RPM300 = 300.0 * 2.0 * math.pi / 60.0  # rad/s
FD_RTOL = 1e-6
EPS = float(np.finfo(float).eps)

# Typical sizes of each DOF kind (m, rad, -) for the random states and the FD steps.
SIZE = {
    "u": 2e-3,
    "v": 0.05,
    "v'": 0.02,
    "w": 0.1,
    "w'": 0.03,
    "phi": 0.03,
    "beta": 0.05,
    "zeta": 0.03,
    "theta": 0.04,
    "y_a": 0.05,
}


def _base(n_elements: int = 4) -> BladeModel:
    return load_preset("uniform-blade").with_changes(n_elements=n_elements)


def _rich_segment(model: BladeModel) -> tuple:
    s = dataclasses.replace(
        model.segments[0], cg_offset_m=0.02, ea_ka2_nm2=2.0e4, pretwist_rad=math.radians(-8.0)
    )
    return (s,)


def _rotor(model: BladeModel, omega: float, radius: float | None = None) -> Rotor:
    r = model.rotor
    return Rotor(
        radius_m=r.radius_m if radius is None else radius,
        rotor_speed_rad_s=omega,
        n_blades=r.n_blades,
        chord_m=r.chord_m,
    )


def _hinged(
    mode_flap: HingeMode, mode_lag: HingeMode, mode_pitch: HingeMode, omega: float
) -> BladeModel:
    m = _base()
    hinges = Hinges(
        d_of_m=0.15,
        d_fl_m=0.1,
        d_lp_m=0.05,
        precone_rad=math.radians(2.5),
        flap=Hinge(mode_flap, 2.0e4 if mode_flap == "sprung" else 0.0, 50.0),
        lag=Hinge(mode_lag, 3.0e5 if mode_lag == "sprung" else 0.0, 800.0),
        pitch=Hinge(mode_pitch, 5.0e3 if mode_pitch == "sprung" else 0.0, 10.0),
    )
    seg = dataclasses.replace(_rich_segment(m)[0], x_end_m=6.0 - hinges.root_offset_m)
    return m.with_changes(segments=(seg,), hinges=hinges, rotor=_rotor(m, omega, 6.0))


def _case(name: str) -> tuple[BladeModel, float, tuple[float, float, float]]:
    """(model, t, (theta_0, theta_1c, theta_1s)) of each configuration."""
    no_pitch = (0.0, 0.0, 0.0)
    pitch = (math.radians(8.0), math.radians(2.0), math.radians(-3.0))
    undamped = StructuralDamping()
    m = _base()
    if name == "cantilever-nonrotating":
        return m.with_changes(damping=undamped), 0.0, no_pitch
    if name == "rotating-pitch":
        model = m.with_changes(segments=_rich_segment(m), rotor=_rotor(m, RPM300), damping=undamped)
        return model, 0.0137, pitch
    if name == "hinges-free":
        return _hinged("free", "free", "free", RPM300).with_changes(damping=undamped), 0.021, pitch
    if name == "hinges-sprung":
        model = _hinged("sprung", "sprung", "sprung", RPM300).with_changes(damping=undamped)
        return model, 0.021, pitch
    if name == "absorber":
        model = m.with_changes(
            segments=_rich_segment(m),
            rotor=_rotor(m, RPM300),
            absorber=Absorber(6.0, 6.6, 0.05, 5.1, initial_offset_m=0.04),
            damping=undamped,
        )
        return model, 0.009, pitch
    if name == "hinged-absorber-damped":
        model = _hinged("sprung", "free", "sprung", RPM300).with_changes(
            absorber=Absorber(6.0, 6.6, 0.05, 5.65, initial_offset_m=-0.03),
            damping=StructuralDamping(("1L", "2L"), 0.01),
        )
        return model, 0.03, pitch
    if name == "structural-damping":
        return m.with_changes(damping=StructuralDamping(("1L", "2L", "1F"), 0.02)), 0.0, no_pitch
    raise KeyError(name)


CASES = [
    "cantilever-nonrotating",
    "rotating-pitch",
    "hinges-free",
    "hinges-sprung",
    "absorber",
    "hinged-absorber-damped",
    "structural-damping",
]


def _system(name: str) -> tuple[BladeSystem, float]:
    model, t, (th0, th1c, th1s) = _case(name)
    system = BladeSystem(model)
    system.controls.collective_rad = th0
    system.controls.lateral_cyclic_rad = th1c
    system.controls.longitudinal_cyclic_rad = th1s
    return system, t


def _evaluate(system: BladeSystem, t: float, q, qd, qdd, tangents: bool = False):
    n = system.n_dof
    r = np.zeros(n)
    if not tangents:
        system.evaluate(t, q, qd, qdd, r, None, None, None)
        return r
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    system.evaluate(t, q, qd, qdd, r, M, C, K)
    return r, M, C, K


def _column_errors(A_fd: np.ndarray, A: np.ndarray, roundoff: np.ndarray) -> np.ndarray:
    """max_i |A_fd - A|_ij / max(max_i |A_ij|, roundoff_j / FD_RTOL) per column.

    ``roundoff_j = 100 eps max|r| / h_j`` is the round-off floor of the difference quotient:
    a column that vanishes up to round-off (e.g. axial columns of C without rotation) is thus
    checked in absolute terms at that level.
    """
    scale = np.maximum(np.max(np.abs(A), axis=0), roundoff / FD_RTOL)
    return np.max(np.abs(A_fd - A), axis=0) / scale


def _fd_check(name: str, seed: int) -> dict[str, float]:
    system, t = _system(name)
    rng = np.random.default_rng(seed)
    s = np.array([SIZE[k] for k in system.dofs.kinds])
    q = s * rng.uniform(-1.0, 1.0, s.size)
    qd = 10.0 * s * rng.uniform(-1.0, 1.0, s.size)  # ~ motions at 1.6 Hz and above
    qdd = 100.0 * s * rng.uniform(-1.0, 1.0, s.size)
    _, M, C, K = _evaluate(system, t, q, qd, qdd, tangents=True)
    # tangent-free residual must equal the one evaluated with tangents
    r_plain = _evaluate(system, t, q, qd, qdd)
    n = system.n_dof
    fd = {key: np.zeros((n, n)) for key in "MCK"}
    steps = {key: np.zeros(n) for key in "MCK"}
    for j in range(n):
        # r is linear in q_ddot and quadratic in q_dot: steps as large as the state itself
        # (exact differences, least round-off); in q a step 1e-4 of the DOF size.
        for key, base, h in (
            ("M", qdd, 100.0 * s[j]),
            ("C", qd, 10.0 * s[j]),
            ("K", q, 1e-4 * s[j]),
        ):
            steps[key][j] = h
            plus, minus = base.copy(), base.copy()
            plus[j] += h
            minus[j] -= h
            args_p = {"M": (q, qd, plus), "C": (q, plus, qdd), "K": (plus, qd, qdd)}[key]
            args_m = {"M": (q, qd, minus), "C": (q, minus, qdd), "K": (minus, qd, qdd)}[key]
            fd[key][:, j] = (_evaluate(system, t, *args_p) - _evaluate(system, t, *args_m)) / (
                2.0 * h
            )
    r_tan, *_ = _evaluate(system, t, q, qd, qdd, tangents=True)
    size_r = float(np.max(np.abs(r_tan)))
    errors = {
        key: float(np.max(_column_errors(fd[key], A, 100 * EPS * size_r / steps[key])))
        for key, A in zip("MCK", (M, C, K), strict=True)
    }
    errors["r"] = float(np.max(np.abs(r_plain - r_tan)) / np.max(np.abs(r_tan)))
    return errors


@pytest.mark.parametrize("name", CASES)
def test_assembled_tangents_match_finite_differences(name: str) -> None:
    """M, C, K of the assembly equal central differences of r within 1e-6 per column."""
    errors = _fd_check(name, seed=CASES.index(name) + 11)
    assert errors["r"] < 1e-14, errors
    for key in "MCK":
        assert errors[key] < FD_RTOL, (key, errors)


def test_tangents_nonzero_where_expected() -> None:
    """Guard against a vacuous check: rotation gives Coriolis C and centrifugal stiffening;
    the absorber couples y_a to v; structural damping fills the lag block of C."""
    system, t = _system("absorber")
    n = system.n_dof
    z = np.zeros(n)
    _, M, C, _ = _evaluate(system, t, z, z, z, tangents=True)
    ia, iv = system.dofs.absorber_index, system.dofs.node_dof(system.model.n_elements, "v")
    assert abs(M[ia, iv]) > 1.0  # ~ m_a N_v(x_a)
    assert np.max(np.abs(C - C.T)) > 1.0  # gyroscopic part is skew
    system2, _ = _system("structural-damping")
    _, _, C2, _ = _evaluate(system2, 0.0, np.zeros(system2.n_dof), z[: system2.n_dof],
                            z[: system2.n_dof], tangents=True)  # fmt: skip
    lag = system2.dofs.indices("v", "v'")
    assert np.max(np.abs(C2[np.ix_(lag, lag)])) > 0.0


# ------------------------------------------------------------------------------- at rest
def test_residual_at_rest_is_zero_nonrotating() -> None:
    """r(0, 0, 0) = 0 (hinges sprung and free, absorber with y_a0, damping, no rotation)."""
    model = _hinged("sprung", "free", "sprung", 0.0).with_changes(
        absorber=Absorber(6.0, 5.0, 0.1, 5.0, initial_offset_m=0.05),
        damping=StructuralDamping(("1L", "2L"), 0.01),
    )
    system = BladeSystem(model)
    z = np.zeros(system.n_dof)
    assert np.max(np.abs(_evaluate(system, 0.0, z, z, z))) < 1e-9


def _lagrange_root_share(e: float, le: float) -> float:
    """int_0^le (e + x) N_1(x / le) dx (m^2) for the cubic Lagrange root function
    N_1(xi) = -(9/2)(xi - 1/3)(xi - 2/3)(xi - 1): int N_1 = 1/8 and (by hand:
    N_1 = 1 - 11/2 xi + 9 xi^2 - 9/2 xi^3, so int xi N_1 = 1/2 - 11/6 + 9/4 - 9/10 = 1/60)."""
    return le * (e / 8.0 + le / 60.0)


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_centrifugal_axial_force_at_rest(offset: float) -> None:
    """At 300 rpm and q = 0 the axial residual entries plus the clamped root's consistent share
    sum to -m Omega^2 (R^2 - e^2) / 2 (the root tension of the undeformed blade), 1e-12."""
    m = _base(n_elements=5)
    seg = dataclasses.replace(m.segments[0], x_end_m=6.0 - offset)
    model = m.with_changes(
        segments=(seg,),
        hinges=Hinges(d_of_m=offset),
        rotor=_rotor(m, RPM300, 6.0),
        damping=StructuralDamping(),
    )
    system = BladeSystem(model)
    z = np.zeros(system.n_dof)
    r = _evaluate(system, 0.0, z, z, z)
    mass = seg.mass_kg_m
    total = float(np.sum(r[system.dofs.indices("u")]))
    root = -mass * RPM300**2 * _lagrange_root_share(offset, system.element_length_m)
    expected = -mass * RPM300**2 * (6.0**2 - offset**2) / 2.0
    assert total + root == pytest.approx(expected, rel=1e-12)
    # and nothing but axial load at rest in the plane of rotation (no pitch, no precone)
    others = np.setdiff1d(np.arange(system.n_dof), system.dofs.indices("u"))
    assert np.max(np.abs(r[others])) < 1e-9 * abs(expected)


def _textbook_element_mass(m: float, i_lag: float, i_flap: float, le: float) -> np.ndarray:
    """15 x 15 consistent mass of the element (local order of docs/solver-conventions.md)."""
    M = np.zeros((15, 15))
    bar = np.array(
        [[128, 99, -36, 19], [99, 648, -81, -36], [-36, -81, 648, 99], [19, -36, 99, 128]]
    ) * (m * le / 1680.0)
    L = le
    beam = np.array(
        [
            [156, 22 * L, 54, -13 * L],
            [22 * L, 4 * L * L, 13 * L, -3 * L * L],
            [54, 13 * L, 156, -22 * L],
            [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
        ]
    ) * (m * L / 420.0)
    rotary = np.array(
        [
            [36, 3 * L, -36, 3 * L],
            [3 * L, 4 * L * L, -3 * L, -L * L],
            [-36, -3 * L, 36, -3 * L],
            [3 * L, -L * L, -3 * L, 4 * L * L],
        ]
    ) / (30.0 * L)
    torsion = np.array([[4, 2, -1], [2, 16, 2], [-1, 2, 4]]) * (le / 30.0)
    M[0:4, 0:4] = bar
    M[4:8, 4:8] = beam + i_lag * rotary  # lag: rotary inertia int rho eta^2 (I_eta_eta)
    M[8:12, 8:12] = beam + i_flap * rotary  # flap: int rho zeta^2 (I_zeta_zeta)
    M[12:15, 12:15] = (i_lag + i_flap) * torsion  # polar moment I_eta_eta + I_zeta_zeta
    return M


def test_one_element_mass_matrix_is_textbook() -> None:
    """Assembled M at rest of a one-element cantilever = textbook consistent mass, 1e-12."""
    m = _base(n_elements=1).with_changes(damping=StructuralDamping())
    system = BladeSystem(m)
    n = system.n_dof
    z = np.zeros(n)
    _, M, _, _ = _evaluate(system, 0.0, z, z, z, tangents=True)
    seg = m.segments[0]
    ref = _textbook_element_mass(seg.mass_kg_m, seg.i_lag_kg_m, seg.i_flap_kg_m, m.length_m)
    idx = system.dofs.element_dofs[0]
    free = idx >= 0
    expected = np.zeros((n, n))
    expected[np.ix_(idx[free], idx[free])] = ref[np.ix_(free, free)]
    assert np.max(np.abs(M - expected)) < 1e-12 * np.max(np.abs(expected))


@pytest.mark.parametrize("rotating", [False, True])
def test_inertial_force_satisfies_lagrange_equations(rotating: bool) -> None:
    """The assembled inertial force derives from the kinetic energy of the discrete model.

    At q_ddot = 0, for T2 = 1/2 q_dot^T M(q) q_dot (M the assembled mass tangent), Lagrange's
    equations give the velocity terms ``f_v = (dM/dt) q_dot - 1/2 d(q_dot^T M q_dot)/dq``; in
    rotation the gyroscopic (Coriolis) force is the part linear in q_dot, ``C(q, 0) q_dot``,
    and the centrifugal force the part independent of q_dot, ``r(q, 0, 0)``. So
    ``r(q, q_dot, 0) - r(q, 0, 0) - C(q, 0) q_dot`` must equal ``f_v`` with dM/dq from central
    differences (h = 1e-4 s_j, truncation ~1e-8). Tolerance 1e-6 of max |f_v|.
    """
    model = _base(n_elements=3).with_changes(
        damping=StructuralDamping(),
        absorber=Absorber(6.0, 6.6, 0.0, 5.7, initial_offset_m=0.03),
        rotor=_rotor(_base(), RPM300 if rotating else 0.0),
        segments=_rich_segment(_base()),
    )
    system = BladeSystem(model)
    n = system.n_dof
    rng = np.random.default_rng(5)
    s = np.array([SIZE[k] for k in system.dofs.kinds])
    q = s * rng.uniform(-1.0, 1.0, n)
    qd = 10.0 * s * rng.uniform(-1.0, 1.0, n)
    z = np.zeros(n)
    r_v = _evaluate(system, 0.0, q, qd, z) - _evaluate(system, 0.0, q, z, z)
    _, _, C0, _ = _evaluate(system, 0.0, q, z, z, tangents=True)
    r_v -= C0 @ qd  # gyroscopic (Coriolis) part, zero without rotation
    m_dot = np.zeros((n, n))
    dT_dq = np.zeros(n)
    for k in range(n):
        h = 1e-4 * s[k]
        plus, minus = q.copy(), q.copy()
        plus[k] += h
        minus[k] -= h
        dM = (
            _evaluate(system, 0.0, plus, z, z, tangents=True)[1]
            - _evaluate(system, 0.0, minus, z, z, tangents=True)[1]
        ) / (2.0 * h)
        m_dot += dM * qd[k]
        dT_dq[k] = 0.5 * qd @ dM @ qd
    f_v = m_dot @ qd - dT_dq
    if not rotating:
        assert np.max(np.abs(C0)) < 1e-9 * np.max(np.abs(f_v))
    assert np.max(np.abs(r_v - f_v)) < 1e-6 * np.max(np.abs(f_v))
