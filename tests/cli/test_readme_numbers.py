"""The README's commands and the numbers it states, checked against what they give (issue 20).

Each figure is read from the README as printed (`tests.stated`): a change that moves one fails
until the text is updated. Figures that depend on the machine (wall times, step times) are
stated with the machine named and not checked here (`rotor-sim bench` gives one's own). The
README's other figures are checked where they are computed: the tuner's in
tests/node/test_absorber_tuner.py, the Fig. 20 offset's here.

The two design searches take about two minutes each; instead of repeating them, their stated
optima are flown (every state trimmed) and checked: the worst moment and excursion as stated,
and every neighbour 0.5 % away in frequency or 5 % in damping worse or outside the cavity (a
constrained local optimum, as the search reports it). That the search finds such optima is
tests/cli/test_design.py's (against the tuned-mass damper's twin and Den Hartog).
"""

from __future__ import annotations

import functools
import inspect
import json
import math
import re
import shlex
from pathlib import Path
from typing import Any

import pytest

from rotor_sim_node.absorber_tuner import SearchSettings
from rotor_sim_node.cli import app
from rotor_sim_node.flight_session import (
    ENVELOPE_MOMENT,
    ENVELOPE_STROKE_CHORDS,
    RETRY_SUBSTEPS,
)
from rotor_sim_node.qos import COMMAND_QOS, STREAM_QOS
from rotor_sim_node.recording import FLUSH_INTERVAL_S
from rotor_sim_node.replay import DEFAULT_CLOCK_HZ, publish_command
from rotor_sim_node.rerun_stream import RerunStream
from solver.bench import bench_model
from solver.commands import design_command, trim_command
from solver.design import (
    BOUNDARY_EVALUATIONS,
    DAMPING_BOX,
    FINAL_RADIUS,
    GRID,
    MAX_EVALUATIONS,
    RESTART_GAIN,
    SHAKE_FREQUENCY_BOX,
    TUNED_FREQUENCY_BOX,
    tuned_frequency_hz,
)
from solver.flight import PERIODIC_RTOL
from solver.params import Flight, TrimLimits, load_preset
from solver.settings import BLADE_RHO_INF
from solver.shake import STEPS_PER_PERIOD
from solver.simulation import MAX_SUBSTEPS, RotorSimulation
from solver.system import BladeSystem
from solver.trim import THRUST_TOLERANCE, TILT_TOLERANCE_RAD
from tests.cli.test_cli import runner
from tests.stated import DOCS, README, ROOT, stated


def test_the_defaults_the_readme_states() -> None:
    """The tolerances, periods and defaults the README quotes are the code's."""
    ct_tol, tilt_tol = stated(README, "until C_T is within (N), both tilts within (N) deg")
    assert (ct_tol, tilt_tol) == (THRUST_TOLERANCE, math.degrees(TILT_TOLERANCE_RAD))
    (flush_s,) = stated(README, "flushed every (N) s so that a SIGKILL leaves a file")
    assert flush_s == FLUSH_INTERVAL_S
    (clock_hz,) = stated(README, "`--clock` publishes `/clock` ((N) Hz wall clock, `--clock-hz`)")
    assert clock_hz == DEFAULT_CLOCK_HZ
    (delay_s,) = stated(README, "`--delay` ((N) s)")
    assert delay_s == inspect.signature(publish_command).parameters["start_delay_s"].default
    settle, average = stated(README, "((N) revolutions to settle after each command, the next (N)")
    (threshold,) = stated(README, "or the held moment jumps by (N) %")
    search = SearchSettings(start_frequency_hz=6.6)
    assert (settle, average) == (search.settle_revolutions, search.average_revolutions)
    assert threshold == 100.0 * search.restart_threshold
    (n_dof,) = stated(README, "(outputs included; (N) DOF, one BLAS thread")
    assert n_dof == BladeSystem(bench_model(300.0)).n_dof
    (steps,) = stated(README, "`shake` steps the blade (N) steps a forcing period by default")
    assert steps == STEPS_PER_PERIOD


def test_the_azimuth_step_in_time() -> None:
    (step_ms,) = stated(README, "At 1 deg and 300 rpm a step is (N) ms of simulated time")
    sim = RotorSimulation.from_preset("stiff-inplane-baseline", azimuth_step_deg=1.0)
    assert sim.model.rotor.rotor_speed_rad_s == pytest.approx(300.0 * math.pi / 30.0)
    assert step_ms.holds(1e3 * sim.dt)


@pytest.mark.slow
def test_the_baseline_trim_and_the_static_offset() -> None:
    """The revolutions of the baseline trim (within one: a trim stops on the first revolution
    that meets its tolerances, which round-off may move by one) and Fig. 20's static offset of
    the 1/rev absorber at 6.6 Hz, 1 % damping, in % chord."""
    (revolutions,) = stated(README, "The baseline trims in (N) revolutions at 1 deg steps")
    baseline = trim_command("stiff-inplane-baseline")
    assert baseline["converged"]
    assert abs(baseline["revolutions"] - revolutions) <= 1
    (percent,) = stated(README, "Fig. 20's static offset ((N) % chord against 10-15 %)")
    preset = "stiff-inplane-1rev-absorber"
    tuned = trim_command(preset, absorber_frequency=6.6, absorber_damping=0.01)
    assert tuned["converged"]
    chord = load_preset(preset).rotor.chord_m
    assert percent.holds(-100.0 * tuned["absorber_offset_mean"] / chord)


def _flown(
    preset: str, harmonic: int, limit: float, flights: tuple[str, ...], f: float, z: float
) -> dict[str, Any]:
    """`_flown_once` of the design rounded to 1e-9 (7.52 / 100 is 0.0752 then): each design
    of this module is flown once."""
    return _flown_once(preset, harmonic, limit, flights, round(f, 9), round(z, 9))


@functools.cache
def _flown_once(
    preset: str, harmonic: int, limit: float, flights: tuple[str, ...], f: float, z: float
) -> dict[str, Any]:
    """The design (f Hz, z) flown in every state: its row of ``design --out`` (worst moment
    ``worst_moment_nm``, N m; ``worst_excursion_m``; per state ``moment_nm[STATE]``, ...)."""
    # a 1 x 1 grid is the centre of its ranges: arithmetic in frequency, geometric in damping
    data = design_command(
        preset, harmonic, limit, flight=tuple(flights) or None,
        frequency_range=(f - 0.01, f + 0.01),
        damping_range=(z / 1.01, z * 1.01), grid="1x1", max_evaluations=0, workers=0,
    )  # fmt: skip
    [design] = data["designs"]
    assert design["absorber_frequency_hz"] == pytest.approx(f, rel=1e-9)
    assert design["absorber_damping"] == pytest.approx(z, rel=1e-9)
    assert design["worst_moment_nm"] is not None, data["notes"]
    return design


DESIGNS: list[tuple[str, int, float, list[str], str]] = [
    ("stiff-inplane-1rev-absorber", 1, 0.10, [],
     "on the 1/rev preset with a 10 cm cavity (N) Hz, (N) % damping, (N) N m worst case (at mu"
     " 0.10, excursion (N) cm: the limit active)"),
    ("stiff-inplane-2rev-absorber", 2, 0.05, ["mu=0.15,ct=0.006", "mu=0.2,ct=0.008"],
     "on the 2/rev preset with 5 cm (N) Hz, (N) %, (N) N m (at mu 0.15; excursion (N) cm at mu"
     " 0.2, the limit inactive)"),
]  # fmt: skip
DESIGN_MD = DOCS / "design.md"


@pytest.mark.slow
def test_the_design_table_of_the_docs() -> None:
    """docs/design.md's table of the README's two optima, as printed, and the 1/rev absorber
    without the limit: the designs flown from cold trims (moments within the 1 % a cold trim
    repeats the search's warm one, positions within 1 %)."""
    f1, f2 = stated(DESIGN_MD, '| f_a0 | **(N) Hz** (paper: "about 6.6 Hz", Fig. 18) | **(N) Hz**')
    z1, z2 = stated(DESIGN_MD, "| zeta_a | (N) (the stroke limit active) | (N) (paper: 5 %;")
    one = _flown("stiff-inplane-1rev-absorber", 1, 0.10, (), f1, z1)
    two = _flown(
        "stiff-inplane-2rev-absorber", 2, 0.05, ("mu=0.15,ct=0.006", "mu=0.2,ct=0.008"), f2, z2
    )
    # the same designs as the README states (flown once: `_flown` keeps them)
    for sentence, (f, z) in zip((s for *_, s in DESIGNS), ((f1, z1), (f2, z2)), strict=True):
        readme_f, readme_z = stated(README, sentence)[:2]
        assert (readme_f, readme_z / 100.0) == pytest.approx((f, z), rel=1e-12)
    a, b, c, d, e = stated(
        DESIGN_MD,
        "| worst-case moment | (N) N m 1/rev, at mu 0.10 ((N) and (N) N m at mu 0.15, 0.20) |"
        " (N) N m 2/rev, at mu 0.15 ((N) N m at mu 0.2, C_T 0.008) |",
    )
    mu = "advance_ratio={}"
    for figure, value in zip(
        (a, b, c),
        [_state(one, "moment_nm", mu.format(m)) for m in (0.1, 0.15, 0.2)],
        strict=True,
    ):
        assert figure.holds(value, rel=0.01), (figure, value)
    low, high = (
        "advance_ratio=0.15,thrust_coefficient=0.006",
        "advance_ratio=0.2,thrust_coefficient=0.008",
    )
    assert d.holds(_state(two, "moment_nm", low), rel=0.01)
    assert e.holds(_state(two, "moment_nm", high), rel=0.01)
    excursion, stroke, behind, excursion_2 = stated(
        DESIGN_MD,
        "| excursion | (N) cm: half the (N) cm stroke plus the mean (N) cm behind the pitch axis |"
        " (N) cm at mu 0.2, C_T 0.008 |",
    )
    state = mu.format(0.1)
    assert excursion.holds(100 * one["worst_excursion_m"], rel=0.01)
    assert excursion.holds(100 * _state(one, "excursion_m", state), rel=0.01)
    assert stroke.holds(100 * _state(one, "stroke_peak_to_peak_m", state), rel=0.01)
    assert behind.holds(-100 * _state(one, "offset_mean_m", state), rel=0.01)
    assert excursion_2.holds(100 * _state(two, "excursion_m", high), rel=0.01)
    nearest, farthest = stated(
        README,
        "the static centrifugal offset counts: (N)-(N) cm behind the pitch axis at the 1/rev",
    )
    behind_cm = [-100 * _state(one, "offset_mean_m", mu.format(m)) for m in (0.1, 0.15, 0.2)]
    assert nearest.holds(min(behind_cm), rel=0.01) and farthest.holds(max(behind_cm), rel=0.01)
    f, z_percent, moment, free_excursion = stated(
        DESIGN_MD, "less damping ((N) Hz, (N) %: (N) N m, excursion (N) cm)"
    )
    free = _flown("stiff-inplane-1rev-absorber", 1, 0.10, (), f, z_percent / 100)
    assert moment.holds(free["worst_moment_nm"], rel=0.01)
    assert free_excursion.holds(100 * free["worst_excursion_m"], rel=0.01)
    assert free["worst_moment_nm"] < one["worst_moment_nm"] and free["worst_excursion_m"] > 0.10


def _state(design: dict[str, Any], quantity: str, state: str) -> float:
    return float(design[f"{quantity}[{state}]"])


@pytest.mark.slow
@pytest.mark.parametrize(("preset", "harmonic", "limit", "flights", "sentence"), DESIGNS)
def test_the_stated_design_optima(
    preset: str, harmonic: int, limit: float, flights: list[str], sentence: str
) -> None:
    """The optimum as printed (its frequency rounded to 0.5 mHz, its damping to 0.005 %), flown
    from cold trims: the moment and excursion within 1 % of the stated ones, the search's
    (which trims warm, from its neighbours: a trim repeats its n/rev moment only to its
    periodicity, measured 0.5 % on the 29 N m 2/rev), and its four neighbours."""
    f_hz, z_percent, moment_nm, excursion_cm = stated(README, sentence)
    z = z_percent / 100.0
    design = _flown(preset, harmonic, limit, tuple(flights), f_hz, z)
    moment, excursion = design["worst_moment_nm"], design["worst_excursion_m"]
    assert moment_nm.holds(moment, rel=0.01), moment
    assert excursion_cm.holds(100.0 * excursion, rel=0.01), excursion
    assert excursion <= limit
    for df, dz in ((1.005, 1.0), (0.995, 1.0), (1.0, 1.05), (1.0, 0.95)):
        neighbour = _flown(preset, harmonic, limit, tuple(flights), f_hz * df, z * dz)
        m, e = neighbour["worst_moment_nm"], neighbour["worst_excursion_m"]
        assert m > moment or e > limit, (df, dz, m, e)


def _readme_commands() -> list[str]:
    """The ``rotor-sim`` command lines of the README's sh blocks (continuations joined,
    comments dropped)."""
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", README.read_text(), re.S):
        for line in block.replace("\\\n", " ").splitlines():
            command = line.split("  #")[0].strip()
            for prefix in ("rotor-sim ", ".venv/bin/rotor-sim "):
                if command.startswith(prefix):
                    lines.append(command.removeprefix(prefix))
    return lines


LONG = ("design ", "reproduce --all")
"""Minutes each: the designs' optima are checked above, reproduce --all below."""
SLOW = ("sweep ", "reproduce ")


def _marks(command: str) -> list[pytest.MarkDecorator]:
    return [pytest.mark.slow] if command.startswith(SLOW) else []


@pytest.mark.parametrize(
    "command",
    [pytest.param(c, marks=_marks(c)) for c in _readme_commands() if not c.startswith(LONG)],
)
def test_every_quick_readme_command_runs(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As a user copies it, from a directory of its own (the files it writes land there)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
    args = [a.replace("recordings/", f"{ROOT}/recordings/") for a in shlex.split(command)]
    result = runner.invoke(app, args, catch_exceptions=False)
    assert result.exit_code == 0, (command, result.output)
    for word in args:  # what it was told to write, it wrote
        if word.endswith((".npz", ".csv", ".png", ".toml")) and not word.startswith("-"):
            assert (tmp_path / word).is_file(), (command, word)


def test_the_readme_lists_the_commands_it_documents() -> None:
    commands = _readme_commands()
    assert len(commands) >= 15
    for name in ("presets", "modes", "shake", "calibrate", "trim", "sweep", "bench", "version",
                 "replay", "design", "reproduce"):  # fmt: skip
        assert any(c.split()[0] == name for c in commands), name


@pytest.mark.slow
def test_reproduce_all_differs_from_the_paper_only_where_the_readme_says(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``rotor-sim reproduce --all`` (about a minute): exit 0, every figure but the two
    schematics done, and the numbers outside the paper's tolerance exactly the README's list
    (Table 2's 1F, 2F, 2L; Fig. 20's static offset, at the stated % chord)."""
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["reproduce", "--all", "--out", "report"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "report" / "summary.json").read_text())
    not_done = [i["name"] for i in summary["items"] if i["status"] != "done"]
    assert not_done == ["Fig. 22", "Fig. 33"]
    differing = {
        c["quantity"]: c["ours"]
        for item in summary["items"]
        for c in item["claims"]
        if not c["agrees"]
    }
    assert sorted(differing) == [
        "Table 2, 1F", "Table 2, 2F", "Table 2, 2L",
        "static backward offset of the absorber, 1 % damping",
    ]  # fmt: skip
    assert "Where ours differs: Table 2's 1F, 2F, 2L" in " ".join(README.read_text().split())
    (percent,) = stated(README, "Fig. 20's static offset ((N) % chord against 10-15 %)")
    assert percent.holds(differing["static backward offset of the absorber, 1 % damping"])
    (points,) = stated(README, "`--all` runs (N) points")
    assert points == summary["points_run"]
    # docs/reproduce.md's table of the figures, as printed (a trim repeats to 0.2 %)
    ours = {c["quantity"]: c["ours"] for item in summary["items"] for c in item["claims"]}
    doc = DOCS / "reproduce.md"
    rows = [
        ("| Fig. 1: stiff / soft 1/rev, reduction | about 2, about 50 % | (N), (N) % |",
         ["1/rev load, stiff (1.4/rev) over soft (0.7/rev)",
          "1/rev load to remove to reach the soft blade's"]),
        ("| Fig. 2: stiff / soft 2/rev, reduction | about 7, 85 % | (N), (N) % |",
         ["2/rev load, stiff (1.4/rev) over soft (0.7/rev)",
          "2/rev load to remove to reach the soft blade's"]),
        ("| Fig. 10: ratio at 10 kg | below 50 % | (N) % |",
         ["moment ratio, 10 kg absorber (10 % of the blade), 10 % damping"]),
        ("| Fig. 15: stroke peak to peak | 33.6 cm | (N) cm",
         ["absorber stroke peak to peak (steady state)"]),
        ("| Fig. 19: ratio at 1 % | about 50 % | (N) % |",
         ["1/rev moment ratio, 6.6 Hz, 1 % damping"]),
        ("| Fig. 27: ratio, largest load state | about 50 % | (N) %",
         ["1/rev moment ratio in the largest load state swept"]),
        ("| 10.5 Hz; about 94 % | (N) Hz (0.25 Hz grid); (N) % |",
         ["2/rev absorber tuning frequency (smallest ratio of the sweep)",
          "2/rev moment absorbed at 10.5 Hz, 5 % damping"]),
        ("| 2.22 / 13.2 / 6.68 / 41.8 / 23.8 Hz | (N) / (N) / (N) / (N) / (N) |",
         [f"Table 2, {mode}" for mode in ("1F", "2F", "1L", "2L", "1T")]),
        ("| 5 Hz (the excitation) | (N) Hz (best of 0.5 Hz grid)",
         ["tuning frequency (smallest ratio of the sweep)"]),
        ("| about 6.6 Hz | (N) Hz (best of 0.2 Hz grid)",
         ["1/rev absorber tuning frequency f_a0 (smallest ratio of the sweep)"]),
        ("| 10-15 % chord backward | (N) % |",
         ["static backward offset of the absorber, 1 % damping"]),
        ("| Fig. 32: absorbed, largest load state | about 90 % | (N) % |",
         ["2/rev moment absorbed in the largest load state swept"]),
        ("| the formula | (N) N m, the formula's within 0.5 % |",
         ["mean tip lag moment against M_tip = m_a Omega^2 R x_a (x_a: our mean position)"]),
    ]  # fmt: skip
    for pattern, quantities in rows:
        for figure, quantity in zip(stated(doc, pattern), quantities, strict=True):
            assert figure.holds(ours[quantity], rel=2e-3), (quantity, figure, ours[quantity])
    # Fig. 19's ratio is the Sec. IV trims' (tests/solver/test_section4.py checks the figure
    # docs/section-iv.md states against its cold trims): within 1.5 %, as the sweep starts
    # trims warm (within their tolerances, about 1 % of the 1/rev moment, solver.sweep)
    (section_iv_ratio,) = stated(
        DOCS / "section-iv.md", "| 1/rev ratio, 6.6 Hz, 1 % (Figs. 19, 21) | about 0.50 | (N) ("
    )
    fig19 = ours["1/rev moment ratio, 6.6 Hz, 1 % damping"] / 100.0
    assert fig19 == pytest.approx(section_iv_ratio, rel=0.015)
    assert (tmp_path / "report" / "fig19.png").stat().st_size > 10_000


def test_the_out_of_reach_example_of_the_docs() -> None:
    """docs/aeroelastic-rotor.md's example of a target beyond the trim's envelope."""
    revolutions, limit_deg, reached = stated(
        DOCS / "aeroelastic-rotor.md",
        '--thrust-coefficient 0.05` ends after (N) revolutions with "C_T 0.05 is out of reach:'
        ' at the collective limit ((N) deg) the rotor gives C_T (N)"',
    )
    data = trim_command("stiff-inplane-1rev-absorber", thrust_coefficient=0.05)
    assert not data["converged"] and data["revolutions"] == revolutions
    assert f"at the collective limit ({limit_deg:.1f} deg) the rotor gives C_T" in data["message"]
    assert reached.holds(float(data["message"].rsplit("C_T ", 1)[1]))


def test_the_design_defaults_the_docs_state() -> None:
    """docs/design.md's defaults of the search are `solver.design`'s, and the frequency box
    it quotes for each Sec. IV preset is the one the search takes."""
    lo, hi, f1_lo, f1_hi, f2_lo, f2_hi, s_lo, s_hi = stated(
        DESIGN_MD,
        "(default (N)-(N) of the frequency `f_Omega sqrt(n^2 + 1)` that tunes the centrifugally"
        " softened absorber to n/rev: (N)-(N) Hz for the 1/rev and (N)-(N) Hz for the 2/rev"
        " preset; shake (N)-(N) of 1L)",
    )
    assert (lo, hi) == TUNED_FREQUENCY_BOX and (s_lo, s_hi) == SHAKE_FREQUENCY_BOX
    for n, (low, high) in ((1, (f1_lo, f1_hi)), (2, (f2_lo, f2_hi))):
        preset = ("stiff-inplane-1rev-absorber", "stiff-inplane-2rev-absorber")[n - 1]
        f = tuned_frequency_hz(load_preset(preset).rotor.rotor_speed_rad_s, n)
        assert low.holds(lo * f) and high.holds(hi * f), (n, lo * f, hi * f)
    assert stated(DESIGN_MD, "`--damping-range` (default (N):(N), logarithmic)") == DAMPING_BOX
    grid_2 = stated(DESIGN_MD, "points per axis (default (N)x(N), (N)x(N)x(N) with the position)")
    assert grid_2 == GRID[2] + GRID[3]
    (radius,) = stated(DESIGN_MD, "Each run stops at a trust radius of (N) % of the box")
    assert radius / 100 == FINAL_RADIUS
    (gain,) = stated(DESIGN_MD, "until both forms in a row gain nothing ((N) of J)")
    assert gain == RESTART_GAIN
    (budget,) = stated(DESIGN_MD, "`--max-evaluations` designs (default (N)) are spent")
    assert budget == MAX_EVALUATIONS
    help_text = " ".join(runner.invoke(app, ["design", "--help"]).output.split())
    assert f"(0: the grid only; default {MAX_EVALUATIONS})" in help_text.replace("│ ", "")
    refine, boundary = stated(
        DESIGN_MD, "default 4x4 grid, (N) refinement designs and up to (N) along"
    )
    assert (refine, boundary) == (MAX_EVALUATIONS, BOUNDARY_EVALUATIONS)


def test_the_model_constants_the_readme_states() -> None:
    """The defaults and constants the README quotes in its prose are the code's."""
    mu, c_t, shaft = stated(
        README,
        "baseline: advance ratio (N), C_T (N), zero tip-path-plane tilts; shaft angle (N) deg and"
        " sea-level air",
    )
    flight = Flight()
    assert (mu, c_t) == (flight.advance_ratio, flight.thrust_coefficient)
    assert math.radians(shaft) == flight.shaft_angle_rad
    assert flight.beta_1c_rad == flight.beta_1s_rad == 0.0
    (rtol,) = stated(README, "the loads periodic (each harmonic within (N) % of itself")
    assert rtol / 100 == PERIODIC_RTOL
    low, high, cyclic = stated(
        README, "envelope (collective (N) to (N) deg, cyclics within (N) deg"
    )
    limits = TrimLimits()
    assert (math.radians(low), math.radians(high)) == (
        limits.collective_min_rad,
        limits.collective_max_rad,
    )
    assert math.radians(cyclic) == limits.cyclic_max_rad
    (rho_inf,) = stated(README, "use generalized-alpha (`rho_inf = (N)`, second order)")
    assert rho_inf == BLADE_RHO_INF
    substeps = stated(README, "tried again cut into (N), (N) and (N) substeps")
    assert substeps == RETRY_SUBSTEPS and substeps[-1] == MAX_SUBSTEPS
    (moment,) = stated(
        README, "(a root moment over (N) m Omega^2 R^2, the absorber more than a chord from its"
    )
    assert moment == ENVELOPE_MOMENT and ENVELOPE_STROKE_CHORDS == 1.0  # "a chord"
    (scale,) = stated(README, "(elastic deflections scaled (N)x for visibility)")
    assert scale == inspect.signature(RerunStream).parameters["deflection_scale"].default
    (depth,) = stated(README, "*command* reliable, keep last (N), volatile;")
    assert depth == COMMAND_QOS.depth == STREAM_QOS.depth
    # the Sec. III absorber (5 Hz) sits at f_Omega of 300 rpm: its rotating stiffness is zero
    absorber_hz, f_omega = stated(
        README, "so the Sec. III absorber ((N) Hz) diverges at 300 rpm ((N) Hz)"
    )
    assert absorber_hz == 5.0 and f_omega.holds(300.0 / 60.0)
    (duration_s,) = stated(README, "flies `RUN_DURATION_S` ((N)) simulated seconds")
    makefile = (ROOT / "Makefile").read_text()
    assert f"RUN_DURATION_S ?= {duration_s:.1f}" in makefile
