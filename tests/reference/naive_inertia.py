"""Slow, obviously-correct twin of the inertial kernels (paper Eq. 5-7, 14).

Nothing here shares code with `solver/`: the transformation matrices are typed again from the
paper's Appendix, the position is Eq. 5 written literally in the paper's row-vector form, the
absolute acceleration is obtained by differentiating the *inertial* position numerically along
a smooth trajectory, and dR/dq by finite differences. The cross-section integral is a small
point-mass quadrature that reproduces the section moments exactly.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

# ---------------------------------------------------------------------------------------------
# Eq. 5 in row-vector form, R^T = p^T [T_pl][T_lf][T_fr] (rotating hub frame, no T_rs)
# ---------------------------------------------------------------------------------------------


def t_fr(b: float) -> np.ndarray:
    return np.array([[np.cos(b), 0.0, np.sin(b)], [0.0, 1.0, 0.0], [-np.sin(b), 0.0, np.cos(b)]])


def t_lf(z: float) -> np.ndarray:
    return np.array([[np.cos(z), -np.sin(z), 0.0], [np.sin(z), np.cos(z), 0.0], [0.0, 0.0, 1.0]])


def t_pl(t: float) -> np.ndarray:
    return np.array([[1.0, 0.0, 0.0], [0.0, np.cos(t), np.sin(t)], [0.0, -np.sin(t), np.cos(t)]])


def t_rs(psi: float) -> np.ndarray:
    return np.array(
        [[-np.cos(psi), np.sin(psi), 0.0], [np.sin(psi), np.cos(psi), 0.0], [0.0, 0.0, -1.0]]
    )


def t_def(vp: float, wp: float, th1: float) -> np.ndarray:
    c, s = np.cos(th1), np.sin(th1)
    return np.array(
        [
            [1.0 - vp**2 / 2 - wp**2 / 2, vp, wp],
            [-(vp * c + wp * s), c * (1 - vp**2 / 2) - vp * wp * s, s * (1 - wp**2 / 2)],
            [vp * s - wp * c, -s * (1 - vp**2 / 2) - vp * wp * c, c * (1 - wp**2 / 2)],
        ]
    )


def position(
    z: np.ndarray,
    x: float,
    eta: float,
    zeta_s: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    theta_t: float,
) -> np.ndarray:
    """Eq. 5 without T_rs; z = [beta, zeta, theta, u, v, w, v', w', phi]. Returns (3,) m."""
    beta, zeta, theta, u, v, w, vp, wp, phi = z
    fr = t_fr(beta)
    lf_fr = t_lf(zeta) @ fr
    pl_lf_fr = t_pl(theta) @ lf_fr
    row = (
        np.array([d_of, 0.0, 0.0])
        + np.array([d_fl, 0.0, 0.0]) @ fr
        + np.array([d_lp, 0.0, 0.0]) @ lf_fr
        + np.array([x + u, v, w]) @ pl_lf_fr
        + np.array([0.0, eta, zeta_s]) @ t_def(vp, wp, theta_t + phi) @ pl_lf_fr
    )
    return row


# ---------------------------------------------------------------------------------------------
# Numerical differentiation
# ---------------------------------------------------------------------------------------------

# 8th-order central second-derivative stencil, offsets -4..4.
_D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
# 8th-order central first-derivative stencil, offsets -4..4.
_D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def rz(psi: float) -> np.ndarray:
    """Rotation about e_z by psi (x toward y): rotating-frame components -> inertial ones."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def absolute_acceleration(
    pos: Callable[[np.ndarray], np.ndarray],
    q: np.ndarray,
    q_dot: np.ndarray,
    q_ddot: np.ndarray,
    omega: float,
    omega_dot: float,
    h: float = 2e-3,
) -> np.ndarray:
    """Second time derivative of the inertial position at t = 0, in rotating components.

    Trajectory q(t) = q + q_dot t + q_ddot t^2 / 2, frame angle psi(t) = Omega t + Omega_dot
    t^2 / 2, inertial position R(t) = Rz(psi(t)) r(q(t)); at t = 0 both frames coincide.
    """
    acc = np.zeros(3)
    for k, c in zip(range(-4, 5), _D2, strict=True):
        t = k * h
        acc += c * (
            rz(omega * t + 0.5 * omega_dot * t * t) @ pos(q + q_dot * t + 0.5 * q_ddot * t * t)
        )
    return acc / h**2


def position_jacobian(
    pos: Callable[[np.ndarray], np.ndarray], q: np.ndarray, h: float = 1e-3
) -> np.ndarray:
    """dr/dq by the 8th-order central stencil, shape (3, n)."""
    n = q.size
    jac = np.zeros((3, n))
    for i in range(n):
        for k, c in zip(range(-4, 5), _D1, strict=True):
            if c == 0.0:
                continue
            dq = np.zeros(n)
            dq[i] = k * h
            jac[:, i] += c * pos(q + dq)
    return jac / h


def point_mass_force(
    pos: Callable[[np.ndarray], np.ndarray],
    mass: float,
    q: np.ndarray,
    q_dot: np.ndarray,
    q_ddot: np.ndarray,
    omega: float,
    omega_dot: float,
) -> tuple[np.ndarray, np.ndarray]:
    """f = m a . dr/dq (N or N m) and M = m (dr/dq)^T dr/dq for one point mass."""
    a = absolute_acceleration(pos, q, q_dot, q_ddot, omega, omega_dot)
    jac = position_jacobian(pos, q)
    return mass * (jac.T @ a), mass * (jac.T @ jac)


# ---------------------------------------------------------------------------------------------
# Cross-section quadrature
# ---------------------------------------------------------------------------------------------


def section_points(
    m: float, s_eta: float, s_zeta: float, i_ee: float, i_zz: float, i_ez: float
) -> list[tuple[float, float, float]]:
    """Four point masses (weight, eta, zeta_s) with the given zeroth, first, second moments.

    Mean mu = (S_eta, S_zeta) / m, central covariance P = [[I_ee, I_ez], [I_ez, I_zz]] / m -
    mu mu^T = L L^T; points mu +- sqrt(2) L[:, c] with weight m / 4 each reproduce m, m mu and
    m (P + mu mu^T) exactly.
    """
    mu = np.array([s_eta, s_zeta]) / m
    cov = np.array([[i_ee, i_ez], [i_ez, i_zz]]) / m - np.outer(mu, mu)
    lam, vec = np.linalg.eigh(cov)
    if lam.min() < -1e-12 * max(1.0, lam.max()):
        raise ValueError("section moments are not those of a positive mass distribution")
    ell = vec * np.sqrt(np.clip(lam, 0.0, None))
    pts = []
    for c in range(2):
        for sgn in (1.0, -1.0):
            p = mu + sgn * np.sqrt(2.0) * ell[:, c]
            pts.append((m / 4.0, float(p[0]), float(p[1])))
    return pts


def section_force(
    z: np.ndarray,
    z_dot: np.ndarray,
    z_ddot: np.ndarray,
    x: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    theta_t: float,
    moments: tuple[float, float, float, float, float, float],
    omega: float,
    omega_dot: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Naive f_I (9,) and M (9, 9) of a section: sum over `section_points` of point masses."""
    f = np.zeros(9)
    mm = np.zeros((9, 9))
    for w, eta, zeta_s in section_points(*moments):

        def pos(q: np.ndarray, eta: float = eta, zeta_s: float = zeta_s) -> np.ndarray:
            return position(q, x, eta, zeta_s, d_of, d_fl, d_lp, theta_t)

        fp, mp = point_mass_force(pos, w, z, z_dot, z_ddot, omega, omega_dot)
        f += fp
        mm += mp
    return f, mm


def absorber_force(
    za: np.ndarray,
    za_dot: np.ndarray,
    za_ddot: np.ndarray,
    x_a: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    theta_t: float,
    y_a0: float,
    m_a: float,
    omega: float,
    omega_dot: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Naive absorber f (10,) and M (10, 10): Eq. 14, eta = y_a0 + y_a, zeta_s = 0."""

    def pos(q: np.ndarray) -> np.ndarray:
        return position(q[:9], x_a, y_a0 + q[9], 0.0, d_of, d_fl, d_lp, theta_t)

    return point_mass_force(pos, m_a, za, za_dot, za_ddot, omega, omega_dot)
