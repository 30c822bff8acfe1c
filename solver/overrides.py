"""Changes to a preset by the TOML path of a field: ``--set absorber.natural_frequency_hz=7.07``.

A path names a field as the preset file spells it: tables joined by dots, an array of tables
indexed ``[i]`` or ``[*]`` (every entry), e.g. ``damping.ratio``, ``mesh.n_elements``,
``rotor.rotor_speed_rpm``, ``hinges.flap.mode``, ``blade.segments[*].ei_lag_nm2``. The changed
preset is validated like a preset file (`solver.params.model_from_dict`), so a bad path or
value raises `ParameterError` naming it. Sweeps vary fields by the same paths.
"""

from __future__ import annotations

import dataclasses
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from solver.params import BladeModel, ParameterError, model_from_dict

_STEP = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+|\*)\])?$")
_UNIT_SUFFIXES = {"_deg": "_rad", "_rpm": "_rad_s"}


def model_to_dict(model: BladeModel) -> dict[str, Any]:
    """The TOML layout of a preset, SI fields (the inverse of `model_from_dict`)."""
    data = dataclasses.asdict(model)
    out: dict[str, Any] = {"name": data.pop("name"), "description": data.pop("description")}
    out["rotor"] = data.pop("rotor")
    out["blade"] = {"segments": list(data.pop("segments"))}
    out["hinges"] = data.pop("hinges")
    absorber = data.pop("absorber")
    if absorber is not None:
        if absorber["stroke_limit_m"] is None:  # derived from the section (TOML has no null)
            del absorber["stroke_limit_m"]
        out["absorber"] = absorber
    damping = data.pop("damping")
    out["damping"] = {"modes": list(damping["modes"]), "ratio": damping["ratio"]}
    out["mesh"] = {"n_elements": data.pop("n_elements")}
    out["flight"] = data.pop("flight")
    out["trim"] = data.pop("trim")
    out["aerodynamics"] = {
        "airfoil": data.pop("airfoil"),
        "enabled": data.pop("aerodynamics_enabled"),
        "ac_offset_m": data.pop("aerodynamic_center_offset_m"),
        "root_cutout_m": data.pop("aerodynamic_root_cutout_m"),
        "inflow": data.pop("inflow_model"),
    }
    for key, value in data.items():  # e.g. lists of point masses
        if value:
            out[key] = list(value) if isinstance(value, tuple) else value
    return out


def write_preset(model: BladeModel, path: Path) -> None:
    """Write ``model`` as a preset TOML file that `load_preset` reads back equal."""
    import tomli_w

    path.write_text(tomli_w.dumps(model_to_dict(model)))


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"PATH=VALUE"`` -> ``(path, value)``; the value is read as TOML (``7.07``, ``true``,
    ``["1L", "2L"]``, ``"free"``), a bare word as a string."""
    path, sep, raw = text.partition("=")
    path, raw = path.strip(), raw.strip()
    if not sep or not path or not raw:
        raise ParameterError(f"--set {text!r}: expected FIELD=VALUE, e.g. damping.ratio=0.02")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return path, value


def apply_changes(model: BladeModel, changes: Mapping[str, Any]) -> BladeModel:
    """``model`` with each ``{path: value}`` set (module docstring), validated as a preset."""
    if not changes:
        return model
    data = model_to_dict(model)
    for path, value in changes.items():
        _set_path(data, path, value)
    try:
        return model_from_dict(data, default_name=model.name)
    except ParameterError as error:
        raise ParameterError(f"--set {', '.join(changes)}: {error}") from None


def _set_path(data: dict[str, Any], path: str, value: Any) -> None:
    steps = path.split(".")
    parsed = [_STEP.match(step) for step in steps]
    if not steps or any(m is None for m in parsed):
        raise ParameterError(f"--set {path}: not a field path such as absorber.mass_kg")
    targets: list[dict[str, Any]] = [data]
    for m in parsed[:-1]:
        assert m is not None
        key, index = m.group(1), m.group(2)
        nxt: list[dict[str, Any]] = []
        for table in targets:
            child = table.setdefault(key, [] if index is not None else {})
            if index is None:
                if not isinstance(child, dict):
                    raise ParameterError(f"--set {path}: {key} is not a table")
                nxt.append(child)
                continue
            if not isinstance(child, list):
                raise ParameterError(f"--set {path}: {key} is not an array of tables")
            if index == "*":
                nxt.extend(child)
            elif int(index) < len(child):
                nxt.append(child[int(index)])
            else:
                raise ParameterError(f"--set {path}: {key} has {len(child)} entries")
        targets = nxt
    last = parsed[-1]
    assert last is not None
    if last.group(2) is not None:
        raise ParameterError(f"--set {path}: the last step must be a field name")
    name = last.group(1)
    for table in targets:
        for suffix, si in _UNIT_SUFFIXES.items():  # a _deg / _rpm field replaces its SI twin
            if name.endswith(suffix):
                table.pop(name[: -len(suffix)] + si, None)
        table[name] = value
