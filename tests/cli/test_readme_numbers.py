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

import inspect
import json
import math
import re
import shlex
from pathlib import Path

import pytest

from rotor_sim_node.absorber_tuner import SearchSettings
from rotor_sim_node.cli import app
from rotor_sim_node.recording import FLUSH_INTERVAL_S
from rotor_sim_node.replay import DEFAULT_CLOCK_HZ, publish_command
from solver.bench import bench_model
from solver.commands import design_command, trim_command
from solver.params import load_preset
from solver.shake import STEPS_PER_PERIOD
from solver.simulation import RotorSimulation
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


def _flown(preset: str, harmonic: int, limit: float, flights: list[str], f: float, z: float):
    """The design (f Hz, z) flown in every state: (worst moment N m, worst excursion m)."""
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
    return design["worst_moment_nm"], design["worst_excursion_m"]


DESIGNS: list[tuple[str, int, float, list[str], str]] = [
    ("stiff-inplane-1rev-absorber", 1, 0.10, [],
     "on the 1/rev preset with a 10 cm cavity (N) Hz, (N) % damping, (N) N m worst case (at mu"
     " 0.10, excursion (N) cm: the limit active)"),
    ("stiff-inplane-2rev-absorber", 2, 0.05, ["mu=0.15,ct=0.006", "mu=0.2,ct=0.008"],
     "on the 2/rev preset with 5 cm (N) Hz, (N) %, (N) N m (at mu 0.15; excursion (N) cm at mu"
     " 0.2, the limit inactive)"),
]  # fmt: skip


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
    moment, excursion = _flown(preset, harmonic, limit, flights, f_hz, z)
    assert moment_nm.holds(moment, rel=0.01), moment
    assert excursion_cm.holds(100.0 * excursion, rel=0.01), excursion
    assert excursion <= limit
    for df, dz in ((1.005, 1.0), (0.995, 1.0), (1.0, 1.05), (1.0, 0.95)):
        m, e = _flown(preset, harmonic, limit, flights, f_hz * df, z * dz)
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
        ("| 10.75 Hz (0.25 Hz grid); (N) % |", ["2/rev moment absorbed at 10.5 Hz, 5 % damping"]),
        ("| Fig. 32: absorbed, largest load state | about 90 % | (N) % |",
         ["2/rev moment absorbed in the largest load state swept"]),
        ("| the formula | (N) N m, the formula's within 0.5 % |",
         ["mean tip lag moment against M_tip = m_a Omega^2 R x_a (x_a: our mean position)"]),
    ]  # fmt: skip
    for pattern, quantities in rows:
        for figure, quantity in zip(stated(doc, pattern), quantities, strict=True):
            assert figure.holds(ours[quantity], rel=2e-3), (quantity, figure, ours[quantity])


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
