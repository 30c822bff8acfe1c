"""Closed-form natural frequencies and modes of uniform cantilevers (independent reference).

Pure numpy/scipy; nothing here imports the project's solver. Used by the verification ladder
to check the finite-element model of the paper ("Lagwise Loads Analysis of a Rotor Blade with
an Embedded Chordwise Absorber", Table 1 / Table 2) in its nonrotating, linear limit.

Bending (Euler-Bernoulli, clamped at x = 0, free at x = L)
---------------------------------------------------------
``EI w'''' + m w_tt = 0``, ``w(0) = w'(0) = 0``, ``w''(L) = w'''(L) = 0``. With
``w = W(x) e^{i omega t}`` and ``beta^4 = m omega^2 / EI`` the characteristic equation is

    1 + cos(beta L) cosh(beta L) = 0,

solved here as ``cos(z) + 1 / cosh(z) = 0`` (same roots, no overflow) with brentq on the
bracket ``((n - 1) pi, n pi)``, which holds exactly one root for every n >= 1. Then
``omega_n = (beta_n L)^2 sqrt(EI / (m L^4))``. Mode shape

    Phi_n(x) = cosh(bx) - cos(bx) - sigma_n (sinh(bx) - sin(bx)),
    sigma_n = (cosh bL + cos bL) / (sinh bL + sin bL),

with ``int_0^L Phi_n^2 dx = L`` and ``|Phi_n(L)| = 2``. The hyperbolic part
``cosh s - sigma sinh s = (A e^s + B e^-s) / 2`` with ``A = 1 - sigma``, ``B = 1 + sigma`` is
evaluated in the cancellation-free form
``A e^s = 2 e^(s - bL) (sin bL - cos bL - e^-bL) / (1 - e^(-2 bL) + 2 e^-bL sin bL)``, so
modes are accurate to machine precision for any n (hundreds of modes for modal sums).

Cantilever with a tip point mass ``M`` (no rotary inertia): shear condition
``EI w'''(L) = -omega^2 M w(L)`` gives, with ``alpha = M / (m L)`` and ``z = beta L``,

    1 + cos z cosh z + alpha z (cos z sinh z - sin z cosh z) = 0.

Torsion and axial (second-order, clamped-free)
----------------------------------------------
``GJ phi'' = I_p phi_tt`` gives ``omega_n = (2n - 1) pi / (2 L) sqrt(GJ / I_p)`` with
``phi_n = sin((2n - 1) pi x / (2L))``; the bar ``EA u'' = m u_tt`` is the same with EA, m.

Paper's Table 1 blade (nonrotating)
-----------------------------------
L = 6 m, m = 10 kg/m, EI_flap = 1.875e5, EI_lag = 1.848e6, GJ = 8.157e4 N m^2,
I_p = 0.05 + 0.2 = 0.25 kg m, EA = 1e8 N. The closed forms give 1F 2.128, 2F 13.34,
1L 6.682, 2L 41.88, 1T 23.80 Hz. The paper's Table 2 prints 1F = 2.22 Hz and 2F = 13.2 Hz:
these are NOT what the Table 1 stiffness gives for an Euler-Bernoulli cantilever (2.22 Hz would
need EI_flap ~ 2.04e5 N m^2, and the printed 2F/1F ratio 5.95 differs from the exact 6.267, so
it is not a single stiffness typo either). The lag and torsion values (6.68, 41.8, 23.8 Hz) agree
with the closed form to the printed digits. The references use the Table 1 data as stated.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "TABLE1",
    "axial_frequencies",
    "cantilever_bending_frequencies",
    "cantilever_beta_L",
    "cantilever_mode_mass_normalized",
    "cantilever_mode_shape",
    "cantilever_tip_mass_beta_L",
    "table1_frequencies_hz",
    "torsion_frequencies",
    "torsion_mode_shape",
]

#: Paper's Table 1 uniform blade (SI units). ``I_p`` is flap + lag cross-sectional mass moment of
#: inertia per unit length (0.05 + 0.2 kg m), the polar value that multiplies the twist rate.
TABLE1 = dict(
    L=6.0,  # m
    m=10.0,  # kg/m (60 kg blade)
    EA=1.0e8,  # N
    EI_flap=1.875e5,  # N m^2
    EI_lag=1.848e6,  # N m^2
    GJ=8.157e4,  # N m^2
    I_flap=0.05,  # kg m
    I_lag=0.2,  # kg m
    I_p=0.25,  # kg m
)


def _char_cantilever(z: float) -> float:
    # 1 + cos z cosh z = 0 divided by cosh z (same roots, bounded).
    return math.cos(z) + 1.0 / math.cosh(z) if z < 700.0 else math.cos(z)


def cantilever_beta_L(n_modes: int) -> np.ndarray:
    """Roots ``beta_n L`` of ``1 + cos(bL) cosh(bL) = 0``.

    Parameters
    ----------
    n_modes : int
        Number of roots, >= 1.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``beta_n L`` (dimensionless), ascending, to ~1 ulp (brentq, xtol = 1e-15).
    """
    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
    return np.array([_beta_L_single(n) for n in range(1, n_modes + 1)])


@functools.lru_cache(maxsize=4096)
def _beta_L_single(n: int) -> float:
    a, b = (n - 1) * math.pi + 1e-12, n * math.pi
    return float(brentq(_char_cantilever, a, b, xtol=1e-15, rtol=4.0 * np.finfo(float).eps))


def cantilever_tip_mass_beta_L(n_modes: int, alpha: float) -> np.ndarray:
    """Roots of ``1 + cos z cosh z + alpha z (cos z sinh z - sin z cosh z) = 0``.

    Clamped-free uniform beam with a tip point mass ``M = alpha m L`` (no rotary inertia).

    Parameters
    ----------
    n_modes : int
        Number of roots.
    alpha : float
        Tip-mass ratio ``M / (m L)`` (dimensionless), >= 0.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``beta_n L``; ``omega_n = (beta_n L)^2 sqrt(EI / (m L^4))``.
    """
    if alpha < 0.0:
        raise ValueError("alpha must be >= 0")

    def f(z: float) -> float:
        # Divide by cosh z: cos z + sech z + alpha z (cos z tanh z - sin z).
        sech = 1.0 / math.cosh(z) if z < 700.0 else 0.0
        return math.cos(z) + sech + alpha * z * (math.cos(z) * math.tanh(z) - math.sin(z))

    # Scan for sign changes; root spacing is ~pi, a step of pi/64 cannot skip a pair.
    roots: list[float] = []
    step = math.pi / 64.0
    z0 = 1e-6
    f0 = f(z0)
    while len(roots) < n_modes:
        z1 = z0 + step
        f1 = f(z1)
        if f0 == 0.0:
            roots.append(z0)
        elif f0 * f1 < 0.0:
            roots.append(brentq(f, z0, z1, xtol=1e-15, rtol=4.0 * np.finfo(float).eps))
        z0, f0 = z1, f1
    return np.array(roots[:n_modes])


def cantilever_bending_frequencies(EI: float, m: float, L: float, n_modes: int) -> np.ndarray:
    """Natural circular frequencies of a uniform clamped-free Euler-Bernoulli beam.

    Parameters
    ----------
    EI : float
        Bending stiffness (N m^2).
    m : float
        Mass per unit length (kg/m).
    L : float
        Length (m).
    n_modes : int
        Number of modes.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``omega_n`` (rad/s).
    """
    return cantilever_beta_L(n_modes) ** 2 * math.sqrt(EI / (m * L**4))


def cantilever_mode_shape(n: int, x: np.ndarray, L: float, deriv: int = 0) -> np.ndarray:
    """Mode ``Phi_n`` of the clamped-free beam (``int_0^L Phi^2 dx = L``) or its derivative.

    Parameters
    ----------
    n : int
        Mode number, 1-based.
    x : array_like, shape (k,)
        Stations in [0, L] (m).
    L : float
        Length (m).
    deriv : int
        Derivative order d^j/dx^j, 0..4.

    Returns
    -------
    ndarray, shape (k,)
        ``Phi_n^(deriv)(x)`` in m^-deriv (Phi itself is dimensionless, Phi_n(L) = +-2).
    """
    if not 0 <= deriv <= 4:
        raise ValueError("deriv must be 0..4")
    if n < 1:
        raise ValueError("mode number n must be >= 1")
    z = _beta_L_single(n)
    b = z / L
    s = b * np.asarray(x, dtype=float)
    sigma = (math.cosh(z) + math.cos(z)) / (math.sinh(z) + math.sin(z)) if z < 700 else 1.0
    ez = math.exp(-z)
    # A e^s and B e^-s of the hyperbolic part, cancellation-free.
    a_es = (
        2.0
        * np.exp(s - z)
        * (math.sin(z) - math.cos(z) - ez)
        / (1.0 - ez * ez + 2 * ez * math.sin(z))
    )
    b_ems = (1.0 + sigma) * np.exp(-s)
    hyp = 0.5 * (a_es + (-1) ** deriv * b_ems)
    # Trig part -cos s + sigma sin s, differentiated deriv times.
    c, sn = np.cos(s), np.sin(s)
    trig_d = [(-c, sn), (sn, c), (c, -sn), (-sn, -c), (-c, sn)][deriv]
    trig = trig_d[0] + sigma * trig_d[1]
    return b**deriv * (hyp + trig)


def cantilever_mode_mass_normalized(
    n: int, x: np.ndarray, L: float, m: float, deriv: int = 0
) -> np.ndarray:
    """Mass-normalized mode ``phi_n = Phi_n / sqrt(m L)`` (``int m phi^2 dx = 1``).

    Returns
    -------
    ndarray, shape (k,)
        In kg^-1/2 m^-deriv.
    """
    return cantilever_mode_shape(n, x, L, deriv) / math.sqrt(m * L)


def torsion_frequencies(GJ: float, I_p: float, L: float, n_modes: int) -> np.ndarray:
    """Clamped-free uniform torsion frequencies ``(2n-1) pi / (2L) sqrt(GJ / I_p)`` (rad/s).

    Parameters
    ----------
    GJ : float
        Torsional stiffness (N m^2).
    I_p : float
        Polar mass moment of inertia per unit length (kg m).
    L : float
        Length (m).
    n_modes : int
        Number of modes.

    Returns
    -------
    ndarray, shape (n_modes,)
    """
    k = 2.0 * np.arange(1, n_modes + 1) - 1.0
    return k * math.pi / (2.0 * L) * math.sqrt(GJ / I_p)


def torsion_mode_shape(n: int, x: np.ndarray, L: float, deriv: int = 0) -> np.ndarray:
    """``sin((2n-1) pi x / (2L))`` or its derivative (also the axial bar mode)."""
    k = (2 * n - 1) * math.pi / (2.0 * L)
    ph = k * np.asarray(x, dtype=float) + deriv * math.pi / 2.0
    return k**deriv * np.sin(ph)


def axial_frequencies(EA: float, m: float, L: float, n_modes: int) -> np.ndarray:
    """Clamped-free uniform bar: ``(2n-1) pi / (2L) sqrt(EA / m)`` (rad/s), shape (n_modes,)."""
    return torsion_frequencies(EA, m, L, n_modes)


def table1_frequencies_hz() -> dict[str, float]:
    """First two flap, first two lag, first torsion (and first axial) frequencies, Hz.

    Closed form for the paper's Table 1 blade (not the paper's printed Table 2; see module
    docstring for the 1F/2F discrepancy).
    """
    p = TABLE1
    f_flap = cantilever_bending_frequencies(p["EI_flap"], p["m"], p["L"], 2) / (2 * math.pi)
    f_lag = cantilever_bending_frequencies(p["EI_lag"], p["m"], p["L"], 2) / (2 * math.pi)
    f_t = torsion_frequencies(p["GJ"], p["I_p"], p["L"], 1) / (2 * math.pi)
    f_u = axial_frequencies(p["EA"], p["m"], p["L"], 1) / (2 * math.pi)
    return {
        "1F": float(f_flap[0]),
        "2F": float(f_flap[1]),
        "1L": float(f_lag[0]),
        "2L": float(f_lag[1]),
        "1T": float(f_t[0]),
        "1A": float(f_u[0]),
    }
