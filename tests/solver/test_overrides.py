"""``--set FIELD=VALUE``: preset changes by TOML path (`solver.overrides`).

Each path lands on the field it names (compared with the dataclass field), ``[*]`` reaches
every entry of an array of tables, a ``_deg`` / ``_rpm`` field replaces its SI twin, an
unchanged write gives back an equal model, and a bad path or value is refused naming it.
"""

from __future__ import annotations

import math

import pytest

from solver.overrides import apply_changes, model_to_dict, parse_assignment
from solver.params import ParameterError, load_preset, model_from_dict

PRESET = "stiff-inplane-1rev-absorber"


def test_paths_land_on_their_fields() -> None:
    model = load_preset(PRESET)
    changed = apply_changes(
        model,
        {
            "absorber.natural_frequency_hz": 7.0711,
            "damping.ratio": 0.02,
            "mesh.n_elements": 12,
            "rotor.rotor_speed_rpm": 250.0,
            "hinges.precone_deg": 2.0,
            "blade.segments[*].ei_lag_nm2": 1.0e6,
            "blade.segments[0].mass_kg_m": 11.0,
        },
    )
    assert changed.absorber is not None and model.absorber is not None
    assert changed.absorber.natural_frequency_hz == 7.0711
    assert changed.absorber.mass_kg == model.absorber.mass_kg
    assert changed.damping.ratio == 0.02 and changed.n_elements == 12
    assert changed.rotor.rotor_speed_rad_s == pytest.approx(250.0 * math.pi / 30.0, rel=1e-15)
    assert changed.hinges.precone_rad == pytest.approx(math.radians(2.0), rel=1e-15)
    assert all(s.ei_lag_nm2 == 1.0e6 for s in changed.segments)
    assert changed.segments[0].mass_kg_m == 11.0
    assert changed.segments[1].mass_kg_m == model.segments[1].mass_kg_m


def test_no_change_gives_an_equal_model() -> None:
    model = load_preset(PRESET)
    assert model_from_dict(model_to_dict(model), default_name=model.name) == model
    assert apply_changes(model, {"damping.ratio": model.damping.ratio}) == model


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"absorber.mass_kgs": 1.0}, "mass_kgs"),
        ({"absorber.mass_kg": -1.0}, "mass_kg"),
        ({"blade.segments[9].mass_kg_m": 1.0}, "entries"),
        ({"damping..ratio": 1.0}, "field path"),
        ({"rotor.radius_m": "six"}, "radius_m"),
    ],
)
def test_bad_paths_and_values_are_refused_naming_them(changes, message) -> None:
    with pytest.raises(ParameterError, match=message):
        apply_changes(load_preset(PRESET), changes)


def test_parse_assignment_reads_toml_values() -> None:
    assert parse_assignment("damping.ratio=0.02") == ("damping.ratio", 0.02)
    assert parse_assignment("mesh.n_elements = 12") == ("mesh.n_elements", 12)
    assert parse_assignment("hinges.flap.mode=free") == ("hinges.flap.mode", "free")
    assert parse_assignment('damping.modes=["1L", "2L"]') == ("damping.modes", ["1L", "2L"])
    for bad in ("damping.ratio", "=1", "damping.ratio="):
        with pytest.raises(ParameterError, match="FIELD=VALUE"):
            parse_assignment(bad)
