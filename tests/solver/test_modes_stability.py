"""Stability classification and robustness of the eigensolver of `solver.modes`.

A mode is unstable when its growth rate Re(lambda) exceeds ``growth_rate_tolerance_1_s``, ten
times the first-order error bound of the computed eigenvalue (residual and its rounding bound
over ``|y^T Q'(lambda) x|``, module docstring). What is checked, and against what:

- round-off is not instability: the uniform blade at 436 rpm, whose QZ growth rates (the former
  path, computed here with scipy directly) are positive for some undamped modes (~1e-8 1/s, the
  UNSTABLE marks of issue 7) but within their own error bound, is stable with both eigensolvers;
- physical instabilities stay: the Sec. III absorber spun to 300 rpm diverges (a real root of
  +12.5 1/s: the largest real eigenvalue of the companion matrix, numpy, refined by Newton on
  the quadratic problem, `tests.reference.dense_modes`); a mode given a known negative damping,
  growth 1e-3 1/s (a decoupled mode: ``lambda = sigma +- i sqrt(omega^2 - sigma^2)``), is
  flagged with that growth rate, in a small system and on the blade matrices (1F of the uniform
  blade at 300 rpm with ``-2 sigma M phi phi^T M`` on its mass-normalized real shape; to 1e-4,
  the in-plane part of 1F that the real shape leaves out: measured 2e-5);
- an undamped divergence ``+-a`` is reported by its growing root;
- repeated eigenvalues (identical flap and lag sections at rest) and a singular K (free hinges
  at rest: rigid-body modes at 0 Hz, stable) give the dense path's modes;
- no import cycle: `solver.system` and `solver.damping` import without `solver.modes`.

Where the exact eigenvalue is known (or refined), a computed one is compared within its own
``growth_rate_tolerance_1_s``, never at fixed digits: those depend on the BLAS kernels (the
suite also runs under forced OpenBLAS core types, `make test-portable`).
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

from solver.bench import bench_model
from solver.commands import modes_command
from solver.dofs import DofMap
from solver.modes import (
    EigenMethod,
    _arnoldi,
    _growth_tolerances,
    compute_modes,
    linearized_about_equilibrium,
    modes_of,
    undamped,
)
from solver.params import Hinge, Hinges, load_preset
from solver.system import BladeSystem
from tests.reference.dense_modes import refine_eigenvalue

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

RPM = 2.0 * math.pi / 60.0
METHODS: list[EigenMethod] = ["krylov", "dense"]


def _matrices(model):
    _, M, C, K = linearized_about_equilibrium(BladeSystem(model))
    return M, C, K


def _toy_dofs(n: int) -> DofMap:
    return DofMap(
        n_dof=n,
        n_elements=0,
        hinge_index=np.full(3, -1, dtype=np.int64),
        element_dofs=np.zeros((0, 15), dtype=np.int64),
        absorber_index=-1,
        kinds=tuple(("w", "v", "phi")[i % 3] for i in range(n)),
        stations_m=np.zeros(n),
    )


def _rotated(*matrices: np.ndarray, seed: int = 0) -> list[np.ndarray]:
    """``Q^T A Q`` for a random orthogonal Q: the same eigenvalues, no diagonal structure."""
    n = matrices[0].shape[0]
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return [Q.T @ A @ Q for A in matrices]


# --------------------------------------------------------------------------- round-off
def test_436_rpm_is_stable_although_qz_growth_rates_are_positive() -> None:
    out = modes_command("uniform-blade", rpm=436.0)
    assert out["warnings"] == []
    assert all(m["stable"] for m in out["modes"])
    assert all(0.0 < m["growth_rate_tolerance_1_s"] < 1e-4 for m in out["modes"])
    model = load_preset("uniform-blade").with_rotor_speed(436.0 * RPM)
    M, C, K = _matrices(model)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, vec = scipy.linalg.eig(A, B, right=True)  # as the former path
    # QZ's own growth rates are round-off: positive for some modes (1e-9 to 2e-8 1/s with the
    # OpenBLAS kernels tried, 1e-7 with two BLAS threads), each within its own error bound
    upper = (lam.imag > 0.0) & np.isfinite(lam)
    roots, X = lam[upper], vec[:n, upper]
    order = np.argsort(np.abs(roots))[:10]
    roots, X = roots[order], X[:, order]
    bound = _growth_tolerances(M, C, K, roots, X, M @ X)
    assert np.all(roots.real <= bound)
    for method in METHODS:
        modes = compute_modes(model, None, 10, method=method)
        assert all(m.stable for m in modes), method


# ----------------------------------------------------------------------- physical growth
@pytest.mark.parametrize("method", METHODS)
def test_diverging_absorber_stays_unstable(method: EigenMethod) -> None:
    model = bench_model(0.0).with_rotor_speed(300.0 * RPM)  # Sec. III absorber, 5 Hz
    M, C, K = _matrices(model)
    n = M.shape[0]
    companion = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]]
    )
    roots, vectors = np.linalg.eig(companion)
    i = int(np.argmax(roots.real))
    # the companion's root refined on M, C, K (its own error, eps ||M^-1 K|| / |y^T x|, is
    # larger than the mode's bound)
    growth = refine_eigenvalue(M, C, K, roots[i], vectors[:n, i]).real
    assert growth == pytest.approx(12.5, abs=0.05)
    modes = compute_modes(model, None, 6, method=method)
    unstable = [m for m in modes if not m.stable]
    assert [m.label for m in unstable] == ["A"]
    assert abs(unstable[0].growth_rate_1_s - growth) <= unstable[0].growth_rate_tolerance_1_s
    assert unstable[0].damping_ratio == pytest.approx(-1.0, abs=1e-12)  # a real root
    assert unstable[0].growth_rate_tolerance_1_s < 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_small_negative_damping_is_flagged(method: EigenMethod) -> None:
    """80 DOF, frequencies 10, 20, ... rad/s; mode 3 with damping -2e-3 (growth 1e-3 1/s),
    modes 1 and 2 coupled gyroscopically (1 N s/m), rotated to full matrices."""
    n, sigma = 80, 1e-3
    omega = 10.0 * np.arange(1, n + 1)
    masses = np.random.default_rng(1).uniform(0.5, 2.0, n)
    C = np.zeros((n, n))
    C[2, 2] = -2.0 * sigma * masses[2]
    C[0, 1], C[1, 0] = 1.0, -1.0
    M, C, K = _rotated(np.diag(masses), C, np.diag(masses * omega**2))
    modes = modes_of(M, C, K, _toy_dofs(n), 0.0, 5, method=method)
    assert [m.stable for m in modes] == [True, True, False, True, True]
    # exact: lambda = sigma +- i sqrt(30^2 - sigma^2), |lambda| = 30 rad/s; each within the bound
    assert abs(modes[2].growth_rate_1_s - sigma) <= modes[2].growth_rate_tolerance_1_s
    assert abs(2.0 * math.pi * modes[2].frequency_hz - 30.0) <= modes[2].growth_rate_tolerance_1_s
    assert all(m.growth_rate_tolerance_1_s < 1e-6 for m in modes)


@pytest.mark.parametrize("rpm", [0.0, 300.0])
@pytest.mark.parametrize("method", METHODS)
def test_small_negative_damping_on_the_blade_is_flagged(method: EigenMethod, rpm: float) -> None:
    """At rest 1F is real and decoupled: it alone grows, at sigma (1e-6; measured 8e-9). At
    300 rpm its real shape misses a small in-plane part, so the perturbation also reaches 1T:
    by 2.0e-8 1/s, a real growth (the dense reference has it) that the Krylov path resolves
    (tolerance 1.9e-8) and QZ does not (8.7e-8); nothing else grows faster than 1e-6 1/s."""
    sigma = 1e-3
    model = load_preset("uniform-blade").with_rotor_speed(rpm * RPM)
    system = BladeSystem(model)
    _, M, C, K = linearized_about_equilibrium(system)
    omega = model.rotor.rotor_speed_rad_s
    reference = modes_of(M, C, K, system.dofs, omega, 10, method=method)
    flap = next(m for m in reference if m.label == "1F")
    phi = flap.shape / math.sqrt(flap.shape @ M @ flap.shape)
    Mphi = M @ phi
    C_negative = C - 2.0 * sigma * np.outer(Mphi, Mphi)
    modes = modes_of(M, C_negative, K, system.dofs, omega, 10, method=method)
    assert [m.label for m in modes] == [m.label for m in reference]
    for mode, before in zip(modes, reference, strict=True):
        assert mode.frequency_hz == pytest.approx(before.frequency_hz, rel=1e-8)
        if mode.label == "1F":
            assert not mode.stable
            # at 300 rpm to first order in the in-plane part of 1F its real shape leaves out
            assert mode.growth_rate_1_s == pytest.approx(sigma, rel=1e-6 if rpm == 0 else 1e-4)
            assert mode.growth_rate_tolerance_1_s < 1e-3 * sigma
        elif rpm == 0.0:
            assert mode.stable
        else:
            assert mode.growth_rate_1_s < 1e-6


@pytest.mark.parametrize("method", METHODS)
def test_undamped_divergence_reports_the_growing_root(method: EigenMethod) -> None:
    n, a = 80, 3.0
    stiffness = (10.0 * np.arange(1, n + 1)) ** 2
    stiffness[1] = -(a**2)  # roots +-a of about equal size: one mode, the growing one
    M, C, K = _rotated(np.eye(n), np.zeros((n, n)), np.diag(stiffness))
    modes = modes_of(M, C, K, _toy_dofs(n), 0.0, 4, method=method)
    assert abs(modes[0].growth_rate_1_s - a) <= modes[0].growth_rate_tolerance_1_s
    assert modes[0].damping_ratio == pytest.approx(-1.0, abs=1e-12)
    assert not modes[0].stable
    assert all(m.stable for m in modes[1:])


# --------------------------------------------------------------------------- robustness
def test_repeated_eigenvalues_are_all_found() -> None:
    """Pairs of equal frequencies: a single Krylov vector sees one copy of each in exact
    arithmetic; the rounding errors bring in the other (or the closed space falls back to
    QZ). Toy pairs 10, 10, 20, 20, ... rad/s, and the uniform blade with the lag section
    made equal to the flap one, at rest."""
    n = 90
    omega = np.repeat(10.0 * np.arange(1, n // 2 + 1), 2)
    M, C, K = _rotated(np.eye(n), np.zeros((n, n)), np.diag(omega**2))
    modes = modes_of(M, C, K, _toy_dofs(n), 0.0, 8)
    for mode, exact in zip(modes, omega[:8], strict=True):
        assert abs(2.0 * math.pi * mode.frequency_hz - exact) <= mode.growth_rate_tolerance_1_s
    base = load_preset("uniform-blade")
    seg = dataclasses.replace(
        base.segments[0],
        ei_lag_nm2=base.segments[0].ei_flap_nm2,
        i_lag_kg_m=base.segments[0].i_flap_kg_m,
    )
    round_blade = base.with_changes(segments=(seg,))
    for damped in (True, False):
        krylov = compute_modes(round_blade, 0.0, 10, include_damping=damped)
        dense = compute_modes(round_blade, 0.0, 10, include_damping=damped, method="dense")
        # equal |lambda|: which of a damped and an undamped twin comes first is arbitrary
        pairs_k = sorted((round(m.frequency_hz, 6), m.damping_ratio) for m in krylov)
        pairs_d = sorted((round(m.frequency_hz, 6), m.damping_ratio) for m in dense)
        for (fa, za), (fb, zb) in zip(pairs_k, pairs_d, strict=True):
            assert fa == fb and za == pytest.approx(zb, abs=1e-9)


def test_free_hinges_at_rest_use_the_dense_path_and_are_stable() -> None:
    """A singular K (rigid-body flap and lag at 0 rpm) cannot be inverted: the dense path
    answers, and its zero roots are within their tolerance (not UNSTABLE)."""
    base = load_preset("uniform-blade")
    seg = dataclasses.replace(base.segments[0], x_end_m=5.7)
    hinged = base.with_changes(
        segments=(seg,),
        hinges=Hinges(d_of_m=0.3, flap=Hinge(mode="free"), lag=Hinge(mode="free")),
    )
    krylov = compute_modes(hinged, 0.0, 6)
    dense = compute_modes(hinged, 0.0, 6, method="dense")
    assert [m.frequency_hz for m in krylov] == [m.frequency_hz for m in dense]
    assert sum(m.frequency_hz < 1e-6 for m in krylov) >= 2
    assert all(m.stable for m in krylov)


def test_arnoldi_grows_its_basis_until_enough_converge() -> None:
    """Started far too small (6 vectors), the basis grows until the 12 largest eigenvalues of a
    random nonsymmetric 60 x 60 matrix (spectrum spread over 0.01..1) have converged."""
    rng = np.random.default_rng(5)
    n = 60
    X = rng.standard_normal((n, n))
    A = X @ np.diag(np.geomspace(1.0, 0.01, n) * rng.choice([-1.0, 1.0], n)) @ np.linalg.inv(X)

    def apply(z: np.ndarray, out: np.ndarray) -> None:
        out[:] = A @ z

    found = _arnoldi(apply, n, lambda theta: theta.size >= 12, 6)
    assert found is not None
    theta, Y, complete = found
    assert not complete and theta.size >= 12
    exact = np.linalg.eigvals(A)
    exact = exact[np.argsort(-np.abs(exact))]
    assert np.allclose(theta[:12], exact[:12], rtol=1e-10)
    assert np.allclose(A @ Y[:, :12], Y[:, :12] * theta[:12], atol=1e-10)


def test_include_damping_false_is_the_undamped_model() -> None:
    model = load_preset("stiff-inplane-1rev-absorber")
    hinged = model.with_changes(
        hinges=dataclasses.replace(
            model.hinges, lag=Hinge(mode="sprung", stiffness_nm_rad=1e5, damping_nms_rad=50.0)
        )
    )
    bare = undamped(hinged)
    assert bare.damping.ratio == 0.0 and bare.damping.modes == hinged.damping.modes
    assert bare.absorber is not None and hinged.absorber is not None
    assert bare.absorber.damping_ratio == 0.0
    assert bare.absorber.natural_frequency_hz == hinged.absorber.natural_frequency_hz
    assert bare.hinges.lag == Hinge(mode="sprung", stiffness_nm_rad=1e5, damping_nms_rad=0.0)
    a = compute_modes(hinged, None, 8, include_damping=False)
    b = compute_modes(bare, None, 8)
    assert [(m.label, m.frequency_hz, m.damping_ratio) for m in a] == [
        (m.label, m.frequency_hz, m.damping_ratio) for m in b
    ]
    assert all(m.damping_ratio == 0.0 for m in a)


@pytest.mark.parametrize("module", ["solver.system", "solver.damping"])
def test_no_import_cycle_with_modes(module: str) -> None:
    code = f"import sys, {module}; assert 'solver.modes' not in sys.modules, sorted(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)
