"""Uniform cantilever with rotary inertia (Rayleigh beam): two methods independent of FE.

numpy/scipy only; nothing here imports the project's solver.

Equation
--------
A uniform beam (bending stiffness EI, mass per length m, rotary (section mass moment) inertia
per length J, length L), clamped at x = 0, free at x = L, without shear deformation. With
``T = 1/2 int (m w_t^2 + J w'_t^2) dx`` and ``U = 1/2 int EI w''^2 dx`` Hamilton's principle
gives

    EI w'''' + m w_tt - J w''_tt = 0,
    w(0) = w'(0) = 0,   EI w''(L) = 0,   EI w'''(L) - J w'_tt(L) = 0

(the tip shear includes the rotary-inertia moment rate). For the blade, flap bending (w) rotates
the section about its chordwise axis, so ``J = I_zeta_zeta = int rho zeta^2 dA`` (the paper's
"flapwise cross-sectional moment of inertia"); lag bending (v) rotates it about the normal
axis, ``J = I_eta_eta = int rho eta^2 dA`` ("lagwise").

Nondimensional form, ``xi = x / L``, ``mu^2 = omega^2 m L^4 / EI``, ``r^2 = J / (m L^2)``:

    W'''' + mu^2 r^2 W'' - mu^2 W = 0,   W(0) = W'(0) = W''(1) = 0,
    W'''(1) + mu^2 r^2 W'(1) = 0.

Method 1: exact frequency equation
----------------------------------
``s^4 + a s^2 - b = 0`` with ``a = mu^2 r^2``, ``b = mu^2`` has roots ``s = +-alpha``,
``+-i beta``, ``alpha^2 = (sqrt(a^2 + 4 b) - a) / 2``, ``beta^2 = (sqrt(a^2 + 4 b) + a) / 2``
(so ``beta^2 - alpha^2 = a``, ``alpha^2 beta^2 = b``). The clamp leaves
``W = C1 (cosh alpha xi - cos beta xi) + C2 (sinh alpha xi - (alpha / beta) sin beta xi)``;
the two tip conditions give a 2x2 determinant which, divided by alpha, is

    2 alpha^2 beta^2 + (alpha^4 + beta^4) cosh(alpha) cos(beta)
        + alpha beta (alpha^2 - beta^2) sinh(alpha) sin(beta) = 0.

For r = 0 (alpha = beta) it reduces to ``1 + cos cosh = 0`` (Euler-Bernoulli). It is divided by
``cosh(alpha)`` (no overflow), scanned for sign changes on a fine grid in ``sqrt(mu)`` and the
roots polished with brentq to ~1 ulp.

Method 2: Chebyshev collocation (cross-check)
---------------------------------------------
First-order system ``y = [W, W', W'', S]`` with ``S = W''' + mu^2 r^2 W'`` (nondimensional
shear): ``y1' = y2``, ``y2' = y3``, ``y3' = S - mu^2 r^2 y2``, ``S' = mu^2 y1``, linear in
``mu^2``. Boundary rows ``y1(0) = y2(0) = y3(1) = S(1) = 0`` replace one collocation row each;
``A y = mu^2 B y`` is solved with scipy.linalg.eig (the same construction as
`tests.reference.rotating_beam`).

Table 1 blade (L = 6 m, m = 10 kg/m): flap r^2 = 0.05 / 360, lag r^2 = 0.2 / 360. The exact
Rayleigh values are 1F 2.1278, 2F 13.309, 1L 6.6736, 2L 41.506 Hz (Euler-Bernoulli 2.1281,
13.337, 6.6824, 41.878 Hz).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

__all__ = [
    "rayleigh_cantilever_frequencies",
    "rayleigh_cantilever_mu",
    "rayleigh_cantilever_mu_chebyshev",
]


def _check(n_modes: int, r2: float) -> None:
    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
    if not (math.isfinite(r2) and r2 >= 0.0):
        raise ValueError("r2 = J / (m L^2) must be finite and >= 0")


def _alpha_beta(mu: float, r2: float) -> tuple[float, float]:
    a = mu * mu * r2
    b = mu * mu
    root = math.sqrt(a * a + 4.0 * b)
    # alpha^2 = (root - a) / 2 written as 2 b / (root + a): no cancellation for large a.
    return math.sqrt(2.0 * b / (root + a)), math.sqrt(0.5 * (root + a))


def _frequency_function(mu: float, r2: float) -> float:
    """The frequency determinant divided by alpha cosh(alpha) and by beta^4 (bounded)."""
    al, be = _alpha_beta(mu, r2)
    sech = 1.0 / math.cosh(al) if al < 700.0 else 0.0
    th = math.tanh(al)
    b4 = be**4
    return (
        2.0 * al * al * be * be * sech / b4
        + (al**4 + b4) / b4 * math.cos(be)
        + al * be * (al * al - be * be) / b4 * th * math.sin(be)
    )


def rayleigh_cantilever_mu(n_modes: int, r2: float) -> np.ndarray:
    """Roots ``mu_n`` of the exact frequency equation (method 1).

    Parameters
    ----------
    n_modes : int
        Number of modes, >= 1.
    r2 : float
        ``J / (m L^2)`` (dimensionless), >= 0.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``mu_n = omega_n sqrt(m L^4 / EI)`` (dimensionless), ascending.
    """
    _check(n_modes, r2)

    def f(s: float) -> float:  # s = sqrt(mu) ~ beta L of the Euler-Bernoulli beam
        return _frequency_function(s * s, r2)

    # Roots are ~pi apart in beta >= sqrt(mu); a step of 0.02 in sqrt(mu) cannot skip a pair.
    roots: list[float] = []
    step = 0.02
    s0 = 1e-3
    f0 = f(s0)
    while len(roots) < n_modes:
        s1 = s0 + step
        f1 = f(s1)
        if f0 == 0.0:
            roots.append(s0)
        elif f0 * f1 < 0.0:
            roots.append(brentq(f, s0, s1, xtol=1e-15, rtol=4.0 * np.finfo(float).eps))
        s0, f0 = s1, f1
    return np.array(roots[:n_modes]) ** 2


def _cheb(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Trefethen's Chebyshev differentiation matrix on x_j = cos(j pi / N), shape (N+1, N+1)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.hstack([2.0, np.ones(N - 1), 2.0]) * (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


def rayleigh_cantilever_mu_chebyshev(n_modes: int, r2: float, N: int = 60) -> np.ndarray:
    """``mu_n`` by Chebyshev collocation on N + 1 points (method 2), shape (n_modes,)."""
    _check(n_modes, r2)
    D, _ = _cheb(N)
    D1 = 2.0 * D  # d/dxi on xi = (x + 1) / 2: node 0 is the tip, node N the root
    n = N + 1
    eye, zero = np.eye(n), np.zeros((n, n))
    A = np.block(
        [
            [D1, -eye, zero, zero],
            [zero, D1, -eye, zero],
            [zero, zero, D1, -eye],
            [zero, zero, zero, D1],
        ]
    )
    B = np.block(
        [
            [zero] * 4,
            [zero] * 4,
            [zero, -r2 * eye, zero, zero],
            [eye, zero, zero, zero],
        ]
    )
    root, tip = n - 1, 0
    for var, node in ((0, root), (1, root), (2, tip), (3, tip)):
        row = var * n + node
        A[row] = 0.0
        B[row] = 0.0
        A[row, row] = 1.0
    ev = scipy.linalg.eig(A, B, right=False)
    ev = ev[np.isfinite(ev)]
    ev = ev[(np.abs(ev.imag) <= 1e-6 * np.abs(ev)) & (ev.real > 0.0)].real
    mu = np.sort(np.sqrt(ev))
    if mu.size < n_modes:
        raise RuntimeError(f"only {mu.size} modes resolved with N = {N}")
    return mu[:n_modes]


def rayleigh_cantilever_frequencies(
    EI: float, m: float, J: float, L: float, n_modes: int
) -> np.ndarray:
    """Natural circular frequencies of the uniform clamped-free Rayleigh beam (method 1).

    Parameters
    ----------
    EI : float
        Bending stiffness (N m^2), > 0.
    m : float
        Mass per unit length (kg/m), > 0.
    J : float
        Rotary (section mass moment) inertia per unit length (kg m), >= 0.
    L : float
        Length (m), > 0.
    n_modes : int
        Number of modes.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``omega_n`` (rad/s), ascending.
    """
    if not (EI > 0.0 and m > 0.0 and L > 0.0):
        raise ValueError("EI, m and L must be > 0")
    mu = rayleigh_cantilever_mu(n_modes, J / (m * L * L))
    return mu * math.sqrt(EI / (m * L**4))
