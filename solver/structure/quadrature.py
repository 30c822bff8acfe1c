"""Gauss-Legendre quadrature on the element interval xi in [0, 1].

Order used by the beam element (``DEFAULT_N_GAUSS = 6``)
---------------------------------------------------------
An n-point Gauss-Legendre rule integrates polynomials of degree 2n - 1 exactly. With the shape
functions of `solver.structure.element` (u cubic, v and w cubic Hermite, phi quadratic), the
local variables have the polynomial degrees (in xi)

    u' : 2,  v', w' : 2,  v'', w'' : 1,  phi : 2,  phi' : 1.

The terms of the elastic energy density (Eq. 1-4, see the element module) then have degrees

    EA e0^2 / 2                      : 8   (e0 = u' + v'^2/2 + w'^2/2 has degree 4)
    EA k_A^2 e0 phi'^2 / 2           : 6
    EI kappa^2 / 2                   : 10  (kappa = v''(1 - phi^2/2) + w'' phi has degree 5)
    GJ (phi' + v'' w')^2 / 2         : 6

so the energy, and therefore the generalized force (its gradient) and the tangent stiffness
(its Hessian), whose integrands are polynomials of no higher degree, are integrated *exactly*
by 6 points (degree 11) for an element with uniform properties and constant pretwist, at any
deformed state. The linear stiffness alone (degree 4) needs only 3 points; 6 points keep the
nonlinear tangent consistent with the energy to round-off, which Newton convergence and the
energy-conservation checks of the time integrator rely on.
"""

from __future__ import annotations

import functools

import numpy as np

DEFAULT_N_GAUSS = 6


@functools.lru_cache(maxsize=16)
def _gauss_legendre_cached(n: int) -> tuple[np.ndarray, np.ndarray]:
    t, w = np.polynomial.legendre.leggauss(n)
    xi = 0.5 * (t + 1.0)
    wx = 0.5 * w
    xi.setflags(write=False)
    wx.setflags(write=False)
    return xi, wx


def gauss_legendre(n: int = DEFAULT_N_GAUSS) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [0, 1].

    Parameters
    ----------
    n : int
        Number of points, 1 <= n <= 64. Exact for polynomials of degree <= 2n - 1.

    Returns
    -------
    xi : ndarray, shape (n,)
        Points in (0, 1), ascending (dimensionless).
    w : ndarray, shape (n,)
        Weights, summing to 1, so that ``integral_0^1 f dxi ~= sum(w * f(xi))``; multiply by
        the element length (m) to integrate over x. Both arrays are read-only (cached).
    """
    if not isinstance(n, (int, np.integer)) or not 1 <= int(n) <= 64:
        raise ValueError(f"number of Gauss points must be an integer in [1, 64], got {n!r}")
    return _gauss_legendre_cached(int(n))
