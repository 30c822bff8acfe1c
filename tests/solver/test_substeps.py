"""``RotorSimulation.step(..., substeps=n)``: one azimuth step as n Newmark steps of dt / n,
the retry of a failed step.

References: (1) the same rotor stepped at half the azimuth step (two plain steps of dt / 2
are the same Newmark steps; they differ only by the Newton iterations' tolerance); (2) the
state before the step (a substep that fails rolls the whole step back); (3) with air loads,
the inflow coupling advances once per azimuth step, so the next plain steps go on on the same
whole-step grid.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from solver.simulation import (
    MAX_SUBSTEPS,
    Inputs,
    RotorSimulation,
    StepFailedError,
)

PRESET = "stiff-inplane-1rev-absorber"


def test_two_substeps_equal_two_steps_at_half_the_azimuth_step() -> None:
    tight: dict[str, Any] = {"tol_residual": 1e-9, "tol_displacement": 1e-9}  # to round-off
    coarse = RotorSimulation.from_preset(PRESET, 4.0, **tight)
    fine = RotorSimulation.from_preset(PRESET, 2.0, **tight)
    pitch = Inputs(collective_rad=math.radians(6.0), longitudinal_cyclic_rad=-0.03)
    coarse.step(pitch, substeps=2)
    fine.step(pitch)
    fine.step()
    for _ in range(29):
        coarse.step(substeps=2)
        fine.step()
        fine.step()
    assert coarse.time_s == pytest.approx(fine.time_s, rel=1e-13)
    q_c, q_f = coarse.state.q, fine.state.q
    # Newton stops at a tolerance: the two runs' iterates differ at that level (1e-13 m
    # measured; 1.3e-7 m at the default tolerances)
    assert np.max(np.abs(q_c - q_f)) <= 1e-10 * np.max(np.abs(q_f))
    assert coarse.dt == pytest.approx(4.0 / 2.0 * fine.dt, rel=1e-15)  # back at the full dt


def test_a_failing_substep_rolls_the_whole_step_back(monkeypatch: pytest.MonkeyPatch) -> None:
    sim = RotorSimulation.from_preset(PRESET, 4.0)
    sim.step(Inputs(collective_rad=0.1))
    before = sim.snapshot()
    calls = []
    real = sim._integrate

    def integrate(out):  # the second substep fails, as a diverging Newton would
        calls.append(sim.time_s)
        if len(calls) == 2:
            raise StepFailedError(sim.time_s, 12, 1.0, "no Newton convergence")
        return real(out)

    monkeypatch.setattr(sim, "_integrate", integrate)
    with pytest.raises(StepFailedError):
        sim.step(Inputs(collective_rad=0.12), substeps=2)
    assert calls[1] > calls[0]  # the first substep was taken, then undone
    after = sim.snapshot()
    assert after.integrator.t == before.integrator.t
    np.testing.assert_array_equal(after.integrator.vectors, before.integrator.vectors)
    assert after.inputs == before.inputs  # the new collective not in force
    assert sim.dt == before.integrator.dt
    monkeypatch.undo()
    twin = RotorSimulation.from_preset(PRESET, 4.0)
    twin.step(Inputs(collective_rad=0.1))
    np.testing.assert_array_equal(sim.step().deflections, twin.step().deflections)


def test_substeps_with_air_loads_keep_the_revolution_grid() -> None:
    changes = {"aerodynamics.enabled": True}
    sim = RotorSimulation.from_preset(PRESET, 6.0, changes=changes)
    plain = RotorSimulation.from_preset(PRESET, 6.0, changes=changes)
    finer = RotorSimulation.from_preset(PRESET, 3.0, changes=changes)
    pitch = Inputs(collective_rad=math.radians(6.0))
    for k in range(120):  # two revolutions, one step of them cut into 4
        a = sim.step(pitch if k == 0 else Inputs(), substeps=4 if k == 30 else 1)
        b = plain.step(pitch if k == 0 else Inputs())
        finer.step(pitch if k == 0 else Inputs())
        c = finer.step()
    assert a.time_s == pytest.approx(b.time_s, rel=1e-13)
    assert sim.azimuth_rad == pytest.approx(4.0 * math.pi, rel=1e-12)
    # one of 120 steps integrated finer moves the loads by less than integrating all of them
    # at half the step does (the time-discretization error of the run)
    for name in ("root_lag_moment_blade_nm", "root_flap_moment_blade_nm", "thrust_coefficient"):
        one, run = getattr(a, name) - getattr(b, name), getattr(c, name) - getattr(b, name)
        assert 0.0 < abs(one) < 0.5 * abs(run), name


@pytest.mark.parametrize("bad", [0, -1, MAX_SUBSTEPS + 1])
def test_substeps_out_of_range_are_refused(bad: int) -> None:
    sim = RotorSimulation.from_preset(PRESET, 4.0)
    with pytest.raises(ValueError, match="substeps must be in"):
        sim.step(substeps=bad)
    with pytest.raises(TypeError, match="substeps must be an integer"):
        sim.step(substeps=2.0)  # type: ignore[arg-type]
    assert sim.time_s == 0.0
