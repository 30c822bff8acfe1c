"""Generalized aerodynamic force of one blade section, the slow way (paper Eq. 11-13).

Plain numpy; nothing here imports the project's solver (the airfoil enters as a function
``coefficients(alpha_rad, mach) -> (cl, cd, cm)`` the caller passes in). Written from the
conventions of ``docs/solver-conventions.md`` and the model of `solver.terms.aerodynamics`'s
docstring, with every derivative a central difference of the explicit geometry:

- the pitch-axis point ``R(z) = d_of e1 + A_fl d_fl e1 + A_lp d_lp e1 + A_beam (x + u, v, w)``
  in the rotating hub frame, ``A_fl = T_fr^T``, ``A_lp = A_fl T_lf^T``, ``A_beam = A_lp
  T_pl^T``; its absolute velocity ``V = (dR/dz) z_dot + Omega e_z x R``;
- the deformed section axes ``E_k = A_beam [T]_k`` (rows of the Appendix matrix with the
  slopes);
- the air, Eq. 11: the free stream ``Omega R_tip (-mu, 0, -mu tan(alpha_s))`` in the shaft
  frame (x forward, y starboard, z down) taken into tip-path-plane axes by the Appendix's
  ``T_tps(beta_1c, beta_1s)``, the induced inflow ``lambda_i = lambda_0 + r (lambda_1s sin
  psi + lambda_1c cos psi)`` added along that plane's z axis, back to the shaft frame by
  ``T_tps^T`` and into the rotating frame by ``T_rs(psi)``;
- ``u_t = E_1 . W``, ``u_p = E_2 . W`` of ``W = V - V_air``; ``alpha = atan2(-u_p, u_t)``,
  lift normal to ``(u_t, u_p)``, drag along ``-(u_t, u_p)``, ``q = rho U^2 / 2``;
- Eq. 13 on the section: ``Q_j = F . dR/dz_j + M dE_1/dz_j . E_2`` with ``F = F_t E_1 + F_p
  E_2`` and ``M = q c^2 c_m + e F_p`` about the pitch axis (aerodynamic centre ``e`` ahead).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

Coefficients = Callable[[float, float], tuple[float, float, float]]


def _rot_y(b: float) -> np.ndarray:
    c, s = math.cos(b), math.sin(b)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(z: float) -> np.ndarray:
    c, s = math.cos(z), math.sin(z)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _frames(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a_fl = _rot_y(z[0]).T
    a_lp = a_fl @ _rot_z(z[1]).T
    return a_fl, a_lp, a_lp @ _rot_x(z[2]).T


def pitch_axis_point(z: np.ndarray, x: float, d_of: float, d_fl: float, d_lp: float):
    """R (3,) in the rotating frame of z = [beta, zeta, theta, u, v, w, v', w', phi]."""
    e1 = np.array([1.0, 0.0, 0.0])
    a_fl, a_lp, a_beam = _frames(z)
    return (
        d_of * e1
        + d_fl * (a_fl @ e1)
        + d_lp * (a_lp @ e1)
        + a_beam @ np.array([x + z[3], z[4], z[5]])
    )


def section_axes(z: np.ndarray, theta_t: float) -> np.ndarray:
    """Rows: deformed beam axis, chord (toward the leading edge), normal; rotating frame."""
    vp, wp, th1 = z[6], z[7], theta_t + z[8]
    c, s = math.cos(th1), math.sin(th1)
    t = np.array(
        [
            [1 - vp**2 / 2 - wp**2 / 2, vp, wp],
            [-(vp * c + wp * s), c * (1 - vp**2 / 2) - vp * wp * s, s * (1 - wp**2 / 2)],
            [vp * s - wp * c, -s * (1 - vp**2 / 2) - vp * wp * c, c * (1 - wp**2 / 2)],
        ]
    )
    a_beam = _frames(z)[2]
    return np.array([a_beam @ t[k] for k in range(3)])


def _d(fun: Callable[[np.ndarray], np.ndarray], z: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d fun / dz (..., 9) by central differences."""
    cols = []
    for j in range(z.size):
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        cols.append((fun(zp) - fun(zm)) / (2 * h))
    return np.stack(cols, axis=-1)


def section_generalized_force(
    z: np.ndarray,
    z_dot: np.ndarray,
    *,
    x: float,
    theta_t: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    radius: float,
    chord: float,
    ac_offset: float,
    omega: float,
    psi: float,
    rho: float,
    speed_of_sound: float,
    mu: float,
    shaft_angle: float,
    inflow: tuple[float, float, float],
    coefficients: Coefficients,
    tip_path_plane: tuple[float, float] = (0.0, 0.0),
) -> tuple[np.ndarray, dict[str, float]]:
    """``Q`` (9,) of Eq. 13 per unit span of the section (N, N m per m) and the
    intermediate values (u_t, u_p, alpha, F_t, F_p, M)."""
    z = np.asarray(z, dtype=float)
    z_dot = np.asarray(z_dot, dtype=float)
    R = pitch_axis_point(z, x, d_of, d_fl, d_lp)
    dR = _d(lambda zz: pitch_axis_point(zz, x, d_of, d_fl, d_lp), z)
    V = dR @ z_dot + np.cross([0.0, 0.0, omega], R)
    E = section_axes(z, theta_t)
    dE = _d(lambda zz: section_axes(zz, theta_t), z)  # (3, 3, 9)
    l0, l1s, l1c = inflow
    r = (d_of + d_fl + d_lp + x) / radius
    lam_i = l0 + r * (l1s * math.sin(psi) + l1c * math.cos(psi))
    b1c, b1s = tip_path_plane
    t_tps = np.array(
        [
            [math.cos(b1c), math.sin(b1c) * math.sin(b1s), math.sin(b1c) * math.cos(b1s)],
            [0.0, math.cos(b1s), -math.sin(b1s)],
            [-math.sin(b1c), math.cos(b1c) * math.sin(b1s), math.cos(b1c) * math.cos(b1s)],
        ]
    )
    free_shaft = np.array([-mu, 0.0, -mu * math.tan(shaft_angle)])
    air_tpp = t_tps @ free_shaft + np.array([0.0, 0.0, lam_i])
    air_shaft = omega * radius * (t_tps.T @ air_tpp)
    c, s = math.cos(psi), math.sin(psi)
    t_rs = np.array([[-c, s, 0.0], [s, c, 0.0], [0.0, 0.0, -1.0]])
    W = V - t_rs @ air_shaft
    u_t, u_p = float(E[1] @ W), float(E[2] @ W)
    speed = math.hypot(u_t, u_p)
    alpha = math.atan2(-u_p, u_t)
    cl, cd, cm = coefficients(alpha, speed / speed_of_sound)
    q = 0.5 * rho * speed**2
    lift_dir = np.array([-u_p, u_t]) / speed
    drag_dir = -np.array([u_t, u_p]) / speed
    f_t, f_p = q * chord * (cl * lift_dir + cd * drag_dir)
    moment = q * chord**2 * cm + ac_offset * f_p
    F = f_t * E[1] + f_p * E[2]
    Q = np.array([F @ dR[:, j] + moment * (dE[1, :, j] @ E[2]) for j in range(z.size)])
    info = {"u_t": u_t, "u_p": u_p, "alpha": alpha, "F_t": f_t, "F_p": f_p, "M": moment}
    return Q, info
