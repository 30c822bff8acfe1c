"""The trimmed loads do not depend on the azimuth step (issue 8, item 3), nor on the staggering
of the Pitt-Peters coupling (`solver.aero.coupling`: the inflow advanced after each step from
its loads), as docs/aeroelastic-rotor.md states them.

1. Halving the step from 1 deg to 0.5 deg changes the trimmed periodic loads of the 1/rev
   absorber rotor by less than 1 %, and by the changes the docs state. Both trims are run to
   tolerances ten times tighter than the default (C_T within 1e-6, tilts within 0.001 deg,
   periodic to 2e-4), so that the comparison sees the step, not where inside the default
   tolerances each trim stopped; such a trim repeats to about a tenth of what a default one
   does (0.2 % of the 1/rev, 3 % of the 2/rev), which bounds how far round-off on another
   machine moves each change: 0.02, 0.3 and 0.03 percentage points (1/rev, 2/rev, stroke).
2. A trim at the default tolerances is within the docs' bounds of the tight one; flown on from
   it, the staggered coupling and the coupling converged inside every step (each step flown
   again with the inflow it leads to until that repeats, as `benchmarks/bench_coupling.py`)
   give periodic loads within the docs' bound after four revolutions, in the passes a step the
   docs state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.flight import TRIM_CHANNELS
from solver.revolution import RevolutionRecorder
from solver.simulation import NO_CHANGE, RotorSimulation
from solver.terms import aerodynamics as aero
from tests.stated import DOCS, stated

PRESET = "stiff-inplane-1rev-absorber"
DOC = DOCS / "aeroelastic-rotor.md"
TIGHT = {
    "periodic_rtol": 2e-4,
    "thrust_tolerance": 1e-6,
    "tilt_tolerance_rad": math.radians(0.001),
}


def _trim(azimuth_step_deg: float, **tolerances: float) -> tuple[RotorSimulation, dict]:
    sim = RotorSimulation.from_preset(
        PRESET, azimuth_step_deg, changes={"aerodynamics.enabled": True}
    )
    result = sim.trim(**tolerances)  # type: ignore[arg-type]
    assert result.converged, result.message
    data = result.to_json()
    h = data["root_lag_moment_harmonics"]
    loads = {
        "1/rev root lag": h["1"],
        "2/rev root lag": h["2"],
        "stroke p-p": data["absorber_stroke_peak_to_peak"],
        "offset mean": data["absorber_offset_mean"],
        "tip lag mean": data["tip_lag_moment_mean"],
    }
    return sim, loads


def _percent(a: float, b: float) -> float:
    return 100.0 * abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def tight() -> dict[str, float]:
    """The loads of the tight trim at 1 deg."""
    return _trim(1.0, **TIGHT)[1]


@pytest.mark.slow
def test_halving_the_azimuth_step_changes_the_trimmed_loads_by_less_than_one_percent(
    tight: dict[str, float],
) -> None:
    coarse, fine = tight, _trim(0.5, **TIGHT)[1]
    for key in coarse:
        assert abs(coarse[key] - fine[key]) <= 0.01 * abs(fine[key]), (key, coarse[key], fine[key])
    changes = stated(
        DOC,
        "halving the step from 1 deg to 0.5 deg changes the trimmed 1/rev root lag moment by"
        " (N) %, the 2/rev by (N) % and the stroke by (N) %",
    )
    keys, spreads = ("1/rev root lag", "2/rev root lag", "stroke p-p"), (0.02, 0.3, 0.03)
    for figure, key, spread in zip(changes, keys, spreads, strict=True):
        change = _percent(coarse[key], fine[key])
        assert abs(change - figure) <= figure.resolution + spread, (key, change)


def _converged_step(sim: RotorSimulation, tol: float = 1e-10, max_passes: int = 10) -> int:
    """One step with the inflow converged inside it (`benchmarks/bench_coupling.py`'s): the
    passes it took."""
    inputs = sim.system.aerodynamic_inputs
    assert inputs is not None and sim.inflow is not None
    lambdas = slice(aero.INPUT_LAMBDA_0, aero.INPUT_LAMBDA_1C + 1)
    start, lam = sim.snapshot(), inputs[lambdas].copy()
    for passes in range(1, max_passes + 1):
        sim.step(NO_CHANGE)
        new = sim.inflow.inflow_states
        if passes > 1 and np.max(np.abs(new - lam)) <= tol:
            return passes
        lam, end = new, sim.snapshot()
        sim.restore(start)
        inputs[lambdas] = lam
    sim.restore(end)
    return max_passes


def _flown_on(sim: RotorSimulation, revolutions: int, converged: bool) -> tuple[np.ndarray, int]:
    """The 1/rev and 2/rev root lag moment and the stroke of the last of ``revolutions``, and
    the steps' passes."""
    recorder = RevolutionRecorder(360, channels=TRIM_CHANNELS)
    passes, summary = 0, None
    for _ in range(revolutions * 360):
        if converged:
            passes += _converged_step(sim)
            out = sim.outputs()
        else:
            out = sim.step(NO_CHANGE)
        summary = recorder.push(out) or summary
    assert summary is not None
    lag, stroke = (TRIM_CHANNELS.index(c) for c in ("root_lag_moment_hub_nm", "stroke_m"))
    h = summary.harmonics
    return np.array([h.amplitude[1, lag], h.amplitude[2, lag], h.peak_to_peak[stroke]]), passes


@pytest.mark.slow
def test_the_default_trim_and_the_coupling_converged_in_every_step(
    tight: dict[str, float],
) -> None:
    one_rev, two_rev = stated(
        DOC,
        "the loads of a trim at the defaults are within (N) % (1/rev) and (N) % (2/rev) of those"
        " of a trim ten times tighter",
    )
    sim, loads = _trim(1.0)
    assert _percent(loads["1/rev root lag"], tight["1/rev root lag"]) <= one_rev
    assert _percent(loads["2/rev root lag"], tight["2/rev root lag"]) <= two_rev
    passes_per_step, bound = stated(
        DOC, "until that repeats, (N) passes a step), the periodic loads of the trimmed rotor"
        " differ by less than (N) %",
    )  # fmt: skip
    trimmed = sim.snapshot()
    staggered, _ = _flown_on(sim, 4, converged=False)
    sim.restore(trimmed)
    converged, passes = _flown_on(sim, 4, converged=True)
    assert passes_per_step.holds(passes / (4 * 360))
    change = 100.0 * np.abs(staggered - converged) / np.abs(converged)
    assert np.all(change < bound), change
