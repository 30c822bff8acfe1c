"""The ``rotor-sim`` command line: short shells over functions that return data.

Every command has an importable twin in :mod:`solver.commands` that returns a plain dict (the
same data ``--json`` prints); the shells only parse options, show progress and format output.
Bad options and presets are usage errors (exit status 2) naming the field, never tracebacks.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

# The solver's matrices are about 100 x 100: a multithreaded BLAS only adds thread hand-offs
# (1000x slower products measured on a loaded 2-core machine). numpy is not imported yet here.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

app = typer.Typer(
    name="rotor-sim",
    help="Rotor-blade load simulation with an embedded chordwise absorber.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # help texts name TOML tables ([flight]) that rich markup would swallow as tags
    rich_markup_mode="markdown",
)

PresetArg = Annotated[
    str, typer.Argument(help="Preset name (see `rotor-sim presets`) or path to a TOML file.")
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print machine-readable JSON.")]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        metavar="FIELD=VALUE",
        help="Change a preset field by its TOML path, e.g. absorber.natural_frequency_hz=7.07"
        " or blade.segments[*].ei_lag_nm2=1e6 (repeatable; validated like the preset).",
    ),
]
SchedulerOpt = Annotated[
    str | None, typer.Option(help="Dask scheduler address; default: a LocalCluster.")
]
WorkersOpt = Annotated[
    int | None, typer.Option(help="LocalCluster workers (default 2; 0: serial, no Dask).")
]
AbsorberMassOpt = Annotated[float | None, typer.Option(help="Absorber mass (kg).")]
AbsorberFrequencyOpt = Annotated[
    float | None, typer.Option(help="Absorber nonrotating natural frequency (Hz).")
]
AbsorberDampingOpt = Annotated[float | None, typer.Option(help="Absorber damping ratio (-).")]
AbsorberStationOpt = Annotated[
    float | None, typer.Option(help="Absorber span station from the blade root (m).")
]


def _changes(assignments: list[str] | None) -> dict[str, Any]:
    """``--set`` options as ``{path: value}`` (a malformed one is a usage error)."""
    from solver.overrides import parse_assignment
    from solver.params import ParameterError

    out: dict[str, Any] = {}
    for text in assignments or []:
        try:
            path, value = parse_assignment(text)
        except ParameterError as error:
            raise typer.BadParameter(str(error)) from None
        out[path] = value
    return out


def versions() -> dict[str, str]:
    """Versions of Python and of the libraries a result depends on (for reproducing figures)."""
    names = ["rotor-sim", "numpy", "scipy", "numba", "ros-jazzy-rclpy", "mcap", "rosbags"]
    found = {"python": platform.python_version()}
    for name in names:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def _run(function: Callable[..., dict[str, Any]], **kwargs: Any) -> dict[str, Any]:
    """Call a command function; user errors become usage errors (exit 2) with the message;
    a run that fails (a time step without convergence, a shake run with no steady state) an
    error message (exit 1)."""
    from solver.newmark import NewmarkConvergenceError
    from solver.params import ParameterError
    from solver.shake import NotSteadyError
    from solver.simulation import StepFailedError

    try:
        return function(**kwargs)
    except (ParameterError, ValueError) as error:
        raise typer.BadParameter(str(error)) from None
    except (NewmarkConvergenceError, StepFailedError, NotSteadyError) as error:
        typer.echo(f"Error: {error}", err=True)  # a failed run, not a usage error: exit 1
        raise typer.Exit(1) from None


def _emit(data: dict[str, Any], as_json: bool, render: Callable[[dict[str, Any]], None]) -> None:
    if as_json:
        typer.echo(json.dumps(data, indent=2))
    else:
        render(data)


@app.command("version")
def version_cli() -> None:
    """Print the versions of rotor-sim and of the libraries it depends on."""
    for name, value in versions().items():
        typer.echo(f"{name} {value}")


@app.command("presets")
def presets_cli(as_json: JsonOpt = False) -> None:
    """List the shipped presets with their descriptions."""
    from solver.commands import presets_command

    data = presets_command()

    def render(d: dict[str, Any]) -> None:
        for item in d["presets"]:
            typer.echo(f"{item['name']}: {item['summary']}")

    _emit(data, as_json, render)


@app.command("modes")
def modes_cli(
    preset: PresetArg,
    rpm: Annotated[
        float | None, typer.Option(help="Rotor speed (rpm); default: the preset's.")
    ] = None,
    elements: Annotated[
        int | None, typer.Option(help="Number of beam elements; default: the preset's.")
    ] = None,
    count: Annotated[int, typer.Option(help="Number of modes to list.")] = 10,
    absorber_mass: AbsorberMassOpt = None,
    absorber_frequency: AbsorberFrequencyOpt = None,
    absorber_damping: AbsorberDampingOpt = None,
    absorber_station: AbsorberStationOpt = None,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Modes linearized about the equilibrium at a rotor speed, labelled (1F, 1L, 1T, A...)."""
    from solver.commands import modes_command

    data = _run(
        modes_command,
        preset=preset,
        rpm=rpm,
        elements=elements,
        count=count,
        absorber_mass=absorber_mass,
        absorber_frequency=absorber_frequency,
        absorber_damping=absorber_damping,
        absorber_station=absorber_station,
        changes=_changes(set_),
    )

    def render(d: dict[str, Any]) -> None:
        typer.echo(f"{d['preset']} at {d['rotor_speed_rpm']:g} rpm")
        typer.echo(f"{'mode':>5} {'f (Hz)':>10} {'/rev':>8} {'zeta':>8}")
        for m in d["modes"]:
            per_rev = "-" if m["per_rev"] is None else f"{m['per_rev']:.3f}"
            flag = "" if m["stable"] else "  UNSTABLE"
            typer.echo(
                f"{m['label']:>5} {m['frequency_hz']:10.4f} {per_rev:>8}"
                f" {m['damping_ratio']:8.4f}{flag}"
            )
        for warning in d["warnings"]:
            typer.echo(f"warning: {warning}", err=True)

    _emit(data, as_json, render)


StepsPerPeriodOpt = Annotated[
    int | None,
    typer.Option(
        min=8,
        help="Time steps per forcing period, an integer >= 8 (default: solver.shake."
        "STEPS_PER_PERIOD, see the README).",
    ),
]


@app.command("shake")
def shake_cli(
    preset: PresetArg,
    force_amplitude: Annotated[float, typer.Option(help="Tip lag force amplitude F0 (N).")],
    force_frequency: Annotated[float, typer.Option(help="Force frequency (Hz).")],
    absorber_mass: AbsorberMassOpt = None,
    absorber_frequency: AbsorberFrequencyOpt = None,
    absorber_damping: AbsorberDampingOpt = None,
    absorber_station: AbsorberStationOpt = None,
    steps_per_period: StepsPerPeriodOpt = None,
    error_estimate: Annotated[
        bool,
        typer.Option(
            "--error-estimate/--no-error-estimate",
            help="Repeat the runs at half the steps and report the time-step error (Richardson;"
            " JSON: discretization_error).",
        ),
    ] = True,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Sec. III: harmonic lag force at the tip of the blade, Newmark to steady state."""
    from rich.progress import Progress

    from solver.commands import shake_command

    with Progress(transient=True, disable=as_json) as bar:
        task = bar.add_task("shaking", total=1.0)
        data = _run(
            shake_command,
            preset=preset,
            force_amplitude=force_amplitude,
            force_frequency=force_frequency,
            absorber_mass=absorber_mass,
            absorber_frequency=absorber_frequency,
            absorber_damping=absorber_damping,
            absorber_station=absorber_station,
            changes=_changes(set_),
            progress=lambda fraction: bar.update(task, completed=fraction),
            status=lambda text: bar.update(task, description=text),
            steps_per_period=steps_per_period,
            error_estimate=error_estimate,
        )

    def render(d: dict[str, Any]) -> None:
        typer.echo(f"root lag moment amplitude   {d['root_lag_moment_amplitude']:.1f} N m")
        typer.echo(f"baseline (no absorber)      {d['baseline_root_lag_moment_amplitude']:.1f} N m")
        if d["moment_ratio"] is not None:
            typer.echo(f"moment ratio                {d['moment_ratio']:.4f}")
        if d["absorber_stroke_peak_to_peak"] is not None:
            stroke_cm = 100 * d["absorber_stroke_peak_to_peak"]
            typer.echo(f"absorber stroke (p-p)       {stroke_cm:.2f} cm")
        error = d.get("discretization_error")
        if error is not None:
            with_absorber = d["absorber_stroke_peak_to_peak"] is not None
            key = "moment_ratio" if with_absorber else "baseline_root_lag_moment_amplitude"
            typer.echo(
                f"time-step error (est.)      {100 * error[key]:+.3f} % of the "
                f"{'moment ratio' if with_absorber else 'moment'}"
                f" ({d['steps_per_period']} steps a period)"
            )
        for note in d.get("notes", []):
            typer.echo(f"note: {note}")

    _emit(data, as_json, render)


@app.command("trim")
def trim_cli(
    preset: PresetArg,
    advance_ratio: Annotated[
        float | None, typer.Option(help="Advance ratio mu (-); default: the preset's [flight].")
    ] = None,
    thrust_coefficient: Annotated[
        float | None, typer.Option(help="Target thrust coefficient C_T (-).")
    ] = None,
    beta1c_deg: Annotated[
        float | None, typer.Option(help="Target longitudinal tip-path-plane tilt (deg).")
    ] = None,
    beta1s_deg: Annotated[
        float | None, typer.Option(help="Target lateral tip-path-plane tilt (deg).")
    ] = None,
    shaft_angle_deg: Annotated[
        float | None, typer.Option(help="Shaft angle, positive aft (deg).")
    ] = None,
    air_density: Annotated[float | None, typer.Option(help="Air density (kg/m^3).")] = None,
    absorber_frequency: AbsorberFrequencyOpt = None,
    absorber_damping: AbsorberDampingOpt = None,
    absorber_mass: AbsorberMassOpt = None,
    absorber_chord_offset: Annotated[
        float | None,
        typer.Option(help="Absorber initial chordwise position, + toward the leading edge (m)."),
    ] = None,
    azimuth_step_deg: Annotated[float, typer.Option(help="Azimuth step (deg).")] = 1.0,
    max_revolutions: Annotated[
        int | None, typer.Option(help="Give up after this many revolutions.")
    ] = None,
    save_state: Annotated[
        Path | None, typer.Option(help="Save the trimmed state to this .npz file.")
    ] = None,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Sec. II-F/IV: trim the rotor in forward flight (C_T, beta_1c, beta_1s) and report the
    periodic loads; the flight state defaults to the preset's [flight] (the paper's baseline)."""
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    from solver.commands import trim_command

    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    with Progress(*columns, transient=True, disable=as_json) as bar:
        task = bar.add_task("trimming: compiling and starting", total=None)

        def report(p: Any) -> None:
            theta = ", ".join(f"{v:.3f}" for v in p.controls_deg)
            bar.update(
                task,
                description=(
                    f"rev {p.revolution}: C_T {p.thrust_coefficient:.6f}, tilts"
                    f" ({p.beta_1c_deg:.3f}, {p.beta_1s_deg:.3f}) deg, change {p.change:.0e},"
                    f" controls ({theta}) deg"
                ),
            )

        data = _run(
            trim_command,
            preset=preset,
            advance_ratio=advance_ratio,
            thrust_coefficient=thrust_coefficient,
            beta1c_deg=beta1c_deg,
            beta1s_deg=beta1s_deg,
            shaft_angle_deg=shaft_angle_deg,
            air_density=air_density,
            absorber_mass=absorber_mass,
            absorber_frequency=absorber_frequency,
            absorber_damping=absorber_damping,
            absorber_chord_offset=absorber_chord_offset,
            azimuth_step_deg=azimuth_step_deg,
            max_revolutions=max_revolutions,
            save_state=save_state,
            changes=_changes(set_),
            progress=report,
        )

    def render(d: dict[str, Any]) -> None:
        c = d["controls_deg"]
        state = "trimmed" if d["converged"] else "NOT TRIMMED"
        typer.echo(f"{d['preset']}: {state} after {d['revolutions']} revolutions")
        typer.echo(
            f"controls       theta0 {c['theta0']:.3f}, theta1c {c['theta1c']:.3f},"
            f" theta1s {c['theta1s']:.3f} deg"
        )
        typer.echo(
            f"achieved       C_T {d['thrust_coefficient']:.6f}, beta1c {d['beta1c_deg']:.3f},"
            f" beta1s {d['beta1s_deg']:.3f} deg"
        )
        h = d["root_lag_moment_harmonics"]
        if h:
            typer.echo(
                "root lag moment (hub) "
                + ", ".join(f"{n}/rev {v:.1f}" for n, v in h.items() if v is not None)
                + " N m"
            )
        if d["tip_lag_moment_mean"] is not None:
            typer.echo(f"tip lag moment mean   {d['tip_lag_moment_mean']:.1f} N m")
        if d["absorber_stroke_peak_to_peak"] is not None:
            typer.echo(
                f"absorber stroke p-p   {100 * d['absorber_stroke_peak_to_peak']:.2f} cm,"
                f" mean position {100 * d['absorber_offset_mean']:.2f} cm (+ toward the LE)"
            )
        if d.get("absorber_on_stop_fraction") is not None:
            typer.echo(
                f"absorber on stops     {100 * d['absorber_on_stop_fraction']:.1f} % of the last"
                " revolution"
            )
        typer.echo(f"wall time {d['wall_time_s']:.1f} s; {d['message']}")
        if d.get("saved_state"):
            typer.echo(f"saved the state to {d['saved_state']}")

    _emit(data, as_json, render)
    if not data["converged"]:
        raise typer.Exit(1)


@app.command("sweep")
def sweep_cli(
    preset: PresetArg,
    analysis: Annotated[str, typer.Option(help="modes, shake or trim.")],
    vary: Annotated[
        list[str],
        typer.Option(
            metavar="FIELD=START:STOP:STEP|FIELD=v1,v2",
            help="A varied preset field (TOML path) or analysis option (repeatable: a grid).",
        ),
    ],
    out: Annotated[Path | None, typer.Option(help="Write the table (.csv or .parquet).")] = None,
    plot: Annotated[
        Path | None, typer.Option(help="Plot the outputs against the first varied field.")
    ] = None,
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    force_amplitude: Annotated[float | None, typer.Option(help="shake: force (N).")] = None,
    force_frequency: Annotated[float | None, typer.Option(help="shake: frequency (Hz).")] = None,
    steps_per_period: Annotated[
        int | None,
        typer.Option(
            min=8,
            help="shake: time steps per forcing period, an integer >= 8 (default: "
            "solver.shake.STEPS_PER_PERIOD).",
        ),
    ] = None,
    error_estimate: Annotated[
        bool,
        typer.Option(
            "--error-estimate",
            help="shake: also the time-step error of each point (its runs repeated at half"
            " the steps, at that cost; columns discretization_error.*).",
        ),
    ] = False,
    absorber_mass: AbsorberMassOpt = None,
    absorber_frequency: AbsorberFrequencyOpt = None,
    absorber_damping: AbsorberDampingOpt = None,
    absorber_station: AbsorberStationOpt = None,
    absorber_chord_offset: Annotated[
        float | None, typer.Option(help="trim: absorber chordwise position (m, + to the LE).")
    ] = None,
    advance_ratio: Annotated[float | None, typer.Option(help="trim: mu (-).")] = None,
    thrust_coefficient: Annotated[float | None, typer.Option(help="trim: C_T (-).")] = None,
    beta1c_deg: Annotated[float | None, typer.Option(help="trim: beta_1c (deg).")] = None,
    beta1s_deg: Annotated[float | None, typer.Option(help="trim: beta_1s (deg).")] = None,
    shaft_angle_deg: Annotated[float | None, typer.Option(help="trim: shaft (deg).")] = None,
    rpm: Annotated[float | None, typer.Option(help="modes: rotor speed (rpm).")] = None,
    warm_start: Annotated[
        bool,
        typer.Option(
            "--warm-start/--no-warm-start",
            help="trim: start a point from its neighbour's trimmed controls along the first"
            " varied field (chains of 8 values; the same serial and distributed).",
        ),
    ] = True,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """A grid of preset fields and analysis options, each point a modes, shake or trim run,
    on Dask (a LocalCluster by default); a failed point is reported in its row. Ctrl-C
    writes the finished rows (the others: error "cancelled") and exits 130."""
    from rich.progress import Progress

    from solver.sweep import CANCELLED, SweepInterrupted, parse_vary, run_sweep, write_table
    from solver.sweep import plot as plot_rows

    given = {
        "force_amplitude": force_amplitude, "force_frequency": force_frequency,
        "absorber_mass": absorber_mass, "absorber_frequency": absorber_frequency,
        "absorber_damping": absorber_damping, "absorber_station": absorber_station,
        "absorber_chord_offset": absorber_chord_offset, "advance_ratio": advance_ratio,
        "thrust_coefficient": thrust_coefficient, "beta1c_deg": beta1c_deg,
        "beta1s_deg": beta1s_deg, "shaft_angle_deg": shaft_angle_deg, "rpm": rpm,
        "steps_per_period": steps_per_period, "error_estimate": error_estimate or None,
    }  # fmt: skip
    options = {k: v for k, v in given.items() if v is not None}

    def sweep(**kwargs: Any) -> dict[str, Any]:
        varies = [parse_vary(text) for text in vary]
        interrupted = False
        with Progress(transient=True, disable=as_json) as bar:
            task = bar.add_task(f"{analysis} sweep", total=None)
            try:
                rows = run_sweep(
                    **kwargs,
                    varies=varies,
                    progress=lambda done, total: bar.update(task, completed=done, total=total),
                )
            except SweepInterrupted as stop:
                rows, interrupted = stop.rows, True
        cancelled = sum(1 for r in rows if r["error"] == CANCELLED)
        data: dict[str, Any] = {
            "rows": rows,
            "failed": sum(1 for r in rows if r["error"]) - cancelled,
            "cancelled": cancelled,
            "interrupted": interrupted,
        }
        if out is not None:
            data["out"] = str(write_table(rows, out))
        if plot is not None:
            data["plot"] = str(plot_rows(rows, varies[0].field, plot))
        return data

    data = _run(
        sweep,
        preset=preset,
        analysis=analysis,
        options=options,
        changes=_changes(set_),
        scheduler=scheduler,
        workers=workers,
        warm_start=warm_start,
    )

    def render(d: dict[str, Any]) -> None:
        typer.echo(f"{len(d['rows'])} points, {d['failed']} failed, {d['cancelled']} cancelled")
        on_stops = [r for r in d["rows"] if r.get("absorber_on_stop_fraction")]
        if on_stops:
            typer.echo(
                f"{len(on_stops)} points with the absorber on its end stops (up to"
                f" {100 * max(r['absorber_on_stop_fraction'] for r in on_stops):.1f} % of the last"
                " revolution)"
            )
        for row in d["rows"]:
            if row["error"] and row["error"] != CANCELLED:
                typer.echo(f"failed: {row['error']}", err=True)
        for key in ("out", "plot"):
            if d.get(key):
                typer.echo(f"wrote {d[key]}")

    _emit(data, as_json, render)
    if data["interrupted"]:
        typer.echo("interrupted: the points not finished were cancelled", err=True)
        raise typer.Exit(130)


@app.command("bench")
def bench_cli(
    steps: Annotated[int, typer.Option(help="Timed steps per case.")] = 200,
    trim: Annotated[
        bool, typer.Option("--trim/--no-trim", help="Also time a trim from the undeformed blade.")
    ] = True,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Time per step of the 10-element blade with absorber (0 and 300 rpm), of the aeroelastic
    stiff in-plane rotor (1 deg azimuth) and of its trim; --set changes the structural blade."""
    from rich.progress import Progress, SpinnerColumn, TextColumn

    from solver.commands import bench_command

    columns = (SpinnerColumn(), TextColumn("{task.description}"))
    with Progress(*columns, transient=True, disable=as_json) as bar:
        bar.add_task("timing steps" + (" and a trim" if trim else ""), total=None)
        data = _run(bench_command, steps=steps, changes=_changes(set_), trim=trim)

    def render(d: dict[str, Any]) -> None:
        for case, value in d["step_time_us"].items():
            timing = d["details"][case]
            factor = timing["time_step_us"] / timing["mean_us"]
            typer.echo(
                f"{case:>12}: {value:9.1f} us per step (median), {timing['mean_us']:.1f} us "
                f"mean: {factor:.1f}x real time at dt {timing['time_step_us']:.0f} us"
            )
        if d["trim_wall_time_s"] is not None:
            trim_details = d["details"]["trim"]
            typer.echo(
                f"{'trim':>12}: {d['trim_wall_time_s']:9.2f} s"
                f" ({trim_details['revolutions']} revolutions,"
                f" {'converged' if trim_details['converged'] else 'NOT converged'})"
            )

    _emit(data, as_json, render)


@app.command("calibrate")
def calibrate_cli(
    preset: PresetArg,
    mode: Annotated[str, typer.Option(help="Mode label to place, e.g. 1L.")],
    target_per_rev: Annotated[
        float | None, typer.Option(help="Target frequency (per rev).")
    ] = None,
    target_hz: Annotated[float | None, typer.Option(help="Target frequency (Hz).")] = None,
    field: Annotated[str, typer.Option(help="Stiffness field to scale.")] = "ei_lag_nm2",
    rpm: Annotated[float | None, typer.Option(help="Rotor speed (rpm).")] = None,
    output: Annotated[
        Path | None, typer.Option(help="Write the calibrated preset to this TOML file.")
    ] = None,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Scale a stiffness so that a named mode lands on a target frequency."""
    from rich.progress import Progress, SpinnerColumn, TextColumn

    from solver.commands import calibrate_command

    columns = (SpinnerColumn(), TextColumn("{task.description}"))
    with Progress(*columns, transient=True, disable=as_json) as bar:
        task = bar.add_task(f"calibrating {field} for {mode}", total=None)

        def report(evaluations: int, scale: float, frequency_hz: float) -> None:
            text = f"modal analysis {evaluations}: {field} x {scale:.6f} -> {frequency_hz:.5f} Hz"
            bar.update(task, description=text)

        data = _run(
            calibrate_command,
            preset=preset,
            mode=mode,
            target_per_rev=target_per_rev,
            target_hz=target_hz,
            field=field,
            rpm=rpm,
            output=output,
            changes=_changes(set_),
            progress=report,
        )

    def render(d: dict[str, Any]) -> None:
        typer.echo(
            f"{d['field']} x {d['scale']:.6f}: {d['mode']} at {d['frequency_hz']:.4f} Hz"
            + (f" ({d['per_rev']:.4f}/rev)" if d["per_rev"] is not None else "")
        )
        if d.get("output"):
            typer.echo(f"wrote {d['output']}")

    _emit(data, as_json, render)


@app.command("replay")
def replay_cli(
    file: Annotated[
        Path, typer.Argument(help="MCAP recording of the rotor_sim node (or a bag directory).")
    ],
    publish: Annotated[
        bool, typer.Option("--publish", help="Republish its topics with their timing and QoS.")
    ] = False,
    resimulate: Annotated[
        bool,
        typer.Option("--resimulate", help="Run the recorded inputs again and compare outputs."),
    ] = False,
    rate: Annotated[
        float | None, typer.Option(help="--publish: K times faster than recorded (default 1).")
    ] = None,
    clock: Annotated[
        bool,
        typer.Option("--clock", help="--publish: publish /clock from the recording's time."),
    ] = False,
    clock_hz: Annotated[
        float | None, typer.Option(help="--publish: /clock rate (Hz, wall clock; default 100).")
    ] = None,
    topics: Annotated[
        list[str] | None,
        typer.Option(
            "--topics",
            metavar="TOPIC",
            help="--publish: only these recorded topics (repeatable or comma-separated).",
        ),
    ] = None,
    loop: Annotated[bool, typer.Option("--loop", help="--publish: repeat until Ctrl-C.")] = False,
    delay: Annotated[
        float | None,
        typer.Option(help="--publish: wait this long (s) before the first message (default 0.5)."),
    ] = None,
    namespace: Annotated[
        str | None, typer.Option(help="--publish: prefix every topic but /clock, e.g. /replay.")
    ] = None,
    remap: Annotated[
        list[str] | None,
        typer.Option(metavar="FROM:=TO", help="--publish: publish a topic elsewhere (repeatable)."),
    ] = None,
    tolerance: Annotated[
        float | None,
        typer.Option(help="--resimulate: largest relative deviation (default 1e-9)."),
    ] = None,
    as_json: JsonOpt = False,
) -> None:
    """Replay a recording of the node: --publish its topics like `ros2 bag play` (Ctrl-C stops,
    exit 0), or --resimulate it and compare (exit 1 if the outputs differ)."""
    if publish == resimulate:
        raise typer.BadParameter("give one of --publish and --resimulate")
    publish_only = {
        "--rate": rate is not None, "--clock": clock, "--clock-hz": clock_hz is not None,
        "--topics": bool(topics), "--loop": loop, "--delay": delay is not None,
        "--namespace": namespace is not None, "--remap": bool(remap),
    }  # fmt: skip
    given = [name for name, is_given in publish_only.items() if is_given]
    if resimulate:
        if given:
            raise typer.BadParameter(f"{', '.join(given)}: only with --publish")
        _replay_resimulate(file, 1e-9 if tolerance is None else tolerance, as_json)
        return
    if tolerance is not None:
        raise typer.BadParameter("--tolerance: only with --resimulate")

    from rich.progress import Progress

    from rotor_sim_node.replay import DEFAULT_CLOCK_HZ, publish_command

    names = [n.strip() for text in topics or [] for n in text.split(",") if n.strip()]
    with Progress(transient=True, disable=as_json) as bar:
        task = bar.add_task("replaying", total=None)

        def report(p: Any) -> None:
            bar.update(
                task,
                completed=p.published,
                total=p.total,
                description=f"pass {p.pass_index + 1}: {p.sim_time_s:.3f} s recorded",
            )

        data = _run(
            publish_command,
            path=file,
            rate=1.0 if rate is None else rate,
            topics=names or None,
            clock=clock,
            clock_hz=DEFAULT_CLOCK_HZ if clock_hz is None else clock_hz,
            loop=loop,
            namespace=namespace or "",
            remap=remap or [],
            start_delay_s=0.5 if delay is None else delay,
            progress=report,
            on_start=lambda player: typer.echo(
                f"replaying {player.recording.path}:"
                f" {sum(player.recording.topics[n].message_count for n in player.topics)}"
                f" messages on {len(player.topics)} topics at rate {player.rate:g}"
                + (", looping" if loop else "")
                + "; Ctrl-C stops",
                err=True,
            ),
        )

    def render(d: dict[str, Any]) -> None:
        for name, info in d["topics"].items():
            q = info["qos"]
            where = "" if info["output"] == name else f" -> {info['output']}"
            typer.echo(
                f"{name}{where}: {d['published'][name]} messages ({info['type']};"
                f" {q['reliability']}, {q['durability']}, {q['history']} {q['depth']},"
                f" {info['qos_source']} QoS)"
            )
        if d["clock_published"]:
            typer.echo(f"/clock: {d['clock_published']} messages (generated)")
        state = "interrupted" if d["interrupted"] else "done"
        typer.echo(
            f"{state}: {sum(d['published'].values())} messages in {d['passes']} pass(es),"
            f" {d['wall_time_s']:.2f} s wall for {d['recorded_span_s']:.3f} s recorded at rate"
            f" {d['rate']:g}; latest message {1e3 * d['max_lateness_s']:.1f} ms late"
        )
        for note in d["notes"]:
            typer.echo(f"note: {note}")

    _emit(data, as_json, render)


def _replay_resimulate(file: Path, tolerance: float, as_json: bool) -> None:
    """``replay --resimulate``: `rotor_sim_node.resimulate.resimulate_command`'s result; exit 1
    if it reports ``matches`` false."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from rotor_sim_node.resimulate import ResimulationError, resimulate_command

    with Progress(transient=True, disable=as_json) as bar:
        task = bar.add_task("resimulating", total=None)

        def resimulate() -> dict[str, Any]:
            try:
                return resimulate_command(
                    str(file),
                    tolerance=tolerance,
                    progress=lambda done, total: bar.update(task, completed=done, total=total),
                )
            except ResimulationError as error:
                raise ValueError(str(error)) from None

        data = _run(resimulate)

    def render(d: dict[str, Any]) -> None:
        typer.echo(
            f"resimulated {d['file']}: {d['steps']} steps to {d['simulated_s']:.3f} s, "
            f"{d['inputs_replayed']} inputs replayed, {d['wall_time_s']:.2f} s "
            f"(recorded by rotor-sim {d['rotor_sim_version_recorded']})"
        )
        table = Table("topic", "compared", "identical", "missing", "extra",
                      "max rel. deviation", "worst field", "matches")  # fmt: skip
        for name, t in d["topics"].items():
            worst = t["worst_field"] or ", ".join(t["mismatched_fields"])
            table.add_row(
                name, str(t["compared"]), str(t["identical"]), str(t["missing"]),
                str(t["extra"]), f"{t['max_relative_deviation']:.3g}", worst,
                "yes" if t["matches"] else "NO",
            )  # fmt: skip
        Console(width=max(Console().width, 112)).print(table)
        if d["stalled_at_s"] is not None:
            typer.echo(f"the resimulation stalled at {d['stalled_at_s']:.6f} s (a failing step)")
        if d["truncated_at_s"] is not None:
            typer.echo(
                f"the recording is truncated (its writer did not finish): compared up to its "
                f"last complete message, at {d['truncated_at_s']:.6f} s"
            )
        verdict = "matches" if d["matches"] else "DIFFERS from"
        typer.echo(f"the solver {verdict} the recording (tolerance {d['tolerance']:g} relative)")

    _emit(data, as_json, render)
    if data.get("matches") is False:
        raise typer.Exit(1)


@app.command("design")
def design_cli(
    preset: PresetArg,
    harmonic: Annotated[
        int, typer.Option(help="n of the n/rev root lag moment to minimise (shake: 1).")
    ],
    max_stroke: Annotated[
        float,
        typer.Option(help="Cavity limit: largest excursion of the absorber from its centre (m)."),
    ],
    mass: Annotated[
        float | None, typer.Option(help="Absorber mass (kg); default the preset's.")
    ] = None,
    analysis: Annotated[
        str, typer.Option(help="trim (forward flight) or shake (the nonrotating Sec. III blade).")
    ] = "trim",
    advance_ratio: Annotated[
        str | None,
        typer.Option(metavar="LIST", help="trim states: mu, e.g. 0.1,0.15 or 0.1:0.2:0.05."),
    ] = None,
    thrust_coefficient: Annotated[
        str | None, typer.Option(metavar="LIST", help="trim states: C_T (a product with mu).")
    ] = None,
    flight: Annotated[
        list[str] | None,
        typer.Option(
            metavar="KEY=V,...",
            help="One state, repeatable: mu, ct, beta1c, beta1s, shaft, rho (trim); f (shake).",
        ),
    ] = None,
    force_frequency: Annotated[
        str | None, typer.Option(metavar="LIST", help="shake states: force frequencies (Hz).")
    ] = None,
    force_amplitude: Annotated[
        float | None, typer.Option(help="shake: tip force amplitude (N); default 1000.")
    ] = None,
    frequency_range: Annotated[
        str | None, typer.Option(metavar="LO:HI", help="Absorber nonrotating frequency (Hz).")
    ] = None,
    damping_range: Annotated[
        str | None, typer.Option(metavar="LO:HI", help="Absorber damping ratio; default 0.005:0.4.")
    ] = None,
    offset_range: Annotated[
        str | None,
        typer.Option(
            metavar="LO:HI", help="trim: also search the chordwise position (m, + to LE)."
        ),
    ] = None,
    cavity_centre: Annotated[
        float | None,
        typer.Option(help="Cavity centre (m, + to LE); default the absorber's initial position."),
    ] = None,
    grid: Annotated[
        str | None, typer.Option(metavar="N|NxM[xK]", help="Coarse grid; default 4x4 (3x3x3).")
    ] = None,
    max_evaluations: Annotated[
        int | None,
        typer.Option(help="Designs of the local refinement (0: the grid only; default 30)."),
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Write the designs (.csv or .parquet).")] = None,
    plot: Annotated[Path | None, typer.Option(help="Plot the trade-off curve (.png).")] = None,
    scheduler: SchedulerOpt = None,
    workers: WorkersOpt = None,
    set_: SetOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Search the absorber's frequency and damping (and chordwise position) for the lowest
    worst-case root lag moment over a set of flight states whose excursion fits the cavity;
    report the optimum and the trade-off curve (moment against allowed stroke)."""
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    from solver.commands import design_command
    from solver.design import state_label

    columns = (SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn())
    with Progress(*columns, transient=True, disable=as_json) as bar:
        task = bar.add_task(f"design search ({analysis}): starting", total=None)
        data = _run(
            design_command,
            preset=preset, harmonic=harmonic, max_stroke=max_stroke, mass=mass,
            analysis=analysis, advance_ratio=advance_ratio,
            thrust_coefficient=thrust_coefficient, flight=flight,
            force_frequency=force_frequency, force_amplitude=force_amplitude,
            frequency_range=frequency_range, damping_range=damping_range,
            offset_range=offset_range, cavity_centre=cavity_centre, grid=grid,
            max_evaluations=max_evaluations, scheduler=scheduler, workers=workers,
            changes=_changes(set_), out=out, plot=plot,
            progress=lambda text: bar.update(task, description=text),
        )  # fmt: skip

    def render(d: dict[str, Any]) -> None:
        o = d["optimum"]
        what = "forcing harmonic" if d["analysis"] == "shake" else f"{d['harmonic']}/rev"
        typer.echo(
            f"{d['preset']} ({d['analysis']}): {d['evaluations']} designs, {d['runs']} runs,"
            f" {d['wall_time_s']:.1f} s; refinement: {d['refinement']['message']}"
        )
        if o is not None:
            state = "optimum" if d["feasible"] else "NO DESIGN FITS; closest"
            offset = o["absorber_chord_offset_m"]
            typer.echo(
                f"{state}: f_a0 {o['absorber_frequency_hz']:.4f} Hz, zeta_a"
                f" {o['absorber_damping']:.4f}"
                + ("" if offset is None else f", chordwise position {100 * offset:.2f} cm")
                + f", {d['absorber_mass_kg']:g} kg"
            )
            worst = state_label(o["worst_state"] or {})
            typer.echo(
                f"worst-case {what} root lag moment {o['worst_moment_nm']:.1f} N m"
                f" (at {worst}); excursion {100 * o['worst_excursion_m']:.2f} cm of"
                f" {100 * d['max_stroke_m']:.2f} cm,"
                f" stroke p-p {100 * o['stroke_peak_to_peak_m']:.2f} cm"
            )
            if o.get("absorber_on_stop_fraction"):
                typer.echo(
                    f"absorber on stops {100 * o['absorber_on_stop_fraction']:.1f} % of the last"
                    " revolution (the worst state)"
                )
            for s in o["states"]:
                on_stop = s.get("absorber_on_stop_fraction")
                typer.echo(
                    f"  {state_label(s['state'])}: {s['moment_nm']:.1f} N m, excursion"
                    f" {100 * s['excursion_m']:.2f} cm"
                    + (f", on stops {100 * on_stop:.1f} %" if on_stop else "")
                )
        typer.echo("trade-off (worst excursion cm -> worst moment N m, f_a0 Hz, zeta_a):")
        for p in d["pareto"]:
            typer.echo(
                f"  {100 * p['worst_excursion_m']:7.2f} -> {p['worst_moment_nm']:9.1f}"
                f"  ({p['absorber_frequency_hz']:.4f}, {p['absorber_damping']:.4f})"
            )
        for note in d["notes"]:
            typer.echo(f"note: {note}", err=True)
        for key in ("out", "plot"):
            if d.get(key):
                typer.echo(f"wrote {d[key]}")

    _emit(data, as_json, render)
    if not data["feasible"]:
        raise typer.Exit(1)


@app.command("reproduce")
def reproduce_cli(
    figure: Annotated[
        list[int] | None, typer.Option(metavar="N", help="A figure of the paper (repeatable).")
    ] = None,
    table: Annotated[
        list[int] | None, typer.Option(metavar="N", help="A table of the paper (repeatable).")
    ] = None,
    all_: Annotated[
        bool, typer.Option("--all", help="Every figure and table (Tables 2, 4; Figs. 1-34).")
    ] = False,
    out: Annotated[Path, typer.Option(help="Directory of the PNG, JSON and report.md.")] = Path(
        "report"
    ),
    resolution: Annotated[
        str,
        typer.Option(
            help="coarse: 3-9 points a sweep (--all in minutes on 2 cores); paper: 10-25."
        ),
    ] = "coarse",
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Regenerate the paper's figures and tables (PNG + JSON data) and report.md, every number
    the paper states beside ours. Exit 1 if an item failed or a figure is not implemented."""
    from rich.progress import Progress

    from solver.commands import reproduce_command

    with Progress(transient=True, disable=as_json) as bar:
        task = bar.add_task("reproduce", total=None)

        def progress(label: str, done: int, total: int) -> None:
            bar.update(task, description=f"{label}: points", completed=done, total=total)

        def status(text: str) -> None:
            bar.update(task, description=text, completed=0, total=None)

        try:
            data = _run(
                reproduce_command,
                figures=figure or [],
                tables=table or [],
                all_=all_,
                out=out,
                resolution=resolution,
                workers=workers,
                scheduler=scheduler,
                progress=progress,
                status=status,
            )
        except NotImplementedError as error:
            typer.echo(f"Error: {error}", err=True)
            raise typer.Exit(1) from None

    def render(d: dict[str, Any]) -> None:
        for item in d["items"]:
            claims = item["claims"]
            agree = sum(1 for c in claims if c["agrees"])
            said = f", {agree}/{len(claims)} stated numbers agree" if claims else ""
            extra = f": {item['error']}" if item["error"] else ""
            seconds = f"{item['seconds']:.1f} s"
            typer.echo(f"{item['name']:>9}: {item['status']} ({seconds}{said}){extra}")
        typer.echo(f"wrote {d['report']} ({d['wall_time_s']:.0f} s, {d['points_run']} points)")

    _emit(data, as_json, render)
    if any(item["status"] == "failed" for item in data["items"]):
        raise typer.Exit(1)


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
