"""Rerun streaming of a RotorSimulation (`rotor_sim_node.rerun_stream`), read back from the file.

A simulation is stepped with a `RerunStream` in mode ``save``; the .rrd is read back with
``rr.chunk.RrdReader`` and checked against what the simulation gave: the documented entity
paths (and no others), the ``sim_time`` of every row equal to the steps' times (ns), the
logged loads equal (==) to the Outputs, the blade strip equal to Eq. 5 computed
independently with `solver.kinematics.position` (hinged blade with offsets, precone, pitch
hinge, absorber off a node: `solver.kinematics.absorber_position`), the rigid blade of
``deflection_scale=0`` on ``R (-cos psi, sin psi, 0)``, the scale linear on the elastic
displacements, NaN inflow skipped, the revolution and trim entities, the blueprint. Mode
``connect`` is checked against the viewer binary listening with ``--save``. Bad modes,
targets, ports and options are refused with the field named.
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import time
import warnings
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr
from rerun.error_utils import RerunWarning

from rotor_sim_node.rerun_stream import (
    APPLICATION_ID,
    RERUN_MODES,
    TIMELINE,
    RerunStream,
    open_rerun_stream,
    rerun_binary,
    rerun_mode_problem,
    rerun_port_problem,
    rerun_target_problem,
    viewer_environment,
)
from solver.kinematics import T_fr, T_rs, absorber_position, position
from solver.loads import hinge_angles
from solver.revolution import RevolutionRecorder
from solver.simulation import Inputs, Outputs, RotorSimulation
from solver.structure.element import shape_matrix
from tests.solver.test_system import _case

PRESET = "stiff-inplane-1rev-absorber"
STEP_DEG = 4.0
NO_AIR = {"aerodynamics.enabled": False}

SCALARS = {
    "loads/root/lag_moment_hub_nm": "root_lag_moment_hub_nm",
    "loads/root/flap_moment_hub_nm": "root_flap_moment_hub_nm",
    "loads/tip/lag_moment_nm": "tip_lag_moment_nm",
    "absorber/stroke_m": "stroke_m",
}
CONTROLS = {
    "controls/collective_deg": "collective_rad",
    "controls/lateral_cyclic_deg": "lateral_cyclic_rad",
    "controls/longitudinal_cyclic_deg": "longitudinal_cyclic_rad",
}
AERO = (
    "aero/thrust_coefficient",
    "aero/inflow/lambda_0",
    "aero/inflow/lambda_1s",
    "aero/inflow/lambda_1c",
)


# --- reading an .rrd back ---------------------------------------------------------------------
class Rrd:
    """What an .rrd holds: static components per entity, temporal rows per entity in time
    order (``sim_time`` in ns), the stores."""

    def __init__(self, path: Path) -> None:
        with warnings.catch_warnings():  # a file without footer (the connect test) warns
            warnings.simplefilter("ignore", RerunWarning)
            reader = rr.chunk.RrdReader(path)
            self.recordings = reader.recordings()
            self.blueprints = reader.blueprints()
            chunks = list(reader.stream())
            self.blueprint_chunks = (
                list(reader.stream(store=self.blueprints[0])) if self.blueprints else []
            )
        self.static: dict[str, dict[str, Any]] = defaultdict(dict)
        self._rows: dict[str, list[tuple[int, dict[str, Any]]]] = defaultdict(list)
        for chunk in chunks:
            entity = chunk.entity_path.lstrip("/")
            batch = chunk.to_record_batch()
            names = [n for n in batch.schema.names if ":" in n]
            if chunk.is_static:
                for n in names:
                    self.static[entity][n] = batch.column(n).to_pylist()[-1]
                continue
            assert chunk.timeline_names == [TIMELINE], (entity, chunk.timeline_names)
            times = batch.column(TIMELINE).cast(pa.int64()).to_numpy()
            columns = {n: batch.column(n).to_pylist() for n in names}
            for i, t in enumerate(times):
                self._rows[entity].append((int(t), {n: columns[n][i] for n in names}))
        for rows in self._rows.values():
            rows.sort(key=lambda row: row[0])

    @property
    def temporal_entities(self) -> set[str]:
        return set(self._rows)

    def series(self, entity: str, component: str) -> tuple[np.ndarray, list[Any]]:
        """(times in ns, values) of ``component`` on ``entity``, in time order."""
        rows = [(t, r[component]) for t, r in self._rows[entity] if component in r]
        return np.array([t for t, _ in rows], dtype=np.int64), [v for _, v in rows]

    def scalars(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        times, values = self.series(entity, "Scalars:scalars")
        assert all(len(v) == 1 for v in values)
        return times, np.array([v[0] for v in values])


def _ns(times_s: list[float]) -> np.ndarray:
    return np.array([round(t * 1e9) for t in times_s], dtype=np.int64)


def _copy(out: Outputs) -> dict[str, Any]:
    keep = {name: getattr(out, name) for name in (*SCALARS.values(), "time_s", "azimuth_rad")}
    keep.update({name: getattr(out.inputs, name) for name in CONTROLS.values()})
    keep["deflections"] = out.deflections.copy()
    keep["thrust_coefficient"] = out.thrust_coefficient
    keep["inflow_states"] = out.inflow_states
    return keep


def _run(
    sim: RotorSimulation,
    streams: list[RerunStream],
    n_steps: int,
    first: Inputs | None = None,
    each: Callable[[Outputs], None] | None = None,
) -> list[dict[str, Any]]:
    """Step ``n_steps``, logging each step to every stream; copies of the outputs and of q."""
    kept = []
    out: Outputs | None = None
    for k in range(n_steps):
        out = sim.step(first if (k == 0 and first is not None) else Inputs(), out)
        if each is not None:
            each(out)
        for stream in streams:
            stream.log_step(out)
        row = _copy(out)
        row["q"] = sim.state.q.copy()
        row["hinges"] = hinge_angles(sim.system, sim.state.q, out.time_s)
        kept.append(row)
    return kept


def _tip_force(sim_model: Any, lag_n: float, flap_n: float) -> Callable[[float, np.ndarray], None]:
    """A constant lag and flap force (N) on the tip node (applied generalized force)."""
    from solver.dofs import build_dof_map

    dofs = build_dof_map(sim_model)
    iv = dofs.node_dof(sim_model.n_elements, "v")
    iw = dofs.node_dof(sim_model.n_elements, "w")

    def force(_t: float, out: np.ndarray) -> None:
        out[iv] += lag_n
        out[iw] += flap_n

    return force


def load_model() -> Any:
    """The preset's model (for its DOF map)."""
    from solver.params import load_preset

    return load_preset(PRESET)


# --- what is logged -------------------------------------------------------------------------
def test_entities_times_and_loads_equal_the_steps(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    path = tmp_path / "sub" / "run.rrd"  # the directory is created
    stream = RerunStream(sim, "save", path, batch_steps=7)  # several sends and a partial one
    first = Inputs(collective_rad=math.radians(6.0), lateral_cyclic_rad=math.radians(1.0))
    kept = _run(sim, [stream], 30, first)
    stream.close()
    rrd = Rrd(path)

    assert [r.application_id for r in rrd.recordings] == [APPLICATION_ID]
    assert rrd.static["__properties"]["RecordingInfo:name"] == [PRESET]
    expected = {*SCALARS, *CONTROLS, "rotor/blade", "rotor/absorber"}
    assert rrd.temporal_entities == expected  # no aero without air loads, no harmonics yet
    for entity in ("rotor", "rotor/shaft_axes", "rotor/disk", "rotor/blade", "rotor/absorber"):
        assert entity in rrd.static, entity
    assert rrd.static["rotor"]["ViewCoordinates:xyz"] == [[5, 3, 2]]  # Forward, Right, Down
    times = _ns([k["time_s"] for k in kept])
    assert len(set(times.tolist())) == len(kept)
    for entity, field in SCALARS.items():
        t, values = rrd.scalars(entity)
        np.testing.assert_array_equal(t, times, err_msg=entity)
        assert values.tolist() == [k[field] for k in kept], entity
    for entity, field in CONTROLS.items():
        t, values = rrd.scalars(entity)
        np.testing.assert_array_equal(t, times)
        assert values.tolist() == [math.degrees(k[field]) for k in kept], entity
    # the lateral cyclic moves the pitch with the azimuth, so the loads differ step to step
    assert len(set(rrd.scalars("loads/root/lag_moment_hub_nm")[1].tolist())) == len(kept)
    t, strips = rrd.series("rotor/blade", "LineStrips3D:strips")
    np.testing.assert_array_equal(t, times)
    assert all(len(s) == 1 and len(s[0]) == sim.model.n_elements + 4 for s in strips)


def test_blade_and_absorber_are_eq5_and_eq14_of_the_state(tmp_path: Path) -> None:
    """Hinged blade: offsets 0.15/0.1/0.05 m, precone 2.5 deg, sprung flap and pitch, free
    lag, pretwist -8 deg, the absorber at 5.65 m (inside an element) 3 cm behind the pitch
    axis; a tip force bends it. deflection_scale 1: the strip and the absorber equal
    `solver.kinematics.position` / `absorber_position` of the state turned by T_rs(psi)."""
    model, _, _ = _case("hinged-absorber-damped")
    sim = RotorSimulation(model, STEP_DEG, applied_force=_tip_force(model, 3000.0, 1500.0))
    path = tmp_path / "hinged.rrd"
    stream = RerunStream(sim, "save", path, deflection_scale=1.0)
    kept = _run(sim, [stream], 25, Inputs(collective_rad=math.radians(5.0)))
    stream.close()
    rrd = Rrd(path)
    _, strips = rrd.series("rotor/blade", "LineStrips3D:strips")
    _, absorbers = rrd.series("rotor/absorber", "Points3D:positions")
    h, a = model.hinges, model.absorber
    assert a is not None
    dofs = sim.system.dofs
    length = sim.system.element_length_m
    element = int(a.station_m // length)
    S = shape_matrix(a.station_m / length - element, length)
    biggest = 0.0
    for k, row in enumerate(kept):
        q, (beta, zeta, theta) = row["q"], row["hinges"]
        t_rs = T_rs(row["azimuth_rad"])
        points = np.array(strips[k][0])
        expected = [np.zeros(3), t_rs.T @ [h.d_of_m, 0.0, 0.0]]
        expected.append(t_rs.T @ (np.array([h.d_of_m, 0, 0]) + h.d_fl_m * T_fr(beta).T[:, 0]))
        for node in range(model.n_elements + 1):
            nodal = {kind: 0.0 for kind in ("u", "v", "v'", "w", "w'", "phi")}
            if node > 0:
                nodal = {kind: q[dofs.node_dof(node, kind)] for kind in nodal}
            z = [beta, zeta, theta, nodal["u"], nodal["v"], nodal["w"], nodal["v'"],
                 nodal["w'"], nodal["phi"]]  # fmt: skip
            x = node * length
            r = position(np.array(z), x, 0.0, 0.0, h.d_of_m, h.d_fl_m, h.d_lp_m, 0.0)
            expected.append(t_rs.T @ r)
            biggest = max(biggest, math.hypot(nodal["v"], nodal["w"]))
        np.testing.assert_allclose(points, np.array(expected), rtol=0, atol=2e-5)
        q_e = np.array([q[i] if i >= 0 else 0.0 for i in dofs.element_dofs[element]])
        zl = S @ q_e  # u, u', v, v', v'', w, w', w'', phi, phi'
        z_a = np.array([beta, zeta, theta, zl[0], zl[2], zl[5], zl[3], zl[6], zl[8]])
        r_a = absorber_position(
            z_a, q[dofs.absorber_index], a.station_m, a.initial_offset_m,
            h.d_of_m, h.d_fl_m, h.d_lp_m, model.segment_at(a.station_m).pretwist_rad,
        )  # fmt: skip
        np.testing.assert_allclose(absorbers[k][0], t_rs.T @ r_a, rtol=0, atol=2e-5)
    assert biggest > 0.01  # the check sees the elastic deflections (m), far above atol


def test_deflection_scale_zero_is_the_rigid_blade_and_the_scale_is_linear(tmp_path: Path) -> None:
    """Hingeless, no offsets: with scale 0 the pitch axis lies on x (-cos psi, sin psi, 0)
    whatever the deformation; blade(10) - blade(0) == 10 (blade(1) - blade(0))."""
    sim = RotorSimulation.from_preset(
        PRESET, STEP_DEG, changes=NO_AIR, applied_force=_tip_force(load_model(), 2000.0, 800.0)
    )
    scales = (0.0, 1.0, 10.0)
    paths = [tmp_path / f"scale{s:g}.rrd" for s in scales]
    streams = [
        RerunStream(sim, "save", p, deflection_scale=s) for p, s in zip(paths, scales, strict=True)
    ]
    kept = _run(sim, streams, 20, Inputs(collective_rad=math.radians(8.0)))
    for stream in streams:
        stream.close()
    blades = []
    for p in paths:
        _, strips = Rrd(p).series("rotor/blade", "LineStrips3D:strips")
        blades.append(np.array([s[0] for s in strips]))
    rigid, true, tenfold = blades
    x = np.arange(sim.model.n_elements + 1) * sim.system.element_length_m
    for k, row in enumerate(kept):
        psi = row["azimuth_rad"]
        direction = np.array([-math.cos(psi), math.sin(psi), 0.0])
        np.testing.assert_allclose(rigid[k, 3:], np.outer(x, direction), rtol=0, atol=1e-5)
        np.testing.assert_allclose(rigid[k, :3], 0.0, atol=0)
    _, absorbers = Rrd(paths[0]).series("rotor/absorber", "Points3D:positions")
    for k, row in enumerate(kept):  # tip absorber on the pitch axis: at R on the rigid blade
        psi = row["azimuth_rad"]
        expected = 6.0 * np.array([-math.cos(psi), math.sin(psi), 0.0])
        np.testing.assert_allclose(absorbers[k][0], expected, rtol=0, atol=1e-5)
    elastic = true - rigid
    assert np.max(np.abs(elastic)) > 0.01  # m: the tip force bends the blade
    np.testing.assert_allclose(tenfold - rigid, 10.0 * elastic, rtol=0, atol=5e-5)


def test_inflow_and_thrust_with_air_loads_nan_skipped(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes={"aerodynamics.enabled": True})
    path = tmp_path / "air.rrd"
    stream = RerunStream(sim, "save", path, geometry_every=4)

    def blank_some(out: Outputs) -> None:  # NaN now and then: what the sink must skip
        if round(out.time_s / sim.dt) % 5 == 0:
            out.inflow_states = (math.nan, out.inflow_states[1], math.nan)
            out.thrust_coefficient = math.nan

    kept = _run(sim, [stream], 20, Inputs(collective_rad=math.radians(8.0)), each=blank_some)
    stream.close()
    rrd = Rrd(path)
    assert set(AERO) <= rrd.temporal_entities
    fields = [
        ("aero/thrust_coefficient", lambda r: r["thrust_coefficient"]),
        *((entity, lambda r, i=i: r["inflow_states"][i]) for i, entity in enumerate(AERO[1:])),
    ]
    for entity, get in fields:
        finite = [
            (t, get(r))
            for t, r in zip(_ns([r["time_s"] for r in kept]), kept, strict=True)
            if math.isfinite(get(r))
        ]
        assert 0 < len(finite), entity
        t, values = rrd.scalars(entity)
        assert t.tolist() == [f[0] for f in finite], entity
        assert values.tolist() == [f[1] for f in finite], entity
    assert len(rrd.scalars("aero/inflow/lambda_1s")[1]) == len(kept)  # none blanked
    t_geometry, _ = rrd.series("rotor/blade", "LineStrips3D:strips")
    assert t_geometry.tolist() == _ns([r["time_s"] for r in kept])[::4].tolist()


def test_revolution_and_trim_entities(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    path = tmp_path / "rev.rrd"
    stream = RerunStream(sim, "save", path)
    recorder = RevolutionRecorder.for_azimuth_step(STEP_DEG)
    summaries = []
    out: Outputs | None = None
    for k in range(round(2 * 360 / STEP_DEG)):
        out = sim.step(Inputs(lateral_cyclic_rad=math.radians(2.0)) if k == 0 else Inputs(), out)
        stream.log_step(out)
        summary = recorder.push(out)
        if summary is not None:
            stream.log_revolution(summary)
            summaries.append(summary)
    stream.log_trim((0.1, 0.01, -0.02), (0.006, 0.001, math.nan), True)
    trim_time = sim.time_s
    stream.close()
    assert len(summaries) == 2
    rrd = Rrd(path)
    for n in (1, 2):
        t, values = rrd.scalars(f"harmonics/root_lag_moment_hub_nm/amplitude_{n}p_nm")
        assert t.tolist() == _ns([s.end_time_s for s in summaries]).tolist()
        expected = [float(s.harmonics.amplitude[n, 0]) for s in summaries]  # channel 0
        assert summaries[0].channels[0] == "root_lag_moment_hub_nm"
        assert values.tolist() == expected
        assert max(expected) > 0.0
    t, change = rrd.scalars("harmonics/change")  # the first revolution's (inf) is skipped
    assert t.tolist() == _ns([summaries[1].end_time_s]).tolist()
    assert change.tolist() == [summaries[1].change]
    for entity, value in (
        ("trim/collective_deg", math.degrees(0.1)),
        ("trim/lateral_cyclic_deg", math.degrees(0.01)),
        ("trim/longitudinal_cyclic_deg", math.degrees(-0.02)),
        ("trim/thrust_coefficient", 0.006),
        ("trim/beta_1c_deg", math.degrees(0.001)),
        ("trim/converged", 1.0),
    ):
        t, values = rrd.scalars(entity)
        assert t.tolist() == _ns([trim_time]).tolist() and values.tolist() == [value], entity
    assert "trim/beta_1s_deg" not in rrd.temporal_entities  # NaN skipped


def test_blueprint_has_the_rotor_beside_the_time_series(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    path = tmp_path / "bp.rrd"
    with RerunStream(sim, "save", path) as stream:
        _run(sim, [stream], 3)
    rrd = Rrd(path)
    assert len(rrd.blueprints) == 1
    assert rrd.blueprints[0].application_id == APPLICATION_ID
    views: dict[str, str] = {}
    for chunk in rrd.blueprint_chunks:
        batch = chunk.to_record_batch()
        if "ViewBlueprint:space_origin" in batch.schema.names:
            origin = batch.column("ViewBlueprint:space_origin").to_pylist()[-1][0].lstrip("/")
            views[origin] = batch.column("ViewBlueprint:class_identifier").to_pylist()[-1][0]
    assert views == {
        "rotor": "3D",
        "loads": "TimeSeries",
        "absorber": "TimeSeries",
        "controls": "TimeSeries",
        "harmonics": "TimeSeries",
    }


# --- connect ---------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_connect_streams_to_a_listening_viewer(tmp_path: Path) -> None:
    """The viewer binary listening on 127.0.0.1 with ``--save`` writes what it receives."""
    port = _free_port()
    received = tmp_path / "received.rrd"
    process = subprocess.Popen(
        [str(rerun_binary()), "--bind", "127.0.0.1", "--port", str(port), "--save", str(received)],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=viewer_environment(tmp_path / "home"), process_group=0,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 15.0
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                assert process.poll() is None and time.monotonic() < deadline
                time.sleep(0.05)
        sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
        stream = RerunStream(sim, "connect", f"rerun+http://127.0.0.1:{port}/proxy")
        assert stream.url == f"rerun+http://127.0.0.1:{port}/proxy"
        kept = _run(sim, [stream], 12)
        stream.close()
        times = _ns([k["time_s"] for k in kept]).tolist()
        deadline = time.monotonic() + 15.0
        while True:  # the viewer writes as it receives
            try:
                t, values = Rrd(received).scalars("loads/root/lag_moment_hub_nm")
                if t.tolist() == times:
                    break
            except (OSError, ValueError, RuntimeError):  # not there yet, or half a frame
                pass
            assert time.monotonic() < deadline, "the viewer did not write the steps"
            time.sleep(0.1)
        assert values.tolist() == [k["root_lag_moment_hub_nm"] for k in kept]
    finally:
        os.killpg(process.pid, 9)
        process.wait(10)


# --- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["", "file", "SAVE", 3, None])
def test_bad_mode_refused(mode: Any, tmp_path: Path) -> None:
    assert rerun_mode_problem(mode).startswith("rerun: must be one of none, save")
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    with pytest.raises(ValueError, match="rerun: must be one of"):
        RerunStream(sim, mode, tmp_path / "x.rrd")
    with pytest.raises(ValueError, match="rerun: must be one of"):
        open_rerun_stream(sim, mode, tmp_path / "x.rrd")


def test_good_modes_and_none(tmp_path: Path) -> None:
    assert all(rerun_mode_problem(m) == "" for m in RERUN_MODES)
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    assert open_rerun_stream(sim, "none") is None
    with pytest.raises(ValueError, match="rerun: mode 'none' streams nothing"):
        RerunStream(sim, "none")
    with pytest.raises(ValueError, match="rerun_target: must be empty in mode 'none'"):
        open_rerun_stream(sim, "none", "x.rrd")


def test_bad_targets_refused(tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    cases: list[tuple[str, Any, str]] = [
        ("save", "", "needs the .rrd file"),
        ("save", str(tmp_path / "run.mcap"), "must end in .rrd"),
        ("save", str(tmp_path / "dir.rrd"), "is a directory"),
        ("save", str(blocker / "sub" / "run.rrd"), "is a file"),
        ("connect", "http://127.0.0.1:9876/proxy", "a viewer URL"),
        ("connect", "rerun+http://127.0.0.1:9876/", "path must be /proxy"),
        ("serve", "run.rrd", "must be empty in mode 'serve'"),
        ("save", 5, "must be a string"),
    ]
    (tmp_path / "dir.rrd").mkdir()
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    for mode, target, message in cases:
        problem = rerun_target_problem(mode, target)
        assert problem.startswith("rerun_target: ") and message in problem, (mode, target)
        with pytest.raises(ValueError, match="rerun_target: "):
            RerunStream(sim, mode, target)
    assert rerun_target_problem("save", str(tmp_path / "new" / "run.rrd")) == ""
    assert rerun_target_problem("connect", "") == ""
    assert rerun_target_problem("connect", "rerun+https://viewer.example:443/proxy") == ""


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_directory_refused(tmp_path: Path) -> None:  # pragma: no cover - not root
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    assert "is not writable" in rerun_target_problem("save", str(locked / "run.rrd"))


def test_bad_ports_and_options_refused(tmp_path: Path) -> None:
    for value in (True, 80, 70000, "9090", -1, 1.5):
        assert rerun_port_problem("rerun_web_port", value).startswith("rerun_web_port: ")
    assert rerun_port_problem("rerun_grpc_port", 0) == ""
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    with pytest.raises(ValueError, match="rerun_grpc_port: must be 0"):
        RerunStream(sim, "serve", grpc_port=22)
    target = tmp_path / "x.rrd"
    bad: list[tuple[str, Any, str]] = [
        ("deflection_scale", -1.0, "deflection_scale: must be >= 0"),
        ("deflection_scale", math.nan, "deflection_scale: must be a finite number"),
        ("geometry_every", 0, "geometry_every: must be an integer >= 1"),
        ("batch_steps", 2.0, "batch_steps: must be an integer >= 1"),
        ("flush_interval_s", 0.0, "flush_interval_s: must be > 0"),
        ("recording_name", "", "recording_name: must be a non-empty string"),
    ]
    for name, value, message in bad:
        with pytest.raises(ValueError, match=message):
            RerunStream(sim, "save", target, **{name: value})
    with pytest.raises(TypeError, match="sim must be a RotorSimulation"):
        RerunStream("sim", "save", target)  # type: ignore[arg-type]


def test_port_in_use_refused() -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = int(s.getsockname()[1])
        with pytest.raises(ValueError, match=f"rerun_web_port: port {port} on 127.0.0.1 is in use"):
            RerunStream(sim, "serve", web_port=port, grpc_port=0)


def test_misuse_after_a_step_and_after_close(tmp_path: Path) -> None:
    sim = RotorSimulation.from_preset(PRESET, STEP_DEG, changes=NO_AIR)
    stream = RerunStream(sim, "save", tmp_path / "m.rrd")
    old = sim.step()
    stream.log_step(old)
    sim.step()
    with pytest.raises(ValueError, match=r"out.time_s: .* is not the simulation's time"):
        stream.log_step(old)  # an earlier step's outputs: the state has moved on
    with pytest.raises(ValueError, match="controls_rad: must be three numbers"):
        stream.log_trim((0.1, 0.2), (0.0, 0.0, 0.0), False)
    with pytest.raises(ValueError, match="controls_rad: must be finite"):
        stream.log_trim((0.1, math.inf, 0.0), (0.0, 0.0, 0.0), False)
    with pytest.raises(ValueError, match="converged: must be true or false"):
        stream.log_trim((0.1, 0.2, 0.0), (0.0, 0.0, 0.0), "yes")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="summary must be a RevolutionSummary"):
        stream.log_revolution(None)  # type: ignore[arg-type]
    stream.close()
    stream.close()  # idempotent
    assert stream.closed
    with pytest.raises(RuntimeError, match="closed"):
        stream.log_step(sim.step())
    t, values = Rrd(tmp_path / "m.rrd").scalars("loads/root/lag_moment_hub_nm")
    assert t.tolist() == _ns([old.time_s]).tolist()
    assert values.tolist() == [old.root_lag_moment_hub_nm]
