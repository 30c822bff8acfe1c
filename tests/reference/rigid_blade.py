"""Rigid articulated uniform blade: flap and lag frequencies with hinge offset and springs.

Pure Python; independent of the project's solver.

Derivation
----------
Rotor radius R, hinge at radius ``e R``, rigid uniform blade (mass per length m) from the hinge
to the tip, length ``(1 - e) R``; ``r`` is the distance from the hinge. Moments about the hinge:
``S = int m r dr = m (1 - e)^2 R^2 / 2`` and ``I = int m r^2 dr = m (1 - e)^3 R^3 / 3``.

*Flap* (angle beta, up; hub frame x radial, z up, rotating at Omega about z): a blade point is at
``(eR + r cos b, 0, r sin b)``; its relative velocity ``r b'`` (in the x-z plane) is orthogonal
to the transport velocity ``Omega (eR + r cos b)`` (along y), so

    T = 1/2 int m [r^2 b'^2 + Omega^2 (eR + r cos b)^2] dr,   U = K_beta b^2 / 2,
    I b'' + Omega^2 sin b (I cos b + e R S) + K_beta b = 0,

and linearizing, ``nu_beta^2 = (omega_beta / Omega)^2 = 1 + e R S / I + K_beta / (I Omega^2)``.

*Lag* (angle zeta in the rotor plane, either sign convention): the point is at
``(eR + r cos z, -r sin z, 0)``; with ``Omega x r`` the in-plane speed gives
``T = 1/2 int m [r^2 (Omega - z')^2 + 2 e R r Omega (Omega - z') cos z + e^2 R^2 Omega^2] dr``,
so ``I z'' + e R S Omega^2 sin z + K_zeta z = 0`` and
``nu_zeta^2 = e R S / I + K_zeta / (I Omega^2)``.

For the uniform blade ``e R S / I = (3/2) e / (1 - e)``:

    nu_beta^2 = 1 + (3/2) e / (1 - e) + K_beta / (I Omega^2),
    nu_zeta^2 =     (3/2) e / (1 - e) + K_zeta / (I Omega^2).
"""

from __future__ import annotations

import math

__all__ = ["rigid_blade_inertia", "rigid_blade_nu"]


def rigid_blade_inertia(m: float, R: float, e: float) -> tuple[float, float]:
    """First and second mass moments about the hinge of a uniform rigid blade.

    Parameters
    ----------
    m : float
        Mass per unit length (kg/m).
    R : float
        Rotor radius (m).
    e : float
        Hinge offset as a fraction of R, 0 <= e < 1.

    Returns
    -------
    S : float
        ``m (1 - e)^2 R^2 / 2`` (kg m).
    I : float
        ``m (1 - e)^3 R^3 / 3`` (kg m^2).
    """
    if not 0.0 <= e < 1.0:
        raise ValueError("hinge offset e must satisfy 0 <= e < 1")
    ell = (1.0 - e) * R
    return m * ell**2 / 2.0, m * ell**3 / 3.0


def rigid_blade_nu(
    e: float,
    Omega: float = 1.0,
    m: float = 1.0,
    R: float = 1.0,
    K_beta: float = 0.0,
    K_zeta: float = 0.0,
) -> tuple[float, float]:
    """Rotating flap and lag frequencies of a rigid articulated uniform blade, per rev.

    Parameters
    ----------
    e : float
        Hinge offset / R.
    Omega : float
        Rotor speed (rad/s), > 0.
    m, R : float
        Mass per length (kg/m) and radius (m); only needed with hinge springs.
    K_beta, K_zeta : float
        Flap and lag hinge springs (N m / rad).

    Returns
    -------
    nu_beta, nu_zeta : float
        ``omega / Omega`` (dimensionless).
    """
    if Omega <= 0.0:
        raise ValueError("Omega must be > 0")
    S, I_h = rigid_blade_inertia(m, R, e)
    cf = e * R * S / I_h  # = 1.5 e / (1 - e)
    nu_b = math.sqrt(1.0 + cf + K_beta / (I_h * Omega**2))
    nu_z = math.sqrt(cf + K_zeta / (I_h * Omega**2))
    return nu_b, nu_z
