"""Checks of the Rayleigh-beam reference (`tests.reference.rayleigh_beam`) by other means."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from tests.reference.beam_closed_form import cantilever_beta_L, cantilever_mode_shape
from tests.reference.rayleigh_beam import (
    rayleigh_cantilever_frequencies,
    rayleigh_cantilever_mu,
    rayleigh_cantilever_mu_chebyshev,
)


def test_no_rotary_inertia_is_euler_bernoulli() -> None:
    """r^2 = 0: the roots are (beta_n L)^2 of 1 + cos cosh = 0 to 1e-13."""
    np.testing.assert_allclose(rayleigh_cantilever_mu(8, 0.0), cantilever_beta_L(8) ** 2, 1e-13)


@pytest.mark.parametrize("r2", [0.05 / 360.0, 0.2 / 360.0, 1e-2, 5e-2])
def test_frequency_equation_agrees_with_chebyshev(r2: float) -> None:
    """Exact frequency equation vs collocation of the first-order system, 6 modes, 1e-10."""
    np.testing.assert_allclose(
        rayleigh_cantilever_mu(6, r2), rayleigh_cantilever_mu_chebyshev(6, r2), rtol=1e-10
    )


@pytest.mark.parametrize("n", [1, 2, 3])
def test_small_rotary_inertia_first_order(n: int) -> None:
    """Rayleigh quotient to first order in r^2: mu^2 = mu_0^2 (1 - r^2 int Phi'^2 / int Phi^2)
    with the Euler-Bernoulli mode Phi (nondimensional, L = 1); slope checked to 1e-4."""
    L = 1.0

    def phi(x: float, d: int) -> float:
        return float(cantilever_mode_shape(n, np.array([x]), L, d)[0])

    ratio = (
        quad(lambda x: phi(x, 1) ** 2, 0, L, limit=200)[0]
        / quad(lambda x: phi(x, 0) ** 2, 0, L, limit=200)[0]
    )
    r2 = 1e-6
    mu0 = rayleigh_cantilever_mu(n, 0.0)[n - 1]
    mu = rayleigh_cantilever_mu(n, r2)[n - 1]
    slope = (mu**2 / mu0**2 - 1.0) / r2
    assert slope == pytest.approx(-ratio, rel=1e-4)


def test_dimensional_frequencies_and_monotone_in_inertia() -> None:
    """omega = mu sqrt(EI / (m L^4)); more rotary inertia, lower frequencies."""
    EI, m, L = 1.848e6, 10.0, 6.0
    w = rayleigh_cantilever_frequencies(EI, m, 0.2, L, 3)
    np.testing.assert_allclose(
        w, rayleigh_cantilever_mu(3, 0.2 / (m * L * L)) * math.sqrt(EI / (m * L**4)), 1e-14
    )
    w_more = rayleigh_cantilever_frequencies(EI, m, 0.4, L, 3)
    assert np.all(w_more < w)
    with pytest.raises(ValueError):
        rayleigh_cantilever_frequencies(EI, m, -1.0, L, 3)
