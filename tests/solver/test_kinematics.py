"""Tests of solver.kinematics: Appendix matrices, Eq. 5 / Eq. 14 positions, section frame,
pitch-axis velocity (Eq. 11 ingredients).

References: the paper's Appendix and docs/solver-conventions.md (axis directions, typed again
in tests/reference/naive_inertia.py), central finite differences (derivatives), and numerical
time differentiation of the inertial position (velocity).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from solver import kinematics as kin
from tests.reference import naive_inertia as nv

HINGES: dict[str, Any] = {"d_of": 0.12, "d_fl": 0.08, "d_lp": 0.15}
HV: tuple[float, float, float] = (0.12, 0.08, 0.15)  # HINGES values, positional


def random_state(rng: np.random.Generator) -> np.ndarray:
    """Moderate angles (rad), displacements (m), slopes and twist."""
    z = rng.uniform(-0.3, 0.3, 9)
    z[3:6] *= 0.2  # u, v, w within +-6 cm
    z[6:8] *= 0.4  # slopes within +-0.12
    return z


def fd_jac(fun, x0: np.ndarray, h: float) -> np.ndarray:
    """4th-order central differences, columns d fun / d x0[j]."""
    cols = []
    for j in range(x0.size):
        e = np.zeros_like(x0)
        e[j] = h
        d = (8 * (fun(x0 + e) - fun(x0 - e)) - (fun(x0 + 2 * e) - fun(x0 - 2 * e))) / (12 * h)
        cols.append(d)
    return np.stack(cols, axis=-1)


# --------------------------------------------------------------------------------------------
# Appendix matrices
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("angle", [-1.1, -0.2, 0.0, 0.3, 2.5])
def test_rotation_matrices_are_proper_rotations(angle: float) -> None:
    """T_fr, T_lf, T_pl, T_rs, T_tps are orthonormal with det +1 (tol 1e-14)."""
    mats = [
        kin.T_fr(angle),
        kin.T_lf(angle),
        kin.T_pl(angle),
        kin.T_rs(angle),
        kin.T_tps(angle, 0.7 * angle),
    ]
    for t in mats:
        np.testing.assert_allclose(t @ t.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(t) == pytest.approx(1.0, abs=1e-14)


def test_matrices_match_appendix_and_sign_conventions() -> None:
    """Entries against the Appendix (typed again in the naive twin) and the axis directions of
    docs/solver-conventions.md: flap up raises +z, lag moves the axis toward -y, pitch raises
    the leading edge, psi = 0 points aft, the rotating frame turns from x toward y."""
    a = 0.37
    np.testing.assert_array_equal(kin.T_fr(a), nv.t_fr(a))
    np.testing.assert_array_equal(kin.T_lf(a), nv.t_lf(a))
    np.testing.assert_array_equal(kin.T_pl(a), nv.t_pl(a))
    np.testing.assert_allclose(kin.T_def(0.1, -0.05, a), nv.t_def(0.1, -0.05, a), atol=1e-16)
    assert kin.T_fr(a)[0, 2] > 0  # flapped x axis has a positive (up) z component
    assert kin.T_lf(a)[0, 1] < 0  # lagged x axis points against the rotation (-y)
    assert kin.T_pl(a)[1, 2] > 0  # chord toward the leading edge rises: nose up
    np.testing.assert_allclose(kin.T_rs(0.0)[0], [-1.0, 0.0, 0.0], atol=1e-16)  # aft
    np.testing.assert_allclose(kin.T_rs(0.0)[2], [0.0, 0.0, -1.0], atol=1e-16)  # rotating z up
    np.testing.assert_allclose(kin.T_rs(np.pi / 2)[0], [0.0, 1.0, 0.0], atol=1e-15)  # starboard
    # d/dpsi of the rotating x axis is the rotating y axis: omega = +psi_dot e_z.
    h = 1e-6
    dx = (kin.T_rs(0.4 + h)[0] - kin.T_rs(0.4 - h)[0]) / (2 * h)
    np.testing.assert_allclose(dx, kin.T_rs(0.4)[1], atol=1e-9)
    tps = kin.T_tps(0.1, -0.2)
    assert tps[0, 0] == pytest.approx(np.cos(0.1))
    assert tps[1, 2] == pytest.approx(np.sin(0.2))


def test_T_def_reduces_to_twist_rotation_and_is_second_order() -> None:
    """[T] at zero slopes is the rotation about x by theta_1 (T_pl form, exact); with slopes
    its orthonormality defect is third order (halving the slopes divides it by ~8)."""
    np.testing.assert_allclose(kin.T_def(0.0, 0.0, 0.6), kin.T_pl(0.6), atol=1e-16)
    defects = []
    for eps in (0.08, 0.04):
        t = kin.T_def(eps, -0.6 * eps, 0.4)
        defects.append(np.abs(t @ t.T - np.eye(3)).max())
    assert 7.0 < defects[0] / defects[1] < 9.0


# --------------------------------------------------------------------------------------------
# Positions (Eq. 5, 14)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_position_matches_naive_row_form(seed: int) -> None:
    """Column-form position equals Eq. 5 in the paper's row form (tol 1e-14 m)."""
    rng = np.random.default_rng(seed)
    z = random_state(rng)
    args = (1.7, 0.04, -0.02, *HV, 0.15)
    np.testing.assert_allclose(kin.position(z, *args), nv.position(z, *args), atol=1e-14)


def test_position_undeformed_closed_form() -> None:
    """Zero angles and deflections: r = (offsets + x, eta cos t - zeta sin t, eta sin t +
    zeta cos t) with t the pretwist (rotation of the section about x)."""
    x, eta, zs, tt = 2.0, 0.05, -0.01, 0.2
    r = kin.position(np.zeros(9), x, eta, zs, **HINGES, theta_t=tt)
    expected = [
        sum(HINGES.values()) + x,
        eta * np.cos(tt) - zs * np.sin(tt),
        eta * np.sin(tt) + zs * np.cos(tt),
    ]
    np.testing.assert_allclose(r, expected, atol=1e-15)


def test_absorber_position_is_point_on_deformed_chord() -> None:
    """Eq. 14: the absorber is the section point eta = y_a0 + y_a, zeta_s = 0 (exact)."""
    z = random_state(np.random.default_rng(5))
    ra = kin.absorber_position(z, 0.03, 5.9, -0.02, **HINGES, theta_t=0.1)
    rp = nv.position(z, 5.9, 0.01, 0.0, *HV, 0.1)
    np.testing.assert_allclose(ra, rp, atol=1e-14)


# --------------------------------------------------------------------------------------------
# Section frame and pitch-axis velocity (Eq. 11)
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [3, 4])
def test_section_frame_rows_and_derivatives(seed: int) -> None:
    """Rows of E = [T][T_pl][T_lf][T_fr]: row 1 (2) equals dr/d eta (dr/d zeta_s) of Eq. 5
    (exact, r is linear in them), row 0 the naive product; dE/dz against 4th-order central
    differences (step 1e-4, abs tol 1e-10 on O(1) entries)."""
    rng = np.random.default_rng(seed)
    z = random_state(rng)
    tt = 0.12
    e_mat, de = kin.section_frame(z, tt)
    p0 = nv.position(z, 1.0, 0.0, 0.0, *HV, tt)
    np.testing.assert_allclose(e_mat[1], nv.position(z, 1.0, 1.0, 0.0, *HV, tt) - p0, atol=1e-14)
    np.testing.assert_allclose(e_mat[2], nv.position(z, 1.0, 0.0, 1.0, *HV, tt) - p0, atol=1e-14)
    naive = nv.t_def(z[6], z[7], tt + z[8]) @ nv.t_pl(z[2]) @ nv.t_lf(z[1]) @ nv.t_fr(z[0])
    np.testing.assert_allclose(e_mat, naive, atol=1e-15)
    fd = fd_jac(lambda q: kin.section_frame(q, tt)[0].copy(), z, 1e-4)
    np.testing.assert_allclose(de, fd, atol=1e-10)
    psi = 0.8
    np.testing.assert_allclose(kin.deformed_to_shaft(e_mat, psi), naive @ nv.t_rs(psi), atol=1e-15)


@pytest.mark.parametrize("seed", [6, 7])
def test_pitch_axis_velocity_against_time_differentiation(seed: int) -> None:
    """Absolute velocity of the pitch-axis point, in rotating components, against the 8th-order
    central time derivative of the inertial position Rz(Omega t) r(z + z_dot t) (rel. tol 1e-9);
    dpos/dz and dvel/dz against central differences (abs tol 1e-8 / 1e-7)."""
    rng = np.random.default_rng(seed)
    z = random_state(rng)
    zd = rng.uniform(-2.0, 2.0, 9)
    x, om = 3.1, 27.0
    pos, vel, dpos, dvel = kin.pitch_axis_kinematics(z, zd, x, **HINGES, Omega=om)
    np.testing.assert_allclose(pos, nv.position(z, x, 0.0, 0.0, *HV, 0.0), atol=1e-14)

    def inertial(t: float) -> np.ndarray:
        return nv.rz(om * t) @ nv.position(z + zd * t, x, 0.0, 0.0, *HV, 0.0)

    h = 2e-3
    v_ref = sum(c * inertial(k * h) for k, c in zip(range(-4, 5), nv._D1, strict=True)) / h
    np.testing.assert_allclose(vel, v_ref, rtol=1e-9, atol=1e-9 * np.abs(v_ref).max())
    fd_pos = fd_jac(lambda q: kin.pitch_axis_kinematics(q, zd, x, **HINGES, Omega=om)[0], z, 1e-4)
    np.testing.assert_allclose(dpos, fd_pos, atol=1e-8)
    fd_vel = fd_jac(lambda q: kin.pitch_axis_kinematics(q, zd, x, **HINGES, Omega=om)[1], z, 1e-4)
    np.testing.assert_allclose(dvel, fd_vel, atol=1e-7 * max(1.0, np.abs(dvel).max()))
    # d vel / d z_dot = dpos / dz (velocity is linear in z_dot).
    fd_vd = fd_jac(lambda qd: kin.pitch_axis_kinematics(z, qd, x, **HINGES, Omega=om)[1], zd, 1e-3)
    np.testing.assert_allclose(dpos, fd_vd, atol=1e-10)


def test_outputs_written_in_place_and_validation() -> None:
    z = np.zeros(9)
    out = (np.empty(3), np.empty(3), np.empty((3, 9)), np.empty((3, 9)))
    res = kin.pitch_axis_kinematics(z, z, 1.0, 0.0, 0.0, 0.0, 10.0, out=out)
    assert all(a is b for a, b in zip(res, out, strict=True))
    np.testing.assert_allclose(out[1], [0.0, 10.0, 0.0], atol=1e-15)  # omega x r
    with pytest.raises(ValueError, match="shape"):
        kin.position(np.zeros(8), 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        kin.section_frame(np.full(9, np.nan), 0.0)
    with pytest.raises(ValueError, match="E must"):
        kin.section_frame(np.zeros(9), 0.0, E=np.zeros((3, 3), dtype=np.float32))
