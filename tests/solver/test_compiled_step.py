"""The compiled ``newton="reuse"`` step of the blade and the bench Newton tolerance.

1. The compiled residual-only iterations (`solver.newmark.compiled_newton` for the blade) against
   the Python iteration of `NewmarkIntegrator.step` (``compiled=False``; the reference path).
   Both evaluate the same residual kernel and take the same decisions, so they must report the
   same iterations and factorizations and agree to round-off (both correct with the same
   inverse and the same `_neg_matvec`; the tangent path's residual sums in another order). Tolerance
   ``1e-12 max|q|`` (measured <= 4e-15 relative). Cases: the bench blade at 0 and 300 rpm,
   the "rich" blade of ``test_fast_paths`` (hinges, pitch, point masses) with an applied tip
   force, and a mid-step refactorization forced by retuning the absorber under a stale
   tangent.
2. The correction from the explicit inverse (``newton="reuse"``, linear path) against
   ``scipy.linalg.solve`` (1e-10 relative, cond(S) eps), ``_neg_matvec`` against numpy.
3. A failing compiled step raises `NewmarkConvergenceError` with the time level, the number
   of corrections and the scaled residual of the Python path, and leaves the state at t_n.
4. The bench tolerance (`solver.settings.blade_newton_tolerance`) changes the trajectory by much
   less than halving dt does: ratio below 0.05 over 90 steps of the pluck (measured 1e-3 and
   2e-3 at 0 and 300 rpm; reference trajectory to 1e-8 N absolute).
5. ``residual_scale``: the force scale on force DOFs, times the element length on moment DOFs.
6. The packed structural damping of the compiled residual: the modal C_s (2 damped modes) is
   stored as rank-2 factors that reproduce the dense matrix of
   `solver.modes.structural_damping_matrix` to 1e-13 of its largest entry; a full-rank C_s
   falls back to the dense product. Either way the compiled residual-only evaluation equals
   the residual of the tangent path (dense ``C_s @ q_dot``) to 1e-12 relative.
7. With zero cyclic pitch, ``pitch`` (which then skips the azimuth) returns the collective and
   zero rates, as the swashplate formula gives; with cyclic pitch it follows the formula.
8. The contraction stopping test (``stop_test="contraction"``, Hairer & Wanner Sec. IV.8):
   ``contraction_eta`` against Eqs. 8.10-8.12 written out (theta / (1 - theta), inf for theta
   >= 1, ``max(eta_old, eps)^0.8`` on a step's first correction, inf after a mid-step
   refactorization; 1e-15 relative); compiled and Python paths equal (as in 1, also across
   a mid-step refactorization) and never evaluate the residual of the accepted iterate (a
   free correction follows an acceptance on the residual, so eta stays a measured one); the
   failure semantics of 3 (max_iter, non-finite) hold; invalid settings are rejected.
9. The bench contraction setting (`solver.settings.blade_contraction_tolerance`) over one
   revolution (360 steps, 0 and 300 rpm) changes the trajectory by less than 0.02 of the
   dt-halving change (measured 1e-3 and 3e-3, `benchmarks/bench_tolerance.py`; the uniform
   length scale that failed at 300 rpm gave 8e-2), against full Newton to 1e-8 N absolute,
   with fewer residual evaluations than the residual test.
10. The compiled step allocates nothing: over 100 steps the numba runtime makes only the
    dispatcher's adapters of the array arguments, Python less than one n-vector.
"""

from __future__ import annotations

import math
import tracemalloc

import numba
import numpy as np
import pytest
import scipy.linalg
from numba.core.runtime import _nrt_python, rtsys  # type: ignore[attr-defined]

from solver.bench import BENCH_RPM, bench_model, pluck_state
from solver.modes import static_equilibrium, structural_damping_matrix
from solver.newmark import (
    LinearSystem,
    NewmarkConvergenceError,
    NewmarkIntegrator,
    NewmarkParams,
    State,
    _neg_matvec,
    consistent_initial_acceleration,
    contraction_eta,
)
from solver.settings import (
    BLADE_RHO_INF,
    blade_contraction_tolerance,
    blade_newton_tolerance,
)
from solver.system import _BLADE_NEWTON, BladeSystem
from solver.terms.structural_damping import low_rank_factors
from tests.solver.test_fast_paths import _rich_system

DT = 60.0 / BENCH_RPM / 360.0  # s


def _copy(st: State) -> State:
    return State.from_arrays(st.t, st.q, st.q_dot, st.q_ddot)


def _pair(system: BladeSystem, state: State, **kw) -> tuple[NewmarkIntegrator, NewmarkIntegrator]:
    params, r_scale = blade_newton_tolerance(system, **kw)
    fast = NewmarkIntegrator(system, _copy(state), DT, params, r_scale=r_scale)
    slow = NewmarkIntegrator(system, _copy(state), DT, params, r_scale=r_scale, compiled=False)
    return fast, slow


def _assert_same(fast: NewmarkIntegrator, slow: NewmarkIntegrator) -> None:
    assert fast.n_iterations == slow.n_iterations
    assert fast.n_factorizations == slow.n_factorizations
    assert fast.state.t == slow.state.t
    # q_dot = a1 dq + ...: its round-off is a1 (= 2 / dt) times that of q
    q_tol = 1e-12 * float(np.max(np.abs(slow.state.q)))
    assert float(np.max(np.abs(fast.state.q - slow.state.q))) <= q_tol
    qd_tol = 1e-12 * float(np.max(np.abs(slow.state.q_dot))) + slow._a1 * q_tol
    assert float(np.max(np.abs(fast.state.q_dot - slow.state.q_dot))) <= qd_tol


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_compiled_step_equals_python_step(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    fast, slow = _pair(system, pluck_state(system))
    for _ in range(40):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
        np.testing.assert_array_equal(
            np.isnan(fast.scratch.residual_history), np.isnan(slow.scratch.residual_history)
        )
    assert fast.n_factorizations < fast.n_steps / 4  # the compiled iterations really ran


def test_compiled_step_with_applied_force_hinges_and_point_masses() -> None:
    system = _rich_system()
    tip = system.dofs.node_dof(system.model.n_elements, "v")

    def force(t: float, out: np.ndarray) -> None:
        out[tip] += 50.0 * math.sin(2.0 * math.pi * 20.0 * t)

    system.applied_force = force
    n = system.n_dof
    q0 = static_equilibrium(system)
    a0 = consistent_initial_acceleration(system, 0.0, q0, np.zeros(n), tol=1e-9)
    fast, slow = _pair(system, State.from_arrays(0.0, q0, np.zeros(n), a0))
    for _ in range(30):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
    assert abs(fast.state.q[tip] - q0[tip]) > 1e-6  # the force moved the tip


@pytest.mark.parametrize("stop_test", ["residual", "contraction"])
def test_compiled_step_refactorizes_mid_step_like_python(stop_test: str) -> None:
    system = BladeSystem(bench_model(300.0))
    pair = _pair if stop_test == "residual" else _contraction_pair
    fast, slow = pair(system, pluck_state(system), max_iter=30)
    for _ in range(10):
        fast.step()
        slow.step()
    before = fast.n_factorizations
    k_a = system.absorber_stiffness_n_m
    system.absorber_stiffness_n_m = 400.0 * k_a  # the kept tangent is now far off
    for _ in range(3):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
    assert fast.n_factorizations > before
    system.absorber_stiffness_n_m = k_a


def test_inverse_correction_equals_scipy_solve() -> None:
    """``_neg_matvec`` is ``-A x`` (numpy, 1e-13); a "reuse" correction from the getri inverse
    equals ``scipy.linalg.solve(S, -r)`` to cond(S) eps (1e-10 here) and the linear path's
    too, while full Newton keeps the triangular solves (no inverse formed)."""
    rng = np.random.default_rng(5)
    n = 91
    A = np.asfortranarray(rng.standard_normal((n, n)) + n * np.eye(n) * rng.uniform(0.5, 1.5, n))
    x = rng.standard_normal(n)
    out = np.empty(n)
    _neg_matvec(A, x, out)
    assert float(np.max(np.abs(out + A @ x))) <= 1e-13 * float(np.max(np.abs(A @ x)))
    M, C, K = np.eye(n), np.zeros((n, n)), np.ascontiguousarray(A)
    state = State.from_arrays(0.0, np.zeros(n), np.zeros(n), np.zeros(n))
    for newton, linear in (("reuse", False), ("full", True), ("full", False)):
        system = LinearSystem(M, C, K)
        system.is_linear = linear
        ig = NewmarkIntegrator(system, state, DT, NewmarkParams(newton=newton))
        s = ig.scratch
        s.M[...], s.C[...], s.K[...] = M, C, K
        ig._factorize()
        S = K + ig._a1 * C + ig._a0 * M
        s.r[:] = rng.standard_normal(n)
        ref = scipy.linalg.solve(S, -s.r)
        dq = ig._solve_correction()
        assert float(np.max(np.abs(dq - ref))) <= 1e-10 * float(np.max(np.abs(ref)))
        assert ig._use_inverse == (linear or newton == "reuse")
        if ig._use_inverse:
            np.testing.assert_allclose(s.S_inv @ S, np.eye(n), atol=1e-12)


def test_compiled_step_failure_raises_like_python() -> None:
    system = BladeSystem(bench_model(300.0))
    params, r_scale = blade_newton_tolerance(system)
    state = pluck_state(system)
    errors = []
    for compiled in (True, False):
        ig = NewmarkIntegrator(system, _copy(state), DT, params, r_scale=r_scale, compiled=compiled)
        ig.step()  # the tangent is now valid: the next step runs in compiled code
        ig.params = NewmarkParams(tol_residual=1e-14, newton="reuse", max_iter=1)
        st = _copy(ig.state)
        with pytest.raises(NewmarkConvergenceError) as info:
            ig.step()
        assert ig.state.t == st.t
        np.testing.assert_array_equal(ig.state.q, st.q)
        errors.append(info.value)
    fast, slow = errors
    assert fast.t == slow.t == pytest.approx(DT * 2)
    assert fast.iterations == slow.iterations == 1
    assert fast.residual_norm == pytest.approx(slow.residual_norm, rel=1e-6)
    assert fast.residual_norm > 1e-14


def test_compiled_step_non_finite_residual_raises() -> None:
    system = BladeSystem(bench_model(0.0))
    params, r_scale = blade_newton_tolerance(system)
    ig = NewmarkIntegrator(system, pluck_state(system), DT, params, r_scale=r_scale)
    ig.step()
    ig.state.q_dot[0] = math.nan
    with pytest.raises(NewmarkConvergenceError, match="non-finite") as info:
        ig.step()
    assert info.value.iterations == 0 and math.isnan(info.value.residual_norm)
    assert info.value.t == pytest.approx(2 * DT)


def _trajectory(system: BladeSystem, state: State, dt: float, n: int, params, r_scale):
    ig = NewmarkIntegrator(system, _copy(state), dt, params, r_scale=r_scale)
    out = [state.q.copy()]
    for _ in range(n):
        ig.step()
        out.append(ig.state.q.copy())
    return np.array(out)


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_bench_tolerance_error_far_below_truncation_error(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    state = pluck_state(system)
    n = 90
    tight = NewmarkParams(tol_residual=1e-8, newton="reuse", max_iter=30, rho_inf=BLADE_RHO_INF)
    ref = _trajectory(system, state, DT, n, tight, 1.0)
    half = _trajectory(system, state, DT / 2, 2 * n, tight, 1.0)[::2]
    params, r_scale = blade_newton_tolerance(system)
    bench = _trajectory(system, state, DT, n, params, r_scale)
    truncation = float(np.max(np.abs(half - ref)))
    newton = float(np.max(np.abs(bench - ref)))
    assert truncation > 1e-7  # the pluck really moves (tip 1 mm)
    assert newton <= 0.05 * truncation, f"{newton:.2e} vs dt-halving {truncation:.2e}"


def test_residual_scale() -> None:
    system = BladeSystem(bench_model(0.0))
    w = system.residual_scale(100.0)
    kinds = np.array(system.dofs.kinds)
    force = np.isin(kinds, ["u", "v", "w", "y_a"])
    assert np.all(w[force] == 100.0)
    assert np.allclose(w[~force], 100.0 * system.model.length_m / system.model.n_elements)
    assert force.any() and (~force).any()
    with pytest.raises(ValueError):
        system.residual_scale(0.0)


def _residual_paths_agree(system: BladeSystem) -> None:
    n = system.n_dof
    rng = np.random.default_rng(3)
    q = 0.01 * rng.uniform(-1.0, 1.0, n)
    qd = 0.5 * rng.uniform(-1.0, 1.0, n)
    qdd = 5.0 * rng.uniform(-1.0, 1.0, n)
    r_full, r_only = np.zeros(n), np.zeros(n)
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    system.evaluate(0.01, q, qd, qdd, r_full, M, C, K)
    system.evaluate(0.01, q, qd, qdd, r_only, None, None, None)
    assert float(np.max(np.abs(r_only - r_full))) <= 1e-12 * float(np.max(np.abs(r_full)))


def test_modal_structural_damping_packed_aslow_rank_factors() -> None:
    model = bench_model(300.0)
    system = BladeSystem(model)
    dense = structural_damping_matrix(model, system.dofs)  # independent dense build
    factors = low_rank_factors(dense)
    assert factors is not None
    A, B = factors
    assert A.shape == B.shape == (len(model.damping.modes), system.n_dof)
    assert system.structural_damping_rank == len(model.damping.modes) == 2
    assert float(np.max(np.abs(A.T @ B - dense))) <= 1e-13 * float(np.max(np.abs(dense)))
    _residual_paths_agree(system)


def test_full_rank_structural_damping_uses_dense_product() -> None:
    model = bench_model(0.0)
    n = BladeSystem(model).n_dof
    rng = np.random.default_rng(11)
    X = rng.standard_normal((n, n))
    system = BladeSystem(model, structural_damping=X @ X.T)  # full rank
    assert low_rank_factors(system.structural_damping) is None
    assert system.structural_damping_rank == 0 and system.has_structural_damping
    _residual_paths_agree(system)


def test_pitch_without_cyclic_is_the_collective() -> None:
    system = BladeSystem(bench_model(300.0))
    system.controls.collective_rad = 0.1
    assert system.pitch(0.37) == (0.1, 0.0, 0.0)
    system.controls.lateral_cyclic_rad = 0.02
    om = system.rotor_speed_rad_s
    psi = om * 0.37
    theta, theta_d, theta_dd = system.pitch(0.37)
    assert theta == pytest.approx(0.1 + 0.02 * math.cos(psi), rel=1e-14)
    assert theta_d == pytest.approx(-0.02 * om * math.sin(psi), rel=1e-14)
    assert theta_dd == pytest.approx(-0.02 * om * om * math.cos(psi), rel=1e-14)


# ------------------------------------------------------------------ contraction stopping test
def test_contraction_eta_is_hairer_wanner() -> None:
    eps = np.finfo(float).eps
    theta = 0.3 / 2.0
    assert contraction_eta(2, 2, 0.3, 2.0, 0.5) == pytest.approx(theta / (1 - theta), rel=1e-15)
    assert contraction_eta(3, 2, 2.0, 2.0, 0.5) == math.inf  # theta = 1: no contraction
    assert contraction_eta(3, 2, 3.0, 2.0, 0.5) == math.inf
    assert contraction_eta(1, 1, 0.3, 0.0, 0.01) == pytest.approx(0.01**0.8, rel=1e-15)
    assert contraction_eta(1, 1, 0.3, 0.0, 0.0) == pytest.approx(eps**0.8, rel=1e-15)
    assert contraction_eta(3, 1, 0.3, 2.0, 0.01) == math.inf  # first after a refactorization
    assert contraction_eta(3, 2, 0.0, 0.0, 0.01) == 0.0  # exact: nothing left to correct


def _contraction_pair(system: BladeSystem, state: State, **kw):
    params, r_scale, q_scale = blade_contraction_tolerance(system, DT, **kw)
    kw = dict(r_scale=r_scale, q_scale=q_scale)
    return [
        NewmarkIntegrator(system, _copy(state), DT, params, compiled=c, **kw) for c in (True, False)
    ]


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_contraction_compiled_step_equals_python_step(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    fast, slow = _contraction_pair(system, pluck_state(system))
    etas = []
    for _ in range(40):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
        h = fast.scratch.residual_history
        np.testing.assert_array_equal(np.isnan(h), np.isnan(slow.scratch.residual_history))
        # eta = theta / (1 - theta) from a small last increment: round-off ~1e-8 relative
        assert fast.scratch.contraction[1] == pytest.approx(slow.scratch.contraction[1], rel=1e-6)
        # the accepted iterate's residual is never evaluated: accepted on the estimate, or
        # one free correction after the residual test passed (residuals at 0 .. k-1 only)
        assert int(np.count_nonzero(~np.isnan(h))) == fast.last_iterations
        etas.append(fast.scratch.contraction[1])
    # a measured theta after every step: eta stays small (measured <= 0.04; without the free
    # correction it crept to the fallback 1.0 after steps accepted on their residual)
    assert max(etas[10:]) < 0.1


def test_contraction_failure_raises_like_python() -> None:
    system = BladeSystem(bench_model(300.0))
    errors = []
    for ig in _contraction_pair(system, pluck_state(system)):
        ig.step()
        ig.params = NewmarkParams(
            tol_residual=1e-14, newton="reuse", max_iter=1, stop_test="contraction",
            tol_displacement=1e-14,
        )  # fmt: skip
        st = _copy(ig.state)
        with pytest.raises(NewmarkConvergenceError) as info:
            ig.step()
        assert ig.state.t == st.t
        np.testing.assert_array_equal(ig.state.q, st.q)
        errors.append(info.value)
    fast, slow = errors
    assert fast.iterations == slow.iterations == 1
    assert fast.residual_norm == pytest.approx(slow.residual_norm, rel=1e-6)
    ig = _contraction_pair(system, pluck_state(system))[0]
    ig.step()
    ig.state.q_dot[0] = math.nan
    with pytest.raises(NewmarkConvergenceError, match="non-finite"):
        ig.step()


@pytest.mark.parametrize(
    "kw",
    [
        dict(newton="full", tol_displacement=1e-2),
        dict(newton="reuse", tol_displacement=math.inf),
        dict(newton="reuse", tol_displacement=1e-2, contraction_kappa=0.0),
        dict(newton="reuse", tol_displacement=1e-2, contraction_kappa=1.5),
    ],
)
def test_contraction_params_validated(kw) -> None:
    with pytest.raises(ValueError):
        NewmarkParams(stop_test="contraction", **kw)
    with pytest.raises(ValueError):
        NewmarkParams(stop_test="increment")


@pytest.mark.parametrize("rpm", [0.0, 300.0])
def test_contraction_tolerance_error_far_below_truncation_error(rpm: float) -> None:
    system = BladeSystem(bench_model(rpm))
    state = pluck_state(system)
    n = 360  # one revolution at 300 rpm
    tight = NewmarkParams(tol_residual=1e-8, newton="full", max_iter=30, rho_inf=BLADE_RHO_INF)
    ref = _trajectory(system, state, DT, n, tight, 1.0)
    half = _trajectory(system, state, DT / 2, 2 * n, tight, 1.0)[::2]
    params, r_scale, q_scale = blade_contraction_tolerance(system, DT)
    ig = NewmarkIntegrator(system, _copy(state), DT, params, r_scale=r_scale, q_scale=q_scale)
    out, evaluations = [state.q.copy()], 0
    for _ in range(n):
        ig.step()
        out.append(ig.state.q.copy())
        evaluations += int(np.count_nonzero(~np.isnan(ig.scratch.residual_history)))
    truncation = float(np.max(np.abs(half - ref)))
    newton = float(np.max(np.abs(np.array(out) - ref)))
    assert truncation > 1e-7
    assert newton <= 0.02 * truncation, f"{newton:.2e} vs dt-halving {truncation:.2e}"
    # the residual test makes one evaluation per iterate, predictor included
    assert evaluations < ig.n_iterations + n


def test_compiled_step_takes_rebound_state_arrays() -> None:
    """The compiled step reads the state from one buffer (`Scratch.vectors`); a caller that
    rebinds ``state.q`` (etc.) to new arrays must still be stepped from those values, exactly
    as the Python path does."""
    system = BladeSystem(bench_model(300.0))
    fast, slow = _pair(system, pluck_state(system))
    for _ in range(5):
        fast.step()
        slow.step()
    for integrator in (fast, slow):
        st = integrator.state
        st.q = st.q * 1.001  # a new array: the buffer row no longer backs state.q
        st.q_dot = st.q_dot.copy()
    for _ in range(5):
        fast.step()
        slow.step()
        _assert_same(fast, slow)
    assert np.shares_memory(fast.state.q, fast.scratch.vectors)  # rebound to the buffer


def test_compiled_step_allocates_nothing() -> None:
    """100 compiled steps of the bench blade (no factorization among them): the numba runtime
    allocates only the adapters of `_BLADE_NEWTON`'s array arguments (one per array argument
    per call, made by the dispatcher; a kernel's own ``np.empty`` would add to it), and the
    Python side less than one n-vector (8 n bytes, tracemalloc)."""
    system = BladeSystem(bench_model(300.0))
    ig = _contraction_pair(system, pluck_state(system))[0]
    for _ in range(20):
        ig.step()
    n_array_args = sum(isinstance(t, numba.types.Array) for t in _BLADE_NEWTON.signatures[0])
    factorizations = ig.n_factorizations
    _nrt_python.memsys_enable_stats()
    try:
        before = rtsys.get_allocation_stats()
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for _ in range(100):
            ig.step()
        peak = tracemalloc.get_traced_memory()[1] - base
        tracemalloc.stop()
        after = rtsys.get_allocation_stats()
    finally:
        _nrt_python.memsys_disable_stats()
    assert ig.n_factorizations == factorizations  # only the compiled iterations ran
    assert after.alloc - before.alloc == 100 * n_array_args
    assert after.free - before.free == after.alloc - before.alloc
    assert peak < 8 * system.n_dof
