"""Timing of `rotor-sim sweep` (`solver.sweep`) on Dask: what a point costs on a cluster over
the same point in this process, the speed-up from one to two workers, and the warm starts of
a trim sweep (the section "Sweeps on Dask" of benchmarks/README.md).

    .venv/bin/python benchmarks/bench_sweep.py [overhead] [scaling] [warm] [accuracy]
        [--points N]

- ``overhead``: N (default 400) modes points of a 2-element uniform blade (a few
  milliseconds each), serial and on running LocalClusters of 1 and 2 workers (started and
  warmed up before the timing, through ``scheduler=`` their address); the per-point overhead
  is (distributed - serial) / N. Also the start-up: a LocalCluster made and closed, and a
  worker's first point (imports and the compiled kernels loaded from numba's cache).
- ``scaling``: 8 cold trims of the 1/rev absorber rotor (5.9-7.3 Hz), serial, LocalCluster(1)
  and LocalCluster(2) as ``rotor-sim sweep`` runs them (the cluster made and closed inside),
  and on running, warmed-up clusters: the speed-up from 1 to 2 workers, and the CPU times.
- ``warm``: the Fig. 18 sweep (31 tunings, 5.9:7.4:0.05 Hz) on LocalCluster(2), cold,
  warm-started (chains of `solver.sweep.WARM_BLOCK`) and in chains of 4, then serially cold
  and warm: wall and CPU time, revolutions, and how far the warm-started loads are from the
  cold ones.
- ``accuracy`` (not run by default, a few minutes): the same sweep serially, cold and warm,
  against tight trims of every point (periodic to 1e-6, C_T to 1e-7, tilts to 1e-4 deg;
  `RotorSimulation.trim`'s options): which start lands nearer the converged answer.

All of it with one BLAS thread per process. Wall times are of whatever else the machine
runs; on a shared one compare the revolutions and CPU times, and run each section twice.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import psutil
from distributed import Client

from solver.sweep import Vary, local_cluster, run_sweep

ABSORBER = "stiff-inplane-1rev-absorber"
TUNING = "absorber.natural_frequency_hz"


def timed(function: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[float, Any]:
    """(wall time in s, result) of one call."""
    start = time.perf_counter()
    result = function(*args, **kwargs)
    return time.perf_counter() - start, result


def cpu_of_cluster(function: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[float, float]:
    """CPU time (s) of ``function``'s call in this process (client, scheduler, nannies) and in
    the child processes that ended during it (the workers of a LocalCluster it made and
    closed, start-up included): on a shared machine the wall time is mostly the others'."""
    import resource

    own, children = time.process_time(), resource.getrusage(resource.RUSAGE_CHILDREN)
    function(*args, **kwargs)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    workers = after.ru_utime + after.ru_stime - children.ru_utime - children.ru_stime
    return time.process_time() - own, workers


def overhead(n: int) -> None:
    """Per-point cost of Dask on points that cost about nothing themselves."""
    options = {"elements": 2, "count": 2}

    def sweep(count: int, **where: Any) -> list[dict[str, Any]]:
        varies = [Vary("rpm", tuple(float(k) for k in range(count)))]
        return run_sweep("uniform-blade", "modes", varies, options=options, **where)

    sweep(4, workers=0)  # imports and compiled kernels
    serial = min(timed(sweep, n, workers=0)[0] for _ in range(3))
    print(f"modes of a 2-element blade, {n} points")
    print(f"  serial                    {serial:6.2f} s  {1e3 * serial / n:6.2f} ms a point")
    for workers in (1, 2):
        start, cluster = timed(local_cluster, workers)
        try:
            address = cluster.scheduler_address
            first, _ = timed(sweep, 2 * workers, scheduler=address)
            wall = min(timed(sweep, n, scheduler=address)[0] for _ in range(3))
        finally:
            close, _ = timed(cluster.close)
        per_point = 1e3 * wall / n
        print(
            f"  LocalCluster({workers})           {wall:6.2f} s  {per_point:6.2f} ms a point"
            f"  (overhead {per_point - 1e3 * serial / n:+.2f} ms a point)"
        )
        print(
            f"      start {start:.2f} s, first {2 * workers} points (imports, kernels)"
            f" {first:.2f} s, close {close:.2f} s"
        )


def scaling() -> None:
    """Speed-up from one to two workers on trims, cold (no chains between the points)."""
    values = tuple(round(5.9 + 0.2 * k, 12) for k in range(8))
    varies = [Vary(TUNING, values)]

    def sweep(**where: Any) -> tuple[float, list[dict[str, Any]]]:
        return timed(run_sweep, ABSORBER, "trim", varies, warm_start=False, **where)

    sweep(workers=0)  # kernels loaded
    cpu = time.process_time()
    serial, rows = sweep(workers=0)
    cpu = time.process_time() - cpu
    revolutions = sum(r["revolutions"] for r in rows)
    print(f"8 cold trims of {ABSORBER} ({revolutions} revolutions)")
    print(f"  serial                    {serial:6.2f} s  (CPU {cpu:.2f} s)")
    made: dict[int, float] = {}
    for workers in (1, 2):
        rusage: dict[str, Any] = {}

        def run(w: int = workers, out: dict[str, Any] = rusage) -> None:
            out["wall"], out["rows"] = sweep(workers=w)

        own, children = cpu_of_cluster(run)
        made[workers] = rusage["wall"]
        assert [r["revolutions"] for r in rusage["rows"]] == [r["revolutions"] for r in rows]
        print(
            f"  LocalCluster({workers}), made    {made[workers]:6.2f} s  (CPU: workers"
            f" {children:.2f} s, this process {own:.2f} s)"
        )
    print(f"  speed-up 1 -> 2 workers, cluster made inside: {made[1] / made[2]:.2f}")
    running: dict[int, float] = {}
    for workers in (1, 2):
        cluster = local_cluster(workers)
        try:
            where = {"scheduler": cluster.scheduler_address}
            run_sweep(
                ABSORBER, "trim", [Vary(TUNING, values[:workers])], warm_start=False, **where
            )  # every worker's kernels loaded
            processes = [psutil.Process(pid) for pid in Client(cluster).run(os.getpid).values()]
            before = sum(sum(p.cpu_times()[:2]) for p in processes)
            running[workers] = min(sweep(**where)[0] for _ in range(2))
            cpu = (sum(sum(p.cpu_times()[:2]) for p in processes) - before) / 2
        finally:
            cluster.close()
        print(
            f"  LocalCluster({workers}), running {running[workers]:6.2f} s"
            f"  (CPU of the workers {cpu:.2f} s a sweep)"
        )
    print(f"  speed-up 1 -> 2 workers, running clusters:    {running[1] / running[2]:.2f}")


def warm() -> None:
    """The Fig. 18 sweep cold and warm-started on LocalCluster(2)."""
    values = tuple(round(5.9 + 0.05 * k, 12) for k in range(31))
    varies = [Vary(TUNING, values)]
    runs: dict[str, tuple[float, list[dict[str, Any]]]] = {}
    cases: list[tuple[str, dict[str, Any]]] = [
        ("cold", {"warm_start": False}),
        ("warm, chains of 8 (default)", {}),
        ("warm, chains of 4", {"warm_block": 4}),
    ]
    print(f"Fig. 18 sweep: {ABSORBER}, {TUNING} = 5.9:7.4:0.05 (31 trims), LocalCluster(2)")
    for name, options in cases:
        out: dict[str, Any] = {}

        def run(o: dict[str, Any] = options, out: dict[str, Any] = out) -> None:
            out["run"] = timed(run_sweep, ABSORBER, "trim", varies, workers=2, **o)

        own, children = cpu_of_cluster(run)
        runs[name] = out["run"]
        wall, rows = runs[name]
        revolutions = [r["revolutions"] for r in rows]
        warm_count = sum(1 for r in rows if r["warm_started"])
        print(
            f"  {name:28s} {wall:6.2f} s, {sum(revolutions)} revolutions"
            f" (median {statistics.median(revolutions):.0f}, max {max(revolutions)}),"
            f" {warm_count} started warm, {sum(1 for r in rows if not r['converged'])} not trimmed;"
            f" CPU: workers {children:.1f} s, this process {own:.1f} s"
        )
    for name, options in cases[:2]:
        cpu = time.process_time()
        wall, _ = timed(run_sweep, ABSORBER, "trim", varies, workers=0, **options)
        print(f"  serial, {name:20s} {wall:6.2f} s (CPU {time.process_time() - cpu:.2f} s)")
    cold = runs["cold"][1]
    for name, _ in cases[1:]:
        rows = runs[name][1]
        d_theta = max(
            abs(r["controls_deg.theta0"] - c["controls_deg.theta0"])
            for r, c in zip(rows, cold, strict=True)
        )

        def spread(key: str, rows: list[dict[str, Any]] = rows) -> float:
            return max(abs(r[key] / c[key] - 1.0) for r, c in zip(rows, cold, strict=True))

        print(
            f"  {name}: against cold, theta0 within {d_theta:.4f} deg, 1/rev root lag moment"
            f" {100 * spread('root_lag_moment_harmonics.1'):.2f} %,"
            f" 2/rev {100 * spread('root_lag_moment_harmonics.2'):.2f} %"
        )
    best = min(cold, key=lambda r: r["root_lag_moment_harmonics.1"])
    print(
        f"  lowest 1/rev (cold): {best[TUNING]} Hz, {best['root_lag_moment_harmonics.1']:.1f} N m"
    )
    assert math.isfinite(best["root_lag_moment_harmonics.1"])


def accuracy() -> None:
    """Cold and warm-started trims against tight trims of the same points."""
    from solver.commands import resolve_model
    from solver.simulation import RotorSimulation

    values = tuple(round(5.9 + 0.05 * k, 12) for k in range(31))
    varies = [Vary(TUNING, values)]
    runs = {
        "cold": run_sweep(ABSORBER, "trim", varies, workers=0, warm_start=False),
        "warm": run_sweep(ABSORBER, "trim", varies, workers=0),
    }
    tight: list[tuple[float, float, float]] = []
    for value in values:
        model = resolve_model(ABSORBER, {TUNING: value}).with_changes(aerodynamics_enabled=True)
        result = RotorSimulation(model, 1.0).trim(
            model.flight, periodic_rtol=1e-6, thrust_tolerance=1e-7,
            tilt_tolerance_rad=math.radians(1e-4), max_revolutions=600,
        ).to_json()  # fmt: skip
        h = result["root_lag_moment_harmonics"]
        tight.append((result["controls_deg"]["theta0"], h["1"], h["2"]))
    print(f"Fig. 18 sweep, serial, against tight trims (periodic 1e-6) of the {len(values)} points")
    for name, rows in runs.items():
        pairs = list(zip(rows, tight, strict=True))
        d_theta = [abs(r["controls_deg.theta0"] - t[0]) for r, t in pairs]
        e1 = [abs(r["root_lag_moment_harmonics.1"] / t[1] - 1) for r, t in pairs]
        e2 = [abs(r["root_lag_moment_harmonics.2"] / t[2] - 1) for r, t in pairs]
        print(
            f"  {name}: {sum(r['revolutions'] for r in rows)} revolutions; theta0 within"
            f" {max(d_theta):.4f} deg, 1/rev max {100 * max(e1):.2f} % (mean"
            f" {100 * statistics.mean(e1):.2f} %), 2/rev max {100 * max(e2):.2f} % (mean"
            f" {100 * statistics.mean(e2):.2f} %)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sections", nargs="*", default=["overhead", "scaling", "warm"])
    parser.add_argument("--points", type=int, default=400, help="overhead: points")
    args = parser.parse_args()
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} at the start")
    for section in args.sections:
        sections = {"overhead": lambda: overhead(args.points), "scaling": scaling, "warm": warm}
        (sections | {"accuracy": accuracy})[section]()
        print(f"  (load average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
