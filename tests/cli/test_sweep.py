"""``rotor-sim sweep`` (`solver.sweep`): grids, a real Dask LocalCluster against the serial
run, a failed point in its row, the table files and the usage errors.

1. ``FIELD=START:STOP:STEP`` includes STOP when the steps land on it; ``FIELD=v1,v2`` reads
   TOML values; the grid is the product, the first field slowest; bad specs are refused.
2. A modes sweep of the 1/rev absorber's tuning on a LocalCluster of two worker processes
   gives rows identical (==) to the serial run, in grid order; each row's frequencies are
   those of `solver.commands.modes_command` called directly (the reference).
3. A point that fails (a negative absorber frequency) is reported in its ``error`` column and
   the other points still run.
4. CSV and Parquet round trips (csv module, pyarrow); the CLI writes the table and the plot.
5. Warm starts: the chains are a function of the grid alone (each point's neighbour the
   previous value of the first field, the others equal); a warm-started trim sweep on a
   LocalCluster gives the serial rows exactly (the wall times aside), its warm point is
   `solver.commands.trim_command` started from the neighbour's controls (the reference), not
   the cold trim, and lands within the trim tolerances' spread of it.
6. Ctrl-C: a KeyboardInterrupt (from the progress callback, inside a point, or SIGINT to the
   CLI's process group) keeps the finished rows, marks the others "cancelled", leaves no
   worker process, and the CLI writes the table and exits 130.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import psutil
import pyarrow.parquet as pq
import pytest

import solver.sweep
from solver.commands import modes_command, trim_command
from solver.params import ParameterError
from solver.sweep import (
    CANCELLED,
    SweepInterrupted,
    Vary,
    grid,
    parse_vary,
    run_sweep,
    warm_neighbours,
    write_table,
)
from tests.cli.test_cli import invoke, plain

PRESET = "stiff-inplane-1rev-absorber"
TUNING = Vary("absorber.natural_frequency_hz", (6.0, 6.6, 7.2))


def test_vary_specs_and_the_grid() -> None:
    assert parse_vary("absorber.mass_kg=3:5:0.5").values == (3.0, 3.5, 4.0, 4.5, 5.0)
    assert parse_vary("x=0:1:0.3").values == (0.0, 0.3, 0.6, 0.9)  # 1.2 would pass STOP
    assert parse_vary("hinges.flap.mode=free,locked").values == ("free", "locked")
    assert parse_vary("damping.ratio=0.01, 0.02").values == (0.01, 0.02)
    points = grid([Vary("a", (1, 2)), Vary("b", (10, 20, 30))])
    assert points[:4] == [
        {"a": 1, "b": 10},
        {"a": 1, "b": 20},
        {"a": 1, "b": 30},
        {"a": 2, "b": 10},
    ]
    for bad in ("x", "x=", "x=1:0:0.1", "x=0:1:0", "x=0:1", "x=a:b:c", "x=0:nan:1"):
        with pytest.raises(ParameterError, match="--vary"):
            parse_vary(bad)
    with pytest.raises(ParameterError, match="twice"):
        grid([Vary("a", (1,)), Vary("a", (2,))])


def _modes_rows(workers: int) -> list[dict]:
    return run_sweep(PRESET, "modes", [TUNING], options={"count": 4}, workers=workers)


def test_a_local_cluster_reproduces_the_serial_sweep() -> None:
    serial, distributed = _modes_rows(0), _modes_rows(2)
    assert serial == distributed
    assert [r["absorber.natural_frequency_hz"] for r in serial] == [6.0, 6.6, 7.2]
    for row in serial:
        assert row["error"] == ""
        reference = modes_command(
            PRESET, count=4, absorber_frequency=row["absorber.natural_frequency_hz"]
        )
        for mode in reference["modes"]:
            assert row[f"modes.{mode['label']}.frequency_hz"] == mode["frequency_hz"]
    # the absorber mode moves with its tuning
    assert serial[0]["modes.A.frequency_hz"] < serial[2]["modes.A.frequency_hz"]


def test_a_failed_point_is_reported_in_its_row() -> None:
    rows = run_sweep(
        PRESET, "modes", [Vary("absorber.natural_frequency_hz", (-1.0, 6.6))], workers=0
    )
    assert "absorber" in rows[0]["error"] and "frequency" in rows[0]["error"]
    assert rows[1]["error"] == ""
    with pytest.raises(ParameterError, match="do not apply"):
        run_sweep(PRESET, "modes", [TUNING], options={"force_amplitude": 1.0}, workers=0)


@pytest.mark.slow
def test_a_varied_target_keeps_its_column_beside_the_achieved_value() -> None:
    """A trim's outputs named like its inputs (the achieved C_T and tilts) do not overwrite the
    targets: ``achieved.NAME``, within the trim's tolerances of the target."""
    rows = run_sweep(
        PRESET, "trim", [Vary("thrust_coefficient", (0.005, 0.006))], workers=0,
        options={"beta1c_deg": 0.0},
    )  # fmt: skip
    assert [r["thrust_coefficient"] for r in rows] == [0.005, 0.006]
    for row in rows:
        assert row["error"] == "" and row["converged"] is True
        assert row["beta1c_deg"] == 0.0
        assert abs(row["achieved.thrust_coefficient"] - row["thrust_coefficient"]) <= 1e-5
        assert abs(row["achieved.beta1c_deg"]) <= 0.01
        assert "achieved.advance_ratio" not in row  # not an output of the trim


def test_tables_round_trip(tmp_path: Path) -> None:
    rows = [{"f": 6.0, "ratio": 0.5, "error": ""}, {"f": 7.0, "error": "ValueError: no"}]
    with write_table(rows, tmp_path / "t.csv").open() as f:
        back = list(csv.DictReader(f))
    assert back[0] == {"f": "6.0", "ratio": "0.5", "error": ""}
    assert back[1]["ratio"] == "" and back[1]["error"] == "ValueError: no"
    table = pq.read_table(write_table(rows, tmp_path / "t.parquet")).to_pylist()
    assert table == [
        {"f": 6.0, "ratio": 0.5, "error": ""},
        {"f": 7.0, "ratio": None, "error": "ValueError: no"},
    ]
    with pytest.raises(ParameterError, match=r"\.csv or \.parquet"):
        write_table(rows, tmp_path / "t.txt")


def test_the_cli_sweeps_writes_and_plots(tmp_path: Path) -> None:
    out, figure = tmp_path / "modes.csv", tmp_path / "modes.png"
    result = invoke(
        "sweep", PRESET, "--analysis", "modes", "--vary", "absorber.natural_frequency_hz=6.0,6.6",
        "--workers", "0", "--out", str(out), "--plot", str(figure), "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["failed"] == 0 and len(data["rows"]) == 2
    assert out.exists() and figure.stat().st_size > 1000
    bad = invoke("sweep", PRESET, "--analysis", "fly", "--vary", "x=1,2")
    assert bad.exit_code == 2 and "--analysis" in plain(bad.output)


def test_warm_start_chains_depend_on_the_grid_alone() -> None:
    # 31 values: chains of 8 (4 chains); 8 values: at least WARM_CHAINS = 4 chains, of 2
    assert [k for k, p in enumerate(warm_neighbours([31])) if p is None] == [0, 8, 16, 24]
    assert all(p == k - 1 for k, p in enumerate(warm_neighbours([31])) if p is not None)
    assert warm_neighbours([8]) == [None, 0, None, 2, None, 4, None, 6]
    assert warm_neighbours([3], 2) == [None, 0, None]
    varies = [Vary("a", (1, 2, 3, 4, 5)), Vary("b", ("x", "y", "z"))]
    points = grid(varies)
    neighbours = warm_neighbours([5, 3], 2)
    assert [k for k, p in enumerate(neighbours) if p is None] == [0, 1, 2, 6, 7, 8, 12, 13, 14]
    for k, p in enumerate(neighbours):
        if p is not None:  # the previous value of the first field, the others equal
            assert points[p]["b"] == points[k]["b"] and points[p]["a"] == points[k]["a"] - 1
    with pytest.raises(ParameterError, match="warm_block"):
        warm_neighbours([4], 0)


def _without_wall_time(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.mark.slow
def test_warm_started_trims_on_a_cluster_are_the_serial_ones() -> None:
    tuning = Vary("absorber.natural_frequency_hz", (6.5, 6.6, 6.7))  # chains 6.5-6.6 and 6.7
    serial = run_sweep(PRESET, "trim", [tuning], workers=0, warm_block=2)
    distributed = run_sweep(PRESET, "trim", [tuning], workers=2, warm_block=2)
    assert _without_wall_time(serial) == _without_wall_time(distributed)
    assert [r["warm_started"] for r in serial] == [False, True, False]
    assert all(r["converged"] and r["error"] == "" for r in serial)
    start = {k: serial[0][f"controls_deg.{k}"] for k in ("theta0", "theta1c", "theta1s")}
    warm = trim_command(PRESET, absorber_frequency=6.6, initial_controls_deg=start)
    cold = trim_command(PRESET, absorber_frequency=6.6)
    row = serial[1]
    for data in (warm, cold):
        assert data["converged"]
    assert row["revolutions"] == warm["revolutions"] != cold["revolutions"]
    for k in ("theta0", "theta1c", "theta1s"):
        assert row[f"controls_deg.{k}"] == warm["controls_deg"][k]
        # the same trim within its tolerances (0.01 deg of tilt, C_T to 1e-5, periodic 1e-3)
        assert abs(row[f"controls_deg.{k}"] - cold["controls_deg"][k]) < 0.03
    for n, tolerance in (("1", 0.02), ("2", 0.06)):
        key = f"root_lag_moment_harmonics.{n}"
        assert row[key] == warm["root_lag_moment_harmonics"][n]
        assert row[key] == pytest.approx(cold["root_lag_moment_harmonics"][n], rel=tolerance)
    with pytest.raises(ParameterError, match="initial_controls_deg"):
        trim_command(PRESET, initial_controls_deg={"theta0": 5.0})


def _worker_processes(pid: int | None = None) -> list[psutil.Process]:
    """The Dask worker processes under ``pid`` (default this one): multiprocessing's spawned
    children."""
    children = psutil.Process(pid).children(recursive=True)
    return [p for p in children if "spawn_main" in " ".join(p.cmdline())]


def _alive(processes: list[psutil.Process]) -> list[psutil.Process]:
    return [p for p in processes if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]


def test_ctrl_c_on_a_cluster_keeps_the_finished_points() -> None:
    tuning = Vary("absorber.natural_frequency_hz", (6.0, 6.2, 6.4, 6.6, 6.8, 7.0))
    workers: list[psutil.Process] = []
    dashboard = socket.socket()  # port 8787 taken (another cluster's): no warning, no error
    with contextlib.suppress(OSError):
        dashboard.bind(("127.0.0.1", 8787))
        dashboard.listen()

    def progress(done: int, total: int) -> None:
        workers.extend(_worker_processes())
        raise KeyboardInterrupt  # as Ctrl-C after the first point

    with dashboard, pytest.raises(SweepInterrupted) as stop:
        run_sweep(PRESET, "trim", [tuning], workers=2, progress=progress)
    assert isinstance(stop.value, KeyboardInterrupt)
    rows = stop.value.rows
    assert [r["absorber.natural_frequency_hz"] for r in rows] == list(tuning.values)
    finished = [r for r in rows if r["error"] != CANCELLED]
    assert 1 <= len(finished) < len(rows)
    assert all(r["error"] == "" and r["converged"] for r in finished)
    assert len(workers) == 2 and not _alive(workers)


def test_ctrl_c_serial_and_the_cli_exit_130(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def stop_after_two(done: int, total: int) -> None:
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(SweepInterrupted) as stop:
        run_sweep(PRESET, "modes", [TUNING], workers=0, progress=stop_after_two)
    assert [r["error"] for r in stop.value.rows] == ["", "", CANCELLED]
    assert stop.value.rows[2]["absorber.natural_frequency_hz"] == 7.2
    assert "2 of 3 points finished" in str(stop.value)

    run_point = solver.sweep.run_point
    calls = []

    def interrupted_point(*args: Any) -> dict[str, Any]:
        calls.append(args)
        if len(calls) == 2:
            raise KeyboardInterrupt  # Ctrl-C in the middle of the second point
        return run_point(*args)

    monkeypatch.setattr(solver.sweep, "run_point", interrupted_point)
    out = tmp_path / "modes.csv"
    result = invoke(
        "sweep", PRESET, "--analysis", "modes", "--workers", "0", "--out", str(out),
        "--vary", "absorber.natural_frequency_hz=6.0,6.6,7.2",
    )  # fmt: skip
    assert result.exit_code == 130, result.output
    assert "1 cancelled" not in result.output and "2 cancelled" in result.output
    with out.open() as f:
        table = list(csv.DictReader(f))
    assert [r["error"] for r in table] == ["", CANCELLED, CANCELLED]
    assert float(table[0]["modes.A.frequency_hz"]) > 0.0 and table[2]["modes.A.frequency_hz"] == ""


WRAPPER = """
import sys
import solver.sweep

run_sweep = solver.sweep.run_sweep


def announced(**kwargs):  # the CLI's sweep, saying on stderr when a point is done
    report = kwargs.pop("progress")

    def progress(done, total):
        report(done, total)
        print(f"done {done}", file=sys.stderr, flush=True)

    return run_sweep(progress=progress, **kwargs)


solver.sweep.run_sweep = announced
from rotor_sim_node.cli import app

if __name__ == "__main__":
    app()
"""


@pytest.mark.slow
def test_sigint_to_the_cli_process_group_writes_what_finished(tmp_path: Path) -> None:
    """Ctrl-C at a terminal: SIGINT to the whole process group, the workers included."""
    script, out = tmp_path / "cli.py", tmp_path / "trims.csv"
    script.write_text(textwrap.dedent(WRAPPER))
    command = [
        sys.executable, str(script), "sweep", PRESET, "--analysis", "trim",
        "--vary", "absorber.natural_frequency_hz=6.0:7.0:0.2", "--workers", "2", "--out", str(out),
    ]  # fmt: skip
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, env=os.environ | {"OPENBLAS_NUM_THREADS": "1"},
    )  # fmt: skip
    try:
        assert process.stderr is not None
        workers: list[psutil.Process] = []
        for line in process.stderr:
            if line.startswith("done 1"):
                workers = _worker_processes(process.pid)
                os.killpg(process.pid, signal.SIGINT)
                break
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "cancelled" in stdout
    with out.open() as f:
        table = list(csv.DictReader(f))
    assert [float(r["absorber.natural_frequency_hz"]) for r in table] == [
        6.0, 6.2, 6.4, 6.6, 6.8, 7.0
    ]  # fmt: skip
    finished = [r for r in table if r["error"] != CANCELLED]
    assert 1 <= len(finished) < len(table)
    assert all(r["error"] == "" and r["converged"] == "True" for r in finished)
    assert len(workers) == 2 and not _alive(workers)
