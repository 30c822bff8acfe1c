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
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from solver.commands import modes_command
from solver.params import ParameterError
from solver.sweep import Vary, grid, parse_vary, run_sweep, write_table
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
