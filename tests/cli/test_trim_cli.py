"""``rotor-sim trim``, `solver.flight.trim_rotor` and saved states (`solver.snapshots`).

1. Bad input: a NaN, negative or out-of-range flight state or target is a usage error (exit 2)
   naming the option, before any simulation; a preset field by ``--set flight...`` likewise.
2. A target out of reach (C_T 0.05) ends with ``converged`` false, exit status 1, every
   revolution in the history and a plain message; the JSON has the keys of the issue.
3. A trimmed-then-saved state loads back into a simulation that continues bit for bit as the
   saved one does (every output of 40 steps compared with ==), and a file that is not a saved
   state is refused with a message.
4. The trim itself converges (C_T within 1e-5, tilts within 0.01 deg) and reports periodic
   loads for the baseline blade (slow).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from solver.params import ParameterError
from solver.simulation import RotorSimulation
from solver.snapshots import load_simulation, read_header, save_simulation
from solver.trim import THRUST_TOLERANCE, TILT_TOLERANCE_RAD
from tests.cli.test_cli import invoke, plain

KEYS = {
    "converged", "revolutions", "controls_deg", "thrust_coefficient", "beta1c_deg",
    "beta1s_deg", "root_lag_moment_harmonics", "tip_lag_moment_mean",
    "absorber_stroke_peak_to_peak", "absorber_offset_mean", "wall_time_s",
}  # fmt: skip


@pytest.mark.parametrize(
    ("option", "value", "named"),
    [
        ("--advance-ratio", "nan", "--advance-ratio"),
        ("--advance-ratio", "-0.1", "--advance-ratio"),
        ("--thrust-coefficient", "-0.001", "--thrust-coefficient"),
        ("--thrust-coefficient", "inf", "--thrust-coefficient"),
        ("--beta1c-deg", "40", "--beta1c-deg"),
        ("--shaft-angle-deg", "nan", "--shaft-angle-deg"),
        ("--air-density", "0", "--air-density"),
        ("--absorber-frequency", "-3", "--absorber-frequency"),
        ("--set", "flight.advance_ratio=-1", "flight"),
    ],
)
def test_bad_flight_states_are_usage_errors_naming_the_option(option, value, named) -> None:
    result = invoke("trim", "stiff-inplane-1rev-absorber", option, value)
    assert result.exit_code == 2, result.output
    assert named in plain(result.output)


def test_target_out_of_reach_ends_unconverged_with_its_history() -> None:
    result = invoke(
        "trim", "stiff-inplane-baseline", "--thrust-coefficient", "0.05",
        "--azimuth-step-deg", "4", "--max-revolutions", "5", "--json",
    )  # fmt: skip
    assert result.exit_code == 1, result.output
    data = json.loads(result.output)
    assert KEYS <= set(data)
    assert data["converged"] is False
    # the closed-form collective of C_T 0.05 is beyond the 20 deg limit: out of reach at once
    assert data["revolutions"] == 3 == len(data["history"])
    assert "C_T 0.05 is out of reach: at the collective limit (20.0 deg)" in data["message"]
    assert set(data["root_lag_moment_harmonics"]) == {"1", "2", "3", "4"}
    assert data["absorber_stroke_peak_to_peak"] is None  # no absorber on the baseline
    assert data["history"][0]["thrust_coefficient"] < 0.05


def test_a_target_beyond_the_trim_envelope_stops_there_and_says_so() -> None:
    """C_T 0.05: Eq. 16 drives the collective to the preset's [trim] limit (20 deg by default)
    and, pushed past it three revolutions in a row, the trim stops with the best C_T the rotor
    gives there; a lower limit by --set stops it at that one."""
    for changes, limit_deg in (((), 20.0), (("--set", "trim.collective_max_deg=8"), 8.0)):
        result = invoke(
            "trim", "stiff-inplane-baseline", "--thrust-coefficient", "0.05",
            "--azimuth-step-deg", "4", *changes, "--json",
        )  # fmt: skip
        assert result.exit_code == 1, result.output
        data = json.loads(result.output)
        assert data["converged"] is False
        message = data["message"]
        assert f"C_T 0.05 is out of reach: at the collective limit ({limit_deg:.1f} deg)" in message
        reached = float(message.rsplit("C_T ", 1)[1])
        assert reached == pytest.approx(data["history"][-1]["thrust_coefficient"], abs=1e-4)
        assert reached < 0.05
        assert data["revolutions"] < 30  # stopped, not flown on to the revolution limit
        assert all(h["controls_deg"][0] <= limit_deg + 1e-9 for h in data["history"])


def test_a_saved_state_continues_bit_for_bit(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(
        "stiff-inplane-1rev-absorber", 4.0, changes={"aerodynamics.enabled": True}
    )
    sim.trim(max_revolutions=2)
    path = save_simulation(sim, tmp_path / "trimmed", note="two revolutions")
    assert path.suffix == ".npz"
    assert read_header(path)["extra"] == {"note": "two revolutions"}
    assert read_header(path)["tangent_slots"] == 72  # the tangents kept by azimuth sector
    with np.load(path) as saved:
        assert saved["slot_tangents"].shape[1:] == (sim.system.n_dof, sim.system.n_dof)
    loaded = load_simulation(path)
    assert loaded.model == sim.model
    assert loaded.inputs == sim.inputs
    for _ in range(40):
        a, b = sim.step(), loaded.step()
        assert a.root_lag_moment_hub_nm == b.root_lag_moment_hub_nm
        assert a.stroke_m == b.stroke_m
        assert a.inflow_states == b.inflow_states
        assert np.array_equal(a.deflections, b.deflections)
    (tmp_path / "other.npz").write_bytes(b"not a zip")
    with pytest.raises(ParameterError, match="not a saved rotor-sim state"):
        load_simulation(tmp_path / "other.npz")


@pytest.mark.slow
def test_the_baseline_blade_trims_to_the_paper_baseline(tmp_path: Path) -> None:
    result = invoke(
        "trim", "stiff-inplane-baseline", "--azimuth-step-deg", "2", "--json",
        "--save-state", str(tmp_path / "baseline.npz"),
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["converged"] is True
    assert abs(data["thrust_coefficient"] - 0.006) <= THRUST_TOLERANCE
    for tilt in ("beta1c_deg", "beta1s_deg"):
        assert abs(data[tilt]) <= math.degrees(TILT_TOLERANCE_RAD)
    assert data["periodic_change"] <= 1e-3
    harmonics = data["root_lag_moment_harmonics"]
    assert harmonics["1"] > harmonics["2"] > 0.0
    assert Path(data["saved_state"]).exists()


def test_negative_tilts_shaft_angles_and_chord_offsets_are_accepted() -> None:
    """Signed options are checked for finiteness only (their ranges by `Flight` and the
    absorber): the preset's own shaft angle, -1 deg, is a valid option value."""
    result = invoke(
        "trim", "stiff-inplane-1rev-absorber", "--shaft-angle-deg", "-1", "--beta1c-deg", "-2",
        "--absorber-chord-offset", "-0.01", "--azimuth-step-deg", "4", "--max-revolutions", "1",
        "--json",
    )  # fmt: skip
    assert result.exit_code == 1, result.output  # one revolution: not trimmed, not refused
    data = json.loads(result.output)
    assert data["flight"]["shaft_angle_deg"] == pytest.approx(-1.0)
    assert data["flight"]["beta1c_target_deg"] == pytest.approx(-2.0)
