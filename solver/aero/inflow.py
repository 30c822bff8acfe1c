"""Pitt-Peters three-state dynamic inflow (paper Sec. II-C; Pitt & Peters 1981, in the form of
Peters & HaQuang 1988, J. Am. Helicopter Soc. 33(4)).

Sign convention (one for the whole code; shaft frame of FlightState.msg: x forward, y
starboard, z down; azimuth psi zero over the tail, growing with the rotation):

- inflow ratios are positive down through the disk, in units of the tip speed Omega R; the
  induced inflow at radius r (fraction of R) and azimuth psi is

      lambda_i(r, psi) = lambda_0 + r (lambda_1s sin psi + lambda_1c cos psi),

  so lambda_1c > 0 is more downwash over the tail (the rear of the disk in forward flight);
- the total inflow through the disk is ``lambda = lambda_0 + lambda_free`` with the free
  stream's part ``lambda_free = -mu tan(alpha_s)`` (``mu = V cos(alpha_s) / (Omega R)``,
  alpha_s the shaft tilt, positive aft as in FlightState.msg: the free stream then passes up
  through the disk);
- the forcing is the rotor's thrust coefficient and the first sine and cosine moments of the
  thrust over the disk, ``C_T = T / (rho pi R^2 (Omega R)^2)``, ``C_1s = sum int r sin psi
  dT / (rho pi R^2 (Omega R)^2 R)`` and ``C_1c`` likewise with cos psi: loading concentrated
  where sin psi (cos psi) is positive induces inflow there.

Equations, in the azimuth tau = Omega t (rad) for the states ``x = (lambda_0, lambda_1s,
lambda_1c)`` and the forcing ``F = (C_T, C_1s, C_1c)``::

    M dx/dtau + L^-1 x = F,        L = Ltilde diag(1 / V_T, 1 / V, 1 / V)

    M = diag(128 / (75 pi), 16 / (45 pi), 16 / (45 pi))          (apparent mass)
    Ltilde = [[1/2,                 0,               -15 pi/64 tan(chi/2)  ],
              [0,                   4/(1 + cos chi), 0                     ],
              [15 pi/64 tan(chi/2), 0,               4 cos chi/(1 + cos chi)]]

with the wake skew angle ``chi = atan2(mu, |lambda|)`` (0 in hover, 90 deg edgewise), the
total flow through the disk ``V_T = sqrt(mu^2 + lambda^2)`` (momentum theory: it carries the
mean inflow) and the mass-flow parameter of the first harmonics ``V = (mu^2 + lambda (lambda
+ lambda_0)) / V_T``. The steady state is ``x = L F``: in hover ``lambda_0 = sqrt(C_T / 2)``
(momentum theory); in forward flight ``lambda_0 = C_T / (2 sqrt(mu^2 + lambda^2))``
(Glauert) and ``lambda_1c / lambda_0 = (15 pi / 32) tan(chi / 2)`` (the longitudinal
gradient of Coleman et al. that Pitt and Peters adopt).

The coupling terms have opposite signs here because the forcing is written with the disk
moments ``C_1c``: in Pitt and Peters' own variables, the aerodynamic pitch moment ``C_M =
-C_1c`` (more thrust over the nose pitches it up), L is symmetric in its coupling (Chen 1990,
NASA TM 102219, Eq. for the Pitt-Peters model). The 2 x 2 block of the mean and the cosine
state then has a positive determinant at every skew angle, so the inflow dynamics are stable
in edgewise flow as well.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

APPARENT_MASS = np.diag(
    [128.0 / (75.0 * math.pi), 16.0 / (45.0 * math.pi), 16.0 / (45.0 * math.pi)]
)
"""M of the module docstring (-)."""
STATE_NAMES = ("lambda_0", "lambda_1s", "lambda_1c")


def _check(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def wake_skew_angle(mu: float, inflow: float) -> float:
    """chi = atan2(mu, |lambda|) (rad): 0 in hover, pi / 2 for edgewise flow.

    Flow up through the disk (lambda < 0: the windmill state, outside what momentum theory
    and Pitt-Peters describe) takes the skew of the reversed wake, measured from the normal
    on the side it leaves: L stays finite (``1 + cos chi >= 1``) where ``atan2(mu, lambda)``
    reaches pi at mu = 0 and ``4 / (1 + cos chi)`` divides by zero."""
    return math.atan2(mu, abs(inflow))


def gain_matrix(lambda_0: float, mu: float, lambda_free: float) -> FloatArray:
    """L (3, 3) of the module docstring at the mean induced inflow ``lambda_0``, advance ratio
    ``mu`` and free-stream inflow ``lambda_free`` (all in tip-speed units, -)."""
    inflow = lambda_0 + lambda_free
    v_total = math.hypot(mu, inflow)
    if v_total <= 0.0:
        raise ValueError("no flow through the disk (mu = 0 and lambda = 0): L is singular")
    v_mass = (mu * mu + inflow * (inflow + lambda_0)) / v_total
    chi = wake_skew_angle(mu, inflow)
    t = 15.0 * math.pi / 64.0 * math.tan(0.5 * chi)
    c = math.cos(chi)
    ltilde = np.array([[0.5, 0.0, -t], [0.0, 4.0 / (1.0 + c), 0.0], [t, 0.0, 4.0 * c / (1.0 + c)]])
    return ltilde / np.array([v_total, v_mass, v_mass])[None, :]


def inflow_rates(states, forcing, mu: float, lambda_free: float) -> FloatArray:
    """dx/dtau (3,) (per rad of azimuth) of the states ``x`` (3,) under the forcing ``F`` (3,)."""
    x = np.asarray(states, dtype=np.float64).reshape(3)
    f = np.asarray(forcing, dtype=np.float64).reshape(3)
    L = gain_matrix(float(x[0]), _check("mu", mu), _check("lambda_free", lambda_free))
    return np.linalg.solve(APPARENT_MASS, f - np.linalg.solve(L, x))


def steady_inflow(
    forcing, mu: float, lambda_free: float = 0.0, *, tol: float = 1e-14, max_iter: int = 100
) -> FloatArray:
    """The steady states ``x = L(x) F`` (3,) for the forcing ``F = (C_T, C_1s, C_1c)``.

    Newton on the mean inflow equation ``lambda_0 = C_T / (2 V_T) + L_13 C_1c`` (the only one
    in which L depends on the unknown), then the harmonics from ``x = L F``. ``C_T >= 0``.
    """
    f = np.asarray(forcing, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(f)):
        raise ValueError(f"forcing must be finite, got {f}")
    if f[0] < 0.0:
        raise ValueError(f"C_T must be >= 0 (the inflow is for a lifting rotor), got {f[0]}")
    mu, lambda_free = _check("mu", mu), _check("lambda_free", lambda_free)
    if f[0] == 0.0 and not np.any(f[1:]):
        return np.zeros(3)
    lam0 = math.sqrt(max(f[0], 1e-12) / 2.0)  # hover momentum value to start
    for _ in range(max_iter):
        residual = lam0 - float(gain_matrix(lam0, mu, lambda_free)[0] @ f)
        h = 1e-7 * max(abs(lam0), 1e-6)
        slope = 1.0 - (
            float(gain_matrix(lam0 + h, mu, lambda_free)[0] @ f)
            - float(gain_matrix(lam0 - h, mu, lambda_free)[0] @ f)
        ) / (2.0 * h)
        step = residual / slope
        lam0 -= step
        if abs(step) <= tol * max(abs(lam0), 1e-12):
            break
    else:
        raise RuntimeError(f"steady inflow did not converge (mu {mu}, forcing {f})")
    return gain_matrix(lam0, mu, lambda_free) @ f
