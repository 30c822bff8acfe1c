"""Stiffness calibration: solve for section stiffnesses that put named modes at target frequencies.

This is what the paper does for its Section IV blades ("the first or second lag frequencies of
the two blades are adjusted to be the same by changing the lagwise stiffness") and what a
designer does when tuning a blade: scale one stiffness of some blade segments until a mode of
the rotating blade sits where it should.

Two entry points:

- :func:`calibrate_stiffness`: one mode, one stiffness field, one scale factor ``s`` applied to
  the chosen segments, ``EI -> s EI``. Solved with :func:`scipy.optimize.brentq` on ``log s``
  (scale factors are positive and frequencies vary roughly like ``sqrt(s)``).
- :func:`calibrate_stiffnesses`: several targets and several scale factors (one per
  :class:`StiffnessVariable`, i.e. one field over one group of segments), solved in the least
  squares sense on the relative frequency errors with :func:`scipy.optimize.least_squares`,
  again on ``log s``. With as many variables as targets this is a root solve.

Frequencies are those of :func:`solver.modes.compute_modes` about the static equilibrium at the
given rotor speed (centrifugal stiffening and Coriolis coupling included). By default damping is
left out (``include_damping=False``): these are the natural frequencies of the undamped blade,
which is what frequency tables such as the paper's Table 4 list. Modes are picked by the label
that :func:`solver.modes.label_modes` gives them (``1F``, ``2L``, ``1T``, ``A``, ...).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from solver.modes import Mode, compute_modes
from solver.params import BladeModel, BladeSegment, ParameterError, StructuralDamping

STIFFNESS_FIELDS = ("ea_n", "ei_flap_nm2", "ei_lag_nm2", "gj_nm2", "ea_ka2_nm2")
"""The :class:`~solver.params.BladeSegment` fields that may be calibrated."""


class CalibrationError(ValueError):
    """A calibration cannot be set up or has no solution in the allowed range."""


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate_stiffness`.

    Attributes
    ----------
    model : BladeModel
        The input model with the field of the chosen segments multiplied by ``scale``.
    scale : float
        Factor applied to the field (-).
    frequency_hz : float
        Frequency of the named mode in the calibrated model (Hz).
    per_rev : float or None
        That frequency over the rotor speed (-); None at 0 rpm.
    iterations : int
        Brent iterations used.
    """

    model: BladeModel
    scale: float
    frequency_hz: float
    per_rev: float | None
    iterations: int


@dataclass(frozen=True)
class StiffnessVariable:
    """One unknown of :func:`calibrate_stiffnesses`: a factor on ``field`` of ``segments``.

    Attributes
    ----------
    field : str
        One of :data:`STIFFNESS_FIELDS`.
    segments : tuple of int or None
        Indices into ``model.segments``; None means every segment.
    bounds : (float, float)
        Allowed range of the factor (-), both > 0.
    """

    field: str
    segments: tuple[int, ...] | None = None
    bounds: tuple[float, float] = (0.2, 5.0)


@dataclass(frozen=True)
class FrequencyTarget:
    """One target of :func:`calibrate_stiffnesses`: mode ``label`` at a frequency.

    Give exactly one of ``hz`` (Hz) and ``per_rev`` (-); ``weight`` multiplies its relative
    error in the least-squares sum.
    """

    label: str
    hz: float | None = None
    per_rev: float | None = None
    weight: float = 1.0


@dataclass(frozen=True)
class MultiCalibrationResult:
    """Outcome of :func:`calibrate_stiffnesses`.

    Attributes
    ----------
    model : BladeModel
        The calibrated model.
    scales : tuple of float
        Factor of each variable, in the order given (-).
    frequencies_hz : dict
        Frequency of each target mode in the calibrated model, by label (Hz).
    relative_errors : dict
        (achieved - target) / target of each target, by label (-).
    evaluations : int
        Number of modal analyses used.
    """

    model: BladeModel
    scales: tuple[float, ...]
    frequencies_hz: dict[str, float]
    relative_errors: dict[str, float]
    evaluations: int


# ------------------------------------------------------------------------------------ helpers
def _check_field(field: str) -> None:
    if field not in STIFFNESS_FIELDS:
        raise CalibrationError(
            f"field {field!r} is not a stiffness field; choose one of {list(STIFFNESS_FIELDS)}"
        )


def _check_segments(model: BladeModel, segments: Sequence[int] | None) -> tuple[int, ...]:
    n = len(model.segments)
    if segments is None:
        return tuple(range(n))
    chosen = tuple(int(i) for i in segments)
    if not chosen:
        raise CalibrationError("segments: give at least one segment index, or None for all")
    bad = [i for i in chosen if not 0 <= i < n]
    if bad:
        raise CalibrationError(f"segments: indices {bad} out of range; the model has {n}")
    if len(set(chosen)) != len(chosen):
        raise CalibrationError(f"segments: repeated indices in {list(chosen)}")
    return chosen


def _check_bracket(bracket: tuple[float, float], where: str) -> tuple[float, float]:
    lo, hi = (float(b) for b in bracket)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise CalibrationError(f"{where}: need 0 < low < high, got {bracket!r}")
    return lo, hi


def _with_speed(model: BladeModel, rotor_speed_rad_s: float | None) -> BladeModel:
    if rotor_speed_rad_s is None:
        return model
    return model.with_rotor_speed(rotor_speed_rad_s)


def scaled_model(
    model: BladeModel, field: str, factor: float, segments: Sequence[int] | None = None
) -> BladeModel:
    """A copy of ``model`` with ``field`` of the chosen segments multiplied by ``factor``.

    Parameters
    ----------
    field : str
        One of :data:`STIFFNESS_FIELDS`.
    factor : float
        Multiplier (-), > 0.
    segments : sequence of int or None
        Segment indices; None for all.
    """
    _check_field(field)
    chosen = _check_segments(model, segments)
    if not (math.isfinite(factor) and factor > 0.0):
        raise CalibrationError(f"factor must be finite and > 0, got {factor!r}")
    new: list[BladeSegment] = list(model.segments)
    for i in chosen:
        seg = new[i]
        new[i] = dataclasses.replace(seg, **{field: getattr(seg, field) * factor})
    return model.with_changes(segments=tuple(new))


def find_mode(modes: Sequence[Mode], label: str) -> Mode:
    """The mode labelled ``label`` in ``modes``; CalibrationError listing the labels if none."""
    for mode in modes:
        if mode.label == label:
            return mode
    raise CalibrationError(
        f"no mode labelled {label!r}; the modes computed are "
        f"{[f'{m.label} {m.frequency_hz:.4g} Hz' for m in modes]}"
    )


def modes_for_calibration(
    model: BladeModel, *, n_modes: int | None = 16, include_damping: bool = False
) -> list[Mode]:
    """:func:`~solver.modes.compute_modes` at the model's own rotor speed.

    Without damping the structural-damping table is dropped before the system is built: the
    result is the same (compute_modes builds the undamped model anyway) and the modal damping
    matrix, an extra eigen-solve of the bare blade, is not formed.
    """
    if not include_damping:
        model = model.with_changes(damping=StructuralDamping())
    return compute_modes(model, None, n_modes, include_damping=include_damping)


def mode_frequency_hz(
    model: BladeModel, label: str, *, n_modes: int | None = 16, include_damping: bool = False
) -> float:
    """Frequency (Hz) of the mode labelled ``label`` at the model's own rotor speed."""
    modes = modes_for_calibration(model, n_modes=n_modes, include_damping=include_damping)
    return find_mode(modes, label).frequency_hz


def _target_hz(
    target_hz: float | None, target_per_rev: float | None, omega: float, where: str
) -> float:
    if (target_hz is None) == (target_per_rev is None):
        raise CalibrationError(f"{where}: give exactly one of target_hz and target_per_rev")
    if target_per_rev is not None:
        if omega <= 0.0:
            raise CalibrationError(
                f"{where}: a per-rev target needs a rotor speed > 0 (the model's is {omega} rad/s)"
            )
        value = float(target_per_rev) * omega / (2.0 * math.pi)
    else:
        value = float(target_hz)  # type: ignore[arg-type]
    if not (math.isfinite(value) and value > 0.0):
        raise CalibrationError(f"{where}: the target frequency must be finite and > 0")
    return value


# ------------------------------------------------------------------------------ single target
def calibrate_stiffness(
    model: BladeModel,
    *,
    mode_label: str,
    target_hz: float | None = None,
    target_per_rev: float | None = None,
    field: str = "ei_lag_nm2",
    segments: Sequence[int] | None = None,
    rotor_speed_rad_s: float | None = None,
    bracket: tuple[float, float] = (0.2, 5.0),
    n_modes: int | None = 16,
    include_damping: bool = False,
    rtol: float = 1e-10,
    progress: Callable[[int, float, float], None] | None = None,
) -> CalibrationResult:
    """Scale one stiffness so that the mode ``mode_label`` lands on a target frequency.

    Finds ``s`` in ``bracket`` with ``f_label(model with field *= s on segments) = target`` by
    Brent's method on ``log s``.

    Parameters
    ----------
    model : BladeModel
        Starting model; it is not changed.
    mode_label : str
        Label of the mode as given by :func:`solver.modes.compute_modes` (``"1L"``, ``"2F"``,
        ``"1T"``, ``"A"``, ...).
    target_hz, target_per_rev : float
        The target, in Hz or per rev (frequency / rotor speed); give exactly one.
    field : str
        Stiffness field of :class:`~solver.params.BladeSegment` to scale (N m^2 or N).
    segments : sequence of int or None
        Indices of the segments whose field is scaled (the others keep theirs); None for all.
    rotor_speed_rad_s : float or None
        Rotor speed (rad/s) of the modal analysis; None keeps the model's. The returned model
        carries this speed.
    bracket : (float, float)
        Range of the scale factor searched (-), 0 < low < high.
    n_modes : int or None
        Number of lowest modes computed (None for all); the label must be among them.
    include_damping : bool
        Keep structural, absorber and hinge damping in the modal analysis.
    rtol : float
        Relative tolerance on the scale factor (the frequency is then met to about rtol / 2).
    progress : callable, optional
        ``progress(evaluations, scale, frequency_hz)`` after every modal analysis.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        Unknown field or segment, no mode with that label, or a target outside the frequencies
        reached at the bracket ends (the message gives them).
    """
    _check_field(field)
    chosen = _check_segments(model, segments)
    lo, hi = _check_bracket(bracket, "bracket")
    model = _with_speed(model, rotor_speed_rad_s)
    omega = model.rotor.rotor_speed_rad_s
    goal = _target_hz(target_hz, target_per_rev, omega, "calibrate_stiffness")

    evaluations = [0]

    def frequency(log_s: float) -> float:
        trial = scaled_model(model, field, math.exp(log_s), chosen)
        f = mode_frequency_hz(trial, mode_label, n_modes=n_modes, include_damping=include_damping)
        evaluations[0] += 1
        if progress is not None:
            progress(evaluations[0], math.exp(log_s), f)
        return f

    f_lo, f_hi = frequency(math.log(lo)), frequency(math.log(hi))
    if not (min(f_lo, f_hi) <= goal <= max(f_lo, f_hi)):
        per_rev = (2.0 * math.pi / omega) if omega > 0.0 else None

        def show(f: float) -> str:
            return f"{f:.6g} Hz" + (f" ({f * per_rev:.4g}/rev)" if per_rev else "")

        raise CalibrationError(
            f"target {show(goal)} for mode {mode_label} is not bracketed: scaling {field} of "
            f"segments {list(chosen)} by {lo:g} gives {show(f_lo)} and by {hi:g} gives "
            f"{show(f_hi)}; widen the bracket or change the target"
        )
    log_s, info = scipy.optimize.brentq(
        lambda ls: frequency(ls) - goal,
        math.log(lo),
        math.log(hi),
        xtol=1e-14,
        rtol=max(rtol, 4.0 * np.finfo(float).eps),
        full_output=True,
    )
    scale = math.exp(log_s)
    calibrated = scaled_model(model, field, scale, chosen)
    f = mode_frequency_hz(calibrated, mode_label, n_modes=n_modes, include_damping=include_damping)
    return CalibrationResult(
        model=calibrated,
        scale=scale,
        frequency_hz=f,
        per_rev=(2.0 * math.pi * f / omega) if omega > 0.0 else None,
        iterations=int(info.iterations),
    )


# ------------------------------------------------------------------------------ many targets
def calibrate_stiffnesses(
    model: BladeModel,
    *,
    targets: Sequence[FrequencyTarget],
    variables: Sequence[StiffnessVariable],
    rotor_speed_rad_s: float | None = None,
    n_modes: int | None = 16,
    include_damping: bool = False,
    xtol: float = 1e-12,
) -> MultiCalibrationResult:
    """Scale several stiffnesses at once so that several modes land on their targets.

    Minimises ``sum_k (w_k (f_k(s) - f_k*) / f_k*)^2`` over the factors ``s`` (one per
    variable; variables act multiplicatively, so two variables on the same field and segment
    multiply) with :func:`scipy.optimize.least_squares` (trust-region reflective, bounds from
    each variable, unknowns ``log s``, forward-difference Jacobian with a step of 1e-5 in
    ``log s``: a smaller step amplifies the round-off noise of the equilibrium and eigen solves,
    which stalled the fit at 1e-4 errors with 1e-7). With as many independent
    variables as targets the minimum is a root and the targets are met; with fewer, check
    ``relative_errors``.

    Parameters
    ----------
    model : BladeModel
        Starting model (factors 1 at the start).
    targets : sequence of FrequencyTarget
        Mode labels and target frequencies (each label at most once).
    variables : sequence of StiffnessVariable
        The unknown factors.
    rotor_speed_rad_s : float or None
        Rotor speed (rad/s); None keeps the model's.
    n_modes, include_damping :
        As in :func:`calibrate_stiffness`.
    xtol : float
        Tolerance on the change of ``log s`` (-).

    Returns
    -------
    MultiCalibrationResult
    """
    if not targets:
        raise CalibrationError("targets: give at least one FrequencyTarget")
    if not variables:
        raise CalibrationError("variables: give at least one StiffnessVariable")
    labels = [t.label for t in targets]
    if len(set(labels)) != len(labels):
        raise CalibrationError(f"targets: repeated mode labels in {labels}")
    model = _with_speed(model, rotor_speed_rad_s)
    omega = model.rotor.rotor_speed_rad_s
    goals = np.array([_target_hz(t.hz, t.per_rev, omega, f"targets[{t.label}]") for t in targets])
    weights = np.array([float(t.weight) for t in targets])
    groups = []
    lower, upper = [], []
    for k, v in enumerate(variables):
        _check_field(v.field)
        groups.append(_check_segments(model, v.segments))
        lo, hi = _check_bracket(v.bounds, f"variables[{k}].bounds")
        lower.append(math.log(lo))
        upper.append(math.log(hi))
    x0 = np.clip(np.zeros(len(variables)), lower, upper)
    evaluations = 0

    def build(log_s: np.ndarray) -> BladeModel:
        trial = model
        for v, chosen, ls in zip(variables, groups, log_s, strict=True):
            trial = scaled_model(trial, v.field, math.exp(float(ls)), chosen)
        return trial

    def frequencies(trial: BladeModel) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        modes = modes_for_calibration(trial, n_modes=n_modes, include_damping=include_damping)
        return np.array([find_mode(modes, label).frequency_hz for label in labels])

    def residual(log_s: np.ndarray) -> np.ndarray:
        return weights * (frequencies(build(log_s)) - goals) / goals

    solution = scipy.optimize.least_squares(
        residual,
        x0,
        bounds=(lower, upper),
        method="trf",
        x_scale=1.0,
        xtol=xtol,
        ftol=1e-15,
        gtol=1e-15,
        diff_step=1e-5,
    )
    calibrated = build(solution.x)
    achieved = frequencies(calibrated)
    return MultiCalibrationResult(
        model=calibrated,
        scales=tuple(math.exp(float(x)) for x in solution.x),
        frequencies_hz=dict(zip(labels, (float(f) for f in achieved), strict=True)),
        relative_errors=dict(
            zip(labels, (float(e) for e in (achieved - goals) / goals), strict=True)
        ),
        evaluations=evaluations,
    )


def per_rev_table(
    model: BladeModel,
    labels: Sequence[str],
    *,
    rotor_speed_rad_s: float | None = None,
    n_modes: int | None = 16,
    include_damping: bool = False,
) -> dict[str, float]:
    """Frequency / rotor speed (-) of the modes ``labels`` of ``model``, by label."""
    model = _with_speed(model, rotor_speed_rad_s)
    omega = model.rotor.rotor_speed_rad_s
    if omega <= 0.0:
        raise ParameterError("per_rev_table needs a rotor speed > 0")
    modes = modes_for_calibration(model, n_modes=n_modes, include_damping=include_damping)
    return {label: 2.0 * math.pi * find_mode(modes, label).frequency_hz / omega for label in labels}
