"""Steady-state harmonic content of periodic responses (paper Sec. II-G, Figs. 8-34).

Convention
----------
A signal sampled uniformly over ``P`` whole periods ``T`` (one rotor revolution for the rotating
blade, ``psi = Omega t``; the forcing period for the nonrotating shake), ``N`` samples per period,
``x_j = x(psi_0 + 2 pi j / N)``, ``j = 0 .. N P - 1`` (the end point of the last period is NOT
included), is written

    x(psi) = a_0 + sum_{n=1}^{H} a_n cos(n psi + phase_n),      a_n >= 0,  phase_n in (-pi, pi]

so ``n`` is the harmonic number "n/rev" and ``phase_n`` is referred to ``psi = 0`` (not to the
first sample) given the azimuth ``psi_0`` (rad) of the first sample. The complex coefficient is
``c_n = a_n exp(i phase_n)`` (``c_0 = a_0`` real, signed). With the discrete Fourier transform
``X_k = sum_j x_j exp(-2 pi i j k / (N P))``:

    c_0 = X_0 / (N P),     c_n = 2 X_{nP} exp(-i n psi_0) / (N P)   (1 <= n < N / 2)

which is exact (to round-off) for any signal made of harmonics below the Nyquist limit ``N / 2``
(harmonics above alias). The mean is ``a_0``; extrema and peak-to-peak are taken over the samples.

Steady state
------------
:func:`steady_state_reached` compares the complex coefficients (amplitude and phase) of the last
two periods, ``max_n |c_n^(last) - c_n^(previous)| <= rtol * max_n |c_n^(last)| + atol``, n = 0..H.
A transient ``E exp(-t / tau)`` of period-average envelope E changes a coefficient by about
``E (1 - exp(-T / tau))`` between periods, so it is declared gone once that falls below
``rtol * max |c|``: for slowly decaying transients (tau >> T) use a smaller rtol.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = ["HarmonicContent", "SteadyStateDetector", "harmonic_content", "steady_state_reached"]


@dataclass(frozen=True)
class HarmonicContent:
    """Harmonics 0..H of a periodic signal (channel shape ``s``, () for a scalar signal).

    Attributes
    ----------
    coefficients : ndarray complex, shape (H + 1, *s)
        ``c_n = a_n exp(i phase_n)``; ``c_0`` real (the mean). Units of the signal.
    amplitude : ndarray, shape (H + 1, *s)
        ``a_n = |c_n|`` for n >= 1; ``amplitude[0]`` is the signed mean ``a_0``.
    phase : ndarray, shape (H + 1, *s)
        ``phase_n`` in rad, cosine convention, referred to psi = 0; ``phase[0] = 0``.
    mean, minimum, maximum, peak_to_peak : ndarray, shape s
        Mean ``a_0``; sample extrema and their difference. Units of the signal.
    """

    coefficients: NDArray[np.complex128]
    amplitude: FloatArray
    phase: FloatArray
    mean: FloatArray
    minimum: FloatArray
    maximum: FloatArray
    peak_to_peak: FloatArray

    def evaluate(self, psi) -> FloatArray:
        """Fourier series at azimuths ``psi`` (rad, shape (m,)); returns shape (m, *s)."""
        psi = np.asarray(psi, dtype=np.float64).reshape(-1)
        n = np.arange(self.coefficients.shape[0])
        basis = np.exp(1j * np.outer(psi, n))  # (m, H + 1)
        c = self.coefficients.reshape(self.coefficients.shape[0], -1)
        out = (basis @ c).real
        return out.reshape((psi.size, *self.coefficients.shape[1:]))


def harmonic_content(
    x, samples_per_period: int, n_harmonics: int, psi0: float = 0.0
) -> HarmonicContent:
    """Amplitude and phase of harmonics 0..H of ``x`` (see module docstring).

    Parameters
    ----------
    x : array_like, shape (N P, *s)
        Samples along axis 0 over ``P >= 1`` whole periods (end point excluded).
    samples_per_period : int
        ``N``; harmonics must satisfy ``n_harmonics < N / 2``.
    n_harmonics : int
        Highest harmonic ``H`` returned (n/rev).
    psi0 : float
        Azimuth (rad) of the first sample (``Omega t_0`` for a rotor), for the phase reference.

    Returns
    -------
    HarmonicContent
    """
    x = np.asarray(x, dtype=np.float64)
    N = int(samples_per_period)
    H = int(n_harmonics)
    if N < 1 or x.ndim < 1 or x.shape[0] < N or x.shape[0] % N != 0:
        raise ValueError(
            f"signal length {x.shape[0] if x.ndim else 0} is not a positive multiple of "
            f"samples_per_period = {N}"
        )
    if H < 0 or 2 * H >= N:
        raise ValueError(f"n_harmonics must satisfy 0 <= H < N / 2 = {N / 2}, got {H}")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal contains non-finite values")
    P = x.shape[0] // N
    X = np.fft.rfft(x, axis=0)[: H * P + 1 : P]  # bins 0, P, 2P, ..., HP
    n = np.arange(H + 1).reshape((H + 1,) + (1,) * (x.ndim - 1))
    c = X * (2.0 / (N * P)) * np.exp(-1j * n * psi0)
    c[0] = X[0].real / (N * P)
    amp = np.abs(c)
    amp[0] = c[0].real
    phase = np.angle(c)
    phase[0] = 0.0
    xmin, xmax = x.min(axis=0), x.max(axis=0)
    return HarmonicContent(c, amp, phase, c[0].real.copy(), xmin, xmax, xmax - xmin)


def steady_state_reached(
    x, samples_per_period: int, n_harmonics: int, rtol: float = 1e-3, atol: float = 0.0
) -> bool:
    """True if the last two periods of ``x`` have the same harmonics 0..H within tolerance.

    Parameters
    ----------
    x : array_like, shape (m, *s)
        Samples along axis 0, ``m >= 2 N``; only the last ``2 N`` are used.
    samples_per_period : int
        ``N``.
    n_harmonics : int
        ``H < N / 2``.
    rtol : float
        Relative tolerance (-) on ``max_n |c_n^(last) - c_n^(prev)|`` against
        ``max_n |c_n^(last)|`` (per channel).
    atol : float
        Absolute tolerance, units of x (for signals that settle to zero).
    """
    x = np.asarray(x, dtype=np.float64)
    N = int(samples_per_period)
    if x.shape[0] < 2 * N:
        return False
    prev = harmonic_content(x[x.shape[0] - 2 * N : x.shape[0] - N], N, n_harmonics)
    last = harmonic_content(x[x.shape[0] - N :], N, n_harmonics)
    diff = np.max(np.abs(last.coefficients - prev.coefficients), axis=0)
    scale = np.max(np.abs(last.coefficients), axis=0)
    return bool(np.all(diff <= rtol * scale + atol))


class SteadyStateDetector:
    """Streaming "run until periodic" check over a ring buffer of two periods.

    Parameters
    ----------
    samples_per_period : int
        ``N`` samples per period (time steps per revolution).
    n_harmonics : int
        ``H < N / 2``.
    n_channels : int
        Number of monitored signals (e.g. root lag moment, absorber stroke).
    rtol, atol : float
        As in :func:`steady_state_reached` (atol in the units of each channel).

    Examples
    --------
    >>> det = SteadyStateDetector(64, 4, n_channels=1, rtol=1e-4)
    >>> # after each step: det.push([root_moment]); if det.is_steady(): break
    """

    def __init__(
        self,
        samples_per_period: int,
        n_harmonics: int,
        n_channels: int = 1,
        rtol: float = 1e-3,
        atol: float = 0.0,
    ):
        self.N = int(samples_per_period)
        self.H = int(n_harmonics)
        if self.N < 1 or 2 * self.H >= self.N:
            raise ValueError("need samples_per_period >= 1 and n_harmonics < N / 2")
        self.rtol, self.atol = float(rtol), float(atol)
        self._buf = np.zeros((2 * self.N, int(n_channels)))
        self._count = 0

    @property
    def n_pushed(self) -> int:
        """Samples received so far."""
        return self._count

    def push(self, sample) -> None:
        """Append one sample, shape (n_channels,) (units of each channel)."""
        self._buf[self._count % (2 * self.N)] = sample
        self._count += 1

    def is_steady(self) -> bool:
        """Steady-state test on the last ``2 N`` samples (False before two periods are in).

        Valid at any time, not only at period boundaries: two consecutive windows of one period
        each start at the same phase.
        """
        if self._count < 2 * self.N:
            return False
        start = self._count % (2 * self.N)
        ordered = np.roll(self._buf, -start, axis=0)
        return steady_state_reached(ordered, self.N, self.H, self.rtol, self.atol)
