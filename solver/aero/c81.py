"""C81 airfoil tables: the rotorcraft format for lift, drag and moment against angle and Mach.

Layout (fixed columns; every number a 7-character field, so neighbours may touch, as in
``-0.0123-0.0456``):

    line 1          name (columns 1-30), then six 2-column integers: the numbers of Mach
                    values and of angles of the lift table, then of the drag, then of the
                    moment table (``A30, 6I2``)
    per table       the Mach numbers: 7 blank columns, then up to 9 fields a line, continued
                    on further lines the same way (``7X, 9F7.0``);
    (lift, drag,    then one row per angle of attack (deg): the angle in columns 1-7, the
     moment)        coefficients at each Mach number, 9 to a line, continued on lines that
                    start with 7 blank columns (``10F7.0 / (7X, 9F7.0)``).

Angles in degrees at this edge (the C81 convention); `solver.aero.airfoil` converts to rad.
Coefficients: lift and drag on the chord, moment about the quarter chord, nose up positive.
A malformed file raises :class:`C81FormatError` naming the line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

FIELD_WIDTH = 7
"""Columns of every number."""
PER_LINE = 9
"""Coefficients (or Mach numbers) on a line after the 7 leading columns."""
COEFFICIENTS = ("cl", "cd", "cm")
"""The three tables, in the order of the file."""


class C81FormatError(ValueError):
    """A C81 file does not follow the layout; the message names the line (1-based)."""

    def __init__(self, line: int, message: str, source: str = "") -> None:
        self.line = line
        where = f"{source}: " if source else ""
        super().__init__(f"{where}line {line}: {message}")


@dataclass(frozen=True)
class CoefficientTable:
    """One coefficient against angle of attack (deg, ascending) and Mach (ascending).

    Attributes
    ----------
    alpha_deg : ndarray (n_alpha,)
    mach : ndarray (n_mach,)
    values : ndarray (n_alpha, n_mach)
    """

    alpha_deg: FloatArray
    mach: FloatArray
    values: FloatArray

    def __post_init__(self) -> None:
        a, m, v = (
            np.asarray(x, dtype=np.float64) for x in (self.alpha_deg, self.mach, self.values)
        )
        if a.ndim != 1 or m.ndim != 1 or v.shape != (a.size, m.size):
            raise ValueError(
                f"values must have shape (n_alpha, n_mach) = ({a.size}, {m.size}), got {v.shape}"
            )
        if a.size < 2 or m.size < 1:
            raise ValueError("a table needs at least two angles and one Mach number")
        if not (np.all(np.diff(a) > 0) and np.all(np.diff(m) > 0)):
            raise ValueError("angles and Mach numbers must be strictly ascending")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(m)) and np.all(np.isfinite(v))):
            raise ValueError("a table must hold finite numbers only")
        object.__setattr__(self, "alpha_deg", a)
        object.__setattr__(self, "mach", m)
        object.__setattr__(self, "values", v)


@dataclass(frozen=True)
class C81Table:
    """An airfoil's lift, drag and moment tables (`CoefficientTable`, each its own grid)."""

    name: str
    cl: CoefficientTable
    cd: CoefficientTable
    cm: CoefficientTable
    comments: tuple[str, ...] = field(default=())
    """Lines after the tables (provenance); written back as they are."""


# ----------------------------------------------------------------------------- reading
def read_c81(path: str | Path) -> C81Table:
    """Read a C81 file (see the module docstring); errors name the file and the line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise C81FormatError(0, f"cannot read: {error.strerror}", str(path)) from None
    return parse_c81(text, source=str(path))


def parse_c81(text: str, source: str = "") -> C81Table:
    """The table of a C81 file's ``text``; ``source`` names it in error messages."""
    lines = text.splitlines()
    if not lines:
        raise C81FormatError(1, "empty file: expected the header line", source)
    name, counts = _parse_header(lines[0], source)
    position = 1
    tables = []
    for kind, (n_mach, n_alpha) in zip(COEFFICIENTS, counts, strict=True):
        table, position = _parse_table(lines, position, n_mach, n_alpha, kind, source)
        tables.append(table)
    comments = tuple(line for line in lines[position:] if line.strip())
    return C81Table(name, tables[0], tables[1], tables[2], comments)


def _parse_header(line: str, source: str) -> tuple[str, list[tuple[int, int]]]:
    """Name and ``[(n_mach, n_alpha)]`` of the lift, drag and moment tables. The six counts
    are 2-column fields; six numbers separated by blanks are accepted too."""
    name, rest = line[:30].rstrip(), line[30:]
    words = rest.split()
    values: list[int] = []
    try:
        if len(words) == 6:
            values = [int(w) for w in words]
        else:
            values = [int(rest[2 * k : 2 * k + 2]) for k in range(6)]
    except ValueError:
        values = []
    if len(values) != 6 or any(v < 1 for v in values):
        raise C81FormatError(
            1,
            "the header must be the name (30 columns) and six 2-column counts (Mach values and "
            f"angles of the lift, drag and moment tables, each >= 1), got {rest!r}",
            source,
        )
    return name, [(values[0], values[1]), (values[2], values[3]), (values[4], values[5])]


def _fields(line: str, start: int, count: int, where: int, what: str, source: str) -> list[float]:
    """``count`` 7-column numbers of ``line`` from column ``start`` (0-based)."""
    out = []
    for k in range(count):
        a = start + FIELD_WIDTH * k
        chunk = line[a : a + FIELD_WIDTH]
        try:
            value = float(chunk)
        except ValueError:
            columns = f"columns {a + 1}-{a + FIELD_WIDTH}"
            raise C81FormatError(
                where, f"{what}: expected a number in {columns}, got {chunk!r}", source
            ) from None
        if not math.isfinite(value):
            raise C81FormatError(where, f"{what}: {chunk.strip()} is not finite", source)
        out.append(value)
    return out


def _values(
    lines: list[str], position: int, count: int, what: str, source: str
) -> tuple[list[float], int]:
    """``count`` numbers from column 8 of the line at ``position`` on, 9 a line; the lines
    after the first continue it and start with 7 blank columns. Returns the values and the
    position of the next line."""
    values: list[float] = []
    first = True
    while len(values) < count:
        if position >= len(lines):
            missing = count - len(values)
            raise C81FormatError(
                position + 1, f"{what}: the file ends, {missing} values missing", source
            )
        line = lines[position]
        if not first and line[:FIELD_WIDTH].strip():
            raise C81FormatError(
                position + 1,
                f"{what}: expected a continuation line (7 blank columns), got {line[:20]!r}",
                source,
            )
        take = min(PER_LINE, count - len(values))
        values.extend(_fields(line, FIELD_WIDTH, take, position + 1, what, source))
        position += 1
        first = False
    return values, position


def _parse_table(
    lines: list[str], position: int, n_mach: int, n_alpha: int, kind: str, source: str
) -> tuple[CoefficientTable, int]:
    start = position + 1
    mach, position = _values(lines, position, n_mach, f"{kind} Mach numbers", source)
    alpha = np.empty(n_alpha)
    values = np.empty((n_alpha, n_mach))
    for i in range(n_alpha):
        if position >= len(lines):
            raise C81FormatError(
                position + 1, f"{kind} table: the file ends after {i} of {n_alpha} rows", source
            )
        alpha[i] = _fields(lines[position], 0, 1, position + 1, f"{kind} angle", source)[0]
        row, position = _values(lines, position, n_mach, f"{kind} row {i + 1}", source)
        values[i] = row
    try:
        table = CoefficientTable(alpha, np.asarray(mach), values)
    except ValueError as error:
        raise C81FormatError(
            start, f"{kind} table (lines {start}-{position}): {error}", source
        ) from None
    return table, position


# ----------------------------------------------------------------------------- writing
def _number(value: float, decimals: int) -> str:
    text = f"{value:{FIELD_WIDTH}.{decimals}f}"
    if len(text) > FIELD_WIDTH:
        raise ValueError(f"{value!r} does not fit a {FIELD_WIDTH}-column C81 field")
    return text


def _lines_of(first: str, values: list[str]) -> list[str]:
    """``first`` (7 columns) and the values, 9 a line, continuation lines indented 7."""
    out = []
    for k in range(0, max(len(values), 1), PER_LINE):
        lead = first if k == 0 else " " * FIELD_WIDTH
        out.append(lead + "".join(values[k : k + PER_LINE]))
    return out


def format_c81(table: C81Table, decimals: int = 4) -> str:
    """The C81 text of ``table``: coefficients with ``decimals`` decimals, angles with 2 and
    Mach numbers with 3 (7 columns each; a value that does not fit raises ValueError)."""
    counts = []
    for kind in COEFFICIENTS:
        t: CoefficientTable = getattr(table, kind)
        counts += [t.mach.size, t.alpha_deg.size]
    if any(c > 99 for c in counts):
        raise ValueError(f"C81 counts are 2 columns wide (at most 99), got {counts}")
    lines = [f"{table.name[:30]:<30}" + "".join(f"{c:2d}" for c in counts)]
    for kind in COEFFICIENTS:
        t = getattr(table, kind)
        lines += _lines_of(" " * FIELD_WIDTH, [_number(m, 3) for m in t.mach])
        for alpha, row in zip(t.alpha_deg, t.values, strict=True):
            lines += _lines_of(_number(alpha, 2), [_number(v, decimals) for v in row])
    lines += list(table.comments)
    return "\n".join(lines) + "\n"


def write_c81(table: C81Table, path: str | Path, decimals: int = 4) -> None:
    """Write ``table`` as a C81 file (`format_c81`)."""
    Path(path).write_text(format_c81(table, decimals))
