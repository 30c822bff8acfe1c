"""Rerun streaming of a running `RotorSimulation`: the deformed blade in 3-D and the loads.

ROS-free: the node (or any loop that steps a simulation) makes one :class:`RerunStream` per
run and calls it after the steps it publishes::

    stream = open_rerun_stream(sim, "save", "run.rrd")  # None for mode "none"
    out = sim.step(inputs, out)
    stream.log_step(out)             # right after the step: reads sim.state too
    stream.log_revolution(summary)   # a solver.revolution.RevolutionSummary
    stream.log_trim(controls_rad, measured, converged)
    stream.close()                   # flush, end; stops a served viewer (idempotent)

Modes (`RERUN_MODES`)
---------------------
``none``
    no stream (:func:`open_rerun_stream` returns None; `RerunStream` refuses it).
``save``
    the recording goes to an ``.rrd`` file (``target``: its path; the directory is created).
    Open it with ``rerun run.rrd`` (the viewer ships in the rerun-sdk wheel: ``.venv/bin/rerun``).
``connect``
    streams by gRPC to a running viewer (``target``: its URL, default
    ``rerun+http://127.0.0.1:9876/proxy``: what a plain ``rerun`` listens on). Nothing fails
    when no viewer listens: the SDK buffers and drops.
``serve``
    starts the viewer binary of the wheel as a web server bound to 127.0.0.1 only
    (``rerun --serve-web --bind 127.0.0.1``; the Python ``serve_*`` functions bind to every
    interface), streams to it, and prints nothing: the address is :attr:`RerunStream.web_url`,
    ``http://127.0.0.1:WEB_PORT/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3AGRPC_PORT%2Fproxy``
    (defaults 9090 and 9876; 0 picks a free port). The server keeps what was logged (up to
    1 GiB, then drops the oldest), so a browser opened late sees the whole run. Reach it from
    another machine through an SSH tunnel (``ssh -L 9090:127.0.0.1:9090 -L 9876:...``). The
    viewer runs with a private configuration directory with Rerun's usage analytics off; it
    is stopped by :meth:`RerunStream.close`, when the stream is garbage collected, at
    interpreter exit, and (``setpriv --pdeathsig``, where present) when the thread that
    started it dies.

What is logged (timeline ``sim_time``: simulation time, a duration in s)
-----------------------------------------------------------------------
One recording per stream (its own ``rr.RecordingStream``, application id ``rotor_sim``,
recording name: the model's name), sent with a blueprint: the rotor in 3-D beside time
series panels (loads, absorber, controls, inflow, per-revolution harmonics) showing the last
two revolutions.

==========================================  ===========  ====================================
entity path                                 archetype    content, units
==========================================  ===========  ====================================
``rotor``                                   static       ViewCoordinates FRD: the shaft frame
                                                         (x forward, y starboard, z down), m
``rotor/shaft_axes``                        static       Arrows3D of the shaft axes (0.25 R)
``rotor/disk``                              static       LineStrips3D: the circle of radius R
                                                         in the hub plane (the undeformed tip)
``rotor/blade``                             per step     LineStrips3D, shaft frame (m): hub
                                                         centre, flap hinge, lag hinge, then
                                                         the pitch axis at the beam nodes
                                                         root to tip (n_nodes + 3 points)
``rotor/absorber``                          per step     Points3D: the absorber mass (Eq. 14),
                                                         if the model has one
``loads/root/lag_moment_hub_nm``            Scalars      root lag moment, hub frame (N m)
``loads/root/flap_moment_hub_nm``           Scalars      root flap moment, hub frame (N m)
``loads/tip/lag_moment_nm``                 Scalars      tip lag moment (N m)
``absorber/stroke_m``                       Scalars      absorber stroke y_a (m), if absorber
``controls/{collective,lateral_cyclic,``    Scalars      swashplate pitch in force (deg)
``longitudinal_cyclic}_deg``
``aero/thrust_coefficient``                 Scalars      C_T (-), with air loads, NaN skipped
``aero/inflow/lambda_{0,1s,1c}``            Scalars      Pitt-Peters states (-), ditto
``harmonics/root_lag_moment_hub_nm/``       Scalars      per revolution, at its last step:
``amplitude_{1,2}p_nm``                                  1/rev and 2/rev amplitudes (N m)
``harmonics/change``                        Scalars      periodicity measure (-), from the
                                                         second revolution on
``trim/{collective,lateral_cyclic,``        Scalars      per `log_trim` call: the controls
``longitudinal_cyclic}_deg``                             (deg), the measured C_T (-) and
``trim/{thrust_coefficient,beta_1c_deg,``                tip-path-plane tilts (deg), 1.0 once
``beta_1s_deg,converged}``                               converged else 0.0
==========================================  ===========  ====================================

Blade geometry: Eq. 5 for the pitch-axis point (``eta = zeta_s = 0``) of each beam node,
``r = d_of e1 + T_fr^T d_fl e1 + T_fr^T T_lf^T d_lp e1 + T_fr^T T_lf^T T_pl^T (x + u, v, w)``
(`solver.kinematics.position`) turned to the shaft frame by ``T_rs(psi)``; the absorber by
Eq. 14 (`solver.kinematics.absorber_position`) with the blade's local variables at its
station from the element's shape functions. ``deflection_scale`` s multiplies the *elastic*
variables (u, v, w, v', w', phi) and the absorber stroke y_a; the hinge angles, the pitch
(swashplate and pitch hinge), the precone and the azimuth are shown at their true size: s = 1
is the true shape, s = 0 the rigid blade on its hinges, the default 10 makes lag bending of
a stiff in-plane blade visible.

Cost: the step's numbers are copied into preallocated column buffers (a few us) and sent
with ``send_columns`` when ``batch_steps`` steps are buffered or ``flush_interval_s`` (wall
clock) has passed since the last send (checked in :meth:`RerunStream.log_step`: a loop that
pauses, e.g. a lockstep node between requests, calls :meth:`RerunStream.flush`);
``geometry_every`` n computes and logs the 3-D geometry at every n-th call only.
``benchmarks/bench_rerun.py`` measures it: about 15-25 us of CPU per step with the geometry
at every step (save mode), against a 110-300 us step.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.parse
import weakref
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numba
import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from rotor_sim_node.paths import directory_problem
from solver.revolution import RevolutionSummary
from solver.simulation import Outputs, RotorSimulation
from solver.structure.element import shape_matrix

__all__ = [
    "APPLICATION_ID",
    "DEFAULT_CONNECT_URL",
    "DEFAULT_GRPC_PORT",
    "DEFAULT_WEB_PORT",
    "RERUN_MODES",
    "TIMELINE",
    "RerunStream",
    "open_rerun_stream",
    "rerun_binary",
    "rerun_mode_problem",
    "rerun_port_problem",
    "rerun_target_problem",
    "viewer_environment",
]

RERUN_MODES = ("none", "save", "connect", "serve")
"""The values of the node's ``rerun`` parameter (module docstring)."""
APPLICATION_ID = "rotor_sim"
TIMELINE = "sim_time"
DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876
BIND_ADDRESS = "127.0.0.1"
SERVER_START_TIMEOUT_S = 15.0
SERVER_STOP_TIMEOUT_S = 5.0

BLADE_COLOR = (255, 140, 0)
"""The blade's line colour (orange, RGB)."""
ABSORBER_COLOR = (0, 200, 255)
DISK_COLOR = (120, 120, 120)

FloatArray = NDArray[np.float64]


def _ui_points(size: float) -> float:
    """A radius in the viewer's UI points, independent of the zoom (Rerun: negative)."""
    return -abs(size)


# --- validation (the node's parameter hooks) ---------------------------------------------------
def rerun_mode_problem(value: Any) -> str:
    """Why ``value`` cannot be the ``rerun`` mode parameter ('' if fine: one of `RERUN_MODES`)."""
    if not isinstance(value, str) or value not in RERUN_MODES:
        return f"rerun: must be one of {', '.join(RERUN_MODES)}, got {value!r}"
    return ""


def rerun_target_problem(mode: str, target: Any) -> str:
    """Why ``target`` does not fit ``mode`` ('' if fine).

    save: an ``.rrd`` file path whose directory exists and is writable or can be created;
    connect: empty (Rerun's default) or a ``rerun://``, ``rerun+http://`` or
    ``rerun+https://`` URL ending in ``/proxy``; none, serve: empty (serve takes ports).
    """
    problem = rerun_mode_problem(mode)
    if problem:
        return problem
    if not isinstance(target, str | os.PathLike):
        return f"rerun_target: must be a string, got {target!r}"
    text = os.fspath(target)
    if not isinstance(text, str):
        return f"rerun_target: must be a string, got {target!r}"
    if mode in ("none", "serve"):
        return "" if not text else f"rerun_target: must be empty in mode {mode!r}, got {text!r}"
    if mode == "connect":
        if not text:
            return ""
        parsed = urllib.parse.urlparse(text)
        if parsed.scheme not in ("rerun", "rerun+http", "rerun+https") or not parsed.netloc:
            return (
                "rerun_target: a viewer URL such as rerun+http://127.0.0.1:9876/proxy is "
                f"needed in mode 'connect', got {text!r}"
            )
        if parsed.path.rstrip("/") != "/proxy":
            return f"rerun_target: the viewer URL's path must be /proxy, got {text!r}"
        return ""
    # save
    if not text:
        return "rerun_target: mode 'save' needs the .rrd file to write, got ''"
    path = Path(text).expanduser()
    if path.suffix != ".rrd":
        return f"rerun_target: the file must end in .rrd, got {text!r}"
    if path.is_dir():
        return f"rerun_target: {text!r} is a directory; give a file path such as run.rrd"
    if path.exists() and not os.access(path, os.W_OK):
        return f"rerun_target: {text!r} exists and is not writable"
    return directory_problem("rerun_target", path)


def rerun_port_problem(name: str, value: Any) -> str:
    """Why ``value`` cannot be port ``name`` ('' if fine: an integer, 0 (a free port) or
    1024..65535)."""
    if isinstance(value, bool) or not isinstance(value, int):
        return f"{name}: must be an integer port, got {value!r}"
    if value != 0 and not 1024 <= value <= 65535:
        return f"{name}: must be 0 (a free port) or in [1024, 65535], got {value!r}"
    return ""


def rerun_binary() -> Path:
    """The viewer binary shipped in the rerun-sdk wheel (``rerun_cli/rerun``), called
    directly: the ``rerun`` script on PATH is a Python wrapper that starts it as a child."""
    import rerun_cli

    return Path(rerun_cli.__file__).parent / "rerun"


def viewer_environment(home: Path) -> dict[str, str]:
    """This process's environment for a viewer binary with its configuration and data
    directories under ``home`` (created) and Rerun's usage analytics off there."""
    config = home / "config" / "rerun"
    config.mkdir(parents=True, exist_ok=True)
    data = home / "data"
    settings = {
        "analytics_enabled": False,
        "analytics_id": "rotor-sim",
        "metadata": {},
        "config_file_path": str(config / "analytics.json"),
        "data_dir_path": str(data / "rerun" / "analytics"),
    }
    (config / "analytics.json").write_text(json.dumps(settings) + "\n")
    return dict(os.environ, XDG_CONFIG_HOME=str(home / "config"), XDG_DATA_HOME=str(data))


def open_rerun_stream(
    sim: RotorSimulation, mode: str, target: str | os.PathLike[str] = "", **options: Any
) -> RerunStream | None:
    """A `RerunStream` for ``mode``, or None for ``"none"`` (same arguments)."""
    problem = rerun_mode_problem(mode)
    if problem:
        raise ValueError(problem)
    if mode == "none":
        problem = rerun_target_problem(mode, target)
        if problem:
            raise ValueError(problem)
        return None
    return RerunStream(sim, mode, target, **options)


# --- the stream ----------------------------------------------------------------------------
class RerunStream:
    """One Rerun recording of one run of ``sim`` (module docstring).

    Parameters
    ----------
    sim : RotorSimulation
        The simulation streamed; :meth:`log_step` reads its state (the hinge angles, the
        pitch, the absorber's local variables) at the step just taken.
    mode : str
        ``save``, ``connect`` or ``serve`` (`RERUN_MODES`; ``none`` is refused: use
        :func:`open_rerun_stream`).
    target : str or path
        save: the ``.rrd`` file; connect: the viewer URL ('' for `DEFAULT_CONNECT_URL`);
        serve: ''.
    web_port, grpc_port : int
        serve: the web viewer's HTTP port and the gRPC port (0: a free port), on 127.0.0.1.
    deflection_scale : float
        Factor >= 0 on the elastic variables and the absorber stroke in the 3-D view (-).
    geometry_every : int
        Log the 3-D geometry at every n-th :meth:`log_step` (>= 1).
    batch_steps : int
        Steps buffered before a send (>= 1).
    flush_interval_s : float
        Wall-clock seconds after which buffered steps are sent anyway (> 0).
    recording_name : str, optional
        Default: the model's name (the preset's).

    Raises
    ------
    ValueError
        A bad mode, target, port or option (the message names it); a port already in use.
    RuntimeError
        The served viewer did not start.
    """

    def __init__(
        self,
        sim: RotorSimulation,
        mode: str,
        target: str | os.PathLike[str] = "",
        *,
        web_port: int = DEFAULT_WEB_PORT,
        grpc_port: int = DEFAULT_GRPC_PORT,
        deflection_scale: float = 10.0,
        geometry_every: int = 1,
        batch_steps: int = 1024,
        flush_interval_s: float = 0.25,
        recording_name: str | None = None,
    ) -> None:
        if not isinstance(sim, RotorSimulation):
            raise TypeError(f"sim must be a RotorSimulation, got {type(sim).__name__}")
        problem = rerun_mode_problem(mode)
        if not problem and mode == "none":
            problem = "rerun: mode 'none' streams nothing; use open_rerun_stream (it returns None)"
        problem = problem or rerun_target_problem(mode, target)
        if mode == "serve":
            problem = (
                problem
                or rerun_port_problem("rerun_web_port", web_port)
                or rerun_port_problem("rerun_grpc_port", grpc_port)
            )
        if problem:
            raise ValueError(problem)
        _check_number("deflection_scale", deflection_scale, minimum=0.0)
        _check_count("geometry_every", geometry_every)
        _check_count("batch_steps", batch_steps)
        _check_number("flush_interval_s", flush_interval_s, minimum=0.0, exclusive=True)
        if recording_name is not None and not (isinstance(recording_name, str) and recording_name):
            raise ValueError(f"recording_name: must be a non-empty string, got {recording_name!r}")
        self.sim = sim
        self.mode = mode
        self.deflection_scale = float(deflection_scale)
        self.geometry_every = int(geometry_every)
        self.batch_steps = int(batch_steps)
        self.flush_interval_s = float(flush_interval_s)
        self.path: Path | None = None
        self.url = ""
        self.web_url = ""
        self._server: _ViewerServer | None = None
        self._closed = False
        self._geometry = _BladeGeometry(sim, self.deflection_scale)
        self._channels = _channels(sim)
        self._count = 0  # log_step calls
        self._rows = 0  # buffered scalar rows
        self._geometry_rows = 0
        self._last_send = time.monotonic()
        n = self.batch_steps
        self._times = np.zeros(n)
        self._values = np.zeros((n, len(self._channels)))
        self._geometry_times = np.zeros(n)
        self._blade = np.zeros((n, self._geometry.n_points, 3), dtype=np.float32)
        self._absorber = np.zeros((n, 3), dtype=np.float32)
        self.blueprint = self._make_blueprint()

        rec = rr.RecordingStream(APPLICATION_ID, send_properties=True)
        rec.set_log_tick_enabled(False)
        rec.set_log_time_enabled(False)
        self._rec = rec
        if mode == "save":
            self.path = Path(os.fspath(target)).expanduser()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rec.save(self.path, default_blueprint=self.blueprint)
        elif mode == "connect":
            self.url = os.fspath(target) or DEFAULT_CONNECT_URL
            rec.connect_grpc(self.url, default_blueprint=self.blueprint)
        else:
            self._server = _ViewerServer(web_port, grpc_port)
            self.url = self._server.grpc_url
            self.web_url = self._server.web_url
            rec.connect_grpc(self.url, default_blueprint=self.blueprint)
        rec.send_recording_name(recording_name or sim.model.name)
        self._log_static()
        self._last_send = time.monotonic()

    # --- public ------------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    @property
    def viewer_pid(self) -> int | None:
        """serve: the process id (and process group id) of the viewer server; else None."""
        return None if self._server is None else self._server.process.pid

    def log_step(self, out: Outputs) -> None:
        """Log the outputs of the step just taken (``out.time_s`` must be the simulation's
        time: the 3-D geometry reads the simulation's state)."""
        if self._closed:
            raise RuntimeError("the Rerun stream is closed")
        sim = self.sim
        t = out.time_s
        if abs(t - sim.time_s) > 1e-9 * max(1.0, abs(t)):
            raise ValueError(
                f"out.time_s: {t!r} s is not the simulation's time {sim.time_s!r} s; log each "
                "step right after it is taken"
            )
        k = self._rows
        self._times[k] = t
        row = self._values[k]
        inp = out.inputs
        row[0] = out.root_lag_moment_hub_nm
        row[1] = out.root_flap_moment_hub_nm
        row[2] = out.tip_lag_moment_nm
        row[3] = math.degrees(inp.collective_rad)
        row[4] = math.degrees(inp.lateral_cyclic_rad)
        row[5] = math.degrees(inp.longitudinal_cyclic_rad)
        j = 6
        if self._geometry.has_absorber:
            row[j] = out.stroke_m
            j += 1
        if self._geometry.has_aero:
            row[j] = out.thrust_coefficient
            row[j + 1 : j + 4] = out.inflow_states
        self._rows = k + 1
        if self._count % self.geometry_every == 0:
            g = self._geometry_rows
            self._geometry_times[g] = t
            self._geometry.compute(out, self._blade[g], self._absorber[g])
            self._geometry_rows = g + 1
        self._count += 1
        if (
            self._rows == self.batch_steps
            or self._geometry_rows == self.batch_steps
            or time.monotonic() - self._last_send >= self.flush_interval_s
        ):
            self._send()

    def log_revolution(self, summary: RevolutionSummary) -> None:
        """Log a completed revolution's 1/rev and 2/rev root lag moment amplitudes (hub frame,
        N m) and its periodicity measure, at its last step's time."""
        if self._closed:
            raise RuntimeError("the Rerun stream is closed")
        if not isinstance(summary, RevolutionSummary):
            raise TypeError(f"summary must be a RevolutionSummary, got {type(summary).__name__}")
        rec = self._rec
        rec.set_time(TIMELINE, duration=summary.end_time_s)
        channel = "root_lag_moment_hub_nm"
        if channel in summary.channels:
            amplitude = summary.of(channel)["amplitude"]
            assert isinstance(amplitude, list)
            for n in (1, 2):
                if len(amplitude) >= n and math.isfinite(amplitude[n - 1]):
                    path = f"harmonics/{channel}/amplitude_{n}p_nm"
                    rec.log(path, rr.Scalars(amplitude[n - 1]))
        if math.isfinite(summary.change):
            rec.log("harmonics/change", rr.Scalars(summary.change))

    def log_trim(
        self,
        controls_rad: Sequence[float],
        measured: Sequence[float],
        converged: bool,
        time_s: float | None = None,
    ) -> None:
        """Log a trim iterate or result at ``time_s`` (default the simulation's time).

        Parameters
        ----------
        controls_rad : 3 floats
            Collective, lateral and longitudinal cyclic (rad).
        measured : 3 floats
            ``(C_T, beta_1c, beta_1s)`` (-, rad, rad), as TrimState.
        converged : bool
        """
        if self._closed:
            raise RuntimeError("the Rerun stream is closed")
        controls = _three_finite("controls_rad", controls_rad)
        c_t, b1c, b1s = _three_finite("measured", measured, allow_nan=True)
        if not isinstance(converged, bool | np.bool_):
            raise ValueError(f"converged: must be true or false, got {converged!r}")
        t = self.sim.time_s if time_s is None else _check_number("time_s", time_s)
        rec = self._rec
        rec.set_time(TIMELINE, duration=t)
        for name, value in zip(_CONTROL_NAMES, controls, strict=True):
            rec.log(f"trim/{name}_deg", rr.Scalars(math.degrees(value)))
        for path, value in (
            ("trim/thrust_coefficient", c_t),
            ("trim/beta_1c_deg", math.degrees(b1c)),
            ("trim/beta_1s_deg", math.degrees(b1s)),
        ):
            if math.isfinite(value):
                rec.log(path, rr.Scalars(value))
        rec.log("trim/converged", rr.Scalars(1.0 if converged else 0.0))

    def flush(self) -> None:
        """Send the buffered steps and wait until the sink has them."""
        if self._closed:
            return
        self._send()
        self._rec.flush()

    def close(self) -> None:
        """Send what is buffered, end the recording (the .rrd footer), stop a served viewer.
        Idempotent."""
        if self._closed:
            return
        try:
            self._send()
            self._rec.flush()
            self._rec.disconnect()
        finally:
            self._closed = True
            if self._server is not None:
                self._server.stop()

    def __enter__(self) -> RerunStream:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # --- internals ---------------------------------------------------------------------------
    def _send(self) -> None:
        rec = self._rec
        n = self._rows
        if n:
            times = self._times[:n]
            for c, path in enumerate(self._channels):
                values = self._values[:n, c]
                finite = np.isfinite(values)
                if not finite.any():
                    continue
                if not finite.all():
                    t_col, v_col = times[finite], values[finite]
                else:
                    t_col, v_col = times, values
                rec.send_columns(
                    path,
                    indexes=[_time_column(t_col)],
                    columns=rr.Scalars.columns(scalars=v_col.copy()),
                )
            self._rows = 0
        g = self._geometry_rows
        if g:
            index = [_time_column(self._geometry_times[:g])]
            rec.send_columns(
                "rotor/blade",
                indexes=index,
                columns=rr.LineStrips3D.columns(strips=self._blade[:g].copy()),
            )
            if self._geometry.has_absorber:
                rec.send_columns(
                    "rotor/absorber",
                    indexes=index,
                    columns=rr.Points3D.columns(positions=self._absorber[:g].copy()),
                )
            self._geometry_rows = 0
        self._last_send = time.monotonic()

    def _log_static(self) -> None:
        rec = self._rec
        radius = self.sim.model.rotor.radius_m
        rec.log("rotor", rr.ViewCoordinates.FRD, static=True)
        length = 0.25 * radius
        rec.log(
            "rotor/shaft_axes",
            rr.Arrows3D(
                vectors=[(length, 0.0, 0.0), (0.0, length, 0.0), (0.0, 0.0, length)],
                colors=[(230, 60, 60), (60, 200, 60), (70, 110, 255)],
                labels=["x forward", "y starboard", "z down"],
            ),
            static=True,
        )
        psi = np.linspace(0.0, 2.0 * math.pi, 121)
        circle = np.column_stack((radius * np.cos(psi), radius * np.sin(psi), np.zeros_like(psi)))
        rec.log(
            "rotor/disk",
            rr.LineStrips3D([circle], colors=[DISK_COLOR], radii=[_ui_points(1.0)]),
            static=True,
        )
        rec.log(
            "rotor/blade",
            rr.LineStrips3D.from_fields(
                colors=[BLADE_COLOR], radii=[_ui_points(4.0)], labels=["blade"]
            ),
            static=True,
        )
        if self._geometry.has_absorber:
            rec.log(
                "rotor/absorber",
                rr.Points3D.from_fields(
                    colors=[ABSORBER_COLOR], radii=[_ui_points(8.0)], labels=["absorber"]
                ),
                static=True,
            )
        for path in self._channels:
            rec.log(path, rr.SeriesLines(names=_LABELS[path]), static=True)

    def _make_blueprint(self) -> rrb.Blueprint:
        sim = self.sim
        radius = sim.model.rotor.radius_m
        omega = sim.inputs.rotor_speed_rad_s
        window = rrb.VisibleTimeRange(
            TIMELINE,
            start=rrb.TimeRangeBoundary.cursor_relative(seconds=-4.0 * math.pi / omega),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        )
        plots: list[Any] = [
            rrb.TimeSeriesView(origin="loads", name="Loads (N m)", time_ranges=window)
        ]
        if self._geometry.has_absorber:
            plots.append(
                rrb.TimeSeriesView(
                    origin="absorber", name="Absorber stroke (m)", time_ranges=window
                )
            )
        plots.append(
            rrb.TimeSeriesView(origin="controls", name="Controls (deg)", time_ranges=window)
        )
        if self._geometry.has_aero:
            plots.append(
                rrb.TimeSeriesView(origin="aero", name="C_T and inflow (-)", time_ranges=window)
            )
        plots.append(rrb.TimeSeriesView(origin="harmonics", name="Root lag harmonics (N m)"))
        eye = rrb.EyeControls3D(
            position=(-1.3 * radius, 1.1 * radius, -0.9 * radius),
            look_target=(0.0, 0.0, 0.0),
            eye_up=(0.0, 0.0, -1.0),
        )
        view = rrb.Spatial3DView(
            origin="rotor",
            name=f"Rotor, shaft frame (deflections x{self.deflection_scale:g})",
            eye_controls=eye,
        )
        return rrb.Blueprint(
            rrb.Horizontal(view, rrb.Vertical(*plots), column_shares=[3, 2]),
            rrb.BlueprintPanel(state="collapsed"),
            rrb.SelectionPanel(state="collapsed"),
        )


_CONTROL_NAMES = ("collective", "lateral_cyclic", "longitudinal_cyclic")
_LABELS = {
    "loads/root/lag_moment_hub_nm": "root lag (hub)",
    "loads/root/flap_moment_hub_nm": "root flap (hub)",
    "loads/tip/lag_moment_nm": "tip lag",
    "controls/collective_deg": "collective",
    "controls/lateral_cyclic_deg": "lateral cyclic",
    "controls/longitudinal_cyclic_deg": "longitudinal cyclic",
    "absorber/stroke_m": "stroke",
    "aero/thrust_coefficient": "C_T",
    "aero/inflow/lambda_0": "lambda_0",
    "aero/inflow/lambda_1s": "lambda_1s",
    "aero/inflow/lambda_1c": "lambda_1c",
}
"""The legend names of the per-step series (units in the panel titles)."""


def _channels(sim: RotorSimulation) -> list[str]:
    """The entity paths of the per-step scalars, in the order of the buffer's columns."""
    names = [
        "loads/root/lag_moment_hub_nm",
        "loads/root/flap_moment_hub_nm",
        "loads/tip/lag_moment_nm",
        *(f"controls/{name}_deg" for name in _CONTROL_NAMES),
    ]
    if sim.model.absorber is not None:
        names.append("absorber/stroke_m")
    if sim.inflow is not None:
        names += [
            "aero/thrust_coefficient",
            "aero/inflow/lambda_0",
            "aero/inflow/lambda_1s",
            "aero/inflow/lambda_1c",
        ]
    return names


class _BladeGeometry:
    """Shaft-frame positions of the blade's hinge chain and beam nodes and of the absorber
    (module docstring: Eq. 5 and 14, the elastic variables scaled by ``scale``); the
    arithmetic in `_geometry_kernel`, checked against `solver.kinematics` by the tests."""

    def __init__(self, sim: RotorSimulation, scale: float) -> None:
        model, system = sim.model, sim.system
        dofs = system.dofs
        self.sim = sim
        n_nodes = model.n_elements + 1
        self.n_points = n_nodes + 3
        self.has_absorber = model.absorber is not None
        self.has_aero = sim.inflow is not None
        h = model.hinges
        # _geometry_kernel's scalars: precone, theta_p, psi (per call), d_of, d_fl, d_lp,
        # scale, x_a, y_a0, pretwist at x_a
        self._floats = np.zeros(10)
        self._floats[0] = h.precone_rad
        self._floats[3:7] = (h.d_of_m, h.d_fl_m, h.d_lp_m, scale)
        self._ints = np.full(4, -1, dtype=np.int64)  # hinge indices beta, zeta, theta_h; y_a
        self._ints[:3] = dofs.hinge_index
        # q -> (u, v, w, v', w', phi) at the absorber's station, a dense (6, n_dof) map from
        # its element's shape functions (the clamped root DOFs have index -1)
        self._abs_map = np.zeros((6, dofs.n_dof))
        if model.absorber is not None:
            a = model.absorber
            length = system.element_length_m
            element = min(max(math.ceil(a.station_m / length - 1e-9) - 1, 0), model.n_elements - 1)
            xi = (a.station_m - element * length) / length
            S = shape_matrix(xi, length)  # S q_e = [u, u', v, v', v'', w, w', w'', phi, phi']
            rows = S[[0, 2, 5, 3, 6, 8]]
            for col, i in enumerate(dofs.element_dofs[element]):
                if i >= 0:
                    self._abs_map[:, i] += rows[:, col]
            self._floats[7:10] = (
                a.station_m,
                a.initial_offset_m,
                model.segment_at(a.station_m).pretwist_rad,
            )
            self._ints[3] = dofs.absorber_index
        # compile (or load from numba's cache) now rather than in the first log_step: the
        # arguments typed as the step's (the span stations are a read-only array)
        stations = np.arange(n_nodes, dtype=np.float64) * system.element_length_m
        stations.flags.writeable = False
        _geometry_kernel(
            np.zeros(dofs.n_dof), np.zeros((4, n_nodes)), stations, self._floats, self._ints,
            self._abs_map, np.zeros((self.n_points, 3), dtype=np.float32),
            np.zeros(3, dtype=np.float32),
        )  # fmt: skip

    def compute(
        self, out: Outputs, blade: NDArray[np.float32], absorber: NDArray[np.float32]
    ) -> None:
        """Write the blade points (n_points, 3) and the absorber position (3,) (m, shaft frame)
        at the simulation's state (the time of ``out``)."""
        sim = self.sim
        f = self._floats
        f[1] = sim.system.pitch(out.time_s)[0]
        f[2] = out.azimuth_rad
        _geometry_kernel(
            sim.state.q, out.deflections, out.span_station_m, f, self._ints, self._abs_map,
            blade, absorber,
        )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def _mat3(a, b, out):  # pragma: no cover - numba
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@numba.njit(cache=True, nogil=True)
def _row_times(p0, p1, p2, m, add, out):  # pragma: no cover - numba
    """``out = (p0, p1, p2) @ m + add`` (row vector times 3x3)."""
    for j in range(3):
        out[j] = p0 * m[0, j] + p1 * m[1, j] + p2 * m[2, j] + add[j]


@numba.njit(cache=True, nogil=True)
def _geometry_kernel(q, deflections, x, f, ints, abs_map, blade, absorber):  # pragma: no cover
    """`_BladeGeometry.compute`: row form of `solver.kinematics` (``p_b^T = p_a^T T_ab``).

    q (n_dof,), deflections (4, n_nodes) u, v, w, phi; x (n_nodes,) span stations (m); f:
    precone, theta_p, psi, d_of, d_fl, d_lp, scale, x_a, y_a0, twist_a; ints: hinge indices
    of beta, zeta, theta_h and of y_a (-1: none); abs_map (6, n_dof). Writes blade
    (n_nodes + 3, 3) and absorber (3,), shaft frame (m).
    """
    beta = f[0] + (q[ints[0]] if ints[0] >= 0 else 0.0)
    zeta = q[ints[1]] if ints[1] >= 0 else 0.0
    theta = f[1] + (q[ints[2]] if ints[2] >= 0 else 0.0)
    psi, d_of, d_fl, d_lp, s = f[2], f[3], f[4], f[5], f[6]
    cb, sb, cz, sz = math.cos(beta), math.sin(beta), math.cos(zeta), math.sin(zeta)
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    t_fr = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    t_lf = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    t_pl = np.array([[1.0, 0.0, 0.0], [0.0, ct, st], [0.0, -st, ct]])
    t_rs = np.array([[-cp, sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, -1.0]])
    lag_to_rot = np.empty((3, 3))
    _mat3(t_lf, t_fr, lag_to_rot)
    beam_to_rot = np.empty((3, 3))
    _mat3(t_pl, lag_to_rot, beam_to_rot)
    beam_to_shaft = np.empty((3, 3))
    _mat3(beam_to_rot, t_rs, beam_to_shaft)
    zero = np.zeros(3)
    # the hinge chain in rotating components: flap hinge, lag hinge, beam root (Eq. 5)
    flap = np.array([d_of, 0.0, 0.0])
    lag = flap + d_fl * t_fr[0]
    root = lag + d_lp * lag_to_rot[0]
    root_shaft = np.empty(3)
    _row_times(root[0], root[1], root[2], t_rs, zero, root_shaft)
    point = np.empty(3)
    for j in range(3):
        blade[0, j] = 0.0
    _row_times(flap[0], flap[1], flap[2], t_rs, zero, point)
    for j in range(3):
        blade[1, j] = point[j]
    _row_times(lag[0], lag[1], lag[2], t_rs, zero, point)
    for j in range(3):
        blade[2, j] = point[j]
    for i in range(x.shape[0]):
        _row_times(
            x[i] + s * deflections[0, i], s * deflections[1, i], s * deflections[2, i],
            beam_to_shaft, root_shaft, point,
        )  # fmt: skip
        for j in range(3):
            blade[3 + i, j] = point[j]
    if ints[3] >= 0:  # the absorber (Eq. 14): eta = y_a0 + y_a along the deformed chord
        z = s * (abs_map @ q)
        u, v, w, vp, wp, phi = z[0], z[1], z[2], z[3], z[4], z[5]
        eta = f[8] + s * q[ints[3]]
        c1, s1 = math.cos(f[9] + phi), math.sin(f[9] + phi)
        chord0 = -(vp * c1 + wp * s1)
        chord1 = c1 * (1.0 - 0.5 * vp * vp) - vp * wp * s1
        chord2 = s1 * (1.0 - 0.5 * wp * wp)
        _row_times(
            f[7] + u + eta * chord0, v + eta * chord1, w + eta * chord2,
            beam_to_shaft, root_shaft, point,
        )  # fmt: skip
        for j in range(3):
            absorber[j] = point[j]


class _ViewerServer:
    """The wheel's viewer binary as a web viewer and gRPC server on 127.0.0.1, in its own
    process group, with a private configuration directory (analytics off)."""

    def __init__(self, web_port: int, grpc_port: int) -> None:
        web_port = web_port or _free_port()
        grpc_port = grpc_port or _free_port(avoid=web_port)
        if web_port == grpc_port:
            raise ValueError(f"rerun_grpc_port: must differ from rerun_web_port {web_port}")
        for name, port in (("rerun_web_port", web_port), ("rerun_grpc_port", grpc_port)):
            if not _port_free(port):
                raise ValueError(f"{name}: port {port} on {BIND_ADDRESS} is in use")
        self.web_port, self.grpc_port = web_port, grpc_port
        self.grpc_url = f"rerun+http://{BIND_ADDRESS}:{grpc_port}/proxy"
        self.web_url = f"http://{BIND_ADDRESS}:{web_port}/?url=" + urllib.parse.quote(
            self.grpc_url, safe=""
        )
        self._home = Path(tempfile.mkdtemp(prefix="rotor-sim-rerun-"))
        env = viewer_environment(self._home)
        command = [
            str(rerun_binary()), "--serve-web", "--bind", BIND_ADDRESS,
            "--port", str(grpc_port), "--web-viewer-port", str(web_port),
        ]  # fmt: skip
        setpriv = shutil.which("setpriv")
        if setpriv is not None:  # SIGTERM when the starting thread dies (SIGKILL of the node)
            command = [setpriv, "--pdeathsig", "TERM", *command]
        self.log_path = self._home / "viewer.log"
        with open(self.log_path, "wb") as log:
            self.process = subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=log, stderr=log, env=env,
                process_group=0,
            )  # fmt: skip
        self._finalizer = weakref.finalize(self, _stop_process, self.process, self._home)
        deadline = time.monotonic() + SERVER_START_TIMEOUT_S
        while not (_listening(grpc_port) and _listening(web_port)):
            if self.process.poll() is not None or time.monotonic() > deadline:
                tail = self.log_path.read_text(errors="replace")[-2000:]
                self.stop()
                raise RuntimeError(f"the Rerun web viewer did not start ({command}): {tail}")
            time.sleep(0.05)

    def stop(self) -> None:
        """Stop the viewer's process group and remove its directory (idempotent)."""
        self._finalizer()


def _stop_process(process: subprocess.Popen[bytes], home: Path) -> None:
    try:
        if process.poll() is None:
            try:
                os.killpg(process.pid, 15)
            except ProcessLookupError:
                pass
            try:
                process.wait(SERVER_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, 9)
                process.wait(SERVER_STOP_TIMEOUT_S)
        try:  # anything left in its group (the binary starts no children; be sure)
            os.killpg(process.pid, 9)
        except ProcessLookupError:
            pass
    finally:
        shutil.rmtree(home, ignore_errors=True)


def _time_column(times_s: FloatArray) -> rr.TimeColumn:
    """``sim_time`` of the rows: ``round(t 1e9)`` ns as ``set_time`` gives (rerun's own
    conversion of a float array truncates)."""
    return rr.TimeColumn(TIMELINE, duration=np.rint(times_s * 1e9).astype("timedelta64[ns]"))


def _free_port(avoid: int = 0) -> int:
    while True:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind((BIND_ADDRESS, 0))
            port = int(s.getsockname()[1])
        if port != avoid:
            return port


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((BIND_ADDRESS, port))
        except OSError:
            return False
    return True


def _listening(port: int) -> bool:
    try:
        with socket.create_connection((BIND_ADDRESS, port), timeout=0.2):
            return True
    except OSError:
        return False


def _check_number(
    name: str, value: Any, *, minimum: float | None = None, exclusive: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name}: must be a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if exclusive else value < minimum):
        raise ValueError(f"{name}: must be {'>' if exclusive else '>='} {minimum:g}, got {value!r}")
    return float(value)


def _check_count(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
    return value


def _three_finite(name: str, values: Any, allow_nan: bool = False) -> tuple[float, float, float]:
    try:
        a, b, c = (float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be three numbers, got {values!r}") from None
    for v in (a, b, c):
        if not (math.isfinite(v) or (allow_nan and math.isnan(v))):
            raise ValueError(f"{name}: must be finite, got {values!r}")
    return a, b, c
