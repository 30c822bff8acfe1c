"""Time-step error of the Sec. III shake (`solver.shake.run_shake`) over Fig. 9's range.

Not a test.

The uniform-blade preset (as shipped), the tip force ``1000 sin(10 pi t)`` N and Fig. 9's
absorber (10 kg, damping ratio 0.1, at the tip) tuned from 3 to 7 Hz: for each absorber
frequency and each number of steps per forcing period N, the steady moment ratio, the root
lag moment amplitudes (with absorber, and the bare blade's), and the stroke (forcing-harmonic
amplitude and sample peak to peak). The converged reference of each quantity is the
Richardson extrapolation of the two finest runs, for a second-order integrator

    A_ref = A_2M + (A_2M - A_M) / 3,

and the table gives ``A_N / A_ref - 1`` (%) and the observed order of the three finest runs,
``log2((A_M/4 - A_M/2) / (A_M/2 - A_M))`` where those exist. The cost is that of the whole
sweep at each N (every shake of the sweep, the bare-blade run once, as a sweep's worker keeps
it), in time steps and CPU seconds. The table in ``benchmarks/README.md`` was measured with
it. Usage:
``.venv/bin/python benchmarks/bench_shake_steps.py [N ...]`` (default 64 96 128 192 256 512;
the last two are the reference) ``[--step 0.25]`` (the absorber-frequency spacing, Hz)
``[--repeat 1]`` (sweeps per N, the least CPU time kept).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy is imported
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json
import math
import sys
import time

from solver.commands import resolve_model
from solver.params import Absorber, BladeModel
from solver.shake import forget_baselines, run_shake

FORCE_N, FORCE_HZ = 1000.0, 5.0  # Sec. III
MASS_KG, DAMPING, STATION_M = 10.0, 0.1, 6.0  # Fig. 9's absorber
QUANTITIES = {
    "moment_ratio": "moment ratio",
    "root_lag_moment_amplitude": "moment amplitude",
    "baseline_root_lag_moment_amplitude": "bare-blade amplitude",
    "absorber_stroke_amplitude": "stroke amplitude",
    "absorber_stroke_peak_to_peak": "stroke peak to peak",
}


def measure(steps: list[int], frequencies: list[float], repeat: int = 1) -> dict[str, object]:
    """Every quantity of `QUANTITIES` per N and absorber frequency, the sweep's time steps and
    its CPU time (s, the least of ``repeat`` sweeps; CPU, not wall time: the machine is
    shared, and the runs are single-threaded)."""
    model = resolve_model("uniform-blade")
    values: dict[int, list[dict[str, float]]] = {}
    seconds: dict[int, float] = {}
    time_steps: dict[int, int] = {}
    for n in steps:
        seconds[n] = math.inf
        for _ in range(repeat):
            forget_baselines()
            start = time.process_time()
            values[n], time_steps[n] = _sweep(model, n, frequencies)
            seconds[n] = min(seconds[n], time.process_time() - start)
        print(f"N = {n}: {seconds[n]:.1f} s", file=sys.stderr, flush=True)
    return {
        "frequencies_hz": frequencies,
        "values": values,
        "seconds": seconds,
        "steps": time_steps,
    }


def _sweep(
    model: BladeModel, n: int, frequencies: list[float]
) -> tuple[list[dict[str, float]], int]:
    """The quantities at each absorber frequency, N = ``n``, and the time steps taken."""
    rows, count = [], 0
    for f_a in frequencies:
        result = run_shake(
            model,
            force_amplitude_n=FORCE_N,
            force_frequency_hz=FORCE_HZ,
            absorber=Absorber(MASS_KG, f_a, DAMPING, STATION_M),
            steps_per_period=n,
        ).to_dict()
        count += result["steps"]
        rows.append({k: float(result[k]) for k in QUANTITIES})
    return rows, count


def report(data: dict[str, object]) -> str:
    """The Markdown tables: the largest and per-frequency errors against the reference."""
    freqs: list[float] = data["frequencies_hz"]  # type: ignore[assignment]
    values: dict[int, list[dict[str, float]]] = data["values"]  # type: ignore[assignment]
    seconds: dict[int, float] = data["seconds"]  # type: ignore[assignment]
    time_steps: dict[int, int] = data["steps"]  # type: ignore[assignment]
    steps = sorted(values)
    coarse, fine = steps[-2], steps[-1]
    ref = [
        {
            k: values[fine][i][k] + (values[fine][i][k] - values[coarse][i][k]) / 3.0
            for k in QUANTITIES
        }
        for i in range(len(freqs))
    ]

    def err(n: int, i: int, k: str) -> float:
        return 100.0 * (values[n][i][k] / ref[i][k] - 1.0)

    shown = steps[:-1]
    triples = [n for n in steps if 2 * n in values and 4 * n in values]
    halves = [n for n in shown if n // 2 in values]
    lines = [
        f"Largest |error| over f_a = {freqs[0]:g}..{freqs[-1]:g} Hz (%), against Richardson "
        f"of N = {coarse} and {fine}; cost: the sweep's time steps and CPU time, against "
        f"N = {shown[0]}",
        "",
        "| N | " + " | ".join(QUANTITIES.values()) + " | time steps | CPU time (s) | cost |",
        "|---" * (len(QUANTITIES) + 4) + "|",
    ]
    for n in shown:
        worst = [max(abs(err(n, i, k)) for i in range(len(freqs))) for k in QUANTITIES]
        lines.append(
            f"| {n} | "
            + " | ".join(f"{w:.3f}" for w in worst)
            + f" | {time_steps[n]} | {seconds[n]:.1f} | {seconds[n] / seconds[shown[0]]:.2f} |"
        )
    lines += [
        "",
        "Moment-ratio error (%) per absorber frequency (Hz), the reference ratio, the observed",
        "order, and the Richardson estimate from N/2 and N over the true error at N",
        "",
        "| f_a | ref | "
        + " | ".join(f"N={n}" for n in shown)
        + " | order | "
        + " | ".join(f"est/true N={n}" for n in halves)
        + " |",
        "|---" * (len(shown) + 3 + len(halves)) + "|",
    ]
    for i, f_a in enumerate(freqs):
        order = "-"
        if triples:
            n = triples[-1]
            d1 = values[2 * n][i]["moment_ratio"] - values[n][i]["moment_ratio"]
            d2 = values[4 * n][i]["moment_ratio"] - values[2 * n][i]["moment_ratio"]
            order = f"{math.log2(d1 / d2):.2f}" if d1 * d2 > 0 else "-"
        estimates = []
        for n in halves:  # the reported estimate at N, (A_N/2 - A_N) / (3 A_N), over the true
            a_n, a_half = values[n][i]["moment_ratio"], values[n // 2][i]["moment_ratio"]
            estimate = 100.0 * (a_half - a_n) / (3.0 * a_n)
            estimates.append(f"{estimate / err(n, i, 'moment_ratio'):.2f}")
        lines.append(
            f"| {f_a:g} | {ref[i]['moment_ratio']:.5f} | "
            + " | ".join(f"{err(n, i, 'moment_ratio'):+.3f}" for n in shown)
            + f" | {order} | "
            + " | ".join(estimates)
            + " |"
        )
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    spacing, repeat = 0.25, 1
    if "--step" in argv:
        at = argv.index("--step")
        spacing = float(argv[at + 1])
        argv = argv[:at] + argv[at + 2 :]
    if "--repeat" in argv:
        at = argv.index("--repeat")
        repeat = int(argv[at + 1])
        argv = argv[:at] + argv[at + 2 :]
    steps = [int(a) for a in argv] or [64, 96, 128, 192, 256, 512]
    count = round(4.0 / spacing) + 1
    frequencies = [round(3.0 + spacing * k, 9) for k in range(count)]
    data = measure(sorted(steps), frequencies, repeat)
    print(report(data))
    print(json.dumps(data))


if __name__ == "__main__":
    main(sys.argv[1:])
