"""Verification of solver.harmonics on synthetic signals with known content.

References: the signals are built from chosen amplitudes and phases in the documented convention
x(psi) = a0 + sum a_n cos(n psi + phase_n); discrete orthogonality of the sampled harmonics below
Nyquist makes recovery exact up to round-off (tolerance 1e-12 of the largest amplitude). The
steady-state bounds are derived in ``test_detector_fires_only_after_transient_decays``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.harmonics import SteadyStateDetector, harmonic_content, steady_state_reached


def synth(psi, a0, amps, phases):
    x = np.full_like(psi, a0)
    for n, (a, p) in enumerate(zip(amps, phases, strict=True), start=1):
        x += a * np.cos(n * psi + p)
    return x


@pytest.mark.parametrize("N,P,psi0", [(64, 1, 0.0), (64, 3, 0.7), (37, 2, -2.0), (360, 1, 1e3)])
def test_recovers_amplitudes_and_phases(N, P, psi0):
    """Random a_n, phase_n for n = 1..10, plus a 14/rev component that must not leak into
    0..10: amplitudes to 1e-12 absolute (max amplitude ~ 1), phases to 1e-11 rad (a_n >= 0.2;
    psi0 = 1e3 rad costs ~1e-13 rad of argument round-off)."""
    rng = np.random.default_rng(N + P)
    H = 10
    amps = rng.uniform(0.2, 1.0, H)
    phases = rng.uniform(-math.pi, math.pi, H)
    a0 = -0.37
    psi = psi0 + 2.0 * math.pi * np.arange(N * P) / N
    x = synth(psi, a0, amps, phases) + 0.3 * np.cos(14 * psi + 0.1)
    hc = harmonic_content(x, N, H, psi0=psi0)
    assert hc.mean == pytest.approx(a0, abs=1e-12)
    assert hc.amplitude[0] == pytest.approx(a0, abs=1e-12)
    assert np.max(np.abs(hc.amplitude[1:] - amps)) <= 1e-12
    dphi = np.angle(np.exp(1j * (hc.phase[1:] - phases)))
    assert np.max(np.abs(dphi)) <= 1e-11
    assert np.allclose(hc.evaluate(psi), x - 0.3 * np.cos(14 * psi + 0.1), atol=1e-12)
    assert hc.peak_to_peak == pytest.approx(x.max() - x.min(), abs=0)


def test_sine_convention_and_extrema():
    """sin(psi) = cos(psi - pi/2): a_1 = 1, phase_1 = -pi/2 (1e-14). 2 cos(3 psi) with N = 60
    (a multiple of 6, so psi = 0 and pi/3 are sampled): max 2, min -2, peak-to-peak 4 (1e-14)."""
    N = 60
    psi = 2 * math.pi * np.arange(N) / N
    hc = harmonic_content(np.sin(psi), N, 3)
    assert hc.amplitude[1] == pytest.approx(1.0, abs=1e-14)
    assert hc.phase[1] == pytest.approx(-0.5 * math.pi, abs=1e-14)
    assert np.max(np.abs(hc.amplitude[2:])) <= 1e-14
    hc = harmonic_content(2 * np.cos(3 * psi), N, 4)
    assert hc.maximum == pytest.approx(2.0, abs=1e-14)
    assert hc.minimum == pytest.approx(-2.0, abs=1e-14)
    assert hc.peak_to_peak == pytest.approx(4.0, abs=1e-14)


def test_multichannel():
    """Two channels along axis 1 give the same result as each channel alone (exactly equal up
    to 1e-15: same FFT per column)."""
    N = 48
    psi = 2 * math.pi * np.arange(2 * N) / N
    x = np.stack([synth(psi, 1.0, [0.5, 0.2], [0.1, 0.2]), np.cos(2 * psi - 1.0)], axis=1)
    hc = harmonic_content(x, N, 3)
    assert hc.amplitude.shape == (4, 2)
    for j in range(2):
        hj = harmonic_content(x[:, j], N, 3)
        assert np.allclose(hc.coefficients[:, j], hj.coefficients, atol=1e-15)
    assert hc.amplitude[2, 1] == pytest.approx(1.0, abs=1e-14)
    assert hc.phase[2, 1] == pytest.approx(-1.0, abs=1e-14)


def test_validation():
    with pytest.raises(ValueError, match="multiple"):
        harmonic_content(np.zeros(65), 64, 3)
    with pytest.raises(ValueError, match="H < N / 2"):
        harmonic_content(np.zeros(64), 64, 32)
    with pytest.raises(ValueError, match="non-finite"):
        harmonic_content(np.full(64, np.nan), 64, 3)
    assert steady_state_reached(np.zeros(63), 32, 3) is False


def test_detector_fires_only_after_transient_decays():
    """x = steady + E0 exp(-t / tau) cos(3 psi), psi = 2 pi t / T, T = 1 s, tau = 2 s, with
    steady = 1 + 2 cos(psi + 0.3) + 0.5 cos(2 psi - 1); H = 4, rtol = 1e-4, checked after every
    whole period k (windows: periods k - 2 and k - 1).

    Closed form of the transient's 3/rev coefficient over a period starting at t_s (samples
    t_s + j / N): c_3 = E(t_s) (g + h), g = (1 / N) sum rho^j,
    h = (1 / N) sum (rho e^{-12 pi i / N})^j, rho = exp(-1 / (N tau)) (geometric series);
    consecutive periods differ by
    D_k = E(t_p) (1 - e^{-T / tau}) |g + h| with t_p the start of the older one.
    - Must NOT fire while D_k > rtol (2 + 2 E(t_l)): the largest coefficient of the last period is
      at most 2 (steady 1/rev) + 2 E(t_l) (any coefficient is <= 2 max|x|).
    - MUST fire once 2 E(t_p) (1 - e^{-T / tau}) <= rtol (2 - 2 E(t_l)): every coefficient
      difference is <= 2 max_j |x(t_j) - x(t_j + T)| <= 2 E(t_p) (1 - e^{-T/tau}) and the largest
      coefficient is >= 2 - 2 E(t_l).
    At firing the transient envelope is thus below ~3 rtol of the steady amplitude: it has died
    out to the level rtol asks for. The streaming detector agrees with the function everywhere.
    """
    N, T, tau, E0, rtol = 64, 1.0, 2.0, 5.0, 1e-4
    n_periods = 40
    t = T * np.arange(n_periods * N) / N
    psi = 2 * math.pi * t / T
    steady = synth(psi, 1.0, [2.0, 0.5], [0.3, -1.0])
    x = steady + E0 * np.exp(-t / tau) * np.cos(3 * psi)

    def env(ts):
        return E0 * math.exp(-ts / tau)

    rho = math.exp(-T / (N * tau))
    g = (1 - rho**N) / (1 - rho) / N
    h = (1 - rho**N) / (1 - rho * np.exp(-12j * math.pi / N)) / N
    decay = 1 - math.exp(-T / tau)

    det = SteadyStateDetector(N, 4, n_channels=1, rtol=rtol)
    fired = None
    for k in range(2, n_periods + 1):
        tp, tl = (k - 2) * T, (k - 1) * T
        res = steady_state_reached(x[: k * N], N, 4, rtol=rtol)
        must_not = env(tp) * decay * abs(g + h) > rtol * (2 + 2 * env(tl))
        must = 2 * env(tp) * decay <= rtol * (2 - 2 * env(tl))
        if must_not:
            assert not res, k
        if must:
            assert res, k
        if res and fired is None:
            fired = k
    assert fired is not None
    assert env((fired - 1) * T) <= 3 * rtol * 2.0
    # Streaming detector: same decision at every sample count (also mid-period).
    for j in range(n_periods * N):
        det.push([x[j]])
        if j % 17 == 0 or (j + 1) % N == 0:
            assert det.is_steady() == steady_state_reached(x[: j + 1], N, 4, rtol=rtol)
    assert det.n_pushed == n_periods * N


def test_detector_periodic_signal_immediately_steady_and_atol():
    """A purely periodic signal is steady as soon as two periods are in; a signal decaying to
    zero is steady only through atol."""
    N = 32
    psi = 2 * math.pi * np.arange(2 * N) / N
    assert steady_state_reached(np.cos(psi) + 0.1, N, 3, rtol=1e-12)
    t = np.arange(4 * N) / N
    x = np.exp(-t)  # never periodic relative to itself
    assert not steady_state_reached(x, N, 3, rtol=1e-3)
    assert steady_state_reached(1e-9 * x, N, 3, rtol=1e-3, atol=1e-8)
