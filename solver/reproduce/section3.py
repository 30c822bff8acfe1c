"""Table 2 and Figs. 8-16 (paper Sec. III): the nonrotating uniform blade of Table 1 (the
``uniform-blade`` preset, as shipped: rotary inertias in, 1 % damping on 1L and 2L) under a
tip lag force ``1000 sin(10 pi t)`` N, with and without a tip absorber.

The swept points are `solver.commands.shake_command` runs (steady states, `solver.shake`) on
the cluster of `solver.reproduce.runs.Runs`; the time histories (Figs. 8, 14, 15) march from
rest with the shake's own set-up (`solver.reproduce.runs.shake_history`). The references
these numbers are tested against: tests/solver/test_shake.py (exact frequency-domain beam,
tests/reference/absorber_beam.py) and tests/solver/test_modes_nonrotating.py.
"""

from __future__ import annotations

from typing import Any

from solver.params import Absorber
from solver.reproduce.core import Claim, Data, Figure, axes, failures, good, save
from solver.reproduce.runs import Runs, shake_history

PRESET = "uniform-blade"
FORCE_N = 1000.0  # Sec. III: F = 1000 sin(10 pi t) N
FORCE_HZ = 5.0
LENGTH_M = 6.0  # Table 1
TIP = 6.0

TABLE2_PAPER = {"1F": 2.22, "2F": 13.2, "1L": 6.68, "2L": 41.8, "1T": 23.8}
"""Paper Table 2 (Hz)."""

TABLE2_REASON = (
    "docs/solver-conventions.md (note on Table 2) and tests/solver/test_modes_nonrotating.py: "
    "our frequencies are the exact Rayleigh-beam values of Table 1 (0.03 % FE error); the "
    "paper's 13.2 / 41.8 Hz come out with Table 1's two section mass moments swapped (0.2 kg m "
    "in flap, 0.05 in lag), and its 1F = 2.22 Hz follows from no reading of Table 1 "
    "(Euler-Bernoulli 2.128 Hz)"
)


# ------------------------------------------------------------------------------ Table 2
def _table2(runs: Runs, resolution: str) -> Data:
    from solver.commands import modes_command

    data = modes_command(PRESET, count=8)
    ours = {m["label"]: m["frequency_hz"] for m in data["modes"]}
    return {
        "unit": "Hz",
        "rows": [{"mode": k, "paper": v, "ours": ours[k]} for k, v in TABLE2_PAPER.items()],
        "n_elements": data["n_elements"],
    }


def plot_table(
    data: Data, path: Any, title: str, columns: list[str], cells: list[list[str]]
) -> None:
    """A table drawn as an image (the paper's tables as PNG files)."""
    fig, ax = axes(size=(1.45 * len(columns), 0.42 * (len(cells) + 2)))
    a = ax[0, 0]
    a.axis("off")
    table = a.table(cellText=cells, colLabels=columns, loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.scale(1.0, 1.4)
    a.set_title(title, fontsize=10)
    save(fig, path)


def _plot_table2(data: Data, path: Any) -> None:
    cells = [
        [
            r["mode"],
            f"{r['paper']:g}",
            f"{r['ours']:.3f}",
            f"{100.0 * (r['ours'] / r['paper'] - 1.0):+.2f} %",
        ]
        for r in data["rows"]
    ]
    plot_table(
        data,
        path,
        "Table 2: first five frequencies of the uniform blade (Hz)",
        ["Mode", "paper (Hz)", "ours (Hz)", "difference"],
        cells,
    )


def _table2_claim(mode: str) -> Claim:
    paper = TABLE2_PAPER[mode]
    return Claim(
        f"Table 2, {mode}",
        f"{paper:g} Hz",
        paper,
        "Hz",
        (paper * 0.995, paper * 1.005),
        "0.5 % (the modes ladder's, tests/solver/test_modes_nonrotating.py)",
        lambda d: next(r["ours"] for r in d["rows"] if r["mode"] == mode),
        TABLE2_REASON,
    )


# ------------------------------------------------------------------------------ sweeps
def _options(**absorber: float) -> dict[str, float]:
    base = {
        "force_amplitude": FORCE_N,
        "force_frequency": FORCE_HZ,
        "absorber_mass": 6.0,
        "absorber_frequency": 5.0,
        "absorber_damping": 0.1,
        "absorber_station": TIP,
    }
    return base | absorber


GRIDS: dict[str, dict[str, list[float]]] = {
    "absorber_frequency": {
        "coarse": [3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0],
        "paper": [2.0 + 0.25 * k for k in range(25)],
    },
    "absorber_mass": {
        "coarse": [2.0, 4.0, 6.0, 8.0, 10.0, 12.0],
        "paper": [float(k) for k in range(1, 16)],
    },
    "absorber_damping": {
        "coarse": [0.0, 0.05, 0.1, 0.2, 0.3, 0.5],
        "paper": [round(0.025 * k, 3) for k in range(21)],
    },
    "absorber_station": {
        "coarse": [2.0, 3.0, 4.0, 5.0, 6.0],
        "paper": [1.0 + 0.25 * k for k in range(21)],
    },
}


def _sweep(field: str, label: str, **fixed: float) -> Any:
    def compute(runs: Runs, resolution: str) -> Data:
        options = _options(**fixed)
        rows = runs.sweep("shake", PRESET, field, GRIDS[field][resolution], options, label)
        ok = good(rows)
        return {
            "field": field,
            "fixed": {k: v for k, v in options.items() if k != field},
            "x": [r[field] for r in ok],
            "moment_ratio": [r["moment_ratio"] for r in ok],
            "stroke_peak_to_peak_m": [r["absorber_stroke_peak_to_peak"] for r in ok],
            "root_lag_moment_amplitude_nm": [r["root_lag_moment_amplitude"] for r in ok],
            "baseline_root_lag_moment_amplitude_nm": [
                r["baseline_root_lag_moment_amplitude"] for r in ok
            ],
            "failed": failures(rows, field),
        }

    return compute


XLABEL = {
    "absorber_frequency": "absorber natural frequency $f_a$ (Hz)",
    "absorber_mass": "absorber mass $m_a$ (kg)",
    "absorber_damping": r"absorber damping ratio $\zeta_a$ (-)",
    "absorber_station": "absorber position $x_a$ from the root (m)",
}


def _plot_sweep(number: int, quantity: str, title: str) -> Any:
    def plot(data: Data, path: Any) -> None:
        fig, ax = axes()
        a = ax[0, 0]
        if quantity == "moment_ratio":
            a.plot(data["x"], data["moment_ratio"], "o-")
            a.set_ylabel("moment ratio (with / without absorber) (-)")
            a.axhline(1.0, color="grey", lw=0.8, ls=":")
        else:
            a.plot(data["x"], [100.0 * s for s in data["stroke_peak_to_peak_m"]], "s-", color="C1")
            a.set_ylabel("absorber displacement, peak to peak (cm)")
        a.set_xlabel(XLABEL[data["field"]])
        a.set_title(f"Fig. {number}: {title}", fontsize=10)
        a.grid(True, alpha=0.3)
        save(fig, path)

    return plot


# ------------------------------------------------------------------------------ histories
def _history(with_absorber: bool) -> Any:
    def compute(runs: Runs, resolution: str) -> Data:
        duration = 10.0 if resolution == "coarse" else 20.0
        absorber = Absorber(6.0, 5.0, 0.1, TIP) if with_absorber else None
        history = runs.once(
            ("shake_history", with_absorber, duration),
            lambda: shake_history(PRESET, absorber, FORCE_N, FORCE_HZ, duration),
        )
        steady = runs.sweep("shake", PRESET, "absorber_damping", [0.1], _options(), "steady")[0]
        return history | {
            "with_absorber": with_absorber,
            "steady_moment_amplitude_nm": steady["root_lag_moment_amplitude"]
            if with_absorber
            else steady["baseline_root_lag_moment_amplitude"],
            "steady_stroke_peak_to_peak_m": steady["absorber_stroke_peak_to_peak"],
            "steady_error": steady["error"],
        }

    return compute


def _plot_history(number: int, quantity: str, title: str) -> Any:
    def plot(data: Data, path: Any) -> None:
        fig, ax = axes(size=(7.5, 4.0))
        a = ax[0, 0]
        if quantity == "moment":
            a.plot(data["time_s"], [m / 1000.0 for m in data["root_lag_moment_nm"]], lw=0.8)
            a.set_ylabel("lagwise root bending moment (kN m)")
        else:
            a.plot(data["time_s"], [100.0 * s for s in data["stroke_m"]], lw=0.8, color="C1")
            a.set_ylabel("absorber displacement $y_a$ (cm)")
        a.set_xlabel("time (s)")
        a.set_title(f"Fig. {number}: {title}", fontsize=10)
        a.grid(True, alpha=0.3)
        save(fig, path)

    return plot


def _at(field: str, value: float, key: str = "moment_ratio") -> Any:
    def read(d: Data) -> float:
        for x, y in zip(d["x"], d[key], strict=True):
            if abs(x - value) < 1e-9:
                return float(y)
        return float("nan")

    return read


def _argmin(d: Data) -> float:
    best = min(range(len(d["x"])), key=d["moment_ratio"].__getitem__)
    return float(d["x"][best])


FIGURES = {
    8: Figure(
        "Time history of the lagwise bending moment (no absorber)",
        _history(False),
        _plot_history(
            8, "moment", "lagwise root bending moment, no absorber, F = 1000 sin(10 pi t) N"
        ),
        notes=("the paper states no number for Fig. 8; its steady response is a 5 Hz harmonic",),
    ),
    9: Figure(
        "Influence of the frequency of the absorber on the lagwise moment",
        _sweep("absorber_frequency", "Fig. 9", absorber_mass=10.0),
        _plot_sweep(9, "moment_ratio", "absorber frequency (10 kg, zeta_a 0.1, at the tip)"),
        (
            Claim(
                "tuning frequency (smallest ratio of the sweep)",
                "the excitation frequency, 5 Hz",
                5.0,
                "Hz",
                (4.5, 5.5),
                "0.5 Hz, the coarse grid's spacing",
                _argmin,
                "the swept minimum of a damped (zeta_a 0.1) absorber on the beam",
            ),
        ),
    ),
    10: Figure(
        "Influence of the mass of the absorber on the lagwise moment",
        _sweep("absorber_mass", "Figs. 10-11"),
        _plot_sweep(10, "moment_ratio", "absorber mass (5 Hz, zeta_a 0.1, at the tip)"),
        (
            Claim(
                "moment ratio, 10 kg absorber (10 % of the blade), 10 % damping",
                "less than 50 %",
                0.50,
                "%",
                (0.0, 0.50),
                "below 50 %; the exact beam gives 23.1 % (tests/solver/test_shake.py)",
                _at("absorber_mass", 10.0),
                scale=100.0,
            ),
        ),
    ),
    11: Figure(
        "Influence of the mass of the absorber on the displacement of the absorber",
        _sweep("absorber_mass", "Figs. 10-11"),
        _plot_sweep(11, "stroke", "absorber mass (5 Hz, zeta_a 0.1): displacement"),
        notes=("stated: the absorber motion decreases as its mass grows (no number)",),
    ),
    12: Figure(
        "Influence of the damping of the absorber on the lagwise moment (absorber: 5 Hz)",
        _sweep("absorber_damping", "Figs. 12-13"),
        _plot_sweep(12, "moment_ratio", "absorber damping (6 kg, 5 Hz, at the tip)"),
        notes=("stated: the moment increases with the damping ratio (no number)",),
    ),
    13: Figure(
        "Influence of the damping of the absorber on the displacement of the absorber",
        _sweep("absorber_damping", "Figs. 12-13"),
        _plot_sweep(13, "stroke", "absorber damping (6 kg, 5 Hz): displacement"),
        notes=("stated: the displacement decreases with the damping ratio (no number)",),
    ),
    14: Figure(
        "Lagwise bending moment when m_a = 6.0 kg, f_a = 5.0 Hz, zeta_a = 0.1",
        _history(True),
        _plot_history(14, "moment", "lagwise root bending moment, m_a 6 kg, f_a 5 Hz, zeta_a 0.1"),
    ),
    15: Figure(
        "Absorber displacement when m_a = 6.0 kg, f_a = 5.0 Hz, zeta_a = 0.1",
        _history(True),
        _plot_history(15, "stroke", "absorber displacement, m_a 6 kg, f_a 5 Hz, zeta_a 0.1"),
        (
            Claim(
                "absorber stroke peak to peak (steady state)",
                "33.6 cm (2.8 % of the blade length)",
                0.336,
                "cm",
                (0.336 * 0.97, 0.336 * 1.03),
                "3 % (tests/solver/test_shake.py)",
                lambda d: d["steady_stroke_peak_to_peak_m"],
                "tests/solver/test_shake.py: the exact linear solution of the Table 1 beam gives "
                "32.78 cm, 2.4 % below the paper's number; the finite-element model matches "
                "the exact value (-0.1 %), not the paper's",
                scale=100.0,
            ),
        ),
    ),
    16: Figure(
        "Influence of absorber position on the lagwise bending moment",
        _sweep("absorber_station", "Fig. 16"),
        _plot_sweep(16, "moment_ratio", "absorber position (6 kg, 5 Hz, zeta_a 0.1)"),
        (
            Claim(
                "best absorber position (smallest ratio of the sweep)",
                "the blade tip (6 m)",
                6.0,
                "m",
                (6.0, 6.0),
                "exactly the tip",
                _argmin,
                "",
            ),
        ),
    ),
}

TABLES = {
    2: Figure(
        "First five frequencies of the uniform blade",
        _table2,
        _plot_table2,
        tuple(_table2_claim(mode) for mode in TABLE2_PAPER),
    ),
}
