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

For the blade (`structural_damping_matrix`) this is built once on the nonrotating, constrained
structural ``M, K`` of the blade without absorber (`bare_blade`), on the modes named by
``model.damping.modes`` (labels of `solver.dofs.label_modes`), and added to the tangent damping
``C`` and the residual as ``C_s q_dot``; in rotation (gyroscopic coupling, centrifugal
stiffening) the damping of the rotating modes is then close to, not exactly, zeta. Only the
modes up to the highest named one are computed (`lowest_normal_modes`: shift-invert Lanczos,
checked by a Sturm count), not the whole spectrum.

Rayleigh damping
----------------
``C = alpha M + beta K`` gives ``zeta(omega) = alpha / (2 omega) + beta omega / 2``; fitting two
modes ``(omega_1, zeta_1), (omega_2, zeta_2)`` solves that 2 x 2 system. Unlike modal damping it
also damps every other mode (more at high frequency).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

import numba
import numpy as np
import scipy.linalg
from numpy.typing import NDArray
from scipy.linalg.lapack import dgecon, dgetrf, dgetrs, dsytrf

from solver._jit import JIT
from solver.dofs import DofMap, energy_fractions, label_modes
from solver.params import BladeModel, ParameterError

FloatArray = NDArray[np.float64]

__all__ = [
    "bare_blade",
    "dominant_dof_selector",
    "lowest_normal_modes",
    "modal_damping_matrix",
    "modal_damping_ratios",
    "near_singular",
    "normal_modes",
    "rayleigh_coefficients",
    "rayleigh_damping_matrix",
    "structural_damping_matrix",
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
    return _modal_damping(M, omega[idx], Phi[:, idx], zeta)


def _modal_damping(M: FloatArray, omega: FloatArray, Phi: FloatArray, zeta) -> FloatArray:
    """``M Phi diag(2 zeta omega) Phi^T M`` for mass-normalized columns ``Phi`` (n, m)."""
    z = np.broadcast_to(np.asarray(zeta, dtype=np.float64), omega.shape)
    if np.any(~np.isfinite(z) | (z < 0.0)):
        raise ValueError("damping ratios must be finite and non-negative")
    MPhi = M @ Phi  # (n, m)
    C = (MPhi * (2.0 * z * omega)) @ MPhi.T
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


# ------------------------------------------------------------------ lowest modes (Lanczos)
def lowest_normal_modes(M, K, count: int) -> tuple[FloatArray, FloatArray]:
    """The ``count`` lowest modes of ``K phi = omega^2 M phi``, as :func:`normal_modes` gives
    its first ``count`` (to round-off).

    Shift-invert Lanczos on ``(K + s M)^-1 M`` (an LU of ``K + s M``; ``s = 0`` unless K is
    singular) in the M inner product with full reorthogonalization, grown until the
    ``count + 1`` lowest Ritz pairs have residuals below ``4 eps`` of their eigenvalue. A Sturm
    count (the negative pivots of an LDL^T of ``K - sigma M``, sigma between the ``count``-th
    and the next frequency) checks that no eigenvalue was skipped (a single Krylov vector sees
    only one copy of a repeated one in exact arithmetic); when it disagrees, or the problem is
    small, the dense :func:`normal_modes` is used instead. On the blades the Lanczos
    frequencies are the more accurate (1e-12 against 4e-10 for the dense ``eigh`` on the first
    mode, measured by Rayleigh quotients in long double).

    Returns ``omega`` (count,) in rad/s, ascending, and ``Phi`` (n, count), mass-normalized.
    """
    M, K = _check_pair(M, K)
    return _lowest_modes(M, K, int(count))


def _lowest_modes(M: FloatArray, K: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """`lowest_normal_modes` without the checks of M and K."""
    n = M.shape[0]
    if not 1 <= count <= n:
        raise ValueError(f"count must be in [1, {n}], got {count}")
    if n <= 40 or 2 * count + 12 > n:
        omega, Phi = normal_modes(M, K)
        return omega[:count], Phi[:, :count]
    shift = 0.0
    lu, piv, info = dgetrf(K)
    if info != 0 or near_singular(K, lu):
        # K singular (a free hinge at rest): move the pole off zero
        shift = math.sqrt(np.finfo(float).eps) * float(np.trace(K) / np.trace(M))
        lu, piv, info = dgetrf(K + shift * M)
    found = None if info != 0 else _lanczos(M, lambda x: dgetrs(lu, piv, x)[0], count + 1)
    if found is not None:
        theta, Phi = found
        omega2 = 1.0 / theta - shift
        sigma = 0.5 * (omega2[count - 1] + omega2[count])
        if omega2[count] > omega2[count - 1] and _negative_pivots(K - sigma * M) == count:
            order = np.argsort(omega2[:count], kind="stable")
            omega = np.sqrt(np.clip(omega2[:count], 0.0, None))[order]
            return omega, Phi[:, :count][:, order]
    omega, Phi = normal_modes(M, K)
    return omega[:count], Phi[:, :count]


def near_singular(A: FloatArray, lu: FloatArray) -> bool:
    """Whether A, given its LU (`scipy.linalg.lapack.dgetrf`), is singular to working
    precision: reciprocal condition number (LAPACK's 1-norm estimate) below ``1e3 eps``; the
    estimate is skipped when the pivots of the LU are within 1e10 of each other."""
    pivots = np.abs(np.diagonal(lu))
    if float(np.min(pivots)) > 1e-10 * float(np.max(pivots)):
        return False
    anorm = float(np.max(np.sum(np.abs(A), axis=0)))
    return bool(dgecon(lu, anorm)[0] < 1e3 * np.finfo(float).eps)


def _lanczos(
    M: FloatArray, solve: Callable[[FloatArray], FloatArray], count: int
) -> tuple[FloatArray, FloatArray] | None:
    """The ``count`` largest eigenpairs of ``op = solve(M x)`` (self-adjoint in the M inner
    product): ``theta`` descending and M-orthonormal vectors; None if it stopped short."""
    n = M.shape[0]
    eps = np.finfo(float).eps
    capacity = min(n, 2 * count + 10)
    V = np.empty((capacity + 1, n))
    MV = np.empty((capacity + 1, n))
    T = np.zeros((capacity + 1, capacity))
    v = np.random.default_rng(0).standard_normal(n)
    Mv = M @ v
    norm = math.sqrt(float(v @ Mv))
    V[0], MV[0] = v / norm, Mv / norm
    scale, p, j = 0.0, capacity, 0
    while True:
        if p > capacity:
            capacity = p
            V = np.concatenate([V, np.empty((capacity + 1 - V.shape[0], n))])
            MV = np.concatenate([MV, np.empty((capacity + 1 - MV.shape[0], n))])
            T = np.pad(T, ((0, capacity + 1 - T.shape[0]), (0, capacity - T.shape[1])))
        while j < p:
            V[j + 1] = solve(MV[j])
            beta, h_norm = _m_orthogonalize(M, V, MV, T, j)
            scale = max(scale, h_norm + beta)
            j += 1
            if beta <= n * eps * scale:
                return None  # invariant subspace: a repeated eigenvalue or a poor start
        Tj = T[:j, :j]
        theta, S = scipy.linalg.eigh(0.5 * (Tj + Tj.T), check_finite=False)
        theta, S = theta[::-1], S[:, ::-1]
        converged = np.abs(T[j, j - 1] * S[j - 1]) <= 4.0 * eps * np.abs(theta)
        if np.all(converged[:count]):
            return theta[:count], V[:j].T @ S[:, :count]
        if j >= n:
            return None
        p = min(n, j + count // 2 + 10)


@numba.njit(**JIT)
def _m_orthogonalize(M, V, MV, T, j):  # pragma: no cover - numba
    """M-orthogonal Gram-Schmidt of row ``j + 1`` of V against rows 0..j (``MV = V M``),
    twice; coefficients into column j of T, the M-norm below them; normalizes the row and
    stores its M product in MV. Returns the M-norm and the norm of the coefficients."""
    w = V[j + 1]
    h = MV[: j + 1] @ w
    w -= h @ V[: j + 1]
    h2 = MV[: j + 1] @ w
    w -= h2 @ V[: j + 1]
    h += h2
    Mw = M @ w
    beta = math.sqrt(max(w @ Mw, 0.0))
    T[: j + 1, j] = h
    T[j + 1, j] = beta
    if beta > 0.0:
        w /= beta
        MV[j + 1] = Mw / beta
    return beta, math.sqrt(h @ h)


def _negative_pivots(A: FloatArray) -> int:
    """Number of negative eigenvalues of the symmetric ``A`` (Sylvester: those of D in
    the Bunch-Kaufman ``A = L D L^T``)."""
    ldu, ipiv, info = dsytrf(A, lower=1)
    if info < 0:  # pragma: no cover - argument error
        raise ValueError("dsytrf failed")
    count, k, n = 0, 0, A.shape[0]
    while k < n:
        if ipiv[k] > 0:  # 1 x 1 block
            count += int(ldu[k, k] < 0.0)
            k += 1
        else:  # 2 x 2 block in rows k, k + 1
            a, b, c = ldu[k, k], ldu[k + 1, k], ldu[k + 1, k + 1]
            det = a * c - b * b
            count += 1 if det < 0.0 else (2 if a + c < 0.0 else 0)
            k += 2
    return count


# --------------------------------------------------------- the blade's structural damping
class _BareSystem(Protocol):
    n_dof: int
    dofs: DofMap

    def evaluate(self, t, q, q_dot, q_ddot, r_out, M_out, C_out, K_out) -> None: ...


def bare_blade(model: BladeModel) -> BladeModel:
    """The blade ``model.damping`` is defined on: nonrotating, without absorber."""
    return model.with_rotor_speed(0.0).with_changes(absorber=None)


def structural_damping_matrix(
    model: BladeModel, dofs: DofMap, system: Callable[..., _BareSystem]
) -> FloatArray:
    """C_s (n_dof, n_dof): ``model.damping.ratio`` on the named modes of the bare blade.

    The modes are those of the nonrotating blade without absorber (`bare_blade`; the paper's
    "1 % critical structural damping for the first and second lagwise modes"), labelled as in
    `solver.dofs.label_modes`; C_s acts on the blade DOFs only (the leading block of ``dofs``),
    not on the absorber stroke. ``system`` builds the bare blade's equations,
    ``system(bare_model, structural_damping=<empty>)`` (`solver.system.BladeSystem`, passed in
    so that this module does not depend on it); its M and K at rest are the modal problem.
    Only the modes up to the highest named one are computed (`lowest_normal_modes`).
    """
    C_full = np.zeros((dofs.n_dof, dofs.n_dof))
    wanted = model.damping.modes
    if not wanted or model.damping.ratio == 0.0:
        return C_full
    bare = system(bare_blade(model), structural_damping=np.zeros((0, 0)))
    m = bare.n_dof
    zero = np.zeros(m)
    M, C, K = (np.zeros((m, m)) for _ in range(3))
    bare.evaluate(0.0, zero, zero, zero, np.zeros(m), M, C, K)
    K = 0.5 * (K + K.T)
    groups = bare.dofs.groups()
    # first try: the named modes lie among the lowest 3 x (their highest index in a group)
    index = max(int("".join(ch for ch in w if ch.isdigit()) or 1) for w in wanted)
    count = min(m, max(len(wanted), 3 * index))
    while True:
        omega, Phi = _lowest_modes(M, K, count)
        labels = label_modes(energy_fractions(Phi, M @ Phi, groups))
        missing = [w for w in wanted if w not in labels]
        if not missing:
            break
        if count == m:
            raise ParameterError(
                f"damping.modes: no mode labelled {missing} in the nonrotating blade; "
                f"its modes are {labels[:12]}"
            )
        count = min(m, max(2 * count, 12))
    idx = [labels.index(w) for w in wanted]
    C_full[:m, :m] = _modal_damping(M, omega[idx], Phi[:, idx], model.damping.ratio)
    return C_full
