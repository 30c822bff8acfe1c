"""Wind-tunnel trim (paper Sec. II-F, Eq. 16-19): controls to thrust and tip-path-plane targets.

The controls ``x = (theta_0, theta_1c, theta_1s)`` (rad) are updated after every revolution,

    x_n = x_{n-1} + J^-1 (y - y_{n-1}),                                         (Eq. 16)

towards the targets ``y = (C_T, beta_1c, beta_1s)`` (-, rad, rad) from the values ``y_{n-1}``
measured over the last revolution, with the approximate Jacobian of Eq. 17 in closed form
("the precision of the Jacobian matrix only influences the number of iterations"):

- thrust (Eq. 18-19): ``dC_T/dtheta_0 = (sigma a / 6)(1 + 3 mu^2 / 2)``, ``dC_T/dtheta_1c = 0``,
  ``dC_T/dtheta_1s = sigma a mu / 4`` (no inflow feedback: a revolution's measurement sees
  the thrust before the inflow has caught up, `solver.flight.jacobian_for`);
- tip-path plane, from the flapping of a blade with flap frequency ``nu_beta`` (per rev) and
  Lock number ``gamma``: ``beta'' + (gamma / 8) beta' + nu^2 beta = (gamma / 8) theta`` driven
  at 1/rev lags the pitch by ``90 deg - delta``, ``tan(delta) = 8 (nu^2 - 1) / gamma``, with the
  gain ``g = cos(delta)``, so ``[dbeta_1c, dbeta_1s] = g [[sin delta, -cos delta], [cos delta,
  sin delta]] [dtheta_1c, dtheta_1s]`` (the articulated rotor's ``beta_1c = -theta_1s``,
  ``beta_1s = theta_1c`` at nu_beta = 1; Johnson, Helicopter Theory, Sec. 5.22); the
  collective acts in forward flight like ``theta_1s = (8 / 3) mu theta_0`` (the 1/rev flap
  moment of a collective on the advancing side).

`trim` runs the loop on any ``measure(x) -> y`` (one revolution of the rotor at controls x,
the simulation's business) and reports convergence (``|C_T - target| <= 1e-5`` and both tilts
within 0.01 deg, and, when a ``settled()`` test is given, the response periodic: a trimmed
revolution that is not yet settled is flown again at the same controls) or its history when
it does not converge; it never raises for a target out of reach.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from solver.validation import check_integer, check_positive, check_real

FloatArray = NDArray[np.float64]

THRUST_TOLERANCE = 1e-5
"""Converged when the thrust coefficient is within this of its target (-)."""
TILT_TOLERANCE_RAD = math.radians(0.01)
"""... and both tip-path-plane tilts within 0.01 deg of theirs."""
MAX_CONTROL_STEP_RAD = math.radians(2.0)
"""Largest change of any control in one update (rad): the Jacobian is approximate."""
OUT_OF_REACH_REVOLUTIONS = 3
"""A target is out of reach when Eq. 16 pushes a control past its limit this many revolutions
in a row (the trim then stops, `out_of_reach`)."""
CONTROL_NAMES = ("collective", "lateral cyclic", "longitudinal cyclic")


@dataclass(frozen=True)
class TrimTargets:
    """``C_T`` (-) and the tip-path-plane tilts ``beta_1c``, ``beta_1s`` (rad)."""

    thrust_coefficient: float
    beta_1c_rad: float = 0.0
    beta_1s_rad: float = 0.0

    def __post_init__(self) -> None:
        check_real(self.thrust_coefficient, "thrust_coefficient", minimum=0.0, maximum=0.05)
        for name in ("beta_1c_rad", "beta_1s_rad"):
            check_real(getattr(self, name), name, minimum=-0.2, maximum=0.2)

    def vector(self) -> FloatArray:
        return np.array([self.thrust_coefficient, self.beta_1c_rad, self.beta_1s_rad])


def approximate_jacobian(
    advance_ratio: float,
    solidity: float,
    lift_slope: float = 2.0 * math.pi,
    flap_frequency_per_rev: float = 1.0,
    lock_number: float = 8.0,
) -> FloatArray:
    """J = d(C_T, beta_1c, beta_1s) / d(theta_0, theta_1c, theta_1s) (3, 3) (module
    docstring): ``mu`` (-), ``sigma`` (-), ``a`` (1/rad), ``nu_beta`` (per rev), ``gamma``."""
    mu = check_real(advance_ratio, "advance_ratio", minimum=0.0, maximum=1.0)
    sigma = check_positive(solidity, "solidity")
    a = check_positive(lift_slope, "lift_slope")
    nu = check_positive(flap_frequency_per_rev, "flap_frequency_per_rev")
    gamma = check_positive(lock_number, "lock_number")
    J = np.zeros((3, 3))
    J[0] = (sigma * a / 6.0 * (1.0 + 1.5 * mu * mu), 0.0, sigma * a * mu / 4.0)
    delta = math.atan(8.0 * (nu * nu - 1.0) / gamma)
    gain, c, s = math.cos(delta), math.cos(delta), math.sin(delta)
    J[1:, 1:] = gain * np.array([[s, -c], [c, s]])
    J[1:, 0] = J[1:, 2] * (8.0 / 3.0) * mu
    return J


@dataclass(frozen=True)
class TrimStep:
    """One revolution of the trim: the controls flown (rad) and what was measured there."""

    controls_rad: tuple[float, float, float]
    measured: tuple[float, float, float]
    """C_T (-), beta_1c, beta_1s (rad)."""
    thrust_error: float
    tilt_error_rad: float


@dataclass(frozen=True)
class TrimResult:
    """The controls reached, whether they meet the targets, and every step on the way."""

    converged: bool
    controls_rad: tuple[float, float, float]
    measured: tuple[float, float, float]
    revolutions: int
    history: tuple[TrimStep, ...] = field(repr=False)
    message: str = ""


def trim(
    measure: Callable[[FloatArray], FloatArray],
    targets: TrimTargets,
    jacobian: FloatArray,
    initial_controls_rad: FloatArray,
    *,
    max_revolutions: int = 60,
    progress: Callable[[TrimStep], None] | None = None,
    settled: Callable[[], bool] | None = None,
    control_limits_rad: tuple[FloatArray, FloatArray] | None = None,
) -> TrimResult:
    """Eq. 16 on ``measure`` (one revolution at controls x (rad) -> y) from the initial
    controls, until the targets are met (`THRUST_TOLERANCE`, `TILT_TOLERANCE_RAD`) and
    ``settled()`` (if given) holds, or ``max_revolutions`` have been flown; each update is
    limited to `MAX_CONTROL_STEP_RAD` per control and the controls kept within
    ``control_limits_rad`` (low, high) if given. ``progress(step)`` after every revolution."""
    check_integer(max_revolutions, "max_revolutions", minimum=1)
    J = np.asarray(jacobian, dtype=np.float64)
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        raise ValueError(f"jacobian must be a finite (3, 3) matrix, got shape {J.shape}")
    J_inv = np.asarray(np.linalg.inv(J), dtype=np.float64)
    x = np.array(initial_controls_rad, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"initial controls must be finite, got {x}")
    if control_limits_rad is not None:
        x = np.clip(x, control_limits_rad[0], control_limits_rad[1])
    y_target = targets.vector()
    history: list[TrimStep] = []
    y = np.full(3, math.nan)
    dx = np.zeros(3)
    for revolution in range(1, max_revolutions + 1):
        y = np.asarray(measure(x.copy()), dtype=np.float64).reshape(3)
        error = y_target - y
        step = measured_step(x, y, y_target)
        history.append(step)
        if progress is not None:
            progress(step)
        if not np.all(np.isfinite(y)):
            return trim_result(False, x, y, history, "the measured response is not finite")
        on_target = is_on_target(step)
        if on_target and (settled is None or settled()):
            return trim_result(True, x, y, history, f"trimmed in {revolution} revolutions")
        if on_target:  # the controls are right; the response is still settling
            dx = np.zeros(3)
            continue
        x_new = control_update(x, error, J_inv, control_limits_rad)
        dx, x = x_new - x, x_new
    return unconverged(x - dx, y, history, control_limits_rad)


def measured_step(x: FloatArray, y: FloatArray, y_target: FloatArray) -> TrimStep:
    """The history entry of a revolution flown at x that measured y."""
    error = y_target - y
    return TrimStep(
        tuple(float(v) for v in x),  # type: ignore[arg-type]
        tuple(float(v) for v in y),  # type: ignore[arg-type]
        float(abs(error[0])),
        float(np.max(np.abs(error[1:]))),
    )


def is_on_target(
    step: TrimStep,
    thrust_tolerance: float = THRUST_TOLERANCE,
    tilt_tolerance_rad: float = TILT_TOLERANCE_RAD,
) -> bool:
    """C_T within ``thrust_tolerance`` and both tilts within ``tilt_tolerance_rad`` (by
    default `THRUST_TOLERANCE`, `TILT_TOLERANCE_RAD`)."""
    return step.thrust_error <= thrust_tolerance and step.tilt_error_rad <= tilt_tolerance_rad


def control_update(
    x: FloatArray,
    error: FloatArray,
    J_inv: FloatArray,
    limits: tuple[FloatArray, FloatArray] | None = None,
) -> FloatArray:
    """Eq. 16: ``x + J^-1 (y - y_n)``, the change limited to `MAX_CONTROL_STEP_RAD` per
    control, the result within ``limits`` (low, high) if given (rad)."""
    dx = J_inv @ error
    largest = float(np.max(np.abs(dx)))
    if largest > MAX_CONTROL_STEP_RAD:
        dx *= MAX_CONTROL_STEP_RAD / largest
    x = x + dx
    return x if limits is None else np.clip(x, limits[0], limits[1])


def limits_pushed(
    x: FloatArray, error: FloatArray, J_inv: FloatArray, limits: tuple[FloatArray, FloatArray]
) -> NDArray[np.bool_]:
    """Which controls sit at a limit (rad) that Eq. 16's full update would take them past."""
    wanted = x + J_inv @ error
    low, high = limits
    return ((x >= high) & (wanted > high)) | ((x <= low) & (wanted < low))


def out_of_reach(
    x: FloatArray, y: FloatArray, y_target: FloatArray, pushed: NDArray[np.bool_]
) -> str:
    """The message of a trim stopped at its limits: which target, which limit, what the rotor
    gives there (x, y, targets as in `trim`)."""
    limited = ", ".join(
        f"the {CONTROL_NAMES[i]} limit ({math.degrees(float(x[i])):.1f} deg)"
        for i in range(3)
        if pushed[i]
    )
    thrust_off = abs(y[0] - y_target[0]) > THRUST_TOLERANCE
    if pushed[0] or (thrust_off and not (pushed[1] or pushed[2])):
        return f"C_T {y_target[0]:g} is out of reach: at {limited} the rotor gives C_T {y[0]:.4f}"
    return (
        f"the tip-path-plane tilts (beta_1c {math.degrees(y_target[1]):g}, beta_1s "
        f"{math.degrees(y_target[2]):g} deg) are out of reach: at {limited} the rotor gives "
        f"beta_1c {math.degrees(y[1]):.2f}, beta_1s {math.degrees(y[2]):.2f} deg (C_T {y[0]:.4f})"
    )


def unconverged(
    x: FloatArray,
    y: FloatArray,
    history: list[TrimStep],
    limits: tuple[FloatArray, FloatArray] | None = None,
    thrust_tolerance: float = THRUST_TOLERANCE,
    tilt_tolerance_rad: float = TILT_TOLERANCE_RAD,
    cause: str = "",
) -> TrimResult:
    """The result of a trim that ran out of revolutions at controls x measuring y; ``cause``
    what kept its response from being periodic, if found (`solver.flight.unperiodic_cause`),
    which then replaces the guesses (more revolutions, a target out of reach)."""
    last, n = history[-1], len(history)
    if is_on_target(last, thrust_tolerance, tilt_tolerance_rad):
        why = cause or "allow more revolutions"
        message = f"on target after {n} revolutions, but the response is not yet periodic: {why}"
        return trim_result(False, x, y, history, message)
    off = (
        f"C_T off by {last.thrust_error:.2e} (tolerance {thrust_tolerance:.0e}), tilts off by "
        f"{math.degrees(last.tilt_error_rad):.3f} deg (tolerance "
        f"{math.degrees(tilt_tolerance_rad):.3g} deg)"
    )
    if cause:
        message = f"not trimmed after {n} revolutions ({off}): {cause}"
    else:
        message = (
            f"not trimmed after {n} revolutions: {off}; the target may be out of reach of the "
            "rotor" + _at_limits(x, limits)
        )
    return trim_result(False, x, y, history, message)


def _at_limits(x: FloatArray, limits: tuple[FloatArray, FloatArray] | None) -> str:
    if limits is None:
        return ""
    names = ("theta_0", "theta_1c", "theta_1s")
    at = [
        f"{names[i]} at its limit {math.degrees(float(x[i])):.1f} deg"
        for i in range(3)
        if x[i] <= limits[0][i] or x[i] >= limits[1][i]
    ]
    return f" ({', '.join(at)})" if at else ""


def trim_result(
    converged: bool, x: FloatArray, y: FloatArray, history: list[TrimStep], message: str
) -> TrimResult:
    """The `TrimResult` of a loop at controls x (rad) measuring y."""
    return TrimResult(
        converged=converged,
        controls_rad=(float(x[0]), float(x[1]), float(x[2])),
        measured=(float(y[0]), float(y[1]), float(y[2])),
        revolutions=len(history),
        history=tuple(history),
        message=message,
    )
