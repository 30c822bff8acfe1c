"""Time of `solver.modes.compute_modes` against the 8 ms goal (not a test).

Times the call of issue 7,
``compute_modes(load_preset("stiff-inplane-baseline").with_changes(n_elements=20), 31.4159,
10)``, and the same blade with its own 10 elements, for the default eigensolver (shift-invert
Arnoldi, ``method="krylov"``) and the former dense path (QZ on the whole 2n x 2n pencil,
``method="dense"``). Each call is timed alone, after a warm-up (the numba kernels compile or
load from their cache on first use), repeated, and reported as the median and the fastest of
the repeats (wall time), with the dense / Krylov ratio. ``--pieces`` also times the parts of
one Krylov call on the 20-element blade.

Usage: ``.venv/bin/python benchmarks/bench_modes.py [repeats] [--pieces]`` (default 41), on a
quiet machine; BLAS is held to one thread ("one core").
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

from solver import damping
from solver.modes import (
    _krylov_eigenpairs,
    compute_modes,
    linearized_about_equilibrium,
    modes_of,
)
from solver.params import load_preset
from solver.system import BladeSystem

GOAL_MS = 8.0
"""Issue 7 goal for the 20-element call, with the Coriolis terms."""
OMEGA = 31.4159  # rad/s, the issue's call


def wall_ms(fun: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median and minimum wall time of one call of ``fun`` (ms), after one warm-up call."""
    fun()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fun()
        times.append((time.perf_counter() - start) * 1e3)
    return statistics.median(times), min(times)


def pieces(repeats: int) -> None:
    """Median time (ms) of the parts of one Krylov call on the 20-element blade."""
    model = load_preset("stiff-inplane-baseline").with_changes(n_elements=20)
    spun = model.with_rotor_speed(OMEGA)
    none = np.zeros((0, 0))
    system = BladeSystem(damping.bare_blade(spun), structural_damping=none)
    C_s = damping.structural_damping_matrix(spun, system.dofs, lambda *_, **__: system)
    system.set_rotor_speed(OMEGA, 0.0)
    _, M, C, K = linearized_about_equilibrium(system)
    C = C + C_s
    parts = {
        "BladeSystem set-up": lambda: BladeSystem(
            damping.bare_blade(spun), structural_damping=none
        ),
        "structural damping (bare-blade modes)": lambda: damping.structural_damping_matrix(
            spun, system.dofs, lambda *_, **__: system
        ),
        "equilibrium Newton + tangents": lambda: linearized_about_equilibrium(system),
        "shift-invert Arnoldi": lambda: _krylov_eigenpairs(M, C, K, 10),
        "modes_of (Arnoldi, tolerances, labels)": lambda: modes_of(M, C, K, system.dofs, OMEGA, 10),
        "modes_of, dense QZ": lambda: modes_of(M, C, K, system.dofs, OMEGA, 10, method="dense"),
    }
    print("\npieces of the 20-element call (median ms):")
    for name, fun in parts.items():
        n = repeats if "dense" not in name else max(3, repeats // 8)
        print(f"  {name:40s} {wall_ms(fun, n)[0]:8.3f}")


def main(argv: list[str]) -> None:
    repeats = int(next((a for a in argv if not a.startswith("--")), "41"))
    base = load_preset("stiff-inplane-baseline")
    print(f"compute_modes(stiff-inplane-baseline, {OMEGA} rad/s, 10 modes), wall time (ms)")
    print(f"{'elements':>8} {'n_dof':>6} {'method':>7} {'median':>8} {'min':>8}  ratio")
    for elements in (20, 10):
        model = base.with_changes(n_elements=elements)
        n_dof = BladeSystem(model).n_dof
        results = {}
        for method in ("krylov", "dense"):
            n = repeats if method == "krylov" else max(5, repeats // 8)
            results[method] = wall_ms(
                lambda m=model, meth=method: compute_modes(m, OMEGA, 10, method=meth), n
            )
        ratio = results["dense"][0] / results["krylov"][0]
        for method, (median, best) in results.items():
            tail = f"  {ratio:.0f}x" if method == "dense" else ""
            print(f"{elements:>8} {n_dof:>6} {method:>7} {median:8.2f} {best:8.2f}{tail}")
    median_20 = wall_ms(
        lambda: compute_modes(base.with_changes(n_elements=20), OMEGA, 10), repeats
    )[0]
    print(
        f"\n20 elements, Krylov: {median_20:.2f} ms median, goal {GOAL_MS:g} ms "
        f"({median_20 / GOAL_MS:.2f} of it)"
    )
    if "--pieces" in argv:
        pieces(repeats)


if __name__ == "__main__":
    main(sys.argv[1:])
