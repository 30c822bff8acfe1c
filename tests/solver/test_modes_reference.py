"""The fast eigensolver of `solver.modes` against a slow dense reference, on every preset.

Reference: `tests.reference.dense_modes`: QZ on the whole 2n x 2n pencil, each eigenpair then
refined by Newton's method with long-double residuals (independent of the code under test; the
matrices are those of ``BladeSystem(model)`` linearized about the equilibrium, the former path
with the structural damping inside the system).

Cases: every preset at 0 rpm and at its own rotor speed, the uniform blade also at 300 and
436 rpm, and the call of ``benchmarks/bench_modes.py`` (stiff-inplane-baseline, 20 elements,
31.4159 rad/s); the ten lowest modes, damped (the CLI path) and undamped.

Tolerances (the brief's): frequencies 1e-9 relative, damping ratios 1e-9 absolute, for the
default shift-invert Arnoldi (measured: <= 5e-12 and <= 4e-14). The former dense QZ path
(``method="dense"``) is itself less accurate than that: QZ on the unscaled pencil (K ~ 1e10
N/m next to M ~ 1 kg) is off by up to 1.5e-8 in frequency and 7e-9 in damping ratio here
(measured against the same reference), so comparing the two paths with each other at 1e-9
would test QZ's round-off; each is compared with the reference instead, the dense one at 3e-8.
Both must also keep their growth rates within their own ``growth_rate_tolerance_1_s`` of the
reference's (the tolerance is a bound on the error of Re(lambda)), and agree on the labels.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from solver.modes import Mode, compute_modes, linearized_about_equilibrium, undamped
from solver.params import BladeModel, available_presets, load_preset
from solver.system import BladeSystem
from tests.reference.dense_modes import lowest_eigenvalues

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


def _compare(modes: list[Mode], reference: np.ndarray, freq_tol: float, zeta_tol: float) -> None:
    assert len(modes) == N_MODES
    for mode, lam in zip(modes, reference, strict=True):
        frequency = abs(lam) / (2.0 * math.pi)
        zeta = -lam.real / abs(lam)
        assert abs(mode.frequency_hz / frequency - 1.0) <= freq_tol, (mode.label, mode, lam)
        assert abs(mode.damping_ratio - zeta) <= zeta_tol, (mode.label, mode.damping_ratio, zeta)
        # the tolerance bounds the error of the growth rate
        assert abs(mode.growth_rate_1_s - lam.real) <= mode.growth_rate_tolerance_1_s, (
            mode.label,
            mode.growth_rate_1_s,
            lam.real,
            mode.growth_rate_tolerance_1_s,
        )


@pytest.mark.parametrize("damped", [True, False])
@pytest.mark.parametrize(("name", "omega", "elements"), CASES)
def test_krylov_modes_match_the_dense_reference(
    name: str, omega: float | None, elements: int | None, damped: bool
) -> None:
    modes = compute_modes(_model(name, omega, elements), None, N_MODES, include_damping=damped)
    _compare(modes, _reference(name, omega, elements, damped), 1e-9, 1e-9)


@pytest.mark.parametrize(("name", "omega", "elements"), CASES)
def test_dense_path_matches_the_reference_and_the_labels(
    name: str, omega: float | None, elements: int | None
) -> None:
    model = _model(name, omega, elements)
    dense = compute_modes(model, None, N_MODES, method="dense")
    _compare(dense, _reference(name, omega, elements, True), 3e-8, 3e-8)
    krylov = compute_modes(model, None, N_MODES)
    assert [m.label for m in krylov] == [m.label for m in dense]
    for a, b in zip(krylov, dense, strict=True):
        for group, fraction in a.energy_fractions.items():
            assert fraction == pytest.approx(b.energy_fractions[group], abs=1e-6)
        # unit largest entry: a sign apart when two entries tie (e.g. +-0.7071 in 3T)
        assert min(np.max(np.abs(a.shape - b.shape)), np.max(np.abs(a.shape + b.shape))) < 1e-6
        assert a.stable and b.stable
