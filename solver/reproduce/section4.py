"""Table 4 and Figs. 18-34 (paper Sec. IV): the trimmed stiff in-plane rotor in forward
flight with the 1/rev and 2/rev absorbers (presets ``stiff-inplane-*``).

Every point is one `solver.commands.trim_command` (1 deg azimuth step, the default trim
tolerances) run through `solver.sweep.run_sweep` on the cluster of
`solver.reproduce.runs.Runs`; the moment ratio is the n/rev root lag moment (hub frame) of the
absorber blade over the baseline blade's trimmed at the same flight state (Sec. IV-A), as in
tests/solver/test_section4.py (its cases: tests/reference/section4_cases.py). What the paper
leaves unstated and why ours differs where it does: docs/section-iv.md.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

from solver.reproduce.core import Claim, Data, Figure, axes, failures, good, save
from solver.reproduce.runs import Runs, trimmed_revolution
from solver.reproduce.section3 import plot_table

if TYPE_CHECKING:
    from solver.params import BladeModel

BASELINE = "stiff-inplane-baseline"
ABSORBER_1REV = "stiff-inplane-1rev-absorber"
ABSORBER_2REV = "stiff-inplane-2rev-absorber"
CHORD_M = 0.4  # Table 3
RPM = 300.0  # Table 3
OMEGA = RPM * 2.0 * math.pi / 60.0  # rad/s

FLIGHT = {"advance_ratio": 0.15, "thrust_coefficient": 0.006, "beta1c_deg": 0.0, "beta1s_deg": 0.0}
"""The baseline flight state of Sec. IV-A (mu, C_T, tip-path-plane tilts in deg)."""

SECTION4 = "docs/section-iv.md"


def absorber(frequency_hz: float, damping: float, offset_m: float = 0.0) -> dict[str, float]:
    """Trim options of an absorber case at the baseline flight state."""
    return FLIGHT | {
        "absorber_frequency": frequency_hz,
        "absorber_damping": damping,
        "absorber_chord_offset": offset_m,
    }


ONE_REV_1PCT = absorber(6.6, 0.01)  # Sec. IV-B: 6.6 Hz, 1 % critical damping
TWO_REV = absorber(10.5, 0.05)  # Sec. IV-C: 10.5 Hz, 5 %
TWO_REV_FIG32 = absorber(10.0, 0.01)  # Fig. 32: 10 Hz, 1 %

GRIDS: dict[str, dict[str, list[float]]] = {
    "f1": {
        "coarse": [6.2, 6.4, 6.6, 6.8, 7.0],
        "paper": [round(6.0 + 0.1 * k, 2) for k in range(13)],
    },
    "zeta": {
        "coarse": [0.0, 0.01, 0.05, 0.1, 0.2],
        "paper": [0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2],
    },
    "offset": {"coarse": [0.0, 0.01, 0.02, 0.04], "paper": [-0.01, 0.0, 0.01, 0.02, 0.03, 0.04]},
    "mu": {
        "coarse": [0.10, 0.15, 0.20, 0.25],
        "paper": [round(0.1 + 0.025 * k, 3) for k in range(7)],
    },
    "ct": {
        "coarse": [0.004, 0.006, 0.008],
        "paper": [round(0.004 + 0.0005 * k, 4) for k in range(9)],
    },
    "tilt": {"coarse": [-2.0, 0.0, 2.0], "paper": [-2.0, -1.0, 0.0, 1.0, 2.0]},
    "f2": {
        "coarse": [10.0, 10.25, 10.5, 10.75, 11.0, 11.25],
        "paper": [round(9.5 + 0.125 * k, 3) for k in range(17)],
    },
}
"""The swept values per resolution (`solver.reproduce.core.RESOLUTIONS`): mu below 0.10 and
1/rev tunings above 7.2 Hz are left out (near the coupled 1/rev resonance the default trim
does not settle in 150 revolutions: docs/section-iv.md)."""


def trim_sweep(
    runs: Runs,
    preset: str,
    harmonic: int,
    field: str,
    values: list[float],
    options: dict[str, float],
    label: str,
) -> Data:
    """The n/rev root lag moment of ``preset`` over ``field``, the baseline blade's at the
    same flight states, their ratio, the absorber's stroke and mean position."""
    rows = runs.sweep("trim", preset, field, values, options, label)
    if field in FLIGHT:
        flight = {k: v for k, v in options.items() if k in FLIGHT}
        bases = runs.sweep("trim", BASELINE, field, values, flight, f"{label} (baseline)")
    else:
        bases = [runs.trim(BASELINE, FLIGHT, f"{label} (baseline)")] * len(values)
    key = f"root_lag_moment_harmonics.{harmonic}"
    pairs = [(r, b) for r, b in zip(rows, bases, strict=True) if good([r]) and good([b])]
    return {
        "preset": preset,
        "harmonic": harmonic,
        "field": field,
        "fixed": {k: v for k, v in options.items() if k != field},
        "x": [r[field] for r, _ in pairs],
        "moment_nm": [r[key] for r, _ in pairs],
        "baseline_moment_nm": [b[key] for _, b in pairs],
        "moment_ratio": [r[key] / b[key] for r, b in pairs],
        "stroke_peak_to_peak_m": [r["absorber_stroke_peak_to_peak"] for r, _ in pairs],
        "offset_mean_m": [r["absorber_offset_mean"] for r, _ in pairs],
        "revolutions": [r["revolutions"] for r, _ in pairs],
        "failed": failures(rows, field) + failures(bases, f"baseline {field}"),
    }


XLABEL = {
    "absorber_frequency": "absorber nonrotating natural frequency $f_{a0}$ (Hz)",
    "absorber_damping": r"absorber damping ratio $\zeta_a$ (-)",
    "absorber_chord_offset": "absorber initial chordwise position $y_{a0}$, + toward LE (% chord)",
    "advance_ratio": r"advance ratio $\mu$ (-)",
    "thrust_coefficient": "thrust coefficient $C_T$ (-)",
    "beta1c_deg": r"$\beta_{1c}$ (deg), $\beta_{1s}$ = 0",
    "beta1s_deg": r"$\beta_{1s}$ (deg), $\beta_{1c}$ = 0",
}


def _x(data: Data) -> list[float]:
    if data["field"] == "absorber_chord_offset":
        return [100.0 * x / CHORD_M for x in data["x"]]
    return list(data["x"])


def _panel(a: Any, data: Data, quantity: str) -> None:
    n = data["harmonic"]
    x = _x(data)
    if quantity == "ratio":
        a.plot(x, data["moment_ratio"], "o-")
        a.set_ylabel(f"{n}/rev moment ratio (with / without absorber) (-)")
    elif quantity == "moment":
        a.plot(
            x,
            [m / 1000.0 for m in data["baseline_moment_nm"]],
            "s--",
            color="grey",
            label="without absorber",
        )
        a.plot(x, [m / 1000.0 for m in data["moment_nm"]], "o-", color="C0", label="with absorber")
        a.set_ylabel(f"{n}/rev lagwise root bending moment (kN m)")
        a.legend(fontsize=8)
    elif quantity == "stroke":
        a.plot(x, [100.0 * s for s in data["stroke_peak_to_peak_m"]], "s-", color="C1")
        a.set_ylabel("absorber displacement, peak to peak (cm)")
    elif quantity == "offset":
        a.plot(x, [-100.0 * y / CHORD_M for y in data["offset_mean_m"]], "^-", color="C2")
        a.set_ylabel("static (mean) absorber offset, backward (% chord)")
        a.set_ylim(bottom=0.0)
    a.set_xlabel(XLABEL[data["field"]])
    a.grid(True, alpha=0.3)


def _figure(number: int, title: str, panels: list[tuple[str, str]]) -> Any:
    """A plot of ``panels``: (data key or "" for the data itself, quantity) side by side."""

    def plot(data: Data, path: Any) -> None:
        fig, ax = axes(1, len(panels), size=(5.6, 4.2))
        for a, (key, quantity) in zip(ax[0], panels, strict=True):
            _panel(a, data[key] if key else data, quantity)
        fig.suptitle(f"Fig. {number}: {title}", fontsize=10)
        save(fig, path)

    return plot


def _sweep(
    preset: str, harmonic: int, field: str, grid: str, options: dict[str, float], label: str
) -> Any:
    def compute(runs: Runs, resolution: str) -> Data:
        return trim_sweep(runs, preset, harmonic, field, GRIDS[grid][resolution], options, label)

    return compute


def _tilts(preset: str, harmonic: int, options: dict[str, float], label: str) -> Any:
    def compute(runs: Runs, resolution: str) -> Data:
        values = GRIDS["tilt"][resolution]
        one = trim_sweep(runs, preset, harmonic, "beta1c_deg", values, options, label)
        two = trim_sweep(runs, preset, harmonic, "beta1s_deg", values, options, label)
        states = [
            (f"beta1c_deg={x:g}", m, r)
            for x, m, r in zip(
                one["x"], one["baseline_moment_nm"], one["moment_ratio"], strict=True
            )
        ]
        states += [
            (f"beta1s_deg={x:g}", m, r)
            for x, m, r in zip(
                two["x"], two["baseline_moment_nm"], two["moment_ratio"], strict=True
            )
        ]
        largest = max(states, key=lambda s: s[1]) if states else ("", math.nan, math.nan)
        return {
            "beta1c": one,
            "beta1s": two,
            "largest_load_state": largest[0],
            "largest_load_baseline_nm": largest[1],
            "largest_load_ratio": largest[2],
        }

    return compute


def _plot_tilts(number: int, title: str) -> Any:
    def plot(data: Data, path: Any) -> None:
        fig, ax = axes(2, 2, size=(5.4, 3.6))
        for col, key in enumerate(("beta1c", "beta1s")):
            _panel(ax[0, col], data[key], "moment")
            _panel(ax[1, col], data[key], "ratio")
        fig.suptitle(f"Fig. {number}: {title}", fontsize=10)
        save(fig, path)

    return plot


def _revolution(runs: Runs, resolution: str) -> Data:
    from solver.params import load_preset

    data = runs.once(
        ("revolution", ABSORBER_1REV), lambda: trimmed_revolution(ABSORBER_1REV, ONE_REV_1PCT)
    )
    model = load_preset(ABSORBER_1REV)
    assert model.absorber is not None
    position = data["chordwise_position_m"]
    mean_offset = sum(position) / len(position)
    centrifugal = model.absorber.mass_kg * model.rotor.rotor_speed_rad_s**2 * model.rotor.radius_m
    tip = data["tip_lag_moment_nm"]
    return data | {
        "absorber_mass_kg": model.absorber.mass_kg,
        "rotor_speed_rad_s": model.rotor.rotor_speed_rad_s,
        "radius_m": model.rotor.radius_m,
        "mean_position_m": mean_offset,
        "tip_moment_formula_nm": -centrifugal * mean_offset,
        "tip_lag_moment_mean_nm": sum(tip) / len(tip),
    }


def _plot_revolution(number: int) -> Any:
    def plot(data: Data, path: Any) -> None:
        fig, ax = axes(size=(7.0, 4.0))
        a = ax[0, 0]
        psi = data["azimuth_deg"]
        if number == 21:
            a.plot(psi, [100.0 * y / CHORD_M for y in data["chordwise_position_m"]], color="C1")
            a.set_ylabel("absorber position from the pitch axis, + toward LE (% chord)")
            a.set_title(
                "Fig. 21: steady absorber displacement, 6 kg, 6.6 Hz, 1 % damping", fontsize=10
            )
        else:
            a.plot(psi, [m / 1000.0 for m in data["tip_lag_moment_nm"]], label="tip lag moment")
            a.axhline(
                data["tip_moment_formula_nm"] / 1000.0,
                color="C3",
                ls="--",
                label=r"$m_a \Omega^2 R x_a$, $x_a$ the mean position",
            )
            a.set_ylabel("tip lagwise bending moment (kN m)")
            a.legend(fontsize=8)
            a.set_title("Fig. 34: steady tip lag moment, 6 kg, 6.6 Hz, 1 % damping", fontsize=10)
        a.set_xlabel(r"azimuth $\psi$ (deg)")
        a.set_xlim(0.0, 360.0)
        a.set_xticks(range(0, 361, 60))
        a.grid(True, alpha=0.3)
        save(fig, path)

    return plot


def _fig30(runs: Runs, resolution: str) -> Data:
    values = GRIDS["mu"][resolution]
    return {
        "two_rev": trim_sweep(
            runs, ABSORBER_2REV, 2, "advance_ratio", values, TWO_REV, "Figs. 29-30"
        ),
        "one_rev": trim_sweep(
            runs, ABSORBER_1REV, 1, "advance_ratio", values, ONE_REV_1PCT, "Fig. 25"
        ),
    }


def _plot_fig30(data: Data, path: Any) -> None:
    fig, ax = axes()
    a = ax[0, 0]
    for key, name, style in (
        ("one_rev", "1/rev absorber (6.6 Hz, 1 %)", "s--"),
        ("two_rev", "2/rev absorber (10.5 Hz, 5 %)", "o-"),
    ):
        d = data[key]
        a.plot(d["x"], [100.0 * s for s in d["stroke_peak_to_peak_m"]], style, label=name)
    a.set_xlabel(XLABEL["advance_ratio"])
    a.set_ylabel("absorber displacement, peak to peak (cm)")
    a.set_title("Fig. 30: forward speed and the absorber displacement", fontsize=10)
    a.legend(fontsize=8)
    a.grid(True, alpha=0.3)
    save(fig, path)


# ------------------------------------------------------------------------------ Table 4
TABLE4_PAPER = {
    BASELINE: {"1F": 1.13, "2F": 3.65, "3F": 8.05, "1L": 1.54, "2L": 10.2, "1T": 4.70},
    ABSORBER_1REV: {"1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.54, "2L": 9.12, "1T": 4.70},
    ABSORBER_2REV: {"1F": 1.13, "2F": 3.59, "3F": 8.24, "1L": 1.45, "2L": 10.2, "1T": 4.70},
}
"""Paper Table 4 (/rev)."""

TABLE4_ABSORBER_PER_REV = {ABSORBER_1REV: math.sqrt(2.0), ABSORBER_2REV: math.sqrt(5.0)}
"""The absorber of the Table 4 columns: sqrt(2) Omega and sqrt(5) Omega nonrotating."""

COLUMNS = {
    BASELINE: "Baseline",
    ABSORBER_1REV: "With 1/rev absorber",
    ABSORBER_2REV: "With 2/rev absorber",
}


def table4_model(name: str) -> BladeModel:
    """The preset ``name`` as a Table 4 column: its absorber (if any) tuned to
    `TABLE4_ABSORBER_PER_REV` times Omega nonrotating, in place of its operating tuning."""
    from solver.params import load_preset

    model = load_preset(name)
    if name in TABLE4_ABSORBER_PER_REV:
        assert model.absorber is not None
        f_a = TABLE4_ABSORBER_PER_REV[name] * OMEGA / (2.0 * math.pi)
        model = model.with_changes(
            absorber=dataclasses.replace(model.absorber, natural_frequency_hz=f_a)
        )
    return model


def _table4(runs: Runs, resolution: str) -> Data:
    from solver.modes import compute_modes

    out: dict[str, Any] = {"unit": "/rev", "rotor_speed_rpm": RPM, "columns": {}}
    for name in TABLE4_PAPER:
        modes = compute_modes(table4_model(name), OMEGA, 16, include_damping=False)
        by_label = {m.label: m.per_rev for m in modes}
        out["columns"][name] = {label: by_label[label] for label in TABLE4_PAPER[name]}
        if "A" in by_label:
            out["columns"][name]["A"] = by_label["A"]
    return out


def _plot_table4(data: Data, path: Any) -> None:
    labels = list(TABLE4_PAPER[BASELINE])
    cells = []
    for label in labels:
        row = [label]
        for name in TABLE4_PAPER:
            row.append(f"{TABLE4_PAPER[name][label]:g} / {data['columns'][name][label]:.3f}")
        cells.append(row)
    plot_table(
        data,
        path,
        "Table 4: frequencies of the rotor blade (/rev), paper / ours, 300 rpm",
        ["Mode"] + [COLUMNS[n] for n in TABLE4_PAPER],
        cells,
    )


def _table4_claim(name: str, label: str) -> Claim:
    paper = TABLE4_PAPER[name][label]
    return Claim(
        f"Table 4, {COLUMNS[name]}, {label}",
        f"{paper:g} /rev",
        paper,
        "/rev",
        (0.97 * paper, 1.03 * paper),
        "3 % (tests/solver/test_table4.py; the presets are fitted to Table 4)",
        lambda d: d["columns"][name][label],
        "the presets' stiffness distributions are fitted to Table 4 "
        "(solver/presets/_derive_section4.py); see tests/solver/test_table4.py",
    )


def _at(key: str, value: float, quantity: str = "moment_ratio") -> Any:
    def read(d: Data) -> float:
        data = d[key] if key else d
        for x, y in zip(data["x"], data[quantity], strict=True):
            if abs(x - value) < 1e-9:
                return float(y)
        return math.nan

    return read


def _argmin(d: Data) -> float:
    if not d["x"]:
        return math.nan
    return float(d["x"][min(range(len(d["x"])), key=d["moment_ratio"].__getitem__)])


FIGURES = {
    18: Figure(
        "Influence of tuning frequency on the 1/rev lagwise bending moment",
        _sweep(ABSORBER_1REV, 1, "absorber_frequency", "f1", absorber(6.6, 0.05), "Fig. 18"),
        _figure(18, "1/rev absorber tuning (6 kg, 5 % damping)", [("", "ratio"), ("", "moment")]),
        (
            Claim(
                "1/rev absorber tuning frequency f_a0 (smallest ratio of the sweep)",
                "about 6.6 Hz",
                6.6,
                "Hz",
                (6.4, 6.8),
                "0.2 Hz, the coarse grid's spacing",
                _argmin,
                f"{SECTION4}: the optimum moves 6.50-6.60 Hz over mu 0.15-0.25 and C_T 0.004-0.008",
            ),
        ),
    ),
    19: Figure(
        "Influence of the damping on the 1/rev lagwise bending moment (6.6 Hz, 6 kg)",
        _sweep(ABSORBER_1REV, 1, "absorber_damping", "zeta", absorber(6.6, 0.01), "Figs. 19-20"),
        _figure(19, "absorber damping (6.6 Hz, 6 kg)", [("", "ratio"), ("", "moment")]),
        (
            Claim(
                "1/rev moment ratio, 6.6 Hz, 1 % damping",
                "about 50 % absorbed",
                0.50,
                "%",
                (0.40, 0.60),
                "0.40-0.60 (tests/solver/test_section4.py)",
                _at("", 0.01),
                f"{SECTION4}",
                scale=100.0,
            ),
        ),
    ),
    20: Figure(
        "Influence of the damping on the displacement of the 1/rev absorber",
        _sweep(ABSORBER_1REV, 1, "absorber_damping", "zeta", absorber(6.6, 0.01), "Figs. 19-20"),
        _figure(
            20, "absorber damping: displacement (6.6 Hz, 6 kg)", [("", "stroke"), ("", "offset")]
        ),
        (
            Claim(
                "static backward offset of the absorber, 1 % damping",
                "about 10-15 % chord",
                0.125,
                "% chord",
                (0.10, 0.15),
                "the paper's range, 10-15 % chord",
                lambda d: -_at("", 0.01, "offset_mean_m")(d) / CHORD_M,
                f"{SECTION4}, 'The static offset': ours comes from the pitched chord of the coned "
                "tip (the collective and the coning, which follow the lift slope, the inflow "
                "and the flap stiffness); none of the unstated choices (shaft angle, density, "
                "drag) brings it into 10-15 % at C_T 0.006; it scales as C_T^2",
                scale=100.0,
            ),
        ),
    ),
    21: Figure(
        "Steady response of absorber displacement with 1 % critical damping",
        _revolution,
        _plot_revolution(21),
        notes=("the paper states no number for Fig. 21",),
    ),
    23: Figure(
        "Influence of absorber chordwise position on the 1/rev lagwise bending moment",
        _sweep(ABSORBER_1REV, 1, "absorber_chord_offset", "offset", ONE_REV_1PCT, "Figs. 23-24"),
        _figure(23, "initial chordwise position (6.6 Hz, 1 %)", [("", "moment"), ("", "ratio")]),
        notes=("stated: moving the absorber forward slightly decreases the moment (no number)",),
    ),
    24: Figure(
        "Influence of absorber chordwise position on the displacement of the 1/rev absorber",
        _sweep(ABSORBER_1REV, 1, "absorber_chord_offset", "offset", ONE_REV_1PCT, "Figs. 23-24"),
        _figure(
            24,
            "initial chordwise position: displacement (6.6 Hz, 1 %)",
            [("", "stroke"), ("", "offset")],
        ),
    ),
    25: Figure(
        "Influence of forward speed on the ability of the 1/rev absorber",
        _sweep(ABSORBER_1REV, 1, "advance_ratio", "mu", ONE_REV_1PCT, "Fig. 25"),
        _figure(25, "forward speed, 1/rev absorber (6.6 Hz, 1 %)", [("", "moment"), ("", "ratio")]),
        notes=("stated: the moments change little with forward speed (no number)",),
    ),
    26: Figure(
        "Influence of thrust on the 1/rev absorber",
        _sweep(ABSORBER_1REV, 1, "thrust_coefficient", "ct", ONE_REV_1PCT, "Fig. 26"),
        _figure(
            26,
            "thrust, 1/rev absorber (6.6 Hz, 1 %)",
            [("", "moment"), ("", "ratio"), ("", "stroke")],
        ),
        notes=(
            "stated: the moment changes little with thrust (no number); the caption names "
            "the displacement, the text the moment: both are drawn",
        ),
    ),
    27: Figure(
        "Influence of trim states on the ability of the 1/rev absorber",
        _tilts(ABSORBER_1REV, 1, ONE_REV_1PCT, "Fig. 27"),
        _plot_tilts(27, "trim states, 1/rev absorber (6.6 Hz, 1 %)"),
        (
            Claim(
                "1/rev moment ratio in the largest load state swept",
                "about 50 % reduced",
                0.50,
                "%",
                (0.40, 0.60),
                "0.40-0.60 (tests/solver/test_section4.py)",
                lambda d: d["largest_load_ratio"],
                SECTION4,
                scale=100.0,
            ),
        ),
    ),
    28: Figure(
        "Influence of tuning frequency on the 2/rev lagwise bending moment (5 % damping)",
        _sweep(ABSORBER_2REV, 2, "absorber_frequency", "f2", TWO_REV, "Fig. 28"),
        _figure(28, "2/rev absorber tuning (6 kg, 5 % damping)", [("", "ratio"), ("", "moment")]),
        (
            Claim(
                "2/rev absorber tuning frequency (smallest ratio of the sweep)",
                "10.5 Hz",
                10.5,
                "Hz",
                (10.25, 10.75),
                "0.25 Hz, the coarse grid's spacing",
                _argmin,
                f"{SECTION4}: our optimum is 10.70 Hz (parabola vertex); it moves with the "
                "flight state (10.77 / 10.70 / 10.54 Hz at C_T 0.004 / 0.006 / 0.008) and "
                "the 2/rev blade's stiffness distribution is ours (fitted to Table 4)",
            ),
            Claim(
                "2/rev moment absorbed at 10.5 Hz, 5 % damping",
                "about 94 %",
                0.94,
                "%",
                (0.90, 1.0),
                "at least 90 % (ratio <= 0.10, tests/solver/test_section4.py)",
                lambda d: 1.0 - _at("", 10.5)(d),
                f"{SECTION4}: our optimum sits about 0.2 Hz higher and the minimum is sharp",
                scale=100.0,
            ),
        ),
    ),
    29: Figure(
        "Influence of forward speed on the ability of the 2/rev absorber (10.5 Hz, 5 %)",
        _sweep(ABSORBER_2REV, 2, "advance_ratio", "mu", TWO_REV, "Figs. 29-30"),
        _figure(
            29, "forward speed, 2/rev absorber (10.5 Hz, 5 %)", [("", "moment"), ("", "ratio")]
        ),
        notes=("stated: the 2/rev absorption alters little with forward speed (no number)",),
    ),
    30: Figure(
        "Influence of forward speed on the displacement of the absorbers",
        _fig30,
        _plot_fig30,
        notes=(
            "stated: the 2/rev absorber's displacement is much smaller than the 1/rev "
            "absorber's (no number); the caption names the 1/rev absorber at 10.5 Hz, 5 %: "
            "both absorbers are drawn at their own tunings",
        ),
    ),
    31: Figure(
        "Influence of rotor thrust on the 2/rev absorber (10.5 Hz, 5 %)",
        _sweep(ABSORBER_2REV, 2, "thrust_coefficient", "ct", TWO_REV, "Fig. 31"),
        _figure(
            31,
            "thrust, 2/rev absorber (10.5 Hz, 5 %)",
            [("", "moment"), ("", "ratio"), ("", "stroke")],
        ),
        notes=("stated: the moment changes little with thrust (no number)",),
    ),
    32: Figure(
        "Influence of trim states on the ability of the 2/rev absorber (10 Hz, 1 %)",
        _tilts(ABSORBER_2REV, 2, TWO_REV_FIG32, "Fig. 32"),
        _plot_tilts(32, "trim states, 2/rev absorber (10 Hz, 1 %)"),
        (
            Claim(
                "2/rev moment absorbed in the largest load state swept",
                "about 90 %",
                0.90,
                "%",
                (0.90, 1.0),
                "at least 90 % (ratio <= 0.10, tests/solver/test_section4.py)",
                lambda d: 1.0 - d["largest_load_ratio"],
                SECTION4,
                scale=100.0,
            ),
        ),
    ),
    34: Figure(
        "Steady response of the tip lagwise bending moment (6 kg, 6.6 Hz, 1 %)",
        _revolution,
        _plot_revolution(34),
        (
            Claim(
                "mean tip lag moment against M_tip = m_a Omega^2 R x_a (x_a: our mean position)",
                "M_tip = m_a Omega^2 R x_a",
                math.nan,
                "N m",
                (-math.inf, math.inf),
                "0.5 % (tests/solver/test_section4.py)",
                lambda d: d["tip_lag_moment_mean_nm"],
                f"{SECTION4}, 'The tip moment': the formula leaves out the bare blade's own tip "
                "moment and terms of second order in the deflections and the stroke",
                paper_from=lambda d: d["tip_moment_formula_nm"],
                rtol=0.005,
            ),
        ),
    ),
    22: Figure(
        "Absorber offset due to the centrifugal force component",
        None,
        None,
        not_done="a schematic drawing in the paper (no data to compute)",
    ),
    33: Figure(
        "Configuration of the large tip lagwise bending moment",
        None,
        None,
        not_done="a schematic drawing in the paper (no data to compute)",
    ),
}

TABLES = {
    4: Figure(
        "Frequencies of the rotor blade (/rev)",
        _table4,
        _plot_table4,
        tuple(_table4_claim(name, label) for name in TABLE4_PAPER for label in TABLE4_PAPER[name]),
    ),
}
