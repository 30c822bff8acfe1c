"""The registry's types: a figure or table is a compute (plain data), a plot and the numbers
the paper states, each compared with ours (`Claim`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from solver.reproduce.runs import Runs

RESOLUTIONS = ("coarse", "paper")
"""``coarse``: the fewest points that show each curve's shape and its stated numbers (3-7 per
sweep, `--all` in a few minutes on 2 cores); ``paper``: grids about as dense as a published
curve (10-25 points per sweep, shake histories twice as long)."""

Data = dict[str, Any]


@dataclass(frozen=True)
class Claim:
    """A number the paper states, and ours.

    ``paper`` is the paper's words; ``paper_value`` the number they mean (in ``unit``),
    ``accept`` the interval ours must fall in to agree (the tolerance, stated in
    ``tolerance``), ``ours`` reads our number from the figure's data, ``reason`` says why
    they differ (shown when ours is outside ``accept``; a source in docs/ or tests/)."""

    quantity: str
    paper: str
    paper_value: float
    unit: str
    accept: tuple[float, float]
    tolerance: str
    ours: Callable[[Data], float]
    reason: str = ""
    scale: float = 1.0
    """Shown values are ``value * scale`` (e.g. 100 for per cent); accept is unscaled."""
    paper_from: Callable[[Data], float] | None = None
    """For a formula the paper states: its value from our data (``paper_value`` unused)."""
    rtol: float | None = None
    """With ``paper_from``: agree within this relative tolerance (``accept`` unused)."""

    def evaluate(self, data: Data) -> dict[str, Any]:
        """The report row: paper, ours, difference (ours - paper), agreement, reason."""
        value = float(self.ours(data))
        paper = self.paper_value
        low, high = self.accept
        if self.paper_from is not None:
            paper = float(self.paper_from(data))
            if self.rtol is not None:
                low, high = sorted((paper * (1.0 - self.rtol), paper * (1.0 + self.rtol)))
        agrees = math.isfinite(value) and low <= value <= high
        return {
            "quantity": self.quantity,
            "paper": self.paper,
            "paper_value": paper * self.scale,
            "ours": value * self.scale,
            "difference": (value - paper) * self.scale,
            "unit": self.unit,
            "tolerance": self.tolerance,
            "agrees": agrees,
            "reason": "" if agrees else self.reason,
        }


@dataclass(frozen=True)
class Figure:
    """One of the paper's figures (or tables: then ``plot`` draws the table as an image)."""

    title: str
    compute: Callable[[Runs, str], Data] | None
    plot: Callable[[Data, Any], None] | None
    claims: tuple[Claim, ...] = ()
    not_done: str = ""
    """Why it is not reproduced (compute is None then)."""
    notes: tuple[str, ...] = field(default=())


def axes(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (6.4, 4.2)) -> Any:
    """A matplotlib (figure, axes array) on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(nrows, ncols, figsize=(size[0] * ncols, size[1] * nrows), squeeze=False)
    return fig, ax


def save(fig: Any, path: Any) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def good(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows without an error that, for a trim, converged."""
    return [r for r in rows if not r.get("error") and r.get("converged", True) is not False]


def failures(rows: list[dict[str, Any]], field: str) -> list[str]:
    """``"field=value: why"`` for every row `good` drops."""
    out = []
    for r in rows:
        if r.get("error"):
            out.append(f"{field}={r.get(field)}: {r['error']}")
        elif r.get("converged") is False:
            out.append(f"{field}={r.get(field)}: did not trim ({r.get('message', '')})")
    return out
