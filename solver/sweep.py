"""Parametric sweeps: a grid of preset fields and analysis options, each point one call of a
command function (`solver.commands`), run on Dask (``rotor-sim sweep``; the paper's Figs. 9-32
are such sweeps).

A varied field is either an option of the analysis function, by its name
(``advance_ratio``, ``absorber_frequency``, ``force_frequency``...), or a preset field by its
TOML path as ``--set`` takes it (``absorber.natural_frequency_hz``, ``flight.advance_ratio``).
The grid is the Cartesian product of the varied fields, the first varying slowest. Each point
returns one row: every varied value and fixed option under its own name, then the outputs of
the analysis flattened (``root_lag_moment_harmonics.1``; for modes ``modes.1L.frequency_hz``,
by label), and ``error`` (empty, or the message
of a point that failed: one failed point does not stop the sweep). An output named like an
input of the row (trim's achieved ``thrust_coefficient``, ``beta1c_deg``, ``beta1s_deg``
beside the targets given) is ``achieved.NAME``: the input columns keep what was asked for.

The points run on a Dask cluster: a `distributed.LocalCluster` of ``workers`` single-threaded
processes by default (nothing to set up), or an existing scheduler by its address
(``dask scheduler`` / ``dask worker ADDRESS`` on other machines). Rows come back in grid order
whatever order the points finish in, so a serial and a distributed sweep give the same table.

Warm starts (trim): a point starts from the trimmed controls of its neighbour, the previous
value of the first varied field with the other fields equal (`warm_neighbours`), when that
neighbour converged; otherwise from the closed-form collective, as a single trim does. The
chains are cut into blocks of ``min(WARM_BLOCK, ceil(n / WARM_CHAINS))`` of the n values of
the first field, each block's first point cold; the blocks run side by side. As the blocks
depend on the grid alone (not on the workers or on the order points finish in), a serial and
a distributed sweep start every point from the same controls and give the same table, bit
for bit. On the Fig. 18 sweep (31 tunings) they take 19 % fewer revolutions than cold trims,
no further from tightly converged trims (benchmarks/README.md); the neighbour's periodic
blade motion as the start too saved 62 % but let the trims stop early, loads up to 5.6 % off,
and is not used. A warm-started trim is the same trim within its tolerances, not to the
digit (the ``warm_started`` column says which started warm): on that sweep 0.012 deg of
collective, 1.1 % of the 1/rev and 3.3 % of the 2/rev root lag moment from the cold trims.

Ctrl-C: the points not finished are cancelled, the cluster made here is closed, and
`SweepInterrupted` (a KeyboardInterrupt) carries the whole table: the finished rows, and the
others with their inputs and ``error`` ``"cancelled"`` (so the table shows what is missing).
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import math
import signal
import threading
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from solver.params import ParameterError

ANALYSES = ("modes", "shake", "trim")
ALIASES = {
    "absorber.natural_frequency_hz": "absorber_frequency",
    "absorber.mass_kg": "absorber_mass",
    "absorber.damping_ratio": "absorber_damping",
    "absorber.station_m": "absorber_station",
    "absorber.initial_offset_m": "absorber_chord_offset",
    "flight.advance_ratio": "advance_ratio",
    "flight.thrust_coefficient": "thrust_coefficient",
    "flight.beta_1c_deg": "beta1c_deg",
    "flight.beta_1s_deg": "beta1s_deg",
    "flight.shaft_angle_deg": "shaft_angle_deg",
    "flight.air_density_kg_m3": "air_density",
}
"""Preset paths that are also analysis options: varied as the option when the analysis has
it (so ``absorber.natural_frequency_hz`` sweeps a shake's absorber on a preset without one)."""


@dataclass(frozen=True)
class Vary:
    """One varied field: its name (an analysis option or a preset path) and its values."""

    field: str
    values: tuple[Any, ...]


def parse_vary(text: str) -> Vary:
    """``FIELD=START:STOP:STEP`` (STOP included when the steps land on it, to 1e-9 of a step)
    or ``FIELD=v1,v2,...`` (each value read as TOML: ``7.07``, ``true``, ``"free"``)."""
    field, sep, raw = text.partition("=")
    field, raw = field.strip(), raw.strip()
    if not sep or not field or not raw:
        raise ParameterError(f"--vary {text!r}: expected FIELD=START:STOP:STEP or FIELD=v1,v2")
    if ":" in raw:
        parts = raw.split(":")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise ParameterError(
                f"--vary {text!r}: START:STOP:STEP must be three numbers"
            ) from None
        if len(parts) != 3 or not all(math.isfinite(v) for v in (start, stop, step)):
            raise ParameterError(f"--vary {text!r}: START:STOP:STEP must be finite numbers")
        if step <= 0.0 or stop < start:
            raise ParameterError(f"--vary {text!r}: need STEP > 0 and STOP >= START")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > 100_000:
            raise ParameterError(f"--vary {text!r}: {count} points are too many")
        return Vary(field, tuple(round(start + k * step, 12) for k in range(count)))
    values = []
    for item in raw.split(","):
        try:
            values.append(tomllib.loads(f"v = {item.strip()}")["v"])
        except tomllib.TOMLDecodeError:
            values.append(item.strip())  # a bare word: a string
    return Vary(field, tuple(values))


def grid(varies: Sequence[Vary]) -> list[dict[str, Any]]:
    """The points of the Cartesian product, the first field varying slowest."""
    names = [v.field for v in varies]
    if len(set(names)) != len(names):
        raise ParameterError(f"--vary: a field is varied twice in {names}")
    return [
        dict(zip(names, combo, strict=True))
        for combo in itertools.product(*(v.values for v in varies))
    ]


def _command(analysis: str) -> Callable[..., dict[str, Any]]:
    from solver import commands

    table: dict[str, Callable[..., dict[str, Any]]] = {
        "modes": commands.modes_command,
        "shake": commands.shake_command,
        "trim": commands.trim_command,
    }
    if analysis not in table:
        raise ParameterError(f"--analysis: one of {', '.join(ANALYSES)}, got {analysis!r}")
    return table[analysis]


def option_names(analysis: str) -> set[str]:
    """The options a point of ``analysis`` takes by name (its command function's keywords,
    less the preset, the changes and the callbacks)."""
    import inspect

    skip = {"preset", "changes", "progress", "status", "save_state", "output"}
    skip.add("initial_controls_deg")  # the sweep's warm start, not a user's option
    return set(inspect.signature(_command(analysis)).parameters) - skip


MODE_COLUMNS = ("frequency_hz", "per_rev", "damping_ratio", "stable")
"""What a modes sweep reports of every mode (`solver.commands.modes_command`)."""

WARM_BLOCK = 8
"""Values of the first varied field per warm-start chain at most, by default: long enough that
most points start warm (27 of 31 on the Fig. 18 sweep), short enough for as many chains as a
few workers."""

WARM_CHAINS = 4
"""Chains the first varied field is cut into at least by default (when it has that many
values): a short sweep is not one chain that a single worker runs."""

CANCELLED = "cancelled"
"""The ``error`` of a point Ctrl-C stopped before it finished."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during `run_sweep`: ``rows``, the whole table in grid order, the points that did
    not finish with ``error`` `CANCELLED`."""

    def __init__(self, rows: list[dict[str, Any]]) -> None:
        self.rows = rows
        done = sum(1 for r in rows if r["error"] != CANCELLED)
        super().__init__(f"sweep interrupted: {done} of {len(rows)} points finished")


def warm_neighbours(sizes: Sequence[int], block: int | None = None) -> list[int | None]:
    """For every point of a grid of ``sizes`` values per field (grid order, the first field
    slowest), the index of the point its trim starts from: the previous value of the first
    field, the others equal; None (cold) for the first value of each block of ``block``
    values (default ``min(WARM_BLOCK, ceil(sizes[0] / WARM_CHAINS))``). A function of the
    grid alone."""
    total = math.prod(sizes)
    if total == 0:
        return []
    if block is None:
        block = min(WARM_BLOCK, math.ceil(sizes[0] / WARM_CHAINS))
    if isinstance(block, bool) or not isinstance(block, int) or block < 1:
        raise ParameterError(f"warm_block: must be an integer >= 1, got {block!r}")
    stride = total // sizes[0]
    return [k - stride if (k // stride) % block else None for k in range(total)]


def _warm_controls(previous: Mapping[str, Any] | None) -> dict[str, float] | None:
    """The trimmed controls (deg) of a neighbour's row, None unless it trimmed."""
    if previous is None or previous.get("error") or previous.get("converged") is not True:
        return None
    return {k: previous[f"controls_deg.{k}"] for k in ("theta0", "theta1c", "theta1s")}


def run_point(
    analysis: str, preset: str, point: Mapping[str, Any], options: Mapping[str, Any],
    changes: Mapping[str, Any], previous: Mapping[str, Any] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """One point: the row of inputs and flattened outputs; a failure in the ``error`` column.
    A trim starts from the controls of ``previous`` (its neighbour's row) if that trimmed."""
    names = option_names(analysis)
    kwargs = dict(options)
    point_changes = dict(changes)
    for field, value in point.items():
        option = field if field in names else ALIASES.get(field)
        if option in names:
            kwargs[option] = value
        else:
            point_changes[field] = value
    row: dict[str, Any] = {**point, **options}
    inputs = set(row)
    if analysis == "trim":
        warm = _warm_controls(previous)
        row["warm_started"] = warm is not None
        if warm is not None:
            kwargs["initial_controls_deg"] = warm
    try:
        data = _command(analysis)(preset, changes=point_changes, **kwargs)
    except Exception as error:  # a failed point is reported in its row
        row["error"] = f"{type(error).__name__}: {error}"
        return row
    if analysis == "modes":  # one column per mode and quantity, by label: 1L.frequency_hz
        by_label: dict[str, Any] = {}
        for mode in data.pop("modes"):
            label, k = mode["label"], 2
            while label in by_label:
                label, k = f"{mode['label']}{k}", k + 1
            by_label[label] = {key: mode[key] for key in MODE_COLUMNS}
        data["modes"] = by_label
    for name, value in flatten(data, skip=("history", "details", "notes", "warnings")).items():
        row[f"achieved.{name}" if name in inputs else name] = value
    row["error"] = ""
    return row


def flatten(data: Mapping[str, Any], prefix: str = "", skip: Sequence[str] = ()) -> dict[str, Any]:
    """Nested dicts as ``a.b`` columns; lists and the ``skip`` keys left out."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key in skip:
            continue
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}.", skip))
        elif not isinstance(value, list | tuple):
            out[name] = value
    return out


def run_sweep(
    preset: str,
    analysis: str,
    varies: Sequence[Vary],
    *,
    options: Mapping[str, Any] | None = None,
    changes: Mapping[str, Any] | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    warm_start: bool = True,
    warm_block: int | None = None,
) -> list[dict[str, Any]]:
    """The rows of the sweep, in grid order (module docstring). ``workers = 0`` runs the
    points in this process, one after the other (the reference a cluster must reproduce);
    otherwise on Dask: ``scheduler`` an address, else a LocalCluster of ``workers`` (default
    2) processes. ``progress(done, total)`` after every point. A trim sweep with
    ``warm_start`` starts points from their neighbour's controls in chains of ``warm_block``
    values of the first field (`warm_neighbours`). Ctrl-C (a KeyboardInterrupt, also from
    ``progress``) cancels the points not finished and raises `SweepInterrupted` with the
    table."""
    options = dict(options or {})
    changes = dict(changes or {})
    names = option_names(analysis)
    unknown = [k for k in options if k not in names]
    if unknown:
        raise ParameterError(f"options {unknown} do not apply to --analysis {analysis}")
    points = grid(varies)
    if not points:
        raise ParameterError("--vary: the grid has no points")
    neighbours = warm_neighbours([len(v.values) for v in varies], warm_block)
    if analysis != "trim" or not warm_start:
        neighbours = [None] * len(points)
    if workers == 0:
        rows, interrupted = _run_serial(
            preset, analysis, points, neighbours, options, changes, progress
        )
    else:
        rows, interrupted = _run_on_dask(
            preset, analysis, points, neighbours, options, changes, scheduler, workers, progress
        )
    if interrupted:
        raise SweepInterrupted(
            [r if r is not None else {**p, **options, "error": CANCELLED}
             for p, r in zip(points, rows, strict=True)]
        )  # fmt: skip
    return [r for r in rows if r is not None]


_Rows = tuple[list[dict[str, Any] | None], bool]


def _run_serial(preset, analysis, points, neighbours, options, changes, progress) -> _Rows:
    """The points one after the other in grid order (every neighbour comes first): the rows
    (None: not finished) and whether a KeyboardInterrupt stopped them."""
    rows: list[dict[str, Any] | None] = [None] * len(points)
    try:
        for k, point in enumerate(points):
            previous = None if neighbours[k] is None else rows[neighbours[k]]
            rows[k] = run_point(analysis, preset, point, options, changes, previous)
            if progress is not None:
                progress(k + 1, len(points))
    except KeyboardInterrupt:
        return rows, True
    return rows, False


def _run_on_dask(
    preset, analysis, points, neighbours, options, changes, scheduler, workers, progress
) -> _Rows:
    """The points as Dask futures, each warm-started one depending on its neighbour's (the
    scheduler runs the chains side by side): the rows (None: not finished) and whether a
    KeyboardInterrupt stopped them. Then the futures not finished are cancelled; the cluster
    made here is closed either way."""
    from distributed import Client, as_completed

    total = len(points)
    rows: list[dict[str, Any] | None] = [None] * total
    interrupted = False
    n = 2 if workers is None else workers
    if scheduler is None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ParameterError(f"--workers: must be an integer >= 0, got {workers!r}")
    cluster = client = None
    futures: list[Any] = []
    try:
        if scheduler is None:
            cluster = local_cluster(n)
        client = Client(scheduler if cluster is None else cluster)
        for k, point in enumerate(points):
            previous = None if neighbours[k] is None else futures[neighbours[k]]
            futures.append(
                client.submit(
                    run_point, analysis, preset, point, options, changes, previous, pure=False
                )
            )
        index = {f.key: k for k, f in enumerate(futures)}
        done = 0
        for future in as_completed(futures):
            k = index[future.key]
            rows[k] = _row_of(future, points[k], options)
            done += 1
            if progress is not None:
                progress(done, total)
    except KeyboardInterrupt:
        interrupted = True
        if client is not None:
            client.cancel([f for f in futures if not f.done()])
            for k, f in enumerate(futures):  # finished before the cancel, not yet collected
                if rows[k] is None and f.status == "finished":
                    rows[k] = _row_of(f, points[k], options)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return rows, interrupted


def local_cluster(workers: int) -> Any:
    """The `distributed.LocalCluster` a sweep makes: ``workers`` single-threaded processes
    (one BLAS thread each) that ignore SIGINT (`_children_ignore_interrupt`), no dashboard,
    and the scheduler's HTTP server on a free port of localhost (by default it takes 8787 and
    warns when another cluster holds that)."""
    from distributed import LocalCluster

    with _children_ignore_interrupt():
        return LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            env={"OPENBLAS_NUM_THREADS": "1"},
        )  # fmt: skip


@contextlib.contextmanager
def _children_ignore_interrupt() -> Iterator[None]:
    """SIGINT ignored while the LocalCluster starts its worker processes, which keep that
    disposition (Python installs its KeyboardInterrupt handler only over the default). A
    Ctrl-C at a terminal reaches the whole process group: the workers would die, each with a
    traceback, and lose the rows they hold; this process cancels and closes them instead.
    (A Ctrl-C during those seconds of start-up is ignored.)"""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers belong to the main thread
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _row_of(future: Any, point: Mapping[str, Any], options: Mapping[str, Any]) -> dict[str, Any]:
    """A finished future's row; a task that failed outside `run_point` (a worker lost) gives
    the point's row with its error."""
    try:
        row: dict[str, Any] = future.result()
    except Exception as error:
        return {**point, **options, "error": f"{type(error).__name__}: {error}"}
    return row


def write_table(rows: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """The rows as CSV or Parquet, by the file's extension (``.csv``, ``.parquet``); every
    column that any row has, in the order first seen."""
    path = Path(path)
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    if path.suffix == ".csv":
        with path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            for row in rows:
                writer.writerow({k: row.get(k, "") for k in columns})
    elif path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.Table.from_pylist([{k: r.get(k) for k in columns} for r in rows]), path)
    else:
        raise ParameterError(f"--out {path}: the extension must be .csv or .parquet")
    return path


def plot(rows: Sequence[Mapping[str, Any]], x_field: str, path: str | Path) -> Path:
    """Every numeric output against the first varied field, one panel each, to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    good = [r for r in rows if not r.get("error")]
    outputs = [
        k for k in (good[0] if good else {})
        if k != x_field and isinstance(good[0][k], int | float) and not isinstance(good[0][k], bool)
        and len({r.get(k) for r in good}) > 1
    ]  # fmt: skip
    n = max(len(outputs), 1)
    fig, axes = plt.subplots(n, 1, figsize=(7, 2.2 * n), sharex=True, squeeze=False)
    xs = [r[x_field] for r in good]
    for ax, key in zip(axes[:, 0], outputs, strict=False):
        ax.plot(xs, [r[key] for r in good], "o-")
        ax.set_ylabel(key, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel(x_field)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
