"""Presets load into validated parameters; bad input names the offending field."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from solver.params import BladeModel, BladeSegment, ParameterError, available_presets, load_preset
from tests.stated import DOCS, stated

UNIFORM = Path(__file__).resolve().parents[2] / "solver" / "presets" / "uniform-blade.toml"


def test_uniform_blade_is_table_1() -> None:
    model = load_preset("uniform-blade")
    (segment,) = model.segments
    assert model.length_m == 6.0
    assert model.blade_mass_kg == pytest.approx(60.0, rel=1e-15)  # Table 1: 60 kg
    assert (segment.ea_n, segment.ei_flap_nm2, segment.ei_lag_nm2, segment.gj_nm2) == (
        1.0e8,
        1.875e5,
        1.848e6,
        8.157e4,
    )
    assert (segment.i_flap_kg_m, segment.i_lag_kg_m) == (0.05, 0.2)
    assert model.absorber is None
    assert model.damping.modes == ("1L", "2L") and model.damping.ratio == 0.01


def test_preset_by_path_equals_preset_by_name() -> None:
    assert load_preset(UNIFORM) == load_preset("uniform-blade")
    assert "uniform-blade" in available_presets()


def test_unknown_preset_lists_the_known_ones() -> None:
    with pytest.raises(ParameterError, match=r"unknown preset 'nope'.*uniform-blade"):
        load_preset("nope")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "ei_lag_nm2 = 1.848e6",
            "ei_lag_nm2 = -1.0",
            r"blade.segments\[0\].ei_lag_nm2: must be > 0",
        ),
        ("ea_n = 1.0e8", 'ea_n = "stiff"', r"ea_n: must be a finite number"),
        ("ea_n = 1.0e8", "ea_n = nan", r"ea_n: must be a finite number"),
        ("radius_m = 6.0", "radius_m = 7.0", r"rotor.radius_m: .* must equal the radius"),
        ("n_elements = 10", "n_elements = 0", r"n_elements: must be an integer in \[1, 200\]"),
        ("ratio = 0.01", "ratio = 1.5", r"damping.ratio: must be < 1"),
        ('flap = { mode = "locked" }', 'flap = { mode = "loose" }', r"hinges.flap.mode"),
        (
            "mass_kg_m = 10.0",
            "mass_kg_m = 10.0\nmass_kg = 1.0",
            r"unknown field\(s\) \['mass_kg'\]",
        ),
    ],
)
def test_bad_values_name_the_field(tmp_path: Path, old: str, new: str, message: str) -> None:
    text = UNIFORM.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ParameterError, match=message):
        load_preset(path)


def test_rpm_and_degrees_are_converted_at_the_edge(tmp_path: Path) -> None:
    text = UNIFORM.read_text().replace("rotor_speed_rpm = 0.0", "rotor_speed_rpm = 300.0")
    text = text.replace("[hinges]", "[hinges]\nprecone_deg = 2.5")
    path = tmp_path / "rpm.toml"
    path.write_text(text)
    model = load_preset(path)
    assert model.rotor.rotor_speed_rad_s == pytest.approx(10.0 * math.pi, rel=1e-15)
    assert model.hinges.precone_rad == pytest.approx(math.radians(2.5), rel=1e-15)


def test_section_iv_presets_fly_the_one_flight_state() -> None:
    """The paper's baseline flight state and our two choices live in `Flight`'s defaults;
    the Sec. IV presets write the same table out (docs/aeroelastic-rotor.md)."""
    from solver.params import Flight

    for name in (
        "stiff-inplane-baseline",
        "stiff-inplane-1rev-absorber",
        "stiff-inplane-2rev-absorber",
    ):
        assert load_preset(name).flight == Flight()
    doc, flight = DOCS / "aeroelastic-rotor.md", Flight()
    shaft_deg, f_over_a, mu, ct = stated(
        doc,
        "| shaft angle | (N) deg (forward) | the propulsive force of a fuselage with f/A = (N) at"
        " mu (N), C_T (N) |",
    )
    (rho,) = stated(doc, "| air density | (N) kg/m^3 | sea-level ISA |")
    assert math.radians(shaft_deg) == flight.shaft_angle_rad and rho == flight.air_density_kg_m3
    # the fuselage's drag balanced by the thrust's tilt: alpha = -mu^2 (f / A) / (2 C_T), rounded
    assert shaft_deg == round(math.degrees(-0.5 * mu * mu * f_over_a / ct))
    mu, ct = stated(doc, "(the paper's baseline: mu (N), C_T (N), zero tilts")
    assert (mu, ct) == (flight.advance_ratio, flight.thrust_coefficient)
    assert flight.beta_1c_rad == flight.beta_1s_rad == 0.0


def test_the_trim_envelope_table(tmp_path: Path) -> None:
    """``[trim]``: defaults when absent, degrees converted, a lower limit above the upper one,
    an unknown field or a limit out of range named."""
    from solver.params import TrimLimits

    assert load_preset("stiff-inplane-baseline").trim == TrimLimits()
    low_deg, high_deg, cyclic_deg = stated(
        DOCS / "aeroelastic-rotor.md",
        "`collective_max_deg` ((N) .. (N) deg by default) and `|theta_1c|, |theta_1s| <="
        " cyclic_max_deg` ((N) deg)",
    )
    limits = TrimLimits()
    assert tuple(math.radians(v) for v in (low_deg, high_deg, cyclic_deg)) == (
        limits.collective_min_rad,
        limits.collective_max_rad,
        limits.cyclic_max_rad,
    )
    low, high = TrimLimits().bounds()
    assert low == pytest.approx(tuple(math.radians(v) for v in (-5.0, -12.0, -12.0)))
    assert high == pytest.approx(tuple(math.radians(v) for v in (20.0, 12.0, 12.0)))
    text = UNIFORM.read_text()
    cases = [
        ("collective_max_deg = 10.0\ncyclic_max_deg = 6.0", None),
        ("collective_min_deg = 5.0\ncollective_max_deg = 4.0", r"collective_min must be below"),
        ("collective_slack_deg = 1.0", r"trim: unknown field\(s\) \['collective_slack_rad'\]"),
        ("cyclic_max_deg = 40.0", r"trim.cyclic_max_rad: must be <="),
    ]
    for table, message in cases:
        path = tmp_path / "trim.toml"
        path.write_text(text + "\n[trim]\n" + table + "\n")
        if message is None:
            model = load_preset(path)
            assert model.trim.collective_max_rad == pytest.approx(math.radians(10.0))
            assert model.trim.cyclic_max_rad == pytest.approx(math.radians(6.0))
        else:
            with pytest.raises(ParameterError, match=message):
                load_preset(path)


def test_the_section_defaults_the_docs_state() -> None:
    """docs/solver-conventions.md's defaults of the trapeze term, the aerodynamic centre and
    the root cut-out are the code's."""
    doc = DOCS / "solver-conventions.md"
    (trapeze,) = stated(doc, "`EA k_A^2` (trapeze term, N m^2, default (N))")
    (offset,) = stated(doc, "ahead of the pitch axis (default (N): the pitch axis *at*")
    (cutout,) = stated(doc, "(a radius from the hub centre; default (N))")
    fields = {f.name: f.default for f in dataclasses.fields(BladeModel)}
    assert trapeze == {f.name: f.default for f in dataclasses.fields(BladeSegment)}["ea_ka2_nm2"]
    assert (offset, cutout) == (
        fields["aerodynamic_center_offset_m"],
        fields["aerodynamic_root_cutout_m"],
    )
