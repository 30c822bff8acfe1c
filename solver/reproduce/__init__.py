"""``rotor-sim reproduce``: the paper's figures and tables regenerated from the solver, and a
report setting every number the paper states beside ours.

`FIGURES` and `TABLES` map the paper's numbers to a `solver.reproduce.core.Figure`: a compute
that returns plain data (written as ``figNN.json`` / ``tableN.json``), a plot of that data
(``figNN.png`` / ``tableN.png``, matplotlib, the paper's axes and units) and the paper's
stated numbers (`solver.reproduce.core.Claim`). `reproduce` runs a selection into a directory
and writes ``report.md`` there. The modules: `solver.reproduce.intro` (Figs. 1-2),
`solver.reproduce.section3` (Table 2, Figs. 8-16), `solver.reproduce.section4` (Table 4,
Figs. 18-34); the runs: `solver.reproduce.runs`. docs/reproduce.md says what each figure is.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from solver.params import ParameterError
from solver.reproduce import intro, section3, section4
from solver.reproduce.core import RESOLUTIONS, Claim, Figure
from solver.reproduce.runs import Progress, Runs

__all__ = ["FIGURES", "RESOLUTIONS", "TABLES", "Claim", "Figure", "reproduce", "selection"]

FIGURES: dict[int, Figure] = dict(
    sorted({**intro.FIGURES, **section3.FIGURES, **section4.FIGURES}.items())
)
"""The paper's figures by number: Figs. 1, 2, 8-16, 18-34 (22 and 33 are schematics: not
done)."""

TABLES: dict[int, Figure] = dict(sorted({**section3.TABLES, **section4.TABLES}.items()))
"""The paper's tables by number: 2 and 4."""

Item = tuple[str, int]
"""``("figure", n)`` or ``("table", n)``."""


def _name(item: Item) -> str:
    kind, n = item
    return f"Fig. {n}" if kind == "figure" else f"Table {n}"


def _stem(item: Item) -> str:
    kind, n = item
    return f"fig{n:02d}" if kind == "figure" else f"table{n}"


def _entry(item: Item) -> Figure:
    return (FIGURES if item[0] == "figure" else TABLES)[item[1]]


def selection(
    figures: Sequence[int] = (), tables: Sequence[int] = (), all_: bool = False
) -> list[Item]:
    """The items to make, in the paper's order. Raises ParameterError for a number that is
    not in the registry (naming ``--figure`` / ``--table``) or for an empty selection, and
    NotImplementedError for a figure asked for by number that is not done (``--all`` lists
    those in the report instead)."""
    for option, numbers, registry in (("--figure", figures, FIGURES), ("--table", tables, TABLES)):
        for n in numbers:
            if n not in registry:
                known = ", ".join(str(k) for k in registry)
                raise ParameterError(f"{option}: {n} is not one of the paper's ({known})")
    if all_:
        return [("table", n) for n in TABLES] + [("figure", n) for n in FIGURES]
    if not figures and not tables:
        raise ParameterError("--figure / --table / --all: nothing selected")
    for n in figures:
        if FIGURES[n].compute is None:
            raise NotImplementedError(f"Fig. {n} is not implemented yet: {FIGURES[n].not_done}")
    items = [("table", n) for n in sorted(set(tables))] + [
        ("figure", n) for n in sorted(set(figures))
    ]
    return items


def check_out_dir(out: str | Path) -> Path:
    """``out`` made if missing and writable, or ParameterError naming ``--out``."""
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ParameterError(f"--out {out}: cannot make the directory ({error.strerror})") from None
    if not path.is_dir():
        raise ParameterError(f"--out {out}: not a directory")
    if not os.access(path, os.W_OK | os.X_OK):
        raise ParameterError(f"--out {out}: the directory is not writable")
    return path


def reproduce(
    items: Sequence[Item],
    out: str | Path,
    *,
    resolution: str = "coarse",
    workers: int = 2,
    scheduler: str | None = None,
    progress: Progress | None = None,
    status: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Make ``items`` (`selection`) in ``out``: per item its JSON data and PNG, then
    ``report.md``. ``workers`` Dask LocalCluster processes for the swept points (0: all in
    this process), or an existing ``scheduler``. ``progress(label, done, total)`` per point,
    ``status(text)`` per item. An item whose compute fails is reported (``error``) and the
    others go on.

    Returns ``{"out", "report", "resolution", "workers", "wall_time_s", "points_run",
    "items": [{"kind", "number", "title", "status" ("done", "failed", "not done"), "png",
    "data", "seconds", "claims": [Claim.evaluate rows], "notes", "failed_points",
    "error"}]}``."""
    if resolution not in RESOLUTIONS:
        raise ParameterError(f"--resolution: one of {', '.join(RESOLUTIONS)}, got {resolution!r}")
    path = check_out_dir(out)
    start = time.perf_counter()
    results: list[dict[str, Any]] = []
    with Runs(workers=workers, scheduler=scheduler, progress=progress) as runs:
        for item in items:
            entry = _entry(item)
            result: dict[str, Any] = {
                "kind": item[0],
                "number": item[1],
                "name": _name(item),
                "title": entry.title,
                "png": None,
                "data": None,
                "seconds": 0.0,
                "claims": [],
                "notes": list(entry.notes),
                "failed_points": [],
                "error": "",
            }
            results.append(result)
            if entry.compute is None or entry.plot is None:
                result["status"] = "not done"
                result["error"] = entry.not_done
                continue
            if status is not None:
                status(f"{_name(item)}: {entry.title}")
            t0 = time.perf_counter()
            try:
                data = entry.compute(runs, resolution)
                data_path = path / f"{_stem(item)}.json"
                data_path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
                png = path / f"{_stem(item)}.png"
                entry.plot(data, png)
            except Exception as error:  # reported; the other items go on
                result["status"] = "failed"
                result["error"] = f"{type(error).__name__}: {error}"
                result["seconds"] = time.perf_counter() - t0
                continue
            result.update(
                status="done",
                png=png.name,
                data=data_path.name,
                seconds=time.perf_counter() - t0,
                claims=[claim.evaluate(data) for claim in entry.claims],
                failed_points=_failed_points(data),
            )
        points = runs.points_run
    summary = {
        "out": str(path),
        "report": str(path / "report.md"),
        "resolution": resolution,
        "workers": workers if scheduler is None else scheduler,
        "wall_time_s": time.perf_counter() - start,
        "points_run": points,
        "items": results,
    }
    (path / "report.md").write_text(render_report(summary))
    (path / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=True) + "\n")
    return summary


def _failed_points(data: Any) -> list[str]:
    found: list[str] = []
    if isinstance(data, dict):
        found.extend(data.get("failed", []) if isinstance(data.get("failed"), list) else [])
        for value in data.values():
            if isinstance(value, dict):
                found.extend(_failed_points(value))
    return list(dict.fromkeys(found))


def _number(value: float) -> str:
    if value != value:  # NaN
        return "-"
    return f"{value:.4g}"


def render_report(summary: dict[str, Any]) -> str:
    """``report.md``: what was made, every stated paper number beside ours, what is not done."""
    items = summary["items"]
    lines = [
        "# The paper reproduced: figures, tables and the numbers it states",
        "",
        "Made by `rotor-sim reproduce` (solver/reproduce/, docs/reproduce.md) at resolution "
        f"`{summary['resolution']}` with workers `{summary['workers']}`: "
        f"{summary['points_run']} swept points, {summary['wall_time_s']:.0f} s in all.",
        "Paper: `shared/seed/000_925defddcbbbf34a.txt` (its figures are not in the text we "
        "have: each is checked against the numbers and trends its text states).",
        "",
        "## What was made",
        "",
        "| item | title | status | files | time (s) |",
        "|---|---|---|---|---|",
    ]
    for r in items:
        files = f"[{r['png']}]({r['png']}), [{r['data']}]({r['data']})" if r["png"] else "-"
        state = r["status"] + (f": {r['error']}" if r["error"] else "")
        lines.append(f"| {r['name']} | {r['title']} | {state} | {files} | {r['seconds']:.1f} |")
    lines += [
        "",
        "## The paper's numbers beside ours",
        "",
        "Difference: ours minus the paper's, in the unit shown. A reason is given where ours "
        "falls outside the tolerance.",
        "",
        "| item | quantity | paper | paper value | ours | difference | unit | tolerance "
        "| agrees | reason |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in items:
        for c in r["claims"]:
            lines.append(
                f"| {r['name']} | {c['quantity']} | {c['paper']} | {_number(c['paper_value'])} | "
                f"{_number(c['ours'])} | {_number(c['difference'])} | {c['unit']} | "
                f"{c['tolerance']} | {'yes' if c['agrees'] else '**no**'} | {c['reason']} |"
            )
    notes = [(r["name"], n) for r in items for n in r["notes"]]
    if notes:
        lines += ["", "## Stated without a number", ""]
        lines += [f"- {name}: {note}" for name, note in notes]
    failed = [(r["name"], p) for r in items for p in r["failed_points"]]
    if failed:
        lines += ["", "## Points that did not run or trim (left out of the curves)", ""]
        lines += [f"- {name}: {p}" for name, p in failed]
    missing = [r for r in items if r["status"] != "done"]
    lines += ["", "## Not done", ""]
    if missing:
        lines += [f"- {r['name']} ({r['title']}): {r['status']}: {r['error']}" for r in missing]
    else:
        lines.append("- nothing: every selected item was made")
    return "\n".join(lines) + "\n"
