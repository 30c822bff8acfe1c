"""What the staggered Pitt-Peters coupling costs and what it gets wrong (issue 8, item 3).

The inflow is advanced after each step from the loads of its accepted state
(`solver.aero.coupling`): the step flies on the inflow of its start. Against it, the coupling
converged inside each step, as Newton on blade and inflow together would give: the step is
flown, the inflow it leads to is taken as the step's own, and the step is flown again from
its start with it, until that inflow repeats (to 1e-10). Both fly the trimmed
``stiff-inplane-1rev-absorber`` (5 % absorber damping; the trim of `RotorSimulation.trim`)
at the trimmed controls for ``revolutions`` revolutions from the trimmed periodic state; the
script prints the time per step of each and the change of the periodic loads.

    .venv/bin/python benchmarks/bench_coupling.py [revolutions]
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported

import numpy as np

from solver.flight import TRIM_CHANNELS
from solver.revolution import RevolutionRecorder
from solver.simulation import NO_CHANGE, RotorSimulation
from solver.terms import aerodynamics as aero

PRESET = "stiff-inplane-1rev-absorber"
LAMBDA = slice(aero.INPUT_LAMBDA_0, aero.INPUT_LAMBDA_1C + 1)


def _converged_step(sim: RotorSimulation, tol: float = 1e-10, max_passes: int = 10) -> int:
    """One step with the inflow converged inside it; returns the passes made."""
    inputs = sim.system.aerodynamic_inputs
    assert inputs is not None and sim.inflow is not None
    start = sim.snapshot()
    lam = inputs[LAMBDA].copy()
    for passes in range(1, max_passes + 1):
        sim.step(NO_CHANGE)
        new = sim.inflow.inflow_states
        if passes > 1 and np.max(np.abs(new - lam)) <= tol:
            return passes
        lam = new
        end = sim.snapshot()
        sim.restore(start)
        inputs[LAMBDA] = lam  # the step flies on the inflow it leads to
    sim.restore(end)
    return max_passes


def _loads(sim: RotorSimulation, revolutions: int, converged: bool) -> tuple[dict, float]:
    recorder = RevolutionRecorder(360, channels=TRIM_CHANNELS)
    summary = None
    start = time.perf_counter()
    passes = 0
    for _ in range(revolutions * 360):
        if converged:
            passes += _converged_step(sim)
            out = sim.outputs()
        else:
            out = sim.step(NO_CHANGE)
        done = recorder.push(out)
        summary = done if done is not None else summary
    per_step = (time.perf_counter() - start) / (revolutions * 360) * 1e6
    assert summary is not None
    h, k = summary.harmonics, summary.channels.index
    lag, stroke = k("root_lag_moment_hub_nm"), k("stroke_m")
    loads = {
        "1/rev": float(h.amplitude[1, lag]),
        "2/rev": float(h.amplitude[2, lag]),
        "stroke": float(h.peak_to_peak[stroke]),
    }
    if converged:
        print(f"  inflow converged in {passes / (revolutions * 360):.2f} passes per step")
    return loads, per_step


def main(revolutions: int = 20) -> None:
    sim = RotorSimulation.from_preset(PRESET, 1.0, changes={"aerodynamics.enabled": True})
    result = sim.trim()
    print(f"trimmed: {result.message}")
    trimmed = sim.snapshot()
    staggered, t_staggered = _loads(sim, revolutions, converged=False)
    sim.restore(trimmed)
    converged, t_converged = _loads(sim, revolutions, converged=True)
    print(f"time per step: staggered {t_staggered:.1f} us, converged {t_converged:.1f} us")
    for key in staggered:
        a, b = staggered[key], converged[key]
        print(f"  {key:>7}: staggered {a:10.4f}, converged {b:10.4f}, {100 * (a - b) / b:+.3f} %")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
