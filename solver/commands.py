"""The ``rotor-sim`` commands as functions that return plain data (dicts of JSON types).

Notebooks, tests and the CLI call the same functions; the CLI only adds option parsing,
progress display and formatting. User errors raise :class:`solver.params.ParameterError`
naming the field.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from solver.overrides import apply_changes, model_to_dict, write_preset
from solver.params import (
    Absorber,
    BladeModel,
    ParameterError,
    available_presets,
    load_preset,
)
from solver.validation import check_integer, check_non_negative, check_positive, check_real

RPM = 2.0 * math.pi / 60.0
"""rad/s per rpm."""


def _check_number(
    value: float | None, name: str, *, positive: bool = False, signed: bool = False
) -> None:
    """An optional option: None, or a finite number > 0 (``positive``), any sign
    (``signed``) or >= 0."""
    if value is None:
        return
    if signed:
        check_real(value, name)
    else:
        (check_positive if positive else check_non_negative)(value, name)


def _with_rotor_speed(model: BladeModel, rpm: float | None) -> BladeModel:
    if rpm is None:
        return model
    _check_number(rpm, "--rpm")
    return model.with_rotor_speed(rpm * RPM)


def _with_elements(model: BladeModel, elements: int | None) -> BladeModel:
    if elements is None:
        return model
    if not 1 <= elements <= 200:
        raise ParameterError(f"--elements: must be in 1..200, got {elements}")
    return model.with_changes(n_elements=elements)


def resolve_model(
    preset: str | Path | BladeModel, changes: Mapping[str, Any] | None = None
) -> BladeModel:
    """The model of ``preset`` (a name, a TOML path or a model) with ``changes`` applied
    (``{"absorber.natural_frequency_hz": 7.07}``: fields by TOML path, as ``--set``)."""
    model = preset if isinstance(preset, BladeModel) else load_preset(preset)
    return apply_changes(model, changes or {})


def presets_command() -> dict[str, Any]:
    """The shipped presets: ``{"presets": [{"name", "summary", "description"}]}``."""
    items = []
    for name in available_presets():
        model = load_preset(name)
        text = " ".join(model.description.split())
        items.append({"name": name, "summary": first_sentence(text), "description": text})
    return {"presets": items}


_SENTENCE_END = re.compile(
    r"(?<!\bSec)(?<!\bEq)(?<!\bFig)(?<!\bTab)(?<!\be\.g)(?<!\bi\.e)\.(?:\s|$)"
)
"""A full stop that ends a sentence: not the one of "Sec. IV", "Eq. 5", "Fig. 17", "e.g."."""


def first_sentence(text: str) -> str:
    """The first sentence of ``text``, without its full stop."""
    end = _SENTENCE_END.search(text)
    return text[: end.start()] if end else text.rstrip(".")


def modes_command(
    preset: str | Path | BladeModel,
    rpm: float | None = None,
    elements: int | None = None,
    count: int = 10,
    absorber_mass: float | None = None,
    absorber_frequency: float | None = None,
    absorber_damping: float | None = None,
    absorber_station: float | None = None,
    changes: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Labelled modes about the equilibrium at ``rpm`` (default: the preset's rotor speed).

    Returns ``{"preset", "rotor_speed_rpm", "n_elements", "modes": [{"label",
    "frequency_hz", "per_rev", "damping_ratio", "growth_rate_1_s",
    "growth_rate_tolerance_1_s", "stable"}], "warnings": [...]}``, ascending in frequency;
    ``per_rev`` is None at 0 rpm. A real root (divergence or an overdamped mode) has
    ``damping_ratio`` -1 or 1 and ``frequency_hz = |lambda| / 2 pi``. A mode is unstable
    (``stable`` false) when its growth rate exceeds ``growth_rate_tolerance_1_s``, the accuracy
    of the computed eigenvalue (`solver.modes`): a smaller growth rate is round-off, and the
    mode is reported with damping ratio 0. ``warnings`` names every unstable mode, and says so
    when the absorber is softer than the centrifugal force on it (nonrotating frequency at or
    below the rotor speed).
    """
    from solver.modes import compute_modes

    if count < 1:
        raise ParameterError(f"--count: must be >= 1, got {count}")
    model = _with_absorber_options(
        resolve_model(preset, changes),
        absorber_mass,
        absorber_frequency,
        absorber_damping,
        absorber_station,
    )
    model = _with_elements(_with_rotor_speed(model, rpm), elements)
    modes = compute_modes(model, n_modes=count)
    return {
        "preset": model.name,
        "rotor_speed_rpm": model.rotor.rotor_speed_rad_s / RPM,
        "n_elements": model.n_elements,
        "modes": [
            {
                "label": m.label,
                "frequency_hz": m.frequency_hz,
                "per_rev": m.per_rev,
                "damping_ratio": m.damping_ratio,
                "growth_rate_1_s": m.growth_rate_1_s,
                "growth_rate_tolerance_1_s": m.growth_rate_tolerance_1_s,
                "stable": m.stable,
            }
            for m in modes
        ],
        "warnings": _stability_warnings(model, modes),
    }


def _stability_warnings(model: BladeModel, modes: list) -> list[str]:
    """Plain-language warnings for unstable modes and a centrifugally cancelled absorber.

    A mode is unstable when its growth rate exceeds the accuracy of its eigenvalue
    (`solver.modes.Mode.stable`), so round-off never gives a warning.
    """
    out = [
        f"mode {m.label} is unstable: it grows at {m.growth_rate_1_s:.3g} 1/s"
        + (" (a real root: static divergence)" if m.damping_ratio <= -1.0 + 1e-9 else "")
        for m in modes
        if not m.stable
    ]
    rotor_hz = model.rotor.rotor_speed_rad_s / (2.0 * math.pi)
    absorber = model.absorber
    if absorber is not None and 0.0 < absorber.natural_frequency_hz <= rotor_hz:
        out.append(
            f"the absorber's nonrotating frequency {absorber.natural_frequency_hz:g} Hz is at or "
            f"below the rotor speed {rotor_hz:g} Hz: the centrifugal force on the chordwise mass "
            "(k_a - m_a Omega^2) cancels its spring, its rotating frequency is "
            "sqrt(f_a0^2 - f_Omega^2); choose f_a0 above the rotor speed"
        )
    return out


def shake_command(
    preset: str | Path | BladeModel,
    force_amplitude: float,
    force_frequency: float,
    absorber_mass: float | None = None,
    absorber_frequency: float | None = None,
    absorber_damping: float | None = None,
    absorber_station: float | None = None,
    progress: Callable[[float], None] | None = None,
    changes: Mapping[str, Any] | None = None,
    status: Callable[[str], None] | None = None,
    steps_per_period: int | None = None,
    error_estimate: bool = False,
) -> dict[str, Any]:
    """Sec. III experiment on a preset, with an absorber given by the options or the preset.

    An absorber option overrides that field of the preset's absorber; a preset without an
    absorber needs at least ``absorber_mass`` and ``absorber_frequency`` to get one (damping
    ratio 0 and the tip station by default). Without any absorber only the baseline is run.

    Every result returned is a steady state (`solver.shake`): the march settled, or the
    periodic state was solved for by shooting when the march would not settle. Returns the
    amplitudes, ``moment_ratio``, ``absorber_stroke_peak_to_peak`` and the scalars of
    `solver.shake.ShakeResult`, among them for each run (``baseline_`` prefix for the blade
    without absorber) ``method`` (``"march"`` or ``"shooting"``), ``steady`` (always true
    here), ``harmonic_change`` (relative change of the harmonics over the last period, -)
    and ``period_defect`` (shooting's scaled period defect, None for a march); and
    ``notes``, a list of plain sentences on each run that did not simply settle by marching
    (what the human output should show). ``progress(fraction)`` is called after every period
    and shooting iteration (nondecreasing, 1.0 at the end), ``status(text)`` with the same
    calls says which run and what it is doing.

    ``steps_per_period`` (``--steps-per-period``, an integer >= 8) is the time steps per
    forcing period, default `solver.shake.STEPS_PER_PERIOD`; it is returned. With
    ``error_estimate`` (``--error-estimate``; the ``shake`` command's default, off here so
    that sweeps and the design search do not pay for it) both runs are repeated at half the
    steps and ``discretization_error`` is ``{quantity: estimated relative error}`` (-, signed:
    ``A_N / A - 1``, Richardson's ``(A_{N/2} - A_N) / (3 A_N)``) for ``moment_ratio``,
    ``root_lag_moment_amplitude``, ``baseline_root_lag_moment_amplitude`` and, with an
    absorber, ``absorber_stroke_amplitude`` and ``absorber_stroke_peak_to_peak``
    (`solver.shake.ShakeResult.discretization_error`); None without the estimate.

    Raises
    ------
    solver.shake.NotSteadyError
        (a RuntimeError) when a run reaches no steady state, neither by marching nor by
        shooting: its message names the run and what was tried; not a usage error.
    solver.simulation.StepFailedError
        (a RuntimeError) when a time step fails to converge.
    solver.params.ParameterError
        On a bad option (a usage error; the message names it).
    """
    from solver.shake import STEPS_PER_PERIOD, run_shake

    _check_number(force_amplitude, "--force-amplitude", positive=True)
    _check_number(force_frequency, "--force-frequency", positive=True)
    N = STEPS_PER_PERIOD if steps_per_period is None else steps_per_period
    check_integer(N, "--steps-per-period", minimum=8)
    if not isinstance(error_estimate, bool):
        raise ParameterError(f"--error-estimate: must be true or false, got {error_estimate!r}")
    if error_estimate and N < 16:
        raise ParameterError(
            f"--steps-per-period: the error estimate reruns at half the steps, so it needs "
            f"at least 16, got {N} (or no estimate: --no-error-estimate)"
        )
    model = resolve_model(preset, changes)
    absorber = _absorber_from_options(
        model, absorber_mass, absorber_frequency, absorber_damping, absorber_station
    )
    result = run_shake(
        model,
        force_amplitude_n=force_amplitude,
        force_frequency_hz=force_frequency,
        absorber=absorber,
        steps_per_period=N,
        error_estimate=error_estimate,
        progress=progress,
        status=status,
    )
    data = result.to_dict()
    return (
        {
            key: data[key]
            for key in (
                "root_lag_moment_amplitude",
                "baseline_root_lag_moment_amplitude",
                "moment_ratio",
                "absorber_stroke_peak_to_peak",
            )
        }
        | {k: v for k, v in data.items() if isinstance(v, str | int | float | bool | type(None))}
        | {"discretization_error": data["discretization_error"], "notes": data["notes"]}
    )


def _with_absorber_options(
    model: BladeModel,
    mass: float | None,
    frequency: float | None,
    damping: float | None,
    station: float | None,
) -> BladeModel:
    """``model`` with the absorber of the ``--absorber-*`` options (`_absorber_from_options`)."""
    absorber = _absorber_from_options(model, mass, frequency, damping, station)
    return model if absorber is model.absorber else model.with_changes(absorber=absorber)


def _absorber_from_options(
    model: BladeModel,
    mass: float | None,
    frequency: float | None,
    damping: float | None,
    station: float | None,
) -> Absorber | None:
    _check_number(mass, "--absorber-mass", positive=True)
    _check_number(frequency, "--absorber-frequency", positive=True)
    _check_number(damping, "--absorber-damping")
    _check_number(station, "--absorber-station")
    options = {
        "mass_kg": mass,
        "natural_frequency_hz": frequency,
        "damping_ratio": damping,
        "station_m": station,
    }
    given: dict[str, float] = {k: v for k, v in options.items() if v is not None}
    if model.absorber is not None:
        if not given:
            return model.absorber
        absorber = dataclasses.replace(model.absorber, **given)
    elif not given:
        return None
    else:
        missing = [
            option
            for key, option in (
                ("mass_kg", "--absorber-mass"),
                ("natural_frequency_hz", "--absorber-frequency"),
            )
            if key not in given
        ]
        if missing:
            raise ParameterError(
                f"{', '.join(missing)}: needed, the preset {model.name!r} has no absorber"
            )
        absorber = Absorber(
            mass_kg=given["mass_kg"],
            natural_frequency_hz=given["natural_frequency_hz"],
            damping_ratio=given.get("damping_ratio", 0.0),
            station_m=given.get("station_m", model.length_m),
        )
    if absorber.station_m > model.length_m:
        raise ParameterError(
            f"--absorber-station: {absorber.station_m} m is beyond the blade tip "
            f"at {model.length_m} m"
        )
    return absorber


def trim_command(
    preset: str | Path | BladeModel,
    advance_ratio: float | None = None,
    thrust_coefficient: float | None = None,
    beta1c_deg: float | None = None,
    beta1s_deg: float | None = None,
    shaft_angle_deg: float | None = None,
    air_density: float | None = None,
    absorber_mass: float | None = None,
    absorber_frequency: float | None = None,
    absorber_damping: float | None = None,
    absorber_chord_offset: float | None = None,
    azimuth_step_deg: float = 1.0,
    max_revolutions: int | None = None,
    save_state: str | Path | None = None,
    changes: Mapping[str, Any] | None = None,
    progress: Callable[[Any], None] | None = None,
    initial_controls_deg: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Wind-tunnel trim of a preset in forward flight and its periodic loads (Sec. II-F,
    II-G; `solver.flight.trim_rotor`), with the air loads on.

    The flight state and targets default to the preset's ``[flight]`` table (the paper's
    baseline: mu 0.15, C_T 0.006, zero tilts); an option replaces one field. The absorber
    options replace fields of the preset's absorber (frequency: nonrotating; chord offset:
    its initial position from the pitch axis, positive toward the leading edge, m).
    Returns `solver.flight.TrimmedRotor.to_json` (``converged``, ``revolutions``,
    ``controls_deg``, ``thrust_coefficient``, ``beta1c_deg``, ``beta1s_deg``,
    ``root_lag_moment_harmonics`` (N m, 1..4/rev, hub frame), ``tip_lag_moment_mean`` (N m),
    ``absorber_stroke_peak_to_peak`` and ``absorber_offset_mean`` (m, None without absorber),
    ``absorber_on_stop_fraction`` (of the last revolution on the end stops, -),
    ``wall_time_s``, the history of every revolution, a ``message`` and, unconverged, its
    ``cause`` (`solver.flight.unperiodic_cause`)) plus ``preset`` and,
    with ``save_state``, ``saved_state`` (the file: `solver.snapshots`). A target out of
    reach ends with ``converged`` false and the history, not an exception.
    ``progress(solver.flight.TrimProgress)`` after every revolution. ``initial_controls_deg``
    (``{"theta0", "theta1c", "theta1s"}``, deg, as ``controls_deg``) starts the trim there
    instead of at the closed-form collective (a sweep's warm start from its neighbour).
    """
    from solver.flight import DEFAULT_MAX_REVOLUTIONS
    from solver.simulation import RotorSimulation
    from solver.snapshots import save_simulation

    model = resolve_model(preset, changes)
    options = {
        "advance_ratio": advance_ratio,
        "thrust_coefficient": thrust_coefficient,
        "beta_1c_rad": None if beta1c_deg is None else math.radians(beta1c_deg),
        "beta_1s_rad": None if beta1s_deg is None else math.radians(beta1s_deg),
        "shaft_angle_rad": None if shaft_angle_deg is None else math.radians(shaft_angle_deg),
        "air_density_kg_m3": air_density,
    }
    names = {
        "advance_ratio": "--advance-ratio",
        "thrust_coefficient": "--thrust-coefficient",
        "beta_1c_rad": "--beta1c-deg",
        "beta_1s_rad": "--beta1s-deg",
        "shaft_angle_rad": "--shaft-angle-deg",
        "air_density_kg_m3": "--air-density",
    }
    given = {k: v for k, v in options.items() if v is not None}
    for key, value in given.items():  # finite here; the ranges are Flight's
        _check_number(value, names[key], signed=True)
    try:
        flight = dataclasses.replace(model.flight, **given)
    except ParameterError as error:
        field = str(error).split(":")[0]
        raise ParameterError(f"{names.get(field, field)}: {error}") from None
    if absorber_chord_offset is not None:
        _check_number(absorber_chord_offset, "--absorber-chord-offset", signed=True)
        if model.absorber is None:
            raise ParameterError(
                f"--absorber-chord-offset: the preset {model.name!r} has no absorber"
            )
    model = _with_absorber_options(model, absorber_mass, absorber_frequency, absorber_damping, None)
    if absorber_chord_offset is not None:
        assert model.absorber is not None
        model = model.with_changes(
            absorber=dataclasses.replace(model.absorber, initial_offset_m=absorber_chord_offset)
        )
    if max_revolutions is None:
        max_revolutions = DEFAULT_MAX_REVOLUTIONS
    if isinstance(max_revolutions, bool) or not 1 <= max_revolutions <= 10_000:
        raise ParameterError(f"--max-revolutions: must be in 1..10000, got {max_revolutions}")
    initial = None
    if initial_controls_deg is not None:
        keys = ("theta0", "theta1c", "theta1s")
        if not isinstance(initial_controls_deg, Mapping) or set(initial_controls_deg) != set(keys):
            raise ParameterError(f"initial_controls_deg: needs exactly the keys {keys}")
        for key in keys:
            _check_number(initial_controls_deg[key], f"initial_controls_deg.{key}", signed=True)
        initial = [math.radians(initial_controls_deg[key]) for key in keys]
    model = model.with_changes(aerodynamics_enabled=True, flight=flight)
    sim = RotorSimulation(model, azimuth_step_deg)
    result = sim.trim(
        flight, max_revolutions=max_revolutions, progress=progress, initial_controls_rad=initial
    )
    data = {"preset": model.name} | result.to_json()
    if save_state is not None:
        data["saved_state"] = str(
            save_simulation(sim, save_state, trim={k: v for k, v in data.items() if k != "history"})
        )
    return data


def bench_command(
    steps: int = 200, changes: Mapping[str, Any] | None = None, trim: bool = True
) -> dict[str, Any]:
    """``{"step_time_us": {"nonrotating": .., "rotating": .., "aeroelastic": ..},
    "trim_wall_time_s": .., "details": {...}}`` (medians, us; the trim of
    `solver.bench.time_trim`, None without ``trim``); ``changes`` apply to the structural
    bench blade."""
    from solver.bench import run_bench, time_trim

    if not 1 <= steps <= 100_000:
        raise ParameterError(f"--steps: must be in 1..100000, got {steps}")
    details: dict[str, Any] = dict(run_bench(n_steps=steps, changes=changes))
    trimmed = time_trim() if trim else None
    data: dict[str, Any] = {
        "step_time_us": {case: d["median_us"] for case, d in details.items()},
        "trim_wall_time_s": None if trimmed is None else trimmed["wall_time_s"],
        "details": details,
    }
    if trimmed is not None:
        details["trim"] = trimmed
    return data


def calibrate_command(
    preset: str | Path | BladeModel,
    mode: str,
    target_per_rev: float | None = None,
    target_hz: float | None = None,
    field: str = "ei_lag_nm2",
    rpm: float | None = None,
    output: Path | None = None,
    changes: Mapping[str, Any] | None = None,
    progress: Callable[[int, float, float], None] | None = None,
) -> dict[str, Any]:
    """Scale ``field`` of every segment so that mode ``mode`` lands on the target."""
    from solver.calibrate import calibrate_stiffness

    if (target_per_rev is None) == (target_hz is None):
        raise ParameterError("give exactly one of --target-per-rev and --target-hz")
    _check_number(target_per_rev, "--target-per-rev", positive=True)
    _check_number(target_hz, "--target-hz", positive=True)
    model = _with_rotor_speed(resolve_model(preset, changes), rpm)
    result = calibrate_stiffness(
        model,
        mode_label=mode,
        target_hz=target_hz,
        target_per_rev=target_per_rev,
        field=field,
        progress=progress,
    )
    if output is not None:
        write_preset(result.model, output)
    return {
        "preset": model.name,
        "mode": mode,
        "field": field,
        "scale": result.scale,
        "frequency_hz": result.frequency_hz,
        "per_rev": result.per_rev,
        "output": str(output) if output is not None else None,
    }


__all__ = [
    "bench_command",
    "calibrate_command",
    "design_command",
    "model_to_dict",
    "modes_command",
    "presets_command",
    "reproduce_command",
    "resolve_model",
    "shake_command",
    "trim_command",
    "write_preset",
]


def design_command(
    preset: str | Path | BladeModel,
    harmonic: int,
    max_stroke: float,
    mass: float | None = None,
    analysis: str = "trim",
    advance_ratio: str | list[float] | tuple[float, ...] | None = None,
    thrust_coefficient: str | list[float] | tuple[float, ...] | None = None,
    force_frequency: str | list[float] | tuple[float, ...] | None = None,
    flight: list[str | Mapping[str, Any]] | tuple[str, ...] | None = None,
    force_amplitude: float | None = None,
    frequency_range: str | list[float] | tuple[float, ...] | None = None,
    damping_range: str | list[float] | tuple[float, ...] | None = None,
    offset_range: str | list[float] | tuple[float, ...] | None = None,
    cavity_centre: float | None = None,
    grid: str | int | list[int] | tuple[int, ...] | None = None,
    max_evaluations: int | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    changes: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    plot: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Absorber design search (`solver.design`): the nonrotating frequency and damping (and,
    with ``offset_range``, the initial chordwise position) with the lowest worst-case
    ``harmonic``/rev root lag moment (hub frame; shake: the forcing harmonic) over a set of
    states, the absorber's excursion from the cavity centre within ``max_stroke`` (m).

    States: trim, the product of ``advance_ratio`` and ``thrust_coefficient`` lists
    (``"0.1,0.15"`` or ``"0.1:0.2:0.05"``; default the preset's [flight] at mu - 0.05, mu,
    mu + 0.05) or explicit ``flight`` states (``"mu=0.1,ct=0.006"``, repeatable); shake, the
    ``force_frequency`` list (Hz; default 0.80, 0.85, ..., 1.20 times the bare blade's 1L
    frequency) with ``force_amplitude`` (N, default 1000). ``mass`` (kg) defaults to the
    preset's absorber. Box: ``frequency_range`` (Hz, default 0.85..1.02 of the frequency
    ``f_Omega sqrt(n^2 + 1)`` that tunes the rotating absorber to n/rev; shake 0.6..1.05 of the
    1L frequency), ``damping_range`` (default 0.005:0.4), ``offset_range`` (m, trim only; not
    searched by default); ``cavity_centre`` (m, default the preset absorber's initial
    position); ``grid`` points per axis (``4``, ``"5x4"``; default 4x4, 3x3x3 with the
    position); ``max_evaluations`` designs of the local refinement (0: the grid only; default
    `solver.design.MAX_EVALUATIONS`).
    ``workers``/``scheduler`` as `solver.sweep.run_sweep`. ``out`` writes the design table
    (.csv or .parquet), ``plot`` the trade-off curve (.png, .svg or .pdf).

    Returns ``{"preset", "analysis", "harmonic", "max_stroke_m", "absorber_mass_kg",
    "cavity_centre_m", "states", "search", "optimum", "feasible", "pareto", "designs",
    "refinement", "runs", "evaluations", "interrupted", "notes", "wall_time_s", "out",
    "plot"}``; ``optimum`` holds ``absorber_frequency_hz``, ``absorber_damping``,
    ``absorber_chord_offset_m``, ``worst_moment_nm``, ``worst_excursion_m``,
    ``stroke_peak_to_peak_m``, ``worst_state`` and ``states`` (per state: moment, stroke,
    mean position, excursion). ``progress(text)`` after every run.
    """
    from solver import design as ds
    from solver.modes import compute_modes
    from solver.sweep import write_table as sweep_table

    if analysis not in ds.DESIGN_ANALYSES:
        raise ParameterError(f"--analysis: trim or shake, got {analysis!r}")
    model = resolve_model(preset, changes)
    if isinstance(harmonic, bool) or not isinstance(harmonic, int):
        raise ParameterError(f"--harmonic: must be an integer, got {harmonic!r}")
    if analysis == "shake" and harmonic != 1:
        raise ParameterError(
            f"--harmonic: the shake analysis reports the forcing-frequency harmonic only (1), "
            f"got {harmonic}"
        )
    if not 1 <= harmonic <= 4:
        raise ParameterError(f"--harmonic: 1 to 4 (the trim's harmonics), got {harmonic}")
    check_positive(max_stroke, "--max-stroke")
    _check_number(mass, "--mass", positive=True)
    if mass is None and model.absorber is None:
        raise ParameterError(f"--mass: needed, the preset {model.name!r} has no absorber")
    absorber_mass = mass if mass is not None else model.absorber.mass_kg  # type: ignore[union-attr]
    preset_offset = model.absorber.initial_offset_m if model.absorber is not None else 0.0
    if cavity_centre is not None:
        check_real(cavity_centre, "--cavity-centre")
    centre = preset_offset if cavity_centre is None else float(cavity_centre)
    if max_evaluations is None:
        max_evaluations = ds.MAX_EVALUATIONS
    if isinstance(max_evaluations, bool) or not 0 <= max_evaluations <= 1000:
        raise ParameterError(f"--max-evaluations: 0 to 1000, got {max_evaluations!r}")
    if workers is not None and (isinstance(workers, bool) or workers < 0):
        raise ParameterError(f"--workers: must be an integer >= 0, got {workers!r}")
    if out is not None and Path(out).suffix not in (".csv", ".parquet"):
        raise ParameterError(f"--out {out}: the extension must be .csv or .parquet")
    if plot is not None and Path(plot).suffix not in (".png", ".svg", ".pdf"):
        raise ParameterError(f"--plot {plot}: the extension must be .png, .svg or .pdf")

    options: dict[str, Any] = {"absorber_mass": absorber_mass}
    if analysis == "shake":
        for value, name in ((advance_ratio, "--advance-ratio"),
                            (thrust_coefficient, "--thrust-coefficient")):  # fmt: skip
            if value is not None:
                raise ParameterError(f"{name}: a trim state; with --analysis shake the states "
                                     "are --force-frequency")  # fmt: skip
        if offset_range is not None:
            raise ParameterError("--offset-range: only with --analysis trim (the nonrotating "
                                 "shake has no chordwise offset option)")  # fmt: skip
        _check_number(force_amplitude, "--force-amplitude", positive=True)
        options["force_amplitude"] = 1000.0 if force_amplitude is None else force_amplitude
        bare = [m for m in compute_modes(model.with_changes(absorber=None), n_modes=8)
                if m.label == "1L"]  # fmt: skip
        if not bare:
            raise ParameterError(f"the preset {model.name!r} has no 1L mode among its lowest 8")
        f_ref = bare[0].frequency_hz
        if flight is not None and force_frequency is not None:
            raise ParameterError("--flight: give either --flight or --force-frequency")
        if flight is not None:
            states = [ds.parse_flight(text, "shake") for text in flight]
        else:
            ratios = [0.80 + 0.05 * k for k in range(9)]
            values = (
                ds.parse_values(force_frequency, "--force-frequency")
                if force_frequency is not None
                else tuple(float(f"{r * f_ref:.6g}") for r in ratios)
            )
            states = [{"force_frequency": f} for f in values]
        for state in states:
            if "force_frequency" not in state:
                raise ParameterError(f"--flight {state}: a shake state needs f= (Hz)")
            check_positive(state["force_frequency"], "--force-frequency")
        default_f = (ds.SHAKE_FREQUENCY_BOX[0] * f_ref, ds.SHAKE_FREQUENCY_BOX[1] * f_ref)
    else:
        if force_frequency is not None:
            raise ParameterError("--force-frequency: only with --analysis shake")
        if force_amplitude is not None:
            raise ParameterError("--force-amplitude: only with --analysis shake")
        if flight is not None and (advance_ratio is not None or thrust_coefficient is not None):
            raise ParameterError(
                "--flight: give either --flight or --advance-ratio / --thrust-coefficient"
            )
        if flight is not None:
            states = [ds.parse_flight(text, "trim") for text in flight]
        else:
            mu0 = model.flight.advance_ratio
            mus = (
                ds.parse_values(advance_ratio, "--advance-ratio")
                if advance_ratio is not None
                else tuple(round(mu0 + d, 6) for d in ((-0.05, 0.0, 0.05) if mu0 >= 0.05
                                                       else (0.0, 0.05, 0.1)))
            )  # fmt: skip
            cts = (
                ds.parse_values(thrust_coefficient, "--thrust-coefficient")
                if thrust_coefficient is not None
                else None
            )
            states = [
                {"advance_ratio": mu} | ({} if ct is None else {"thrust_coefficient": ct})
                for mu in mus
                for ct in (cts or (None,))
            ]
        for state in states:
            _check_flight_state(model, state)
        f_rotor = model.rotor.rotor_speed_rad_s / (2.0 * math.pi)
        if f_rotor <= 0.0:
            raise ParameterError(f"--analysis trim: the preset {model.name!r} does not rotate")
        f_tuned = ds.tuned_frequency_hz(model.rotor.rotor_speed_rad_s, harmonic)
        default_f = (ds.TUNED_FREQUENCY_BOX[0] * f_tuned, ds.TUNED_FREQUENCY_BOX[1] * f_tuned)
    keys = [tuple(sorted(s.items())) for s in states]
    if len(set(keys)) != len(keys):
        raise ParameterError("--flight: a state is given twice")

    f_range = (
        ds.parse_range(frequency_range, "--frequency-range", minimum=0.0)
        if frequency_range is not None
        else (float(f"{default_f[0]:.4g}"), float(f"{default_f[1]:.4g}"))
    )
    if f_range[0] <= 0.0:
        raise ParameterError(f"--frequency-range: LO must be > 0, got {f_range[0]:g}")
    z_range = (
        ds.parse_range(damping_range, "--damping-range", minimum=0.0, maximum=0.99)
        if damping_range is not None
        else ds.DAMPING_BOX
    )
    if z_range[0] <= 0.0:
        raise ParameterError("--damping-range: LO must be > 0 (the damping axis is logarithmic)")
    y_range = None
    if offset_range is not None:
        y_range = ds.parse_range(offset_range, "--offset-range", minimum=-1.0, maximum=1.0)
    dims = 2 if y_range is None else 3
    points = _grid_spec(grid, dims)

    result = ds.run_design(
        preset, analysis, harmonic, float(max_stroke), states, f_range, z_range,
        offset_range_m=y_range, grid=points, max_evaluations=max_evaluations, options=options,
        changes=changes, cavity_centre_m=centre, preset_offset_m=preset_offset,
        scheduler=scheduler, workers=workers, progress=progress,
    )  # fmt: skip
    rows = ds.design_rows(result, float(max_stroke))
    best = result.optimum
    optimum = None
    if best is not None:
        worst = best.worst_state
        optimum = {
            "absorber_frequency_hz": best.design.frequency_hz,
            "absorber_damping": best.design.damping_ratio,
            "absorber_chord_offset_m": best.design.chord_offset_m,
            "worst_moment_nm": best.worst_moment_nm,
            "worst_excursion_m": best.worst_excursion_m,
            "stroke_peak_to_peak_m": max(s["stroke_peak_to_peak_m"] for s in best.states),
            "absorber_on_stop_fraction": max(
                (s["absorber_on_stop_fraction"] or 0.0 for s in best.states), default=0.0
            )
            if analysis == "trim"
            else None,
            "worst_state": None if worst is None else best.states[worst]["state"],
            "stage": best.stage,
            "states": best.states,
        }
    data: dict[str, Any] = {
        "preset": model.name,
        "analysis": analysis,
        "harmonic": harmonic,
        "max_stroke_m": float(max_stroke),
        "absorber_mass_kg": absorber_mass,
        "cavity_centre_m": centre,
        "states": states,
        "search": {
            "frequency_range_hz": list(f_range),
            "damping_range": list(z_range),
            "offset_range_m": None if y_range is None else list(y_range),
            "grid": list(points),
            "max_evaluations": max_evaluations,
        },
        "optimum": optimum,
        "feasible": result.feasible,
        "pareto": [
            {
                "worst_excursion_m": e.worst_excursion_m,
                "worst_moment_nm": e.worst_moment_nm,
                "absorber_frequency_hz": e.design.frequency_hz,
                "absorber_damping": e.design.damping_ratio,
                "absorber_chord_offset_m": e.design.chord_offset_m,
            }
            for e in ds.pareto_front(result.evaluations)
        ],
        "designs": rows,
        "refinement": result.refinement,
        "runs": result.runs,
        "evaluations": len(result.evaluations),
        "interrupted": result.interrupted,
        "notes": result.notes,
        "wall_time_s": result.wall_time_s,
        "out": str(sweep_table(rows, out)) if out is not None else None,
        "plot": None,
    }
    if plot is not None:
        title = (
            f"{model.name}: {analysis}, {harmonic}/rev, {absorber_mass:g} kg, "
            f"worst of {len(states)} states"
        )
        data["plot"] = str(ds.plot_tradeoff(result, float(max_stroke), plot, title))
    return data


def _check_flight_state(model: BladeModel, state: Mapping[str, float]) -> None:
    """A trim state as `trim_command` would take it: every value in the range of
    `solver.params.Flight` (the message names the option)."""
    fields = {
        "advance_ratio": ("advance_ratio", 1.0, "--advance-ratio"),
        "thrust_coefficient": ("thrust_coefficient", 1.0, "--thrust-coefficient"),
        "beta1c_deg": ("beta_1c_rad", math.pi / 180.0, "beta1c"),
        "beta1s_deg": ("beta_1s_rad", math.pi / 180.0, "beta1s"),
        "shaft_angle_deg": ("shaft_angle_rad", math.pi / 180.0, "shaft"),
        "air_density": ("air_density_kg_m3", 1.0, "rho"),
    }
    for key, value in state.items():
        if key not in fields:
            raise ParameterError(f"--flight: {key!r} is not a flight state of the trim")
        name, factor, option = fields[key]
        try:
            dataclasses.replace(model.flight, **{name: value * factor})
        except ParameterError as error:
            raise ParameterError(f"{option} = {value:g}: {error}") from None


def _grid_spec(grid: str | int | list[int] | tuple[int, ...] | None, dims: int) -> tuple[int, ...]:
    """``--grid``: None (4x4, or 3x3x3 with the chordwise position), ``N`` for every axis or
    ``"NxM[xK]"`` (frequency, damping[, position]), each 1 to 20."""
    if grid is None:
        from solver.design import GRID

        return GRID[dims]
    if isinstance(grid, str):
        try:
            parts = tuple(int(p) for p in grid.lower().split("x"))
        except ValueError:
            axes = "NxMxK" if dims == 3 else "NxM"
            raise ParameterError(f"--grid: N or {axes}, got {grid!r}") from None
    elif isinstance(grid, bool) or not isinstance(grid, int | list | tuple):
        raise ParameterError(f"--grid: N or NxM, got {grid!r}")
    elif isinstance(grid, int):
        parts = (grid,)
    else:
        parts = tuple(grid)
    if len(parts) == 1:
        parts = parts * dims
    if len(parts) != dims or not all(isinstance(n, int) and 1 <= n <= 20 for n in parts):
        raise ParameterError(
            f"--grid: {dims} axes of 1 to 20 points (frequency, damping"
            f"{', position' if dims == 3 else ''}), got {grid!r}"
        )
    return parts


def reproduce_command(
    figures: list[int] | tuple[int, ...] = (),
    tables: list[int] | tuple[int, ...] = (),
    all_: bool = False,
    out: str | Path = "report",
    resolution: str = "coarse",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    status: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The paper's figures and tables as PNG and JSON files in ``out`` and ``report.md``
    there, every number the paper states beside ours (`solver.reproduce.reproduce`).

    ``figures`` / ``tables``: the paper's numbers (`solver.reproduce.FIGURES`, `TABLES`);
    ``all_``: every one (the not-done figures listed in the report). ``resolution``
    ``"coarse"`` (default, a few minutes on 2 cores) or ``"paper"`` (denser grids).
    ``workers``: Dask LocalCluster processes for the swept points (default 2; 0: in this
    process), or ``scheduler``, an address. Raises ParameterError for an unknown number, an
    empty selection, a bad resolution or an ``out`` that cannot be written, and
    NotImplementedError for a figure asked for by number that is not done."""
    from solver.reproduce import reproduce, selection

    items = selection(list(figures), list(tables), all_)
    return reproduce(
        items,
        out,
        resolution=resolution,
        workers=2 if workers is None else workers,
        scheduler=scheduler,
        progress=progress,
        status=status,
    )
