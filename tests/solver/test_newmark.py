"""Verification of solver.newmark against closed forms and an independent textbook twin.

References
----------
- Trapezoidal-rule (average-acceleration) amplification of ``x'' + omega^2 x = 0``: the Cayley
  transform ``A = (I - h L)^-1 (I + h L)``, ``L = [[0, 1], [-omega^2, 0]]``, ``h = dt / 2``, equals
  ``cos(theta) I + sin(theta) L / omega`` with ``theta = 2 arctan(omega dt / 2)``; hence
  ``x_n = x_0 cos(n theta) + (v_0 / omega) sin(n theta)`` exactly, ``T_num / T = omega dt / theta``
  (Hughes, *The Finite Element Method*, Sec. 9.3).
- Forced steady state: with ``x_n = X z^n``, ``z = exp(i Omega dt)`` the trapezoidal relations
  give ``V = i Om~ X``, ``A = i Om~ V``, ``Om~ = (2 / dt) tan(Omega dt / 2)``: the discrete
  response is the exact FRF at the warped frequency ``Om~`` (relative shift
  ``tan(h)/h - 1 ~ (Omega dt)^2 / 12``).
- Energy: for trapezoidal steps ``E_{n+1} - E_n = V(x_{n+1}) - V(x_n) - dx (V'_n + V'_{n+1}) / 2``,
  minus the trapezoidal quadrature error ``-dx^3 V'''(xi) / 12`` (derived in the docstring of
  ``test_nonlinear_energy_bounded``); zero for quadratic V (linear systems), also with gyroscopic C.
- ``tests/reference/newmark_naive.py``: acceleration-form textbook Newmark, no shared code.
"""

from __future__ import annotations

import itertools
import math
import tracemalloc

import numpy as np
import pytest

from solver.newmark import (
    LinearSystem,
    NewmarkConvergenceError,
    NewmarkIntegrator,
    NewmarkParams,
    State,
    System,
    consistent_initial_acceleration,
)
from tests.reference.newmark_naive import newmark_linear

# --------------------------------------------------------------------------------------------
# Test systems
# --------------------------------------------------------------------------------------------


class AsNonlinear:
    """Wraps a system and declares it nonlinear, to force the Newton path."""

    is_linear = False

    def __init__(self, inner):
        self.inner = inner
        self.n_dof = inner.n_dof

    def evaluate(self, *args):
        self.inner.evaluate(*args)


class Pendulum:
    """m l^2 theta'' + m g l sin(theta) = 0; q = [theta] (rad)."""

    n_dof = 1
    is_linear = False

    def __init__(self, m=2.0, length=1.5, g=9.81):
        self.m, self.l, self.g = m, length, g

    def evaluate(self, t, q, qd, qdd, r, M, C, K):
        m, ell, g = self.m, self.l, self.g
        r[0] = m * ell * ell * qdd[0] + m * g * ell * math.sin(q[0])
        if M is not None:
            M[0, 0] = m * ell * ell
        if C is not None:
            C[0, 0] = 0.0
        if K is not None:
            K[0, 0] = m * g * ell * math.cos(q[0])

    def energy(self, q, v):
        m, ell, g = self.m, self.l, self.g
        return 0.5 * m * ell * ell * v**2 + m * g * ell * (1.0 - np.cos(q))


class Duffing:
    """m x'' + k x + k3 x^3 = 0; q = [x] (m)."""

    n_dof = 1
    is_linear = False

    def __init__(self, m=1.0, k=4.0, k3=10.0):
        self.m, self.k, self.k3 = m, k, k3

    def evaluate(self, t, q, qd, qdd, r, M, C, K):
        r[0] = self.m * qdd[0] + self.k * q[0] + self.k3 * q[0] ** 3
        if M is not None:
            M[0, 0] = self.m
        if C is not None:
            C[0, 0] = 0.0
        if K is not None:
            K[0, 0] = self.k + 3.0 * self.k3 * q[0] ** 2

    def energy(self, q, v):
        return 0.5 * self.m * v**2 + 0.5 * self.k * q**2 + 0.25 * self.k3 * q**4


class WrongTangent:
    """Linear SDOF m x'' + k x = 0 whose reported K is scaled by ``k_factor`` (test only)."""

    n_dof = 1
    is_linear = False

    def __init__(self, m, k, k_factor):
        self.m, self.k, self.kf = m, k, k_factor

    def evaluate(self, t, q, qd, qdd, r, M, C, K):
        r[0] = self.m * qdd[0] + self.k * q[0]
        if M is not None:
            M[0, 0] = self.m
        if C is not None:
            C[0, 0] = 0.0
        if K is not None:
            K[0, 0] = self.kf * self.k


def integrate(system, q0, v0, dt, n_steps, params=None, t0=0.0):
    a0 = consistent_initial_acceleration(system, t0, q0, v0)
    integ = NewmarkIntegrator(system, State.from_arrays(t0, q0, v0, a0), dt, params)
    n = system.n_dof
    q, v, a = (np.zeros((n_steps + 1, n)) for _ in range(3))
    integ.run(n_steps, q_out=q, q_dot_out=v, q_ddot_out=a)
    return integ, q, v, a


def random_spd(rng, n, scale=1.0):
    A = rng.standard_normal((n, n))
    return scale * (A @ A.T + n * np.eye(n))


# --------------------------------------------------------------------------------------------
# Linear: closed forms
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("omega_dt", [0.05, 0.5, 1.5])
def test_free_sdof_exact_discrete_solution_and_period(omega_dt):
    """Free undamped SDOF: trajectory, discrete frequency and energy vs the closed forms.

    Tolerances: trajectory 1e-10 of the amplitude over 2000 steps (round-off growth ~n eps);
    theta measured from the samples vs 2 arctan(omega dt / 2) to 1e-10 relative; energy 1e-12
    relative (exact invariant of the trapezoidal rule for quadratic energy).
    """
    m, k = 3.0, 27.0
    omega = math.sqrt(k / m)
    dt = omega_dt / omega
    x0, v0 = 0.7, -1.1
    n = 2000
    _, q, v, _ = integrate(LinearSystem([[m]], [[0.0]], [[k]]), [x0], [v0], dt, n)
    x = q[:, 0]
    theta = 2.0 * math.atan(omega * dt / 2.0)
    j = np.arange(n + 1)
    amp = math.hypot(x0, v0 / omega)
    x_ref = x0 * np.cos(j * theta) + (v0 / omega) * np.sin(j * theta)
    v_ref = -x0 * omega * np.sin(j * theta) + v0 * np.cos(j * theta)
    assert np.max(np.abs(x - x_ref)) <= 1e-10 * amp
    assert np.max(np.abs(v[:, 0] - v_ref)) <= 1e-10 * amp * omega
    # Discrete frequency measured from the output only: for x_j = A cos(j theta + phi),
    # x_{j+1} + x_{j-1} = 2 cos(theta) x_j exactly.
    cos_theta = np.sum(x[1:-1] * (x[2:] + x[:-2])) / (2.0 * np.sum(x[1:-1] ** 2))
    theta_meas = math.acos(cos_theta)
    assert abs(theta_meas / theta - 1.0) <= 1e-10
    elongation_meas = omega * dt / theta_meas  # T_num / T
    elongation_ref = (omega * dt / 2.0) / math.atan(omega * dt / 2.0)
    assert abs(elongation_meas / elongation_ref - 1.0) <= 1e-10
    energy = 0.5 * m * v[:, 0] ** 2 + 0.5 * k * x**2
    assert np.max(np.abs(energy / energy[0] - 1.0)) <= 1e-12


def test_forced_sdof_steady_state_amplitude():
    """m x'' + c x' + k x = F0 sin(Omega t): steady amplitude vs the closed-form FRF.

    Continuous reference |H(Omega)| F0 with H = 1 / (k - m Omega^2 + i c Omega). The discrete
    response is H(Om~) F0 with Om~ / Omega - 1 = eps = tan(h) / h - 1, h = Omega dt / 2;
    256 steps per forcing period give eps = 5.0e-5 < 1e-4. To first order
    |A_num / A - 1| = S eps with S = |d ln|H| / d ln Omega|; asserted <= 1.05 S eps (second
    order margin), and the exact warped FRF (amplitude and phase) to 1e-9. The transient
    (zeta = 0.1, omega = 20 rad/s) has decayed by exp(-37.7) over the 48 periods.
    """
    m, k, zeta = 2.0, 800.0, 0.1
    omega = math.sqrt(k / m)
    c = 2.0 * zeta * m * omega
    F0, Om = 50.0, 0.8 * omega
    N = 256
    period = 2.0 * math.pi / Om
    dt = period / N
    n_periods = 48

    def force(t, out):
        out[0] = F0 * math.sin(Om * t)

    system = LinearSystem([[m]], [[c]], [[k]], force)
    integ, q, _, _ = integrate(system, [0.0], [0.0], dt, n_periods * N)
    x_last = q[-N - 1 : -1, 0]  # last whole period, end point excluded
    t_first = (n_periods - 1) * N * dt
    # Fundamental by direct projection (independent of solver.harmonics).
    psi = Om * (t_first + dt * np.arange(N))
    c1 = 2.0 / N * np.sum(x_last * np.exp(-1j * psi))
    amp_num = abs(c1)

    def H(w):
        return 1.0 / (k - m * w**2 + 1j * c * w)

    h = Om * dt / 2.0
    eps = math.tan(h) / h - 1.0
    assert eps < 1e-4
    amp_exact = abs(H(Om)) * F0
    S = abs((2.0 * m * Om**2 * (k - m * Om**2) - (c * Om) ** 2) / abs(1.0 / H(Om)) ** 2)
    assert abs(amp_num / amp_exact - 1.0) <= 1.05 * S * eps
    assert abs(amp_num / amp_exact - 1.0) > 0.5 * S * eps  # the shift is really there
    # Exact discrete reference, sin forcing = cos(psi - pi/2).
    c_ref = H(Om * (1.0 + eps)) * F0 * np.exp(-0.5j * math.pi)
    assert abs(c1 - c_ref) <= 1e-9 * abs(c_ref)
    assert integ.state.t == pytest.approx(n_periods * period, rel=1e-12)


@pytest.mark.parametrize(
    "beta,gamma", [(0.25, 0.5), (1.0 / 6.0, 0.5), (0.3025, 0.6), (0.5, 1.0), (1.0 / 12.0, 0.5)]
)
@pytest.mark.parametrize("path", ["linear", "newton", "modified"])
def test_matches_naive_twin_mdof(beta, gamma, path):
    """Damped, forced 4-DOF system vs the acceleration-form twin, several (beta, gamma) and
    all three code paths. Tolerance 1e-10 of max|q| (both are exact solutions of the same
    linear recurrence; differences are round-off amplified by the 300-step recursion)."""
    rng = np.random.default_rng(7)
    n = 4
    M = random_spd(rng, n)
    K = random_spd(rng, n, 50.0)
    C = 0.02 * K + 0.1 * M
    amp = rng.standard_normal(n)

    def f_naive(t):
        return amp * math.cos(3.0 * t)

    def force(t, out):
        out[:] = amp * math.cos(3.0 * t)

    q0 = rng.standard_normal(n)
    v0 = rng.standard_normal(n)
    dt, n_steps = 0.02, 300
    _, q_ref, v_ref, a_ref = newmark_linear(M, C, K, f_naive, q0, v0, dt, n_steps, beta, gamma)
    lin = LinearSystem(M, C, K, force)
    system: System = lin if path == "linear" else AsNonlinear(lin)
    params = NewmarkParams(
        beta=beta,
        gamma=gamma,
        tol_residual=1e-11,
        newton="full" if path == "newton" else "modified",
    )
    _, q, v, a = integrate(system, q0, v0, dt, n_steps, params)
    scale = np.max(np.abs(q_ref))
    assert np.max(np.abs(q - q_ref)) <= 1e-10 * scale
    assert np.max(np.abs(v - v_ref)) <= 1e-10 * np.max(np.abs(v_ref))
    assert np.max(np.abs(a - a_ref)) <= 1e-10 * np.max(np.abs(a_ref))


@pytest.mark.parametrize("path", ["linear", "newton"])
def test_gyroscopic_jacobi_integral(path):
    """Point mass on springs in a frame rotating at Omega about z (rotating-frame coordinates):

        m (x'' - 2 Omega y' - Omega^2 x) + kx x = 0,   m (y'' + 2 Omega x' - Omega^2 y) + ky y = 0,

    i.e. M = m I, C = 2 m Omega [[0, -1], [1, 0]] (Coriolis, skew), K = diag(kx, ky) - m Omega^2 I
    (centrifugal softening). The Jacobi integral J = m |v|^2 / 2 + q^T K q / 2 is conserved; so is
    it by the trapezoidal rule since v_bar^T C v_bar = 0 for skew C. Tolerance 1e-12 relative over
    3000 steps; the kinetic share must change (> 10 %) so the exchange is really exercised.
    """
    m, Om, kx, ky = 1.3, 2.0, 40.0, 25.0
    M = m * np.eye(2)
    C = 2.0 * m * Om * np.array([[0.0, -1.0], [1.0, 0.0]])
    K = np.diag([kx, ky]) - m * Om**2 * np.eye(2)
    lin = LinearSystem(M, C, K)
    system: System = lin if path == "linear" else AsNonlinear(lin)
    _, q, v, _ = integrate(system, [0.1, -0.05], [0.3, 0.2], 0.01, 3000)
    kin = 0.5 * m * np.sum(v**2, axis=1)
    J = kin + 0.5 * np.einsum("ti,ij,tj->t", q, K, q)
    assert np.max(np.abs(J / J[0] - 1.0)) <= 1e-12
    assert (kin.max() - kin.min()) > 0.1 * J[0]


# --------------------------------------------------------------------------------------------
# Nonlinear
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "system,x0",
    [(Pendulum(), 2.0), (Duffing(), 1.5)],
    ids=["pendulum", "duffing"],
)
def test_nonlinear_energy_bounded(system, x0):
    """Energy drift of average-acceleration Newmark (trapezoidal rule) on conservative 1-DOF
    nonlinear oscillators m x'' + V'(x) = 0, released from rest at x0 = A.

    Per step, with m dv = -dt (V'_n + V'_{n+1}) / 2 and dx = dt (v_n + v_{n+1}) / 2,
    E_{n+1} - E_n = V(x_{n+1}) - V(x_n) - dx (V'_n + V'_{n+1}) / 2 = -dx^3 V'''(xi) / 12, the
    trapezoidal quadrature error. Over a quarter swing (0 -> A, dx and V''' of one sign; V is even)
    the errors add up to at most max|V'''| (v_max dt)^2 A / 12 (sum |dx| = A, |dx| <= v_max dt);
    the next quarter (V''' same sign, dx reversed) gives them back, so the drift oscillates
    within B = max|V'''| v_max^2 dt^2 A / 12 and is not secular (the trapezoidal rule is conjugate
    to the symplectic midpoint rule, so a modified energy H + O(dt^2) is conserved over long
    times). Asserted: max |E_n - E_0| <= B over ~100 periods; the last tenth of the run no worse
    than the first (to 1 %, non-secular); halving dt divides the drift by 4 +/- 10 % (O(dt^2)).
    v_max = sqrt(2 E0 / m) and max|V'''| on [-A, A] are computed from the closed-form energy.
    """
    if isinstance(system, Pendulum):
        mass = system.m * system.l**2
        mgl = system.m * system.g * system.l
        vppp = mgl * (math.sin(x0) if x0 <= 0.5 * math.pi else 1.0)  # V''' = m g l sin
    else:
        mass = system.m
        vppp = 6.0 * system.k3 * x0
    drifts = []
    for dt in (0.01, 0.005):
        n = round(200.0 / dt)
        _, q, v, _ = integrate(system, [x0], [0.0], dt, n, NewmarkParams(tol_residual=1e-12))
        E = system.energy(q[:, 0], v[:, 0])
        err = np.abs(E - E[0])
        v_max = math.sqrt(2.0 * E[0] / mass)
        B = vppp * (v_max * dt) ** 2 * x0 / 12.0
        assert err.max() <= B
        tenth = n // 10
        assert err[-tenth:].max() <= 1.01 * err[:tenth].max()
        drifts.append(err.max())
    assert 3.6 <= drifts[0] / drifts[1] <= 4.4


def test_newton_converges_quadratically_pendulum():
    """Scalar Newton bound (Taylor with remainder): with dq = -r / r'(q_k),
    |r(q_k + dq)| = |r''(xi)| dq^2 / 2 <= max|r''| r_k^2 / (2 min|r'|^2). For the pendulum step
    residual r(q) = m l^2 a0 q + m g l sin q + const:
    r' = m l^2 a0 + m g l cos q >= m l^2 a0 - m g l, |r''| <= m g l. Checked on every pair of
    successive iterates above the round-off floor (1e-11 N m); at least 50 such pairs must be
    seen. Large dt = 0.1 s so the predictor is poor."""
    p = Pendulum()
    dt = 0.1
    a0 = 1.0 / (0.25 * dt * dt)
    mgl, ml2 = p.m * p.g * p.l, p.m * p.l**2
    bound = mgl / (2.0 * (ml2 * a0 - mgl) ** 2)
    a_init = consistent_initial_acceleration(p, 0.0, [2.5], [0.0])
    integ = NewmarkIntegrator(
        p, State.from_arrays(0.0, [2.5], [0.0], a_init), dt, NewmarkParams(tol_residual=1e-12)
    )
    pairs = 0
    for _ in range(200):
        integ.step()
        h = integ.scratch.residual_history[: integ.last_iterations + 1]
        for rk, rk1 in itertools.pairwise(h):
            if rk1 > 1e-11:
                assert rk1 <= bound * rk**2 * (1.0 + 1e-9)
                pairs += 1
        assert integ.last_iterations <= 4
    assert pairs >= 50


def test_modified_newton_same_solution_more_iterations():
    """Modified Newton (tangent of the predictor) reaches the same trajectory as full Newton to
    1e-9 rad (both converged to tol_residual 1e-12 N m, i.e. |dq| <~ 1e-12 / S ~ 1e-16 rad per
    step) and needs at least as many iterations in total."""
    p = Pendulum()
    full, qf, _, _ = integrate(p, [2.0], [0.0], 0.05, 400, NewmarkParams(tol_residual=1e-12))
    mod, qm, _, _ = integrate(
        p, [2.0], [0.0], 0.05, 400, NewmarkParams(tol_residual=1e-12, newton="modified")
    )
    assert np.max(np.abs(qf - qm)) <= 1e-9
    assert mod.n_iterations >= full.n_iterations
    assert mod.n_factorizations == 400 and full.n_factorizations == full.n_iterations


def test_wrong_tangent_converges_linearly_then_fails():
    """A residual whose K is wrong by a factor (test-only system). For this linear residual the
    Newton error obeys e_{k+1} = (1 - S_true / S_wrong) e_k exactly, so r_{k+1} / r_k = |rho|
    with rho = 1 - (k + a0 m) / (kf k + a0 m); asserted to 1e-6. With max_iter = 6 and
    rho = -0.5 the step fails; the error names the time (s), the iterations and the residual,
    and the state stays at t_n."""
    m, k, dt = 1.0, 1.0e4, 0.015
    a0 = 4.0 / dt**2
    kf = (2.0 * (k + a0 * m) / 3.0 - a0 * m) / k  # S_wrong = 2/3 S_true -> rho = -0.5
    rho = 1.0 - (k + a0 * m) / (kf * k + a0 * m)
    assert rho == pytest.approx(-0.5, rel=1e-12)
    good = WrongTangent(m, k, 1.0)
    bad = WrongTangent(m, k, kf)
    params = NewmarkParams(tol_residual=1e-10, max_iter=6)
    st = State.from_arrays(0.0, [0.01], [0.0], [-k * 0.01 / m])
    ig = NewmarkIntegrator(good, st, dt, params)
    ig.step()
    assert ig.last_iterations == 1  # exact tangent of a linear residual: one correction

    ib = NewmarkIntegrator(bad, st, dt, params)
    with pytest.raises(NewmarkConvergenceError) as excinfo:
        ib.step()
    h = ib.scratch.residual_history
    ratios = h[1:7] / h[0:6]
    assert np.allclose(ratios, abs(rho), rtol=1e-6)
    err = excinfo.value
    assert err.iterations == 6 and err.t == pytest.approx(dt)
    assert err.residual_norm == pytest.approx(h[6])
    msg = str(err)
    assert f"t = {dt:.9g} s" in msg and "6 Newton iterations" in msg
    assert f"{h[6]:.3e}" in msg
    assert ib.state.t == 0.0 and ib.state.q[0] == 0.01  # untouched
    # With a looser max_iter the wrong tangent still converges (slowly), to the right answer.
    ib2 = NewmarkIntegrator(bad, st, dt, NewmarkParams(tol_residual=1e-10, max_iter=60))
    ib2.step()
    assert ib2.last_iterations > 10
    assert ib2.state.q[0] == pytest.approx(ig.state.q[0], abs=1e-12)


def test_divergent_tangent_raises():
    """rho = 1 - S_true / S_wrong = -3 (S_wrong = S_true / 4): iterations diverge; error raised."""
    m, k, dt = 1.0, 1.0e4, 0.015
    a0 = 4.0 / dt**2
    kf = ((k + a0 * m) / 4.0 - a0 * m) / k
    st = State.from_arrays(0.0, [0.01], [0.0], [-k * 0.01 / m])
    ib = NewmarkIntegrator(WrongTangent(m, k, kf), st, dt, NewmarkParams(max_iter=8))
    with pytest.raises(NewmarkConvergenceError, match="did not converge"):
        ib.step()


def test_increment_criterion():
    """With tol_residual = inf only the increment test decides: the wrong-tangent iteration
    (rho = -0.5) stops at the first correction with |dq| <= tol_increment; since
    |e_k| = |dq_k| |rho| / (1 - |rho|) <= |dq_k| there, the accepted q is within tol_increment of
    the exact step (1e-9 m)."""
    m, k, dt = 1.0, 1.0e4, 0.015
    a0 = 4.0 / dt**2
    kf = (2.0 * (k + a0 * m) / 3.0 - a0 * m) / k
    st = State.from_arrays(0.0, [0.01], [0.0], [-k * 0.01 / m])
    exact = NewmarkIntegrator(WrongTangent(m, k, 1.0), st, dt)
    exact.step()
    p = NewmarkParams(tol_residual=math.inf, tol_increment=1e-9, max_iter=60)
    ib = NewmarkIntegrator(WrongTangent(m, k, kf), st, dt, p, q_scale=1.0)
    ib.step()
    assert abs(ib.state.q[0] - exact.state.q[0]) <= 1e-9
    assert ib.last_iterations > 5


# --------------------------------------------------------------------------------------------
# Helpers, validation, allocation
# --------------------------------------------------------------------------------------------


def test_consistent_initial_acceleration():
    """Pendulum: a = -(g / l) sin(theta0) (closed form), 1e-14 relative; linear 5-DOF:
    a = M^-1 (f - C v - K q) by an independent numpy solve, 1e-12 relative."""
    p = Pendulum()
    a = consistent_initial_acceleration(p, 0.0, [1.2], [0.4])
    assert a[0] == pytest.approx(-(p.g / p.l) * math.sin(1.2), rel=1e-14)
    rng = np.random.default_rng(3)
    n = 5
    M, K = random_spd(rng, n), random_spd(rng, n, 10.0)
    C = rng.standard_normal((n, n))
    fv = rng.standard_normal(n)

    def force(t, out):
        out[:] = fv * math.cos(t)

    q, v = rng.standard_normal(n), rng.standard_normal(n)
    a = consistent_initial_acceleration(LinearSystem(M, C, K, force), 0.3, q, v)
    ref = np.linalg.solve(M, fv * math.cos(0.3) - C @ v - K @ q)
    assert np.allclose(a, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


class _RoundOffFloor:
    """``r = q_ddot - 1 +- noise``: the root ``q_ddot = 1`` is only found to the noise 1e-11
    (the round-off of balanced 1e5 N forces, like centrifugal tension in a blade), which
    Newton cannot reduce: the residual alternates at 2e-11."""

    n_dof, is_linear = 1, False
    noise = 1e-11

    def evaluate(self, t, q, q_dot, q_ddot, r_out, M_out, C_out, K_out):
        e = q_ddot[0] - 1.0
        r_out[0] = e + (self.noise if e >= 0.0 else -self.noise)
        if M_out is not None:
            M_out[0, 0] = 1.0


def test_consistent_initial_acceleration_stops_at_the_round_off_floor():
    """Newton cannot push the residual below the round-off of the balanced forces; the
    acceleration is accepted there (within the noise of the exact root) instead of raising."""
    a = consistent_initial_acceleration(_RoundOffFloor(), 0.0, [0.0], [0.0])
    assert a[0] == pytest.approx(1.0, abs=2e-11)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(beta=0.0),
        dict(beta=0.6),
        dict(gamma=0.4),
        dict(gamma=1.1),
        dict(max_iter=0),
        dict(newton="quasi"),
        dict(tol_residual=0.0),
        dict(tol_residual=math.inf, tol_increment=math.inf),
    ],
)
def test_params_validated(kwargs):
    with pytest.raises(ValueError):
        NewmarkParams(**kwargs)


def test_integrator_validates_inputs():
    system = LinearSystem(np.eye(2), np.zeros((2, 2)), np.eye(2))
    with pytest.raises(ValueError, match="n_dof"):
        NewmarkIntegrator(system, State.from_arrays(0.0, [0.0], [0.0], [0.0]), 0.1)
    st = State.from_arrays(0.0, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        NewmarkIntegrator(system, st, -0.1)
    with pytest.raises(ValueError, match="r_scale"):
        NewmarkIntegrator(system, st, 0.1, r_scale=[1.0, 0.0])


def test_dt_change_refactorizes_linear_path():
    """Changing dt mid-run on the linear path equals the twin run in two legs (1e-12)."""
    m, k = 1.0, 9.0
    system = LinearSystem([[m]], [[0.1]], [[k]])
    a0 = consistent_initial_acceleration(system, 0.0, [1.0], [0.0])
    ig = NewmarkIntegrator(system, State.from_arrays(0.0, [1.0], [0.0], a0), 0.01)
    ig.run(50)
    ig.dt = 0.02
    ig.run(50)

    def zero(t):
        return np.zeros(1)

    _, q1, v1, _ = newmark_linear([[m]], [[0.1]], [[k]], zero, [1.0], [0.0], 0.01, 50)
    _, q2, _, _ = newmark_linear([[m]], [[0.1]], [[k]], zero, q1[-1], v1[-1], 0.02, 50)
    assert ig.state.q[0] == pytest.approx(q2[-1, 0], abs=1e-12)
    assert ig.n_factorizations == 2
    assert ig.state.t == pytest.approx(1.5, rel=1e-14)


def test_step_does_not_allocate_matrices():
    """tracemalloc over 20 Newton steps of a 60-DOF system: peak new memory below one n x n
    matrix (28.8 kB), i.e. no matrix temporaries (LAPACK pivots and small tuples only)."""
    n = 60
    rng = np.random.default_rng(0)
    M = random_spd(rng, n)
    K = random_spd(rng, n, 10.0)
    system = AsNonlinear(LinearSystem(M, 0.01 * K, K))
    q0 = rng.standard_normal(n)
    a0 = consistent_initial_acceleration(system, 0.0, q0, np.zeros(n))
    ig = NewmarkIntegrator(system, State.from_arrays(0.0, q0, np.zeros(n), a0), 0.01)
    ig.run(3)  # warm-up (JIT compile, caches)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    ig.run(20)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    assert peak < 8 * n * n
