"""Shooting for periodic states (solver.periodic) on the uniform blade under the Sec. III force.

The case: the uniform blade without structural damping (``damping.ratio = 0``) under the tip
force ``1000 sin(10 pi t)`` N, 16 steps per period (cheap; the physics of 64 steps is checked
in `tests/solver/test_shake.py` against the closed form). Its free vibration never decays, so
the march from rest never settles and the state after 4 periods is far from periodic (scaled
period defect about 1).

References:

- the definition of a periodic state itself: marching on from the returned snapshot repeats it
  period after period (three consecutive periods within the criterion, measured 3e-10);
- the reason the auxiliary acceleration ``a`` is part of the shot state: restarting from the
  same (q, q_dot, q_ddot) with `RotorSimulation.set_state` (``a = q_ddot``) misses the orbit by
  3e-4, six orders more;
- the convergence record: Newton's defects decrease, every iteration is reported, the counts
  add up; a solve that cannot converge is reported, not raised.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from solver.overrides import apply_changes
from solver.params import load_preset
from solver.periodic import (
    PeriodicState,
    ShootingIteration,
    find_periodic_state,
    shooting_settings,
)
from solver.shake import shake_settings, tip_force
from solver.simulation import RotorSimulation, Snapshot

N = 16  # steps per period
F0, F_HZ = 1000.0, 5.0


def _simulation(shooting: bool) -> RotorSimulation:
    model = apply_changes(load_preset("uniform-blade"), {"damping.ratio": 0.0})
    settings = shake_settings(F0)
    return RotorSimulation(
        model,
        time_step_s=1.0 / (F_HZ * N),
        settings=shooting_settings(settings) if shooting else settings,
        applied_force=tip_force(model, F0, F_HZ),
    )


@pytest.fixture(scope="module")
def start() -> Snapshot:
    """The march's state after 4 periods from rest."""
    march = _simulation(shooting=False)
    for _ in range(4 * N):
        march.step()
    return march.snapshot()


@pytest.fixture(scope="module")
def solved(start: Snapshot) -> tuple[PeriodicState, list[ShootingIteration]]:
    seen: list[ShootingIteration] = []
    result = find_periodic_state(_simulation(shooting=True), N, start, progress=seen.append)
    return result, seen


def _rows(sim: RotorSimulation) -> np.ndarray:
    return sim.snapshot().state_vector().reshape(4, -1)


def _peaks(sim: RotorSimulation, snapshot: Snapshot) -> np.ndarray:
    """Scale of each block (q, q_dot, q_ddot, a): its largest entry over one period from
    ``snapshot`` (the state at t_0 alone may be small: here q is near a zero crossing)."""
    sim.restore(snapshot)
    peak = np.zeros(4)
    for _ in range(N):
        sim.step()
        peak = np.maximum(peak, np.max(np.abs(_rows(sim)), axis=1))
    return peak


def test_converges_with_a_record(
    solved: tuple[PeriodicState, list[ShootingIteration]], start: Snapshot
) -> None:
    result, seen = solved
    assert result.converged and result.defect <= result.tol == 1e-8
    assert result.iterations[0].defect > 0.1  # far from periodic at the start
    assert list(result.iterations) == seen  # progress after the start and every iteration
    defects = [it.defect for it in result.iterations]
    assert all(b < a for a, b in itertools.pairwise(defects))
    assert 2 <= result.newton_iterations <= 6
    assert result.period_maps == result.iterations[-1].period_maps <= 80
    assert sum(it.krylov_products for it in result.iterations) == result.period_maps - 1 - (
        len(result.iterations) - 1
    ) - sum(it.halvings for it in result.iterations)
    assert result.steps == N * result.period_maps
    assert result.state.t == pytest.approx(start.time_s, abs=1e-12)
    assert "period defect" in result.message


def test_the_fixed_point_is_an_orbit_of_the_march(
    solved: tuple[PeriodicState, list[ShootingIteration]],
) -> None:
    """Restore and march: every period returns to the state (q, q_dot, q_ddot and a) within
    the criterion 1e-8 of each block's scale (measured 3e-10). Restarted from the same q,
    q_dot, q_ddot with set_state (a = q_ddot) it misses by more than 1e-5 (measured 3e-4)."""
    result, _ = solved
    sim = _simulation(shooting=True)
    z = result.snapshot.state_vector().reshape(4, -1)
    peak = _peaks(sim, result.snapshot)
    sim.restore(result.snapshot)
    for _ in range(3):
        for _ in range(N):
            sim.step()
        assert np.all(np.max(np.abs(_rows(sim) - z), axis=1) / peak < 1e-8)
    sim.set_state(result.state)
    for _ in range(N):
        sim.step()
    assert np.max(np.max(np.abs(_rows(sim) - z), axis=1) / peak) > 1e-5


def test_start_from_a_state(solved: tuple[PeriodicState, list[ShootingIteration]]) -> None:
    """A State as the start (a = its q_ddot) converges to the same periodic state."""
    result, _ = solved
    sim = _simulation(shooting=True)
    again = find_periodic_state(sim, N, result.state)
    assert again.converged
    z0 = result.snapshot.state_vector().reshape(4, -1)
    z1 = again.snapshot.state_vector().reshape(4, -1)
    assert np.all(np.max(np.abs(z1 - z0), axis=1) / _peaks(sim, result.snapshot) < 1e-7)


def test_no_convergence_is_reported(start: Snapshot) -> None:
    """One Newton iteration cannot reach 1e-14: converged False, the message says so, the
    best iterate is returned (better than the start) and the simulation is left at it."""
    sim = _simulation(shooting=True)
    result = find_periodic_state(sim, N, start, tol=1e-14, max_iterations=1)
    assert not result.converged
    assert result.message.startswith("no convergence in 1 Newton iterations")
    assert result.defect < result.iterations[0].defect
    assert result.newton_iterations == 1
    np.testing.assert_array_equal(sim.state.q, result.state.q)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        (dict(steps_per_period=0), ValueError),
        (dict(steps_per_period=16.0), TypeError),
        (dict(tol=float("nan")), ValueError),
        (dict(tol=0.0), ValueError),
    ],
)
def test_invalid_arguments(start: Snapshot, kwargs: dict, error: type) -> None:
    args: dict = dict(steps_per_period=N, start=start)
    args.update(kwargs)
    with pytest.raises(error):
        find_periodic_state(_simulation(shooting=True), **args)
