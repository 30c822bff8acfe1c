"""Section coefficients from a C81 table: bilinear in angle of attack and Mach, over +-180 deg.

``cl, cd, cm = f(alpha, M)`` with the angle wrapped into [-180, 180) deg (a table must cover
the whole circle, so reverse flow on the retreating side is in the table), bilinear between
the four neighbouring entries and the Mach number held at the table's first and last column
outside them. The derivatives ``df/dalpha`` (1/rad) and ``df/dM`` are those of the same
bilinear interpolant (piecewise constant in alpha), which the Newton tangents of the aero term
will use. Angles in rad here; the table's degrees stay inside.

`load_airfoil("naca0012")` gives the shipped table (``solver/aero/tables``); a path loads
any C81 file.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from numpy.typing import NDArray

from solver._jit import JIT
from solver.aero.c81 import COEFFICIENTS, C81Table, CoefficientTable, read_c81

FloatArray = NDArray[np.float64]

TABLE_DIR = Path(__file__).resolve().parent / "tables"
PERIODIC_TOLERANCE = 1e-3
"""How far the entries at -180 and +180 deg may differ (-): they are the same angle."""


@numba.njit(inline="always", **JIT)
def _bracket(alpha_deg_grid, mach_grid, alpha_rad, mach):  # pragma: no cover - numba
    """Where ``alpha_rad``, ``mach`` fall in the grids: ``(i, ta, j, j1, tm, inside)``, the
    angle interval and its fraction, the Mach columns and fraction, and whether the Mach
    number is inside the grid (else held at an end: no Mach derivative)."""
    a = math.degrees(alpha_rad)
    a = (a + 180.0) % 360.0 - 180.0
    n_a, n_m = alpha_deg_grid.shape[0], mach_grid.shape[0]
    i = min(max(int(np.searchsorted(alpha_deg_grid, a, side="right")) - 1, 0), n_a - 2)
    ta = (a - alpha_deg_grid[i]) / (alpha_deg_grid[i + 1] - alpha_deg_grid[i])
    if n_m == 1 or mach <= mach_grid[0]:
        j, tm, inside = 0, 0.0, False
    elif mach >= mach_grid[n_m - 1]:
        j, tm, inside = n_m - 2, 1.0, False
    else:
        j = min(max(int(np.searchsorted(mach_grid, mach, side="right")) - 1, 0), n_m - 2)
        tm = (mach - mach_grid[j]) / (mach_grid[j + 1] - mach_grid[j])
        inside = True
    j1 = min(j + 1, n_m - 1)
    return i, ta, j, j1, tm, inside


@numba.njit(inline="always", **JIT)
def _bilinear(alpha_deg_grid, mach_grid, values, i, ta, j, j1, tm, inside):  # pragma: no cover
    """``(f, df/dalpha (1/rad), df/dM)`` of one table at the place `_bracket` found."""
    f00, f10 = values[i, j], values[i + 1, j]
    f01, f11 = values[i, j1], values[i + 1, j1]
    low = f00 + ta * (f10 - f00)
    high = f01 + ta * (f11 - f01)
    f = low + tm * (high - low)
    d_alpha_deg = ((1.0 - tm) * (f10 - f00) + tm * (f11 - f01)) / (
        alpha_deg_grid[i + 1] - alpha_deg_grid[i]
    )
    d_mach = (high - low) / (mach_grid[j1] - mach_grid[j]) if inside else 0.0
    return f, d_alpha_deg * (180.0 / math.pi), d_mach


@numba.njit(**JIT)
def _interpolate(alpha_deg_grid, mach_grid, values, alpha_rad, mach):  # pragma: no cover
    """``(f, df/dalpha (1/rad), df/dM)`` of one table at ``alpha_rad``, ``mach``."""
    i, ta, j, j1, tm, inside = _bracket(alpha_deg_grid, mach_grid, alpha_rad, mach)
    return _bilinear(alpha_deg_grid, mach_grid, values, i, ta, j, j1, tm, inside)


@numba.njit(**JIT)
def _interpolate_many(alpha_deg_grid, mach_grid, values, alpha_rad, mach, out):  # pragma: no cover
    """`_interpolate` at each (alpha_rad[k], mach[k]); out (3, n): f, df/dalpha, df/dM."""
    for k in range(alpha_rad.shape[0]):
        f, da, dm = _interpolate(alpha_deg_grid, mach_grid, values, alpha_rad[k], mach[k])
        out[0, k], out[1, k], out[2, k] = f, da, dm


@dataclass(frozen=True)
class Airfoil:
    """A section's C81 table, checked for the whole circle of angles and ready to interpolate.

    Attributes
    ----------
    name : str
    table : C81Table
    source : str
        Where it was read from.
    """

    name: str
    table: C81Table
    source: str = ""

    def __post_init__(self) -> None:
        for kind in COEFFICIENTS:
            t: CoefficientTable = getattr(self.table, kind)
            a = t.alpha_deg
            if a[0] > -180.0 + 1e-9 or a[-1] < 180.0 - 1e-9:
                raise ValueError(
                    f"{self.source or self.name}: the {kind} table spans {a[0]:g} to {a[-1]:g} "
                    "deg; it must cover -180 to 180 deg (reverse flow)"
                )
            jump = np.max(np.abs(t.values[0] - t.values[-1]))
            if jump > PERIODIC_TOLERANCE:
                raise ValueError(
                    f"{self.source or self.name}: the {kind} entries at -180 and 180 deg differ "
                    f"by up to {jump:.3g}; they are the same angle"
                )

    def _grid(self, kind: str) -> tuple[FloatArray, FloatArray, FloatArray]:
        t: CoefficientTable = getattr(self.table, kind)
        return t.alpha_deg, t.mach, t.values

    def coefficients(self, alpha_rad, mach) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(cl, cd, cm)`` at angles of attack ``alpha_rad`` (rad) and Mach numbers (-), each
        broadcast to a common shape."""
        values, _ = self.coefficients_and_derivatives(alpha_rad, mach)
        return values[0], values[1], values[2]

    def coefficients_and_derivatives(self, alpha_rad, mach) -> tuple[FloatArray, FloatArray]:
        """``(values, derivatives)``: values (3, ...) are cl, cd, cm; derivatives (3, 2, ...)
        their derivatives with respect to alpha (1/rad) and Mach (-) (module docstring)."""
        a, m = np.broadcast_arrays(
            np.asarray(alpha_rad, dtype=np.float64), np.asarray(mach, dtype=np.float64)
        )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(m))):
            raise ValueError("angle of attack and Mach number must be finite")
        if np.any(m < 0.0):
            raise ValueError("Mach number must be >= 0")
        flat_a = np.ascontiguousarray(a).ravel()
        flat_m = np.ascontiguousarray(m).ravel()
        values = np.empty((3, *a.shape))
        derivatives = np.empty((3, 2, *a.shape))
        out = np.empty((3, flat_a.size))
        for c, kind in enumerate(COEFFICIENTS):
            _interpolate_many(*self._grid(kind), flat_a, flat_m, out)
            values[c] = out[0].reshape(a.shape)
            derivatives[c, 0] = out[1].reshape(a.shape)
            derivatives[c, 1] = out[2].reshape(a.shape)
        return values, derivatives


def airfoil_path(name_or_path: str | Path) -> Path:
    """A shipped table's path by name (``naca0012``), or the given path to a C81 file."""
    candidate = Path(name_or_path)
    if candidate.suffix.lower() == ".c81" or candidate.exists():
        return candidate
    path = TABLE_DIR / f"{name_or_path}.c81"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in TABLE_DIR.glob("*.c81")))
        raise ValueError(f"unknown airfoil table {str(name_or_path)!r}; shipped: {known}")
    return path


def load_airfoil(name_or_path: str | Path = "naca0012") -> Airfoil:
    """The `Airfoil` of a shipped table name or a C81 file path (errors name the line); a
    file read before and unchanged since is not read again."""
    path = airfoil_path(name_or_path)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        stamp = -1  # read_c81 says why
    return _load(str(path), stamp)


@functools.lru_cache(maxsize=32)
def _load(path: str, stamp: int) -> Airfoil:
    table = read_c81(path)
    return Airfoil(table.name, table, source=path)
