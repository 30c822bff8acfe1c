"""``--set`` on the command line, and runs that fail: a message and exit status 1.

1. ``--set`` reaches the model: the modes of the 1/rev absorber preset with its absorber
   retuned through ``--set absorber.natural_frequency_hz`` equal those of ``--absorber-
   frequency`` (same model by two paths) and differ from the preset's; a bad path is a usage
   error naming it (exit 2).
2. The zero-damping Sec. III baseline (issue 7, item 6): the human output says what the JSON
   says, a note that the periodic state was found by shooting.
3. A failed run (a time step that does not converge, raised from inside the command) is an
   error message on stderr with exit status 1, not a traceback.
"""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from rotor_sim_node.cli import app
from solver.simulation import StepFailedError

runner = CliRunner(env={"COLUMNS": "240", "NO_COLOR": "1"})
PRESET = "stiff-inplane-1rev-absorber"


def _modes(*extra: str) -> list[float]:
    result = runner.invoke(app, ["modes", PRESET, "--rpm", "300", "--json", *extra])
    assert result.exit_code == 0, result.output
    return [m["frequency_hz"] for m in json.loads(result.output)["modes"]]


def test_set_reaches_the_model_and_bad_paths_are_usage_errors() -> None:
    by_set = _modes("--set", "absorber.natural_frequency_hz=7.0711")
    by_option = _modes("--absorber-frequency", "7.0711")
    assert by_set == by_option
    assert by_set != _modes()
    bad = runner.invoke(app, ["modes", PRESET, "--set", "absorber.mass_kgs=3"])
    assert bad.exit_code == 2 and "mass_kgs" in bad.output
    malformed = runner.invoke(app, ["modes", PRESET, "--set", "absorber.mass_kg"])
    assert malformed.exit_code == 2 and "FIELD=VALUE" in malformed.output


@pytest.mark.slow
def test_shake_human_output_says_how_the_steady_state_was_found() -> None:
    args = ["shake", "uniform-blade", "--force-amplitude", "1000", "--force-frequency", "5"]
    args += ["--absorber-mass", "6", "--absorber-frequency", "5", "--absorber-damping", "0.1"]
    args += ["--set", "damping.ratio=0.0"]
    data = json.loads(runner.invoke(app, [*args, "--json"]).output)
    assert data["baseline_method"] == "shooting" and data["steady"] and data["baseline_steady"]
    human = runner.invoke(app, args)
    assert human.exit_code == 0
    assert f"moment ratio                {data['moment_ratio']:.4f}" in human.output
    assert "shooting" in human.output.split("note:")[1]


def test_a_failed_run_is_an_error_message_with_status_1(monkeypatch) -> None:
    def failing(**kwargs):
        raise StepFailedError(0.01, 20, 3.0, "no Newton convergence")

    monkeypatch.setattr("solver.commands.shake_command", failing)
    args = ["shake", "uniform-blade", "--force-amplitude", "1000", "--force-frequency", "5"]
    result = runner.invoke(app, args)
    assert result.exit_code == 1
    assert "Error: step to t = 0.01 s failed after 20 Newton iterations" in result.output
