"""The compiled reuse-Newton iterations are the integrator's, generic over the system.

`solver.newmark.compiled_newton` compiles the iterations of `solver.newmark._newton_reuse`
for a system's residual. Checked here:

1. Two toy systems (a Duffing oscillator and a linear one, each with its own compiled
   residual) stepped through their own specializations in one process agree with the
   Python iterations of `NewmarkIntegrator` (``compiled=False``) to round-off (1e-12
   relative), with the same corrections and factorizations, and the accept hook sees the
   converged iterate: each specialization calls its own residual.
2. A specialization is cached across processes: a second process loads the blade's
   (`solver.system._BLADE_NEWTON`) from the cache and compiles nothing.
3. A name is bound once: binding it again to other functions, or a name that is not an
   identifier, is refused.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pytest

from solver.newmark import NewmarkIntegrator, NewmarkParams, State, compiled_newton


@numba.njit(cache=True)
def _duffing_residual(floats, ints, q, qd, qdd, r):  # pragma: no cover - numba
    m, c, k, k3, force = floats[0], floats[1], floats[2], floats[3], floats[4]
    for i in range(q.shape[0]):
        r[i] = m * qdd[i] + c * qd[i] + k * q[i] + k3 * q[i] ** 3 - force


@numba.njit(cache=True)
def _linear_residual(floats, ints, q, qd, qdd, r):  # pragma: no cover - numba
    m, c, k, force = floats[0], floats[1], floats[2], floats[4]
    for i in range(q.shape[0]):
        r[i] = m * qdd[i] + c * qd[i] + k * q[i] - force


@numba.njit(cache=True)
def _record_accept(floats, ints, q, out_floats, out_ints, out):  # pragma: no cover - numba
    out_ints[0] += 1
    out[0, 0] = q[0]
    return True


class _Oscillator:
    """``m q'' + c q' + k q + k3 q^3 = F sin(w t)``, one DOF, with compiled iterations."""

    is_linear = False
    n_dof = 1

    def __init__(self, k3: float) -> None:
        self.m, self.c, self.k, self.k3 = 2.0, 0.3, 50.0, k3
        self.floats = np.array([self.m, self.c, self.k, k3, 0.0])
        self.ints = np.zeros(1, dtype=np.int64)
        self.accepted = np.zeros(1, dtype=np.int64)
        self.last_q = np.zeros((1, 1))
        if k3 == 0.0:
            self.compiled_newton = compiled_newton("test_linear", _linear_residual, _record_accept)
        else:
            self.compiled_newton = compiled_newton(
                "test_duffing", _duffing_residual, _record_accept
            )

    def force(self, t: float) -> float:
        return 40.0 * math.sin(9.0 * t)

    def evaluate(self, t, q, q_dot, q_ddot, r_out, M_out, C_out, K_out) -> None:
        r_out[0] = (
            self.m * q_ddot[0]
            + self.c * q_dot[0]
            + self.k * q[0]
            + self.k3 * q[0] ** 3
            - self.force(t)
        )
        if M_out is not None:
            M_out[0, 0] = self.m
        if C_out is not None:
            C_out[0, 0] = self.c
        if K_out is not None:
            K_out[0, 0] = self.k + 3.0 * self.k3 * q[0] ** 2

    def compiled_arguments(self, t1: float):
        self.floats[4] = self.force(t1)
        return self.floats, self.ints, np.zeros(0), self.accepted, self.last_q


@pytest.mark.parametrize("k3", [0.0, 4.0e4])
def test_compiled_iterations_of_a_toy_system_equal_the_python_ones(k3: float) -> None:
    params = NewmarkParams(tol_residual=1e-9, newton="reuse", rho_inf=0.9)
    runs = []
    for compiled in (True, False):
        system = _Oscillator(k3)
        start = State.from_arrays(0.0, [0.05], [0.0], [-(system.k * 0.05 + k3 * 0.05**3) / 2.0])
        ig = NewmarkIntegrator(system, start, 2e-3, params, compiled=compiled)
        q = []
        for _ in range(300):
            ig.step()
            q.append(ig.state.q[0])
            if ig.last_step_compiled:  # the accept hook saw the committed iterate
                assert system.last_q[0, 0] == ig.state.q[0]
        runs.append((np.array(q), ig.n_iterations, ig.n_factorizations, system.accepted[0]))
    (fast, it_f, lu_f, accepted), (slow, it_s, lu_s, none) = runs
    assert (it_f, lu_f) == (it_s, lu_s)
    assert accepted > 250 and none == 0  # the compiled iterations did run
    assert float(np.max(np.abs(fast - slow))) <= 1e-12 * float(np.max(np.abs(slow)))
    if k3 != 0.0:  # the hardening spring changes the motion: its own residual ran
        linear = _Oscillator(0.0)
        start = State.from_arrays(0.0, [0.05], [0.0], [-(linear.k * 0.05) / 2.0])
        ig = NewmarkIntegrator(linear, start, 2e-3, params)
        for _ in range(300):
            ig.step()
        assert abs(ig.state.q[0] - fast[-1]) > 1e-3


def test_blade_iterations_are_loaded_from_the_cache() -> None:
    script = textwrap.dedent(
        """
        from solver.bench import bench_model, bench_simulation
        from solver.system import _BLADE_NEWTON
        sim = bench_simulation(bench_model(300.0))
        for _ in range(30):
            sim.step()
        stats = _BLADE_NEWTON.stats
        print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
        """
    )
    for _ in range(2):  # the first run may compile (a fresh clone); the second must not
        done = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, check=True
        )
    hits, misses = (int(x) for x in done.stdout.split())
    assert (hits, misses) == (1, 0)


def test_a_name_is_bound_once() -> None:
    first = compiled_newton("test_duffing", _duffing_residual, _record_accept)
    assert compiled_newton("test_duffing", _duffing_residual, _record_accept) is first
    with pytest.raises(ValueError, match="already bound"):
        compiled_newton("test_duffing", _linear_residual, _record_accept)
    with pytest.raises(ValueError, match="identifier"):
        compiled_newton("not a name", _linear_residual, _record_accept)
