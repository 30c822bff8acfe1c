"""Flapping of a rigid, centrally hinged blade in forward flight with uniform inflow: the
closed form of the first harmonics, and the flap equation integrated in time.

Pure Python (numpy, scipy); independent of the project's solver.

Derivation (the form of Johnson, Helicopter Theory, Sec. 5-4, and Bramwell, Ch. 4)
-----------------------------------------------------------------------------------
Azimuth psi zero over the tail, growing with the rotation (psi = 90 deg advancing); flap
beta positive up; pitch ``theta = theta_0 + r theta_tw + theta_1c cos psi + theta_1s sin
psi``; inflow lambda positive down through the hub plane, uniform; everything in tip-speed
units, r the radius over R. With the hinge at the centre and no spring (``nu_beta = 1``),
the blade of flap inertia ``I`` and Lock number ``gamma = rho a c R^4 / I`` obeys

    beta'' + beta = gamma M,    M = int_0^1 r (u_T^2 theta - u_T u_P) / 2 dr,
    u_T = r + mu sin psi,       u_P = lambda + r beta' + mu beta cos psi,

(linear lift of slope a, no drag, small angles: the classical strip theory, the reverse-flow
region not treated apart). For ``beta = beta_0 + beta_1c cos psi + beta_1s sin psi`` the
first harmonics of ``beta'' + beta`` vanish (nu_beta = 1), so the balance of the mean and of
the first harmonics of M (``M_0 = beta_0 / gamma``, ``M_1c = M_1s = 0``, the 2/rev and higher
harmonics of beta, of order mu beta, left out) reads, integrating over r and psi:

    M_0  = theta_0 (1 + mu^2) / 8 + theta_tw (1/10 + mu^2/12) + mu theta_1s / 6 - lambda / 6
    M_1c = (theta_1c - beta_1s) (1/8 + mu^2/16) - mu beta_0 / 6                  = 0
    M_1s = theta_1s (1/8 + 3 mu^2/16) + beta_1c (1/8 - mu^2/16)
           + mu theta_0 / 3 + mu theta_tw / 4 - mu lambda / 4                      = 0

hence

    beta_0  = gamma [theta_0 (1 + mu^2) / 8 + theta_tw (1/10 + mu^2/12) + mu theta_1s / 6
                     - lambda / 6]
    beta_1c = -[theta_1s (1 + 3 mu^2 / 2) + (8/3) mu theta_0 + 2 mu theta_tw - 2 mu lambda]
              / (1 - mu^2 / 2)
    beta_1s = theta_1c - (4/3) mu beta_0 / (1 + mu^2 / 2)

i.e. Johnson's ``beta_1c + theta_1s = -(8/3) mu [theta_0 - (3/4) lambda + (3/4) mu theta_1s
+ (3/4) theta_tw] / (1 - mu^2 / 2)`` and ``beta_1s - theta_1c = -(4/3) mu beta_0 / (1 + mu^2
/ 2)`` (the balance was done with sympy when this was written; `flapping_ode` checks it).

In-plane wind with a lateral part (``mu_x`` toward the tail, ``mu_y`` toward starboard, as
the free stream's in-plane velocity ``(-mu_x, mu_y)`` in shaft axes x forward, y starboard):
``u_T = r + mu_x sin psi - mu_y cos psi`` and the radial flow ``mu_x cos psi + mu_y sin psi``,
which is the case above in the azimuth ``psi - delta``, ``delta = atan2(mu_y, mu_x)``, with
``mu = hypot(mu_x, mu_y)`` (`closed_form_flapping` rotates the controls in and the flapping
out).

The time integration (`flapping_ode`) keeps every harmonic and, with ``exact``, the rigid
blade's geometry and the strip theory without small angles: ``beta'' + sin beta cos beta =
(gamma / a) int r U (c_l(alpha) u_T - c_d u_P) / 2 dr`` with ``u_T = r cos beta + mu_x sin
psi - mu_y cos psi``, ``u_P = lambda cos beta + r beta' + sin beta (mu_x cos psi + mu_y sin
psi)``, ``U = hypot(u_T, u_P)``, ``alpha = theta - atan2(u_P, u_T)`` on the whole circle and
the coefficients of a table (lift at right angles to the relative wind, drag along it).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["closed_form_flapping", "flapping_ode"]


def _flapping_in_wind_axes(
    gamma: float, mu: float, lam: float, theta_0: float, theta_1c: float, theta_1s: float,
    theta_tw: float,
) -> tuple[float, float, float]:  # fmt: skip
    beta_0 = gamma * (
        theta_0 * (1.0 + mu**2) / 8.0
        + theta_tw * (0.1 + mu**2 / 12.0)
        + mu * theta_1s / 6.0
        - lam / 6.0
    )
    beta_1c = -(
        theta_1s * (1.0 + 1.5 * mu**2) + 8.0 / 3.0 * mu * theta_0 + 2.0 * mu * theta_tw
        - 2.0 * mu * lam
    ) / (1.0 - mu**2 / 2.0)  # fmt: skip
    beta_1s = theta_1c - 4.0 / 3.0 * mu * beta_0 / (1.0 + mu**2 / 2.0)
    return beta_0, beta_1c, beta_1s


def closed_form_flapping(
    gamma: float,
    mu_x: float,
    lam: float,
    theta_0: float,
    theta_1c: float,
    theta_1s: float,
    theta_tw: float = 0.0,
    mu_y: float = 0.0,
) -> tuple[float, float, float]:
    """``(beta_0, beta_1c, beta_1s)`` (rad) of the module docstring's closed form.

    Parameters
    ----------
    gamma : float
        Lock number (-).
    mu_x, mu_y : float
        In-plane wind (tip-speed units): toward the tail, toward starboard.
    lam : float
        Uniform inflow through the hub plane, positive down (-).
    theta_0, theta_1c, theta_1s, theta_tw : float
        Collective, cyclic and linear twist (rad; twist per radius).
    """
    mu, delta = math.hypot(mu_x, mu_y), math.atan2(mu_y, mu_x)
    c, s = math.cos(delta), math.sin(delta)
    b0, b1c, b1s = _flapping_in_wind_axes(
        gamma, mu, lam, theta_0, theta_1c * c + theta_1s * s, theta_1s * c - theta_1c * s,
        theta_tw,
    )  # fmt: skip
    return b0, b1c * c - b1s * s, b1s * c + b1c * s


def flapping_ode(
    gamma: float,
    mu_x: float,
    lam: float,
    controls: tuple[float, float, float],
    *,
    mu_y: float = 0.0,
    theta_tw: float = 0.0,
    exact: bool = False,
    lift_slope: float = 2.0 * math.pi,
    coefficients: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
    revolutions: int = 6,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[float, float, float]:
    """``(beta_0, beta_1c, beta_1s)`` (rad) of the flap equation (module docstring) integrated
    over ``revolutions`` (scipy DOP853, rtol 1e-10), the harmonics of the last one.

    ``exact`` selects the rigid geometry and the strip theory without small angles, with
    ``coefficients(alpha) -> (c_l, c_d)`` (alpha in rad, on the whole circle; default the
    linear lift ``lift_slope alpha``, no drag); otherwise the classical small-angle M.
    ``start`` are harmonics to start from (rad). The radial integral: 24 Gauss points.
    """
    theta_0, theta_1c, theta_1s = controls
    r, w = np.polynomial.legendre.leggauss(24)
    r, w = 0.5 * (r + 1.0), 0.5 * w
    if coefficients is None:

        def coefficients(alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return lift_slope * alpha, np.zeros_like(alpha)

    def moment(psi: float, beta: float, beta_d: float) -> float:
        s, c = math.sin(psi), math.cos(psi)
        theta = theta_0 + r * theta_tw + theta_1c * c + theta_1s * s
        radial = mu_x * c + mu_y * s
        if not exact:
            u_t = r + mu_x * s - mu_y * c
            u_p = lam + r * beta_d + beta * radial
            return gamma * float(np.sum(w * r * (u_t**2 * theta - u_t * u_p))) / 2.0
        u_t = r * math.cos(beta) + mu_x * s - mu_y * c
        u_p = lam * math.cos(beta) + r * beta_d + math.sin(beta) * radial
        alpha = np.remainder(theta - np.arctan2(u_p, u_t) + math.pi, 2.0 * math.pi) - math.pi
        cl, cd = coefficients(alpha)
        big_u = np.hypot(u_t, u_p)
        return gamma / lift_slope * float(np.sum(w * r * big_u * (cl * u_t - cd * u_p))) / 2.0

    def rates(psi: float, y: np.ndarray) -> list[float]:
        beta, beta_d = y
        restoring = math.sin(beta) * math.cos(beta) if exact else beta
        return [beta_d, moment(psi, beta, beta_d) - restoring]

    b0, b1c, b1s = start
    end = 2.0 * math.pi * revolutions
    sol = solve_ivp(
        rates, (0.0, end), [b0 + b1c, b1s], method="DOP853", rtol=1e-10, atol=1e-12,
        dense_output=True,
    )  # fmt: skip
    psi = end - 2.0 * math.pi + 2.0 * math.pi * np.arange(720) / 720.0
    beta = sol.sol(psi)[0]
    return (
        float(np.mean(beta)),
        float(2.0 * np.mean(beta * np.cos(psi))),
        float(2.0 * np.mean(beta * np.sin(psi))),
    )
