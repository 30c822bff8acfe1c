"""The rotor-sim command line: JSON outputs, and usage errors instead of tracebacks."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner, Result

from rotor_sim_node.cli import app
from solver.bench import bench_model
from solver.commands import first_sentence, write_preset
from tests.reference.beam_closed_form import cantilever_bending_frequencies, torsion_frequencies
from tests.solver.test_absorber_rotating import _eigenvalues

runner = CliRunner(env={"COLUMNS": "240", "NO_COLOR": "1"})


def plain(text: str) -> str:
    """The output with the error box drawn by rich removed and whitespace collapsed."""
    for ch in "│╭╮╰╯─":
        text = text.replace(ch, " ")
    return " ".join(text.split())


def invoke(*args: str) -> Result:
    return runner.invoke(app, list(args), catch_exceptions=False)


def test_modes_json_of_the_uniform_blade() -> None:
    result = invoke("modes", "uniform-blade", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["rotor_speed_rpm"] == 0.0
    assert [m["per_rev"] for m in data["modes"]] == [None] * len(data["modes"])
    freqs = [m["frequency_hz"] for m in data["modes"]]
    assert freqs == sorted(freqs)
    by_label = {m["label"]: m["frequency_hz"] for m in data["modes"]}
    assert list(by_label)[:4] == ["1F", "1L", "2F", "1T"]
    # Independent reference: Euler-Bernoulli closed form (no rotary inertia) for 1F and 1L,
    # St Venant torsion for 1T; 0.5 % covers the rotary inertia of Table 1's mass moments.
    two_pi = 2.0 * np.pi
    f_flap = cantilever_bending_frequencies(1.875e5, 10.0, 6.0, 1)[0] / two_pi
    f_lag = cantilever_bending_frequencies(1.848e6, 10.0, 6.0, 1)[0] / two_pi
    f_tor = torsion_frequencies(8.157e4, 0.25, 6.0, 1)[0] / two_pi
    assert by_label["1F"] == pytest.approx(f_flap, rel=5e-3)
    assert by_label["1L"] == pytest.approx(f_lag, rel=5e-3)
    assert by_label["1T"] == pytest.approx(f_tor, rel=5e-3)


def test_modes_per_rev_when_rotating() -> None:
    data = json.loads(invoke("modes", "uniform-blade", "--rpm", "300", "--json").output)
    assert data["rotor_speed_rpm"] == pytest.approx(300.0)
    for m in data["modes"]:
        assert m["per_rev"] == pytest.approx(m["frequency_hz"] / 5.0, rel=1e-12)


def test_modes_text_output_lists_labels() -> None:
    result = invoke("modes", "uniform-blade", "--count", "3")
    assert result.exit_code == 0
    assert "1F" in result.output and "1L" in result.output and "2F" in result.output


def test_modes_flags_a_diverging_absorber(tmp_path: Path) -> None:
    """The Sec. III absorber (5 Hz) spun to 300 rpm (5 Hz) diverges. The table marks the
    mode, warnings on stderr say why; the JSON growth rate is the largest real root of the
    first-order linearization computed directly (numpy eigvals, +12.5 1/s; the closed-form
    divergence rate is checked in tests/solver/test_absorber_rotating.py); the stable bench
    blade (its absorber retuned to 7.07 Hz) has no warning."""
    path = tmp_path / "sec3.toml"
    sec3 = bench_model(0.0)
    write_preset(sec3, path)
    result = invoke("modes", str(path), "--rpm", "300", "--count", "4")
    assert result.exit_code == 0
    assert "UNSTABLE" in result.stdout
    assert "mode A is unstable: it grows at 12.5 1/s (a real root" in result.stderr
    assert "at or below the rotor speed 5 Hz" in result.stderr
    data = json.loads(invoke("modes", str(path), "--rpm", "300", "--json").stdout)
    unstable = [m for m in data["modes"] if not m["stable"]]
    assert [m["label"] for m in unstable] == ["A"]
    spun = sec3.with_changes(
        rotor=dataclasses.replace(sec3.rotor, rotor_speed_rad_s=300.0 * 2.0 * np.pi / 60.0)
    )
    growth = float(np.max(_eigenvalues(spun).real))
    assert unstable[0]["growth_rate_1_s"] == pytest.approx(growth, rel=1e-6)
    assert len(data["warnings"]) == 2
    write_preset(bench_model(300.0), path)
    data = json.loads(invoke("modes", str(path), "--rpm", "300", "--json").stdout)
    assert data["warnings"] == [] and all(m["stable"] for m in data["modes"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["modes", "no-such-blade"], "unknown preset 'no-such-blade'"),
        (["modes", "uniform-blade", "--rpm", "-5"], "--rpm: must be >= 0"),
        (["modes", "uniform-blade", "--rpm", "nan"], "--rpm: must be a finite number"),
        (["modes", "uniform-blade", "--elements", "0"], "--elements: must be in 1..200"),
        (["modes", "uniform-blade", "--count", "0"], "--count: must be >= 1"),
        (["modes", "uniform-blade", "--rpm", "fast"], "Invalid value for '--rpm'"),
        (["bench", "--steps", "0"], "--steps: must be in 1..100000"),
    ],
)
def test_bad_options_are_usage_errors(args: list[str], message: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert message in plain(result.output)
    assert "Traceback" not in result.output


def test_bad_preset_file_is_a_usage_error(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("[rotor]\nradius_m = 'six'\n")
    result = runner.invoke(app, ["modes", str(path)])
    assert result.exit_code == 2
    assert "radius_m: must be a finite number" in plain(result.output)


def test_presets_lists_the_uniform_blade() -> None:
    data = json.loads(invoke("presets", "--json").output)
    assert "uniform-blade" in [p["name"] for p in data["presets"]]
    # each summary is the description's whole first sentence ("Sec. IV" does not end it)
    summaries = {p["name"]: p["summary"] for p in data["presets"]}
    assert summaries["stiff-inplane-baseline"].startswith("Sec. IV baseline stiff in-plane blade")
    assert summaries["uniform-blade"].startswith(
        "The uniform blade of the paper's Table 1 (Sec. III): a"
    )
    for p in data["presets"]:
        assert p["description"].startswith(p["summary"] + ". "), p["name"]


@pytest.mark.parametrize(
    ("text", "sentence"),
    [
        (
            "Sec. IV blade, Eq. 5 and Fig. 17 (e.g. here). Then more.",
            "Sec. IV blade, Eq. 5 and Fig. 17 (e.g. here)",
        ),
        ("One sentence.", "One sentence"),
        ("No stop", "No stop"),
        ("Ends at 6.6 Hz. Next.", "Ends at 6.6 Hz"),
    ],
)
def test_first_sentence_skips_abbreviations(text: str, sentence: str) -> None:
    assert first_sentence(text) == sentence


def test_bench_json_shape() -> None:
    data = json.loads(invoke("bench", "--steps", "3", "--no-trim", "--json").output)
    assert set(data["step_time_us"]) == {"nonrotating", "rotating", "aeroelastic"}
    assert all(v > 0.0 for v in data["step_time_us"].values())
    assert data["trim_wall_time_s"] is None  # --no-trim
    assert data["details"]["rotating"]["n_dof"] == data["details"]["nonrotating"]["n_dof"] == 91
    for d in data["details"].values():
        assert d["p10_us"] <= d["median_us"] <= d["max_us"]
        assert d["tangent_refresh_us"] > d["median_us"]  # a tangent costs more than a step
        assert d["time_step_us"] == pytest.approx(1e6 / 5.0 / 360.0)  # 1 deg at 300 rpm
    text = plain(invoke("bench", "--steps", "3", "--no-trim").output)
    assert "us per step (median)" in text and "x real time at dt 556 us" in text


def test_console_script_is_installed() -> None:
    exe = Path(sys.executable).with_name("rotor-sim")
    result = subprocess.run([exe, "version"], capture_output=True, text=True, check=True)
    assert result.stdout.startswith("python ")


@pytest.mark.slow
def test_shake_reproduces_section_iii_through_the_cli() -> None:
    """The issue's Section III command. Reference: the closed-form frequency-domain solution
    (tests/reference/absorber_beam.py: 32.78 cm stroke, ratio 0.377 for the Euler-Bernoulli
    beam); the preset keeps the 0.2 kg m lagwise rotary inertia, which moves the ratio by
    < 1 %, inside the 3 % asked for. The paper's own figure is 33.6 cm and "below 0.5"."""
    result = invoke(
        "shake", "uniform-blade", "--force-amplitude", "1000", "--force-frequency", "5",
        "--absorber-mass", "6", "--absorber-frequency", "5", "--absorber-damping", "0.1",
        "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["steady"] and data["baseline_steady"]
    assert data["absorber_stroke_peak_to_peak"] == pytest.approx(0.3278, rel=0.03)
    assert data["moment_ratio"] == pytest.approx(0.3766, rel=0.03)
    assert data["moment_ratio"] < 0.5
    assert data["root_lag_moment_amplitude"] == pytest.approx(
        data["moment_ratio"] * data["baseline_root_lag_moment_amplitude"], rel=1e-12
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--force-amplitude", "-1", "--force-frequency", "5"], "--force-amplitude: must be > 0"),
        (["--force-amplitude", "1000", "--force-frequency", "inf"], "--force-frequency: must be"),
        (
            ["--force-amplitude", "1", "--force-frequency", "5", "--absorber-mass", "6"],
            "--absorber-frequency: needed, the preset 'uniform-blade' has no absorber",
        ),
        (
            ["--force-amplitude", "1", "--force-frequency", "5", "--absorber-mass", "6",
             "--absorber-frequency", "5", "--absorber-station", "7"],
            "--absorber-station: 7.0 m is beyond the blade tip",
        ),
    ],
)  # fmt: skip
def test_shake_bad_options_are_usage_errors(args: list[str], message: str) -> None:
    result = runner.invoke(app, ["shake", "uniform-blade", *args])
    assert result.exit_code == 2, result.output
    assert message in plain(result.output)


@pytest.mark.parametrize(
    ("command", "value", "message"),
    [
        ("shake", "4", "--steps-per-period"),
        ("shake", "12.5", "--steps-per-period"),
        ("shake", "many", "--steps-per-period"),
        ("shake", "12", "--steps-per-period: the error estimate reruns at half the steps"),
        ("sweep", "4", "--steps-per-period"),
        ("sweep", "64.5", "--steps-per-period"),
    ],
)
def test_bad_steps_per_period_is_a_usage_error_naming_it(
    command: str, value: str, message: str
) -> None:
    """An integer >= 8 (and >= 16 with the shake's error estimate, its default): anything
    else exits 2 with a message naming the option, before any run."""
    args = [command, "uniform-blade", "--force-amplitude", "1000", "--force-frequency", "5"]
    if command == "sweep":
        args += ["--analysis", "shake", "--vary", "absorber_mass=6", "--workers", "0"]
    result = runner.invoke(app, [*args, "--steps-per-period", value])
    assert result.exit_code == 2, result.output
    assert message in plain(result.output)


@pytest.mark.slow
def test_steps_per_period_and_the_error_estimate_reach_shake_and_sweep() -> None:
    """``--steps-per-period`` is the run's (reported back); ``shake`` reports the error
    estimate by default and not with ``--no-error-estimate``; a sweep reports it only with
    ``--error-estimate``, the same numbers in its columns as ``shake`` gives; a sweep point
    varying ``steps_per_period`` below 8 fails in its row, naming the option."""
    shake = [
        "shake", "uniform-blade", "--force-amplitude", "1000", "--force-frequency", "5",
        "--absorber-mass", "6", "--absorber-frequency", "5", "--steps-per-period", "16",
    ]  # fmt: skip
    data = json.loads(invoke(*shake, "--json").output)
    assert data["steps_per_period"] == 16
    error = data["discretization_error"]
    assert set(error) == {
        "moment_ratio", "root_lag_moment_amplitude", "baseline_root_lag_moment_amplitude",
        "absorber_stroke_amplitude", "absorber_stroke_peak_to_peak",
    }  # fmt: skip
    human = invoke(*shake).output
    assert f"time-step error (est.)      {100 * error['moment_ratio']:+.3f} %" in human
    assert (
        json.loads(invoke(*shake, "--no-error-estimate", "--json").output)["discretization_error"]
        is None
    )
    sweep = [
        "sweep", "uniform-blade", "--analysis", "shake", "--force-amplitude", "1000",
        "--force-frequency", "5", "--absorber-mass", "6", "--workers", "0", "--json",
        "--vary", "absorber_frequency=5",
    ]  # fmt: skip
    row = json.loads(invoke(*sweep, "--steps-per-period", "16", "--error-estimate").output)["rows"][
        0
    ]
    assert row["error"] == "" and row["steps_per_period"] == 16
    assert row["discretization_error.moment_ratio"] == error["moment_ratio"]
    plain_row = json.loads(invoke(*sweep, "--steps-per-period", "16").output)["rows"][0]
    assert plain_row["discretization_error"] is None
    assert plain_row["moment_ratio"] == data["moment_ratio"]
    out = invoke(*sweep[:-1], "steps_per_period=4,16", "--absorber-frequency", "5").output
    bad = json.loads(out)["rows"]
    assert "--steps-per-period: must be an integer >= 8" in bad[0]["error"]
    assert bad[1]["error"] == ""


def test_calibrate_writes_a_preset_that_puts_the_mode_on_target(tmp_path: Path) -> None:
    """Reference: for the nonrotating, unpitched cantilever the lag stiffness matrix is
    proportional to EI_lag and the mass matrix does not depend on it, so f_1L ~ sqrt(EI_lag)
    exactly and the scale must be (target / f_0)^2 (to the solver's 1e-10 tolerance)."""
    before = json.loads(invoke("modes", "uniform-blade", "--count", "2", "--json").output)
    f0 = next(m["frequency_hz"] for m in before["modes"] if m["label"] == "1L")
    out = tmp_path / "tuned.toml"
    result = invoke(
        "calibrate", "uniform-blade", "--mode", "1L", "--target-hz", "7.5",
        "--output", str(out), "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["scale"] == pytest.approx((7.5 / f0) ** 2, rel=1e-8)
    after = json.loads(invoke("modes", str(out), "--count", "3", "--json").output)
    f1 = next(m["frequency_hz"] for m in after["modes"] if m["label"] == "1L")
    assert f1 == pytest.approx(7.5, rel=1e-8)


def test_calibrate_needs_exactly_one_target() -> None:
    result = runner.invoke(app, ["calibrate", "uniform-blade", "--mode", "1L"])
    assert result.exit_code == 2
    assert "give exactly one of --target-per-rev and --target-hz" in plain(result.output)
    result = runner.invoke(app, ["calibrate", "uniform-blade", "--mode", "9Q", "--target-hz", "3"])
    assert result.exit_code == 2 and "9Q" in plain(result.output)


def test_a_diverging_run_is_an_error_message_not_a_traceback(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Whatever makes a Newmark step fail, the user sees the integrator's message (time,
    iterations, residual) and exit status 1."""
    import solver.commands
    from solver.newmark import NewmarkConvergenceError

    def failing(**_: object) -> dict[str, object]:
        raise NewmarkConvergenceError(t=1.25, iterations=20, residual_norm=3.5e2)

    monkeypatch.setattr(solver.commands, "shake_command", failing)
    result = runner.invoke(
        app, ["shake", "uniform-blade", "--force-amplitude", "1", "--force-frequency", "5"]
    )
    assert result.exit_code == 1
    assert "Newmark step to t = 1.25 s did not converge after 20 Newton iterations" in (
        result.output + (result.stderr if result.stderr_bytes is not None else "")
    )
    assert "Traceback" not in result.output


def _help_texts() -> list[tuple[str, str]]:
    """(command, text) of every command's help and every option's."""
    import typer.main

    group = typer.main.get_command(app)
    out = []
    for name, command in group.commands.items():  # type: ignore[attr-defined]
        out.append((name, command.help or ""))
        out += [(name, getattr(p, "help", None) or "") for p in command.params]
    return out


@pytest.mark.parametrize("name", sorted({name for name, _ in _help_texts()}))
def test_help_keeps_every_bracketed_word(name: str) -> None:
    """Rich markup would take ``[flight]`` for a style tag and print nothing (issue 20)."""
    shown = plain(invoke(name, "--help").output)
    words = [w for n, text in _help_texts() if n == name for w in re.findall(r"\[[^\]\s]+\]", text)]
    for word in words:
        assert word in shown, (name, word)
