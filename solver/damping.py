"""Structural damping matrices (paper Sec. III and IV: "1 % critical structural damping on the
first and second lag modes").

Modal damping
-------------
Let ``K phi_i = omega_i^2 M phi_i`` with ``M`` symmetric positive definite and ``K`` symmetric
(positive semidefinite), ``Phi = [phi_1 ... phi_n]`` and modal masses ``mu_i = phi_i^T M phi_i``.
For a chosen set ``S`` of modes with ratios ``zeta_i`` the matrix

    C_s = M Phi_S diag(2 zeta_i omega_i / mu_i) Phi_S^T M            (n, n)

satisfies ``phi_j^T C_s phi_k = delta_jk 2 zeta_j omega_j mu_j`` for j in S and 0 otherwise
(M-orthogonality, ``phi_j^T M phi_k = mu_j delta_jk``). The modal equations of
``M q_ddot + C_s q_dot + K q = 0`` therefore decouple into
``q_j'' + 2 zeta_j omega_j q_j' + omega_j^2 q_j = 0``: the chosen modes get exactly the damping
ratio zeta_j (complex eigenvalues ``-zeta omega +/- i omega sqrt(1 - zeta^2)``) and every other
mode stays undamped, with unchanged mode shapes. The code mass-normalizes (``mu_i = 1``), which
reduces the formula to ``C_s = M Phi_S diag(2 zeta omega) Phi_S^T M``.

For the blade this is built once on the nonrotating, constrained structural ``M, K`` and added to
the tangent damping ``C`` and the residual as ``C_s q_dot``; in rotation (gyroscopic coupling,
centrifugal stiffening) the damping of the rotating modes is then close to, not exactly, zeta.

Rayleigh damping
----------------
``C = alpha M + beta K`` gives ``zeta(omega) = alpha / (2 omega) + beta omega / 2``; fitting two
modes ``(omega_1, zeta_1), (omega_2, zeta_2)`` solves that 2 x 2 system. Unlike modal damping it
also damps every other mode (more at high frequency).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "dominant_dof_selector",
    "modal_damping_matrix",
    "modal_damping_ratios",
    "normal_modes",
    "rayleigh_coefficients",
    "rayleigh_damping_matrix",
]


def _check_pair(M, K, sym_rtol: float = 1e-10) -> tuple[FloatArray, FloatArray]:
    M = np.asarray(M, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64)
    n = M.shape[0]
    if M.shape != (n, n) or K.shape != (n, n):
        raise ValueError(f"M and K must be square of one size, got {M.shape}, {K.shape}")
    for name, A in (("M", M), ("K", K)):
        scale = max(float(np.max(np.abs(A))), np.finfo(float).tiny)
        if np.max(np.abs(A - A.T)) > sym_rtol * scale:
            raise ValueError(f"{name} is not symmetric (relative tolerance {sym_rtol})")
    return M, K


def normal_modes(M, K) -> tuple[FloatArray, FloatArray]:
    """Undamped normal modes of ``K phi = omega^2 M phi``, ascending.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Symmetric positive definite mass matrix.
    K : array_like, shape (n, n)
        Symmetric positive semidefinite stiffness matrix.

    Returns
    -------
    omega : ndarray, shape (n,)
        Natural circular frequencies, rad/s (tiny negative eigenvalues from round-off are
        clipped to 0).
    Phi : ndarray, shape (n, n)
        Mass-normalized mode shapes in columns, ``Phi^T M Phi = I``.
    """
    M, K = _check_pair(M, K)
    lam, Phi = scipy.linalg.eigh(K, M)  # raises LinAlgError if M is not positive definite
    if lam[0] < -1e-8 * max(abs(lam[-1]), 1.0):
        raise ValueError(f"K is not positive semidefinite (lowest eigenvalue {lam[0]:.3e})")
    return np.sqrt(np.clip(lam, 0.0, None)), Phi


def dominant_dof_selector(dofs: Sequence[int], count: int, min_fraction: float = 0.5):
    """Selector of the ``count`` lowest modes whose kinetic energy lies mostly in ``dofs``.

    For a mass-normalized mode ``phi`` the kinetic-energy fraction in a DOF set D is
    ``sum_{i in D} phi_i (M phi)_i`` (the fractions over all DOF sum to 1). E.g. the first two
    lag modes: ``dofs`` = the lead-lag (v, v') DOF indices of the assembled model, ``count=2``.

    Returns
    -------
    callable ``selector(omega, Phi, M) -> list[int]`` for :func:`modal_damping_matrix`.
    """
    dof_idx = np.asarray(dofs, dtype=np.intp)

    def selector(omega: FloatArray, Phi: FloatArray, M: FloatArray) -> list[int]:
        MPhi = M @ Phi
        frac = np.sum(Phi[dof_idx, :] * MPhi[dof_idx, :], axis=0)
        chosen = [int(i) for i in np.flatnonzero(frac >= min_fraction)[:count]]
        if len(chosen) < count:
            raise ValueError(
                f"only {len(chosen)} modes have a kinetic-energy fraction >= {min_fraction} "
                f"in the given DOF, {count} requested"
            )
        return chosen

    return selector


def modal_damping_matrix(
    M,
    K,
    modes: Sequence[int] | Callable[..., Sequence[int]],
    zeta,
) -> FloatArray:
    """Damping matrix that gives the chosen modes exactly the ratios ``zeta`` (others 0).

    Parameters
    ----------
    M, K : array_like, shape (n, n)
        Symmetric mass (SPD) and stiffness (PSD) matrices, consistent units (kg, N/m...).
    modes : sequence of int or callable
        Indices into the ascending mode list of :func:`normal_modes`, or a selector
        ``selector(omega, Phi, M) -> indices`` (e.g. :func:`dominant_dof_selector`).
    zeta : float or array_like, shape (len(modes),)
        Damping ratios (-), ``0 <= zeta``.

    Returns
    -------
    C_s : ndarray, shape (n, n)
        ``M Phi_S diag(2 zeta omega) Phi_S^T M`` (symmetric, PSD), units of M per s.
    """
    M, K = _check_pair(M, K)
    omega, Phi = normal_modes(M, K)
    chosen = modes(omega, Phi, M) if callable(modes) else modes
    idx = np.asarray(chosen, dtype=np.intp).reshape(-1)
    if idx.size == 0:
        return np.zeros_like(M)
    if np.any((idx < 0) | (idx >= M.shape[0])) or np.unique(idx).size != idx.size:
        raise ValueError(f"mode indices must be distinct and in [0, {M.shape[0]}), got {idx}")
    z = np.broadcast_to(np.asarray(zeta, dtype=np.float64), idx.shape)
    if np.any(~np.isfinite(z) | (z < 0.0)):
        raise ValueError("damping ratios must be finite and non-negative")
    MPhi = M @ Phi[:, idx]  # (n, m)
    C = (MPhi * (2.0 * z * omega[idx])) @ MPhi.T
    return 0.5 * (C + C.T)


def modal_damping_ratios(M, C, K) -> tuple[FloatArray, FloatArray]:
    """Damping ratios of ``M q'' + C q' + K q = 0`` from its complex eigenvalues.

    Solves the first-order companion problem ``[[0, I], [-M^-1 K, -M^-1 C]]`` and keeps the
    eigenvalues with ``Im >= 0``; ``zeta = -Re(lambda) / |lambda|``, ``omega = |lambda|``.

    Returns
    -------
    omega : ndarray, shape (n,)
        Undamped-equivalent circular frequency |lambda|, rad/s, ascending.
    zeta : ndarray, shape (n,)
        Damping ratio (-).
    """
    M = np.asarray(M, dtype=np.float64)
    n = M.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(M, K)
    A[n:, n:] = -np.linalg.solve(M, C)
    lam = np.linalg.eigvals(A)
    # Eigenvalues of a real matrix come in conjugate pairs; keep the upper member of each
    # (all modes assumed underdamped, zeta < 1).
    upper = lam[lam.imag > 0.0]
    if upper.size != n:
        raise ValueError("some modes are overdamped or static; ratios undefined here")
    upper = upper[np.argsort(np.abs(upper))]
    return np.abs(upper), -upper.real / np.abs(upper)


def rayleigh_coefficients(
    omega_1: float, omega_2: float, zeta_1: float, zeta_2: float
) -> tuple[float, float]:
    """Rayleigh ``alpha`` (1/s) and ``beta`` (s) with ``zeta(omega_i) = zeta_i``, i = 1, 2.

    Solves ``alpha / (2 omega_i) + beta omega_i / 2 = zeta_i``; omegas in rad/s, distinct.
    """
    w1, w2 = float(omega_1), float(omega_2)
    if not (w1 > 0.0 and w2 > 0.0 and w1 != w2):
        raise ValueError("omega_1, omega_2 must be positive and distinct")
    A = np.array([[1.0 / (2.0 * w1), w1 / 2.0], [1.0 / (2.0 * w2), w2 / 2.0]])
    alpha, beta = np.linalg.solve(A, [zeta_1, zeta_2])
    return float(alpha), float(beta)


def rayleigh_damping_matrix(M, K, alpha: float, beta: float) -> FloatArray:
    """``C = alpha M + beta K``, shape (n, n); alpha in 1/s, beta in s."""
    M, K = _check_pair(M, K)
    return alpha * M + beta * K
