"""Tests of the independent references themselves (published numbers and limiting cases).

Nothing here imports the project's solver. Every tolerance is stated with its reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from numpy.polynomial.legendre import leggauss

from tests.reference import absorber_beam as ab
from tests.reference import beam_closed_form as bc
from tests.reference import rigid_blade as rb
from tests.reference import rotating_beam as rot

TWO_PI = 2.0 * math.pi


def _gauss(a: float, b: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


# --------------------------------------------------------------------------------------------
# beam_closed_form
# --------------------------------------------------------------------------------------------


def test_cantilever_roots_published_and_characteristic_equation():
    # Blevins, "Formulas for Natural Frequency and Mode Shape" (1979), Table 8-1, clamped-free:
    # 1.87510407, 4.69409113, 7.85475744, 10.9955407, 14.1371684 (9 significant digits).
    published = np.array([1.87510407, 4.69409113, 7.85475744, 10.9955407, 14.1371684])
    z = bc.cantilever_beta_L(40)
    assert np.allclose(z[:5], published, rtol=0, atol=1e-7)  # half a unit of the 8th decimal
    # Residual of 1 + cos z cosh z relative to its scale cosh z: machine precision.
    # brentq stops within ~4 eps z, and |d/dz| ~ 1, so the residual is a few eps * z.
    res = np.abs(1.0 + np.cos(z) * np.cosh(z)) / np.cosh(z)
    assert np.all(res < 8 * np.finfo(float).eps * z)
    # Asymptote (2n - 1) pi / 2 with error ~ 2 e^-z (exact to double precision for n >= 12).
    n = np.arange(1, 41)
    asym = (2 * n - 1) * math.pi / 2
    assert np.allclose(z[11:], asym[11:], rtol=1e-15, atol=4e-15)


def test_table1_frequencies_against_printed_values():
    # Closed form for the paper's Table 1 blade, checked to half a unit of the digit printed in
    # the task brief: 1F 2.128, 2F 13.34, 1L 6.682, 2L 41.88, 1T 23.80 Hz.
    f = bc.table1_frequencies_hz()
    assert abs(f["1F"] - 2.128) <= 0.0005
    assert abs(f["2F"] - 13.34) <= 0.005
    assert abs(f["1L"] - 6.682) <= 0.0005
    assert abs(f["2L"] - 41.88) <= 0.005
    assert abs(f["1T"] - 23.80) <= 0.005
    # Paper Table 2: lag and torsion agree within 0.3 % (41.8 vs 41.88 is the largest gap).
    assert abs(f["1L"] / 6.68 - 1) < 3e-3
    assert abs(f["2L"] / 41.8 - 1) < 3e-3
    assert abs(f["1T"] / 23.8 - 1) < 3e-3
    # Documented discrepancy: the paper prints 1F = 2.22 Hz and 2F = 13.2 Hz, which the Table 1
    # flap stiffness does not give (4.2 % and 1.1 % off). Kept as a test so that a change of
    # data is noticed.
    assert f["1F"] / 2.22 - 1 < -0.04
    assert abs(f["2F"] / 13.2 - 1) > 0.01


def test_modes_orthonormal_bc_and_ode():
    L, m, EI = 6.0, 10.0, 1.848e6
    xq, wq = _gauss(0.0, L, 600)
    nmax = 25
    phi = np.array([bc.cantilever_mode_mass_normalized(n, xq, L, m) for n in range(1, nmax + 1)])
    d2 = np.array([bc.cantilever_mode_mass_normalized(n, xq, L, m, 2) for n in range(1, nmax + 1)])
    Mmat = (phi * m * wq) @ phi.T
    Kmat = (d2 * EI * wq) @ d2.T
    wn = bc.cantilever_bending_frequencies(EI, m, L, nmax)
    # Gauss-Legendre with 600 points is exact to ~1e-13 for these smooth modes.
    assert np.allclose(Mmat, np.eye(nmax), atol=1e-12)
    assert np.allclose(Kmat / np.outer(wn, wn), np.eye(nmax), atol=1e-11)
    for n in (1, 2, 7, 60, 150):
        zn = bc.cantilever_beta_L(n)[-1]
        b4 = (zn / L) ** 4
        x = np.linspace(0, L, 13)
        P = [bc.cantilever_mode_shape(n, x, L, k) for k in range(5)]
        # ODE Phi'''' = beta^4 Phi, relative to the size of beta^4 (|Phi| <= 2).
        assert np.max(np.abs(P[4] - b4 * P[0])) <= 1e-12 * b4 * max(n, 1) ** 0.5
        scale = [1.0, zn / L, (zn / L) ** 2, (zn / L) ** 3]
        assert abs(P[0][0]) < 1e-14 and abs(P[1][0]) < 1e-14 * scale[1]
        assert abs(P[2][-1]) < 1e-12 * scale[2] and abs(P[3][-1]) < 1e-11 * scale[3]
        assert abs(abs(P[0][-1]) - 2.0) < 1e-12


def test_mode_derivatives_by_finite_differences():
    L = 6.0
    x = np.linspace(0.3, 5.7, 7)
    h = 1e-5
    for n in (1, 3, 9):
        for k in range(4):
            fd = (
                bc.cantilever_mode_shape(n, x + h, L, k) - bc.cantilever_mode_shape(n, x - h, L, k)
            ) / (2 * h)
            ex = bc.cantilever_mode_shape(n, x, L, k + 1)
            sc = (bc.cantilever_beta_L(n)[-1] / L) ** (k + 1)
            # Central difference error ~ h^2 beta^3 / 6 relative: < 1e-7 here.
            assert np.max(np.abs(fd - ex)) < 1e-7 * sc * 2


def test_tip_mass_roots_limits_and_published():
    # alpha = 0 recovers the plain cantilever to brentq precision.
    assert np.allclose(bc.cantilever_tip_mass_beta_L(5, 0.0), bc.cantilever_beta_L(5), rtol=1e-14)
    # Blevins Table 8-? (cantilever with tip mass, M/(mL) = 1): lambda_1 = 1.2479 (5 digits).
    assert abs(bc.cantilever_tip_mass_beta_L(1, 1.0)[0] - 1.2479) < 5e-5
    # Large tip mass: Rayleigh/lumped limit omega^2 = 3 EI / (L^3 (M + 33/140 m L)), which is
    # accurate to ~1e-4 relative for alpha = 100.
    z = bc.cantilever_tip_mass_beta_L(1, 100.0)[0]
    assert abs(z**4 / (3.0 / (100.0 + 33.0 / 140.0)) - 1) < 1e-4


def test_torsion_and_axial_modes_satisfy_ode_and_bc():
    GJ, Ip, L = 8.157e4, 0.25, 6.0
    w = bc.torsion_frequencies(GJ, Ip, L, 4)
    x = np.linspace(0, L, 11)
    for n in range(1, 5):
        p0 = bc.torsion_mode_shape(n, x, L)
        p1 = bc.torsion_mode_shape(n, x, L, 1)
        p2 = bc.torsion_mode_shape(n, x, L, 2)
        k = (2 * n - 1) * math.pi / (2 * L)
        assert np.allclose(GJ * p2 + Ip * w[n - 1] ** 2 * p0, 0.0, atol=1e-9 * GJ * k**2)
        assert abs(p0[0]) < 1e-15 and abs(p1[-1]) < 1e-14 * k
    assert np.allclose(
        bc.axial_frequencies(1e8, 10.0, L, 2), bc.torsion_frequencies(1e8, 10.0, L, 2)
    )


# --------------------------------------------------------------------------------------------
# rotating_beam
# --------------------------------------------------------------------------------------------

# Wright, Smith, Thresher & Wang (1982), J. Appl. Mech. 49:197-202, Table 1 (uniform rotating
# cantilever, mu = omega / sqrt(EI/(m L^4)) for lambda = 0..12), as reproduced in Bir (2010),
# "Verification of BModes", NREL/CP-500-47953, Table 1.
WRIGHT = {
    0: (3.5160, 22.0345, 61.6972),
    1: (3.6816, 22.1810, 61.8418),
    2: (4.1373, 22.6149, 62.2721),
    3: (4.7973, 23.3203, 62.9850),
    4: (5.5850, 24.2734, 63.9668),
    5: (6.4495, 25.4461, 65.2050),
    6: (7.3604, 26.8091, 66.6840),
    7: (8.2996, 28.3341, 68.3860),
    8: (9.2568, 29.9954, 70.2930),
    9: (10.2257, 31.7705, 72.3867),
    10: (11.2023, 33.6404, 74.6493),
    11: (12.1843, 35.5890, 77.0638),
    12: (13.1702, 37.6031, 79.6145),
}


# Entries where the independent computation (Frobenius in 30 digits and Chebyshev collocation,
# agreeing to 1e-12) differs from the printed value by more than half a unit of the 4th decimal:
# (lambda, mode): computed value. All three are within 2e-5 relative, well inside the 1e-4
# relative criterion; they look like last-digit slips in the table (62.2721 vs 62.2732 is a
# transposition-like 1.1e-3 gap).
WRIGHT_OFF = {(2, 3): 62.273184, (4, 2): 24.273349, (6, 3): 66.683914}


@pytest.mark.parametrize("lam", sorted(WRIGHT))
def test_wright_table(lam):
    mu = rot.chebyshev_flap_mu(float(lam), 3)
    table = np.array(WRIGHT[lam])
    # Brief's criterion: 1e-4 relative for every entry.
    assert np.all(np.abs(mu / table - 1) < 1e-4), mu
    for k in range(3):
        if (lam, k + 1) in WRIGHT_OFF:
            # Documented disagreement: our value reproduced to 1e-6, gap below 2e-5 relative.
            assert abs(mu[k] - WRIGHT_OFF[(lam, k + 1)]) < 1e-6
            assert 0.5e-4 < abs(mu[k] - table[k]) < 2e-5 * table[k]
        else:
            # Published to 4 decimals: half a unit of the last digit (+ 1e-9 slack).
            assert abs(mu[k] - table[k]) <= 0.5e-4 + 1e-9, (k, mu[k])


@pytest.mark.parametrize(
    "lam,tip,hub",
    [
        (0.0, 0.0, 0.0),
        (4.0, 0.0, 0.0),
        (12.0, 0.0, 0.0),
        (3.0, 0.5, 0.0),
        (6.0, 0.0, 0.4),
        (10.0, 0.3, 0.2),
    ],
)
def test_frobenius_and_chebyshev_agree(lam, tip, hub):
    # Two independent methods (power series in 30-digit arithmetic vs spectral collocation):
    # required 1e-8 relative by the brief; both are accurate to ~1e-12.
    a = rot.frobenius_flap_mu(lam, 4, tip, hub)
    b = rot.chebyshev_flap_mu(lam, 4, tip, hub)
    assert np.allclose(a, b, rtol=1e-10, atol=0)


def test_double_precision_frobenius_is_close():
    # Without the multiprecision polish the alternating series loses ~1e-10 at lambda = 12.
    a = rot.frobenius_flap_mu(12.0, 3, 0.5, 0.3, precise=False)
    b = rot.chebyshev_flap_mu(12.0, 3, 0.5, 0.3)
    assert np.allclose(a, b, rtol=1e-9)


def test_nonrotating_limits():
    z = bc.cantilever_beta_L(4)
    assert np.allclose(rot.chebyshev_flap_mu(0.0, 4), z**2, rtol=1e-12)
    zt = bc.cantilever_tip_mass_beta_L(4, 0.7)
    assert np.allclose(rot.frobenius_flap_mu(0.0, 4, 0.7), zt**2, rtol=1e-12)
    assert np.allclose(rot.chebyshev_flap_mu(0.0, 4, 0.7), zt**2, rtol=1e-11)


def test_southwell_slope_at_zero_speed():
    # Hellmann-Feynman: d(mu_n^2)/d(lambda^2) at 0 = int tau Phi_n'^2 dxi / int Phi_n^2 dxi,
    # computed by quadrature from the closed-form modes (tension with hub offset d).
    d = 0.25
    xq, wq = _gauss(0.0, 1.0, 200)
    tau = (1 - xq**2) / 2 + d * (1 - xq)
    eps = 0.01
    m0 = rot.chebyshev_flap_mu(0.0, 3, 0.0, d) ** 2
    m1 = rot.chebyshev_flap_mu(eps, 3, 0.0, d) ** 2
    m2 = rot.chebyshev_flap_mu(2 * eps, 3, 0.0, d) ** 2
    # Richardson: 2 D(eps) - D(2 eps) removes the O(lambda^2) term of the difference quotient;
    # left: O(lambda^4) (measured 2e-6 at eps = 0.03, so ~2e-8 here) and roundoff
    # 1e-13 mu^2 / (K eps^2) ~ 1e-8.
    fd = 2 * (m1 - m0) / eps**2 - (m2 - m0) / (4 * eps**2)
    for n in (1, 2, 3):
        p1 = bc.cantilever_mode_shape(n, xq, 1.0, 1)
        p0 = bc.cantilever_mode_shape(n, xq, 1.0, 0)
        slope = np.sum(wq * tau * p1**2) / np.sum(wq * p0**2)
        assert abs(fd[n - 1] / slope - 1) < 1e-6
    # Classic Southwell coefficient of the uniform cantilever, no hub: 1.193 (mode 1).
    p1 = bc.cantilever_mode_shape(1, xq, 1.0, 1)
    assert abs(np.sum(wq * (1 - xq**2) / 2 * p1**2) - 1.193) < 5e-4


def _ritz(lam: float, tip: float, hub: float, lag: bool, nmodes: int = 80) -> np.ndarray:
    """Assumed-modes (Rayleigh-Ritz) twin with nonrotating cantilever modes, nondimensional."""
    xq, wq = _gauss(0.0, 1.0, 800)
    tau = (1 - xq**2) / 2 + hub * (1 - xq) + tip * (1 + hub)
    P0 = np.array([bc.cantilever_mode_shape(n, xq, 1.0) for n in range(1, nmodes + 1)])
    P1 = np.array([bc.cantilever_mode_shape(n, xq, 1.0, 1) for n in range(1, nmodes + 1)])
    P2 = np.array([bc.cantilever_mode_shape(n, xq, 1.0, 2) for n in range(1, nmodes + 1)])
    tipv = np.array(
        [bc.cantilever_mode_shape(n, np.array([1.0]), 1.0)[0] for n in range(1, nmodes + 1)]
    )
    K = (P2 * wq) @ P2.T + lam**2 * (P1 * wq * tau) @ P1.T
    M = (P0 * wq) @ P0.T + tip * np.outer(tipv, tipv)
    if lag:
        K -= lam**2 * M
    ev = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    return np.sqrt(ev)


@pytest.mark.parametrize("lag", [False, True])
def test_ritz_twin_flap_and_lag(lag):
    # Third, independent method (assumed modes): converges from above like n^-3 for the
    # tip-mass natural shear condition (measured: 40 modes 5.6e-6, 80 modes 6.9e-7 on mode 3).
    # The upper-bound check allows 1e-7 for quadrature/roundoff noise.
    lam, tip, hub = 7.0, 0.3, 0.15
    ritz = _ritz(lam, tip, hub, lag)[:3]
    ref = (rot.rotating_lag_mu if lag else rot.rotating_flap_mu)(lam, 3, tip, hub, "chebyshev")
    assert np.all(ritz >= ref * (1 - 1e-7))
    assert np.allclose(ritz, ref, rtol=2e-6)


def test_dimensional_wrapper_and_lag_softening():
    EI, m, L, Om = 1.848e6, 10.0, 6.0, 30.0
    wf = rot.rotating_beam_frequencies(EI, m, L, Om, 3, "flap", 6.0, 0.5, "chebyshev")
    wl = rot.rotating_beam_frequencies(EI, m, L, Om, 3, "lag", 6.0, 0.5, "chebyshev")
    assert np.allclose(wl**2, wf**2 - Om**2, rtol=1e-12)
    sc = math.sqrt(EI / (m * L**4))
    ref = rot.chebyshev_flap_mu(Om / sc, 3, 6.0 / 60.0, 0.5 / 6.0) * sc
    assert np.allclose(wf, ref, rtol=1e-10)
    w0 = rot.rotating_beam_frequencies(EI, m, L, 0.0, 2, method="chebyshev")
    assert np.allclose(w0, bc.cantilever_bending_frequencies(EI, m, L, 2), rtol=1e-12)


# --------------------------------------------------------------------------------------------
# absorber_beam
# --------------------------------------------------------------------------------------------

BEAM0 = ab.table1_lag_beam(zeta=0.0)
BEAM = ab.table1_lag_beam(zeta=0.01)
NMODES = 200


def _modal_green(beam, f, x, s, deriv=0, zeta_of_n=None, rayleigh=None):
    """Brute-force modal sum over NMODES modes + static residual (slow twin).

    Denominators ``w_n^2 - w^2 + 2 i zeta_n w_n w`` (modal damping ``zeta_of_n(n)``) or, with
    ``rayleigh = (a, b)``, ``w_n^2 (1 + i w b) - w^2 + i w a``; the static residual of the
    omitted modes is divided by ``1 + i w b`` (their stiffness factor).
    """
    w = TWO_PI * f
    L, m, EI = beam.L, beam.m, beam.EI
    x = np.atleast_1d(np.asarray(x, float))
    wn = bc.cantilever_bending_frequencies(EI, m, L, NMODES)
    # Static Green's function (and its curvature) in closed form.
    if deriv == 0:
        Gs = np.where(x <= s, x**2 * (3 * s - x) / (6 * EI), s**2 * (3 * x - s) / (6 * EI))
    else:
        Gs = np.where(x <= s, (s - x) / EI, 0.0)
    sf = 1.0 if rayleigh is None else 1.0 + 1j * w * rayleigh[1]
    tot = np.zeros(x.size, complex)
    stat_trunc = np.zeros(x.size)
    for n in range(1, NMODES + 1):
        px = bc.cantilever_mode_mass_normalized(n, x, L, m, deriv)
        ps = bc.cantilever_mode_mass_normalized(n, np.array([s]), L, m)[0]
        if rayleigh is not None:
            den = wn[n - 1] ** 2 * sf - w * w + 1j * w * rayleigh[0]
        else:
            z = 0.0 if zeta_of_n is None else zeta_of_n(n)
            den = wn[n - 1] ** 2 - w * w + 2j * z * wn[n - 1] * w
        tot += px * ps / den
        stat_trunc += px * ps / wn[n - 1] ** 2
    return tot + (Gs - stat_trunc) / sf


@pytest.mark.parametrize("f", [0.5, 5.0, 9.3, 33.0])
def test_green_undamped_vs_modal_sum(f):
    xs = np.array([0.0, 1.1, 3.0, 4.7, 6.0])
    for s in (2.5, 6.0):
        G = ab.green(BEAM0, f, xs, s)
        Gm = _modal_green(BEAM0, f, xs, s)
        # Truncation after 200 modes with static residual: ~ (w/w_200)^2 / w_200^2 -> 1e-12.
        assert np.allclose(G, Gm, rtol=1e-9, atol=1e-9 * np.max(np.abs(Gm)))
        c = ab.green_root_curvature(BEAM0, f, s)
        cm = _modal_green(BEAM0, f, np.array([0.0]), s, deriv=2)[0]
        assert abs(c - cm) <= 1e-8 * abs(cm)


_F1 = bc.table1_frequencies_hz()["1L"]
_F2 = bc.table1_frequencies_hz()["2L"]


@pytest.mark.parametrize(
    "f",
    [
        4.0,
        6.6821984,
        _F1,
        _F1 * math.sqrt(1 + 0.999e-3),
        _F1 * math.sqrt(1 - 1.001e-3),
        40.0,
        _F2,
        41.9,
    ],
)
def test_green_modal_damping_vs_modal_sum(f):
    # Exact closed form + correction of modes 1 and 2 vs brute-force damped modal sum, including
    # exactly at the undamped poles and on both sides of the interpolation window's edge.
    def zeta(n):
        return 0.01 if n in (1, 2) else 0.0

    xs = np.array([0.0, 2.0, 6.0])
    G = ab.green(BEAM, f, xs, 6.0)
    Gm = _modal_green(BEAM, f, xs, 6.0, zeta_of_n=zeta)
    assert np.allclose(G, Gm, rtol=1e-9, atol=1e-9 * np.max(np.abs(Gm)))
    c = ab.green_root_curvature(BEAM, f, 3.3)
    cm = _modal_green(BEAM, f, np.array([0.0]), 3.3, deriv=2, zeta_of_n=zeta)[0]
    assert abs(c - cm) <= 1e-8 * abs(cm)


def test_green_rayleigh_vs_modal_sum():
    wn = bc.cantilever_bending_frequencies(BEAM.EI, BEAM.m, BEAM.L, 2)
    A = np.array([[1.0, wn[0] ** 2], [1.0, wn[1] ** 2]])
    a, b = np.linalg.solve(A, 2 * 0.01 * wn)  # 1 % on modes 1 and 2
    beam = ab.Beam(BEAM.EI, BEAM.m, BEAM.L, "rayleigh", rayleigh=(a, b))
    for f in (5.0, 6.68, 20.0):
        xs = np.array([1.0, 6.0])
        G = ab.green(beam, f, xs, 6.0)
        # Modal sum: wn^2 (1 + i w b) - w^2 + i w a; residual scaled by 1/(1 + i w b).
        Gm = _modal_green(beam, f, xs, 6.0, rayleigh=(a, b))
        assert np.allclose(G, Gm, rtol=1e-9)
        # The modal ratios of the Rayleigh operator are 1 % on modes 1 and 2 as designed.
        assert np.allclose(a / (2 * wn) + b * wn / 2, 0.01, rtol=1e-12)


def test_krylov_series_closed_form_switch():
    # The series (|beta x| <= 4) and the closed forms must match across the switch.
    p = 1.0
    x = np.array([4.0 - 1e-9, 4.0 + 1e-9])
    c = ab.krylov_c(p, x)
    assert np.allclose(c[:, 0], c[:, 1], rtol=1e-8)
    # Complex p (Rayleigh damping): same check.
    pc = 1.0 * np.exp(0.3j)
    c = ab.krylov_c(pc, x)
    assert np.allclose(c[:, 0], c[:, 1], rtol=1e-8)
    # Derivative relations c_j' = c_{j-1}, c_0' = p c_3 by central differences.
    xx, h = np.array([1.3, 3.9, 4.2, 7.0]), 1e-5
    dp = (ab.krylov_c(pc, xx + h) - ab.krylov_c(pc, xx - h)) / (2 * h)
    c = ab.krylov_c(pc, xx)
    assert np.allclose(dp[1:], c[:-1], rtol=1e-8)
    assert np.allclose(dp[0], pc * c[3], rtol=1e-8)


def test_static_limit_root_moment_is_F0_L():
    F0, L = 1000.0, BEAM.L
    absr = ab.Absorber(10.0, 5.0, 0.1, L)
    for a in (None, absr):
        r = ab.absorber_response(BEAM, a, F0, 1e-9)
        # Exact static values; left: inertia O((f/f1)^2) ~ 1e-20 and the modal viscous term
        # O(2 zeta f / f1) ~ 3e-12.
        assert abs(r.root_moment / (F0 * L) - 1) < 1e-10
        assert abs(r.v_tip / (F0 * L**3 / (3 * BEAM.EI)) - 1) < 1e-10


def test_vanishing_absorber_recovers_bare_beam():
    F0, f = 1000.0, 5.0
    bare = ab.absorber_response(BEAM, None, F0, f)
    tiny = ab.absorber_response(BEAM, ab.Absorber(1e-12, 5.0, 0.1, 4.0), F0, f)
    assert abs(tiny.root_moment / bare.root_moment - 1) < 1e-10
    assert abs(tiny.v_tip / bare.v_tip - 1) < 1e-10


def test_bare_beam_resonance_at_first_lag_frequency():
    f1 = bc.table1_frequencies_hz()["1L"]
    # Undamped: 1/G(L, L) vanishes at f1 (relative to its static value 3EI/L^3).
    g = ab.green(BEAM0, f1, np.array([6.0]), 6.0)[0]
    assert abs(1.0 / g) < 1e-9 * 3 * BEAM.EI / BEAM.L**3
    # 1 % modal damping: tip response = resonant term phi1(L)^2 / (2 i zeta w1^2) + the
    # non-resonant rest; the resonant term dominates to within ~2 zeta.
    w1 = TWO_PI * f1
    phiL = bc.cantilever_mode_mass_normalized(1, np.array([6.0]), 6.0, 10.0)[0]
    gd = ab.green(BEAM, f1, np.array([6.0]), 6.0)[0]
    res = phiL**2 / (2j * 0.01 * w1**2)
    assert abs(gd / res - 1) < 0.02
    # And it is a peak: larger than at f1 * (1 +- 1 %).
    for ff in (0.99 * f1, 1.01 * f1):
        assert abs(ab.green(BEAM, ff, np.array([6.0]), 6.0)[0]) < abs(gd)


def test_frahm_absorber_zeroes_motion_at_attachment():
    F0, f = 1000.0, 5.0
    for xa in (6.0, 4.0):
        a = ab.Absorber(6.0, f, 0.0, xa)
        r = ab.absorber_response(BEAM, a, F0, f)
        assert abs(r.v_a) < 1e-14
        G_aL = ab.green(BEAM, f, np.array([xa]), 6.0)[0]
        G_aa = ab.green(BEAM, f, np.array([xa]), xa)[0]
        assert abs(r.force / (-F0 * G_aL / G_aa) - 1) < 1e-12
    r = ab.absorber_response(BEAM, ab.Absorber(6.0, f, 0.0, 6.0), F0, f)
    # Tip absorber: the absorber force cancels the tip force, stroke = -F0 / k_a.
    assert abs(r.force / -F0 - 1) < 1e-12
    assert abs(r.stroke / (-F0 / ab.Absorber(6.0, f, 0.0, 6.0).k_a) - 1) < 1e-12
    # "Nearly" tuned (1e-6 off): tip motion 1e-5 of the bare beam's or less.
    r2 = ab.absorber_response(BEAM, ab.Absorber(6.0, f * (1 + 1e-6), 0.0, 6.0), F0, f)
    assert abs(r2.v_tip) < 1e-5 * abs(ab.absorber_response(BEAM, None, F0, f).v_tip)


def test_rigid_absorber_is_a_tip_mass():
    # k_a -> inf: the coupled system is the tip-mass cantilever; its natural frequency makes
    # 1 - w^2 M G(L, L) vanish.
    M = 6.0
    z = bc.cantilever_tip_mass_beta_L(1, M / 60.0)[0]
    w = z**2 * math.sqrt(BEAM0.EI / (BEAM0.m * BEAM0.L**4))
    g = ab.green(BEAM0, w / TWO_PI, np.array([6.0]), 6.0)[0]
    assert abs(1.0 - w * w * M * g) < 1e-9
    # And the absorber model with a very stiff spring approaches the point mass response.
    f = 5.0
    r = ab.absorber_response(BEAM0, ab.Absorber(M, 1e4, 0.0, 6.0), 1000.0, f)
    gm = ab.green(BEAM0, f, np.array([6.0]), 6.0)[0]
    vt = 1000.0 * gm / (1 - (TWO_PI * f) ** 2 * M * gm)
    assert abs(r.v_tip / vt - 1) < 1e-6  # (f/f_a)^2 = 2.5e-7


def test_power_balance_absorber_damper():
    # Undamped beam: time-averaged input power = power dissipated in the absorber damper.
    # Force phasor F0 (real), tip velocity i w V: P_in = Re(F0 conj(i w V)) / 2.
    F0 = 1000.0
    for f, xa, fa, za in ((5.0, 6.0, 5.0, 0.1), (3.0, 4.0, 6.0, 0.3), (12.0, 5.0, 9.0, 0.05)):
        w = TWO_PI * f
        a = ab.Absorber(10.0, fa, za, xa)
        r = ab.absorber_response(BEAM0, a, F0, f)
        p_in = 0.5 * np.real(F0 * np.conj(1j * w * r.v_tip))
        p_d = 0.5 * a.c_a * w**2 * abs(r.stroke) ** 2
        assert abs(p_in / p_d - 1) < 1e-10


def test_paper_section3_cases():
    # Paper Sec. III: Table 1 blade, 1 % modal damping on lag modes 1-2, F0 = 1000 N, 5 Hz.
    F0, f = 1000.0, 5.0
    r6 = ab.absorber_response(BEAM, ab.Absorber(6.0, 5.0, 0.1, 6.0), F0, f)
    # Paper: "33.6 cm peak to peak" (2.8 % of L). The exact steady value is 32.78 cm, 2.4 %
    # below; the absolute absorber displacement is 33.43 cm. Accept 3 % and report the gap.
    assert abs(r6.stroke_p2p / 0.336 - 1) < 0.03
    # Paper: 10 kg, 5 Hz, zeta 0.1 "reduced to less than 50 %".
    assert ab.moment_ratio(BEAM, ab.Absorber(10.0, 5.0, 0.1, 6.0), F0, f) < 0.5
    # Fig. 9: ratio falls for f_a < 5 Hz, rises for f_a > 5 Hz; optimum near the forcing.
    fa = np.linspace(3.0, 8.0, 26)
    ratio = np.array([ab.moment_ratio(BEAM, ab.Absorber(10.0, x, 0.1, 6.0), F0, f) for x in fa])
    k = int(np.argmin(ratio))
    assert 4.7 <= fa[k] <= 5.3
    assert np.all(np.diff(ratio[: k + 1]) < 0) and np.all(np.diff(ratio[k:]) > 0)


# --------------------------------------------------------------------------------------------
# rigid_blade
# --------------------------------------------------------------------------------------------


def test_rigid_blade_against_symbolic_lagrangian():
    # Independent derivation: Lagrange's equations of the rigid rod in the rotating frame with
    # sympy, linearized about zero; compare the per-rev frequencies.
    r, R, e, m, Om, Kb, Kz, t = sp.symbols("r R e m Omega K_b K_z t", positive=True)
    q = sp.Function("q")(t)
    Om_vec = sp.Matrix([0, 0, Om])

    def nu2(pos, K):
        vel = pos.diff(t) + Om_vec.cross(pos)
        T = sp.integrate(m * vel.dot(vel) / 2, (r, 0, (1 - e) * R))
        Lag = T - K * q**2 / 2
        eq = sp.diff(Lag.diff(q.diff(t)), t) - Lag.diff(q)
        eps = sp.symbols("eps")
        lin = sp.series(eq.subs(q, eps * q), eps, 0, 2).removeO().coeff(eps)
        qdd, q0 = sp.symbols("qdd q0")
        lin = lin.subs(q.diff(t, 2), qdd).subs(q.diff(t), 0).subs(q, q0)
        return lin.coeff(q0) / lin.coeff(qdd) / Om**2

    flap = sp.Matrix([e * R + r * sp.cos(q), 0, r * sp.sin(q)])
    lag = sp.Matrix([e * R + r * sp.cos(q), -r * sp.sin(q), 0])
    nb2, nz2 = nu2(flap, Kb), nu2(lag, Kz)
    vals = dict(R=5.0, m=9.0, Omega=30.0, K_b=2.0e4, K_z=5.0e4)
    for ee in (0.0, 0.05, 0.2):
        sub = {
            R: vals["R"],
            m: vals["m"],
            Om: vals["Omega"],
            Kb: vals["K_b"],
            Kz: vals["K_z"],
            e: ee,
        }
        nb, nz = rb.rigid_blade_nu(
            ee, vals["Omega"], vals["m"], vals["R"], vals["K_b"], vals["K_z"]
        )
        assert abs(nb**2 - float(nb2.subs(sub))) < 1e-12 * nb**2
        assert abs(nz**2 - float(nz2.subs(sub))) < 1e-12 * max(nz**2, 1.0)
    # Spring-free formulas (3/2) e / (1 - e).
    nb, nz = rb.rigid_blade_nu(0.1)
    assert abs(nb**2 - (1 + 1.5 * 0.1 / 0.9)) < 1e-15 and abs(nz**2 - 1.5 * 0.1 / 0.9) < 1e-15
    assert rb.rigid_blade_nu(0.0) == (1.0, 0.0)
