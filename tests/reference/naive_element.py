"""Slow, obviously-correct twins of the 15-DOF beam element (solver.structure.element).

Nothing here imports the code under test. Shape functions are built by solving their
interpolation conditions with numpy.polynomial in the physical coordinate x in [0, L];
textbook matrices are typed in closed form and also integrated exactly as polynomials; the
energy density is written straight from Eq. 1-4 and differentiated by sympy.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp
from numpy.polynomial import Polynomial as P


# ------------------------------------------------------------------------ shape polynomials
def _interpolating(conditions: list[tuple[int, float]], values_matrix: np.ndarray) -> list[P]:
    """Polynomials p_k with (d^order p_k/dx^order)(x_i) = values_matrix[i, k]."""
    n = len(conditions)
    A = np.zeros((n, n))
    for i, (order, xi) in enumerate(conditions):
        for m in range(n):
            A[i, m] = P.basis(m).deriv(order)(xi) if order else xi**m
    coefs = np.linalg.solve(A, values_matrix)
    return [P(coefs[:, k]) for k in range(n)]


@functools.lru_cache(maxsize=8)
def shape_polynomials(length: float) -> dict[str, list[P]]:
    """Shape functions as numpy Polynomials in x (m), x in [0, L].

    'u': cubic Lagrange at x = 0, L/3, 2L/3, L; 'h': cubic Hermite [value_1, slope_1,
    value_2, slope_2] (slopes d/dx); 'phi': quadratic Lagrange at 0, L/2, L.
    """
    L = length
    u = _interpolating([(0, 0.0), (0, L / 3), (0, 2 * L / 3), (0, L)], np.eye(4))
    h = _interpolating([(0, 0.0), (1, 0.0), (0, L), (1, L)], np.eye(4))
    phi = _interpolating([(0, 0.0), (0, L / 2), (0, L)], np.eye(3))
    return {"u": u, "h": h, "phi": phi}


def naive_shape_matrix(x: float, length: float) -> np.ndarray:
    """(10, 15) matrix q_e -> [u, u', v, v', v'', w, w', w'', phi, phi'] at x in [0, L]."""
    sp_ = shape_polynomials(float(length))
    S = np.zeros((10, 15))
    for k, p in enumerate(sp_["u"]):
        S[0, k] = p(x)
        S[1, k] = p.deriv()(x)
    for row, col in ((2, 4), (5, 8)):
        for k, p in enumerate(sp_["h"]):
            S[row, col + k] = p(x)
            S[row + 1, col + k] = p.deriv()(x)
            S[row + 2, col + k] = p.deriv(2)(x)
    for k, p in enumerate(sp_["phi"]):
        S[8, 12 + k] = p(x)
        S[9, 12 + k] = p.deriv()(x)
    return S


def integrated_matrix(funcs: list[P], order: int, length: float, weight: P | None = None):
    """Exact int_0^L weight(x) N_i^(order) N_j^(order) dx by polynomial integration."""
    w = P([1.0]) if weight is None else weight
    d = [f.deriv(order) if order else f for f in funcs]
    n = len(d)
    K = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            F = (w * d[i] * d[j]).integ()
            K[i, j] = F(length) - F(0.0)
    return K


# ------------------------------------------------------------------ textbook closed forms
def bar_stiffness_cubic(ea: float, length: float) -> np.ndarray:
    """Cubic-Lagrange (4-node) bar stiffness, nodes equally spaced, textbook closed form."""
    return (ea / (40.0 * length)) * np.array(
        [
            [148.0, -189.0, 54.0, -13.0],
            [-189.0, 432.0, -297.0, 54.0],
            [54.0, -297.0, 432.0, -189.0],
            [-13.0, 54.0, -189.0, 148.0],
        ]
    )


def bending_stiffness_hermite(ei: float, length: float) -> np.ndarray:
    """Euler-Bernoulli Hermite beam stiffness [v1, v1', v2, v2'] (Przemieniecki)."""
    L = length
    return (ei / L**3) * np.array(
        [
            [12.0, 6 * L, -12.0, 6 * L],
            [6 * L, 4 * L * L, -6 * L, 2 * L * L],
            [-12.0, -6 * L, 12.0, -6 * L],
            [6 * L, 2 * L * L, -6 * L, 4 * L * L],
        ]
    )


def geometric_stiffness_hermite(tension: float, length: float) -> np.ndarray:
    """Consistent geometric stiffness T int N'^T N' dx of the Hermite beam (textbook)."""
    L = length
    return (tension / (30.0 * L)) * np.array(
        [
            [36.0, 3 * L, -36.0, 3 * L],
            [3 * L, 4 * L * L, -3 * L, -L * L],
            [-36.0, -3 * L, 36.0, -3 * L],
            [3 * L, -L * L, -3 * L, 4 * L * L],
        ]
    )


def torsion_stiffness_quadratic(gj: float, length: float) -> np.ndarray:
    """Quadratic-Lagrange (3-node) torsion stiffness, textbook closed form."""
    return (gj / (3.0 * length)) * np.array(
        [[7.0, -8.0, 1.0], [-8.0, 16.0, -8.0], [1.0, -8.0, 7.0]]
    )


# ------------------------------------------------------------- energy density, via sympy
def density_expression():
    """Energy per unit length (J/m), written straight from Eq. 1-4 (see element docstring).

    Returns the sympy expression and its symbols: z7 = (u', v', v'', w', w'', phi, phi'),
    props = (EA, EI_flap, EI_lag, GJ, EA k_A^2), theta_t.
    """
    up, vp, vpp, wp, wpp, ph, php = sp.symbols("up vp vpp wp wpp ph php", real=True)
    ea, eif, eil, gj, eak = sp.symbols("EA EIf EIl GJ EAk", real=True)
    th = sp.symbols("theta_t", real=True)
    # curvatures of the pitch frame rotated into the undeformed principal axes
    vbar = vpp * sp.cos(th) + wpp * sp.sin(th)
    wbar = -vpp * sp.sin(th) + wpp * sp.cos(th)
    # Eq. 1 small-angle forms: y [vbar (1 - phi^2/2) + wbar phi] + z [-vbar phi + wbar (...)]
    kappa_y = vbar * (1 - ph**2 / 2) + wbar * ph
    kappa_z = -vbar * ph + wbar * (1 - ph**2 / 2)
    e0 = up + vp**2 / 2 + wp**2 / 2
    # int E eps^2 / 2 dA with int E = EA, int E y^2 = EIl, int E z^2 = EIf,
    # int E (y^2 + z^2) = EAk, the odd moments zero and the phi'^4 term dropped;
    # int G (gamma_eta^2 + gamma_zeta^2) / 2 dA = GJ (phi' + v'' w')^2 / 2 (Eq. 2-3)
    energy = (
        ea * e0**2 / 2
        + eak * e0 * php**2 / 2
        + eil * kappa_y**2 / 2
        + eif * kappa_z**2 / 2
        + gj * (php + vpp * wp) ** 2 / 2
    )
    return energy, (up, vp, vpp, wp, wpp, ph, php), (ea, eif, eil, gj, eak), th


_ACTIVE = (1, 3, 4, 6, 7, 8, 9)  # positions of z7 in [u, u', v, v', v'', w, w', w'', phi, phi']


@functools.lru_cache(maxsize=1)
def density_functions():
    """numpy callables (U', grad (7,), Hessian (7, 7)) of (*z7, *props, theta_t)."""
    energy, z7, props, th = density_expression()
    args = (*z7, *props, th)
    grad = [sp.diff(energy, s) for s in z7]
    hess = [[sp.diff(g, s) for s in z7] for g in grad]
    return (
        sp.lambdify(args, energy, "numpy"),
        sp.lambdify(args, grad, "numpy"),
        sp.lambdify(args, hess, "numpy"),
    )


def naive_density(z: np.ndarray, props: np.ndarray, theta_t: float):
    """U' (J/m), gradient (10,), Hessian (10, 10) in the 10 local variables, via sympy."""
    fu, fg, fh = density_functions()
    args = (*[z[i] for i in _ACTIVE], *props, theta_t)
    g = np.zeros(10)
    H = np.zeros((10, 10))
    g[list(_ACTIVE)] = np.array(fg(*args), dtype=float)
    H[np.ix_(_ACTIVE, _ACTIVE)] = np.array(fh(*args), dtype=float)
    return float(fu(*args)), g, H


def naive_element(q_e, length, props, theta_t, n_gauss):
    """(U, f_E, K_E) by an explicit loop over numpy's Gauss-Legendre points on [0, L]."""
    t, wt = np.polynomial.legendre.leggauss(n_gauss)
    x = 0.5 * length * (t + 1.0)
    wx = 0.5 * length * wt
    props = np.broadcast_to(props, (n_gauss, 5))
    theta = np.broadcast_to(theta_t, (n_gauss,))
    U, f, K = 0.0, np.zeros(15), np.zeros((15, 15))
    for k in range(n_gauss):
        S = naive_shape_matrix(x[k], length)
        u_k, g_k, H_k = naive_density(S @ q_e, props[k], theta[k])
        U += wx[k] * u_k
        f += wx[k] * S.T @ g_k
        K += wx[k] * S.T @ H_k @ S
    return U, f, K


def naive_energy_complex(q_e, length, props, theta_t, n_gauss):
    """Element energy evaluated in complex arithmetic (for complex-step derivatives)."""
    fu, _, _ = density_functions()
    t, wt = np.polynomial.legendre.leggauss(n_gauss)
    x = 0.5 * length * (t + 1.0)
    wx = 0.5 * length * wt
    props = np.broadcast_to(props, (n_gauss, 5))
    theta = np.broadcast_to(theta_t, (n_gauss,))
    U = 0.0 + 0.0j
    for k in range(n_gauss):
        z = naive_shape_matrix(x[k], length) @ q_e
        U = U + wx[k] * fu(*[z[i] for i in _ACTIVE], *props[k], theta[k])
    return U


# ------------------------------------------------------ cross-section integration by fibres
def fibre_section_density(z: np.ndarray, fibres: np.ndarray) -> float:
    """U' (J/m) by summing Eq. 1-4 literally over discrete fibres (warping psi = 0).

    Parameters
    ----------
    z : (10,) local variables, theta_t = 0.
    fibres : (n, 4) rows (y, z, E*dA, G*dA) in the undeformed principal section frame.
    """
    up, vp, vpp, wp, wpp, ph, php = (z[i] for i in _ACTIVE)
    total = 0.0
    for y, zz, eda, gda in fibres:
        eps = (
            up
            + vp**2 / 2
            + wp**2 / 2
            + 0.5 * (y**2 + zz**2) * php**2
            - y * (vpp * (1 - ph**2 / 2) + wpp * ph)
            - zz * (-vpp * ph + wpp * (1 - ph**2 / 2))
        )  # Eq. 1
        g_eta = -zz * (php + vpp * wp)  # Eq. 2 with psi = 0
        g_zeta = y * (php + vpp * wp)  # Eq. 3 with psi = 0
        total += 0.5 * (eda * eps**2 + gda * (g_eta**2 + g_zeta**2))
    return total
