"""Frame transforms and positions of blade points (paper Eq. 5, 11, 14 and Appendix).

Conventions (``docs/solver-conventions.md``): the paper writes positions as row vectors,
``R^T = p^T [T_pl][T_lf][T_fr][T_rs]``; a matrix ``T_ab`` maps components in frame ``a`` to
components in frame ``b`` as ``p_b^T = p_a^T T_ab`` (its rows are the axes of ``a`` expressed
in ``b``). Everything except `T_rs` and `T_tps` works in the *rotating hub frame* (x radial
outward, y toward the leading edge / direction of rotation, z up), which turns at
``omega = Omega e_z`` relative to the shaft frame.

Local variables of a section: ``z = [beta, zeta, theta, u, v, w, v', w', phi]`` with ``beta``
flap (precone included, rad), ``zeta`` lag (positive lagging, rad), ``theta`` pitch (rad),
``u, v, w`` (m) and ``v', w'`` (-) beam displacements and slopes in the pitch frame, ``phi``
elastic twist (rad). ``theta_1 = theta_t + phi`` with the pretwist ``theta_t``.

The Appendix matrix ``[T]`` is printed in the paper with some primes missing; it is the
second-order Hodges-Dowell matrix of the slopes ``v', w'`` (see `T_def`).

Two fast kernels (generated, exact, allocation-free; see `solver/_codegen_inertia.py`) serve
the hot loops of aerodynamics: `pitch_axis_kernel` and `section_frame_kernel`; the functions
`pitch_axis_kinematics` and `section_frame` are their validating wrappers.
"""

from __future__ import annotations

import numpy as np

from solver._inertia_generated import pitch_axis_kernel, section_frame_kernel

__all__ = [
    "T_def",
    "T_fr",
    "T_lf",
    "T_pl",
    "T_rs",
    "T_tps",
    "absorber_position",
    "deformed_to_shaft",
    "pitch_axis_kernel",
    "pitch_axis_kinematics",
    "position",
    "section_frame",
    "section_frame_kernel",
]

N_Z = 9


def T_fr(beta: float) -> np.ndarray:
    """Flap-hinge frame to rotating frame (Appendix), rotation about y.

    Parameters
    ----------
    beta : float
        Flap angle including the precone ``beta_0`` (rad), positive up.

    Returns
    -------
    ndarray, shape (3, 3)
        ``[[cos b, 0, sin b], [0, 1, 0], [-sin b, 0, cos b]]``; row 0 is the flapped x axis
        ``(cos b, 0, sin b)`` in rotating components.
    """
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def T_lf(zeta: float) -> np.ndarray:
    """Lag-hinge frame to flap-hinge frame (Appendix), rotation about z.

    Parameters
    ----------
    zeta : float
        Lag angle (rad), positive lagging: row 0 is ``(cos z, -sin z, 0)``, the x axis moved
        toward -y (against the rotation).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = np.cos(zeta), np.sin(zeta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def T_pl(theta: float) -> np.ndarray:
    """Pitch frame to lag-hinge frame (Appendix), rotation about x.

    Parameters
    ----------
    theta : float
        Pitch angle (rad), nose up: row 1 (chordwise, toward the leading edge) is
        ``(0, cos t, sin t)``.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def T_rs(psi: float) -> np.ndarray:
    """Rotating hub frame to shaft frame (Appendix).

    Parameters
    ----------
    psi : float
        Azimuth (rad); at ``psi = 0`` the blade points aft (row 0 = ``(-1, 0, 0)``). The shaft
        frame has x forward, y starboard, z down; the rotating z axis is up (row 2 =
        ``(0, 0, -1)``).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[-c, s, 0.0], [s, c, 0.0], [0.0, 0.0, -1.0]])


def T_tps(beta_1c: float, beta_1s: float) -> np.ndarray:
    """Tip-path-plane frame to shaft frame (Appendix, used by Eq. 11 for the inflow).

    Parameters
    ----------
    beta_1c, beta_1s : float
        Longitudinal and lateral tip-path-plane tilt (rad).

    Returns
    -------
    ndarray, shape (3, 3)
    """
    cc, sc = np.cos(beta_1c), np.sin(beta_1c)
    cs, ss = np.cos(beta_1s), np.sin(beta_1s)
    return np.array([[cc, sc * ss, sc * cs], [0.0, cs, -ss], [-sc, cc * ss, cc * cs]])


def T_def(vp: float, wp: float, theta_1: float) -> np.ndarray:
    """Deformed section frame relative to the pitch frame, ``[T]`` of the Appendix.

    Second-order (Hodges-Dowell) form; the paper prints ``v^2``, ``w^2`` in some entries where
    the slopes ``v'^2``, ``w'^2`` are meant::

        [[1 - v'^2/2 - w'^2/2,        v',                              w'                 ],
         [-(v' c1 + w' s1),           c1 (1 - v'^2/2) - v' w' s1,      s1 (1 - w'^2/2)    ],
         [v' s1 - w' c1,             -s1 (1 - v'^2/2) - v' w' c1,      c1 (1 - w'^2/2)    ]]

    with ``c1 = cos theta_1``, ``s1 = sin theta_1``. Rows: deformed beam axis, chordwise axis
    (eta) and normal axis (zeta_s), in pitch-frame components. Orthonormal up to third-order
    terms in the slopes.

    Parameters
    ----------
    vp, wp : float
        Lead-lag and flap slopes ``v' = dv/dx``, ``w' = dw/dx`` (-).
    theta_1 : float
        ``theta_t + phi`` (rad), pretwist plus elastic twist.

    Returns
    -------
    ndarray, shape (3, 3)
    """
    c, s = np.cos(theta_1), np.sin(theta_1)
    return np.array(
        [
            [1.0 - 0.5 * vp * vp - 0.5 * wp * wp, vp, wp],
            [
                -(vp * c + wp * s),
                c * (1.0 - 0.5 * vp * vp) - vp * wp * s,
                s * (1.0 - 0.5 * wp * wp),
            ],
            [vp * s - wp * c, -s * (1.0 - 0.5 * vp * vp) - vp * wp * c, c * (1.0 - 0.5 * wp * wp)],
        ]
    )


def _check_z(z: np.ndarray, name: str = "z", n: int = N_Z) -> np.ndarray:
    arr = np.asarray(z, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr)


def _check_finite(**scalars: float) -> None:
    for k, v in scalars.items():
        if not np.isfinite(v):
            raise ValueError(f"{k} must be finite, got {v!r}")


def _out(arr: np.ndarray | None, shape: tuple[int, ...], name: str) -> np.ndarray:
    if arr is None:
        return np.zeros(shape)
    if arr.shape != shape or arr.dtype != np.float64 or not arr.flags.c_contiguous:
        raise ValueError(f"{name} must be a C-contiguous float64 array of shape {shape}")
    return arr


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
    """Position of a section point in the rotating hub frame (Eq. 5 without ``T_rs``).

    ``r = d_of e1 + T_fr^T d_fl e1 + T_fr^T T_lf^T d_lp e1
    + T_fr^T T_lf^T T_pl^T ((x + u, v, w) + eta T[1, :] + zeta_s T[2, :])``.

    Parameters
    ----------
    z : array_like, shape (9,)
        ``[beta, zeta, theta, u, v, w, v', w', phi]`` (rad, m, -).
    x : float
        Undeformed span station measured from the pitch hinge (m).
    eta, zeta_s : float
        Section coordinates of the point in the deformed section frame (m).
    d_of, d_fl, d_lp : float
        Hinge offsets: hub to flap hinge, flap to lag hinge, lag to pitch hinge (m).
    theta_t : float
        Pretwist at ``x`` (rad).

    Returns
    -------
    ndarray, shape (3,)
        Rotating-frame components (m). Shaft-frame position: ``T_rs(psi).T @ r``.
    """
    z = _check_z(z)
    beta, zeta, theta, u, v, w, vp, wp, phi = z
    a_fl = T_fr(beta).T
    a_lp = a_fl @ T_lf(zeta).T
    a_beam = a_lp @ T_pl(theta).T
    t = T_def(vp, wp, theta_t + phi)
    e1 = np.array([1.0, 0.0, 0.0])
    p = np.array([x + u, v, w]) + eta * t[1] + zeta_s * t[2]
    return d_of * e1 + d_fl * (a_fl @ e1) + d_lp * (a_lp @ e1) + a_beam @ p


def absorber_position(
    z: np.ndarray,
    y_a: float,
    x_a: float,
    y_a0: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    theta_t: float,
) -> np.ndarray:
    """Position of the absorber mass in the rotating hub frame (Eq. 14 without ``T_rs``).

    Same as `position` with ``x = x_a``, ``eta = y_a0 + y_a``, ``zeta_s = 0``.

    Parameters
    ----------
    z : array_like, shape (9,)
        Local variables of the blade section at ``x_a``.
    y_a : float
        Absorber displacement along the deformed chord (m), positive toward the leading edge.
    x_a, y_a0 : float
        Span station (m, from the pitch hinge) and initial chordwise position (m).
    d_of, d_fl, d_lp, theta_t : float
        As in `position`.

    Returns
    -------
    ndarray, shape (3,)
        Rotating-frame components (m).
    """
    return position(z, x_a, y_a0 + y_a, 0.0, d_of, d_fl, d_lp, theta_t)


def section_frame(
    z: np.ndarray,
    theta_t: float,
    E: np.ndarray | None = None,
    dE_dz: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Deformed section axes in the rotating frame and their derivatives.

    ``E = [T][T_pl][T_lf][T_fr]`` (row form): row 0 the deformed beam axis, row 1 the chord
    (eta) direction, row 2 the section normal (zeta_s), each in rotating-frame components.
    The combined matrix of Eq. 11 is ``E @ T_rs(psi)`` (`deformed_to_shaft`).

    Parameters
    ----------
    z : array_like, shape (9,)
        Local variables (``u, v, w`` do not enter).
    theta_t : float
        Pretwist (rad).
    E : ndarray, shape (3, 3), optional
        Output array (written in place).
    dE_dz : ndarray, shape (3, 3, 9), optional
        Output ``d E[a, b] / d z[j]`` (written in place).

    Returns
    -------
    E : ndarray, shape (3, 3)
    dE_dz : ndarray, shape (3, 3, 9)
    """
    z = _check_z(z)
    _check_finite(theta_t=theta_t)
    E = _out(E, (3, 3), "E")
    dE_dz = _out(dE_dz, (3, 3, N_Z), "dE_dz")
    section_frame_kernel(z, float(theta_t), E, dE_dz)
    return E, dE_dz


def deformed_to_shaft(E: np.ndarray, psi: float) -> np.ndarray:
    """Combined matrix ``[T][T_pl][T_lf][T_fr][T_rs]`` of Eq. 11 from ``E`` of `section_frame`.

    Parameters
    ----------
    E : ndarray, shape (3, 3)
        Deformed axes in rotating components (rows).
    psi : float
        Azimuth (rad).

    Returns
    -------
    ndarray, shape (3, 3)
        Rows: deformed axes in shaft-frame components. A shaft-frame vector ``V_s`` has
        deformed-frame components ``(U_R, U_T, U_P) = M @ V_s``.
    """
    return np.asarray(E) @ T_rs(psi)


def pitch_axis_kinematics(
    z: np.ndarray,
    z_dot: np.ndarray,
    x: float,
    d_of: float,
    d_fl: float,
    d_lp: float,
    Omega: float,
    out: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position and absolute velocity of the pitch-axis point (``eta = zeta_s = 0``) of Eq. 11.

    Parameters
    ----------
    z, z_dot : array_like, shape (9,)
        Local variables and their time derivatives (rad/s, m/s, 1/s).
    x : float
        Span station from the pitch hinge (m).
    d_of, d_fl, d_lp : float
        Hinge offsets (m).
    Omega : float
        Rotor speed (rad/s), ``omega = Omega e_z``.
    out : tuple of 4 ndarrays, optional
        ``(pos (3,), vel (3,), dpos_dz (3, 9), dvel_dz (3, 9))`` written in place.

    Returns
    -------
    pos : ndarray, shape (3,)
        ``R_s`` in rotating components (m).
    vel : ndarray, shape (3,)
        Absolute (inertial) velocity ``r_z z_dot + omega x r`` in rotating components (m/s);
        shaft-frame components are ``T_rs(psi).T @ vel``.
    dpos_dz : ndarray, shape (3, 9)
        ``dR_s/dz`` (= ``d vel / d z_dot``), for Eq. 13.
    dvel_dz : ndarray, shape (3, 9)
        ``d vel / d z`` at fixed ``z_dot`` (for the aerodynamic tangents).
    """
    z = _check_z(z)
    z_dot = _check_z(z_dot, "z_dot")
    _check_finite(x=x, d_of=d_of, d_fl=d_fl, d_lp=d_lp, Omega=Omega)
    if out is None:
        out = (np.zeros(3), np.zeros(3), np.zeros((3, N_Z)), np.zeros((3, N_Z)))
    pos = _out(out[0], (3,), "pos")
    vel = _out(out[1], (3,), "vel")
    dpos = _out(out[2], (3, N_Z), "dpos_dz")
    dvel = _out(out[3], (3, N_Z), "dvel_dz")
    pitch_axis_kernel(
        z,
        z_dot,
        float(x),
        float(d_of),
        float(d_fl),
        float(d_lp),
        float(Omega),
        pos,
        vel,
        dpos,
        dvel,
    )
    return pos, vel, dpos, dvel
