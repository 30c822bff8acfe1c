"""The numbers the README and docs state, read back for the tests that check them.

A test that computes a figure the text states reads it with `stated` and compares: a change
that moves the number fails until the text is updated, and a change of the text fails until
the test follows (the sentence must be found exactly once).

Each number of the README and docs is one of three kinds (issue 20). (a) A property of the
model or the code (a default, a constant, a tolerance, a computed result): a test reads it
with `stated`, best the test that already computes it, and compares it, exactly with the
code's constant, a result within a tolerance the test states and justifies (`Figure.holds`,
the spread across machines). (b) A measurement of one machine's speed or memory: stated as a
ratio, or with the machine and the benchmark that prints it named (benchmarks/README.md,
``rotor-sim bench``), and not checked. (c) History, what a former version did: short, marked
as such with the commit it refers to, or dropped. A number that no longer holds is fixed
from a run and then checked as (a).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"


class Figure(float):
    """A number as the text states it: its value and ``resolution``, half a unit of its last
    digit (3130.1: 0.05)."""

    resolution: float

    def __new__(cls, text: str) -> Figure:
        figure = super().__new__(cls, float(text))
        mantissa, _, exponent = text.lower().partition("e")
        decimals = len(mantissa.partition(".")[2])
        figure.resolution = 0.5 * 10.0 ** (int(exponent or 0) - decimals)
        return figure

    def holds(self, value: float, rel: float = 0.0, abs_tol: float = 0.0) -> bool:
        """``value`` rounds to this figure, within ``rel`` of itself and ``abs_tol`` besides
        (the spread of the computation across machines and repeated runs; ``abs_tol`` for a
        difference of computed values, whose error is that of its terms)."""
        return abs(value - self) <= self.resolution + rel * abs(value) + abs_tol


def stated(path: Path, pattern: str) -> tuple[Figure, ...]:
    """The numbers the groups of ``pattern`` capture in ``path`` (whitespace runs, line breaks
    included, read as one space; ``pattern`` is matched literally apart from its groups, each
    written ``(N)`` for a number)."""
    text = " ".join(path.read_text().split())
    parts = pattern.split("(N)")
    regex = r"(-?[0-9]+(?:\.[0-9]+)?(?:e-?[0-9]+)?)".join(re.escape(p) for p in parts)
    found = re.findall(regex, text)
    where = path.relative_to(ROOT)
    assert len(found) == 1, (
        f"{where}: {pattern!r} found {len(found)} times; update the test or the text"
    )
    groups = found[0] if isinstance(found[0], tuple) else (found[0],)
    return tuple(Figure(g) for g in groups)
