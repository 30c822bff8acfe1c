"""Tangents kept by azimuth sector (`solver.settings.TANGENTS_PER_REVOLUTION`): the aeroelastic
step with 0 (one kept tangent), 36, 72 and 120 sectors.

For each sector count, on `solver.bench.AEROELASTIC_PRESET` with the air loads at 1 deg:

- ``trimmed``: trimmed (`RotorSimulation.trim`), one revolution flown, then two timed: the
  mean step (us), and the steps grouped by (Newton corrections, factorizations) with their
  count and median (us); the trim's wall time and revolutions;
- ``transient``: from the undeformed blade at the closed-form collective (as the bench did
  before), five revolutions: the mean step and the factorizations per step of each.

    .venv/bin/python benchmarks/bench_tangents.py [trimmed|transient|all] [sectors ...]

Run on a quiet machine; the table in benchmarks/README.md ("Tangents kept by azimuth sector").
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections import defaultdict

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from solver.bench import AEROELASTIC_PRESET
from solver.flight import initial_controls
from solver.simulation import Inputs, RotorSimulation

STEPS_PER_REVOLUTION = 360


def _rotor(sectors: int) -> RotorSimulation:
    return RotorSimulation.from_preset(
        AEROELASTIC_PRESET,
        360.0 / STEPS_PER_REVOLUTION,
        changes={"aerodynamics.enabled": True},
        tangents_per_revolution=sectors,
    )


def trimmed(sectors: int) -> None:
    sim = _rotor(sectors)
    start = time.perf_counter()
    result = sim.trim()
    trim_s = time.perf_counter() - start
    out = sim.step()
    for _ in range(STEPS_PER_REVOLUTION):
        sim.step(out=out)
    ig = sim.integrator
    groups: dict[tuple[int, int], list[float]] = defaultdict(list)
    total = 0.0
    n = 2 * STEPS_PER_REVOLUTION
    for _ in range(n):
        iterations, factorizations = ig.n_iterations, ig.n_factorizations
        begin = time.perf_counter()
        sim.step(out=out)
        elapsed = 1e6 * (time.perf_counter() - begin)
        total += elapsed
        groups[(ig.n_iterations - iterations, ig.n_factorizations - factorizations)].append(elapsed)
    by_kind = ", ".join(
        f"{k} corr. {f} fact.: {len(v)} steps, {statistics.median(v):.1f} us"
        for (k, f), v in sorted(groups.items())
    )
    print(
        f"trimmed, {sectors:3d} sectors: mean {total / n:6.1f} us ({by_kind}); trim "
        f"{trim_s:.2f} s, {result.trim.revolutions} revolutions"
    )


def transient(sectors: int, revolutions: int = 5) -> None:
    sim = _rotor(sectors)
    flight = sim.model.flight
    x0 = initial_controls(sim.model, flight, 0.05, sim.inputs.rotor_speed_rad_s)
    out = sim.step(
        Inputs(
            collective_rad=float(x0[0]),
            advance_ratio=flight.advance_ratio,
            shaft_angle_rad=flight.shaft_angle_rad,
        )
    )
    ig = sim.integrator
    rows = []
    for _ in range(revolutions):
        factorizations = ig.n_factorizations
        begin = time.perf_counter()
        for _ in range(STEPS_PER_REVOLUTION):
            sim.step(out=out)
        mean = 1e6 * (time.perf_counter() - begin) / STEPS_PER_REVOLUTION
        rows.append(
            f"{mean:.1f} us, {(ig.n_factorizations - factorizations) / STEPS_PER_REVOLUTION:.3f}"
        )
    print(f"transient, {sectors:3d} sectors, per revolution (mean, factorizations a step): "
          + "; ".join(rows))  # fmt: skip


if __name__ == "__main__":
    which = sys.argv[1] if len(sys.argv) > 1 else "all"
    counts = [int(a) for a in sys.argv[2:]] or [0, 36, 72, 120]
    if which not in ("trimmed", "transient", "all"):
        raise SystemExit(f"unknown case {which!r}: trimmed, transient or all")
    _rotor(72).step()  # compile once, outside the timings
    for n in counts:
        if which in ("trimmed", "all"):
            trimmed(n)
        if which in ("transient", "all"):
            transient(n)
