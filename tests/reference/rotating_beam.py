"""Natural frequencies of a uniform rotating cantilever: two methods independent of FE.

numpy/scipy, plus mpmath (shipped with sympy) for the optional multiprecision root polish;
nothing here imports the project's solver.

Equation (flap, out of plane)
-----------------------------
A uniform beam (EI, m, length L) clamped at hub radius ``r`` from the rotation axis, spinning at
``Omega``, optionally carrying a tip point mass ``M`` (no rotary inertia):

    (EI w'')'' - (T w')' + m w_tt = 0,
    T(x) = m Omega^2 [(L^2 - x^2) / 2 + r (L - x)] + M Omega^2 (r + L),

with ``w(0) = w'(0) = 0``, ``w''(L) = 0`` and the tip shear condition (from the boundary term
of Hamilton's principle with kinetic energy ``M w_t(L)^2 / 2``)

    EI w'''(L) - T(L) w'(L) = M w_tt(L)  ->  EI W'''(L) - T(L) W'(L) + omega^2 M W(L) = 0.

The tip mass thus enters both the tension (every station carries its centrifugal force) and the
shear condition, as in Bir 2010 (NREL/CP-500-47953, "Verification of BModes").

Nondimensional form, ``xi = x / L``, ``lambda^2 = m Omega^2 L^4 / EI``,
``mu = omega / sqrt(EI / (m L^4))``, ``delta = r / L``, ``a = M / (m L)``:

    W'''' - lambda^2 (tau W')' - mu^2 W = 0,
    tau(xi) = c0 + c1 xi + c2 xi^2,  c0 = 1/2 + delta + a (1 + delta),  c1 = -delta,  c2 = -1/2,
    W(0) = W'(0) = W''(1) = 0,   W'''(1) - lambda^2 tau(1) W'(1) + a mu^2 W(1) = 0.

Lag (in plane): the centrifugal force ``m Omega^2 (r + x, v)`` has an in-plane component
``m Omega^2 v`` that softens the beam (and ``M Omega^2 v(L)`` at the tip):
``(EI v'')'' - (T v')' - m Omega^2 v + m v_tt = 0``, shear ``... + (omega^2 + Omega^2) M V(L)``.
With ``mu_hat^2 = mu^2 + lambda^2`` this is exactly the flap problem, so for the uniform beam
without axial/flap coupling ``omega_lag^2 = omega_flap(EI_lag)^2 - Omega^2``, tip mass and hub
offset included.

Method 1: Frobenius power series (Wright, Smith, Thresher & Wang 1982, J. Appl. Mech. 49:197)
-------------------------------------------------------------------------------------------
The coefficients are polynomials, so ``W = sum_k a_k xi^k`` converges for all xi. Collecting
``xi^k``: ``(tau W')' = sum [c0 (k+2)(k+1) a_{k+2} + c1 (k+1)^2 a_{k+1} + c2 k (k+1) a_k] xi^k``,

    a_{k+4} = {lambda^2 [c0 (k+2)(k+1) a_{k+2} + c1 (k+1)^2 a_{k+1} + c2 k (k+1) a_k]
               + mu^2 a_k} / ((k+1)(k+2)(k+3)(k+4)),

with ``a_0 = a_1 = 0`` (clamp) and the two independent starts ``(a_2, a_3) = (1, 0), (0, 1)``.
The frequency determinant is the 2x2 determinant of the two tip conditions applied to the two
series solutions; it is an entire real function of mu^2 and changes sign at every (simple)
eigenvalue. Roots are bracketed on a grid in sqrt(mu) and polished with brentq. Terms are
summed until they fall below 1e-17 of the running maximum. The series alternates, so in double
precision it loses up to ~1e-10 relative at lambda = 12; by default each root is then polished
by secant steps on the same series summed in 30-digit arithmetic (mpmath).

Method 2: Chebyshev spectral collocation
----------------------------------------
The equation is written as the first-order system ``y = [W, W', W'', S]``,
``S = W''' - lambda^2 tau W'`` (the nondimensional shear):
``y1' = y2, y2' = y3, y3' = S + lambda^2 tau y2, S' = mu^2 y1``. With first derivatives only,
the collocation matrices are conditioned like N^2 (a direct D^4 collocation, tried first, loses
accuracy like N^8 and stalls near 1e-8). Each component lives on N + 1 Chebyshev-Gauss-Lobatto
points mapped to [0, 1]; the four boundary conditions ``y1(0) = y2(0) = y3(1) = 0``,
``S(1) + a mu^2 y1(1) = 0`` replace one collocation row of the matching equation at the matching
end; ``A y = mu^2 B y`` is solved with scipy.linalg.eig and the infinite eigenvalues are
discarded. Convergence is checked by comparing N and N + 12 (N doubled up to 96 until the
requested modes agree to ``tol``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

__all__ = [
    "chebyshev_flap_mu",
    "frobenius_flap_mu",
    "rotating_beam_frequencies",
    "rotating_flap_mu",
    "rotating_lag_mu",
]


def _tau_coeffs(delta: float, tip: float) -> tuple[float, float, float]:
    return 0.5 + delta + tip * (1.0 + delta), -delta, -0.5


def _series_tip_values(
    mu2: float, lam2: float, delta: float, tip: float, kmax: int = 4000
) -> np.ndarray:
    """Tip conditions [W''(1), shear(1)] of the two series solutions, shape (2, 2)."""
    c0, c1, c2 = _tau_coeffs(delta, tip)
    tau1 = c0 + c1 + c2
    out = np.empty((2, 2))
    for j, start in enumerate(((1.0, 0.0), (0.0, 1.0))):
        a = [0.0, 0.0, start[0], start[1]]
        # Sums at xi = 1 of W, W', W'', W'''.
        s = np.zeros(4)
        big = 0.0
        small_run = 0
        k = 0
        while True:
            ak = a[k]
            fk = float(k)
            terms = (
                ak,
                fk * ak,
                fk * (fk - 1.0) * ak,
                fk * (fk - 1.0) * (fk - 2.0) * ak,
            )
            s += terms
            mag = max(abs(t) for t in terms)
            big = max(big, mag)
            # a_{k+4} from the recurrence (index k of the ODE).
            num = (
                lam2
                * (
                    c0 * (k + 2) * (k + 1) * a[k + 2]
                    + c1 * (k + 1) ** 2 * a[k + 1]
                    + c2 * k * (k + 1) * a[k]
                )
                + mu2 * a[k]
            )
            a.append(num / ((k + 1) * (k + 2) * (k + 3) * (k + 4)))
            k += 1
            small_run = small_run + 1 if mag <= 1e-17 * big else 0
            if (small_run >= 8 and k > 8) or k >= kmax:
                break
        if k >= kmax:
            raise RuntimeError("Frobenius series did not converge; mu or lambda too large")
        W, W1, W2, W3 = s
        out[0, j] = W2
        out[1, j] = W3 - lam2 * tau1 * W1 + tip * mu2 * W
    return out


def _frobenius_det(mu2: float, lam2: float, delta: float, tip: float) -> float:
    t = _series_tip_values(mu2, lam2, delta, tip)
    return float(t[0, 0] * t[1, 1] - t[0, 1] * t[1, 0])


def _frobenius_det_mp(mu: Any, lam2: float, delta: float, tip: float) -> Any:
    """Same determinant in multiprecision (mpmath mpf in and out, caller's working precision)."""
    import mpmath  # ships with sympy (dev dependency); only needed for the precise polish

    mu2 = mu * mu
    lam2_, delta_, tip_ = mpmath.mpf(lam2), mpmath.mpf(delta), mpmath.mpf(tip)
    c0 = mpmath.mpf(1) / 2 + delta_ + tip_ * (1 + delta_)
    c1, c2 = -delta_, mpmath.mpf(-1) / 2
    tau1 = c0 + c1 + c2
    eps = mpmath.mpf(10) ** (-mpmath.mp.dps - 5)
    cols = []
    for start in ((1, 0), (0, 1)):
        a = [mpmath.mpf(0), mpmath.mpf(0), mpmath.mpf(start[0]), mpmath.mpf(start[1])]
        s = [mpmath.mpf(0)] * 4
        big, small_run, k = mpmath.mpf(0), 0, 0
        while True:
            ak = a[k]
            terms = (ak, k * ak, k * (k - 1) * ak, k * (k - 1) * (k - 2) * ak)
            for i in range(4):
                s[i] += terms[i]
            mag = max(abs(t) for t in terms)
            big = max(big, mag)
            num = (
                lam2_
                * (
                    c0 * (k + 2) * (k + 1) * a[k + 2]
                    + c1 * (k + 1) ** 2 * a[k + 1]
                    + c2 * k * (k + 1) * a[k]
                )
                + mu2 * a[k]
            )
            a.append(num / ((k + 1) * (k + 2) * (k + 3) * (k + 4)))
            k += 1
            small_run = small_run + 1 if mag <= eps * big else 0
            if (small_run >= 8 and k > 8) or k >= 4000:
                break
        cols.append((s[2], s[3] - lam2_ * tau1 * s[1] + tip_ * mu2 * s[0]))
    return cols[0][0] * cols[1][1] - cols[1][0] * cols[0][1]


def frobenius_flap_mu(
    lam: float,
    n_modes: int,
    tip_mass_ratio: float = 0.0,
    hub_ratio: float = 0.0,
    precise: bool = True,
) -> np.ndarray:
    """Nondimensional flap frequencies by the Frobenius power-series method.

    Parameters
    ----------
    lam : float
        Rotation parameter ``lambda = Omega sqrt(m L^4 / EI)`` (dimensionless), >= 0.
    n_modes : int
        Number of modes.
    tip_mass_ratio : float
        ``M_tip / (m L)``, >= 0.
    hub_ratio : float
        ``r_hub / L``, >= 0.
    precise : bool
        Polish each root with the series summed in 30-digit arithmetic (mpmath). In double
        precision the alternating series loses up to ~1e-10 relative at lambda = 12; polished
        roots are exact to double precision.

    Returns
    -------
    ndarray, shape (n_modes,)
        ``mu_n = omega_n / sqrt(EI / (m L^4))``, ascending.
    """
    _check(lam, n_modes, tip_mass_ratio, hub_ratio)
    lam2 = lam * lam

    def det(s: float) -> float:  # s = sqrt(mu) ~ beta L
        return _frobenius_det(s**4, lam2, hub_ratio, tip_mass_ratio)

    # Roots in s = sqrt(mu) are at least ~pi apart; a 0.1 step cannot skip a pair.
    roots: list[float] = []
    step = 0.1
    s0 = 1e-3
    d0 = det(s0)
    while len(roots) < n_modes:
        s1 = s0 + step
        d1 = det(s1)
        if d0 == 0.0:
            roots.append(s0)
        elif d0 * d1 < 0.0:
            roots.append(brentq(det, s0, s1, xtol=1e-15, rtol=4.0 * np.finfo(float).eps))
        s0, d0 = s1, d1
    mu = np.array(roots[:n_modes]) ** 2
    if precise:
        import mpmath

        with mpmath.workdps(30):
            for i, m0 in enumerate(mu):
                # Secant iteration from the double-precision root (error <= ~1e-10): converges
                # superlinearly; 4 steps reach ~1e-25, far below double precision.
                x0, x1 = mpmath.mpf(m0) * (1 - 1e-9), mpmath.mpf(m0) * (1 + 1e-9)
                f0 = _frobenius_det_mp(x0, lam2, hub_ratio, tip_mass_ratio)
                f1 = _frobenius_det_mp(x1, lam2, hub_ratio, tip_mass_ratio)
                for _ in range(4):
                    if f1 == f0:
                        break
                    x0, x1 = x1, x1 - f1 * (x1 - x0) / (f1 - f0)
                    f0, f1 = f1, _frobenius_det_mp(x1, lam2, hub_ratio, tip_mass_ratio)
                mu[i] = float(x1)
    return mu


def _cheb(N: int) -> tuple[np.ndarray, np.ndarray]:
    """Trefethen's Chebyshev differentiation matrix on x_j = cos(j pi / N), shape (N+1, N+1)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.hstack([2.0, np.ones(N - 1), 2.0]) * (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


def _cheb_eigs(N: int, lam2: float, delta: float, tip: float) -> np.ndarray:
    """Collocation of the first-order system on N + 1 points; all finite positive mu."""
    D, x = _cheb(N)
    xi = (x + 1.0) / 2.0  # xi_0 = 1 (tip), xi_N = 0 (root)
    D1 = 2.0 * D  # d/dxi
    c0, c1, c2 = _tau_coeffs(delta, tip)
    tau = c0 + c1 * xi + c2 * xi**2
    n = N + 1
    eye, zero = np.eye(n), np.zeros((n, n))
    # y = [W, W', W'', S], S = W''' - lambda^2 tau W' (nondimensional shear):
    # y1' = y2, y2' = y3, y3' = S + lambda^2 tau y2, S' = mu^2 y1.
    A = np.block(
        [
            [D1, -eye, zero, zero],
            [zero, D1, -eye, zero],
            [zero, -lam2 * np.diag(tau), D1, -eye],
            [zero, zero, zero, D1],
        ]
    )
    B = np.block([[zero] * 4, [zero] * 4, [zero] * 4, [eye, zero, zero, zero]])
    root, tipi = n - 1, 0
    # Boundary rows replace one collocation row per equation at the matching end.
    for var, node in ((0, root), (1, root), (2, tipi), (3, tipi)):
        r = var * n + node
        A[r] = 0.0
        B[r] = 0.0
        A[r, r] = 1.0
    B[3 * n + tipi, 0 * n + tipi] = -tip  # S(1) = -a mu^2 W(1)
    ev = scipy.linalg.eig(A, B, right=False)
    ev = ev[np.isfinite(ev)]
    ev = ev[(np.abs(ev.imag) <= 1e-6 * np.abs(ev)) & (ev.real > 0.0)].real
    return np.sort(np.sqrt(ev))


def chebyshev_flap_mu(
    lam: float,
    n_modes: int,
    tip_mass_ratio: float = 0.0,
    hub_ratio: float = 0.0,
    tol: float = 1e-10,
) -> np.ndarray:
    """Nondimensional flap frequencies by Chebyshev collocation with a convergence check.

    Parameters as :func:`frobenius_flap_mu`; ``tol`` is the relative agreement required between
    resolutions N and N + 12 (RuntimeError if not reached by N = 96).

    Returns
    -------
    ndarray, shape (n_modes,)
        ``mu_n``.
    """
    _check(lam, n_modes, tip_mass_ratio, hub_ratio)
    N = max(24, 4 * n_modes + 12)
    while N <= 96:
        e1 = _cheb_eigs(N, lam * lam, hub_ratio, tip_mass_ratio)[:n_modes]
        e2 = _cheb_eigs(N + 12, lam * lam, hub_ratio, tip_mass_ratio)[:n_modes]
        if len(e1) == len(e2) == n_modes and np.all(np.abs(e1 - e2) <= tol * e2):
            return e2
        N *= 2
    raise RuntimeError("Chebyshev collocation did not converge")


def rotating_flap_mu(
    lam: float,
    n_modes: int,
    tip_mass_ratio: float = 0.0,
    hub_ratio: float = 0.0,
    method: str = "frobenius",
) -> np.ndarray:
    """Flap ``mu_n`` by ``method`` in {"frobenius", "chebyshev"}, shape (n_modes,)."""
    if method == "frobenius":
        return frobenius_flap_mu(lam, n_modes, tip_mass_ratio, hub_ratio)
    if method == "chebyshev":
        return chebyshev_flap_mu(lam, n_modes, tip_mass_ratio, hub_ratio)
    raise ValueError(f"unknown method {method!r}")


def rotating_lag_mu(
    lam: float,
    n_modes: int,
    tip_mass_ratio: float = 0.0,
    hub_ratio: float = 0.0,
    method: str = "frobenius",
) -> np.ndarray:
    """Lag (in-plane) ``mu_n = sqrt(mu_flap_n^2 - lambda^2)``, shape (n_modes,).

    ``mu`` and ``lambda`` use the lag stiffness EI_lag. NaN where the root would be imaginary
    (cannot happen for a cantilever: mu_flap_1 > lambda).
    """
    mf = rotating_flap_mu(lam, n_modes, tip_mass_ratio, hub_ratio, method)
    return np.sqrt(mf**2 - lam * lam)


def rotating_beam_frequencies(
    EI: float,
    m: float,
    L: float,
    Omega: float,
    n_modes: int,
    direction: str = "flap",
    M_tip: float = 0.0,
    r_hub: float = 0.0,
    method: str = "frobenius",
) -> np.ndarray:
    """Dimensional natural frequencies of the uniform rotating cantilever.

    Parameters
    ----------
    EI : float
        Bending stiffness in the chosen direction (N m^2).
    m : float
        Mass per unit length (kg/m).
    L : float
        Beam length (m), from the clamp at ``r_hub`` to the tip.
    Omega : float
        Rotor speed (rad/s).
    n_modes : int
        Number of modes.
    direction : {"flap", "lag"}
        Out-of-plane (flap) or in-plane (lag, centrifugal softening ``- Omega^2``).
    M_tip : float
        Tip point mass (kg).
    r_hub : float
        Radius of the clamp from the rotation axis (m).
    method : {"frobenius", "chebyshev"}

    Returns
    -------
    ndarray, shape (n_modes,)
        ``omega_n`` (rad/s).
    """
    scale = math.sqrt(EI / (m * L**4))
    lam = Omega / scale
    a, d = M_tip / (m * L), r_hub / L
    if direction == "flap":
        mu = rotating_flap_mu(lam, n_modes, a, d, method)
    elif direction == "lag":
        mu = rotating_lag_mu(lam, n_modes, a, d, method)
    else:
        raise ValueError("direction must be 'flap' or 'lag'")
    return mu * scale


def _check(lam: float, n_modes: int, tip: float, hub: float) -> None:
    if lam < 0 or tip < 0 or hub < 0:
        raise ValueError("lambda, tip_mass_ratio and hub_ratio must be >= 0")
    if n_modes < 1:
        raise ValueError("n_modes must be >= 1")
