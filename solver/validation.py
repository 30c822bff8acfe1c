"""Checks of values at the boundary (presets, command options, inputs), in one place.

Each check returns the value (as float or int) or raises an error whose message names the
field, says what is wanted and shows what was given: ``"mass_kg: must be > 0, got -1.0"``.
The error type is the caller's: `ParameterError` (presets, options) by default, or any
``error(name, value, reason)`` factory (`solver.simulation.InputError` for step inputs).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Integral, Real

ErrorFactory = Callable[[str, object, str], Exception]


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type or out of range; the message names it."""


def parameter_error(name: str, value: object, reason: str) -> Exception:
    """The default error: ``ParameterError("name: reason, got value")``."""
    return ParameterError(f"{name}: {reason}, got {value!r}")


def require(condition: bool, name: str, message: str) -> None:
    """Raise ``ParameterError("name: message")`` unless ``condition``."""
    if not condition:
        raise ParameterError(f"{name}: {message}")


def check_real(
    value: object,
    name: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: bool = False,
    error: ErrorFactory = parameter_error,
) -> float:
    """``value`` as a float when it is a finite real number (not a bool) within
    ``[minimum, maximum]`` (``(minimum, ...`` with ``exclusive_minimum``)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise error(name, value, "must be a finite number")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        raise error(name, value, "must be a finite number") from None
    if not math.isfinite(v):
        raise error(name, value, "must be a finite number")
    if minimum is not None:
        if exclusive_minimum and not v > minimum:
            raise error(name, value, f"must be > {minimum:.6g}")
        if not v >= minimum:
            raise error(name, value, f"must be >= {minimum:.6g}")
    if maximum is not None and not v <= maximum:
        raise error(name, value, f"must be <= {maximum:.6g}")
    return v


def check_positive(value: object, name: str, error: ErrorFactory = parameter_error) -> float:
    """A finite number > 0."""
    return check_real(value, name, minimum=0.0, exclusive_minimum=True, error=error)


def check_non_negative(value: object, name: str, error: ErrorFactory = parameter_error) -> float:
    """A finite number >= 0."""
    return check_real(value, name, minimum=0.0, error=error)


def check_integer(
    value: object,
    name: str,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    error: ErrorFactory = parameter_error,
) -> int:
    """``value`` as an int when it is an integer (not a bool) within ``[minimum, maximum]``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise error(name, value, "must be an integer")
    v = int(value)
    if minimum is not None and v < minimum:
        raise error(name, value, f"must be an integer >= {minimum}")
    if maximum is not None and v > maximum:
        raise error(name, value, f"must be an integer <= {maximum}")
    return v
