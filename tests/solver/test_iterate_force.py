"""Applied forces and the Newton iterate (`solver.system`, module docstring).

1. ``applied_force(t, out)`` sees the time only: the compiled iterations keep it, and a step
   on a kept tangent evaluates it once (a step that refreshes the tangent once more, for the
   tangent evaluation).
2. ``iterate_force(t, q, q_dot, q_ddot, out)`` is called with the Newton iterate: within one
   step it sees the predictor and the corrected iterates (different q). A system with one
   has no compiled iterations; every step runs the Python ones.
3. A lag-hinge spring written as an iterate force on a free lag hinge gives the motion of the
   sprung hinge (the term `solver.terms.hinges`): from the same state, 120 steps after a
   collective change agree to 1e-9 of the hinge angle's excursion (measured 3e-12; both
   converged to 1e-10 of the blade weight; the iterate force's stiffness is not in the Newton
   matrix, which changes the Newton path, not the solution), and the static equilibria to
   1e-8 (that Newton's own tolerance).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from solver.newmark import State
from solver.params import BladeModel, Hinge, StructuralDamping
from solver.settings import StepSettings
from solver.shake import tip_force
from solver.simulation import NO_CHANGE, Inputs, RotorSimulation
from solver.system import BladeSystem
from tests.solver.test_system import RPM300, _hinged

K_LAG = 5.0e3  # N m/rad: a fifth of the centrifugal lag stiffness of the free hinge at 300 rpm


def _lag_model(mode: str) -> BladeModel:
    """A lag hinge (sprung with K_LAG, or free) with offsets, 300 rpm, no structural damping
    (C_s is defined on the blade's own hinges, which differ)."""
    model = _hinged("locked", "free", "locked", RPM300)
    lag = Hinge(mode, K_LAG if mode == "sprung" else 0.0, 800.0)  # type: ignore[arg-type]
    hinges = dataclasses.replace(model.hinges, lag=lag)
    return model.with_changes(hinges=hinges, damping=StructuralDamping())


def model_dofs(model: BladeModel):
    return BladeSystem(model, structural_damping=np.zeros((0, 0))).dofs


def test_applied_force_is_evaluated_once_per_step_and_kept_by_compiled_steps() -> None:
    model = _lag_model("sprung")
    force = tip_force(model, 200.0, 5.0)
    calls = []

    def counted(t: float, out: np.ndarray) -> None:
        calls.append(t)
        force(t, out)

    sim = RotorSimulation(model, 1.0, applied_force=counted)
    ig, kept = sim.integrator, 0
    for _ in range(40):
        before, factorizations = len(calls), ig.n_factorizations
        sim.step()
        if ig.last_step_compiled and ig.n_factorizations == factorizations:
            assert len(calls) == before + 1  # once, at t_{n+1}, for every iterate
            assert calls[-1] == sim.time_s
            kept += 1
    assert kept >= 30


def test_iterate_force_sees_the_iterates_on_the_python_iterations() -> None:
    model = _lag_model("free")
    zeta = int(model_dofs(model).hinge_index[1])
    seen: list[float] = []

    def spring(t: float, q: np.ndarray, q_dot: np.ndarray, q_ddot: np.ndarray, out) -> None:
        seen.append(float(q[zeta]))
        out[zeta] -= K_LAG * q[zeta]

    sim = RotorSimulation(model, 1.0, iterate_force=spring)
    assert sim.system.compiled_newton is None and sim.system.iterate_force is spring
    sim.step()
    seen.clear()
    sim.step(Inputs(collective_rad=math.radians(4.0)))
    assert not sim.integrator.last_step_compiled
    assert len(set(seen)) >= 2  # the predictor and at least one corrected iterate
    assert seen[-1] != seen[0]


def test_lag_spring_as_an_iterate_force_equals_the_hinge_term() -> None:
    sprung, free = _lag_model("sprung"), _lag_model("free")
    zeta = int(model_dofs(free).hinge_index[1])

    def spring(t: float, q: np.ndarray, q_dot: np.ndarray, q_ddot: np.ndarray, out) -> None:
        out[zeta] -= K_LAG * q[zeta]

    settings = StepSettings(tol_residual=1e-10, stop_test="residual", max_iter=40)
    a = RotorSimulation(sprung, 1.0, settings=settings)
    b = RotorSimulation(free, 1.0, settings=settings, iterate_force=spring)
    assert a.system.dofs.hinge_index[1] == zeta
    # the static equilibria, each to static_equilibrium's 1e-9 of the largest force (measured
    # 7e-10 apart: the iterate force's stiffness is not in that Newton matrix either)
    assert float(np.max(np.abs(b.state.q - a.state.q))) <= 1e-8
    st = a.state
    b = RotorSimulation(
        free, 1.0, settings=settings, iterate_force=spring,
        initial_state=State.from_arrays(st.t, st.q, st.q_dot, st.q_ddot),
    )  # fmt: skip
    qa, qb = [], []
    for k in range(120):
        inputs = Inputs(collective_rad=math.radians(6.0)) if k == 0 else NO_CHANGE
        a.step(inputs)
        b.step(inputs)
        qa.append(a.state.q[zeta])
        qb.append(b.state.q[zeta])
    excursion = float(np.ptp(np.array(qa)))
    difference = float(np.max(np.abs(np.array(qa) - np.array(qb))))
    assert excursion > 1e-5  # the collective moves the lag hinge
    assert difference <= 1e-9 * excursion
