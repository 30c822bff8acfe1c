"""A `RotorSimulation` saved to a file and loaded back (e.g. a trimmed rotor that studies and
the node start from).

One ``.npz`` file (numpy's zip of arrays, no pickle): the arrays of the `Snapshot` (the
integrator's state rows and kept Newton matrices with the inverses kept by azimuth sector,
the inflow coupling's state) and a JSON
header with everything else: the format version, the model (the preset's TOML layout,
`solver.overrides.model_to_dict`), the azimuth step, the step settings and the scalar parts
of the snapshot (time, time step, azimuth origin, inputs in force, counters). Loading builds
the simulation of that model and restores the snapshot, so it continues bit for bit as the
saved one would have.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from solver.newmark import IntegratorSnapshot
from solver.overrides import model_to_dict
from solver.params import ParameterError, model_from_dict
from solver.settings import StepSettings
from solver.simulation import InputsInForce, RotorSimulation, Snapshot

FORMAT = "rotor-sim-snapshot"
VERSION = 1


def save_simulation(sim: RotorSimulation, path: str | Path, **extra: Any) -> Path:
    """Write ``sim``'s model, settings and current snapshot to ``path`` (``.npz`` added if
    missing); ``extra`` JSON-able values (e.g. the trim result) go into the header under
    ``"extra"``. Returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    snap = sim.snapshot()
    ig = snap.integrator
    header = {
        "format": FORMAT,
        "version": VERSION,
        "model": model_to_dict(sim.model),
        "azimuth_step_deg": math.degrees(2.0 * math.pi / sim.steps_per_revolution)
        if math.isfinite(sim.steps_per_revolution)
        else None,
        "time_step_s": None if math.isfinite(sim.steps_per_revolution) else sim.dt,
        "settings": dataclasses.asdict(sim.settings),
        "t": ig.t,
        "dt": ig.dt,
        "flags": list(ig.flags),
        "fresh_iterations": ig.fresh_iterations,
        "extra_corrections": ig.extra_corrections,
        "tangent_slots": len(ig.slot_tangents),
        "active_slot": ig.active_slot,
        "slot_tries": list(ig.slot_tries),
        "azimuth_origin": list(snap.azimuth_origin),
        "inputs": dataclasses.asdict(snap.inputs),
        "model_name": snap.model_name,
        "n_dof": snap.n_dof,
        "extra": extra,
    }
    arrays: dict[str, np.ndarray] = {
        "vectors": ig.vectors,
        "S": ig.S,
        "S_inv": ig.S_inv,
        "contraction": ig.contraction,
    }
    if ig.piv is not None:
        arrays["piv"] = ig.piv
    kept = [(i, inv) for i, inv in enumerate(ig.slot_tangents) if inv is not None]
    if kept:
        arrays["slot_tangent_index"] = np.array([i for i, _ in kept], dtype=np.int64)
        arrays["slot_tangents"] = np.stack([inv for _, inv in kept])
    if snap.inflow is not None:
        arrays["inflow"] = snap.inflow
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays["header"] = np.array(json.dumps(header))
    np.savez(path, **arrays)  # type: ignore[arg-type]
    return path


def read_header(path: str | Path) -> dict[str, Any]:
    """The JSON header of a saved simulation (raises ParameterError if it is not one)."""
    return _open(Path(path))[0]


def load_simulation(path: str | Path, **settings: Any) -> RotorSimulation:
    """The simulation saved at ``path``, restored to its snapshot. ``settings`` may replace
    step settings (then the continuation is no longer bit for bit the saved one's)."""
    header, arrays = _open(Path(path))
    try:
        model = model_from_dict(header["model"], default_name=header["model_name"])
    except ParameterError as error:
        raise ParameterError(f"{path}: the saved model is not valid: {error}") from None
    step_settings = StepSettings(**{**header["settings"], **settings})
    if header["azimuth_step_deg"] is not None:
        sim = RotorSimulation(model, header["azimuth_step_deg"], settings=step_settings)
    else:
        sim = RotorSimulation(model, time_step_s=header["time_step_s"], settings=step_settings)
    slot_tangents: list[np.ndarray | None] = [None] * int(header.get("tangent_slots", 0))
    for i, inv in zip(
        arrays.get("slot_tangent_index", ()), arrays.get("slot_tangents", ()), strict=True
    ):
        slot_tangents[int(i)] = np.asfortranarray(inv)
    integrator = IntegratorSnapshot(
        t=float(header["t"]),
        dt=float(header["dt"]),
        vectors=arrays["vectors"],
        S=arrays["S"],
        S_inv=arrays["S_inv"],
        piv=arrays.get("piv"),
        contraction=arrays["contraction"],
        flags=tuple(bool(f) for f in header["flags"]),  # type: ignore[arg-type]
        fresh_iterations=int(header["fresh_iterations"]),
        extra_corrections=int(header["extra_corrections"]),
        slot_tangents=tuple(slot_tangents),
        active_slot=int(header.get("active_slot", -1)),
        slot_tries=tuple(int(n) for n in header.get("slot_tries", (0, 0))),  # type: ignore[arg-type]
    )
    snapshot = Snapshot(
        integrator=integrator,
        azimuth_origin=(float(header["azimuth_origin"][0]), float(header["azimuth_origin"][1])),
        inputs=InputsInForce(**header["inputs"]),
        model_name=header["model_name"],
        n_dof=int(header["n_dof"]),
        inflow=arrays.get("inflow"),
    )
    sim.restore(snapshot)
    return sim


def _open(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            arrays = {k: data[k].copy() for k in data.files if k != "header"}
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError) as error:
        raise ParameterError(f"{path}: not a saved rotor-sim state ({error})") from None
    if header.get("format") != FORMAT:
        raise ParameterError(f"{path}: not a saved rotor-sim state")
    if header.get("version") != VERSION:
        raise ParameterError(
            f"{path}: saved state version {header.get('version')}, this rotor-sim reads {VERSION}"
        )
    return header, arrays
