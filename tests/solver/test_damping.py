"""Verification of solver.damping.

Reference: the complex eigenvalues of ``M q'' + C q' + K q = 0``, computed here from the
first-order companion matrix with plain numpy (not the code under test), give the damping ratio
``zeta = -Re(lambda) / |lambda|`` of each mode. For the modal damping matrix the modal equations
decouple exactly (M-orthogonality), so the requested modes must show zeta_i and the others 0,
with unchanged |lambda| = omega_i. Undamped omegas from scipy.linalg.eigh(K, M) directly.

The lowest modes by Lanczos (`lowest_normal_modes`) against the exact spectrum of
constructed pairs (``K = M Phi diag(omega^2) Phi^T M``, Phi M-orthonormal) and the dense
`normal_modes`, with repeated and zero frequencies; the Sturm count against numpy's eigvalsh;
the blade's C_s (`structural_damping_matrix`) against the former dense build from every mode of
the bare blade.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from solver.bench import bench_model
from solver.damping import (
    _negative_pivots,
    dominant_dof_selector,
    lowest_normal_modes,
    modal_damping_matrix,
    modal_damping_ratios,
    normal_modes,
    rayleigh_coefficients,
    rayleigh_damping_matrix,
    structural_damping_matrix,
)
from solver.modes import bare_blade_modes
from solver.params import ParameterError, load_preset
from solver.system import BladeSystem

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)


def companion_eigs(M, C, K):
    """Upper-half-plane eigenvalues of the quadratic problem, sorted by |lambda| (naive)."""
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    return lam[np.argsort(np.abs(lam))]


def random_pair(seed, n=6):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.standard_normal((n, n))
    K = 100.0 * (B @ B.T + 0.5 * np.eye(n))
    return M, K


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_modal_damping_exact_ratios_random_spd(seed):
    """Random SPD 6-DOF: modes (0, 1) at 1 % and mode 4 at 5 %; all others 0.
    Tolerances: zeta to 1e-10 absolute (eigenvalue round-off relative to |lambda| ~ 1e-13 times
    the condition of the eigenproblem), |lambda| = omega_i to 1e-10 relative."""
    M, K = random_pair(seed)
    omega_ref = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    modes, zetas = [0, 1, 4], [0.01, 0.01, 0.05]
    C = modal_damping_matrix(M, K, modes, zetas)
    assert np.allclose(C, C.T, rtol=0, atol=1e-14 * np.max(np.abs(C)))
    lam = companion_eigs(M, C, K)
    zeta = -lam.real / np.abs(lam)
    expected = np.zeros(6)
    expected[modes] = zetas
    assert np.max(np.abs(zeta - expected)) <= 1e-10
    assert np.allclose(np.abs(lam), omega_ref, rtol=1e-10)
    # The helper agrees with the naive companion solve.
    w2, z2 = modal_damping_ratios(M, C, K)
    assert np.allclose(z2, zeta, atol=1e-12) and np.allclose(w2, np.abs(lam), rtol=1e-12)


def test_modal_damping_modal_projection():
    """Phi^T C_s Phi = diag(2 zeta omega) on the chosen modes, 0 elsewhere (1e-12 of max),
    with Phi from scipy eigh (mass-normalized) independently of normal_modes."""
    M, K = random_pair(5)
    lam, Phi = scipy.linalg.eigh(K, M)
    C = modal_damping_matrix(M, K, [2, 3], 0.02)
    P = Phi.T @ C @ Phi
    D = np.zeros((6, 6))
    D[2, 2] = 2 * 0.02 * np.sqrt(lam[2])
    D[3, 3] = 2 * 0.02 * np.sqrt(lam[3])
    assert np.max(np.abs(P - D)) <= 1e-12 * np.max(np.abs(D))


def test_selector_by_dof_group():
    """Two uncoupled subsystems ("flap" DOF 0-2 and "lag" DOF 3-5, block diagonal M, K) with
    interleaved frequencies: the selector of the two lowest lag-dominated modes must pick exactly
    the two lowest eigenvalues of the lag block (reference: eigh of the block alone), and only
    they are damped (1e-10)."""
    Mf, Kf = random_pair(11, 3)
    Ml, Kl = random_pair(12, 3)
    Kl = Kl * 3.0
    M = scipy.linalg.block_diag(Mf, Ml)
    K = scipy.linalg.block_diag(Kf, Kl)
    lag_w = np.sqrt(scipy.linalg.eigh(Kl, Ml, eigvals_only=True))
    flap_w = np.sqrt(scipy.linalg.eigh(Kf, Mf, eigvals_only=True))
    sel = dominant_dof_selector([3, 4, 5], count=2)
    C = modal_damping_matrix(M, K, sel, [0.01, 0.01])
    omega, zeta = modal_damping_ratios(M, C, K)
    for w in lag_w[:2]:
        i = np.argmin(np.abs(omega - w))
        assert abs(omega[i] / w - 1.0) < 1e-10 and abs(zeta[i] - 0.01) < 1e-10
    for w in np.concatenate([lag_w[2:], flap_w]):
        i = np.argmin(np.abs(omega - w))
        assert abs(zeta[i]) < 1e-10
    with pytest.raises(ValueError, match="requested"):
        modal_damping_matrix(M, K, dominant_dof_selector([3, 4, 5], count=4), 0.01)


def test_normal_modes_mass_normalized():
    M, K = random_pair(3)
    omega, Phi = normal_modes(M, K)
    assert np.allclose(Phi.T @ M @ Phi, np.eye(6), atol=1e-12)
    assert np.allclose(K @ Phi, M @ Phi * omega**2, rtol=0, atol=1e-9 * np.max(np.abs(K)))
    assert np.all(np.diff(omega) > 0)


def test_rayleigh_fit():
    """alpha, beta from two modes reproduce zeta_1, zeta_2 exactly (1e-12) in the companion
    eigenvalues; other modes follow zeta = alpha / (2 w) + beta w / 2 (1e-10)."""
    M, K = random_pair(4)
    omega = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    alpha, beta = rayleigh_coefficients(omega[0], omega[2], 0.01, 0.03)
    C = rayleigh_damping_matrix(M, K, alpha, beta)
    lam = companion_eigs(M, C, K)
    zeta = -lam.real / np.abs(lam)
    assert zeta[0] == pytest.approx(0.01, abs=1e-12)
    assert zeta[2] == pytest.approx(0.03, abs=1e-12)
    assert np.allclose(zeta, alpha / (2 * omega) + beta * omega / 2, atol=1e-10)


def test_validation():
    M, K = random_pair(0)
    with pytest.raises(ValueError, match="symmetric"):
        modal_damping_matrix(M, K + np.triu(np.ones((6, 6)), 1), [0], 0.01)
    with pytest.raises(ValueError, match="distinct"):
        modal_damping_matrix(M, K, [0, 0], 0.01)
    with pytest.raises(ValueError):
        modal_damping_matrix(M, K, [7], 0.01)
    with pytest.raises(ValueError, match="non-negative"):
        modal_damping_matrix(M, K, [0], -0.01)
    with pytest.raises(np.linalg.LinAlgError):
        normal_modes(-M, K)
    with pytest.raises(ValueError):
        rayleigh_coefficients(1.0, 1.0, 0.01, 0.01)
    assert np.all(modal_damping_matrix(M, K, [], []) == 0.0)


# ------------------------------------------------------------------ lowest modes (Lanczos)
def _rotated_pair(omega: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """M SPD (random), K with the generalized eigenvalues omega^2 exactly: K = M Q w^2 Q^T M
    for a random M-orthonormal Q."""
    n = omega.size
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    M = A @ A.T / n + np.eye(n)
    L = np.linalg.cholesky(M)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Phi = np.linalg.solve(L.T, Q)  # Phi^T M Phi = I
    MPhi = M @ Phi
    K = MPhi @ np.diag(omega**2) @ MPhi.T
    return 0.5 * (M + M.T), 0.5 * (K + K.T)


@pytest.mark.parametrize("count", [1, 5, 12])
def test_lowest_normal_modes_are_the_first_of_normal_modes(count: int) -> None:
    """Reference: the dense `normal_modes` (scipy eigh). Frequencies to 1e-9 relative, shapes
    to 1e-7 (sign apart; the dense eigh is the less accurate one, ~1e-10 on these)."""
    omega = np.geomspace(1.0, 1e4, 80)
    M, K = _rotated_pair(omega, 7)
    w, Phi = lowest_normal_modes(M, K, count)
    w0, Phi0 = normal_modes(M, K)
    assert np.allclose(w, omega[:count], rtol=1e-9)
    assert np.allclose(w, w0[:count], rtol=1e-9)
    assert np.allclose(Phi.T @ M @ Phi, np.eye(count), atol=1e-10)
    overlap = np.abs(np.diag(Phi0[:, :count].T @ M @ Phi))
    assert np.allclose(overlap, 1.0, atol=1e-7)


def test_lowest_normal_modes_repeated_and_zero_frequencies() -> None:
    """Pairs of equal frequencies (each found twice) and a rigid-body mode (K singular: the
    pole is moved off zero)."""
    pairs = np.repeat(np.arange(1.0, 31.0), 2)
    M, K = _rotated_pair(pairs, 8)
    w, _ = lowest_normal_modes(M, K, 7)
    assert np.allclose(w, pairs[:7], rtol=1e-9)
    rigid = np.concatenate([[0.0], np.arange(1.0, 60.0)])
    M, K = _rotated_pair(rigid, 9)
    w, Phi = lowest_normal_modes(M, K, 4)
    assert abs(w[0]) < 1e-5
    assert np.allclose(w[1:], rigid[1:4], rtol=1e-9)
    assert np.allclose(Phi.T @ M @ Phi, np.eye(4), atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sturm_count_is_the_number_of_negative_eigenvalues(seed: int) -> None:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((50, 50))
    A = A + A.T
    assert _negative_pivots(A) == int(np.sum(np.linalg.eigvalsh(A) < 0.0))


def test_blade_structural_damping_as_the_dense_build() -> None:
    """C_s of the bench blade against the former build (every mode of the bare blade by dense
    eigh, `modal_damping_matrix`): equal to 1e-8 of its largest entry (the dense eigenvectors
    carry ~1e-10)."""
    model = bench_model(300.0)
    system = BladeSystem(model)
    _, _, labels, M, K = bare_blade_modes(model)
    m = M.shape[0]
    idx = [labels.index(w) for w in model.damping.modes]
    dense = modal_damping_matrix(M, 0.5 * (K + K.T), idx, model.damping.ratio)
    C = structural_damping_matrix(model, system.dofs, BladeSystem)
    assert np.max(np.abs(C[:m, :m] - dense)) <= 1e-8 * np.max(np.abs(dense))
    assert not np.any(C[m:]) and not np.any(C[:, m:])  # nothing on the absorber stroke
    assert np.array_equal(C, system.structural_damping)


def test_blade_structural_damping_names_a_missing_mode() -> None:
    model = load_preset("uniform-blade")
    model = model.with_changes(damping=dataclasses.replace(model.damping, modes=("1L", "25L")))
    with pytest.raises(ParameterError, match=r"no mode labelled \['25L'\].*its modes are"):
        BladeSystem(model)
