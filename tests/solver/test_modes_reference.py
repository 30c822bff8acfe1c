"""The fast eigensolver of `solver.modes` against a slow dense reference, on every preset.

Reference: `tests.reference.dense_modes`: QZ on the whole 2n x 2n pencil, each eigenpair then
refined by Newton's method with long-double residuals (independent of the code under test; the
matrices are those of ``BladeSystem(model)`` linearized about the equilibrium, the former path
with the structural damping inside the system).

Cases: every preset at 0 rpm and at its own rotor speed, the uniform blade also at 300 and
436 rpm, and the call of ``benchmarks/bench_modes.py`` (stiff-inplane-baseline, 20 elements,
31.4159 rad/s); the ten lowest modes, damped (the CLI path) and undamped.

Tolerances. Every computed mode must lie within its own error bound of the reference: the
mode's ``growth_rate_tolerance_1_s`` (ten times the first-order bound on |lambda - lambda_exact|,
backward error times condition number, `solver.modes`) bounds the error of 2 pi f and of
Re(lambda); the damping ratio -Re(lambda)/|lambda| is then within 2 tol / |lambda| (the
error of Re over |lambda| plus |Re| times the relative error of |lambda|, and where a
round-off growth rate is reported as 0 the reference's |Re| <= 1.1 tol). The bound follows
the actual errors (measured 0.01-0.1 of it, with the machine's own and with the forced
Haswell, Sandybridge and Prescott OpenBLAS kernels) and moves with them: a kernel that sums in
another order changes the digits and the bound alike, never the verdict. The default
shift-invert Arnoldi must in addition meet the brief's 1e-9 (relative frequency, absolute
damping ratio; measured <= 5e-12 and <= 4e-14). The former dense QZ path (``method="dense"``)
works on the unscaled pencil (K ~ 1e10 N/m next to M ~ 1 kg) and is off by up to 2e-7 in
frequency on some kernels (5F at 20 elements, 3F at 436 rpm), always within its bound; the
two paths are compared with the reference, not with each other, and must agree on the labels.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from solver.modes import (
    EigenMethod,
    Mode,
    compute_modes,
    eigenpairs,
    linearized_about_equilibrium,
    modes_of,
    undamped,
)
from solver.params import BladeModel, available_presets, load_preset
from solver.system import BladeSystem
from tests.reference.dense_modes import eigenvector_error, lowest_eigenvalues

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

RPM = 2.0 * math.pi / 60.0
N_MODES = 10

CASES: list[tuple[str, float | None, int | None]] = [
    (name, 0.0, None) for name in available_presets()
]
CASES += [
    (name, None, None)
    for name in available_presets()
    if load_preset(name).rotor.rotor_speed_rad_s > 0.0
]
CASES += [("uniform-blade", 300.0 * RPM, None), ("uniform-blade", 436.0 * RPM, None)]
CASES += [("stiff-inplane-baseline", 31.4159, 20)]  # the benchmark's call


def _model(name: str, omega: float | None, elements: int | None) -> BladeModel:
    model = load_preset(name)
    if elements is not None:
        model = model.with_changes(n_elements=elements)
    return model if omega is None else model.with_rotor_speed(omega)


@functools.lru_cache(maxsize=64)
def _reference(name: str, omega: float | None, elements: int | None, damped: bool) -> np.ndarray:
    model = _model(name, omega, elements)
    system = BladeSystem(model if damped else undamped(model))
    _, M, C, K = linearized_about_equilibrium(system)
    return lowest_eigenvalues(M, C, K, N_MODES)


def _compare(modes: list[Mode], reference: np.ndarray, brief_tol: float | None) -> None:
    """Each mode within its error bound of the reference (module docstring) and, when
    ``brief_tol`` is given, within that relative frequency and absolute damping ratio."""
    assert len(modes) == N_MODES
    for mode, lam in zip(modes, reference, strict=True):
        bound = mode.growth_rate_tolerance_1_s
        omega = abs(lam)
        zeta = -lam.real / omega
        assert abs(2.0 * math.pi * mode.frequency_hz - omega) <= bound, (mode.label, mode, lam)
        assert abs(mode.damping_ratio - zeta) <= 2.0 * bound / omega, (mode.label, mode, lam)
        assert abs(mode.growth_rate_1_s - lam.real) <= bound, (mode.label, mode, lam)
        if brief_tol is not None:
            assert abs(2.0 * math.pi * mode.frequency_hz / omega - 1.0) <= brief_tol, mode
            assert abs(mode.damping_ratio - zeta) <= brief_tol, (mode.label, mode, lam)


@pytest.mark.parametrize("damped", [True, False])
@pytest.mark.parametrize(("name", "omega", "elements"), CASES)
def test_krylov_modes_match_the_dense_reference(
    name: str, omega: float | None, elements: int | None, damped: bool
) -> None:
    modes = compute_modes(_model(name, omega, elements), None, N_MODES, include_damping=damped)
    _compare(modes, _reference(name, omega, elements, damped), 1e-9)


@pytest.mark.parametrize(("name", "omega", "elements"), CASES)
def test_dense_path_matches_the_reference_and_the_labels(
    name: str, omega: float | None, elements: int | None
) -> None:
    model = _model(name, omega, elements)
    dense = compute_modes(model, None, N_MODES, method="dense")
    _compare(dense, _reference(name, omega, elements, True), None)
    krylov = compute_modes(model, None, N_MODES)
    assert [m.label for m in krylov] == [m.label for m in dense]
    assert all(m.stable for m in krylov + dense)


@pytest.mark.parametrize(("name", "omega", "elements"), CASES)
def test_both_paths_give_the_same_shapes_within_their_bounds(
    name: str, omega: float | None, elements: int | None
) -> None:
    """On the same matrices, each path's shapes and energy fractions within ten times the sum of
    the two eigenvectors' first-order errors (`eigenvector_error`: the Newton correction with a
    long-double residual; the difference measured 0.003-0.1 of the tolerance, 1e-10 to 1e-5 on
    every kernel tried)."""
    system = BladeSystem(_model(name, omega, elements))
    _, M, C, K = linearized_about_equilibrium(system)
    speed = system.model.rotor.rotor_speed_rad_s
    methods: tuple[EigenMethod, EigenMethod] = ("krylov", "dense")
    modes = {m: modes_of(M, C, K, system.dofs, speed, N_MODES, method=m) for m in methods}
    pairs = {m: eigenpairs(M, C, K, N_MODES, method=m) for m in methods}
    assert [m.label for m in modes["krylov"]] == [m.label for m in modes["dense"]]
    norm_M = float(np.linalg.norm(M, 2))
    for i, (a, b) in enumerate(zip(modes["krylov"], modes["dense"], strict=True)):
        bounds = [10.0 * eigenvector_error(M, C, K, lam[i], X[:, i]) for lam, X in pairs.values()]
        shape_tol = sum(bounds)
        # unit largest entry: a sign apart when two entries tie (e.g. +-0.7071 in 3T)
        difference = min(np.max(np.abs(a.shape - b.shape)), np.max(np.abs(a.shape + b.shape)))
        assert difference <= shape_tol, (a.label, difference, shape_tol)
        # a fraction Re(x^H D_g M x) / Re(x^H M x) (D_g the group's 0/1 diagonal) moves by at
        # most 4 ||dx|| ||M|| ||x|| / Re(x^H M x)
        x = pairs["krylov"][1][:, i]
        x = x / x[np.argmax(np.abs(x))]
        energy = float(np.real(np.conj(x) @ M @ x))
        fraction_tol = 4.0 * shape_tol * norm_M * float(np.linalg.norm(x)) / energy
        for group, fraction in a.energy_fractions.items():
            assert abs(fraction - b.energy_fractions[group]) <= fraction_tol, (a.label, group)
