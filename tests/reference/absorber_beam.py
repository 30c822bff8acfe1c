"""Exact steady harmonic response of a cantilever with a point absorber (paper Section III).

Pure numpy/scipy; nothing here imports the project's solver. Reference for the paper's
nonrotating experiment (Figs. 8-16): a uniform Euler-Bernoulli cantilever (lag bending, EI, m,
length L) carries a mass-spring-damper absorber at station ``x_a`` and is driven by a tip force
``F0 sin(2 pi f t)`` in the lag direction.

Derivation
----------
Complex notation ``q(t) = Re(Q e^{i w t})``; the real force ``F0 sin(w t)`` is
``Re(-i F0 e^{i w t})``. Amplitudes (moduli) do not depend on this phase; complex values
returned here are for the forcing phasor ``F0`` (i.e. ``F0 cos w t``); multiply by ``-i`` for
the sine phase.

*Absorber.* Mass ``m_a`` with displacement ``v(x_a) + y`` (y: stroke, relative to the blade),
spring ``k_a = m_a (2 pi f_a)^2`` and damper ``c_a = 2 zeta_a sqrt(k_a m_a)`` between mass and
blade: ``m_a (v_a'' + y'') + c_a y' + k_a y = 0``, so

    Y = w^2 m_a V_a / d,    d = k_a - w^2 m_a + i w c_a,

and the force the absorber applies to the blade is ``P = (k_a + i w c_a) Y = -Z V_a`` with the
point impedance ``Z(w) = -w^2 m_a (k_a + i w c_a) / d`` (-> ``-w^2 m_a``, a rigid point mass, as
``k_a`` -> inf).

*Beam Green's function.* ``G(x, s)`` is the displacement at x for a unit harmonic force at s:
``EI* G'''' - m* w^2 G = delta(x - s)``, ``G(0) = G'(0) = 0``, ``G''(L) = G'''(L) = 0``. With
``p = beta^4 = m* w^2 / EI*`` define the functions (all power series in ``p x^4`` with positive
coefficients for real p, hence no cancellation near w = 0):

    c_j(x) = x^j sum_k (p x^4)^k / (4k + j)!,   j = 0..3,
    c_j' = c_{j-1} (j >= 1),  c_0' = p c_3,     c_0(0) = 1, c_1(0) = c_2(0) = c_3(0) = 0,

which are the Krylov-Duncan functions ``K_{j+1}(beta x) / beta^j``
(``c_2 = (cosh - cos)(beta x) / (2 beta^2)``, ``c_3 = (sinh - sin)(beta x) / (2 beta^3)``; the
closed forms are used for ``|beta x| > 4``). ``c_2``, ``c_3`` satisfy the clamp, and
``H(x - s) c_3(x - s) / EI*`` carries the point-force jump ``[EI* G''']_s = 1`` with ``G, G',
G''`` continuous. So

    G(x, s) = A c_2(x) + B c_3(x) + H(x - s) c_3(x - s) / EI*,

and the free-end conditions at ``z = L - s`` give the 2x2 system

    A c_0(L) + B c_1(L)   = -c_1(z) / EI*,
    A p c_3(L) + B c_0(L) = -c_0(z) / EI*.

A tip force is the limit s -> L (z = 0): ``EI* G'''(L-) = -1``, the usual shear condition. The
root curvature is ``G''(0, s) = A`` (c_2'' = c_0, c_3''(0) = 0). At p = 0 this reduces to the
static ``G = s x^2 / (2 EI) - x^3 / (6 EI) + H (x - s)^3 / (6 EI)``, so ``EI G''(0, L) = L``.

*Coupled response.* Superposing the tip force and the absorber force,
``V(x) = F0 G(x, L) + P G(x, x_a)``. Writing ``P`` through ``V_a = V(x_a)`` and solving,

    D = d - w^2 m_a (k_a + i w c_a) G(x_a, x_a)
    V_a = F0 G(x_a, L) d / D,     Y = w^2 m_a F0 G(x_a, L) / D,     P = (k_a + i w c_a) Y,
    V(x) = F0 G(x, L) + P G(x, x_a),   root moment M_0 = EI V''(0).

This form stays finite at the Frahm condition (``c_a = 0``, ``k_a = w^2 m_a``: d = 0, then
``V_a = 0`` and ``P = -F0 G(x_a, L) / G(x_a, x_a)``, i.e. ``P = -F0`` for a tip absorber).

*Structural damping.* (a) ``"modal"``: the paper applies "1 % critical structural damping for
the first and second lagwise modes". Here the damping operator is defined on the modes of the
bare blade, ``C = sum_{n in D} 2 zeta_n w_n (m phi_n)(m phi_n)^T`` with mass-normalized analytic
modes ``phi_n`` (``int m phi_n^2 = 1``), a property of the blade that does not change when the
absorber is added. Only the modes in D are damped; in the modal expansion of the undamped
Green's function ``G_0 = sum phi_n(x) phi_n(s) / (w_n^2 - w^2)`` the damped operator replaces
exactly those terms, so

    G = G_0 + sum_{n in D} phi_n(x) phi_n(s) [1 / (w_n^2 - w^2 + 2 i zeta_n w_n w)
                                              - 1 / (w_n^2 - w^2)],

exact (no truncation): the closed-form G_0 carries all undamped modes and the correction only
the finitely many damped ones. The bracket ``G_0 - sum_D phi phi / (w_n^2 - w^2)`` is analytic
at ``w_n``; within 1e-3 (relative, in w^2) of a damped pole it is evaluated by interpolation
from nearby frequencies to avoid the cancellation of two infinities (verified in the tests
against a 200-mode brute-force modal sum plus static residual). Note for the FE comparison: a
Rayleigh matrix ``a M + b K`` tuned to 1 % on modes 1 and 2 damps all other modes too; use the
"rayleigh" option for that.
(b) ``"rayleigh"``: ``c = a m + b EI d^4/dx^4`` is exact in the closed form through
``EI* = EI (1 + i w b)``, ``m* = m (1 - i a / w)``, i.e. ``p = m (w^2 - i w a) / (EI (1 + i w b))``
(modal ratios ``zeta_n = a / (2 w_n) + b w_n / 2``). The returned root moment is always the
elastic moment ``EI V''(0)`` (what the paper extracts from the elastic energy, Sec. II-G).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import factorial

import numpy as np

from tests.reference.beam_closed_form import (
    TABLE1,
    cantilever_bending_frequencies,
    cantilever_mode_mass_normalized,
)

__all__ = [
    "Absorber",
    "AbsorberResponse",
    "Beam",
    "absorber_response",
    "green",
    "green_root_curvature",
    "krylov_c",
    "moment_ratio",
    "paper_section3_summary",
    "table1_lag_beam",
]


@dataclass(frozen=True)
class Beam:
    """Uniform cantilever and its structural damping.

    Attributes
    ----------
    EI : float
        Bending stiffness (N m^2).
    m : float
        Mass per unit length (kg/m).
    L : float
        Length (m).
    damping : str
        "none", "modal" (``zeta`` on the 1-based ``modes`` of the bare beam) or "rayleigh"
        (``c = a m + b EI d^4``, coefficients ``rayleigh = (a [1/s], b [s])``).
    modes : tuple of int
        Damped modes for "modal".
    zeta : tuple of float
        Their critical damping ratios.
    rayleigh : tuple of float
        ``(a, b)`` for "rayleigh".
    """

    EI: float
    m: float
    L: float
    damping: str = "none"
    modes: tuple[int, ...] = ()
    zeta: tuple[float, ...] = ()
    rayleigh: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.damping not in ("none", "modal", "rayleigh"):
            raise ValueError("damping must be 'none', 'modal' or 'rayleigh'")
        if self.damping == "modal" and len(self.modes) != len(self.zeta):
            raise ValueError("modes and zeta must have the same length")


@dataclass(frozen=True)
class Absorber:
    """Point mass-spring-damper absorber.

    Attributes
    ----------
    m_a : float
        Mass (kg).
    f_a : float
        Natural frequency ``sqrt(k_a / m_a) / (2 pi)`` (Hz).
    zeta_a : float
        Damping ratio, ``c_a = 2 zeta_a sqrt(k_a m_a)``.
    x_a : float
        Span station (m).
    """

    m_a: float
    f_a: float
    zeta_a: float
    x_a: float

    @property
    def k_a(self) -> float:
        """Spring stiffness (N/m)."""
        return self.m_a * (2.0 * math.pi * self.f_a) ** 2

    @property
    def c_a(self) -> float:
        """Damper coefficient (N s/m)."""
        return 2.0 * self.zeta_a * math.sqrt(self.k_a * self.m_a)


@dataclass(frozen=True)
class AbsorberResponse:
    """Complex steady amplitudes for the force phasor F0 (see module docstring).

    Attributes
    ----------
    v_a, v_tip : complex
        Beam lag displacement at ``x_a`` and at the tip (m).
    stroke : complex
        Absorber displacement relative to the blade (m).
    force : complex
        Force of the absorber on the blade (N).
    root_moment : complex
        Elastic root bending moment ``EI v''(0)`` (N m).
    """

    v_a: complex
    v_tip: complex
    stroke: complex
    force: complex
    root_moment: complex

    @property
    def stroke_p2p(self) -> float:
        """Peak-to-peak stroke ``2 |Y|`` (m)."""
        return 2.0 * abs(self.stroke)

    @property
    def root_moment_amp(self) -> float:
        """Root moment amplitude ``|M_0|`` (N m)."""
        return abs(self.root_moment)


def table1_lag_beam(zeta: float = 0.01, modes: tuple[int, ...] = (1, 2)) -> Beam:
    """Paper's Table 1 blade in lag (EI_lag = 1.848e6 N m^2), modal damping on ``modes``."""
    return Beam(
        EI=TABLE1["EI_lag"],
        m=TABLE1["m"],
        L=TABLE1["L"],
        damping="modal" if zeta > 0 else "none",
        modes=modes if zeta > 0 else (),
        zeta=tuple(zeta for _ in modes) if zeta > 0 else (),
    )


_NSER = 40  # series terms for |beta x| <= 4: (4^4)^40 / 160! ~ 1e-188


def krylov_c(p: complex, x: np.ndarray) -> np.ndarray:
    """Functions ``c_0..c_3`` of the module docstring.

    Parameters
    ----------
    p : complex
        ``beta^4`` (m^-4).
    x : array_like, shape (k,)
        Stations, >= 0 (m).

    Returns
    -------
    ndarray, shape (4, k), complex
        ``c_j(x)`` in m^j.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    out = np.empty((4, x.size), dtype=complex)
    u4 = p * x**4
    small = np.abs(u4) <= 256.0  # |beta x| <= 4
    if np.any(small):
        xs, us = x[small], u4[small]
        for j in range(4):
            acc = np.zeros(xs.size, dtype=complex)
            term = np.ones(xs.size, dtype=complex)
            for k in range(_NSER):
                acc += term / factorial(4 * k + j)
                term = term * us
            out[j, small] = xs**j * acc
    if np.any(~small):
        beta = complex(p) ** 0.25
        u = beta * x[~small]
        ch, sh, co, si = np.cosh(u), np.sinh(u), np.cos(u), np.sin(u)
        out[0, ~small] = (ch + co) / 2.0
        out[1, ~small] = (sh + si) / (2.0 * beta)
        out[2, ~small] = (ch - co) / (2.0 * beta**2)
        out[3, ~small] = (sh - si) / (2.0 * beta**3)
    return out


def _p_and_EI(beam: Beam, w: float) -> tuple[complex, complex]:
    """``p = beta^4`` (m^-4) and ``EI*`` (N m^2) of the closed-form operator."""
    if beam.damping == "rayleigh":
        a, b = beam.rayleigh
        EIs = beam.EI * (1.0 + 1j * w * b)
        return beam.m * (w * w - 1j * w * a) / EIs, EIs
    return complex(beam.m * w * w / beam.EI), complex(beam.EI)


def _green_closed(beam: Beam, w: float, x: np.ndarray, s: float) -> tuple[np.ndarray, complex]:
    """Closed-form G(x, s) (no modal correction) and its root curvature A."""
    p, EIs = _p_and_EI(beam, w)
    L = beam.L
    z = L - s
    cL = krylov_c(p, np.array([L]))[:, 0]
    cz = krylov_c(p, np.array([z]))[:, 0]
    M = np.array([[cL[0], cL[1]], [p * cL[3], cL[0]]])
    rhs = -np.array([cz[1], cz[0]]) / EIs
    A, B = np.linalg.solve(M, rhs)
    x = np.atleast_1d(np.asarray(x, dtype=float))
    cx = krylov_c(p, x)
    G = A * cx[2] + B * cx[3]
    right = x > s
    if np.any(right):
        G[right] += krylov_c(p, x[right] - s)[3] / EIs
    return G, complex(A)


def _modal_terms(
    beam: Beam, w: float, x: np.ndarray, s: float, damped: bool
) -> tuple[np.ndarray, complex]:
    """Sum over the damped modes D of ``phi_n(x) phi_n(s) / den_n`` and of its root curvature.

    ``den_n = w_n^2 - w^2 + 2 i zeta_n w_n w`` if ``damped`` else ``w_n^2 - w^2``.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    g = np.zeros(x.size, dtype=complex)
    a = 0j
    wn_all = cantilever_bending_frequencies(beam.EI, beam.m, beam.L, max(beam.modes))
    for n, zn in zip(beam.modes, beam.zeta, strict=True):
        wn = wn_all[n - 1]
        den = wn * wn - w * w + (2j * zn * wn * w if damped else 0.0)
        phs = cantilever_mode_mass_normalized(n, np.array([s]), beam.L, beam.m)[0]
        g += cantilever_mode_mass_normalized(n, x, beam.L, beam.m) * phs / den
        d2 = cantilever_mode_mass_normalized(n, np.array([0.0]), beam.L, beam.m, 2)[0]
        a += d2 * phs / den
    return g, a


_POLE_WINDOW = 1e-3  # relative distance in w^2 to a damped mode's pole that triggers interpolation


def _regular_part(beam: Beam, w: float, x: np.ndarray, s: float) -> tuple[np.ndarray, complex]:
    """Undamped closed form minus the undamped terms of the damped modes (analytic at w_n).

    Near a damped mode's pole (``|w^2 / w_n^2 - 1| < 1e-3``) the difference of two large
    numbers is replaced by the cubic Lagrange interpolant in ``w^2`` through the nodes
    ``w_n^2 (1 + k h)``, k = -2, -1, 1, 2, h = 2e-3 (the function is analytic there; interpolation
    error ~ (h w_n^2 / gap)^4 < 1e-11, cancellation error ~ eps / h ~ 1e-13).
    """

    def direct(wv: float) -> tuple[np.ndarray, complex]:
        G0, A0 = _green_closed(beam, wv, x, s)
        gm, am = _modal_terms(beam, wv, x, s, damped=False)
        return G0 - gm, A0 - am

    wn_all = cantilever_bending_frequencies(beam.EI, beam.m, beam.L, max(beam.modes))
    for n in beam.modes:
        p_n = wn_all[n - 1] ** 2
        t = (w * w / p_n - 1.0) / 2e-3  # position in units of h around the pole
        if abs(t) * 2e-3 < _POLE_WINDOW:
            nodes = np.array([-2.0, -1.0, 1.0, 2.0])
            vals = [direct(math.sqrt(p_n * (1.0 + 2e-3 * k))) for k in nodes]
            G = np.zeros_like(vals[0][0])
            A = 0j
            for i, ki in enumerate(nodes):
                li = np.prod([(t - kj) / (ki - kj) for kj in nodes if kj != ki])
                G = G + li * vals[i][0]
                A += li * vals[i][1]
            return G, A
    return direct(w)


def _green_full(beam: Beam, w: float, x: np.ndarray, s: float) -> tuple[np.ndarray, complex]:
    """G(x, s) and G''(0, s) of the damped beam."""
    if beam.damping != "modal" or not beam.modes:
        return _green_closed(beam, w, x, s)
    G_r, A_r = _regular_part(beam, w, x, s)
    g_d, a_d = _modal_terms(beam, w, x, s, damped=True)
    return G_r + g_d, A_r + a_d


def green(beam: Beam, f: float, x: np.ndarray, s: float) -> np.ndarray:
    """Dynamic Green's function G(x, s) of the damped cantilever (m/N).

    Parameters
    ----------
    beam : Beam
    f : float
        Forcing frequency (Hz), >= 0; must not coincide with an undamped frequency of an
        undamped mode (G is infinite there).
    x : array_like, shape (k,)
        Response stations in [0, L] (m).
    s : float
        Force station in (0, L] (m).

    Returns
    -------
    ndarray, shape (k,), complex
    """
    if not 0.0 < s <= beam.L:
        raise ValueError("force station must lie in (0, L]")
    w = 2.0 * math.pi * f
    return _green_full(beam, w, x, s)[0]


def green_root_curvature(beam: Beam, f: float, s: float) -> complex:
    """``G''(0, s)`` (1/(N m)); the root moment per unit force is ``EI G''(0, s)``."""
    if not 0.0 < s <= beam.L:
        raise ValueError("force station must lie in (0, L]")
    w = 2.0 * math.pi * f
    return complex(_green_full(beam, w, np.array([0.0]), s)[1])


def absorber_response(
    beam: Beam, absorber: Absorber | None, F0: float, f: float
) -> AbsorberResponse:
    """Steady response to a tip force of amplitude F0 at f Hz, with an optional absorber.

    Parameters
    ----------
    beam : Beam
    absorber : Absorber or None
        None (or ``m_a = 0``) gives the bare beam.
    F0 : float
        Tip force amplitude (N).
    f : float
        Forcing frequency (Hz).

    Returns
    -------
    AbsorberResponse
        Complex amplitudes for the force phasor F0.
    """
    L = beam.L
    w = 2.0 * math.pi * f
    G_tip = green(beam, f, np.array([L]), L)[0]
    M_tip_unit = beam.EI * green_root_curvature(beam, f, L)
    if absorber is None or absorber.m_a == 0.0:
        return AbsorberResponse(0j, F0 * G_tip, 0j, 0j, F0 * M_tip_unit)
    xa = absorber.x_a
    if not 0.0 < xa <= L:
        raise ValueError("absorber station must lie in (0, L]")
    m_a, k_a, c_a = absorber.m_a, absorber.k_a, absorber.c_a
    G_aL = green(beam, f, np.array([xa]), L)[0]
    G_aa, G_ta = green(beam, f, np.array([xa, L]), xa)
    d = k_a - w * w * m_a + 1j * w * c_a
    kc = k_a + 1j * w * c_a
    D = d - w * w * m_a * kc * G_aa
    Y = w * w * m_a * F0 * G_aL / D
    P = kc * Y
    v_a = F0 * G_aL * d / D
    v_tip = F0 * G_tip + P * G_ta
    M0 = F0 * M_tip_unit + P * beam.EI * green_root_curvature(beam, f, xa)
    return AbsorberResponse(complex(v_a), complex(v_tip), complex(Y), complex(P), complex(M0))


def moment_ratio(beam: Beam, absorber: Absorber, F0: float, f: float) -> float:
    """``|M_0(with absorber)| / |M_0(bare beam)|`` (dimensionless), same structural damping."""
    with_a = absorber_response(beam, absorber, F0, f).root_moment_amp
    bare = absorber_response(beam, None, F0, f).root_moment_amp
    return with_a / bare


def paper_section3_summary(F0: float = 1000.0, f: float = 5.0) -> dict[str, object]:
    """Reference numbers for the paper's Sec. III cases (Table 1 blade, 1 % on lag modes 1-2).

    Returns
    -------
    dict
        ``bare_root_moment`` (N m amplitude), ``bare_tip`` (m amplitude); for ``"6kg"`` and
        ``"10kg"`` (tip absorber, f_a = 5 Hz, zeta_a = 0.1): ``stroke_p2p`` (m),
        ``abs_p2p`` (absorber absolute displacement, m), ``tip_amp`` (m), ``root_moment``
        (N m amplitude), ``ratio``; ``"sweep_fa"``: list of (f_a Hz, ratio, stroke_p2p m) for
        10 kg, zeta_a 0.1, f_a = 3.0, 3.5, ..., 8.0 Hz (paper Fig. 9).
    """
    beam = table1_lag_beam()
    bare = absorber_response(beam, None, F0, f)
    out: dict[str, object] = {
        "bare_root_moment": bare.root_moment_amp,
        "bare_tip": abs(bare.v_tip),
    }
    for m_a in (6.0, 10.0):
        r = absorber_response(beam, Absorber(m_a, 5.0, 0.1, beam.L), F0, f)
        out[f"{m_a:.0f}kg"] = dict(
            stroke_p2p=r.stroke_p2p,
            abs_p2p=2.0 * abs(r.v_a + r.stroke),
            tip_amp=abs(r.v_tip),
            root_moment=r.root_moment_amp,
            ratio=r.root_moment_amp / bare.root_moment_amp,
        )
    sweep = []
    for fa in np.arange(3.0, 8.0 + 1e-9, 0.5):
        r = absorber_response(beam, Absorber(10.0, float(fa), 0.1, beam.L), F0, f)
        sweep.append((float(fa), r.root_moment_amp / bare.root_moment_amp, r.stroke_p2p))
    out["sweep_fa"] = sweep
    return out
