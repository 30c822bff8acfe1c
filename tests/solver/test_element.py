"""Tests of the 15-DOF moderate-deflection beam element, elastic part (paper Eq. 1-4).

References: tests/reference/naive_element.py (shape functions from interpolation conditions,
textbook matrices, sympy derivatives of the energy written from Eq. 1-4, fibre integration
of the section), closed-form cantilever statics, and finite differences / complex steps.

Matrix comparisons use the diagonal scaling D = diag(|K_ref|)^(-1/2): an entry error is
measured against sqrt(K_ii K_jj), the stiffness scale of its two DOFs, so that the 1e8 N/m
axial and the 1e4 N m torsion entries are each held to the stated relative tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.structure import element as el
from solver.structure.quadrature import DEFAULT_N_GAUSS, gauss_legendre
from tests.reference import naive_element as ref
from tests.stated import DOCS, stated

# Table 1 of the paper: EA (N), EI_flap, EI_lag, GJ (N m^2); EA k_A^2 = EI_lag + EI_flap
# (polar value of a real section) to exercise the trapeze term.
TABLE1 = np.array([1.0e8, 1.875e5, 1.848e6, 8.157e4, 1.875e5 + 1.848e6])
U_DOFS, V_DOFS, W_DOFS, P_DOFS = slice(0, 4), slice(4, 8), slice(8, 12), slice(12, 15)
XI_NODES_U = np.array([0.0, 1 / 3, 2 / 3, 1.0])
XI_NODES_P = np.array([0.0, 0.5, 1.0])


def scaled_error(a, b, scale_matrix):
    """max |D (a - b) D| (matrices) or max |D (a - b)| (vectors), D = diag(|K|)^-1/2."""
    d = 1.0 / stiffness_scale(scale_matrix)
    if np.ndim(a) == 2:
        return np.max(np.abs(d[:, None] * (a - b) * d[None, :]))
    return np.max(np.abs(d * (a - b)))


def stiffness_scale(K):
    """sqrt(|K_ii|), the stiffness scale of each DOF (1/D of `scaled_error`)."""
    return np.sqrt(np.abs(np.diag(K)))


def force_scale(K, q):
    """Scaled size of a force that a displacement of the size of q could produce with K:
    max_j |q_j| sqrt(K_jj) (the entries of D K D are at most ~1)."""
    return np.max(np.abs(q) * stiffness_scale(K))


def random_state(rng, length, amplitude=1.0):
    """Moderately large element state: axial strain ~1e-2, slopes ~0.2, twist ~0.3 rad."""
    q = np.zeros(15)
    q[U_DOFS] = 0.01 * length * rng.uniform(-1, 1, 4)
    for sl in (V_DOFS, W_DOFS):
        q[sl] = rng.uniform(-1, 1, 4) * np.array([0.1 * length, 0.2, 0.1 * length, 0.2])
    q[P_DOFS] = 0.3 * rng.uniform(-1, 1, 3)
    return amplitude * q


def random_section(rng, n_gauss):
    """Nonuniform Table 1 properties (factors 0.5-1.5) and pretwist (+-0.5 rad) per point."""
    props = TABLE1 * rng.uniform(0.5, 1.5, (n_gauss, 5))
    return props, rng.uniform(-0.5, 0.5, n_gauss)


# ------------------------------------------------------------------------ shape functions
@pytest.mark.parametrize("length", [0.37, 1.0, 2.5])
def test_shape_matrix_matches_interpolation_polynomials(length):
    """Against numpy.polynomial shape functions solved from their interpolation conditions
    (tests/reference); tol 1e-12 relative to max |S| (round-off of the Vandermonde solve)."""
    for xi in np.linspace(0.0, 1.0, 13):
        S = el.shape_matrix(xi, length)
        S_ref = ref.naive_shape_matrix(xi * length, length)
        assert np.max(np.abs(S - S_ref)) <= 1e-12 * np.max(np.abs(S_ref))


def test_shape_functions_nodal_values_and_kernel():
    """Lagrange nodal interpolation and Hermite end values/slopes (definitions, exact to 1e-14);
    the numba kernel writes the same matrix as the wrapper (bitwise); the element as
    docs/solver-conventions.md states it (DOFs per field, Lagrange nodes)."""
    doc = DOCS / "solver-conventions.md"
    n, n_u, n_v, n_w, n_p = stated(doc, "(N)-DOF beam element (u: (N), v: (N), w: (N), phi: (N))")
    fields = (U_DOFS, V_DOFS, W_DOFS, P_DOFS)
    assert (n, n_u, n_v, n_w, n_p) == (el.N_DOF, *(f.stop - f.start for f in fields))
    u0, a1, b1, a2, b2, u1 = stated(doc, "at xi = (N), (N)/(N), (N)/(N), (N) (cubic Lagrange)")
    assert [u0, a1 / b1, a2 / b2, u1] == list(XI_NODES_U)
    p0, c1, d1, p1 = stated(doc, "at xi = (N), (N)/(N), (N) (quadratic Lagrange)")
    assert [p0, c1 / d1, p1] == list(XI_NODES_P)
    L = 1.3
    for k, xi in enumerate(XI_NODES_U):
        assert np.allclose(el.shape_matrix(xi, L)[0, U_DOFS], np.eye(4)[k], atol=1e-14)
    for k, xi in enumerate(XI_NODES_P):
        assert np.allclose(el.shape_matrix(xi, L)[8, P_DOFS], np.eye(3)[k], atol=1e-14)
    for row, sl in ((2, V_DOFS), (5, W_DOFS)):
        ends = np.array(
            [
                el.shape_matrix(0.0, L)[[row, row + 1], sl],
                el.shape_matrix(1.0, L)[[row, row + 1], sl],
            ]
        ).reshape(4, 4)
        assert np.allclose(ends, np.eye(4), atol=1e-14)
    out = np.full((10, 15), np.nan)
    el._shape_matrix(0.41, L, out)
    assert np.array_equal(out, el.shape_matrix(0.41, L))


def test_gauss_legendre_exact_degree():
    """n points integrate x^k on [0, 1] exactly (1/(k+1)) for k <= 2n - 1; tol 1e-14."""
    for n in (1, 3, DEFAULT_N_GAUSS):
        xi, w = gauss_legendre(n)
        for k in range(2 * n):
            assert abs(np.sum(w * xi**k) - 1.0 / (k + 1)) < 1e-14
        assert abs(np.sum(w * xi ** (2 * n)) - 1.0 / (2 * n + 1)) > 1e-8  # not exact beyond


# ------------------------------------------------------------------------ section density
@pytest.mark.parametrize("seed", range(5))
def test_section_density_against_sympy(seed):
    """Hand-written gradient and Hessian against sympy's derivatives of the energy written
    from Eq. 1-4 (tests/reference); tol 1e-12 relative to the largest reference entry."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(-0.4, 0.4, 10)
    props = TABLE1 * rng.uniform(0.5, 1.5, 5)
    theta = rng.uniform(-1.0, 1.0)
    u, g, H = el.section_energy_density(z, props, theta)
    u_ref, g_ref, H_ref = ref.naive_density(z, props, theta)
    assert abs(u - u_ref) <= 1e-12 * abs(u_ref)
    assert np.max(np.abs(g - g_ref)) <= 1e-12 * np.max(np.abs(g_ref))
    assert np.max(np.abs(H - H_ref)) <= 1e-12 * np.max(np.abs(H_ref))
    assert np.array_equal(H, H.T)


def test_section_density_equals_fibre_integration():
    """Closed-form section integral against a literal sum of Eq. 1-4 over a doubly symmetric
    fibre section (psi = 0, theta_t = 0). The fibre sum also holds the dropped quartic term
    (1/8) sum E dA r^4 phi'^4, which is added to the closed form; tol 1e-12 relative."""
    rng = np.random.default_rng(7)
    rows = []
    for _ in range(3):  # fibre groups symmetric about both axes
        y, zz = rng.uniform(0.01, 0.2), rng.uniform(0.005, 0.05)
        eda, gda = rng.uniform(1e6, 1e7), rng.uniform(1e5, 1e6)
        rows += [(sy * y, sz * zz, eda, gda) for sy in (-1, 1) for sz in (-1, 1)]
    rows.append((0.0, 0.0, 3e7, 1e6))
    fib = np.array(rows)
    y, zz, eda, gda = fib.T
    r2 = y**2 + zz**2
    props = np.array(
        [eda.sum(), (eda * zz**2).sum(), (eda * y**2).sum(), (gda * r2).sum(), (eda * r2).sum()]
    )
    for _ in range(5):
        z = rng.uniform(-0.4, 0.4, 10)
        quartic = 0.125 * np.sum(eda * r2**2) * z[9] ** 4
        u_fib = ref.fibre_section_density(z, fib)
        u, _, _ = el.section_energy_density(z, props, 0.0)
        assert abs(u + quartic - u_fib) <= 1e-12 * abs(u_fib)


# ------------------------------------------------------------------- element: consistency
@pytest.mark.parametrize(
    "seed, n_gauss", [(0, DEFAULT_N_GAUSS), (1, DEFAULT_N_GAUSS), (2, 4), (3, 3)]
)
def test_element_against_naive_twin(seed, n_gauss):
    """Kernel (U, f_E, K_E) against the naive loop of tests/reference (numpy Gauss points,
    interpolation-polynomial shape functions, sympy derivatives), nonuniform properties and
    pretwist; tol 1e-12 (scaled by diag K, see module docstring; U relative)."""
    rng = np.random.default_rng(100 + seed)
    L = rng.uniform(0.3, 2.0)
    props, theta = random_section(rng, n_gauss)
    q = random_state(rng, L)
    f, K = el.element_elastic(q, L, props, theta)
    U = el.element_energy(q, L, props, theta)
    U_ref, f_ref, K_ref = ref.naive_element(q, L, props, theta, n_gauss)
    assert abs(U - U_ref) <= 1e-12 * abs(U_ref)
    assert scaled_error(f, f_ref, K_ref) <= 1e-12 * np.max(np.abs(f_ref / stiffness_scale(K_ref)))
    assert scaled_error(K, K_ref, K_ref) <= 1e-12
    assert np.array_equal(K, K.T)


@pytest.mark.parametrize("seed", range(4))
def test_force_is_gradient_of_energy(seed):
    """f_E against (a) the complex-step derivative of the naive energy (no cancellation,
    tol 1e-12) and (b) central differences of element_energy (h = 1e-6, tol 1e-6)."""
    rng = np.random.default_rng(200 + seed)
    L = rng.uniform(0.3, 2.0)
    props, theta = random_section(rng, DEFAULT_N_GAUSS)
    q = random_state(rng, L)
    f, K = el.element_elastic(q, L, props, theta)
    h_cs, h = 1e-30, 1e-6
    f_cs = np.array(
        [
            ref.naive_energy_complex(q + 1j * h_cs * e, L, props, theta, DEFAULT_N_GAUSS).imag
            / h_cs
            for e in np.eye(15)
        ]
    )
    f_fd = np.array(
        [
            (
                el.element_energy(q + h * e, L, props, theta)
                - el.element_energy(q - h * e, L, props, theta)
            )
            / (2 * h)
            for e in np.eye(15)
        ]
    )
    f_scale = np.max(np.abs(f / stiffness_scale(K)))
    assert scaled_error(f, f_cs, K) <= 1e-12 * f_scale
    assert scaled_error(f, f_fd, K) <= 1e-6 * f_scale


@pytest.mark.parametrize("seed", range(4))
def test_tangent_is_jacobian_of_force(seed):
    """K_E against central differences of f_E at moderately large states (h = 1e-6,
    truncation ~h^2 and round-off ~1e-10 in the scaled norm); tol 1e-6 scaled."""
    rng = np.random.default_rng(300 + seed)
    L = rng.uniform(0.3, 2.0)
    props, theta = random_section(rng, DEFAULT_N_GAUSS)
    q = random_state(rng, L, amplitude=1.5)
    _, K = el.element_elastic(q, L, props, theta)
    h = 1e-6
    K_fd = np.empty((15, 15))
    for j, e in enumerate(np.eye(15)):
        fp, _ = el.element_elastic(q + h * e, L, props, theta)
        fm, _ = el.element_elastic(q - h * e, L, props, theta)
        K_fd[:, j] = (fp - fm) / (2 * h)
    assert scaled_error(K, K_fd, K) <= 1e-6


def test_default_quadrature_is_exact_for_uniform_element():
    """Docstring claim of solver.structure.quadrature: the energy density of a uniform element
    with constant pretwist is a polynomial of degree 10 in xi, so 6 Gauss points give the same
    U, f_E, K_E as 10 points (exact to degree 19) at a large state; tol 1e-12 (U relative,
    f and K scaled). 5 points (exact to degree 9) must differ, showing the degree-10 term."""
    rng = np.random.default_rng(11)
    L, theta = 1.3, 0.35
    q = random_state(rng, L, amplitude=2.0)
    res = {
        n: (
            el.element_energy(q, L, np.tile(TABLE1, (n, 1)), theta),
            *el.element_elastic(q, L, np.tile(TABLE1, (n, 1)), theta),
        )
        for n in (5, 6, 10)
    }
    U6, f6, K6 = res[DEFAULT_N_GAUSS]
    U10, f10, K10 = res[10]
    assert abs(U6 - U10) <= 1e-12 * abs(U10)
    assert scaled_error(f6, f10, K10) <= 1e-12 * np.max(np.abs(f10 / stiffness_scale(K10)))
    assert scaled_error(K6, K10, K10) <= 1e-12
    assert abs(res[5][0] - U10) > 1e-10 * abs(U10)


# -------------------------------------------------------------------------- linear limit
def _blocks_expected(L, ei_lag, ei_flap, theta, ea, gj):
    Kb = ref.bending_stiffness_hermite(1.0, L)
    c, s = np.cos(theta), np.sin(theta)
    K = np.zeros((15, 15))
    K[U_DOFS, U_DOFS] = ref.bar_stiffness_cubic(ea, L)
    K[V_DOFS, V_DOFS] = (ei_lag * c * c + ei_flap * s * s) * Kb
    K[W_DOFS, W_DOFS] = (ei_lag * s * s + ei_flap * c * c) * Kb
    K[V_DOFS, W_DOFS] = K[W_DOFS, V_DOFS] = (ei_lag - ei_flap) * c * s * Kb
    K[P_DOFS, P_DOFS] = ref.torsion_stiffness_quadratic(gj, L)
    return K


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.1])
def test_linear_stiffness_is_textbook(theta):
    """At q = 0, K_E equals the textbook cubic bar, Euler-Bernoulli Hermite bending (rotated
    by the pretwist into the pitch frame) and quadratic torsion matrices (closed forms typed
    in tests/reference); all other blocks vanish; f_E = 0. Tol 1e-12 scaled."""
    L = 0.8
    f, K = el.element_elastic(np.zeros(15), L, TABLE1, theta)
    K_ref = _blocks_expected(L, TABLE1[2], TABLE1[1], theta, TABLE1[0], TABLE1[3])
    assert scaled_error(K, K_ref, K_ref) <= 1e-12
    assert np.all(f == 0.0)


def test_textbook_matrices_equal_exact_integration():
    """The typed closed forms of tests/reference equal exact polynomial integration of their
    shape functions (guards the reference itself); tol 1e-12 relative."""
    L = 1.7
    sp_ = ref.shape_polynomials(L)
    pairs = [
        (ref.bar_stiffness_cubic(1.0, L), ref.integrated_matrix(sp_["u"], 1, L)),
        (ref.bending_stiffness_hermite(1.0, L), ref.integrated_matrix(sp_["h"], 2, L)),
        (ref.geometric_stiffness_hermite(1.0, L), ref.integrated_matrix(sp_["h"], 1, L)),
        (ref.torsion_stiffness_quadratic(1.0, L), ref.integrated_matrix(sp_["phi"], 1, L)),
    ]
    for closed, integrated in pairs:
        assert np.max(np.abs(closed - integrated)) <= 1e-12 * np.max(np.abs(closed))


def test_linear_stiffness_nonuniform_properties():
    """Properties varying linearly along the element (given at the Gauss points): K_E(0)
    equals the exact polynomial integral int EI(x) N''^T N'' dx (degree 3 < 11, so the
    6-point rule is exact); tol 1e-12 relative per block."""
    L, x0 = 1.2, 2.0
    x, _ = el.element_gauss_points(x0, L)
    slope = np.array([0.3, -0.4, 0.5, 0.2, 0.0])  # relative change over the element
    props = TABLE1[None, :] * (1.0 + slope[None, :] * (x[:, None] - x0) / L)
    props[:, 4] = 0.0
    _, K = el.element_elastic(np.zeros(15), L, props, 0.0)
    sp_ = ref.shape_polynomials(L)
    for col, sl, funcs, order in (
        (0, U_DOFS, "u", 1),
        (2, V_DOFS, "h", 2),
        (1, W_DOFS, "h", 2),
        (3, P_DOFS, "phi", 1),
    ):
        weight = ref.P([TABLE1[col], TABLE1[col] * slope[col] / L])
        expected = ref.integrated_matrix(sp_[funcs], order, L, weight)
        assert np.max(np.abs(K[sl, sl] - expected)) <= 1e-12 * np.max(np.abs(expected))


# ------------------------------------------------------------------ rigid-body, curvature
def test_rigid_motions_give_zero_force():
    """(a) Axial translation and (b) finite rigid rotation u = -(a^2 + b^2) x / 2, v = a x,
    w = b x with constant twist: e0 = 0, curvatures and twist rate vanish, so f_E = 0 exactly
    in this model (tol 1e-12 of `force_scale`: a force of the size K_E(0) gives to q).
    (c) A small rigid rotation in the linear sense (v = a x, v' = a; w likewise; phi = c) is
    in the null space of K_E(0) (same tolerance)."""
    L, x0 = 1.4, 0.6
    props, theta = random_section(np.random.default_rng(5), DEFAULT_N_GAUSS)
    _, K0 = el.element_elastic(np.zeros(15), L, props, theta)
    xu = x0 + L * XI_NODES_U
    xh = np.array([x0, x0 + L])
    a, b, c = 0.3, -0.2, 0.25
    q_lin = np.zeros(15)
    q_lin[V_DOFS] = [a * xh[0], a, a * xh[1], a]
    q_lin[W_DOFS] = [b * xh[0], b, b * xh[1], b]
    q_lin[P_DOFS] = c
    q_rot = q_lin.copy()
    q_rot[U_DOFS] = -0.5 * (a * a + b * b) * xu + 0.01
    q_ax = np.zeros(15)
    q_ax[U_DOFS] = 0.01
    for q in (q_ax, q_rot):
        f, _ = el.element_elastic(q, L, props, theta)
        assert scaled_error(f, 0.0, K0) <= 1e-12 * force_scale(K0, q)
    assert scaled_error(K0 @ q_lin, 0.0, K0) <= 1e-12 * force_scale(K0, q_lin)


def test_constant_curvature_is_exact():
    """v = kv x^2 / 2, w = kw x^2 / 2 (x from an offset element start): the Hermite element
    represents v'' = kv, w'' = kw at every xi; with EA = GJ = 0 and phi = 0, U = L (EI_lag kv^2
    + EI_flap kw^2) / 2 and f_E are the end moments -+EI k on the slope DOFs plus, on the twist
    DOFs, the bending-twist coupling dU'/dphi = (EI_lag - EI_flap) kv kw of Eq. 1 times
    int N_phi dx = L [1/6, 2/3, 1/6] (closed form); tol 1e-12 relative."""
    L, x0, kv, kw = 0.9, 1.5, 0.02, -0.03
    props = np.array([0.0, 1.875e5, 1.848e6, 0.0, 0.0])
    q = np.zeros(15)
    for sl, k in ((V_DOFS, kv), (W_DOFS, kw)):
        q[sl] = [k * x0**2 / 2, k * x0, k * (x0 + L) ** 2 / 2, k * (x0 + L)]
    for xi in np.linspace(0, 1, 7):
        z = el.shape_matrix(xi, L) @ q
        assert abs(z[4] - kv) <= 1e-12 * abs(kv) and abs(z[7] - kw) <= 1e-12 * abs(kw)
    U = el.element_energy(q, L, props)
    U_exact = 0.5 * L * (props[2] * kv**2 + props[1] * kw**2)
    assert abs(U - U_exact) <= 1e-12 * U_exact
    f, _ = el.element_elastic(q, L, props)
    m_v, m_w = props[2] * kv, props[1] * kw
    f_exact = np.zeros(15)
    f_exact[V_DOFS] = [0.0, -m_v, 0.0, m_v]
    f_exact[W_DOFS] = [0.0, -m_w, 0.0, m_w]
    f_exact[P_DOFS] = (props[2] - props[1]) * kv * kw * L * np.array([1 / 6, 2 / 3, 1 / 6])
    assert np.max(np.abs(f - f_exact)) <= 1e-12 * max(abs(m_v), abs(m_w))


def test_geometric_stiffness_under_uniform_tension():
    """u = e0 x: K_vv = EI_lag K_b + T int N'^T N', T = EA e0 (textbook consistent geometric
    stiffness), same for w; K_phiphi gets (GJ + EA k_A^2 e0) (trapeze term); K_uu = EA K_bar;
    f_u = T [-1, 0, 0, 1]. Tol 1e-12 scaled."""
    L, x0, e0 = 1.1, 0.4, 2e-3
    q = np.zeros(15)
    q[U_DOFS] = e0 * (x0 + L * XI_NODES_U)
    f, K = el.element_elastic(q, L, TABLE1)
    T = TABLE1[0] * e0
    K_ref = _blocks_expected(L, TABLE1[2], TABLE1[1], 0.0, TABLE1[0], TABLE1[3] + TABLE1[4] * e0)
    Kg = ref.geometric_stiffness_hermite(T, L)
    K_ref[V_DOFS, V_DOFS] += Kg
    K_ref[W_DOFS, W_DOFS] += Kg
    assert scaled_error(K, K_ref, K_ref) <= 1e-12
    f_ref = np.zeros(15)
    f_ref[U_DOFS] = [-T, 0.0, 0.0, T]
    assert np.max(np.abs(f - f_ref)) <= 1e-12 * T


# ---------------------------------------------------------------------- cantilever statics
def _assemble_cantilever(lengths, props, theta):
    """Global K_E(0) of a chain of elements; DOFs [u (3n+1), v (2n+2), w (2n+2), phi (2n+1)]."""
    n = len(lengths)
    nu, nv, nphi = 3 * n + 1, 2 * n + 2, 2 * n + 1
    K = np.zeros((nu + 2 * nv + nphi,) * 2)
    for e, L in enumerate(lengths):
        idx = np.concatenate(
            [
                3 * e + np.arange(4),
                nu + 2 * e + np.arange(4),
                nu + nv + 2 * e + np.arange(4),
                nu + 2 * nv + 2 * e + np.arange(3),
            ]
        )
        _, Ke = el.element_elastic(np.zeros(15), L, props, theta)
        K[np.ix_(idx, idx)] += Ke
    root = [0, nu, nu + 1, nu + nv, nu + nv + 1, nu + 2 * nv]  # u, v, v', w, w', phi at x = 0
    tips = {"u": nu - 1, "v": nu + nv - 2, "w": nu + 2 * nv - 2, "phi": K.shape[0] - 1}
    return K, root, tips


@pytest.mark.parametrize("theta", [0.0, 0.3])
def test_cantilever_tip_loads_closed_form(theta):
    """Three unequal elements, clamped root, Table 1 section, constant pretwist theta.
    Tip force P along y: v = P l^3/3 (c^2/EI_lag + s^2/EI_flap), w = P l^3/3 c s (1/EI_lag -
    1/EI_flap); along z likewise; tip torque: phi = T l / GJ; axial: u = F l / EA (closed-form
    Euler-Bernoulli / bar / St Venant, which the element reproduces exactly: cubic deflection,
    linear twist and axial displacement). Linear regime, tol 1e-8 relative."""
    lengths = [1.5, 2.5, 2.0]
    ell = sum(lengths)
    props = TABLE1.copy()
    props[4] = 0.0
    K, root, tips = _assemble_cantilever(lengths, props, theta)
    free = np.setdiff1d(np.arange(K.shape[0]), root)
    ea, ei_f, ei_l, gj = props[:4]
    c, s = np.cos(theta), np.sin(theta)
    P, T, F = 1.0e3, 2.0e2, 5.0e4
    cases = [
        (
            "v",
            P,
            {
                "v": P * ell**3 / 3 * (c * c / ei_l + s * s / ei_f),
                "w": P * ell**3 / 3 * c * s * (1 / ei_l - 1 / ei_f),
            },
        ),
        (
            "w",
            P,
            {
                "w": P * ell**3 / 3 * (s * s / ei_l + c * c / ei_f),
                "v": P * ell**3 / 3 * c * s * (1 / ei_l - 1 / ei_f),
            },
        ),
        ("phi", T, {"phi": T * ell / gj}),
        ("u", F, {"u": F * ell / ea}),
    ]
    for dof, load, expected in cases:
        rhs = np.zeros(K.shape[0])
        rhs[tips[dof]] = load
        q = np.zeros(K.shape[0])
        q[free] = np.linalg.solve(K[np.ix_(free, free)], rhs[free])
        scale = max(abs(val) for val in expected.values())
        for name, val in expected.items():
            assert abs(q[tips[name]] - val) <= 1e-8 * scale, (dof, name)


# ---------------------------------------------------------------------------- validation
def test_four_property_columns_mean_no_trapeze_term():
    """Rows of 4 properties are EA k_A^2 = 0 (API contract); compared bitwise with 5 columns."""
    q = random_state(np.random.default_rng(3), 1.0)
    p5 = TABLE1.copy()
    p5[4] = 0.0
    f4, K4 = el.element_elastic(q, 1.0, TABLE1[:4])
    f5, K5 = el.element_elastic(q, 1.0, p5)
    assert np.array_equal(f4, f5) and np.array_equal(K4, K5)
    assert el.element_energy(q, 1.0, np.tile(TABLE1[:4], (3, 1))) == el.element_energy(
        q, 1.0, np.tile(p5, (3, 1))
    )


def test_wrapper_validates_inputs():
    """Clear ValueErrors for wrong shapes, non-finite values, negative stiffness, bad L."""
    q = np.zeros(15)
    with pytest.raises(ValueError, match="q_e"):
        el.element_elastic(np.zeros(14), 1.0, TABLE1)
    with pytest.raises(ValueError, match="length"):
        el.element_elastic(q, 0.0, TABLE1)
    with pytest.raises(ValueError, match="props"):
        el.element_elastic(q, 1.0, np.ones((6, 3)))
    with pytest.raises(ValueError, match=">= 0"):
        el.element_elastic(q, 1.0, -TABLE1)
    with pytest.raises(ValueError, match="theta_t"):
        el.element_elastic(q, 1.0, TABLE1, np.full(6, np.nan))
    with pytest.raises(ValueError):
        el.element_elastic(q, 1.0, TABLE1, np.zeros(5))
