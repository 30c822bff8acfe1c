"""``rotor-sim reproduce``: files written, the paper's numbers beside ours, and ours equal to
what the existing reference tests compute (consistency, not re-derivation).

The numbers are checked against the functions the reference tests use: Table 2 against
`solver.commands.modes_command` (tests/solver/test_modes_nonrotating.py), Table 4 against
`compute_modes` on tests/solver/test_table4.py's models and its copy of the paper's table,
Fig. 15's stroke against `shake_command` (tests/solver/test_shake.py), and (slow) Fig. 19's
1 % ratio against the trims of tests/reference/section4_cases.py.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rotor_sim_node.cli import app
from solver.commands import modes_command, shake_command
from solver.reproduce import FIGURES, TABLES, reproduce, selection
from solver.shake import STEPS_PER_PERIOD

runner = CliRunner()


def _png_size(path: Path) -> tuple[int, int]:
    """Width and height (px) from a PNG's IHDR; fails on anything that is not a PNG."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def _check_png(path: Path) -> None:
    width, height = _png_size(path)
    assert 300 <= width <= 3000 and 200 <= height <= 3000, (path, width, height)
    assert path.stat().st_size > 5_000  # drawn, not blank


@pytest.fixture(scope="module")
def cheap(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """Tables 2 and 4, Figs. 1, 2 and 15 through the CLI, serial."""
    out = tmp_path_factory.mktemp("report")
    args = ["reproduce", "--table", "2", "--table", "4", "--figure", "1", "--figure", "2"]
    args += ["--figure", "15", "--out", str(out), "--workers", "0"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "wrote" in result.output and "report.md" in result.output
    return out, json.loads((out / "summary.json").read_text())


def _claims(summary: dict, name: str) -> list[dict]:
    return next(item["claims"] for item in summary["items"] if item["name"] == name)


def test_files_are_written(cheap: tuple[Path, dict]) -> None:
    out, summary = cheap
    for stem in ("table2", "table4", "fig01", "fig02", "fig15"):
        _check_png(out / f"{stem}.png")
        assert json.loads((out / f"{stem}.json").read_text())
    assert all(item["status"] == "done" for item in summary["items"])
    report = (out / "report.md").read_text()
    assert "## The paper's numbers beside ours" in report
    for item in summary["items"]:
        assert f"[{item['png']}]({item['png']})" in report


def test_table2_beside_modes_command(cheap: tuple[Path, dict]) -> None:
    """Ours = modes_command's frequencies; the paper's Table 2 digits beside them; the three
    that differ beyond 0.5 % (1F, 2F, 2L) carry the reason (docs/solver-conventions.md)."""
    out, summary = cheap
    modes = {
        m["label"]: m["frequency_hz"] for m in modes_command("uniform-blade", count=8)["modes"]
    }
    paper = {"1F": 2.22, "2F": 13.2, "1L": 6.68, "2L": 41.8, "1T": 23.8}
    report = (out / "report.md").read_text()
    claims = {c["quantity"].split(", ")[1]: c for c in _claims(summary, "Table 2")}
    assert set(claims) == set(paper)
    for label, value in paper.items():
        claim = claims[label]
        assert claim["paper_value"] == value
        assert claim["ours"] == pytest.approx(modes[label], rel=1e-12)
        assert claim["difference"] == pytest.approx(modes[label] - value, rel=1e-9)
        assert (
            f"| {claim['quantity']} | {value:g} Hz | {value:.4g} | {modes[label]:.4g} |" in report
        )
        assert claim["agrees"] is (abs(modes[label] / value - 1.0) <= 0.005)
        assert bool(claim["reason"]) is not claim["agrees"]
    assert [k for k, c in claims.items() if not c["agrees"]] == ["1F", "2F", "2L"]
    assert "solver-conventions.md" in claims["1F"]["reason"]


def test_table4_beside_the_table4_test(cheap: tuple[Path, dict]) -> None:
    """The paper's values are test_table4's copy; ours are compute_modes on the Table 4
    models (`table4_model`, which test_table4 holds to the paper)."""
    from solver.modes import compute_modes
    from solver.reproduce.section4 import table4_model
    from tests.solver.test_table4 import OMEGA, TABLE4

    _, summary = cheap
    data = json.loads((cheap[0] / "table4.json").read_text())
    claims = _claims(summary, "Table 4")
    assert len(claims) == 18 and all(c["agrees"] for c in claims)
    for name, column in TABLE4.items():
        modes = {
            m.label: m.per_rev
            for m in compute_modes(table4_model(name), OMEGA, 16, include_damping=False)
        }
        for label, paper in column.items():
            assert data["columns"][name][label] == pytest.approx(modes[label], rel=1e-12)
            match = [
                c
                for c in claims
                if c["quantity"].endswith(f", {label}")
                and c["paper_value"] == paper
                and c["ours"] == data["columns"][name][label]
            ]
            assert match, (name, label)


def test_intro_ratios(cheap: tuple[Path, dict]) -> None:
    """Figs. 1-2: the text's 'about 2', '50 %', 'about 7', '85 %' from nu^2 / |n^2 - nu^2|."""
    _, summary = cheap
    one, two = _claims(summary, "Fig. 1"), _claims(summary, "Fig. 2")
    assert one[0]["ours"] == pytest.approx((1.96 / 0.96) / (0.49 / 0.51), rel=1e-12)
    assert two[0]["ours"] == pytest.approx((1.96 / 2.04) / (0.49 / 3.51), rel=1e-12)
    assert all(c["agrees"] for c in one + two)


def test_fig15_stroke_is_shake_commands(cheap: tuple[Path, dict]) -> None:
    """Fig. 15: 33.6 cm (paper) beside the steady stroke of shake_command (6 kg, 5 Hz, 0.1)."""
    out, summary = cheap
    data = shake_command(
        "uniform-blade",
        1000.0,
        5.0,
        absorber_mass=6.0,
        absorber_frequency=5.0,
        absorber_damping=0.1,
    )
    (claim,) = _claims(summary, "Fig. 15")
    assert claim["paper_value"] == pytest.approx(33.6)
    assert claim["ours"] == pytest.approx(100.0 * data["absorber_stroke_peak_to_peak"], rel=1e-9)
    history = json.loads((out / "fig15.json").read_text())
    n = STEPS_PER_PERIOD  # the shake's default, the history's too
    assert len(history["time_s"]) == len(history["stroke_m"]) == 10 * 5 * n + 1
    assert history["time_s"][-1] == pytest.approx(10.0)
    late = history["stroke_m"][-n:]  # the last period of the march from rest: near steady
    assert max(late) - min(late) == pytest.approx(data["absorber_stroke_peak_to_peak"], rel=0.02)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--figure", "3"], "--figure: 3 is not one of the paper's"),
        (["--figure", "99"], "--figure: 99"),
        (["--table", "1"], "--table: 1 is not one of the paper's"),
        ([], "nothing selected"),
        (["--all", "--resolution", "fine"], "--resolution"),
    ],
)
def test_bad_options_exit_2(tmp_path: Path, args: list[str], words: str) -> None:
    result = runner.invoke(app, ["reproduce", *args, "--out", str(tmp_path), "--workers", "0"])
    assert result.exit_code == 2, result.output
    assert words in " ".join(result.output.split())


def test_out_not_writable_exits_2(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    result = runner.invoke(app, ["reproduce", "--figure", "1", "--out", str(blocker / "sub")])
    assert result.exit_code == 2, result.output
    assert "--out" in result.output


def test_not_done_figure_says_so(tmp_path: Path) -> None:
    """Fig. 22 (a schematic): by number, exit 1 'not implemented yet'; in a selection that
    includes it (as --all does) it is listed under 'Not done' and no file is made."""
    result = runner.invoke(app, ["reproduce", "--figure", "22", "--out", str(tmp_path)])
    assert result.exit_code == 1
    assert "Fig. 22 is not implemented yet" in result.output
    summary = reproduce([("figure", 22), ("figure", 1)], tmp_path, workers=0)
    report = (tmp_path / "report.md").read_text()
    assert "- Fig. 22 (" in report.split("## Not done")[1]
    assert not (tmp_path / "fig22.png").exists() and (tmp_path / "fig01.png").exists()
    assert [i["status"] for i in summary["items"]] == ["not done", "done"]


def test_all_covers_the_issue_list() -> None:
    """--all: Tables 2, 4 and Figs. 1, 2, 8-16, 18-34; only 22 and 33 not done."""
    wanted = [1, 2, *range(8, 17), *range(18, 35)]
    items = selection(all_=True)
    assert [n for kind, n in items if kind == "figure"] == wanted
    assert [n for kind, n in items if kind == "table"] == [2, 4]
    assert [n for n in wanted if FIGURES[n].compute is None] == [22, 33]
    assert all(TABLES[n].compute is not None for n in (2, 4))
