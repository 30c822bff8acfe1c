"""Tests of solver.inertia: generalized inertial forces and tangents (Eq. 5-10, 14).

References, per test: the slow naive twin (tests/reference/naive_inertia.py: Eq. 5 typed
literally, acceleration by numerical time differentiation of the inertial position, dr/dz by
finite differences, point-mass cross-section quadrature), finite differences of the kernel's
own residual for every tangent, and closed forms derived in the docstrings.

Residual convention (docs/solver-conventions.md): f_I = integral rho a . dr/dz = -Q^T.
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np
import pytest

from solver import inertia
from solver._inertia_generated import (
    section_inertia_kernel,
    section_inertia_kernel_hingeless,
    section_inertia_residual_kernel,
    section_inertia_residual_kernel_hingeless,
)
from tests.reference import naive_inertia as nv

HINGES: dict[str, Any] = {"d_of": 0.12, "d_fl": 0.08, "d_lp": 0.15}
HV: tuple[float, float, float] = (0.12, 0.08, 0.15)  # HINGES values, positional
# A section with a cg ahead of the pitch axis and a non-principal inertia (kg/m, kg, kg m).
SECTION: dict[str, Any] = {
    "m": 10.0,
    "S_eta": 10.0 * 0.03,
    "S_zeta": 10.0 * -0.004,
    "I_eta_eta": 0.2,
    "I_zeta_zeta": 0.05,
    "I_eta_zeta": 0.01,
}
THIN: dict[str, Any] = {
    k: (v if k == "m" else 0.0) for k, v in SECTION.items()
}  # mass on the pitch axis
OMEGA, OMEGA_DOT = 30.0, 4.0


def random_motion(rng: np.random.Generator, n: int = 9):
    """Moderate angles and deflections, rates ~ Omega-scale motion."""
    z = rng.uniform(-0.3, 0.3, n)
    z[3:6] *= 0.2  # u, v, w (m)
    z[6:8] *= 0.4  # slopes
    zd = rng.uniform(-2.0, 2.0, n)
    zdd = rng.uniform(-20.0, 20.0, n)
    if n == 10:  # absorber stroke (m) and its rates
        z[9], zd[9], zdd[9] = 0.03, 0.4, 5.0
    return z, zd, zdd


def sec(z, zd, zdd, x=2.3, theta_t=0.1, omega=OMEGA, omega_dot=OMEGA_DOT, **over):
    kw: dict[str, Any] = {**HINGES, **SECTION, **over}
    return inertia.section_inertia(
        z, zd, zdd, x=x, theta_t=theta_t, Omega=omega, Omega_dot=omega_dot, **kw
    )


ABS: dict[str, Any] = {"x_a": 5.8, "y_a0": -0.04, "m_a": 6.0, "theta_t": 0.05, **HINGES}


def absorber(za, zad, zadd, omega=OMEGA, omega_dot=OMEGA_DOT):
    return inertia.absorber_inertia(za, zad, zadd, Omega=omega, Omega_dot=omega_dot, **ABS)


PM: dict[str, Any] = {
    "x": 6.0,
    "eta": 0.06,
    "zeta_s": -0.01,
    "mass": 3.0,
    "theta_t": -0.1,
    **HINGES,
}


def pmass(z, zd, zdd, omega=OMEGA, omega_dot=OMEGA_DOT):
    return inertia.point_mass_inertia(z, zd, zdd, Omega=omega, Omega_dot=omega_dot, **PM)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b| (max-norm relative error)."""
    return float(np.abs(a - b).max() / np.abs(b).max())


# --------------------------------------------------------------------------------------------
# Against the naive twin
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_section_matches_naive_twin(seed: int) -> None:
    """f_I and M of a section against the naive twin (4-point section quadrature, 8th-order FD
    in time and in z; its own error is ~1e-11): max-norm relative tolerance 1e-8."""
    z, zd, zdd = random_motion(np.random.default_rng(seed))
    f, mm, _, _ = sec(z, zd, zdd)
    moments = (10.0, 0.3, -0.04, 0.2, 0.05, 0.01)  # SECTION values
    assert moments == tuple(SECTION.values())
    fn, mn = nv.section_force(z, zd, zdd, 2.3, *HV, 0.1, moments, OMEGA, OMEGA_DOT)
    assert rel_err(f, fn) < 1e-8
    assert rel_err(mm, mn) < 1e-8


@pytest.mark.parametrize("seed", [4, 5])
def test_absorber_matches_naive_twin(seed: int) -> None:
    """Absorber (Eq. 14, y_a as 10th variable) f and M against the naive twin (rel. 1e-8)."""
    za, zad, zadd = random_motion(np.random.default_rng(seed), 10)
    f, mm, _, _ = absorber(za, zad, zadd)
    fn, mn = nv.absorber_force(
        za,
        zad,
        zadd,
        ABS["x_a"],
        *HV,
        ABS["theta_t"],
        ABS["y_a0"],
        ABS["m_a"],
        OMEGA,
        OMEGA_DOT,
    )
    assert rel_err(f, fn) < 1e-8
    assert rel_err(mm, mn) < 1e-8


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_hingeless_residual_kernel(seed: int) -> None:
    """`section_inertia_residual_kernel_hingeless` (three hinges locked: zeta = 0, beta the
    precone, no hinge rates; the pitch theta with its rates) against the naive twin (rel.
    1e-8 on f[3:9], as above) and the general residual kernel (1e-12); f[0:3] = 0."""
    z, zd, zdd = random_motion(np.random.default_rng(seed))
    z[1], zd[:2], zdd[:2] = 0.0, 0.0, 0.0
    trig = (np.cos(z[0]), np.sin(z[0]), 1.0, 0.0, np.cos(z[2]), np.sin(z[2]))
    args = (2.3, *HV, 0.1, *SECTION.values(), OMEGA, OMEGA_DOT)
    f_h, f_g = np.full(9, np.nan), np.zeros(9)
    section_inertia_residual_kernel_hingeless(z, zd, zdd, trig, *args, f_h)
    section_inertia_residual_kernel(z, zd, zdd, trig, *args, f_g)
    fn, _ = nv.section_force(z, zd, zdd, 2.3, *HV, 0.1, tuple(SECTION.values()), OMEGA, OMEGA_DOT)
    np.testing.assert_array_equal(f_h[:3], 0.0)
    assert rel_err(f_h[3:], fn[3:]) < 1e-8
    assert rel_err(f_h[3:], f_g[3:]) < 1e-12


@pytest.mark.parametrize("seed", [13, 14])
def test_hingeless_tangent_kernel(seed: int) -> None:
    """`section_inertia_kernel_hingeless` equals the general kernel on the beam variables
    (f, M, C, K [3:9, 3:9], 1e-12 of the largest entry) under the hingeless constraints
    (zeta = 0, no hinge rates), with zero hinge rows and columns; its tangents are checked
    against finite differences of the assembled residual in tests/solver/test_system.py."""
    z, zd, zdd = random_motion(np.random.default_rng(seed))
    z[1], zd[:2], zdd[:2] = 0.0, 0.0, 0.0
    trig = (np.cos(z[0]), np.sin(z[0]), 1.0, 0.0, np.cos(z[2]), np.sin(z[2]))
    args = (2.3, *HV, 0.1, *SECTION.values(), OMEGA, OMEGA_DOT)
    general = [np.zeros(9)] + [np.zeros((9, 9)) for _ in range(3)]
    hingeless = [np.full(9, np.nan)] + [np.full((9, 9), np.nan) for _ in range(3)]
    section_inertia_kernel(z, zd, zdd, *args, *general)
    section_inertia_kernel_hingeless(z, zd, zdd, trig, *args, *hingeless)
    for g, h in zip(general, hingeless, strict=True):
        beam = (slice(3, 9),) * g.ndim
        assert float(np.max(np.abs(h[beam] - g[beam]))) <= 1e-12 * float(np.max(np.abs(g)))
        h[beam] = 0.0
        np.testing.assert_array_equal(h, 0.0)


def test_point_mass_matches_naive_twin() -> None:
    """Point mass at fixed (eta, zeta_s) against the naive point-mass force (rel. 1e-8)."""
    z, zd, zdd = random_motion(np.random.default_rng(9))

    def pos(q):
        return nv.position(q, PM["x"], PM["eta"], PM["zeta_s"], *HV, PM["theta_t"])

    f, mm, _, _ = pmass(z, zd, zdd)
    fn, mn = nv.point_mass_force(pos, PM["mass"], z, zd, zdd, OMEGA, OMEGA_DOT)
    assert rel_err(f, fn) < 1e-8
    assert rel_err(mm, mn) < 1e-8


# --------------------------------------------------------------------------------------------
# Tangents against finite differences of the kernel's residual
# --------------------------------------------------------------------------------------------


def fd_tangents(fun, z, zd, zdd):
    """Central differences of f: in z_ddot (f linear: exact, step 1e-2), z_dot (f quadratic:
    exact, step 1e-3) and z (4th-order stencil, step 1e-4; truncation ~1e-14)."""
    n = z.size
    out = []
    for which, h, fourth in ((2, 1e-2, False), (1, 1e-3, False), (0, 1e-4, True)):
        jac = np.zeros((n, n))
        for j in range(n):

            def ev(step, which=which, j=j):
                args = [z.copy(), zd.copy(), zdd.copy()]
                args[which][j] += step
                return fun(*args)[0].copy()

            if fourth:
                jac[:, j] = (8 * (ev(h) - ev(-h)) - (ev(2 * h) - ev(-2 * h))) / (12 * h)
            else:
                jac[:, j] = (ev(h) - ev(-h)) / (2 * h)
        out.append(jac)
    return out  # [M, C, K]


CASES = {
    "section": (sec, 9),
    "section_thin": (lambda z, zd, zdd: sec(z, zd, zdd, **THIN), 9),
    "absorber": (absorber, 10),
    "point_mass": (pmass, 9),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("seed", [10, 11])
def test_tangents_match_finite_differences(case: str, seed: int) -> None:
    """M = df/dz_ddot, C = df/dz_dot, K = df/dz at random states, nonzero Omega and Omega_dot:
    max-norm relative tolerance 1e-7 (M, C: round-off only; K: 4th-order FD)."""
    fun, n = CASES[case]
    z, zd, zdd = random_motion(np.random.default_rng(seed), n)
    _, mm, cc, kk = fun(z, zd, zdd)
    m_fd, c_fd, k_fd = fd_tangents(fun, z, zd, zdd)
    assert rel_err(mm, m_fd) < 1e-9
    assert rel_err(cc, c_fd) < 1e-8
    assert rel_err(kk, k_fd) < 1e-7


@pytest.mark.parametrize("case", list(CASES))
def test_mass_symmetric_psd_and_gyroscopic_c(case: str) -> None:
    """M is symmetric positive semidefinite (Eq. 8: integral of dr/dz^T dr/dz). At z_dot = 0,
    C = 2 int rho (omega x r_j) . r_i is antisymmetric (gyroscopic), since (w x a).b =
    -(w x b).a: |C + C^T| <= 1e-12 max|C|."""
    fun, n = CASES[case]
    z, _, zdd = random_motion(np.random.default_rng(20), n)
    _, mm, cc, _ = fun(z, np.zeros(n), zdd)
    np.testing.assert_array_equal(mm, mm.T)
    assert np.linalg.eigvalsh(mm).min() > -1e-12 * np.abs(mm).max()
    assert np.abs(cc + cc.T).max() <= 1e-12 * np.abs(cc).max()
    assert np.abs(cc).max() > 1.0  # Coriolis coupling is present


# --------------------------------------------------------------------------------------------
# Closed forms
# --------------------------------------------------------------------------------------------

ZERO = np.zeros(9)


def test_centrifugal_axial_force() -> None:
    """Undeformed, zero angles, at rest in the rotating frame: a = omega x (omega x r) =
    -Omega^2 (x + d_of + d_fl + d_lp) e_x and dr/du = e_x, so f_u = -m Omega^2 (x + offsets)
    (tension reacted by the structure; sign of f_I = -Q^T). Other components vanish because
    dr/dz_i is orthogonal to e_x for i != u. Tol 1e-13 relative."""
    x = 2.0
    f, _, _, _ = sec(ZERO, ZERO, ZERO, x=x, omega_dot=0.0, **THIN)
    expected_u = -THIN["m"] * OMEGA**2 * (x + sum(HINGES.values()))
    assert f[3] == pytest.approx(expected_u, rel=1e-13)
    assert np.abs(np.delete(f, 3)).max() <= 1e-13 * abs(expected_u)


def test_euler_force_from_rotor_acceleration() -> None:
    """Omega_dot only: a = Omega_dot e_z x r = Omega_dot (x + offsets) e_y, so f_v =
    m Omega_dot (x + offsets) and f_zeta = a . dr/dzeta = -m Omega_dot (x + offsets)(x + d_lp)
    with dr/dzeta = -(x + d_lp) e_y (lag is positive against the rotation). Tol 1e-13."""
    x, omd = 2.0, 3.0
    f, _, _, _ = sec(ZERO, ZERO, ZERO, x=x, omega=0.0, omega_dot=omd, **THIN)
    r_x = x + sum(HINGES.values())
    assert f[4] == pytest.approx(THIN["m"] * omd * r_x, rel=1e-13)
    assert f[1] == pytest.approx(-THIN["m"] * omd * r_x * (x + HINGES["d_lp"]), rel=1e-13)


def span_integral(fun, length: float, n: int = 8):
    """Gauss-Legendre over x in [0, length] (exact for the polynomial integrands used)."""
    t, w = np.polynomial.legendre.leggauss(n)
    xs = 0.5 * length * (t + 1.0)
    ws = 0.5 * length * w
    return sum(wi * fun(xi) for xi, wi in zip(xs, ws, strict=True))


@pytest.mark.parametrize("e", [0.0, 0.05, 0.2])
def test_flap_frequency_of_articulated_blade(e: float) -> None:
    """Uniform thin blade of radius R, flap hinge at e R (d_of = e R, d_fl = d_lp = 0), beam
    length L = (1 - e) R. With x_f the distance from the hinge, r = d_of e1 + x_f (cos b, 0,
    sin b), a = -Omega^2 (r_x, r_y, 0), so f_beta = m Omega^2 (d_of + x_f cos b) x_f sin b and
    K_bb = m Omega^2 (e R x_f + x_f^2), M_bb = m x_f^2. Integrated: K = m Omega^2 (e R L^2 / 2 +
    L^3 / 3), M = m L^3 / 3, so nu^2 = K / (Omega^2 M) = 1 + (3/2) e / (1 - e) (1/rev for e = 0).
    Tol 1e-12 relative."""
    R, m = 6.0, 10.0
    L = (1 - e) * R
    hinges: dict[str, Any] = {"d_of": e * R, "d_fl": 0.0, "d_lp": 0.0}

    def integrand(x):
        _, mm, _, kk = inertia.section_inertia(
            ZERO, ZERO, ZERO, x=x, theta_t=0.0, Omega=OMEGA, **hinges, **{**THIN, "m": m}
        )
        return np.array([kk[0, 0], mm[0, 0]])

    k_bb, m_bb = span_integral(integrand, L)
    assert k_bb == pytest.approx(m * OMEGA**2 * (e * R * L**2 / 2 + L**3 / 3), rel=1e-12)
    assert m_bb == pytest.approx(m * L**3 / 3, rel=1e-12)
    assert k_bb / (OMEGA**2 * m_bb) == pytest.approx(1 + 1.5 * e / (1 - e), rel=1e-12)


@pytest.mark.parametrize("e", [0.05, 0.2])
def test_lag_frequency_of_articulated_blade(e: float) -> None:
    """Uniform thin blade, lag hinge at e R (split as d_of = 0.4 e R, d_fl = 0.6 e R; the flap
    hinge position is irrelevant at beta = 0), L = (1 - e) R. r = e R e1 + x (cos z, -sin z, 0),
    f_zeta = m a . dr/dz = m Omega^2 e R x sin z, so K_zz = m Omega^2 e R x, M_zz = m x^2;
    integrated: nu^2 = (e R L^2 / 2) / (L^3 / 3) = (3/2) e / (1 - e). Tol 1e-12 relative."""
    R, m = 6.0, 10.0
    L = (1 - e) * R
    hinges: dict[str, Any] = {"d_of": 0.4 * e * R, "d_fl": 0.6 * e * R, "d_lp": 0.0}

    def integrand(x):
        _, mm, _, kk = inertia.section_inertia(
            ZERO, ZERO, ZERO, x=x, theta_t=0.0, Omega=OMEGA, **hinges, **{**THIN, "m": m}
        )
        return np.array([kk[1, 1], mm[1, 1]])

    k_zz, m_zz = span_integral(integrand, L)
    assert k_zz == pytest.approx(m * OMEGA**2 * e * R * L**2 / 2, rel=1e-12)
    assert k_zz / (OMEGA**2 * m_zz) == pytest.approx(1.5 * e / (1 - e), rel=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.2, -0.5])
def test_propeller_moment(theta: float) -> None:
    """Undeformed section at total angle T = theta + theta_t (phi = 0): a point (eta, zeta)
    sits at r = (x, eta cos T - zeta sin T, eta sin T + zeta cos T), a = -Omega^2 (r_x, r_y, 0),
    dr/dtheta = (0, -eta sin T - zeta cos T, eta cos T - zeta sin T). Hence
    f_theta = -Omega^2 int rho r_y dr_y/dtheta
            = Omega^2 [(I_ee - I_zz) sin 2T / 2 + I_ez cos 2T],
    K_tt = Omega^2 [(I_ee - I_zz) cos 2T - 2 I_ez sin 2T] (the propeller moment and its
    stiffness; first moments do not enter). phi enters exactly like theta. Tol 1e-12."""
    tt = 0.15
    T = theta + tt
    z = ZERO.copy()
    z[2] = theta
    f, _, _, kk = sec(z, ZERO, ZERO, x=3.0, theta_t=tt, omega_dot=0.0)
    d_i = SECTION["I_eta_eta"] - SECTION["I_zeta_zeta"]
    iez = SECTION["I_eta_zeta"]
    f_ref = OMEGA**2 * (0.5 * d_i * np.sin(2 * T) + iez * np.cos(2 * T))
    k_ref = OMEGA**2 * (d_i * np.cos(2 * T) - 2 * iez * np.sin(2 * T))
    scale = OMEGA**2 * 0.2
    for i in (2, 8):
        assert f[i] == pytest.approx(f_ref, abs=1e-12 * scale)
        for j in (2, 8):
            assert kk[i, j] == pytest.approx(k_ref, abs=1e-12 * scale)


def test_centrifugal_translation_stiffness() -> None:
    """Thin undeformed blade, zero angles: a = -Omega^2 (r_x, r_y, 0) with r = (. + u, v, w),
    so K_uu = K_vv = -m Omega^2 (in-plane centrifugal softening), K_ww = 0 (no out-of-plane
    centrifugal force on a point; flap stiffening comes from the tension in the elastic
    energy). Tol 1e-13."""
    _, _, _, kk = sec(ZERO, ZERO, ZERO, x=2.0, omega_dot=0.0, **THIN)
    m = THIN["m"]
    assert kk[3, 3] == pytest.approx(-m * OMEGA**2, rel=1e-13)
    assert kk[4, 4] == pytest.approx(-m * OMEGA**2, rel=1e-13)
    assert abs(kk[5, 5]) <= 1e-13 * m * OMEGA**2


@pytest.mark.parametrize("theta", [0.0, 0.3])
def test_coriolis_lag_axial_coupling(theta: float) -> None:
    """Thin undeformed blade at pitch theta, at rest: C_ij = 2 m (omega x r_j) . r_i with
    r_u = e_x, r_v = (0, cos t, sin t), r_w = (0, -sin t, cos t). omega x e_x = Omega e_y, so
    C_vu = 2 m Omega cos t = -C_uv and C_wu = -2 m Omega sin t = -C_uw (the Coriolis force
    2 m Omega u_dot e_y of a radially moving mass). Tol 1e-13."""
    z = ZERO.copy()
    z[2] = theta
    _, _, cc, _ = sec(z, ZERO, ZERO, x=2.0, omega_dot=0.0, **THIN)
    m = THIN["m"]
    assert cc[4, 3] == pytest.approx(2 * m * OMEGA * np.cos(theta), rel=1e-13)
    assert cc[3, 4] == pytest.approx(-2 * m * OMEGA * np.cos(theta), rel=1e-13)
    assert cc[5, 3] == pytest.approx(-2 * m * OMEGA * np.sin(theta), abs=1e-13 * m * OMEGA)
    assert cc[3, 5] == pytest.approx(2 * m * OMEGA * np.sin(theta), abs=1e-13 * m * OMEGA)


def test_coriolis_flap_lag_coupling_with_precone() -> None:
    """Thin blade, all hinges at the hub, precone beta: r = x_h (cos z cos b, -sin z,
    cos z sin b) with x_h = x + d_lp. At z = 0: r_beta = x_h (-sin b, 0, cos b),
    r_zeta = (0, -x_h, 0); C_zeta,beta = 2 m (omega x r_beta) . r_zeta = 2 m Omega x_h^2 sin b
    = -C_beta,zeta (the classical flap-lag Coriolis coupling). Tol 1e-13."""
    beta, x = 0.1, 2.5
    z = ZERO.copy()
    z[0] = beta
    hinges: dict[str, Any] = {"d_of": 0.0, "d_fl": 0.0, "d_lp": 0.2}
    _, _, cc, _ = inertia.section_inertia(
        z, ZERO, ZERO, x=x, theta_t=0.0, Omega=OMEGA, **hinges, **THIN
    )
    ref = 2 * THIN["m"] * OMEGA * (x + 0.2) ** 2 * np.sin(beta)
    assert cc[1, 0] == pytest.approx(ref, rel=1e-13)
    assert cc[0, 1] == pytest.approx(-ref, rel=1e-13)


def test_absorber_chordwise_centrifugal_spring_and_mass() -> None:
    """Absorber on the undeformed blade at zero angles and pitch: r = (x_a + offsets,
    y_a0 + y_a, 0), a = -Omega^2 r (in-plane), dr/dy_a = e_y: f_ya = -m_a Omega^2 (y_a0 + y_a),
    K_ya,ya = -m_a Omega^2 (the chordwise centrifugal softening that lowers the rotating
    absorber frequency), M_ya,ya = m_a, C_ya,u = 2 m_a Omega (Coriolis). Tol 1e-13."""
    za = np.zeros(10)
    za[9] = 0.02
    abs_kw: dict[str, Any] = {**ABS, "theta_t": 0.0}
    f, mm, cc, kk = inertia.absorber_inertia(za, np.zeros(10), np.zeros(10), Omega=OMEGA, **abs_kw)
    ma, y = ABS["m_a"], ABS["y_a0"] + 0.02
    assert f[9] == pytest.approx(-ma * OMEGA**2 * y, rel=1e-13)
    assert kk[9, 9] == pytest.approx(-ma * OMEGA**2, rel=1e-13)
    assert mm[9, 9] == pytest.approx(ma, rel=1e-14)
    assert cc[9, 3] == pytest.approx(2 * ma * OMEGA, rel=1e-13)


# --------------------------------------------------------------------------------------------
# API behaviour and the generated module
# --------------------------------------------------------------------------------------------


def test_outputs_in_place_and_validation() -> None:
    out = (np.full(9, np.nan), np.full((9, 9), np.nan), np.empty((9, 9)), np.empty((9, 9)))
    res = sec(ZERO, ZERO, ZERO, out=out)
    assert all(a is b for a, b in zip(res, out, strict=True))
    assert all(np.all(np.isfinite(a)) for a in out)  # every entry is written
    with pytest.raises(ValueError, match="shape"):
        sec(np.zeros(8), ZERO, ZERO)
    with pytest.raises(ValueError, match="positive semidefinite"):
        sec(ZERO, ZERO, ZERO, I_eta_eta=0.0)  # S_eta != 0 with I_eta_eta = 0 is impossible
    with pytest.raises(ValueError, match="finite"):
        sec(ZERO, ZERO, ZERO, omega=np.inf)
    with pytest.raises(ValueError, match="out M"):
        fortran = np.zeros((9, 9), order="F")
        sec(ZERO, ZERO, ZERO, out=(np.zeros(9), fortran, np.zeros((9, 9)), np.zeros((9, 9))))
    with pytest.raises(ValueError, match="m_a"):
        bad: dict[str, Any] = {**ABS, "m_a": -1.0}
        inertia.absorber_inertia(np.zeros(10), np.zeros(10), np.zeros(10), Omega=1.0, **bad)


def test_generated_module_is_up_to_date() -> None:
    """Re-running the generator reproduces the committed solver/_inertia_generated.py (~10 s)."""
    pytest.importorskip("sympy")
    from solver import _codegen_inertia

    committed = pathlib.Path(_codegen_inertia.OUT_PATH).read_text()
    assert _codegen_inertia.generate_source() == committed
