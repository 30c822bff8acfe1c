"""The refresh rule of the kept tangent (``NewmarkParams.reuse_budget``, `solver.newmark`).

On the Sec. III blade under the tip force at the shake's tolerance (1e-6 of F0), a stale
tangent needs one correction more than a fresh one. With ``reuse_budget = 0`` (the former
rule) every such step refreshes the tangent; with a budget of 20 extra corrections less than
half as often over the first five periods from rest (the rest are the mid-step refreshes of
the ratio test, which the budget leaves alone), at most one correction more per step on
average, and
the trajectory agrees to the Newton tolerance (both runs meet the same residual test:
1e-6 F0; the root moments agree to 1e-6 of their largest value, measured 3e-7). The
budget is part of the snapshot: restore reproduces the run bit for bit (also covered by
tests/solver/test_simulation.py with the default budget).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.params import Absorber, load_preset
from solver.settings import StepSettings
from solver.simulation import RotorSimulation

F0, F_HZ, STEPS = 1000.0, 5.0, 64


def _run(budget: int, n_steps: int = 320) -> tuple[RotorSimulation, np.ndarray, list[int]]:
    model = load_preset("uniform-blade")
    model = model.with_changes(absorber=Absorber(6.0, 5.0, 0.1, station_m=model.length_m))
    tip = [-1]

    def force(t: float, out: np.ndarray) -> None:
        out[tip[0]] += F0 * math.sin(2.0 * math.pi * F_HZ * t)

    settings = StepSettings(
        stop_test="residual", tol_residual=1e-6, force_scale_n=F0, reuse_budget=budget
    )
    sim = RotorSimulation(
        model, time_step_s=1.0 / (F_HZ * STEPS), settings=settings, applied_force=force
    )
    tip[0] = sim.system.dofs.node_dof(model.n_elements, "v")
    moments, iterations = [], []
    for _ in range(n_steps):
        out = sim.step()
        moments.append(out.root_lag_moment_blade_nm)
        iterations.append(out.newton_iterations)
    return sim, np.array(moments), iterations


def test_a_budget_refreshes_less_often_for_the_same_trajectory() -> None:
    eager, m_eager, it_eager = _run(0)
    frugal, m_frugal, it_frugal = _run(20)
    assert eager.integrator.n_factorizations > 60  # every third step or so
    assert frugal.integrator.n_factorizations <= eager.integrator.n_factorizations / 2
    assert np.mean(it_frugal) <= np.mean(it_eager) + 1.0
    np.testing.assert_allclose(m_frugal, m_eager, rtol=0.0, atol=1e-6 * np.max(np.abs(m_eager)))


def test_the_budget_is_part_of_the_snapshot() -> None:
    sim, _, _ = _run(20, n_steps=40)
    snap = sim.snapshot()
    first = [sim.step().root_lag_moment_blade_nm for _ in range(60)]
    sim.restore(snap)
    assert [sim.step().root_lag_moment_blade_nm for _ in range(60)] == first


def test_negative_budget_is_refused() -> None:
    with pytest.raises(ValueError, match="reuse_budget"):
        StepSettings(reuse_budget=-1)
