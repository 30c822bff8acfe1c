"""The chordwise absorber in rotation: centrifugal softening, divergence, bench stability.

Reference (closed form): a chordwise mass ``m_a`` on a rigid blade, on the pitch axis at
radius ``x_a``, zero pitch, moving along the rotating y axis. Its position is ``(x_a, y, 0)``
and the centrifugal acceleration ``Omega^2 (x_a, y, 0)`` has the component ``Omega^2 y``
along its guide, so ``m_a y'' + (k_a - m_a Omega^2) y = 0``: the rotating frequency is
``sqrt(f_a0^2 - f_Omega^2)`` (``f_Omega = Omega / 2 pi``), and below ``f_a0 = f_Omega`` the
absorber diverges with the real root ``2 pi sqrt(f_Omega^2 - f_a0^2)`` (1/s). The FE blade is
made 1e4 times stiffer than Table 1 (and EA 1e10 N) so that its own motion, coupled through
the absorber's inertia and Coriolis forces, shifts the root by less than 1e-3 (the
tolerance; the residual flexibility is ``(f / f_1L)^2 ~ 1e-4``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from solver.bench import BENCH_ABSORBER_HZ, BENCH_RPM, bench_absorber_frequency_hz, bench_model
from solver.modes import linearized_matrices, static_equilibrium
from solver.params import Absorber, BladeModel, Rotor, StructuralDamping, load_preset
from solver.system import BladeSystem

pytestmark = pytest.mark.numerics  # eigen solves: again under forced kernels (make test-portable)

RPM = 300.0
F_OMEGA = RPM / 60.0  # Hz


def _rigid_blade_with_absorber(f_a0_hz: float) -> BladeModel:
    base = load_preset("uniform-blade")
    seg = base.segments[0]
    stiff = dataclasses.replace(
        seg,
        ea_n=1e10,
        ei_flap_nm2=seg.ei_flap_nm2 * 1e4,
        ei_lag_nm2=seg.ei_lag_nm2 * 1e4,
        gj_nm2=seg.gj_nm2 * 1e4,
    )
    return base.with_changes(
        segments=(stiff,),
        damping=StructuralDamping(),
        absorber=Absorber(
            mass_kg=6.0, natural_frequency_hz=f_a0_hz, damping_ratio=0.0, station_m=base.length_m
        ),
        rotor=Rotor(
            radius_m=base.rotor.radius_m,
            rotor_speed_rad_s=RPM * 2.0 * math.pi / 60.0,
            n_blades=base.rotor.n_blades,
            chord_m=base.rotor.chord_m,
        ),
    )


def _eigenvalues(model: BladeModel) -> np.ndarray:
    """Roots (1/s) of the first-order form of the linearization about the equilibrium."""
    system = BladeSystem(model)
    M, C, K = linearized_matrices(system, static_equilibrium(system))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return np.linalg.eigvals(A)


def test_absorber_rotating_frequency_is_centrifugally_softened() -> None:
    f_a0 = 7.0  # Hz
    lam = _eigenvalues(_rigid_blade_with_absorber(f_a0))
    expected = 2.0 * math.pi * math.sqrt(f_a0**2 - F_OMEGA**2)  # rad/s
    nearest = lam[np.argmin(np.abs(np.abs(lam.imag) - expected))]
    assert abs(nearest.real) < 1e-6 * expected  # undamped
    assert abs(abs(nearest.imag) - expected) < 1e-3 * expected


def test_absorber_softer_than_the_rotor_speed_diverges() -> None:
    f_a0 = 3.0  # Hz, below f_Omega = 5 Hz
    lam = _eigenvalues(_rigid_blade_with_absorber(f_a0))
    expected = 2.0 * math.pi * math.sqrt(F_OMEGA**2 - f_a0**2)  # 1/s
    growth = lam[np.argmax(lam.real)]
    assert abs(growth.imag) < 1e-6 * expected  # a real root: static divergence
    assert abs(growth.real - expected) < 1e-3 * expected


def test_bench_absorber_keeps_its_tuning_in_rotation() -> None:
    assert bench_absorber_frequency_hz(0.0) == BENCH_ABSORBER_HZ
    f_a0 = bench_absorber_frequency_hz(BENCH_RPM)
    assert f_a0 == pytest.approx(math.sqrt(2.0) * BENCH_RPM / 60.0, rel=1e-12)  # Table 4 1/rev
    assert math.sqrt(f_a0**2 - (BENCH_RPM / 60.0) ** 2) == pytest.approx(BENCH_ABSORBER_HZ)


@pytest.mark.parametrize("rpm", [0.0, BENCH_RPM])
def test_bench_models_are_linearly_stable(rpm: float) -> None:
    """The bench cases must not diverge: no root with a positive real part (round-off 1e-9)."""
    lam = _eigenvalues(bench_model(rpm))
    assert np.max(lam.real) <= 1e-9 * np.max(np.abs(lam))
