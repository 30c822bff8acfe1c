"""Fast paths of the time step: residual-only evaluation and Newton tangent reuse.

1. ``BladeSystem.evaluate`` without tangent outputs runs other kernels (the generated
   residual-only inertial kernels of ``solver/_codegen_inertia.py``, the force-only elastic
   element) than with tangents. Reference: the residual of the full path (the tangent kernels,
   an independent symbolic derivation and code path of the same forces). Tolerance 1e-12
   relative to ``max |r|`` (the two differ by round-off only: measured 1e-22 .. 1e-16).
2. A partial tangent request (``M`` only, as in ``consistent_initial_acceleration``) returns the
   same matrix as a full request (same code path: exact equality).
3. ``newton="reuse"`` converges to the solution of full Newton within the tolerance. From the
   same state at ``t_n``, both solutions satisfy ``|r_i| <= tol``, so (r smooth, the two within
   round-off of each other) ``|q_reuse - q_full|_inf <= ||S^-1||_inf * 2 tol`` with ``S`` the
   effective tangent at the solution; asserted with a factor 2 for the variation of ``S``
   between the two points. Reference: a fresh full-Newton integrator started from a copy of
   the state. The converged state is also re-evaluated independently (``|r| <= tol``).
4. The reuse bookkeeping on a 1-DOF Duffing oscillator: one factorization for many steps of a
   mildly nonlinear motion; a fresh tangent after a ``dt`` change, ``invalidate_tangent`` and a
   failed step; a next-step refresh exactly when a stale step needed more corrections than
   ``max(reuse_max_iter, n_fresh)``; a mid-step refactorization when the system changes under
   a stale tangent, and the same solution as full Newton within ``2 tol / min S`` (exact
   bound for one DOF: mean value theorem, ``S = k + 3 k3 q^2 + a1 c + a0 m >= a0 m``).
5. The force-only elastic element equals f_E of the element with tangent (exact equality: the
   same floating-point operations).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from solver.bench import bench_model, pluck_state
from solver.newmark import (
    NewmarkConvergenceError,
    NewmarkIntegrator,
    NewmarkParams,
    State,
)
from solver.params import Absorber, Hinge, Hinges, PointMass, Rotor, load_preset
from solver.system import BladeSystem

RPM300 = 300.0 * 2.0 * math.pi / 60.0  # rad/s


def _rich_system() -> BladeSystem:
    """300 rpm, free lag / sprung flap and pitch hinges with offsets and precone, pretwist, cg
    offset, trapeze stiffness, absorber with an initial offset, two point masses, pitch."""
    base = load_preset("uniform-blade").with_changes(n_elements=5)
    hinges = Hinges(
        d_of_m=0.15,
        d_fl_m=0.1,
        d_lp_m=0.05,
        precone_rad=math.radians(2.5),
        flap=Hinge("sprung", 2.0e4, 50.0),
        lag=Hinge("free", 0.0, 800.0),
        pitch=Hinge("sprung", 5.0e3, 10.0),
    )
    seg = dataclasses.replace(
        base.segments[0],
        x_end_m=6.0 - hinges.root_offset_m,
        cg_offset_m=0.02,
        ea_ka2_nm2=2.0e4,
        pretwist_rad=math.radians(-8.0),
    )
    model = base.with_changes(
        segments=(seg,),
        hinges=hinges,
        rotor=Rotor(radius_m=6.0, rotor_speed_rad_s=RPM300, n_blades=4, chord_m=0.4),
        absorber=Absorber(6.0, 6.6, 0.05, 5.1, initial_offset_m=0.04),
        point_masses=(PointMass(3.0, 5.7, 0.05), PointMass(1.5, 2.0)),
    )
    system = BladeSystem(model)
    system.controls.collective_rad = math.radians(8.0)
    system.controls.lateral_cyclic_rad = math.radians(2.0)
    system.controls.longitudinal_cyclic_rad = math.radians(-3.0)
    return system


CASES = {
    "nonrotating-absorber": lambda: BladeSystem(bench_model(0.0)),
    "rotating-absorber": lambda: BladeSystem(bench_model(300.0)),
    "rich": _rich_system,
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_residual_only_path_equals_full_path(case: str) -> None:
    system = CASES[case]()
    n = system.n_dof
    rng = np.random.default_rng(7)
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    for t in (0.0, 0.0123):
        q = 0.03 * rng.uniform(-1.0, 1.0, n)
        qd = 0.3 * rng.uniform(-1.0, 1.0, n)
        qdd = 3.0 * rng.uniform(-1.0, 1.0, n)
        r_full = np.zeros(n)
        r_only = np.zeros(n)
        system.evaluate(t, q, qd, qdd, r_full, M, C, K)
        system.evaluate(t, q, qd, qdd, r_only, None, None, None)
        err = np.max(np.abs(r_only - r_full)) / np.max(np.abs(r_full))
        assert err <= 1e-12, f"{case}, t = {t}: residual-only path differs by {err:.2e}"


def test_partial_tangent_request_matches_full() -> None:
    system = _rich_system()
    n = system.n_dof
    rng = np.random.default_rng(3)
    q, qd, qdd = (0.03 * rng.uniform(-1.0, 1.0, n) for _ in range(3))
    r = np.zeros(n)
    full = [np.zeros((n, n)) for _ in range(3)]
    system.evaluate(0.01, q, qd, qdd, r, *full)
    for which in range(3):
        outs: list[np.ndarray | None] = [None, None, None]
        outs[which] = np.full((n, n), np.nan)  # must be overwritten completely
        system.evaluate(0.01, q, qd, qdd, r, *outs)
        np.testing.assert_array_equal(outs[which], full[which])


def _inverse_inf_norm(integ: NewmarkIntegrator) -> float:
    s = integ.scratch
    S = s.K + integ._a1 * s.C + integ._a0 * s.M
    return float(np.max(np.sum(np.abs(np.linalg.inv(S)), axis=1)))


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_reuse_converges_to_full_newton_solution(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    n = system.n_dof
    tol = 1e-6
    dt = 60.0 / 300.0 / 360.0
    reuse = NewmarkIntegrator(
        system, pluck_state(system), dt, NewmarkParams(tol_residual=tol, newton="reuse")
    )
    for _ in range(40):
        reuse.step()
    assert reuse.n_factorizations < reuse.n_steps / 2  # the tangent is really reused
    r = np.zeros(n)
    for _ in range(5):
        st = reuse.state
        full = NewmarkIntegrator(
            system,
            State.from_arrays(st.t, st.q, st.q_dot, st.q_ddot),
            dt,
            NewmarkParams(tol_residual=tol, newton="full"),
        )
        full.step()
        reuse.step()
        bound = 2.0 * _inverse_inf_norm(full) * 2.0 * tol
        diff = float(np.max(np.abs(reuse.state.q - full.state.q)))
        assert diff <= bound, f"|q_reuse - q_full| = {diff:.3e} > {bound:.3e}"
        assert reuse.state.t == full.state.t
        st = reuse.state
        system.evaluate(st.t, st.q, st.q_dot, st.q_ddot, r, None, None, None)
        assert np.max(np.abs(r)) <= tol


class Duffing:
    """r = m q'' + c q' + k q + k3 q^3 - F cos(w t) (1 DOF, SI units)."""

    n_dof = 1
    is_linear = False

    def __init__(self, k3: float = 2.0e4) -> None:
        self.m, self.c, self.k, self.k3 = 2.0, 0.3, 800.0, k3
        self.F, self.w = 5.0, 15.0

    def evaluate(self, t, q, qd, qdd, r, M, C, K) -> None:
        x = q[0]
        r[0] = (self.m * qdd[0] + self.c * qd[0] + self.k * x + self.k3 * x**3) - self.F * math.cos(
            self.w * t
        )
        if M is not None:
            M[0, 0] = self.m
        if C is not None:
            C[0, 0] = self.c
        if K is not None:
            K[0, 0] = self.k + 3.0 * self.k3 * x * x


def _duffing(newton: str, dt: float = 0.01, **kw) -> tuple[NewmarkIntegrator, Duffing]:
    p = NewmarkParams(tol_residual=1e-10, newton=newton, **kw)
    system = Duffing()
    state = State.from_arrays(0.0, [0.05], [0.0], [0.0])
    return NewmarkIntegrator(system, state, dt, p), system


def test_reuse_keeps_one_factorization_and_refreshes_when_told() -> None:
    ig, _ = _duffing("reuse", reuse_max_iter=20)  # refresh only when told or when slow
    for _ in range(50):
        ig.step()
    assert ig.n_factorizations == 1
    ig.dt = 0.005  # a0, a1 change: the factorization is invalid
    ig.step()
    assert ig.n_factorizations == 2
    ig.step()
    assert ig.n_factorizations == 2
    ig.invalidate_tangent()
    ig.step()
    assert ig.n_factorizations == 3


def test_reuse_refreshes_after_a_failed_step() -> None:
    ig, duffing = _duffing("reuse", reuse_max_iter=20)
    for _ in range(5):
        ig.step()
    assert ig.n_factorizations == 1
    ig.params = NewmarkParams(tol_residual=1e-10, newton="reuse", max_iter=1)
    duffing.k3 = 1.0e9  # strongly nonlinear: one correction cannot converge
    t_n = ig.state.t
    with pytest.raises(NewmarkConvergenceError):
        ig.step()
    assert ig.state.t == t_n and ig.n_factorizations == 1
    ig.params = NewmarkParams(tol_residual=1e-10, newton="reuse", reuse_max_iter=20)
    duffing.k3 = 2.0e4
    ig.step()
    assert ig.n_factorizations == 2  # fresh tangent at the predictor after the failure


def test_reuse_refactorizes_mid_step_and_matches_full_newton() -> None:
    ig, duffing = _duffing("reuse", reuse_max_iter=20)  # only the ratio test can refresh
    for _ in range(20):
        ig.step()
    assert ig.n_factorizations == 1
    duffing.k3 = 5.0e6  # the kept tangent is now far off: slow contraction
    st = ig.state
    ref = NewmarkIntegrator(
        Duffing(k3=5.0e6),
        State.from_arrays(st.t, st.q, st.q_dot, st.q_ddot),
        ig.dt,
        NewmarkParams(tol_residual=1e-10, newton="full"),
    )
    ig.step()
    ref.step()
    assert ig.n_factorizations >= 2  # refreshed inside the step (r_k > 0.1 r_{k-1})
    s_min = ig._a0 * duffing.m  # S = k + 3 k3 q^2 + a1 c + a0 m >= a0 m
    assert abs(ig.state.q[0] - ref.state.q[0]) <= 2.0 * 1e-10 / s_min


@pytest.mark.parametrize(
    "kwargs", [dict(reuse_ratio=0.0), dict(reuse_ratio=1.0), dict(reuse_max_iter=0)]
)
def test_reuse_parameters_validated(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        NewmarkParams(**kwargs)


def test_force_only_elastic_element_equals_full_element() -> None:
    """`_element_elastic_force` (precomputed shape matrices, gradient only) against the f_E of
    `_element_elastic` (same floating-point operations: exact equality), pretwist and trapeze
    term included, at random element states."""
    from solver.structure.element import (
        N_DOF,
        N_VAR,
        _element_elastic,
        _element_elastic_force,
        _shape_matrix,
        element_work,
    )
    from solver.structure.quadrature import gauss_legendre

    length = 0.7
    xi, w = (np.ascontiguousarray(a) for a in gauss_legendre(6))
    S_g = np.zeros((xi.size, N_VAR, N_DOF))
    for k in range(xi.size):
        _shape_matrix(float(xi[k]), length, S_g[k])
    rng = np.random.default_rng(11)
    props = np.tile([1.0e8, 1.875e5, 1.848e6, 8.157e4, 2.0e4], (xi.size, 1))
    twist = np.linspace(0.1, -0.05, xi.size)
    f_full, f_only = np.zeros(N_DOF), np.zeros(N_DOF)
    for _ in range(3):
        q_e = 0.02 * rng.uniform(-1.0, 1.0, N_DOF)
        _element_elastic(
            q_e, length, xi, w, props, twist, f_full, np.zeros((N_DOF, N_DOF)), element_work()
        )
        _element_elastic_force(
            q_e, S_g, w * length, props, twist, f_only, np.zeros(N_VAR), np.zeros(N_VAR)
        )
        np.testing.assert_array_equal(f_only, f_full)


def test_reuse_refreshes_when_stale_steps_cost_more_than_fresh_ones() -> None:
    """Bookkeeping of the next-step refresh rule on the Duffing oscillator (ratio refresh
    disabled): a stale step with more corrections than max(reuse_max_iter, n_fresh) makes
    the next step start fresh; one with no more keeps the tangent."""
    ig, _ = _duffing("reuse", reuse_ratio=0.999)
    history = []
    for _ in range(60):
        before = ig.n_factorizations
        ig.step()
        history.append((ig.last_iterations, ig.n_factorizations - before))
    assert history[0][1] == 1
    n_fresh = history[0][0]
    kinds = set()
    for (its, fac), (_, next_fac) in itertools.pairwise(history):
        if fac == 1:
            n_fresh = its
            continue
        slow = its > max(ig.params.reuse_max_iter, n_fresh)
        kinds.add(slow)
        assert next_fac == (1 if slow else 0)
    assert kinds == {True, False}  # both branches exercised
